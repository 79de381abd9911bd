/*
 * scene.h -- what wavecast-render and wavecast-view share: the volume and
 * rendering options of the command line, and the pipeline they build
 * (file -> volume -> analysis -> index -> renderer) with timings.
 *
 * Uses only the public API (wavecast.h), the built-in volume (builtin.h)
 * and the demo's readers.
 */
#ifndef WAVECAST_DEMO_SCENE_H
#define WAVECAST_DEMO_SCENE_H

#include "volume_io.h"
#include "wavecast.h"

#include <stddef.h>
#include <stdint.h>

#define SCENE_MSG_SIZE 768

typedef struct scene_settings {
    const char *volume_path;   /* NULL: the built-in volume */
    vio_hints hints;           /* --dims, --type, --endian */
    int have_dims, have_type, have_endian, have_spacing;
    float spacing[3];          /* --spacing (overrides the file's) */
    int have_crop;
    uint32_t crop[3][2];       /* --crop: voxels [lo, hi) per axis */
    uint32_t wavelet;          /* WCAST_WAVELET_*; NONE: uniform reference */
    float error_bound;
    uint32_t rule;
    uint32_t guard;
    uint32_t skip_empty;
    float step;
    uint32_t width, height;
    float azimuth, elevation, zoom, fov;
    const char *tf;            /* file or preset name */
    uint32_t shading;
    uint32_t gradients;        /* --gradients: shading from precomputed gradients */
    uint32_t threads;          /* 0: all cores */
    uint32_t uniform;          /* 1: uniform reference whatever the wavelet */
    const char *index_path;    /* --index: where the first index is kept, or NULL */
} scene_settings;

void scene_settings_init(scene_settings *s);

/* The usage text of the options scene_parse_option knows. */
extern const char scene_options_help[];

/* If argv[*i] is one of the shared options, parses it (and its value,
 * advancing *i) and returns 1; returns 0 if it is not ours, -1 with a
 * message if it is ours but malformed. */
int scene_parse_option(scene_settings *s, int argc, char **argv, int *i, char *msg,
                       size_t msg_size);

/* Checks combinations after all options are read. */
int scene_check_settings(const scene_settings *s, char *msg, size_t msg_size);

/* Names for printing. */
const char *scene_wavelet_name(uint32_t wavelet);

typedef struct scene {
    vio_volume file;           /* the samples (file or built-in) */
    const char *format;        /* "builtin", "raw", "nrrd", ... */
    wcast_volume *volume;
    wcast_volume_info info;
    wcast_tf_point *tf;
    uint32_t tf_count;
    double tf_range[2];        /* the value range a preset spans (the whole volume's) */
    wcast_analysis *analysis;
    wcast_index *index;
    wcast_renderer *renderer;
    double load_ms, analysis_ms, index_ms;
    /* --index: what scene_build did with the file ("loaded", "saved" or
     * "replaced"; NULL before or without it) and why, for printing */
    const char *index_file_action;
    int index_file_tried;
    char index_file_note[SCENE_MSG_SIZE];
    /* what the current objects were built with */
    uint32_t built_wavelet, built_rule, built_guard, built_shading, built_skip,
        built_uniform;
    uint32_t index_wavelet;    /* the wavelet of `index` (built_wavelet is the analysis') */
    float built_error_bound, built_step, built_index_step;
    int progress;              /* draw a progress bar on stderr (a terminal) */
} scene;

/* Loads the volume and TF. */
int scene_load(scene *sc, const scene_settings *s, char *msg, size_t msg_size);

/* (Re)builds analysis, index and renderer as far as the settings changed
 * since the last call. With settings->index_path, the first index comes
 * from that file when it holds this volume's index for these settings (no
 * analysis is made then); otherwise it is built and saved there, replacing
 * an index made for other settings or another volume. A file that is not
 * an index is not overwritten: that is an error. */
int scene_build(scene *sc, const scene_settings *s, char *msg, size_t msg_size);

/* Renders w x h into rgba (4*w bytes per row) at the settings' view, with
 * azimuth offset `az_offset`; samples and mean_level may be NULL. */
int scene_render(const scene *sc, const scene_settings *s, float az_offset, uint32_t w,
                 uint32_t h, uint8_t *rgba, uint32_t *samples, float *mean_level,
                 wcast_counters *counters, double *ms, char *msg, size_t msg_size);

void scene_free(scene *sc);

/* The number of DWT levels the analysis of these dims has (the default of
 * wcast_analysis_options.max_levels: floor(log2(min dim)), at most 15),
 * also when the index came from a file and there is no analysis. */
uint32_t scene_analysis_levels(const uint32_t dims[3]);

/* The top of the levels image's colour ramp: the analysis' level count
 * (at least 1) when there is an index, else 1. */
uint32_t scene_level_scale(const scene *sc);

/* Milliseconds from a monotonic clock. */
double scene_now_ms(void);

/* Parses "A,B,C" floats / "X,Y,Z" uints / "WxH". */
int scene_parse_floats(const char *s, float *out, int n);
int scene_parse_uints(const char *s, char sep, uint32_t *out, int n);

#endif

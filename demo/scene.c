/*
 * scene.c -- shared options and pipeline of the demo programs (see scene.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "scene.h"

#include "builtin.h"
#include "tf_io.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

const char scene_options_help[] =
    "Volume:\n"
    "  --volume FILE        raw, NRRD (.nrrd/.nhdr, raw or gzip), MetaImage (.mhd/.mha)\n"
    "                       or VolVis .slc, any of them also gzipped (.gz); - or a\n"
    "                       pipe: read from it (a raw stream needs --dims); without\n"
    "                       it the built-in 64^3 potential\n"
    "  --dims X,Y,Z         raw files: dimensions (default: from a name like\n"
    "                       neghip_64x64x64_uint8.raw); without --volume: N,N,N sets\n"
    "                       the built-in volume's size (4..512)\n"
    "  --type T             raw files: uint8|int16|uint16|float32 (default: from the\n"
    "                       name, else uint8)\n"
    "  --endian E           raw files: little|big (default little)\n"
    "  --spacing SX,SY,SZ   voxel size, overrides the file's (default: file, else 1,1,1)\n"
    "  --crop X0:X1,Y0:Y1,Z0:Z1  render only voxels X0..X1-1 etc., as if they were the\n"
    "                       file (the transfer function keeps the whole volume's range)\n"
    "Method:\n"
    "  --wavelet W          none|haar|d4|bl33 (default d4); none = uniform reference\n"
    "  --error-bound E      error bound in data units, >= 0 (default 0)\n"
    "  --rule R             full|footprint (default full)\n"
    "  --no-guard           do not shrink levels near rough regions (default: guard on)\n"
    "  --skip-empty         also skip blocks the TF makes transparent (lossless)\n"
    "  --skip-every-gap     skip them, and jump every empty gap inside the occupied\n"
    "                       span of a ray too (fewest samples; --skip-empty jumps\n"
    "                       those gaps only where the library expects it to pay)\n"
    "  --no-skip-empty      do not (default)\n"
    "  --step D             base step in voxels, 1/64..16 (default 0.5)\n"
    "  --index FILE         keep the index in FILE: load it when it was built for\n"
    "                       this volume with these settings (no analysis then),\n"
    "                       else build it and save it there\n"
    "Image:\n"
    "  --size WxH           image size (default 512x512)\n"
    "  --view AZ,EL         azimuth about +z and elevation, degrees (default 30,20)\n"
    "  --zoom Z             > 1 magnifies (default 1)\n"
    "  --perspective FOV    perspective camera with this vertical field of view in\n"
    "                       degrees (default: orthographic)\n"
    "  --tf FILE|PRESET     transfer function: a file of 'value r g b a' lines, or a\n"
    "                       preset: " TF_PRESET_NAMES " (default potential)\n"
    "  --shading            gradient headlight shading\n"
    "  --gradients          with --shading: gradients computed once, not per sample\n"
    "                       (uint8 volumes: the same image, 4 more bytes per voxel;\n"
    "                       faster on small volumes such as 64^3, slower on large)\n"
    "  --threads N          render threads, 1..256 (default: all cores)\n";

void scene_settings_init(scene_settings *s)
{
    memset(s, 0, sizeof *s);
    s->spacing[0] = s->spacing[1] = s->spacing[2] = 1.0f;
    s->wavelet = WCAST_WAVELET_D4;
    s->error_bound = 0.0f;
    s->rule = WCAST_RULE_FULL;
    s->guard = 1;
    s->skip_empty = 0;
    s->step = 0.5f;
    s->width = 512;
    s->height = 512;
    s->azimuth = 30.0f;
    s->elevation = 20.0f;
    s->zoom = 1.0f;
    s->fov = 0.0f;
    s->tf = "potential";
}

const char *scene_wavelet_name(uint32_t wavelet)
{
    switch (wavelet) {
    case WCAST_WAVELET_NONE: return "none";
    case WCAST_WAVELET_HAAR: return "haar";
    case WCAST_WAVELET_D4: return "d4";
    case WCAST_WAVELET_BL33: return "bl33";
    default: return "?";
    }
}

#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
static int fail(char *msg, size_t msg_size, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, msg_size, fmt, ap);
    va_end(ap);
    return -1;
}

/* A finite float, the whole string. */
static int parse_float(const char *s, float *out)
{
    char *end;
    double v;
    errno = 0;
    v = strtod(s, &end);
    if (end == s || *end || errno == ERANGE || !isfinite(v) || fabs(v) > 3.0e38) return -1;
    *out = (float)v;
    return 0;
}

/* A decimal number of voxels, 0..WCAST_MAX_DIM, at *p (advanced). */
static int parse_count(const char **p, uint32_t *out)
{
    uint32_t v = 0;
    int digits = 0;
    while (**p >= '0' && **p <= '9') {
        v = v * 10u + (uint32_t)(**p - '0');
        (*p)++;
        if (v > WCAST_MAX_DIM) return -1;
        digits++;
    }
    if (!digits) return -1;
    *out = v;
    return 0;
}

int scene_parse_floats(const char *s, float *out, int n)
{
    int k;
    for (k = 0; k < n; k++) {
        char buf[64];
        const char *comma = strchr(s, ',');
        size_t len = comma ? (size_t)(comma - s) : strlen(s);
        if ((k < n - 1) != (comma != NULL) || len == 0 || len >= sizeof buf) return -1;
        memcpy(buf, s, len);
        buf[len] = '\0';
        if (parse_float(buf, &out[k])) return -1;
        s += len + (comma ? 1 : 0);
    }
    return 0;
}

int scene_parse_uints(const char *s, char sep, uint32_t *out, int n)
{
    int k;
    for (k = 0; k < n; k++) {
        uint64_t v = 0;
        int digits = 0;
        while (*s >= '0' && *s <= '9') {
            v = v * 10 + (uint64_t)(*s - '0');
            if (v > UINT32_MAX) return -1;
            s++;
            digits++;
        }
        if (!digits) return -1;
        out[k] = (uint32_t)v;
        if (k < n - 1) {
            if (*s != sep) return -1;
            s++;
        }
    }
    return *s ? -1 : 0;
}

int scene_parse_option(scene_settings *s, int argc, char **argv, int *i, char *msg,
                       size_t msg_size)
{
    const char *opt = argv[*i];
    const char *val = NULL;
    static const char *const with_value[] = {
        "--volume", "--dims", "--type", "--endian", "--spacing", "--wavelet", "--error-bound",
        "--rule", "--step", "--size", "--view", "--zoom", "--perspective", "--tf", "--threads",
        "--index", "--crop",
    };
    size_t k;
    int takes = 0;
    for (k = 0; k < sizeof with_value / sizeof *with_value; k++)
        if (strcmp(opt, with_value[k]) == 0) takes = 1;
    if (takes) {
        if (*i + 1 >= argc) return fail(msg, msg_size, "%s needs a value", opt);
        val = argv[++*i];
    }
    if (strcmp(opt, "--volume") == 0) {
        s->volume_path = val;
    } else if (strcmp(opt, "--dims") == 0) {
        if (scene_parse_uints(val, ',', s->hints.dims, 3) || !s->hints.dims[0] ||
            !s->hints.dims[1] || !s->hints.dims[2])
            return fail(msg, msg_size, "--dims: expected X,Y,Z (positive integers), got '%s'",
                        val);
        s->have_dims = 1;
    } else if (strcmp(opt, "--type") == 0) {
        s->hints.type = vio_parse_type(val);
        if (!s->hints.type)
            return fail(msg, msg_size,
                        "--type: expected uint8, int16, uint16 or float32, got '%s'", val);
        s->have_type = 1;
    } else if (strcmp(opt, "--endian") == 0) {
        if (strcmp(val, "little") == 0) s->hints.endian = VIO_ENDIAN_LITTLE;
        else if (strcmp(val, "big") == 0) s->hints.endian = VIO_ENDIAN_BIG;
        else return fail(msg, msg_size, "--endian: expected little or big, got '%s'", val);
        s->have_endian = 1;
    } else if (strcmp(opt, "--spacing") == 0) {
        if (scene_parse_floats(val, s->spacing, 3) || !(s->spacing[0] > 0) ||
            !(s->spacing[1] > 0) || !(s->spacing[2] > 0))
            return fail(msg, msg_size, "--spacing: expected SX,SY,SZ (positive), got '%s'",
                        val);
        s->have_spacing = 1;
    } else if (strcmp(opt, "--wavelet") == 0) {
        if (strcmp(val, "none") == 0) s->wavelet = WCAST_WAVELET_NONE;
        else if (strcmp(val, "haar") == 0) s->wavelet = WCAST_WAVELET_HAAR;
        else if (strcmp(val, "d4") == 0) s->wavelet = WCAST_WAVELET_D4;
        else if (strcmp(val, "bl33") == 0) s->wavelet = WCAST_WAVELET_BL33;
        else
            return fail(msg, msg_size, "--wavelet: expected none, haar, d4 or bl33, got '%s'",
                        val);
    } else if (strcmp(opt, "--error-bound") == 0) {
        if (parse_float(val, &s->error_bound) || s->error_bound < 0.0f)
            return fail(msg, msg_size, "--error-bound: expected a number >= 0, got '%s'",
                        val);
    } else if (strcmp(opt, "--rule") == 0) {
        if (strcmp(val, "full") == 0) s->rule = WCAST_RULE_FULL;
        else if (strcmp(val, "footprint") == 0) s->rule = WCAST_RULE_FOOTPRINT;
        else return fail(msg, msg_size, "--rule: expected full or footprint, got '%s'", val);
    } else if (strcmp(opt, "--no-guard") == 0) {
        s->guard = 0;
    } else if (strcmp(opt, "--skip-empty") == 0) {
        s->skip_empty = 1;
    } else if (strcmp(opt, "--skip-every-gap") == 0) {
        s->skip_empty = 2;
    } else if (strcmp(opt, "--no-skip-empty") == 0) {
        s->skip_empty = 0;
    } else if (strcmp(opt, "--step") == 0) {
        if (parse_float(val, &s->step) || !(s->step >= 1.0f / 64.0f) || !(s->step <= 16.0f))
            return fail(msg, msg_size, "--step: expected a number in [1/64, 16], got '%s'",
                        val);
    } else if (strcmp(opt, "--size") == 0) {
        uint32_t wh[2];
        if (scene_parse_uints(val, 'x', wh, 2) || wh[0] < 1 || wh[1] < 1 ||
            wh[0] > WCAST_MAX_IMAGE_DIM || wh[1] > WCAST_MAX_IMAGE_DIM)
            return fail(msg, msg_size, "--size: expected WxH, each 1..%u, got '%s'",
                        WCAST_MAX_IMAGE_DIM, val);
        s->width = wh[0];
        s->height = wh[1];
    } else if (strcmp(opt, "--view") == 0) {
        float v[2];
        if (scene_parse_floats(val, v, 2))
            return fail(msg, msg_size, "--view: expected AZ,EL in degrees, got '%s'", val);
        s->azimuth = v[0];
        s->elevation = v[1];
    } else if (strcmp(opt, "--zoom") == 0) {
        if (parse_float(val, &s->zoom) || !(s->zoom > 0.0f) || s->zoom > 1e6f)
            return fail(msg, msg_size, "--zoom: expected a number > 0, got '%s'", val);
    } else if (strcmp(opt, "--perspective") == 0) {
        if (parse_float(val, &s->fov) || !(s->fov > 0.0f) || !(s->fov < 180.0f))
            return fail(msg, msg_size,
                        "--perspective: expected a field of view in (0, 180) degrees, got "
                        "'%s'",
                        val);
    } else if (strcmp(opt, "--tf") == 0) {
        s->tf = val;
    } else if (strcmp(opt, "--crop") == 0) {
        const char *p = val;
        int a;
        for (a = 0; a < 3; a++) {
            if (parse_count(&p, &s->crop[a][0]) || *p++ != ':' ||
                parse_count(&p, &s->crop[a][1]) || s->crop[a][0] >= s->crop[a][1] ||
                *p != (a < 2 ? ',' : '\0'))
                return fail(msg, msg_size,
                            "--crop: expected X0:X1,Y0:Y1,Z0:Z1 with each start below its end, "
                            "got '%s'",
                            val);
            p++;
        }
        s->have_crop = 1;
    } else if (strcmp(opt, "--index") == 0) {
        if (!*val || strcmp(val, "-") == 0)
            return fail(msg, msg_size, "--index: expected a file name (it is read and written)");
        s->index_path = val;
    } else if (strcmp(opt, "--shading") == 0) {
        s->shading = 1;
    } else if (strcmp(opt, "--gradients") == 0) {
        s->gradients = 1;
    } else if (strcmp(opt, "--threads") == 0) {
        uint32_t n;
        if (scene_parse_uints(val, ',', &n, 1) || n < 1 || n > 256)
            return fail(msg, msg_size, "--threads: expected 1..256, got '%s'", val);
        s->threads = n;
    } else {
        return 0;
    }
    return 1;
}

/* The volume as messages name it. */
static const char *volume_name(const scene_settings *s)
{
    if (!s->volume_path) return "built-in volume";
    return strcmp(s->volume_path, "-") == 0 ? "standard input" : s->volume_path;
}

/* --dims, --type and --endian describe raw data: refused for a format
 * whose header says them. */
static int check_hints_for(const scene_settings *s, const char *fmt, char *msg, size_t msg_size)
{
    if (strcmp(fmt, "raw") != 0) {
        if (strcmp(fmt, "builtin") == 0) {
            if (s->have_type || s->have_endian)
                return fail(msg, msg_size,
                            "--type and --endian describe raw files; the built-in volume "
                            "is uint8");
            if (s->have_dims &&
                (s->hints.dims[0] != s->hints.dims[1] || s->hints.dims[0] != s->hints.dims[2] ||
                 s->hints.dims[0] < 4 || s->hints.dims[0] > 512))
                return fail(msg, msg_size,
                            "--dims without --volume sets the built-in volume's size: N,N,N "
                            "with N in 4..512");
        } else if (s->have_dims || s->have_type || s->have_endian) {
            return fail(msg, msg_size,
                        "%s: --dims, --type and --endian are for raw files; this is %s and "
                        "its header says them",
                        volume_name(s), fmt);
        }
    }
    return 0;
}

int scene_check_settings(const scene_settings *s, char *msg, size_t msg_size)
{
    if (s->index_path && s->wavelet == WCAST_WAVELET_NONE)
        return fail(msg, msg_size,
                    "--index: the uniform reference (--wavelet none) has no index to keep");
    /* (a stream is "raw" here: its content is known only once scene_load
     * reads it, and the check is made again then) */
    return check_hints_for(s, s->volume_path ? vio_detect_format(s->volume_path) : "builtin",
                           msg, msg_size);
}

/* ---- progress bar ---------------------------------------------------------- */

typedef struct progress_state {
    const char *label;
    double start;
    int drawn;
} progress_state;

/* Draws only once the work has taken 0.3 s, so short runs stay quiet. */
static int32_t progress_draw(void *user, float fraction)
{
    progress_state *p = user;
    double elapsed = scene_now_ms() - p->start;
    if (elapsed < 300.0 && fraction < 1.0f) return 0;
    if (elapsed < 300.0 && !p->drawn) return 0;
    {
        char bar[41];
        int filled = (int)(fraction * 40.0f + 0.5f), k;
        if (filled < 0) filled = 0;
        if (filled > 40) filled = 40;
        for (k = 0; k < 40; k++) bar[k] = k < filled ? '#' : '.';
        bar[40] = '\0';
        fprintf(stderr, "\r%-9s [%s] %3d%%", p->label, bar, (int)(fraction * 100.0f + 0.5f));
        fflush(stderr);
        p->drawn = 1;
    }
    return 0;
}

static void progress_end(progress_state *p)
{
    if (p->drawn) fputc('\n', stderr);
}

/* progress_draw where no one can cancel (the built-in volume, reading) */
static void progress_void(void *user, float fraction)
{
    (void)progress_draw(user, fraction);
}

/* ---- pipeline ---------------------------------------------------------------- */

double scene_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* The volume's samples as a wcast_volume (borrowed: sc->file keeps them). */
static int make_volume(scene *sc, const scene_settings *s, wcast_volume **out, char *msg,
                       size_t msg_size)
{
    wcast_volume_desc vd;
    wcast_error err;
    wcast_volume_desc_init(&vd);
    vd.sample_type = sc->file.type;
    memcpy(vd.dims, sc->file.dims, sizeof vd.dims);
    memcpy(vd.spacing, sc->file.spacing, sizeof vd.spacing);
    vd.samples = sc->file.data;
    vd.ownership = WCAST_BORROW;
    wcast_error_init(&err);
    if (wcast_volume_create(&vd, out, &err) != WCAST_OK)
        return fail(msg, msg_size, "%s: %s", volume_name(s), err.message);
    return 0;
}

/* --crop: keeps only the box of voxels, as if the file held just that;
 * *range gets the whole volume's value range, for the transfer function. */
static int crop_volume(scene *sc, const scene_settings *s, double range[2], char *msg,
                       size_t msg_size)
{
    static const char axis[3] = {'x', 'y', 'z'};
    const size_t ss = vio_type_size(sc->file.type);
    size_t nx, ny, nz, y, z;
    uint8_t *box;
    const uint8_t *from = sc->file.data;
    wcast_volume *whole;
    wcast_volume_info info;
    int a;
    for (a = 0; a < 3; a++)
        if (s->crop[a][1] > sc->file.dims[a])
            return fail(msg, msg_size,
                        "--crop: the %c range %u:%u goes past the volume's %u voxels", axis[a],
                        s->crop[a][0], s->crop[a][1], sc->file.dims[a]);
    if (make_volume(sc, s, &whole, msg, msg_size)) return -1;
    wcast_volume_info_init(&info);
    wcast_volume_get_info(whole, &info, NULL);
    wcast_volume_destroy(whole);
    range[0] = info.min_value;
    range[1] = info.max_value;
    nx = s->crop[0][1] - s->crop[0][0];
    ny = s->crop[1][1] - s->crop[1][0];
    nz = s->crop[2][1] - s->crop[2][0];
    box = malloc(nx * ny * nz * ss); /* (at most the whole volume's size) */
    if (!box) return fail(msg, msg_size, "out of memory for the cropped volume");
    for (z = 0; z < nz; z++)
        for (y = 0; y < ny; y++) {
            size_t src = s->crop[0][0] +
                         (size_t)sc->file.dims[0] *
                             (s->crop[1][0] + y + (size_t)sc->file.dims[1] * (s->crop[2][0] + z));
            memcpy(box + (y + ny * z) * nx * ss, from + src * ss, nx * ss);
        }
    free(sc->file.data);
    sc->file.data = box;
    sc->file.bytes = nx * ny * nz * ss;
    sc->file.dims[0] = (uint32_t)nx;
    sc->file.dims[1] = (uint32_t)ny;
    sc->file.dims[2] = (uint32_t)nz;
    return 0;
}

int scene_load(scene *sc, const scene_settings *s, char *msg, size_t msg_size)
{
    double t0 = scene_now_ms(), tf_range[2] = {0.0, 0.0};
    memset(sc, 0, sizeof *sc);
    sc->progress = isatty(2);
    if (s->volume_path) {
        vio_hints hints = s->hints;
        progress_state ps = {"reading", 0.0, 0};
        int got;
        ps.start = scene_now_ms();
        if (sc->progress) {
            hints.progress = progress_void;
            hints.progress_user = &ps;
        }
        got = vio_read(s->volume_path, &hints, &sc->file, msg, msg_size);
        progress_end(&ps);
        if (got) return -1;
        sc->format = sc->file.format;
        if (check_hints_for(s, sc->format, msg, msg_size)) {
            vio_free(&sc->file);
            return -1;
        }
    } else {
        uint32_t n = s->have_dims ? s->hints.dims[0] : WCAST_BUILTIN_SIZE;
        size_t bytes = (size_t)n * n * n;
        long cores = sysconf(_SC_NPROCESSORS_ONLN);
        uint32_t threads = s->threads ? s->threads : cores > 0 ? (uint32_t)cores : 1u;
        progress_state ps = {"volume", 0.0, 0};
        int made;
        ps.start = scene_now_ms();
        sc->file.data = malloc(bytes);
        if (!sc->file.data) return fail(msg, msg_size, "out of memory for the built-in volume");
        /* (512^3 takes about 6 s on the 2-core VM: worth a bar) */
        made = wcast_builtin_protein_threads(n, sc->file.data, threads,
                                             sc->progress ? progress_void : NULL, &ps);
        progress_end(&ps);
        if (!made) {
            free(sc->file.data);
            sc->file.data = NULL;
            return fail(msg, msg_size, "built-in volume: bad size %u", n);
        }
        sc->file.bytes = bytes;
        sc->file.dims[0] = sc->file.dims[1] = sc->file.dims[2] = n;
        sc->file.type = WCAST_SAMPLE_UINT8;
        sc->file.spacing[0] = sc->file.spacing[1] = sc->file.spacing[2] = 1.0f;
        sc->format = "builtin";
    }
    if (s->have_spacing) memcpy(sc->file.spacing, s->spacing, sizeof s->spacing);
    if (s->have_crop && crop_volume(sc, s, tf_range, msg, msg_size)) {
        scene_free(sc);
        return -1;
    }
    if (make_volume(sc, s, &sc->volume, msg, msg_size)) {
        scene_free(sc);
        return -1;
    }
    wcast_volume_info_init(&sc->info);
    wcast_volume_get_info(sc->volume, &sc->info, NULL);
    if (!s->have_crop) {
        tf_range[0] = sc->info.min_value;
        tf_range[1] = sc->info.max_value;
    }
    memcpy(sc->tf_range, tf_range, sizeof tf_range);
    if (tf_load(s->tf, tf_range[0], tf_range[1], &sc->tf, &sc->tf_count, msg, msg_size)) {
        scene_free(sc);
        return -1;
    }
    sc->load_ms = scene_now_ms() - t0;
    sc->built_wavelet = UINT32_MAX; /* nothing built yet */
    return 0;
}

uint32_t scene_analysis_levels(const uint32_t dims[3])
{
    uint32_t m = dims[0], levels = 0;
    if (dims[1] < m) m = dims[1];
    if (dims[2] < m) m = dims[2];
    while (levels < 15 && (m >> (levels + 1)) != 0) levels++;
    return levels;
}

uint32_t scene_level_scale(const scene *sc)
{
    uint32_t levels = sc->index ? scene_analysis_levels(sc->info.dims) : 1u;
    return levels ? levels : 1u;
}

/* Takes the new index: the renderer points at the old one, so it goes too. */
static void scene_set_index(scene *sc, const scene_settings *s, wcast_index *idx, double ms)
{
    wcast_renderer_destroy(sc->renderer);
    sc->renderer = NULL;
    wcast_index_destroy(sc->index);
    sc->index = idx;
    sc->index_ms = ms;
    sc->index_wavelet = s->wavelet;
    sc->built_error_bound = s->error_bound;
    sc->built_rule = s->rule;
    sc->built_guard = s->guard;
    sc->built_index_step = s->step;
}

enum { INDEX_FILE_ERROR = -1, INDEX_FILE_ABSENT, INDEX_FILE_LOADED, INDEX_FILE_STALE };

/* --index, before the first build: LOADED if the file held this volume's
 * index for these settings (now sc->index); ABSENT or STALE (an index for
 * another volume or other settings, the note says which) if it must be
 * built; ERROR if the file cannot be used at all. */
static int scene_load_index(scene *sc, const scene_settings *s, char *msg, size_t msg_size)
{
    const char *path = s->index_path;
    wcast_error err;
    wcast_index *idx;
    wcast_index_info ii;
    double t0 = scene_now_ms();
    wcast_status st;
    struct stat sb;
    wcast_error_init(&err);
    if (stat(path, &sb) != 0) {
        if (errno != ENOENT)
            return fail(msg, msg_size, "--index %s: %s", path, strerror(errno));
        return INDEX_FILE_ABSENT;
    }
    if (!S_ISREG(sb.st_mode))
        return fail(msg, msg_size, "--index %s: %s", path,
                    S_ISDIR(sb.st_mode) ? "is a directory"
                                        : "not a regular file (it is read and written)");
    st = wcast_index_load(sc->volume, path, NULL, &idx, &err);
    if (st == WCAST_ERR_MISMATCH) {
        /* ("PATH was built for another volume (fingerprints)") */
        snprintf(sc->index_file_note, sizeof sc->index_file_note, "%s", err.message);
        return INDEX_FILE_STALE;
    }
    if (st == WCAST_ERR_FORMAT)
        return fail(msg, msg_size, "--index: %s; not overwriting it (remove it to build a new one)",
                    err.message);
    if (st != WCAST_OK) return fail(msg, msg_size, "--index: %s", err.message);
    wcast_index_info_init(&ii);
    if (wcast_index_get_info(idx, &ii, &err) != WCAST_OK) {
        wcast_index_destroy(idx);
        return fail(msg, msg_size, "--index %s: %s", path, err.message);
    }
    if (ii.wavelet != s->wavelet || ii.error_bound != s->error_bound || ii.rule != s->rule ||
        ii.guard != s->guard || ii.guard_step_voxels != s->step) {
        snprintf(sc->index_file_note, sizeof sc->index_file_note,
                 "%s held an index for other settings (%s E=%g rule %s%s, step %g)", path,
                 scene_wavelet_name(ii.wavelet), (double)ii.error_bound,
                 ii.rule == WCAST_RULE_FULL ? "full" : "footprint", ii.guard ? "" : " no guard",
                 (double)ii.guard_step_voxels);
        wcast_index_destroy(idx);
        return INDEX_FILE_STALE;
    }
    scene_set_index(sc, s, idx, scene_now_ms() - t0);
    snprintf(sc->index_file_note, sizeof sc->index_file_note, "index loaded from %s", path);
    sc->index_file_action = "loaded";
    return INDEX_FILE_LOADED;
}

int scene_build(scene *sc, const scene_settings *s, char *msg, size_t msg_size)
{
    wcast_error err;
    int uniform = s->wavelet == WCAST_WAVELET_NONE || s->uniform;
    int new_index = 0, need_index;
    int save_index = 0; /* --index: 1 save the index built below there, 2 replacing one */
    wcast_error_init(&err);
    need_index = s->wavelet != WCAST_WAVELET_NONE &&
                 (sc->index == NULL || sc->index_wavelet != s->wavelet ||
                  sc->built_error_bound != s->error_bound || sc->built_rule != s->rule ||
                  sc->built_guard != s->guard || sc->built_index_step != s->step);
    /* --index: only the first index comes from (or goes to) the file */
    if (need_index && s->index_path && !sc->index_file_tried) {
        int got = scene_load_index(sc, s, msg, msg_size);
        sc->index_file_tried = 1;
        if (got == INDEX_FILE_ERROR) return -1;
        if (got == INDEX_FILE_LOADED) {
            need_index = 0;
            new_index = 1;
        } else {
            save_index = got == INDEX_FILE_STALE ? 2 : 1;
        }
    }
    /* The analysis depends on the wavelet only. */
    if (need_index && (sc->analysis == NULL || sc->built_wavelet != s->wavelet)) {
        wcast_analysis_options ao;
        progress_state ps = {"analysis", 0.0, 0};
        double t0 = scene_now_ms();
        wcast_analysis *an;
        ps.start = t0;
        wcast_analysis_options_init(&ao);
        ao.wavelet = s->wavelet;
        if (sc->progress) {
            ao.progress = progress_draw;
            ao.progress_user = &ps;
        }
        if (wcast_analysis_create(sc->volume, &ao, &an, &err) != WCAST_OK) {
            progress_end(&ps);
            return fail(msg, msg_size, "analysis: %s", err.message);
        }
        progress_end(&ps);
        wcast_analysis_destroy(sc->analysis);
        sc->analysis = an;
        sc->analysis_ms = scene_now_ms() - t0;
        sc->built_wavelet = s->wavelet;
    }
    if (need_index) {
        wcast_index_options io;
        progress_state ps = {"index", 0.0, 0};
        double t0 = scene_now_ms();
        wcast_index *idx;
        ps.start = t0;
        wcast_index_options_init(&io);
        io.error_bound = s->error_bound;
        io.rule = s->rule;
        io.guard = s->guard;
        io.guard_step_voxels = s->step;
        if (sc->progress) {
            io.progress = progress_draw;
            io.progress_user = &ps;
        }
        if (wcast_index_create(sc->analysis, &io, &idx, &err) != WCAST_OK) {
            progress_end(&ps);
            return fail(msg, msg_size, "index: %s", err.message);
        }
        progress_end(&ps);
        scene_set_index(sc, s, idx, scene_now_ms() - t0);
        new_index = 1;
        if (save_index) {
            int replacing = save_index == 2;
            if (wcast_index_save(idx, s->index_path, &err) != WCAST_OK)
                return fail(msg, msg_size, "--index: %s", err.message);
            sc->index_file_action = replacing ? "replaced" : "saved";
            if (replacing) {
                size_t n = strlen(sc->index_file_note);
                snprintf(sc->index_file_note + n, sizeof sc->index_file_note - n,
                         "; rebuilt and saved there");
            } else {
                snprintf(sc->index_file_note, sizeof sc->index_file_note, "index saved to %s",
                         s->index_path);
            }
        }
    }
    /* the renderer's shading: 2 computes the gradients once */
    const uint32_t shading = s->shading ? (s->gradients ? 2u : 1u) : 0u;
    if (new_index || sc->renderer == NULL || sc->built_uniform != (uint32_t)uniform ||
        sc->built_shading != shading || sc->built_skip != s->skip_empty ||
        sc->built_step != s->step) {
        wcast_render_options ro;
        wcast_renderer *r;
        wcast_render_options_init(&ro);
        ro.mode = uniform ? WCAST_MODE_UNIFORM : WCAST_MODE_ADAPTIVE;
        ro.step_voxels = s->step;
        ro.tf_points = sc->tf;
        ro.tf_point_count = sc->tf_count;
        ro.skip_empty = s->skip_empty;
        ro.shading = shading;
        if (wcast_renderer_create(sc->volume, uniform ? NULL : sc->index, &ro, &r, &err) !=
            WCAST_OK)
            return fail(msg, msg_size, "renderer: %s", err.message);
        wcast_renderer_destroy(sc->renderer);
        sc->renderer = r;
        sc->built_uniform = (uint32_t)uniform;
        sc->built_shading = shading;
        sc->built_skip = s->skip_empty;
        sc->built_step = s->step;
    }
    return 0;
}

int scene_render(const scene *sc, const scene_settings *s, float az_offset, uint32_t w,
                 uint32_t h, uint8_t *rgba, uint32_t *samples, float *mean_level,
                 wcast_counters *counters, double *ms, char *msg, size_t msg_size)
{
    wcast_camera cam;
    wcast_frame fr;
    wcast_image_options opts;
    wcast_error err;
    progress_state ps = {"render", 0.0, 0};
    double t0;
    wcast_status st;
    wcast_error_init(&err);
    if (wcast_camera_orbit(sc->volume, s->azimuth + az_offset, s->elevation, s->zoom, s->fov,
                           &cam, &err) != WCAST_OK)
        return fail(msg, msg_size, "camera: %s", err.message);
    wcast_frame_init(&fr, w, h, rgba);
    fr.samples = samples;
    fr.mean_level = mean_level;
    wcast_image_options_init(&opts);
    opts.threads = s->threads;
    /* Long renders (big images) get a progress bar on a terminal. */
    if (sc->progress && (uint64_t)w * h >= 1024u * 1024u) {
        opts.progress = progress_draw;
        opts.progress_user = &ps;
    }
    t0 = scene_now_ms();
    ps.start = t0;
    st = wcast_render_image(sc->renderer, &cam, &fr, &opts, counters, &err);
    if (ms) *ms = scene_now_ms() - t0;
    progress_end(&ps);
    if (st != WCAST_OK) return fail(msg, msg_size, "render: %s", err.message);
    return 0;
}

void scene_free(scene *sc)
{
    wcast_renderer_destroy(sc->renderer);
    wcast_index_destroy(sc->index);
    wcast_analysis_destroy(sc->analysis);
    wcast_volume_destroy(sc->volume);
    free(sc->tf);
    vio_free(&sc->file);
    memset(sc, 0, sizeof *sc);
}

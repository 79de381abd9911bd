/*
 * wavecast_frames.c -- the wavecast half of the VTK comparison (bench/vtk).
 *
 *   wavecast_frames SCENE          render the scene's orbit in every mode, print
 *                                  one "result" line per mode, dump frames
 *   wavecast_frames --builtin N OUT  write the built-in protein volume (N^3 uint8)
 *
 * SCENE is the plain-text file bench/vtk/scene.py writes (volume, image size,
 * step, transfer function, cameras), so VTK and wavecast draw from the same
 * numbers. Each mode renders one warm-up frame, then every camera, timing
 * wcast_render_image alone (monotonic clock); set-up (analysis, index,
 * renderer) is timed separately, as VTK's warm-up frame is not counted either.
 *
 * Modes (all with the scene's thread count):
 *   reference      uniform step d, no skipping: the image every other mode is
 *                  measured against (MSE); renders only the dumped frames
 *   uniform_skip   uniform + empty-space skipping (lossless)
 *   adaptive_e0    D4 index at E = 0 with the guard, + skipping
 *   d4_e10         D4 index at E = 10 with the guard, + skipping
 *   d4_e10_fp      the same with the footprint rule instead of the default
 *                  (full): issue 5 names no rule, so the report shows both
 *
 * Output lines: "result MODE median_ms min_ms setup_ms samples_per_frame
 * cpu_median_ms frames_timed" (CPU time of all threads per frame) and
 * "dump MODE FRAME PATH" for each frame written as raw RGBA8 (row 0 at the
 * top); a mode that fails prints "failed MODE what: message" and the others
 * still run. Exit status 0 when every mode ran, else 1.
 */
#define _POSIX_C_SOURCE 200809L

#include "builtin.h"
#include "wavecast.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_FRAMES 1000
#define MAX_DUMPS 16
#define LINE_MAX_LEN 4096

typedef struct scene {
    char volume_path[LINE_MAX_LEN];
    uint32_t dims[3];
    float spacing[3];
    uint32_t width, height;
    float step_voxels, unit_distance;
    float background[4];
    uint32_t shading, threads;
    wcast_tf_point tf[WCAST_MAX_TF_POINTS];
    uint32_t tf_count;
    wcast_camera cams[MAX_FRAMES];
    uint32_t frame_count;
    uint32_t dump_frame[MAX_DUMPS];
    char dump_prefix[LINE_MAX_LEN];
    uint32_t dump_count;
} scene;

typedef struct mode_spec {
    const char *name;
    uint32_t mode;        /* WCAST_MODE_* */
    uint32_t skip_empty;
    float error_bound;    /* adaptive only */
    uint32_t rule;        /* adaptive only: WCAST_RULE_* */
    int dumped_only;      /* 1: render only the frames to dump (saves time) */
} mode_spec;

/* The reference is only needed for its images (the other modes' MSE), so it
 * renders just the dumped frames; its time is the median of those. */
static const mode_spec MODES[] = {
    {"reference", WCAST_MODE_UNIFORM, 0, 0.0f, WCAST_RULE_FULL, 1},
    {"uniform_skip", WCAST_MODE_UNIFORM, 1, 0.0f, WCAST_RULE_FULL, 0},
    {"adaptive_e0", WCAST_MODE_ADAPTIVE, 1, 0.0f, WCAST_RULE_FULL, 0},
    {"d4_e10", WCAST_MODE_ADAPTIVE, 1, 10.0f, WCAST_RULE_FULL, 0},
    {"d4_e10_fp", WCAST_MODE_ADAPTIVE, 1, 10.0f, WCAST_RULE_FOOTPRINT, 0},
};
#define MODE_COUNT (sizeof MODES / sizeof MODES[0])

static double clock_ms(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static double now_ms(void) { return clock_ms(CLOCK_MONOTONIC); }

/* CPU time of all the process' threads: on a shared machine it counts only
 * our own work, so it is a cross-check on the wall times. */
static double cpu_ms(void) { return clock_ms(CLOCK_PROCESS_CPUTIME_ID); }

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, uint32_t n)
{
    qsort(v, n, sizeof *v, compare_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static int fail(const char *what, const wcast_error *err)
{
    fprintf(stderr, "wavecast_frames: %s: %s (%s)\n", what, err->message,
            wcast_status_string(err->status));
    return 1;
}

/* A mode that cannot run is reported on stdout and the others still run. */
static int mode_failed(const char *mode, const char *what, const wcast_error *err)
{
    printf("failed %s %s: %s (%s)\n", mode, what, err->message, wcast_status_string(err->status));
    fflush(stdout);
    return 1;
}

/* Parses the scene file; returns 0 and prints why on failure. */
static int read_scene(const char *path, scene *s)
{
    char line[LINE_MAX_LEN];
    FILE *f = fopen(path, "r");
    uint32_t tf_left = 0;
    int ok = 1;
    if (!f) {
        fprintf(stderr, "wavecast_frames: %s: %s\n", path, strerror(errno));
        return 0;
    }
    memset(s, 0, sizeof *s);
    s->step_voxels = 0.5f;
    s->unit_distance = 1.0f;
    s->background[3] = 1.0f;
    s->threads = 1;
    while (ok && fgets(line, sizeof line, f)) {
        char word[32];
        int used = 0;
        if (tf_left) {
            wcast_tf_point *p = &s->tf[s->tf_count];
            ok = sscanf(line, "%f %f %f %f %f", &p->value, &p->r, &p->g, &p->b, &p->opacity) == 5;
            s->tf_count++;
            tf_left--;
            continue;
        }
        if (sscanf(line, "%31s%n", word, &used) != 1) continue;
        if (!strcmp(word, "volume")) {
            ok = sscanf(line + used, "%4095s %u %u %u %f %f %f", s->volume_path, &s->dims[0],
                        &s->dims[1], &s->dims[2], &s->spacing[0], &s->spacing[1],
                        &s->spacing[2]) == 7;
        } else if (!strcmp(word, "size")) {
            ok = sscanf(line + used, "%u %u", &s->width, &s->height) == 2;
        } else if (!strcmp(word, "step")) {
            ok = sscanf(line + used, "%f", &s->step_voxels) == 1;
        } else if (!strcmp(word, "unit")) {
            ok = sscanf(line + used, "%f", &s->unit_distance) == 1;
        } else if (!strcmp(word, "background")) {
            ok = sscanf(line + used, "%f %f %f %f", &s->background[0], &s->background[1],
                        &s->background[2], &s->background[3]) == 4;
        } else if (!strcmp(word, "shading")) {
            ok = sscanf(line + used, "%u", &s->shading) == 1;
        } else if (!strcmp(word, "threads")) {
            ok = sscanf(line + used, "%u", &s->threads) == 1;
        } else if (!strcmp(word, "tf")) {
            ok = sscanf(line + used, "%u", &tf_left) == 1 && tf_left >= 1 &&
                 tf_left <= WCAST_MAX_TF_POINTS && s->tf_count == 0;
        } else if (!strcmp(word, "frames")) {
            uint32_t n;
            ok = sscanf(line + used, "%u", &n) == 1 && n >= 1 && n <= MAX_FRAMES;
        } else if (!strcmp(word, "camera")) {
            wcast_camera *c = &s->cams[s->frame_count];
            ok = s->frame_count < MAX_FRAMES;
            if (ok) {
                wcast_camera_init(c);
                c->projection = WCAST_PROJECTION_ORTHOGRAPHIC;
                ok = sscanf(line + used, "%f %f %f %f %f %f %f %f %f %f", &c->eye[0],
                            &c->eye[1], &c->eye[2], &c->target[0], &c->target[1],
                            &c->target[2], &c->up[0], &c->up[1], &c->up[2],
                            &c->ortho_height) == 10;
                s->frame_count++;
            }
        } else if (!strcmp(word, "dump")) {
            ok = s->dump_count < MAX_DUMPS &&
                 sscanf(line + used, "%u %4095s", &s->dump_frame[s->dump_count],
                        s->dump_prefix) == 2;
            s->dump_count++;
        } else {
            ok = 0;
        }
        if (!ok) fprintf(stderr, "wavecast_frames: %s: cannot read line: %s", path, line);
    }
    fclose(f);
    if (ok && (tf_left || !s->tf_count || !s->frame_count || !s->width || !s->height ||
               !s->dims[0] || !s->volume_path[0])) {
        fprintf(stderr, "wavecast_frames: %s: incomplete scene\n", path);
        ok = 0;
    }
    return ok;
}

/* Reads a headerless uint8 raw file of exactly `bytes` bytes. */
static uint8_t *read_raw(const char *path, size_t bytes)
{
    FILE *f = fopen(path, "rb");
    uint8_t *buf;
    if (!f) {
        fprintf(stderr, "wavecast_frames: %s: %s\n", path, strerror(errno));
        return NULL;
    }
    buf = (uint8_t *)malloc(bytes ? bytes : 1);
    if (!buf || fread(buf, 1, bytes, f) != bytes || fgetc(f) != EOF) {
        fprintf(stderr, "wavecast_frames: %s: not %lu bytes of uint8 samples\n", path,
                (unsigned long)bytes);
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    return buf;
}

static int write_file(const char *path, const void *data, size_t bytes)
{
    FILE *f = fopen(path, "wb");
    int ok = f && fwrite(data, 1, bytes, f) == bytes;
    if (f && fclose(f) != 0) ok = 0;
    if (!ok) fprintf(stderr, "wavecast_frames: cannot write %s\n", path);
    return ok;
}

static int write_builtin(const char *size_arg, const char *path)
{
    char *end;
    unsigned long n = strtoul(size_arg, &end, 10);
    uint8_t *buf;
    int ok;
    if (*end || n < 4 || n > 512) {
        fprintf(stderr, "wavecast_frames: --builtin N: N must be 4..512, not %s\n", size_arg);
        return 1;
    }
    buf = (uint8_t *)malloc((size_t)n * n * n);
    if (!buf) {
        fprintf(stderr, "wavecast_frames: out of memory for %lu^3\n", n);
        return 1;
    }
    ok = wcast_builtin_protein((uint32_t)n, buf) && write_file(path, buf, (size_t)n * n * n);
    free(buf);
    return ok ? 0 : 1;
}

/* Renders every camera in one mode; prints its result line. */
static int run_mode(const scene *s, const wcast_volume *vol, const wcast_analysis *an,
                    const mode_spec *m, uint8_t *pixels, double *times, double *cpu_times)
{
    wcast_error err;
    wcast_index *idx = NULL;
    wcast_renderer *r = NULL;
    wcast_render_options ro;
    wcast_image_options io;
    wcast_frame fr;
    wcast_counters c;
    double t0, setup_ms, samples = 0.0, min_ms;
    uint32_t f, d, timed = 0;
    int rc = 1;
    const size_t image_bytes = (size_t)s->width * s->height * 4;

    wcast_error_init(&err);
    t0 = now_ms();
    if (m->mode == WCAST_MODE_ADAPTIVE) {
        wcast_index_options xo;
        wcast_index_options_init(&xo);
        xo.error_bound = m->error_bound;
        xo.rule = m->rule;
        xo.guard_step_voxels = s->step_voxels;
        if (wcast_index_create(an, &xo, &idx, &err) != WCAST_OK)
            return mode_failed(m->name, "index", &err);
    }
    wcast_render_options_init(&ro);
    ro.mode = m->mode;
    ro.step_voxels = s->step_voxels;
    ro.tf_points = s->tf;
    ro.tf_point_count = s->tf_count;
    ro.opacity_unit_distance = s->unit_distance;
    ro.skip_empty = m->skip_empty;
    ro.shading = s->shading;
    memcpy(ro.background, s->background, sizeof ro.background);
    if (wcast_renderer_create(vol, idx, &ro, &r, &err) != WCAST_OK) {
        rc = mode_failed(m->name, "renderer", &err);
        goto done;
    }
    setup_ms = now_ms() - t0;

    wcast_image_options_init(&io);
    io.threads = s->threads;
    wcast_frame_init(&fr, s->width, s->height, pixels);
    wcast_counters_init(&c);
    /* Warm-up (not timed): first touch of the pixels and the tables. */
    if (wcast_render_image(r, &s->cams[0], &fr, &io, &c, &err) != WCAST_OK) {
        rc = mode_failed(m->name, "render", &err);
        goto done;
    }
    for (f = 0; f < s->frame_count; f++) {
        double start, cpu_start;
        int dumped = 0;
        for (d = 0; d < s->dump_count; d++) dumped |= s->dump_frame[d] == f;
        if (m->dumped_only && !dumped) continue;
        start = now_ms();
        cpu_start = cpu_ms();
        /* Timed without counters, as an application renders (VTK counts
         * nothing either); the samples come from the same frame again,
         * untimed. */
        if (wcast_render_image(r, &s->cams[f], &fr, &io, NULL, &err) != WCAST_OK) {
            rc = mode_failed(m->name, "render", &err);
            goto done;
        }
        times[timed] = now_ms() - start;
        cpu_times[timed] = cpu_ms() - cpu_start;
        timed++;
        if (wcast_render_image(r, &s->cams[f], &fr, &io, &c, &err) != WCAST_OK) {
            rc = mode_failed(m->name, "render", &err);
            goto done;
        }
        samples += (double)c.samples;
        for (d = 0; d < s->dump_count; d++) {
            char path[LINE_MAX_LEN + 64];
            if (s->dump_frame[d] != f) continue;
            snprintf(path, sizeof path, "%s_%s_%u.rgba", s->dump_prefix, m->name, (unsigned)f);
            if (!write_file(path, pixels, image_bytes)) goto done;
            printf("dump %s %u %s\n", m->name, (unsigned)f, path);
        }
    }
    if (!timed) {
        printf("failed %s: no frame to render (no dump frame in the scene)\n", m->name);
        goto done;
    }
    min_ms = times[0];
    for (f = 1; f < timed; f++)
        if (times[f] < min_ms) min_ms = times[f];
    printf("result %s %.3f %.3f %.3f %.0f %.3f %u\n", m->name, median(times, timed), min_ms,
           setup_ms, samples / timed, median(cpu_times, timed), (unsigned)timed);
    fflush(stdout);
    rc = 0;
done:
    wcast_renderer_destroy(r);
    wcast_index_destroy(idx);
    return rc;
}

int main(int argc, char **argv)
{
    static scene s;
    wcast_error err;
    wcast_volume_desc vd;
    wcast_volume *vol = NULL;
    wcast_analysis *an = NULL;
    wcast_analysis_options ao;
    uint8_t *samples = NULL, *pixels = NULL;
    double *times = NULL, *cpu_times = NULL, t0;
    size_t voxels;
    unsigned i;
    int rc = 1;

    if (argc == 4 && !strcmp(argv[1], "--builtin")) return write_builtin(argv[2], argv[3]);
    if (argc != 2) {
        fprintf(stderr, "usage: %s SCENE | %s --builtin N OUT.raw\n", argv[0], argv[0]);
        return 2;
    }
    if (!read_scene(argv[1], &s)) return 1;
    voxels = (size_t)s.dims[0] * s.dims[1] * s.dims[2];
    samples = read_raw(s.volume_path, voxels);
    pixels = (uint8_t *)calloc((size_t)s.width * s.height, 4);
    times = (double *)calloc(s.frame_count, sizeof *times);
    cpu_times = (double *)calloc(s.frame_count, sizeof *cpu_times);
    if (!samples || !pixels || !times || !cpu_times) goto done;

    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.sample_type = WCAST_SAMPLE_UINT8;
    memcpy(vd.dims, s.dims, sizeof vd.dims);
    memcpy(vd.spacing, s.spacing, sizeof vd.spacing);
    vd.samples = samples;
    vd.ownership = WCAST_BORROW;
    if (wcast_volume_create(&vd, &vol, &err) != WCAST_OK) {
        rc = fail("volume", &err);
        goto done;
    }
    wcast_analysis_options_init(&ao);
    ao.wavelet = WCAST_WAVELET_D4;
    t0 = now_ms();
    if (wcast_analysis_create(vol, &ao, &an, &err) != WCAST_OK) {
        rc = fail("analysis", &err);
        goto done;
    }
    printf("analysis_ms %.3f\n", now_ms() - t0);
    printf("version %s\n", wcast_version_string());
    rc = 0;
    for (i = 0; i < MODE_COUNT; i++)
        if (run_mode(&s, vol, an, &MODES[i], pixels, times, cpu_times)) rc = 1;
done:
    wcast_analysis_destroy(an);
    wcast_volume_destroy(vol);
    free(samples);
    free(pixels);
    free(times);
    free(cpu_times);
    return rc;
}

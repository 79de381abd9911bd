/*
 * paper_bench.c -- reproduces the paper's Table 1 (time), Table 2 (MSE) and
 * Fig. 4 with wavecast, and sets them against two simpler methods at the
 * same sample count. `make bench` runs it; `paper_bench --help` lists the
 * options.
 *
 * What is measured, per dataset and image size:
 *  - the uniform reference (step d = 0.5 voxel, no index, no skipping) and a
 *    converged render (uniform, d/4);
 *  - every wavelet x rule x skipping x E: samples, time as a ratio to the
 *    reference timed in the same run (pairs interleaved, median of the
 *    per-pair ratios), MSE/PSNR against the reference and the converged
 *    render, transform and re-threshold times;
 *  - for each of those, uniform sampling and empty-space skipping alone with
 *    a larger step found by bracketed bisection on step_voxels so their
 *    samples match within 1 %.
 * Every setting below (view, transfer function, d, early termination,
 * shading off) is fixed here, before measuring, and is the same for every
 * method.
 */
#define _POSIX_C_SOURCE 200809L

#include "wavecast.h"
#include "builtin.h"
#include "font.h"
#include "bench_png.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef BENCH_CFLAGS
#define BENCH_CFLAGS "(not recorded)"
#endif

/* ---- Fixed settings ----------------------------------------------------- */

#define BASE_STEP 0.5f        /* d, voxels; also the index guard's step */
#define CONVERGED_STEP 0.125f /* d/4: the "converged" render */
#define AZIMUTH 30.0f
#define ELEVATION 20.0f
#define EARLY_TERMINATION 0.99f
#define MATCH_TOLERANCE 0.01 /* baselines' samples within 1 % of the target */
#define MAX_ERRORS 32
#define MAX_SIZES 4
#define MAX_DATASETS 2
#define DIFF_GAIN 4 /* |difference| x 4 in Fig. 4, as asked by the issue */

/* The project's potential preset (the demo's, chosen before any benchmark
 * ran): transparent below 20, a faint blue halo, green and orange shells, a
 * red core. Opacity per voxel of thickness. */
static const wcast_tf_point potential_tf[] = {
    {0.0f, 0.0f, 0.0f, 0.0f, 0.0f},    {20.0f, 0.1f, 0.2f, 0.9f, 0.0f},
    {40.0f, 0.2f, 0.4f, 1.0f, 0.02f},  {80.0f, 0.2f, 0.9f, 0.3f, 0.08f},
    {140.0f, 1.0f, 0.6f, 0.1f, 0.25f}, {255.0f, 1.0f, 0.1f, 0.05f, 0.9f},
};

/* Marschner-Lobb: a tent around the classic iso-level 0.5 (128), so the
 * rippled surface is what is seen. */
static const wcast_tf_point ml_tf[] = {
    {0.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {80.0f, 0.2f, 0.4f, 1.0f, 0.0f},
    {128.0f, 1.0f, 0.9f, 0.6f, 0.5f},
    {176.0f, 1.0f, 0.3f, 0.1f, 0.0f},
    {255.0f, 1.0f, 0.3f, 0.1f, 0.0f},
};

static const uint32_t wavelets[3] = {WCAST_WAVELET_HAAR, WCAST_WAVELET_D4, WCAST_WAVELET_BL33};
static const char *const wavelet_names[4] = {"none", "Haar", "D4", "BL33"};
static const char *const rule_names[2] = {"full", "footprint"};

/* The paper (SGI O2, 150x150, neghip): Table 1 seconds, Table 2 MSE, per E
 * in {0, 1, 3, 5, 10} and wavelet Haar, D4, BL33. */
static const float paper_E[5] = {0.0f, 1.0f, 3.0f, 5.0f, 10.0f};
static const double paper_ref_seconds = 9.58;
static const double paper_seconds[5][3] = {
    {6.90, 8.16, 10.28}, {5.20, 4.27, 3.80}, {3.94, 3.22, 2.33}, {3.23, 2.69, 1.72},
    {2.26, 2.19, 1.44}};
static const double paper_mse[5][3] = {
    {0.044, 0.027, 0.026}, {0.054, 2.140, 4.055}, {0.153, 6.651, 8.872},
    {0.365, 8.541, 11.30}, {1.760, 11.071, 10.91}};

/* ---- Small helpers -------------------------------------------------------- */

static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("paper_bench: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(1);
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) die("out of memory (%zu bytes)", n);
    return p;
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* CPU time of the whole process (all threads): unlike wall time it does not
 * count the time the scheduler gives to other processes on a shared box. */
static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median of n values (sorts them). */
static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static double psnr_of(double mse)
{
    return mse > 0.0 ? 10.0 * log10(255.0 * 255.0 / mse) : INFINITY;
}

/* MSE over the R, G, B channels (0..255) and the largest channel difference.
 * Alpha is left out: over the opaque background it is 255 everywhere. */
static void compare_images(const uint8_t *a, const uint8_t *b, size_t pixels, double *mse,
                           int *maxdiff)
{
    size_t i;
    int c, worst = 0;
    double sum = 0.0;
    for (i = 0; i < pixels; i++)
        for (c = 0; c < 3; c++) {
            int d = (int)a[4 * i + c] - (int)b[4 * i + c];
            if (d < 0) d = -d;
            if (d > worst) worst = d;
            sum += (double)d * d;
        }
    *mse = sum / (3.0 * (double)pixels);
    *maxdiff = worst;
}

/* ---- Datasets ---------------------------------------------------------- */

typedef struct dataset {
    char name[64];
    char source[600];
    int paper_data;            /* 1: the paper's neghip file */
    uint8_t *voxels;
    uint32_t dims[3];
    wcast_volume *vol;
    wcast_camera cam;
    const wcast_tf_point *tf;
    uint32_t tf_count;
    const char *tf_name;
    uint32_t sizes[MAX_SIZES];
    int size_count;
    int reps[MAX_SIZES];
} dataset;

static uint8_t *read_raw(const char *path, const uint32_t dims[3])
{
    size_t n = (size_t)dims[0] * dims[1] * dims[2], got;
    uint8_t *buf;
    FILE *f = fopen(path, "rb");
    long size;
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        die("%s: cannot seek", path);
    }
    if ((unsigned long)size != n)
        die("%s: %ld bytes, but %ux%ux%u uint8 needs %zu", path, size, (unsigned)dims[0],
            (unsigned)dims[1], (unsigned)dims[2], n);
    buf = (uint8_t *)xmalloc(n);
    got = fread(buf, 1, n, f);
    fclose(f);
    if (got != n) die("%s: short read", path);
    return buf;
}

/* Marschner & Lobb's test signal on [-1, 1]^3, quantised to 0..255. */
static uint8_t *marschner_lobb(uint32_t n)
{
    const double fm = 6.0, alpha = 0.25, pi = 3.14159265358979323846;
    uint8_t *v = (uint8_t *)xmalloc((size_t)n * n * n);
    uint32_t i, j, k;
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                double x = -1.0 + 2.0 * i / (n - 1), y = -1.0 + 2.0 * j / (n - 1);
                double z = -1.0 + 2.0 * k / (n - 1), r = sqrt(x * x + y * y);
                double rho_r = cos(2.0 * pi * fm * cos(pi * r / 2.0));
                double rho = (1.0 - sin(pi * z / 2.0) + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha));
                double q = floor(rho * 255.0 + 0.5);
                v[(size_t)i + (size_t)n * (j + (size_t)n * k)] =
                    (uint8_t)(q < 0.0 ? 0.0 : q > 255.0 ? 255.0 : q);
            }
    return v;
}

static void dataset_open(dataset *ds)
{
    wcast_error err;
    wcast_volume_desc vd;
    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.sample_type = WCAST_SAMPLE_UINT8;
    memcpy(vd.dims, ds->dims, sizeof vd.dims);
    vd.samples = ds->voxels;
    vd.ownership = WCAST_BORROW;
    if (wcast_volume_create(&vd, &ds->vol, &err) != WCAST_OK)
        die("%s: volume: %s", ds->name, err.message);
    if (wcast_camera_orbit(ds->vol, AZIMUTH, ELEVATION, 1.0f, 0.0f, &ds->cam, &err) != WCAST_OK)
        die("%s: camera: %s", ds->name, err.message);
}

/* ---- Results ------------------------------------------------------------ */

enum row_kind { K_REF, K_CONVERGED, K_SKIP_AT_D, K_WAVELET, K_UNIFORM_MATCH, K_SKIP_MATCH };
static const char *const kind_names[] = {"reference",  "converged", "skip_at_d",
                                         "wavelet",    "uniform_matched", "skip_matched"};

typedef struct row {
    int ds;                    /* dataset index */
    uint32_t size;             /* image edge */
    int kind;
    uint32_t wavelet, rule, skip;
    float E;
    float step;                /* base step, voxels */
    int uniform_row, skip_row; /* wavelet rows: the matched baselines */
    uint64_t samples, grid_points, skipped_empty, skipped_adaptive;
    double samples_pct;        /* of the reference's samples */
    double ms, ref_ms;         /* wall medians */
    double cpu, ref_cpu;       /* CPU-time medians */
    double ratio;              /* median of per-pair CPU-time ratios (the headline) */
    double wall_ratio;         /* median of per-pair wall-time ratios */
    int timed;
    double analysis_ms, rethreshold_ms;
    uint32_t index_max_level;
    double mse_ref, mse_conv;
    int maxdiff;
    int extended;              /* from --extra-errors: beyond the sweep */
    uint8_t *image;            /* kept for the contact sheet's size only */
} row;

typedef struct bench {
    row *rows;
    int count, cap;
    uint32_t timing_threads;
    uint32_t fig_size;
    int guard;
} bench;

static int add_row(bench *b, const row *r)
{
    if (b->count == b->cap) {
        b->cap = b->cap ? 2 * b->cap : 256;
        b->rows = (row *)realloc(b->rows, (size_t)b->cap * sizeof *b->rows);
        if (!b->rows) die("out of memory");
    }
    b->rows[b->count] = *r;
    return b->count++;
}

static void row_init(row *r, int ds, uint32_t size, int kind)
{
    memset(r, 0, sizeof *r);
    r->ds = ds;
    r->size = size;
    r->kind = kind;
    r->step = BASE_STEP;
    r->uniform_row = r->skip_row = -1;
}

/* ---- Rendering ------------------------------------------------------------ */

static wcast_renderer *make_renderer(const dataset *ds, const wcast_index *idx, uint32_t mode,
                                     float step, uint32_t skip)
{
    wcast_error err;
    wcast_render_options ro;
    wcast_renderer *r = NULL;
    wcast_error_init(&err);
    wcast_render_options_init(&ro);
    ro.mode = mode;
    ro.step_voxels = step;
    ro.tf_points = ds->tf;
    ro.tf_point_count = ds->tf_count;
    ro.early_termination = EARLY_TERMINATION;
    ro.skip_empty = skip;
    ro.shading = 0;
    if (wcast_renderer_create(ds->vol, idx, &ro, &r, &err) != WCAST_OK)
        die("%s: renderer (mode %u, step %g): %s", ds->name, (unsigned)mode, (double)step,
            err.message);
    return r;
}

/* Renders size x size RGBA into rgba; returns the wall time in ms and, if
 * cpu is not NULL, the CPU time in *cpu. */
static double render_cpu(const wcast_renderer *r, const dataset *ds, uint32_t size,
                         uint8_t *rgba, uint32_t threads, wcast_counters *counters, double *cpu)
{
    wcast_error err;
    wcast_frame fr;
    wcast_image_options io;
    double t0, t1, c0, c1;
    wcast_error_init(&err);
    wcast_frame_init(&fr, size, size, rgba);
    wcast_image_options_init(&io);
    io.threads = threads;
    wcast_counters_init(counters);
    c0 = cpu_ms();
    t0 = now_ms();
    /* (timed renders pass NULL: no counting work, as an application) */
    if (wcast_render_image(r, &ds->cam, &fr, &io, counters, &err) != WCAST_OK)
        die("%s: render: %s", ds->name, err.message);
    t1 = now_ms();
    c1 = cpu_ms();
    if (cpu) *cpu = c1 - c0;
    return t1 - t0;
}

static double render(const wcast_renderer *r, const dataset *ds, uint32_t size, uint8_t *rgba,
                     uint32_t threads, wcast_counters *counters)
{
    return render_cpu(r, ds, size, rgba, threads, counters, NULL);
}

/* Times `cand` against `ref` in `reps` interleaved pairs (the order swapped
 * every other pair, so neither always runs on a warmer cache). */
static void time_pairs(const bench *b, const dataset *ds, uint32_t size, int reps,
                       const wcast_renderer *ref, const wcast_renderer *cand, uint8_t *scratch,
                       row *out)
{
    double rt[64], ct[64], rc[64], cc[64], q[64], qw[64];
    int i;
    const uint32_t th = b->timing_threads;
    if (reps > 64) reps = 64;
    render(cand, ds, size, scratch, th, NULL); /* warm-up */
    for (i = 0; i < reps; i++) {
        if (i % 2 == 0) {
            rt[i] = render_cpu(ref, ds, size, scratch, th, NULL, &rc[i]);
            ct[i] = render_cpu(cand, ds, size, scratch, th, NULL, &cc[i]);
        } else {
            ct[i] = render_cpu(cand, ds, size, scratch, th, NULL, &cc[i]);
            rt[i] = render_cpu(ref, ds, size, scratch, th, NULL, &rc[i]);
        }
        q[i] = cc[i] / rc[i];
        qw[i] = ct[i] / rt[i];
    }
    out->ratio = median(q, reps);
    out->wall_ratio = median(qw, reps);
    out->ms = median(ct, reps);
    out->ref_ms = median(rt, reps);
    out->cpu = median(cc, reps);
    out->ref_cpu = median(rc, reps);
}

/* Samples of a uniform render at `step`, with or without skipping; every
 * evaluation is cached per (size, skip) so later searches start bracketed. */
typedef struct probe {
    float step;
    uint64_t samples;
} probe;

typedef struct probe_cache {
    probe p[2][512];
    int n[2];
} probe_cache;

static uint64_t samples_at(probe_cache *pc, const dataset *ds, uint32_t size, uint32_t skip,
                           float step, uint8_t *scratch)
{
    int i;
    wcast_counters c;
    wcast_renderer *r;
    for (i = 0; i < pc->n[skip]; i++)
        if (pc->p[skip][i].step == step) return pc->p[skip][i].samples;
    /* (skipping: skip_empty 2, every gap jumped, so the baseline's samples
     * are only its points in occupied blocks: its fewest) */
    r = make_renderer(ds, NULL, WCAST_MODE_UNIFORM, step, skip ? 2u : 0u);
    render(r, ds, size, scratch, 0, &c);
    wcast_renderer_destroy(r);
    if (pc->n[skip] < 512) {
        pc->p[skip][pc->n[skip]].step = step;
        pc->p[skip][pc->n[skip]].samples = c.samples;
        pc->n[skip]++;
    }
    return c.samples;
}

/* The step whose samples match `target` within MATCH_TOLERANCE: bracket
 * from the cache (or by growing/shrinking a proportional guess), then
 * bisect in log(step), every other iteration at the point a 1/step model
 * interpolates, so it converges fast and surely. */
static float match_step(probe_cache *pc, const dataset *ds, uint32_t size, uint32_t skip,
                        uint64_t target, uint64_t *got, uint8_t *scratch)
{
    const float min_step = 1.0f / 64.0f, max_step = 16.0f;
    float lo = 0.0f, hi = 0.0f, best = BASE_STEP, s;
    uint64_t s_lo = 0, s_hi = 0, best_samples;
    int i, iter;
    double t = (double)target;

    best_samples = samples_at(pc, ds, size, skip, BASE_STEP, scratch);
    /* Tightest bracket among the cached probes: lo takes >= target samples. */
    for (i = 0; i < pc->n[skip]; i++) {
        const probe *p = &pc->p[skip][i];
        if (p->samples >= target && (lo == 0.0f || p->step > lo)) lo = p->step, s_lo = p->samples;
        if (p->samples <= target && (hi == 0.0f || p->step < hi)) hi = p->step, s_hi = p->samples;
        if (fabs((double)p->samples - t) < fabs((double)best_samples - t))
            best = p->step, best_samples = p->samples;
    }
    if (fabs((double)best_samples - t) <= MATCH_TOLERANCE * t) {
        *got = best_samples;
        return best;
    }
    /* Grow the bracket from the nearest side. */
    s = lo != 0.0f ? lo : hi;
    while (lo == 0.0f || hi == 0.0f) {
        uint64_t n;
        s = lo == 0.0f ? s / 1.5f : s * 1.5f;
        if (s < min_step) s = min_step;
        if (s > max_step) s = max_step;
        n = samples_at(pc, ds, size, skip, s, scratch);
        if (fabs((double)n - t) < fabs((double)best_samples - t)) best = s, best_samples = n;
        if (n >= target && (lo == 0.0f || s > lo)) lo = s, s_lo = n;
        if (n <= target && (hi == 0.0f || s < hi)) hi = s, s_hi = n;
        if ((s == min_step && lo == 0.0f) || (s == max_step && hi == 0.0f)) {
            *got = best_samples; /* out of the step range: the nearest we can do */
            return best;
        }
    }
    for (iter = 0; iter < 40 && fabs((double)best_samples - t) > MATCH_TOLERANCE * t; iter++) {
        uint64_t n;
        double llo = log(lo), lhi = log(hi);
        if (iter % 2 == 0 && s_lo > s_hi && s_hi > 0) {
            double f = (log((double)s_lo) - log(t)) / (log((double)s_lo) - log((double)s_hi));
            s = (float)exp(llo + f * (lhi - llo));
        } else {
            s = (float)exp(0.5 * (llo + lhi));
        }
        if (!(s > lo && s < hi)) s = (float)exp(0.5 * (llo + lhi));
        if (!(s > lo && s < hi)) break; /* the bracket is one float wide */
        n = samples_at(pc, ds, size, skip, s, scratch);
        if (fabs((double)n - t) < fabs((double)best_samples - t)) best = s, best_samples = n;
        if (n >= target) lo = s, s_lo = n;
        else hi = s, s_hi = n;
    }
    *got = best_samples;
    return best;
}

/* ---- The sweep ------------------------------------------------------------ */

typedef struct sweep_index {
    uint32_t wavelet, rule;
    float E;
    int extended;
    wcast_index *index;
    double analysis_ms, rethreshold_ms;
    uint32_t max_level;
} sweep_index;

static double time_analysis(const dataset *ds, uint32_t wavelet, wcast_analysis **keep)
{
    double t[3];
    int i;
    for (i = 0; i < 3; i++) {
        wcast_error err;
        wcast_analysis_options ao;
        wcast_analysis *an = NULL;
        double t0;
        wcast_error_init(&err);
        wcast_analysis_options_init(&ao);
        ao.wavelet = wavelet;
        t0 = now_ms();
        if (wcast_analysis_create(ds->vol, &ao, &an, &err) != WCAST_OK)
            die("%s: analysis (%s): %s", ds->name, wavelet_names[wavelet], err.message);
        t[i] = now_ms() - t0;
        if (i == 2) *keep = an;
        else wcast_analysis_destroy(an);
    }
    return median(t, 3);
}

static wcast_index *build_index(const bench *b, const dataset *ds, const wcast_analysis *an,
                                uint32_t rule, float E, double *ms)
{
    double t[5];
    wcast_index *keep = NULL;
    int i;
    for (i = 0; i < 5; i++) {
        wcast_error err;
        wcast_index_options io;
        wcast_index *idx = NULL;
        double t0;
        wcast_error_init(&err);
        wcast_index_options_init(&io);
        io.error_bound = E;
        io.rule = rule;
        io.guard = (uint32_t)b->guard;
        io.guard_step_voxels = BASE_STEP;
        t0 = now_ms();
        if (wcast_index_create(an, &io, &idx, &err) != WCAST_OK)
            die("%s: index (E %g): %s", ds->name, (double)E, err.message);
        t[i] = now_ms() - t0;
        if (i == 4) keep = idx;
        else wcast_index_destroy(idx);
    }
    *ms = median(t, 5);
    return keep;
}

/* Finds an already measured baseline of this kind within the match
 * tolerance of `target` (e.g. Haar's two rules give the same index). */
static int find_baseline(const bench *b, int ds, uint32_t size, int kind, uint64_t target)
{
    int i;
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        if (r->ds == ds && r->size == size && r->kind == kind &&
            fabs((double)r->samples - (double)target) <= MATCH_TOLERANCE * (double)target)
            return i;
    }
    return -1;
}

/* The row's image and counts come from count_r (NULL: cand), its time
 * from cand. Skipping rows count with skip_empty 2 (every empty gap
 * jumped): the same pixels as cand's, and samples that are only points in
 * occupied blocks, as the skipping baseline counts its own; cand (1) may
 * sample the gaps inside a ray's span, which is faster but would make its
 * count, and the budgets matched to it, larger than the work that matters. */
static void measure_row(bench *b, const dataset *ds, row *r, const wcast_renderer *cand,
                        const wcast_renderer *count_r, const wcast_renderer *ref_r,
                        const uint8_t *ref_img, const uint8_t *conv_img, uint64_t ref_samples,
                        int reps, int size_slot, uint8_t *img, uint8_t *scratch)
{
    wcast_counters c;
    size_t pixels = (size_t)r->size * r->size;
    int maxdiff_conv;
    (void)size_slot;
    render(count_r ? count_r : cand, ds, r->size, img, 0, &c);
    r->samples = c.samples;
    r->grid_points = c.grid_points;
    r->skipped_empty = c.skipped_empty;
    r->skipped_adaptive = c.skipped_adaptive;
    r->samples_pct = 100.0 * (double)c.samples / (double)ref_samples;
    if (ref_img) compare_images(img, ref_img, pixels, &r->mse_ref, &r->maxdiff);
    if (conv_img) compare_images(img, conv_img, pixels, &r->mse_conv, &maxdiff_conv);
    if (ref_r && reps > 0) {
        time_pairs(b, ds, r->size, reps, ref_r, cand, scratch, r);
        r->timed = 1;
    }
    if (r->size == b->fig_size) {
        r->image = (uint8_t *)xmalloc(pixels * 4);
        memcpy(r->image, img, pixels * 4);
    }
}

/* One matched baseline for wavelet row `wi`; returns its row index. */
static int baseline_for(bench *b, int dsi, const dataset *ds, probe_cache *pc, int wi, int kind,
                        const wcast_renderer *ref_r, const uint8_t *ref_img,
                        const uint8_t *conv_img, uint64_t ref_samples, int reps, uint8_t *img,
                        uint8_t *scratch)
{
    uint32_t skip = kind == K_SKIP_MATCH;
    uint64_t target = b->rows[wi].samples, got = 0;
    uint32_t size = b->rows[wi].size;
    int found = find_baseline(b, dsi, size, kind, target);
    row r;
    wcast_renderer *cand;
    if (found >= 0) return found;
    row_init(&r, dsi, size, kind);
    r.skip = skip;
    r.step = match_step(pc, ds, size, skip, target, &got, scratch);
    cand = make_renderer(ds, NULL, WCAST_MODE_UNIFORM, r.step, skip ? 2u : 0u);
    measure_row(b, ds, &r, cand, NULL, ref_r, ref_img, conv_img, ref_samples, reps, 0, img,
                scratch);
    wcast_renderer_destroy(cand);
    return add_row(b, &r);
}

/* errors[0..error_count) is the sweep; errors[error_count..total) the
 * extended bounds, run with skipping only. */
static void run_dataset(bench *b, int dsi, const dataset *ds, const float *errors,
                        int error_count, int total_errors)
{
    sweep_index *idx;
    wcast_analysis *an[3];
    double analysis_ms[3];
    int w, rule, e, si, n_idx = 0, i;
    size_t max_pixels = 0;
    uint8_t *img, *scratch, *ref_img, *conv_img;

    idx = (sweep_index *)xmalloc(sizeof *idx * 3 * 2 * (size_t)total_errors);
    for (w = 0; w < 3; w++) {
        analysis_ms[w] = time_analysis(ds, wavelets[w], &an[w]);
        fprintf(stderr, "  %s: %s analysis %.1f ms\n", ds->name, wavelet_names[wavelets[w]],
                analysis_ms[w]);
        for (rule = 0; rule < 2; rule++)
            for (e = 0; e < total_errors; e++) {
                sweep_index *s = &idx[n_idx++];
                wcast_index_info info;
                wcast_error err;
                s->wavelet = wavelets[w];
                s->rule = (uint32_t)rule;
                s->E = errors[e];
                s->extended = e >= error_count;
                s->analysis_ms = analysis_ms[w];
                s->index = build_index(b, ds, an[w], (uint32_t)rule, errors[e], &s->rethreshold_ms);
                wcast_error_init(&err);
                wcast_index_info_init(&info);
                if (wcast_index_get_info(s->index, &info, &err) != WCAST_OK)
                    die("index info: %s", err.message);
                s->max_level = info.max_level;
            }
    }
    for (si = 0; si < ds->size_count; si++)
        if ((size_t)ds->sizes[si] * ds->sizes[si] > max_pixels)
            max_pixels = (size_t)ds->sizes[si] * ds->sizes[si];
    img = (uint8_t *)xmalloc(max_pixels * 4);
    scratch = (uint8_t *)xmalloc(max_pixels * 4);
    ref_img = (uint8_t *)xmalloc(max_pixels * 4);
    conv_img = (uint8_t *)xmalloc(max_pixels * 4);

    for (si = 0; si < ds->size_count; si++) {
        uint32_t size = ds->sizes[si];
        int reps = ds->reps[si];
        wcast_renderer *ref_r, *conv_r, *skip_r, *skip_count_r;
        probe_cache *pc = (probe_cache *)calloc(1, sizeof *pc);
        row r;
        wcast_counters c;
        uint64_t ref_samples;
        int first_wavelet_row, ref_row;
        double t_start = now_ms();
        if (!pc) die("out of memory");

        /* Reference at d, converged at d/4, skipping alone at d. */
        ref_r = make_renderer(ds, NULL, WCAST_MODE_UNIFORM, BASE_STEP, 0);
        render(ref_r, ds, size, ref_img, 0, &c);
        ref_samples = c.samples;
        conv_r = make_renderer(ds, NULL, WCAST_MODE_UNIFORM, CONVERGED_STEP, 0);
        render(conv_r, ds, size, conv_img, 0, NULL);

        row_init(&r, dsi, size, K_REF);
        measure_row(b, ds, &r, ref_r, NULL, ref_r, ref_img, conv_img, ref_samples, reps, si, img,
                    scratch);
        ref_row = add_row(b, &r);
        row_init(&r, dsi, size, K_CONVERGED);
        r.step = CONVERGED_STEP;
        measure_row(b, ds, &r, conv_r, NULL, ref_r, ref_img, conv_img, ref_samples, reps, si, img,
                    scratch);
        add_row(b, &r);
        skip_r = make_renderer(ds, NULL, WCAST_MODE_UNIFORM, BASE_STEP, 1);
        skip_count_r = make_renderer(ds, NULL, WCAST_MODE_UNIFORM, BASE_STEP, 2);
        row_init(&r, dsi, size, K_SKIP_AT_D);
        r.skip = 1;
        measure_row(b, ds, &r, skip_r, skip_count_r, ref_r, ref_img, conv_img, ref_samples, reps,
                    si, img, scratch);
        add_row(b, &r);
        wcast_renderer_destroy(skip_count_r);
        wcast_renderer_destroy(skip_r);
        wcast_renderer_destroy(conv_r);
        fprintf(stderr, "  %s %ux%u: reference %.1f ms, %.0f samples\n", ds->name,
                (unsigned)size, (unsigned)size, b->rows[ref_row].ms, (double)ref_samples);

        first_wavelet_row = b->count;
        for (i = 0; i < n_idx; i++) {
            uint32_t skip;
            for (skip = idx[i].extended ? 1 : 0; skip < 2; skip++) {
                wcast_renderer *cand = make_renderer(ds, idx[i].index, WCAST_MODE_ADAPTIVE,
                                                     BASE_STEP, skip);
                wcast_renderer *count_r =
                    skip ? make_renderer(ds, idx[i].index, WCAST_MODE_ADAPTIVE, BASE_STEP, 2)
                         : NULL;
                row_init(&r, dsi, size, K_WAVELET);
                r.wavelet = idx[i].wavelet;
                r.rule = idx[i].rule;
                r.skip = skip;
                r.E = idx[i].E;
                r.extended = idx[i].extended;
                r.analysis_ms = idx[i].analysis_ms;
                r.rethreshold_ms = idx[i].rethreshold_ms;
                r.index_max_level = idx[i].max_level;
                measure_row(b, ds, &r, cand, count_r, ref_r, ref_img, conv_img, ref_samples,
                            reps, si, img, scratch);
                wcast_renderer_destroy(count_r);
                wcast_renderer_destroy(cand);
                add_row(b, &r);
                fprintf(stderr, "  %s %u %-4s %-9s skip=%u E=%-4g %6.1f%% ratio %.3f MSE %.3f\n",
                        ds->name, (unsigned)size, wavelet_names[r.wavelet], rule_names[r.rule],
                        (unsigned)skip, (double)r.E, r.samples_pct, r.ratio, r.mse_ref);
            }
        }
        /* Baselines matched to every wavelet row's samples. */
        for (i = first_wavelet_row; i < b->count; i++) {
            int u, s;
            if (b->rows[i].kind != K_WAVELET) continue;
            u = baseline_for(b, dsi, ds, pc, i, K_UNIFORM_MATCH, ref_r, ref_img, conv_img,
                             ref_samples, reps, img, scratch);
            s = baseline_for(b, dsi, ds, pc, i, K_SKIP_MATCH, ref_r, ref_img, conv_img,
                             ref_samples, reps, img, scratch);
            b->rows[i].uniform_row = u;
            b->rows[i].skip_row = s;
        }
        fprintf(stderr, "  %s %ux%u done in %.1f s\n", ds->name, (unsigned)size, (unsigned)size,
                (now_ms() - t_start) * 1e-3);
        /* Keep the reference and converged images for the contact sheet. */
        if (size == b->fig_size) {
            size_t bytes = (size_t)size * size * 4;
            b->rows[ref_row].image = (uint8_t *)realloc(b->rows[ref_row].image, bytes);
            if (!b->rows[ref_row].image) die("out of memory");
            memcpy(b->rows[ref_row].image, ref_img, bytes);
            b->rows[ref_row + 1].image = (uint8_t *)realloc(b->rows[ref_row + 1].image, bytes);
            if (!b->rows[ref_row + 1].image) die("out of memory");
            memcpy(b->rows[ref_row + 1].image, conv_img, bytes);
        }
        wcast_renderer_destroy(ref_r);
        free(pc);
    }
    for (i = 0; i < n_idx; i++) wcast_index_destroy(idx[i].index);
    for (w = 0; w < 3; w++) wcast_analysis_destroy(an[w]);
    free(idx);
    free(img);
    free(scratch);
    free(ref_img);
    free(conv_img);
}

/* ---- Queries over the results ---------------------------------------------- */

static const row *find_row(const bench *b, int ds, uint32_t size, int kind, uint32_t wavelet,
                           uint32_t rule, uint32_t skip, float E)
{
    int i;
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        if (r->ds == ds && r->size == size && r->kind == kind &&
            (kind != K_WAVELET ||
             (r->wavelet == wavelet && r->rule == rule && r->skip == skip && r->E == E)))
            return r;
    }
    return NULL;
}

static void describe(const row *r, char *out, size_t n)
{
    if (r->kind == K_WAVELET)
        snprintf(out, n, "%s %s%s E=%g", wavelet_names[r->wavelet], rule_names[r->rule],
                 r->skip ? "+skip" : "", (double)r->E);
    else if (r->kind == K_UNIFORM_MATCH || r->kind == K_SKIP_MATCH)
        snprintf(out, n, "%s step %.3f", r->kind == K_UNIFORM_MATCH ? "uniform" : "skip-only",
                 (double)r->step);
    else
        snprintf(out, n, "%s step %.3f", kind_names[r->kind], (double)r->step);
}

static void fmt_mse(char *out, size_t n, double mse)
{
    if (mse == 0.0) snprintf(out, n, "0");
    else if (mse < 0.001) snprintf(out, n, "%.1e", mse);
    else if (mse < 0.01) snprintf(out, n, "%.4f", mse);
    else if (mse < 10.0) snprintf(out, n, "%.3f", mse);
    else snprintf(out, n, "%.1f", mse);
}

static void fmt_psnr(char *out, size_t n, double mse)
{
    if (mse == 0.0) snprintf(out, n, "inf");
    else snprintf(out, n, "%.1f", psnr_of(mse));
}

/* ---- Contact sheet ---------------------------------------------------------- */

/* A one-pixel frame just outside a size x size square at (x0, y0), so
 * black images do not run into each other. */
static void frame_square(uint8_t *sheet, uint32_t sw, uint32_t sh, int x0, int y0, uint32_t size)
{
    static const uint8_t edge[3] = {70, 70, 70};
    long i, n = (long)size + 2;
    for (i = 0; i < n; i++) {
        long xs[4] = {x0 - 1 + i, x0 - 1 + i, x0 - 1, x0 + (long)size};
        long ys[4] = {y0 - 1, y0 + (long)size, y0 - 1 + i, y0 - 1 + i};
        int k;
        for (k = 0; k < 4; k++)
            if (xs[k] >= 0 && ys[k] >= 0 && xs[k] < (long)sw && ys[k] < (long)sh)
                memcpy(sheet + ((size_t)ys[k] * sw + (size_t)xs[k]) * 3, edge, 3);
    }
}

static void blit(uint8_t *sheet, uint32_t sw, uint32_t sh, int x0, int y0, const uint8_t *rgba,
                 uint32_t size, const uint8_t *ref, int gain)
{
    uint32_t x, y;
    int c;
    frame_square(sheet, sw, sh, x0, y0, size);
    for (y = 0; y < size; y++)
        for (x = 0; x < size; x++) {
            long px = x0 + (long)x, py = y0 + (long)y;
            const uint8_t *s = rgba + ((size_t)y * size + x) * 4;
            uint8_t *d;
            if (px < 0 || py < 0 || px >= (long)sw || py >= (long)sh) continue;
            d = sheet + ((size_t)py * sw + (size_t)px) * 3;
            for (c = 0; c < 3; c++) {
                if (ref) {
                    int v = (int)s[c] - (int)ref[((size_t)y * size + x) * 4 + c];
                    v = (v < 0 ? -v : v) * gain;
                    d[c] = (uint8_t)(v > 255 ? 255 : v);
                } else {
                    d[c] = s[c];
                }
            }
        }
}

/* Rows Haar / D4 / BL33, columns the first five error bounds (the paper's
 * 0, 1, 3, 5, 10 by default); each cell the image with |difference| x 4
 * under it and a label; a last column shows the reference and its own
 * difference to the converged d/4 render. */
static void write_contact_sheet(const bench *b, int dsi, const dataset *ds, uint32_t rule,
                                uint32_t skip, const float *errors, int error_count,
                                const char *path)
{
    const uint32_t size = b->fig_size;
    const int margin = 48, gap = 6, label_h = 22, title_h = 32, foot_h = 16, inner = 3;
    const int cols = (error_count < 5 ? error_count : 5) + 1;
    const int cell_w = (int)size + gap, cell_h = 2 * (int)size + inner + label_h + gap;
    const uint32_t sw = (uint32_t)(margin + cols * cell_w);
    const uint32_t sh = (uint32_t)(title_h + 3 * cell_h + foot_h);
    static const uint8_t white[3] = {235, 235, 235}, grey[3] = {150, 150, 150};
    uint8_t *sheet = (uint8_t *)xmalloc((size_t)sw * sh * 3);
    const row *ref = find_row(b, dsi, size, K_REF, 0, 0, 0, 0.0f);
    const row *conv = find_row(b, dsi, size, K_CONVERGED, 0, 0, 0, 0.0f);
    char text[160], msg[512], mse[32];
    int w, e;
    if (!ref || !conv || !ref->image || !conv->image) {
        fprintf(stderr, "paper_bench: no %ux%u images for the contact sheet\n", (unsigned)size,
                (unsigned)size);
        free(sheet);
        return;
    }
    memset(sheet, 24, (size_t)sw * sh * 3);
    snprintf(text, sizeof text, "%s %ux%u  d=%.2g  AZ %g EL %g  RULE %s%s  |DIFF| X%d VS REF",
             ds->name, (unsigned)size, (unsigned)size, (double)BASE_STEP, (double)AZIMUTH,
             (double)ELEVATION, rule_names[rule], skip ? "+SKIP" : "", DIFF_GAIN);
    demo_font_draw(sheet, sw, sh, margin, 6, text, 1, white);
    demo_font_draw(sheet, sw, sh, margin, 17,
                    "EACH CELL: IMAGE, |DIFFERENCE| X4, E / SAMPLES % OF REF / MSE (0..255 RGB)", 1,
                    grey);
    for (w = 0; w < 3; w++) {
        int y0 = title_h + w * cell_h;
        demo_font_draw(sheet, sw, sh, 4, y0 + (int)size - 8, wavelet_names[wavelets[w]], 1,
                        white);
        for (e = 0; e < cols - 1; e++) {
            const row *r = find_row(b, dsi, size, K_WAVELET, wavelets[w], rule, skip, errors[e]);
            int x0 = margin + e * cell_w;
            if (!r || !r->image) continue;
            blit(sheet, sw, sh, x0, y0, r->image, size, NULL, 1);
            blit(sheet, sw, sh, x0, y0 + (int)size + inner, r->image, size, ref->image, DIFF_GAIN);
            fmt_mse(mse, sizeof mse, r->mse_ref);
            snprintf(text, sizeof text, "E=%g  %.1f%%", (double)r->E, r->samples_pct);
            demo_font_draw(sheet, sw, sh, x0, y0 + 2 * (int)size + inner + 3, text, 1, white);
            snprintf(text, sizeof text, "MSE %s", mse);
            demo_font_draw(sheet, sw, sh, x0, y0 + 2 * (int)size + inner + 12, text, 1, white);
        }
    }
    {
        int x0 = margin + (cols - 1) * cell_w, y0 = title_h;
        blit(sheet, sw, sh, x0, y0, ref->image, size, NULL, 1);
        blit(sheet, sw, sh, x0, y0 + (int)size + inner, ref->image, size, conv->image, DIFF_GAIN);
        demo_font_draw(sheet, sw, sh, x0, y0 + 2 * (int)size + inner + 3, "REFERENCE d=0.5", 1, white);
        fmt_mse(mse, sizeof mse, ref->mse_conv);
        snprintf(text, sizeof text, "VS d/4: MSE %s", mse);
        demo_font_draw(sheet, sw, sh, x0, y0 + 2 * (int)size + inner + 12, text, 1, white);
    }
    demo_font_draw(sheet, sw, sh, margin, (int)sh - foot_h + 4,
                    "WAVECAST PAPER_BENCH (FIG. 4 OF HE 1998, REPRODUCED)", 1, grey);
    if (bench_png_write_rgb(path, sheet, sw, sh, msg, sizeof msg) != 0)
        die("contact sheet: %s", msg);
    fprintf(stderr, "wrote %s\n", path);
    free(sheet);
}

/* ---- Plot data ---------------------------------------------------------------- */

static int cmp_row_ratio(const void *a, const void *b)
{
    const row *x = *(const row *const *)a, *y = *(const row *const *)b;
    return (x->ratio > y->ratio) - (x->ratio < y->ratio);
}

/* gnuplot data: one block per curve (two blank lines apart), each opening
 * with its title; columns time ratio, MSE, samples %. */
static int write_plot_data(const bench *b, int dsi, uint32_t size, const char *path,
                           int paper_points)
{
    FILE *f = fopen(path, "w");
    const row **sel = (const row **)xmalloc(sizeof *sel * (size_t)(b->count + 1));
    int w, rule, skip, k, i, n, blocks = 0;
    if (!f) die("%s: %s", path, strerror(errno));
    for (w = 0; w < 3; w++)
        for (rule = 0; rule < 2; rule++)
            for (skip = 1; skip >= 0; skip--) {
                n = 0;
                for (i = 0; i < b->count; i++) {
                    const row *r = &b->rows[i];
                    if (r->ds == dsi && r->size == size && r->kind == K_WAVELET &&
                        r->wavelet == wavelets[w] && r->rule == (uint32_t)rule &&
                        r->skip == (uint32_t)skip)
                        sel[n++] = r;
                }
                if (!n) continue;
                qsort(sel, (size_t)n, sizeof *sel, cmp_row_ratio);
                fprintf(f, "%s\"%s %s%s\"\n", blocks++ ? "\n\n" : "", wavelet_names[wavelets[w]],
                        rule_names[rule], skip ? " + skip" : "");
                for (i = 0; i < n; i++)
                    fprintf(f, "%.5f %.6g %.3f\n", sel[i]->ratio, sel[i]->mse_ref,
                            sel[i]->samples_pct);
            }
    for (k = K_UNIFORM_MATCH; k <= K_SKIP_MATCH; k++) {
        n = 0;
        for (i = 0; i < b->count; i++) {
            const row *r = &b->rows[i];
            if (r->ds == dsi && r->size == size && r->kind == k) sel[n++] = r;
        }
        if (!n) continue;
        qsort(sel, (size_t)n, sizeof *sel, cmp_row_ratio);
        fprintf(f, "%s\"%s\"\n", blocks++ ? "\n\n" : "",
                k == K_UNIFORM_MATCH ? "baseline: uniform, larger step"
                                     : "baseline: skipping only, larger step");
        for (i = 0; i < n; i++)
            fprintf(f, "%.5f %.6g %.3f\n", sel[i]->ratio, sel[i]->mse_ref, sel[i]->samples_pct);
    }
    if (paper_points)
        for (w = 0; w < 3; w++) {
            fprintf(f, "%s\"paper %s (SGI O2)\"\n", blocks++ ? "\n\n" : "",
                    wavelet_names[wavelets[w]]);
            for (i = 0; i < 5; i++)
                fprintf(f, "%.5f %.6g -1\n", paper_seconds[i][w] / paper_ref_seconds,
                        paper_mse[i][w]);
        }
    if (fclose(f) != 0) die("%s: write failed", path);
    free(sel);
    return blocks;
}

/* ---- CSV ---------------------------------------------------------------------- */

static void write_csv(const bench *b, const dataset *dss, const char *path)
{
    FILE *f = fopen(path, "w");
    int i;
    if (!f) die("%s: %s", path, strerror(errno));
    fprintf(f, "dataset,size,kind,wavelet,rule,skip,E,step_voxels,samples,samples_pct,"
               "grid_points,skipped_empty,skipped_adaptive,median_cpu_ms,ref_median_cpu_ms,time_ratio,"
               "median_wall_ms,ref_median_wall_ms,wall_ratio,"
               "analysis_ms,rethreshold_ms,index_build_ms,index_max_level,mse_ref,psnr_ref,"
               "max_abs_diff_ref,mse_converged,psnr_converged,uniform_match_row,"
               "skip_match_row\n");
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        fprintf(f, "%s,%u,%s,%s,%s,%u,%g,%.5f,%llu,%.4f,%llu,%llu,%llu,", dss[r->ds].name,
                (unsigned)r->size, kind_names[r->kind],
                r->kind == K_WAVELET ? wavelet_names[r->wavelet] : "",
                r->kind == K_WAVELET ? rule_names[r->rule] : "", (unsigned)r->skip,
                (double)r->E, (double)r->step, (unsigned long long)r->samples, r->samples_pct,
                (unsigned long long)r->grid_points, (unsigned long long)r->skipped_empty,
                (unsigned long long)r->skipped_adaptive);
        if (r->timed)
            fprintf(f, "%.4f,%.4f,%.5f,%.4f,%.4f,%.5f,", r->cpu, r->ref_cpu, r->ratio, r->ms,
                    r->ref_ms, r->wall_ratio);
        else
            fprintf(f, ",,,,,,");
        if (r->kind == K_WAVELET)
            fprintf(f, "%.4f,%.4f,%.4f,%u,", r->analysis_ms, r->rethreshold_ms,
                    r->analysis_ms + r->rethreshold_ms, (unsigned)r->index_max_level);
        else
            fprintf(f, ",,,,");
        fprintf(f, "%.6g,%.3f,%d,%.6g,%.3f,%d,%d\n", r->mse_ref, psnr_of(r->mse_ref) > 999 ? 999.0 : psnr_of(r->mse_ref),
                r->maxdiff, r->mse_conv, psnr_of(r->mse_conv) > 999 ? 999.0 : psnr_of(r->mse_conv),
                r->uniform_row, r->skip_row);
    }
    if (fclose(f) != 0) die("%s: write failed", path);
    fprintf(stderr, "wrote %s\n", path);
}

/* ---- Report --------------------------------------------------------------------- */

typedef struct target_result {
    int met;
    char text[1400];
} target_result;

static int has_extended(const bench *b, int dsi, uint32_t size)
{
    int i;
    for (i = 0; i < b->count; i++)
        if (b->rows[i].ds == dsi && b->rows[i].size == size && b->rows[i].extended) return 1;
    return 0;
}

/* Least squares ms ~ c0 + c1 samples + c2 skipped_empty + c3 skipped_adaptive
 * + c4 samples-taken-in-adaptive-mode over the timed rows of (dataset, size),
 * by the normal equations (Gaussian elimination with partial pivoting).
 * Returns the row count, 0 if the system is singular. */
#define FIT_TERMS 5
static void fit_terms(const row *r, double x[FIT_TERMS])
{
    x[0] = 1.0;
    x[1] = (double)r->samples;
    x[2] = (double)r->skipped_empty;
    x[3] = (double)r->skipped_adaptive;
    x[4] = r->kind == K_WAVELET ? (double)r->samples : 0.0;
}

static int fit_time(const bench *b, int dsi, uint32_t size, double c[FIT_TERMS], double *r2)
{
    double a[FIT_TERMS][FIT_TERMS + 1], mean = 0.0, ss_tot = 0.0, ss_res = 0.0;
    int i, j, k, n = 0;
    memset(a, 0, sizeof a);
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        double x[FIT_TERMS], y = r->cpu;
        if (r->ds != dsi || r->size != size || !r->timed) continue;
        fit_terms(r, x);
        for (j = 0; j < FIT_TERMS; j++) {
            for (k = 0; k < FIT_TERMS; k++) a[j][k] += x[j] * x[k];
            a[j][FIT_TERMS] += x[j] * y;
        }
        mean += y;
        n++;
    }
    if (n < FIT_TERMS) return 0;
    mean /= n;
    for (j = 0; j < FIT_TERMS; j++) {
        int piv = j;
        for (k = j + 1; k < FIT_TERMS; k++)
            if (fabs(a[k][j]) > fabs(a[piv][j])) piv = k;
        if (fabs(a[piv][j]) < 1e-300) return 0;
        for (k = 0; k < FIT_TERMS + 1; k++) {
            double t = a[j][k];
            a[j][k] = a[piv][k];
            a[piv][k] = t;
        }
        for (k = 0; k < FIT_TERMS; k++) {
            double f;
            int m;
            if (k == j) continue;
            f = a[k][j] / a[j][j];
            for (m = j; m < FIT_TERMS + 1; m++) a[k][m] -= f * a[j][m];
        }
    }
    for (j = 0; j < FIT_TERMS; j++) c[j] = a[j][FIT_TERMS] / a[j][j];
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        double pred = 0.0, x[FIT_TERMS];
        if (r->ds != dsi || r->size != size || !r->timed) continue;
        fit_terms(r, x);
        for (j = 0; j < FIT_TERMS; j++) pred += c[j] * x[j];
        ss_res += (r->cpu - pred) * (r->cpu - pred);
        ss_tot += (r->cpu - mean) * (r->cpu - mean);
    }
    *r2 = ss_tot > 0.0 ? 1.0 - ss_res / ss_tot : 1.0;
    return n;
}

/* Target 1: E = 0, guard, skipping: max channel difference <= 1 and
 * time <= 45 % of the reference, for every wavelet and rule. */
static void target_e0(const bench *b, int dsi, uint32_t size, target_result *t)
{
    int w, rule, all = 1;
    size_t len = 0;
    for (w = 0; w < 3; w++)
        for (rule = 0; rule < 2; rule++) {
            const row *r = find_row(b, dsi, size, K_WAVELET, wavelets[w], (uint32_t)rule, 1, 0.0f);
            int ok;
            if (!r) continue;
            ok = r->maxdiff <= 1 && r->ratio <= 0.45;
            all &= ok;
            len += (size_t)snprintf(t->text + len, sizeof t->text - len,
                                    "%s%s %s: max diff %d/255, %.1f %% of the time (%s)",
                                    len ? "; " : "", wavelet_names[wavelets[w]], rule_names[rule],
                                    r->maxdiff, 100.0 * r->ratio, ok ? "met" : "missed");
            if (len >= sizeof t->text) len = sizeof t->text - 1;
        }
    t->met = all;
}

static void target_d4(const bench *b, int dsi, uint32_t size, target_result *t)
{
    const row *r = find_row(b, dsi, size, K_WAVELET, WCAST_WAVELET_D4, WCAST_RULE_FULL, 1, 10.0f);
    if (!r) {
        t->met = 0;
        snprintf(t->text, sizeof t->text, "E = 10 not in the sweep");
        return;
    }
    t->met = r->mse_ref <= 1.5 && r->ratio <= 0.30;
    snprintf(t->text, sizeof t->text,
             "MSE %.3f (target <= 1.5: %s by %.3f), %.1f %% of the time (target <= 30 %%: %s by "
             "%.1f points), %.1f %% of the samples",
             r->mse_ref, r->mse_ref <= 1.5 ? "met" : "missed", fabs(1.5 - r->mse_ref),
             100.0 * r->ratio, r->ratio <= 0.30 ? "met" : "missed",
             fabs(30.0 - 100.0 * r->ratio), r->samples_pct);
}

static void target_headline(const bench *b, int dsi, uint32_t size, int with_extended,
                            target_result *t)
{
    const row *fastest_ok = NULL, *best_fast = NULL;
    char d1[96], d2[96];
    int i;
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        if (r->ds != dsi || r->size != size || r->kind != K_WAVELET) continue;
        if (r->extended && !with_extended) continue;
        if (r->mse_ref <= 11.0 && (!fastest_ok || r->ratio < fastest_ok->ratio)) fastest_ok = r;
        if (r->ratio <= 0.12 && (!best_fast || r->mse_ref < best_fast->mse_ref)) best_fast = r;
    }
    t->met = fastest_ok && fastest_ok->ratio <= 0.12;
    if (fastest_ok) describe(fastest_ok, d1, sizeof d1);
    if (best_fast) describe(best_fast, d2, sizeof d2);
    if (t->met)
        snprintf(t->text, sizeof t->text,
                 "met by %s: MSE %.3f in %.1f %% of the time (%.1f %% of the samples)", d1,
                 fastest_ok->mse_ref, 100.0 * fastest_ok->ratio, fastest_ok->samples_pct);
    else if (fastest_ok)
        snprintf(t->text, sizeof t->text,
                 "missed: the fastest setting with MSE <= 11 is %s at %.1f %% of the time "
                 "(%.1f points over 12 %%, MSE %.3f)%s%s%s",
                 d1, 100.0 * fastest_ok->ratio, 100.0 * fastest_ok->ratio - 12.0,
                 fastest_ok->mse_ref, best_fast ? "; the best setting within 12 % is " : "",
                 best_fast ? d2 : "", best_fast ? "" : "; no setting ran within 12 %");
    else
        snprintf(t->text, sizeof t->text, "missed: no setting reached MSE <= 11");
    if (!t->met && best_fast) {
        size_t len = strlen(t->text);
        snprintf(t->text + len, sizeof t->text - len, " (MSE %.2f)", best_fast->mse_ref);
    }
}

/* Target 4: at the samples of every wavelet row (a budget), the lowest MSE
 * among wavelet rows with at most that many samples (+1 %) is below both
 * baselines matched to that budget. */
static int cmp_row_samples_desc(const void *a, const void *b)
{
    const row *x = *(const row *const *)a, *y = *(const row *const *)b;
    return (x->samples < y->samples) - (x->samples > y->samples);
}

static void target_budgets(const bench *b, int dsi, uint32_t size, FILE *md, target_result *t)
{
    int i, j, k, n = 0, budgets = 0, wins = 0, ties = 0;
    char worst[600] = "";
    const row **order = (const row **)xmalloc(sizeof *order * (size_t)(b->count + 1));
    if (md)
        fprintf(md, "| budget (samples %%) | best wavelet setting within it | its MSE | uniform "
                    "at same samples | skipping only at same samples | lower than both? |\n"
                    "|---|---|---|---|---|---|\n");
    /* Budgets from the largest down. */
    for (i = 0; i < b->count; i++) order[n++] = &b->rows[i];
    qsort(order, (size_t)n, sizeof *order, cmp_row_samples_desc);
    for (k = 0; k < n; k++) {
        const row *r = order[k], *best = NULL, *u, *s;
        char d[96], m1[32], m2[32], m3[32];
        int win;
        if (r->ds != dsi || r->size != size || r->kind != K_WAVELET || r->uniform_row < 0 ||
            r->extended)
            continue;
        /* One line per distinct budget: skip a row whose budget an earlier row has. */
        for (j = 0; j < k; j++) {
            const row *q = order[j];
            if (q->ds == dsi && q->size == size && q->kind == K_WAVELET && !q->extended &&
                q->samples == r->samples && q->uniform_row >= 0)
                break;
        }
        if (j < k) continue;
        for (j = 0; j < b->count; j++) {
            const row *q = &b->rows[j];
            if (q->ds != dsi || q->size != size || q->kind != K_WAVELET || q->extended) continue;
            if ((double)q->samples > (1.0 + MATCH_TOLERANCE) * (double)r->samples) continue;
            if (!best || q->mse_ref < best->mse_ref) best = q;
        }
        u = &b->rows[r->uniform_row];
        s = &b->rows[r->skip_row];
        budgets++;
        win = best->mse_ref < u->mse_ref && best->mse_ref < s->mse_ref;
        if (win) wins++;
        else if (best->mse_ref <= u->mse_ref && best->mse_ref <= s->mse_ref) ties++;
        if (!win && !worst[0]) {
            describe(r, d, sizeof d);
            snprintf(worst, sizeof worst,
                     "largest budget without a strict win: %.1f %% of the samples (%s): best wavelet MSE %.4f, "
                     "uniform %.4f, skipping only %.4f",
                     r->samples_pct, d, best->mse_ref, u->mse_ref, s->mse_ref);
        }
        if (md) {
            describe(best, d, sizeof d);
            fmt_mse(m1, sizeof m1, best->mse_ref);
            fmt_mse(m2, sizeof m2, u->mse_ref);
            fmt_mse(m3, sizeof m3, s->mse_ref);
            fprintf(md, "| %.1f | %s | %s | %s (%.1f %%) | %s (%.1f %%) | %s |\n", r->samples_pct,
                    d, m1, m2, u->samples_pct, m3, s->samples_pct,
                    win ? "yes" : (best->mse_ref <= u->mse_ref && best->mse_ref <= s->mse_ref)
                                      ? "tie"
                                      : "**no**");
        }
    }
    free(order);
    t->met = budgets > 0 && wins == budgets;
    snprintf(t->text, sizeof t->text,
             "lower than both baselines at %d of %d budgets, equal (both 0) at %d, higher at "
             "%d%s%s",
             wins, budgets, ties, budgets - wins - ties, worst[0] ? "; " : "", worst);
}

static void md_table_rows(FILE *md, const bench *b, int dsi, uint32_t size)
{
    int i;
    fprintf(md, "| wavelet | rule | skip | E | samples %% | CPU ms | time ratio | wall ratio | MSE ref | "
                "PSNR ref | max diff | MSE d/4 | uniform same samples: MSE | skip-only same "
                "samples: MSE | transform ms | re-threshold ms | max level |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        char m1[32], p1[32], m2[32], mu[32], ms[32];
        if (r->ds != dsi || r->size != size || r->kind != K_WAVELET) continue;
        fmt_mse(m1, sizeof m1, r->mse_ref);
        fmt_psnr(p1, sizeof p1, r->mse_ref);
        fmt_mse(m2, sizeof m2, r->mse_conv);
        if (r->uniform_row >= 0) fmt_mse(mu, sizeof mu, b->rows[r->uniform_row].mse_ref);
        else snprintf(mu, sizeof mu, "-");
        if (r->skip_row >= 0) fmt_mse(ms, sizeof ms, b->rows[r->skip_row].mse_ref);
        else snprintf(ms, sizeof ms, "-");
        fprintf(md, "| %s | %s | %s | %g%s | %.1f | %.2f | %.3f | %.3f | %s | %s | %d | %s | %s | %s | "
                    "%.1f | %.2f | %u |\n",
                wavelet_names[r->wavelet], rule_names[r->rule], r->skip ? "on" : "off",
                (double)r->E, r->extended ? " (ext)" : "", r->samples_pct, r->cpu, r->ratio, r->wall_ratio, m1, p1, r->maxdiff, m2, mu, ms,
                r->analysis_ms, r->rethreshold_ms, (unsigned)r->index_max_level);
    }
}

static void md_baselines(FILE *md, const bench *b, int dsi, uint32_t size)
{
    int i;
    fprintf(md, "| method | step (voxels) | samples %% | CPU ms | wall ms | time ratio | wall "
                "ratio | MSE ref | PSNR ref | max diff | MSE d/4 |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        char m1[32], p1[32], m2[32];
        if (r->ds != dsi || r->size != size || r->kind == K_WAVELET) continue;
        fmt_mse(m1, sizeof m1, r->mse_ref);
        fmt_psnr(p1, sizeof p1, r->mse_ref);
        fmt_mse(m2, sizeof m2, r->mse_conv);
        fprintf(md, "| %s | %.4f | %.1f | %.2f | %.2f | %.3f | %.3f | %s | %s | %d | %s |\n",
                r->kind == K_REF             ? "uniform reference (d)"
                : r->kind == K_CONVERGED     ? "uniform converged (d/4)"
                : r->kind == K_SKIP_AT_D     ? "skipping only, at d"
                : r->kind == K_UNIFORM_MATCH ? "uniform, matched step"
                                             : "skipping only, matched step",
                (double)r->step, r->samples_pct, r->cpu, r->ms, r->ratio, r->wall_ratio, m1, p1,
                r->maxdiff, m2);
    }
}

static void md_paper(FILE *md, const bench *b, int dsi, uint32_t size)
{
    int e, w;
    fprintf(md, "Time saving = 1 - time / reference time (the paper: 1 - t / 9.58 s). Ours: "
                "rule `full` (the paper's rule), without and with empty-space skipping, and for "
                "BL33 also the footprint rule (with the full rule BL33 skips nothing here).\n\n"
                "| E | paper Haar | ours Haar | ours Haar+skip | paper D4 | ours D4 | ours "
                "D4+skip | paper BL33 | ours BL33 | ours BL33+skip | ours BL33 footprint+skip |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (e = 0; e < 5; e++) {
        fprintf(md, "| %g |", (double)paper_E[e]);
        for (w = 0; w < 3; w++) {
            const row *r0 = find_row(b, dsi, size, K_WAVELET, wavelets[w], 0, 0, paper_E[e]);
            const row *r1 = find_row(b, dsi, size, K_WAVELET, wavelets[w], 0, 1, paper_E[e]);
            fprintf(md, " %.0f %% |", 100.0 * (1.0 - paper_seconds[e][w] / paper_ref_seconds));
            if (r0) fprintf(md, " %.0f %% |", 100.0 * (1.0 - r0->ratio));
            else fprintf(md, " - |");
            if (r1) fprintf(md, " %.0f %% |", 100.0 * (1.0 - r1->ratio));
            else fprintf(md, " - |");
            if (w == 2) {
                const row *rf = find_row(b, dsi, size, K_WAVELET, wavelets[w], 1, 1, paper_E[e]);
                if (rf) fprintf(md, " %.0f %% |", 100.0 * (1.0 - rf->ratio));
                else fprintf(md, " - |");
            }
        }
        fputc('\n', md);
    }
    fprintf(md, "\nMSE against the reference (Table 2). Ours: rule `full` (skipping does not "
                "change the image), and `footprint`.\n\n"
                "| E | paper Haar | ours Haar | paper D4 | ours D4 full | ours D4 footprint | "
                "paper BL33 | ours BL33 full | ours BL33 footprint |\n"
                "|---|---|---|---|---|---|---|---|---|\n");
    for (e = 0; e < 5; e++) {
        fprintf(md, "| %g |", (double)paper_E[e]);
        for (w = 0; w < 3; w++) {
            const row *rf = find_row(b, dsi, size, K_WAVELET, wavelets[w], 0, 1, paper_E[e]);
            const row *rp = find_row(b, dsi, size, K_WAVELET, wavelets[w], 1, 1, paper_E[e]);
            char m[32];
            fprintf(md, " %g |", paper_mse[e][w]);
            if (rf) fmt_mse(m, sizeof m, rf->mse_ref);
            else snprintf(m, sizeof m, "-");
            fprintf(md, " %s |", m);
            if (w > 0) {
                if (rp) fmt_mse(m, sizeof m, rp->mse_ref);
                else snprintf(m, sizeof m, "-");
                fprintf(md, " %s |", m);
            }
        }
        fputc('\n', md);
    }
}

/* The lowest MSE among rows of `kind` (and, for wavelet rows, any E) that
 * ran within time ratio t; NULL if none did. */
static const row *best_within(const bench *b, int dsi, uint32_t size, int kind, double t)
{
    const row *best = NULL;
    int i;
    for (i = 0; i < b->count; i++) {
        const row *r = &b->rows[i];
        if (r->ds != dsi || r->size != size || r->kind != kind || !r->timed || r->ratio > t)
            continue;
        if (!best || r->mse_ref < best->mse_ref) best = r;
    }
    return best;
}

/* The same comparison as the budgets, but at equal time instead of equal
 * samples: what each method reaches within a time ratio. */
static void md_equal_time(FILE *md, const bench *b, int dsi, uint32_t size)
{
    static const double budgets[] = {0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.7, 0.8, 0.9, 1.0};
    size_t i;
    fprintf(md, "| time ratio at most | best wavelet setting (any E, incl. extended) | its MSE | "
                "uniform, larger step: best MSE | skipping only, larger step: best MSE | wavelet "
                "lowest? |\n|---|---|---|---|---|---|\n");
    for (i = 0; i < sizeof budgets / sizeof budgets[0]; i++) {
        const row *w = best_within(b, dsi, size, K_WAVELET, budgets[i]);
        const row *u = best_within(b, dsi, size, K_UNIFORM_MATCH, budgets[i]);
        const row *s1 = best_within(b, dsi, size, K_SKIP_MATCH, budgets[i]);
        const row *s2 = best_within(b, dsi, size, K_SKIP_AT_D, budgets[i]);
        const row *sk = !s1 ? s2 : !s2 ? s1 : s2->mse_ref < s1->mse_ref ? s2 : s1;
        char d[96] = "-", mw[32] = "-", mu[32] = "-", ms[32] = "-";
        const char *verdict;
        if (w) {
            describe(w, d, sizeof d);
            fmt_mse(mw, sizeof mw, w->mse_ref);
        }
        if (u) fmt_mse(mu, sizeof mu, u->mse_ref);
        if (sk) fmt_mse(ms, sizeof ms, sk->mse_ref);
        if (!w) verdict = "no wavelet setting this fast";
        else if ((!u || w->mse_ref < u->mse_ref) && (!sk || w->mse_ref < sk->mse_ref)) verdict = "yes";
        else if ((!u || w->mse_ref <= u->mse_ref) && (!sk || w->mse_ref <= sk->mse_ref)) verdict = "tie";
        else verdict = "**no**";
        fprintf(md, "| %.2f | %s | %s | %s | %s | %s |\n", budgets[i], d, mw, mu, ms, verdict);
    }
}

static void copy_file(FILE *md, const char *path, const char *fallback)
{
    FILE *f = path ? fopen(path, "r") : NULL;
    char buf[4096];
    size_t n;
    if (!f) {
        fprintf(md, "%s\n", fallback);
        return;
    }
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) fwrite(buf, 1, n, md);
    fclose(f);
}

typedef struct report_opts {
    char load_start[128], load_end[128];
    const char *command;
    const char *revision;
    const char *machine_path;
    const char *discussion_path;
    const char *fig4_path, *fig4_fp_path, *plot_path;
    uint32_t timing_threads;
    int quick;
    double total_s;
} report_opts;

static void write_report(const bench *b, const dataset *dss, int ds_count, const char *path,
                         const report_opts *ro)
{
    FILE *md = fopen(path, "w");
    int d, si, t;
    if (!md) die("%s: %s", path, strerror(errno));
    fprintf(md, "# wavecast against the paper: Table 1, Table 2, Fig. 4\n\n"
                "Generated by `bench/paper_bench` (bench/paper_bench.c); do not edit by hand, "
                "rerun instead.%s\n\n",
            ro->quick ? " **Quick run (--quick): fewer error bounds, sizes and repetitions; not "
                        "the committed numbers.**"
                      : "");
    fprintf(md, "Command: `%s` (run by `make bench`). Source revision: `%s`. Library built "
                "with CFLAGS `%s`. Total run time %.0f s.\n\nMachine (`lscpu | head`, `date "
                "-u`):\n\n```\n",
            ro->command, ro->revision, BENCH_CFLAGS, ro->total_s);
    copy_file(md, ro->machine_path, "(machine description not given: pass --machine FILE)");
    fprintf(md, "```\n\nLoad average (/proc/loadavg) at the start: %s; at the end: %s.\n",
            ro->load_start, ro->load_end);
    fprintf(md, "\n## Fixed settings (the same for every method)\n\n"
                "- View: `wcast_camera_orbit(volume, azimuth %g, elevation %g, zoom 1, "
                "orthographic)`; background opaque black; shading off.\n"
                "- Base step d = %g voxel; early ray termination at opacity %g; guard %s, built "
                "for d.\n"
                "- Reference: uniform sampling at d, no index, no empty-space skipping. "
                "Converged: uniform at d/4 = %g.\n"
                "- Time: %u thread(s) per render; each candidate timed in interleaved pairs with "
                "the reference (order swapped every other pair, one untimed warm-up render). "
                "**Time ratio = median of the per-pair ratios of process CPU time** "
                "(`CLOCK_PROCESS_CPUTIME_ID`), which, unlike wall time, does not count time "
                "the scheduler gives other processes on a shared machine; the wall-time ratio "
                "is given beside it. Images and sample counts come from a separate render "
                "(bit-identical for any thread count).\n"
                "- MSE: mean of squared differences over R, G, B (0..255) of all pixels; alpha "
                "is 255 everywhere over the opaque background. PSNR = 10 log10(255^2 / MSE).\n"
                "- Baselines at the same samples: `step_voxels` found by bracketed bisection "
                "(in log step) until the samples are within %.0f %% of the wavelet setting's. "
                "Sample counts (and images) of every skipping row come from a render with "
                "`skip_empty = 2`, every empty gap jumped, so they count only points in "
                "occupied blocks; times of the skipping rows are with `skip_empty = 1`, where "
                "the renderer samples the gaps inside a ray's occupied span when the block map "
                "has few (neghip: the uniform loop samples them, the adaptive one jumps them), "
                "except for the skipping baseline, timed with 2 as counted.\n"
                "- Transform ms: `wcast_analysis_create` (median of 3). Re-threshold ms: "
                "`wcast_index_create` from the existing analysis (median of 5). Index build = "
                "their sum.\n\n",
            (double)AZIMUTH, (double)ELEVATION, (double)BASE_STEP, (double)EARLY_TERMINATION,
            b->guard ? "on" : "OFF", (double)CONVERGED_STEP, (unsigned)ro->timing_threads,
            100.0 * MATCH_TOLERANCE);
    for (d = 0; d < ds_count; d++) {
        const dataset *ds = &dss[d];
        int i;
        fprintf(md, "Dataset **%s**: %s, %ux%ux%u uint8. Transfer function (%s): value -> "
                    "r g b opacity per voxel:",
                ds->name, ds->source, (unsigned)ds->dims[0], (unsigned)ds->dims[1],
                (unsigned)ds->dims[2], ds->tf_name);
        for (i = 0; i < (int)ds->tf_count; i++)
            fprintf(md, "%s %g -> %g %g %g %g", i ? ";" : "", (double)ds->tf[i].value,
                    (double)ds->tf[i].r, (double)ds->tf[i].g, (double)ds->tf[i].b,
                    (double)ds->tf[i].opacity);
        fprintf(md, ". Sizes:");
        for (si = 0; si < ds->size_count; si++)
            fprintf(md, " %ux%u (%d pairs)", (unsigned)ds->sizes[si], (unsigned)ds->sizes[si],
                    ds->reps[si]);
        fprintf(md, ".\n\n");
    }

    /* Targets, on the first dataset (the paper's data unless overridden). */
    fprintf(md, "## Targets (dataset %s)\n\n| size | target | result | figures |\n|---|---|---|---|\n",
            dss[0].name);
    for (si = 0; si < dss[0].size_count; si++) {
        uint32_t size = dss[0].sizes[si];
        target_result tr[4];
        static const char *const names[4] = {
            "E=0, guard, skipping: every channel within 1/255, <= 45 % of the time",
            "D4, full, skipping, E=10: MSE <= 1.5 at <= 30 % of the time",
            "some setting at MSE <= 11 in <= 12 % of the time (the paper's headline)",
            "every sample budget: best wavelet setting below both baselines in MSE"};
        target_e0(b, 0, size, &tr[0]);
        target_d4(b, 0, size, &tr[1]);
        target_headline(b, 0, size, 0, &tr[2]);
        target_budgets(b, 0, size, NULL, &tr[3]);
        for (t = 0; t < 4; t++)
            fprintf(md, "| %ux%u | %s | %s | %s |\n", (unsigned)size, (unsigned)size, names[t],
                    tr[t].met ? "**met**" : "**missed**", tr[t].text);
        if (has_extended(b, 0, size)) {
            target_headline(b, 0, size, 1, &tr[2]);
            fprintf(md, "| %ux%u | (not a target) the headline again, allowing the extended E "
                        "bounds | %s | %s |\n",
                    (unsigned)size, (unsigned)size, tr[2].met ? "met" : "missed", tr[2].text);
        }
    }
    fprintf(md, "\nWhere the time goes: a least-squares fit over every timed row of its median CPU "
                "ms (one thread), ms = fixed + a * samples + b * grid points skipped in empty "
                "blocks + c * grid points skipped by long steps + e * samples taken by the "
                "adaptive (index) march. `fixed / reference` is the time ratio no setting can "
                "go below, however few samples it takes; e is what a sample costs on top when "
                "the march reads the index. (Main dataset only: on the others the terms are too "
                "collinear to separate.)\n\n"
                "| dataset | size | fixed ms | fixed / reference | ns per sample (a) | ns per "
                "empty-skipped point (b) | ns per adaptively skipped point (c) | extra ns per "
                "adaptive sample (e) | R^2 | rows |\n"
                "|---|---|---|---|---|---|---|---|---|---|\n");
    for (si = 0; si < dss[0].size_count; si++) {
        double c[FIT_TERMS], r2;
        int n = fit_time(b, 0, dss[0].sizes[si], c, &r2);
        const row *ref = find_row(b, 0, dss[0].sizes[si], K_REF, 0, 0, 0, 0.0f);
        if (n < 2 * FIT_TERMS || !ref) continue;
        fprintf(md, "| %s | %ux%u | %.2f | %.1f %% | %.2f | %.2f | %.2f | %.2f | %.4f | %d |\n",
                dss[0].name, (unsigned)dss[0].sizes[si], (unsigned)dss[0].sizes[si], c[0],
                100.0 * c[0] / ref->cpu, c[1] * 1e6, c[2] * 1e6, c[3] * 1e6, c[4] * 1e6, r2, n);
    }
    fprintf(md, "\n");
    copy_file(md, ro->discussion_path, "");

    fprintf(md, "\n## The paper's figures beside ours (%s, %ux%u)\n\n", dss[0].name,
            (unsigned)dss[0].sizes[0], (unsigned)dss[0].sizes[0]);
    md_paper(md, b, 0, dss[0].sizes[0]);
    fprintf(md, "\nThe paper's times are on a 174 MHz SGI O2 in 1998 with VolVis; ours are on the "
                "machine above, so only ratios compare. Our reference uses early ray "
                "termination, as the paper's did.\n\n");
    fprintf(md, "Fig. 4 contact sheet (rule full, no skipping; skipping leaves the image "
                "unchanged): `%s`; the same with rule footprint: `%s`. Quality against time: "
                "`%s`.\n\n![Fig. 4](../%s)\n\n![MSE against time](../%s)\n\n",
            ro->fig4_path, ro->fig4_fp_path, ro->plot_path, ro->fig4_path, ro->plot_path);

    for (d = 0; d < ds_count; d++)
        for (si = 0; si < dss[d].size_count; si++) {
            uint32_t size = dss[d].sizes[si];
            target_result tr;
            fprintf(md, "## %s, %ux%u: every setting\n\n", dss[d].name, (unsigned)size,
                    (unsigned)size);
            md_table_rows(md, b, d, size);
            fprintf(md, "\nReference, converged and baselines:\n\n");
            md_baselines(md, b, d, size);
            fprintf(md, "\nSample budgets (best wavelet setting with at most the budget's "
                        "samples + 1 %%, against both baselines matched to the budget):\n\n");
            target_budgets(b, d, size, md, &tr);
            fprintf(md, "\n%s.\n\n", tr.text);
            fprintf(md, "At equal time instead (not a target; the baselines' points are the "
                        "matched renders above, plus skipping alone at d):\n\n");
            md_equal_time(md, b, d, size);
            fprintf(md, "\n");
        }
    if (fclose(md) != 0) die("%s: write failed", path);
    fprintf(stderr, "wrote %s\n", path);
}

/* ---- Command line ---------------------------------------------------------------- */

static void read_loadavg(char *out, size_t n)
{
    FILE *f = fopen("/proc/loadavg", "r");
    snprintf(out, n, "unknown");
    if (f) {
        if (fgets(out, (int)n, f)) out[strcspn(out, "\n")] = 0;
        fclose(f);
    }
}

static void usage(void)
{
    fputs("usage: paper_bench [options]\n"
          "  --volume FILE --dims X,Y,Z  raw uint8 volume (default: ../shared/data/"
          "neghip_64x64x64_uint8.raw, else the built-in protein)\n"
          "  --errors E1,E2,...          error bounds (default 0,1,3,5,10)\n"
          "  --extra-errors LIST|none    extended bounds, skipping on only, main dataset only,\n"
          "                              kept out of the targets (default 20,40,80)\n"
          "  --sizes N1,N2               image sizes (default 150,512)\n"
          "  --reps N                    timing pairs per setting (default 9 at <= 256, 5 above)\n"
          "  --threads N                 threads per timed render (default 1)\n"
          "  --no-guard                  build indices without the guard\n"
          "  --no-ml                     skip the Marschner-Lobb run\n"
          "  --quick                     E 0,3,10, size 150, 3 pairs, no extended E (unless given)\n"
          "  --md FILE --csv FILE        report and CSV (default bench/paper.md, .csv)\n"
          "  --fig4 FILE --fig4-footprint FILE   contact sheets (default docs/fig4.png, "
          "docs/fig4_footprint.png)\n"
          "  --plot-data PREFIX          gnuplot data PREFIX_<size>.dat (default bench/plot)\n"
          "  --plot-png FILE             the plot's name, for the report (docs/quality_speed.png)\n"
          "  --machine FILE              machine description to embed in the report\n"
          "  --discussion FILE           hand-written notes to embed after the targets\n"
          "  --revision TEXT             source revision to name in the report\n",
          stderr);
}

static int parse_list(const char *s, float *out, int max)
{
    int n = 0;
    char *end;
    while (*s && n < max) {
        double v = strtod(s, &end);
        if (end == s || !isfinite(v)) return -1;
        out[n++] = (float)v;
        s = end;
        if (*s == ',') s++;
        else if (*s) return -1;
    }
    return n;
}

int main(int argc, char **argv)
{
    const char *volume_path = NULL, *md_path = "bench/paper.md", *csv_path = "bench/paper.csv";
    const char *fig4_path = "docs/fig4.png", *fig4_fp_path = "docs/fig4_footprint.png";
    const char *plot_prefix = "bench/plot", *plot_png = "docs/quality_speed.png";
    const char *machine_path = NULL, *discussion_path = NULL, *revision = "not given";
    const char *default_neghip = "../shared/data/neghip_64x64x64_uint8.raw";
    float errors[2 * MAX_ERRORS] = {0.0f, 1.0f, 3.0f, 5.0f, 10.0f}, sizes_f[MAX_SIZES], dims_f[3];
    float extra[MAX_ERRORS] = {20.0f, 40.0f, 80.0f};
    int extra_count = 3, errors_given = 0, sizes_given = 0;
    uint32_t sizes[MAX_SIZES] = {150, 512}, dims[3] = {64, 64, 64};
    int error_count = 5, size_count = 2, reps = 0, quick = 0, ml = 1, have_dims = 0, i, d, total;
    uint32_t threads = 1;
    dataset dss[MAX_DATASETS];
    int ds_count = 0;
    bench b;
    char command[2048];
    size_t len = 0;
    double t0 = now_ms();
    report_opts ro;

    memset(&b, 0, sizeof b);
    memset(&ro, 0, sizeof ro);
    read_loadavg(ro.load_start, sizeof ro.load_start);
    b.guard = 1;
    len += (size_t)snprintf(command, sizeof command, "%s", argv[0]);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (len < sizeof command)
            len += (size_t)snprintf(command + len, sizeof command - len, " %s", a);
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage();
            return 0;
        } else if (!strcmp(a, "--quick")) {
            quick = 1;
        } else if (!strcmp(a, "--no-ml")) {
            ml = 0;
        } else if (!strcmp(a, "--no-guard")) {
            b.guard = 0;
        } else if (v && (!strcmp(a, "--volume") || !strcmp(a, "--dims") || !strcmp(a, "--errors") ||
                         !strcmp(a, "--sizes") || !strcmp(a, "--reps") || !strcmp(a, "--threads") ||
                         !strcmp(a, "--md") || !strcmp(a, "--csv") || !strcmp(a, "--fig4") ||
                         !strcmp(a, "--fig4-footprint") || !strcmp(a, "--plot-data") ||
                         !strcmp(a, "--plot-png") || !strcmp(a, "--machine") ||
                         !strcmp(a, "--discussion") || !strcmp(a, "--extra-errors") ||
                         !strcmp(a, "--revision"))) {
            if (len < sizeof command)
                len += (size_t)snprintf(command + len, sizeof command - len, " %s", v);
            i++;
            if (!strcmp(a, "--volume")) volume_path = v;
            else if (!strcmp(a, "--dims")) {
                int k;
                if (parse_list(v, dims_f, 3) != 3) die("--dims wants X,Y,Z");
                for (k = 0; k < 3; k++) {
                    if (!(dims_f[k] >= 1.0f && dims_f[k] <= 4096.0f) || dims_f[k] != floorf(dims_f[k]))
                        die("--dims: %g is not a size in 1..4096", (double)dims_f[k]);
                    dims[k] = (uint32_t)dims_f[k];
                }
                have_dims = 1;
            } else if (!strcmp(a, "--errors")) {
                int k;
                errors_given = 1;
                error_count = parse_list(v, errors, MAX_ERRORS);
                if (error_count <= 0) die("--errors wants a list like 0,1,3,5,10");
                for (k = 0; k < error_count; k++)
                    if (errors[k] < 0.0f) die("--errors: E must be >= 0");
            } else if (!strcmp(a, "--extra-errors")) {
                int k;
                if (!strcmp(v, "none")) extra_count = 0;
                else if ((extra_count = parse_list(v, extra, MAX_ERRORS)) <= 0)
                    die("--extra-errors wants a list like 20,40,80 or none");
                for (k = 0; k < extra_count; k++)
                    if (extra[k] < 0.0f) die("--extra-errors: E must be >= 0");
            } else if (!strcmp(a, "--sizes")) {
                int k;
                sizes_given = 1;
                size_count = parse_list(v, sizes_f, MAX_SIZES);
                if (size_count <= 0) die("--sizes wants a list like 150,512");
                for (k = 0; k < size_count; k++) {
                    if (!(sizes_f[k] >= 8.0f && sizes_f[k] <= 4096.0f)) die("--sizes: 8..4096");
                    sizes[k] = (uint32_t)sizes_f[k];
                }
            } else if (!strcmp(a, "--reps")) {
                reps = atoi(v);
                if (reps < 1 || reps > 64) die("--reps: 1..64");
            } else if (!strcmp(a, "--threads")) {
                int n = atoi(v);
                if (n < 0 || n > 256) die("--threads: 0..256");
                threads = (uint32_t)n;
            } else if (!strcmp(a, "--md")) md_path = v;
            else if (!strcmp(a, "--csv")) csv_path = v;
            else if (!strcmp(a, "--fig4")) fig4_path = v;
            else if (!strcmp(a, "--fig4-footprint")) fig4_fp_path = v;
            else if (!strcmp(a, "--plot-data")) plot_prefix = v;
            else if (!strcmp(a, "--plot-png")) plot_png = v;
            else if (!strcmp(a, "--machine")) machine_path = v;
            else if (!strcmp(a, "--discussion")) discussion_path = v;
            else if (!strcmp(a, "--revision")) revision = v;
        } else {
            usage();
            die("unknown or incomplete option '%s'", a);
        }
    }
    if (quick) { /* shorter defaults; explicit options still win */
        static const float quick_errors[3] = {0.0f, 3.0f, 10.0f};
        if (!errors_given) {
            memcpy(errors, quick_errors, sizeof quick_errors);
            error_count = 3;
        }
        extra_count = 0;
        if (!sizes_given) {
            size_count = 1;
            sizes[0] = 150;
        }
        if (!reps) reps = 3;
    }
    if (volume_path && !have_dims) die("--volume needs --dims X,Y,Z");
    b.timing_threads = threads;
    b.fig_size = sizes[0];

    /* The main dataset. */
    {
        dataset *ds = &dss[ds_count++];
        memset(ds, 0, sizeof *ds);
        if (volume_path) {
            ds->voxels = read_raw(volume_path, dims);
            if (!ds->voxels) die("%s: %s", volume_path, strerror(errno));
            snprintf(ds->name, sizeof ds->name, "volume");
            snprintf(ds->source, sizeof ds->source, "`%s` (given by --volume)", volume_path);
            memcpy(ds->dims, dims, sizeof dims);
        } else {
            uint32_t nd[3] = {64, 64, 64};
            memcpy(ds->dims, nd, sizeof nd);
            ds->voxels = read_raw(default_neghip, nd);
            if (ds->voxels) {
                ds->paper_data = 1;
                snprintf(ds->name, sizeof ds->name, "neghip");
                snprintf(ds->source, sizeof ds->source,
                         "`%s`, the paper's dataset (negative potential of a high-potential iron "
                         "protein, VolVis)",
                         default_neghip);
            } else {
                ds->voxels = (uint8_t *)xmalloc(64 * 64 * 64);
                if (!wcast_builtin_protein(64, ds->voxels)) die("built-in volume failed");
                snprintf(ds->name, sizeof ds->name, "builtin");
                snprintf(ds->source, sizeof ds->source,
                         "the built-in protein potential (`wcast_builtin_protein(64)`): %s was "
                         "not found, so the paper's own data was NOT used",
                         default_neghip);
            }
        }
        ds->tf = potential_tf;
        ds->tf_count = (uint32_t)(sizeof potential_tf / sizeof potential_tf[0]);
        ds->tf_name = "the project's potential preset";
        ds->size_count = size_count;
        for (i = 0; i < size_count; i++) {
            ds->sizes[i] = sizes[i];
            ds->reps[i] = reps ? reps : sizes[i] <= 256 ? 9 : 5;
        }
    }
    if (ml) {
        dataset *ds = &dss[ds_count++];
        memset(ds, 0, sizeof *ds);
        ds->dims[0] = ds->dims[1] = ds->dims[2] = 41;
        ds->voxels = marschner_lobb(41);
        snprintf(ds->name, sizeof ds->name, "marschner-lobb");
        snprintf(ds->source, sizeof ds->source,
                 "Marschner-Lobb test signal generated here (f_M = 6, alpha = 0.25, on "
                 "[-1, 1]^3, quantised to 0..255)");
        ds->tf = ml_tf;
        ds->tf_count = (uint32_t)(sizeof ml_tf / sizeof ml_tf[0]);
        ds->tf_name = "a tent around the iso-level 0.5";
        ds->size_count = 1;
        ds->sizes[0] = 150;
        ds->reps[0] = reps ? reps : 5;
    }
    for (d = 0; d < ds_count; d++) {
        dataset_open(&dss[d]);
        fprintf(stderr, "dataset %s (%ux%ux%u)\n", dss[d].name, (unsigned)dss[d].dims[0],
                (unsigned)dss[d].dims[1], (unsigned)dss[d].dims[2]);
        /* The extended bounds (beyond the sweep) on the main dataset only. */
        total = error_count;
        if (d == 0) {
            int k;
            for (k = 0; k < extra_count; k++) {
                int e, dup = 0;
                for (e = 0; e < total; e++) dup |= errors[e] == extra[k];
                if (!dup) errors[total++] = extra[k];
            }
        }
        run_dataset(&b, d, &dss[d], errors, error_count, total);
    }

    write_csv(&b, dss, csv_path);
    write_contact_sheet(&b, 0, &dss[0], WCAST_RULE_FULL, 0, errors, error_count, fig4_path);
    write_contact_sheet(&b, 0, &dss[0], WCAST_RULE_FOOTPRINT, 0, errors, error_count,
                        fig4_fp_path);
    /* One data file per panel, and PREFIX.gp naming them for bench/plot.gp. */
    {
        char path[4096], files[4096] = "", titles[4096] = "", blocks[256] = "";
        size_t fl = 0, tl = 0, bl = 0;
        FILE *f;
        for (d = 0; d < ds_count; d++)
            for (i = 0; i < dss[d].size_count; i++) {
                if (strlen(plot_prefix) > 3000) die("--plot-data: prefix too long");
                snprintf(path, sizeof path, "%.3000s_%.60s_%u.dat", plot_prefix, dss[d].name,
                         (unsigned)dss[d].sizes[i]);
                int nb = write_plot_data(&b, d, dss[d].sizes[i], path, d == 0 && dss[0].paper_data);
                if (bl < sizeof blocks)
                    bl += (size_t)snprintf(blocks + bl, sizeof blocks - bl, "%s%d", bl ? " " : "",
                                           nb);
                if (fl < sizeof files)
                    fl += (size_t)snprintf(files + fl, sizeof files - fl, "%s%s", fl ? " " : "",
                                           path);
                if (tl < sizeof titles)
                    tl += (size_t)snprintf(titles + tl, sizeof titles - tl, "%s%s_%ux%u",
                                           tl ? " " : "", dss[d].name, (unsigned)dss[d].sizes[i],
                                           (unsigned)dss[d].sizes[i]);
            }
        snprintf(path, sizeof path, "%.3000s.gp", plot_prefix);
        f = fopen(path, "w");
        if (!f) die("%s: %s", path, strerror(errno));
        fprintf(f, "# written by paper_bench: the panels of bench/plot.gp\n"
                   "panel_files = \"%s\"\npanel_titles = \"%s\"\npanel_blocks = \"%s\"\n",
                files, titles, blocks);
        if (fclose(f) != 0) die("%s: write failed", path);
    }
    read_loadavg(ro.load_end, sizeof ro.load_end);
    ro.command = command;
    ro.revision = revision;
    ro.machine_path = machine_path;
    ro.discussion_path = discussion_path;
    ro.fig4_path = fig4_path;
    ro.fig4_fp_path = fig4_fp_path;
    ro.plot_path = plot_png;
    ro.timing_threads = threads;
    ro.quick = quick;
    ro.total_s = (now_ms() - t0) * 1e-3;
    write_report(&b, dss, ds_count, md_path, &ro);

    for (i = 0; i < b.count; i++) free(b.rows[i].image);
    free(b.rows);
    for (d = 0; d < ds_count; d++) {
        wcast_volume_destroy(dss[d].vol);
        free(dss[d].voxels);
    }
    return 0;
}

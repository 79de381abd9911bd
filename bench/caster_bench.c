/*
 * caster_bench.c -- `make bench-caster`: the ray caster's own speed, in
 * samples per second per core (issue 5, "against the machine").
 *
 * For each volume (built-in 64^3, the paper's neghip if present, built-in
 * 256^3 cached in the build dir) at 512x512 it renders, side by side in one
 * run (cases interleaved, repetitions, medians of CPU time):
 *   uniform without and with empty-space skipping, D4 full + guard at E = 0
 *   and E = 10 without and with skipping, each with shading off, on, and on
 *   from precomputed gradients (shading 2: the same pixels);
 * and prints CPU ms per frame, samples per frame, M samples/s per core, and
 * the time as a fraction of the uniform reference without skipping (the
 * issue-4 ratio). Then thread scaling: wall time with 1 and 2 threads.
 * Not part of make check: speed is never asserted in a test.
 */
#include "builtin.h"
#include "wavecast.h"

#include <stdarg.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define IMAGE 512u
#define STEP 0.5f
#define MAX_REPS 64

/* The project's potential preset (as bench/paper_bench.c). */
static const wcast_tf_point potential_tf[] = {
    {0.0f, 0.0f, 0.0f, 0.0f, 0.0f},    {20.0f, 0.1f, 0.2f, 0.9f, 0.0f},
    {40.0f, 0.2f, 0.4f, 1.0f, 0.02f},  {80.0f, 0.2f, 0.9f, 0.3f, 0.08f},
    {140.0f, 1.0f, 0.6f, 0.1f, 0.25f}, {255.0f, 1.0f, 0.1f, 0.05f, 0.9f},
};

static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "caster_bench: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    exit(1);
}

static double clock_ms(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* The 1-minute load average, or "?" (Linux /proc). */
static const char *load_average(void)
{
    static char text[32];
    FILE *f = fopen("/proc/loadavg", "r");
    snprintf(text, sizeof text, "?");
    if (f) {
        if (fscanf(f, "%31s", text) != 1) snprintf(text, sizeof text, "?");
        fclose(f);
    }
    return text;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(const double *v, int n)
{
    double s[MAX_REPS];
    memcpy(s, v, (size_t)n * sizeof *s);
    qsort(s, (size_t)n, sizeof *s, cmp_double);
    return n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

typedef struct volume_case {
    char name[64];
    uint32_t n[3];
    uint8_t *voxels;
    wcast_volume *vol;
    wcast_analysis *an;
    wcast_index *idx[2];       /* E = 0, E = 10 */
    wcast_camera cam;
} volume_case;

typedef struct mode_case {
    const char *name;
    int adaptive;              /* 0 uniform, 1 E=0, 2 E=10 */
    uint32_t skip, shading;
    wcast_renderer *r;
    double cpu[MAX_REPS];
    wcast_counters counters;
} mode_case;

static const float error_bounds[2] = {0.0f, 10.0f};

/* The renderer's shading values measured, and how the tables name them. */
#define SHADINGS 3
static const char *const shading_names[SHADINGS] = {"off", "on", "on, gradients"};

/* What the targets of issues 4 and 5 need, per volume and shading. */
typedef struct summary {
    char name[64];
    double ref_rate[SHADINGS];       /* uniform, no skipping: M samples/s per core */
    double e0_skip_ratio[SHADINGS];  /* D4 E=0 + guard + skipping, time / reference */
    double e10_skip_ratio[SHADINGS]; /* D4 E=10 + guard + skipping, time / reference */
    double gradients_over_1;         /* D4 E=10 + skipping, time with shading 2 / shading 1 */
    double speedup[2];         /* 2 threads over 1: reference, E=0 + skipping */
} summary;
static summary summaries[3];
static int summary_count;

static uint8_t *read_file(const char *path, size_t bytes)
{
    FILE *f = fopen(path, "rb");
    uint8_t *p;
    if (!f) return NULL;
    p = (uint8_t *)malloc(bytes);
    if (!p || fread(p, 1, bytes, f) != bytes || fgetc(f) != EOF) {
        free(p);
        p = NULL;
    }
    fclose(f);
    return p;
}

/* The built-in volume of edge n, from cache_dir if there, else generated
 * (and saved there for next time). */
static uint8_t *builtin(uint32_t n, const char *cache_dir)
{
    char path[1024];
    size_t bytes = (size_t)n * n * n;
    uint8_t *p;
    snprintf(path, sizeof path, "%s/builtin_protein_%u.raw", cache_dir, (unsigned)n);
    if ((p = read_file(path, bytes)) != NULL) return p;
    if (!(p = (uint8_t *)malloc(bytes)) || !wcast_builtin_protein(n, p))
        die("cannot make the built-in %u^3 volume", (unsigned)n);
    {
        FILE *f = fopen(path, "wb");
        if (f) {
            if (fwrite(p, 1, bytes, f) != bytes) fprintf(stderr, "caster_bench: cannot cache %s\n", path);
            fclose(f);
        }
    }
    return p;
}

static void volume_open(volume_case *vc)
{
    wcast_error err;
    wcast_volume_desc vd;
    wcast_analysis_options ao;
    int e;
    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.sample_type = WCAST_SAMPLE_UINT8;
    memcpy(vd.dims, vc->n, sizeof vd.dims);
    vd.samples = vc->voxels;
    vd.ownership = WCAST_BORROW;
    if (wcast_volume_create(&vd, &vc->vol, &err) != WCAST_OK) die("%s: %s", vc->name, err.message);
    wcast_analysis_options_init(&ao);
    ao.wavelet = WCAST_WAVELET_D4;
    if (wcast_analysis_create(vc->vol, &ao, &vc->an, &err) != WCAST_OK)
        die("%s: analysis: %s", vc->name, err.message);
    for (e = 0; e < 2; e++) {
        wcast_index_options io;
        wcast_index_options_init(&io);
        io.error_bound = error_bounds[e];
        io.guard = 1;
        io.guard_step_voxels = STEP;
        if (wcast_index_create(vc->an, &io, &vc->idx[e], &err) != WCAST_OK)
            die("%s: index: %s", vc->name, err.message);
    }
    if (wcast_camera_orbit(vc->vol, 30.0f, 20.0f, 1.0f, 0.0f, &vc->cam, &err) != WCAST_OK)
        die("%s: camera: %s", vc->name, err.message);
}

static void volume_close(volume_case *vc)
{
    wcast_index_destroy(vc->idx[0]);
    wcast_index_destroy(vc->idx[1]);
    wcast_analysis_destroy(vc->an);
    wcast_volume_destroy(vc->vol);
    free(vc->voxels);
}

static wcast_renderer *make_renderer(const volume_case *vc, const mode_case *mc)
{
    wcast_error err;
    wcast_render_options ro;
    wcast_renderer *r;
    wcast_error_init(&err);
    wcast_render_options_init(&ro);
    ro.mode = mc->adaptive ? WCAST_MODE_ADAPTIVE : WCAST_MODE_UNIFORM;
    ro.step_voxels = STEP;
    ro.tf_points = potential_tf;
    ro.tf_point_count = (uint32_t)(sizeof potential_tf / sizeof potential_tf[0]);
    ro.early_termination = 0.99f;
    ro.skip_empty = mc->skip;
    ro.shading = mc->shading;
    if (wcast_renderer_create(vc->vol, mc->adaptive ? vc->idx[mc->adaptive - 1] : NULL, &ro, &r,
                              &err) != WCAST_OK)
        die("%s: renderer %s: %s", vc->name, mc->name, err.message);
    return r;
}

/* One frame; returns CPU ms of the process (all threads), wall ms in *wall. */
static double render(const volume_case *vc, const wcast_renderer *r, uint32_t threads,
                     uint8_t *rgba, wcast_counters *c, double *wall)
{
    wcast_error err;
    wcast_frame fr;
    wcast_image_options io;
    double c0, t0, c1, t1;
    wcast_error_init(&err);
    wcast_frame_init(&fr, IMAGE, IMAGE, rgba);
    wcast_image_options_init(&io);
    io.threads = threads;
    c0 = clock_ms(CLOCK_PROCESS_CPUTIME_ID);
    t0 = clock_ms(CLOCK_MONOTONIC);
    if (wcast_render_image(r, &vc->cam, &fr, &io, c, &err) != WCAST_OK)
        die("%s: render: %s", vc->name, err.message);
    t1 = clock_ms(CLOCK_MONOTONIC);
    c1 = clock_ms(CLOCK_PROCESS_CPUTIME_ID);
    if (wall) *wall = t1 - t0;
    return c1 - c0;
}

static const mode_case mode_template[] = {
    {"uniform, no skipping (reference)", 0, 0, 0, NULL, {0}, {0}},
    {"uniform + skipping", 0, 1, 0, NULL, {0}, {0}},
    {"D4 E=0 + guard", 1, 0, 0, NULL, {0}, {0}},
    {"D4 E=0 + guard + skipping", 1, 1, 0, NULL, {0}, {0}},
    {"D4 E=10 + guard", 2, 0, 0, NULL, {0}, {0}},
    {"D4 E=10 + guard + skipping", 2, 1, 0, NULL, {0}, {0}},
};
#define MODES (sizeof mode_template / sizeof mode_template[0])

static void bench_volume(FILE *md, volume_case *vc, int reps, uint8_t *rgba)
{
    const int thread_reps = 3 * reps < MAX_REPS ? 3 * reps : MAX_REPS;
    mode_case mc[SHADINGS][MODES];
    size_t s, k;
    int rep;
    summary *sm;
    volume_open(vc);
    fprintf(md, "\n## %s (%ux%ux%u), %ux%u, one thread\n\n", vc->name, (unsigned)vc->n[0],
            (unsigned)vc->n[1], (unsigned)vc->n[2], IMAGE, IMAGE);
    fprintf(md, "| shading | mode | CPU ms (median) | samples/frame | M samples/s per core |"
                " time / reference | samples / reference |\n|---|---|---|---|---|---|---|\n");
    for (s = 0; s < SHADINGS; s++)
        for (k = 0; k < MODES; k++) {
            mc[s][k] = mode_template[k];
            mc[s][k].shading = (uint32_t)s;
            mc[s][k].r = make_renderer(vc, &mc[s][k]);
            render(vc, mc[s][k].r, 1, rgba, &mc[s][k].counters, NULL); /* warm-up */
        }
    /* Interleaved: every repetition renders each case once. */
    for (rep = 0; rep < reps; rep++)
        for (s = 0; s < SHADINGS; s++)
            for (k = 0; k < MODES; k++) mc[s][k].cpu[rep] = render(vc, mc[s][k].r, 1, rgba, NULL, NULL);
    sm = &summaries[summary_count++];
    snprintf(sm->name, sizeof sm->name, "%s", vc->name);
    sm->gradients_over_1 = median(mc[2][5].cpu, reps) / median(mc[1][5].cpu, reps);
    for (s = 0; s < SHADINGS; s++) {
        double ref_ms = median(mc[s][0].cpu, reps);
        sm->ref_rate[s] = (double)mc[s][0].counters.samples / ref_ms * 1e-3;
        sm->e0_skip_ratio[s] = median(mc[s][3].cpu, reps) / ref_ms;
        sm->e10_skip_ratio[s] = median(mc[s][5].cpu, reps) / ref_ms;
        double ref_samples = (double)mc[s][0].counters.samples;
        for (k = 0; k < MODES; k++) {
            double ms = median(mc[s][k].cpu, reps);
            double samples = (double)mc[s][k].counters.samples;
            fprintf(md, "| %s | %s | %.1f | %.0f | %.1f | %.3f | %.3f |\n", shading_names[s],
                    mc[s][k].name, ms, samples, samples / ms * 1e-3, ms / ref_ms,
                    samples / ref_samples);
            printf("%s %s shading %s: %.1f ms, %.1f M samples/s, %.3f of the reference time\n",
                   vc->name, mc[s][k].name, shading_names[s], ms, samples / ms * 1e-3,
                   ms / ref_ms);
        }
    }
    /* Thread scaling, shading off: reference and D4 E=0 + skipping. */
    /* Thread scaling is wall time, which other jobs on a shared machine can
     * only lengthen: 1- and 2-thread frames alternate, three times as many
     * as the other measurements, and the speed-up is taken from each one's
     * fastest frame (the least disturbed); the medians are shown beside. */
    fprintf(md, "\nThreads (shading off): wall ms per frame, fastest and median of %d alternating"
                " frames each, speed-up of 2 threads over 1 from the fastest (median beside),"
                " CPU ms of all threads (median).\n\n| mode | 1 thread ms (median) |"
                " 2 threads ms (median) | speed-up (medians) | 2-thread CPU ms |\n"
                "|---|---|---|---|---|\n",
            thread_reps);
    for (k = 0; k < MODES; k += 3) {
        double w1[MAX_REPS], w2[MAX_REPS], c2[MAX_REPS], b1 = HUGE_VAL, b2 = HUGE_VAL, m1, m2;
        for (rep = 0; rep < thread_reps; rep++) {
            (void)render(vc, mc[0][k].r, 1, rgba, NULL, &w1[rep]);
            c2[rep] = render(vc, mc[0][k].r, 2, rgba, NULL, &w2[rep]);
            if (w1[rep] < b1) b1 = w1[rep];
            if (w2[rep] < b2) b2 = w2[rep];
        }
        m1 = median(w1, thread_reps);
        m2 = median(w2, thread_reps);
        fprintf(md, "| %s | %.1f (%.1f) | %.1f (%.1f) | %.2fx (%.2fx) | %.1f |\n", mc[0][k].name, b1,
                m1, b2, m2, b1 / b2, m1 / m2, median(c2, thread_reps));
        sm->speedup[k / 3] = b1 / b2;
        printf("%s %s threads: 1: %.1f ms, 2: %.1f ms (fastest), %.2fx\n", vc->name,
               mc[0][k].name, b1, b2, b1 / b2);
    }
    for (s = 0; s < SHADINGS; s++)
        for (k = 0; k < MODES; k++) wcast_renderer_destroy(mc[s][k].r);
    volume_close(vc);
    fflush(md);
}

int main(int argc, char **argv)
{
    const char *cache = ".", *md_path = NULL, *machine = "(not given)", *command = "(not given)";
    const char *revision = "(not given)", *neghip = "../shared/data/neghip_64x64x64_uint8.raw";
    int reps = 5, quick = 0, a;
    FILE *md = stdout;
    uint8_t *rgba;
    volume_case vc;
    time_t now = time(NULL);
    char when[64];
    for (a = 1; a < argc; a++) {
        const char *next = a + 1 < argc ? argv[a + 1] : NULL;
        if (!strcmp(argv[a], "--quick")) quick = 1;
        else if (!strcmp(argv[a], "--reps") && next) reps = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--cache") && next) cache = argv[++a];
        else if (!strcmp(argv[a], "--md") && next) md_path = argv[++a];
        else if (!strcmp(argv[a], "--machine") && next) machine = argv[++a];
        else if (!strcmp(argv[a], "--command") && next) command = argv[++a];
        else if (!strcmp(argv[a], "--revision") && next) revision = argv[++a];
        else if (!strcmp(argv[a], "--neghip") && next) neghip = argv[++a];
        else {
            fprintf(stderr,
                    "usage: %s [--quick] [--reps N] [--cache DIR] [--md FILE] [--machine S]"
                    " [--command S] [--revision S] [--neghip FILE]\n",
                    argv[0]);
            return 2;
        }
    }
    if (reps < 1 || reps > MAX_REPS) die("--reps must be 1..%d", MAX_REPS);
    if (md_path && !(md = fopen(md_path, "w"))) die("cannot write %s", md_path);
    if (!(rgba = (uint8_t *)malloc(4u * IMAGE * IMAGE))) die("out of memory");
    strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", gmtime(&now));
    fprintf(md, "# wavecast ray caster speed (bench/caster_bench.c)\n\n"
                "- Written %s by `%s`, revision %s.\n- Machine: %s.\n"
                "- Library %s; step d = %g voxel, early termination 0.99, orthographic orbit"
                " (azimuth 30, elevation 20, zoom 1), the potential preset transfer function,"
                " %ux%u pixels.\n"
                "- Times are CPU-time medians of %d interleaved repetitions (the machine is shared"
                " and noisy); samples/s per core = samples per frame / CPU time. \"time /"
                " reference\" is the issue-4 ratio (reference: uniform without skipping, same"
                " shading).\n",
            when, command, revision, machine, wcast_version_string(), (double)STEP, IMAGE, IMAGE,
            reps);

    memset(&vc, 0, sizeof vc);
    snprintf(vc.name, sizeof vc.name, "built-in protein 64^3");
    vc.n[0] = vc.n[1] = vc.n[2] = 64;
    vc.voxels = builtin(64, cache);
    bench_volume(md, &vc, reps, rgba);

    memset(&vc, 0, sizeof vc);
    snprintf(vc.name, sizeof vc.name, "neghip 64^3");
    vc.n[0] = vc.n[1] = vc.n[2] = 64;
    if ((vc.voxels = read_file(neghip, 64u * 64u * 64u)) != NULL) bench_volume(md, &vc, reps, rgba);
    else fprintf(md, "\n(neghip: %s not found, skipped)\n", neghip);

    if (!quick) {
        memset(&vc, 0, sizeof vc);
        snprintf(vc.name, sizeof vc.name, "built-in protein 256^3");
        vc.n[0] = vc.n[1] = vc.n[2] = 256;
        vc.voxels = builtin(256, cache);
        bench_volume(md, &vc, reps > 3 ? 3 : reps, rgba);
    }
    {
        int v;
        fprintf(md, "\n## Against the targets (this run)\n\n"
                    "Issue 5: uniform without skipping >= 120 M samples/s per core on 64^3, two"
                    " threads >= 1.9x one at 512x512. Issue 4 (ratios to the uniform reference"
                    " without skipping, same shading; the issue measures neghip): D4 E=0 + guard +"
                    " skipping <= 0.45, D4 E=10 + skipping <= 0.30.\n\n"
                    "| volume | shading | reference M samples/s | E=0+skip / ref | E=10+skip / ref |"
                    " 2 threads (ref) | 2 threads (E=0+skip) |\n|---|---|---|---|---|---|---|\n");
        for (v = 0; v < summary_count; v++) {
            const summary *q = &summaries[v];
            int sh;
            for (sh = 0; sh < SHADINGS; sh++)
                fprintf(md, "| %s | %s | %.1f %s | %.3f %s | %.3f %s | %.2fx %s | %.2fx %s |\n",
                        q->name, shading_names[sh], q->ref_rate[sh],
                        sh ? "" : q->ref_rate[sh] >= 120.0 ? "met" : "**missed**",
                        q->e0_skip_ratio[sh], q->e0_skip_ratio[sh] <= 0.45 ? "met" : "**missed**",
                        q->e10_skip_ratio[sh], q->e10_skip_ratio[sh] <= 0.30 ? "met" : "**missed**",
                        q->speedup[0], sh ? "" : q->speedup[0] >= 1.9 ? "met" : "**missed**",
                        q->speedup[1], sh ? "" : q->speedup[1] >= 1.9 ? "met" : "**missed**");
        }
        fprintf(md, "\nShaded frames from precomputed gradients (shading 2, 4 bytes per voxel more),"
                    " D4 E=10 + guard + skipping, time / the same frame with shading 1:");
        for (v = 0; v < summary_count; v++)
            fprintf(md, "%s %s %.3f", v ? "," : "", summaries[v].name, summaries[v].gradients_over_1);
        fprintf(md, ".\n");
        fprintf(md, "\n(120 M/s and the thread scaling are targets for unshaded rendering only;"
                    " the thread columns repeat the unshaded measurement. Thread scaling is wall"
                    " time: it needs both cores free; 1-minute load average at the end: %s.)\n",
                load_average());
    }
    free(rgba);
    if (md != stdout) fclose(md);
    return 0;
}

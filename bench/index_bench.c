/*
 * index_bench.c -- how long the wavelet analysis and the index build take,
 * and how much memory they keep and touch (issue 5, targets 3 and 4).
 * `make bench-index` runs it (bench/perf.mk); `index_bench --help` lists
 * the options.
 *
 * Per wavelet and size of the built-in protein volume (demo/builtin.h):
 *  - analysis: wcast_analysis_create;
 *  - index, guard off / on: wcast_index_create (full rule, E = 3) on that
 *    analysis;
 *  - build: analysis + index with the guard (what a new volume costs);
 *  - re-threshold: wcast_index_create for another E (full rule, guard on)
 *    on an existing analysis, over E = 0, 1, 2, 5, 10, 20 (and the slowest
 *    E's own median);
 *  - kept: bytes the library holds besides the volume after the build
 *    (analysis + index, counted by a tracking allocator), per voxel;
 *  - peak: the largest heap the library held during the build (same
 *    allocator), and peak resident memory above the baseline from
 *    getrusage(ru_maxrss) in a fresh process that loads the volume, takes
 *    the baseline, then builds analysis + guarded index.
 * Times are medians of several runs, process CPU time
 * (CLOCK_PROCESS_CPUTIME_ID) and wall time, one thread (the analysis and
 * the index build do not thread).
 */
#define _POSIX_C_SOURCE 200809L

#include "wavecast.h"
#include "builtin.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define MAX_RUNS 128
#define INDEX_E 3.0f

static const float rethreshold_e[] = {0.0f, 1.0f, 2.0f, 5.0f, 10.0f, 20.0f};
static const uint32_t wavelets[] = {WCAST_WAVELET_HAAR, WCAST_WAVELET_D4, WCAST_WAVELET_BL33};

static const char *wavelet_name(uint32_t w)
{
    return w == WCAST_WAVELET_HAAR ? "Haar" : w == WCAST_WAVELET_D4 ? "D4" : "BL33";
}

static void die(const char *what, const wcast_error *err)
{
    fprintf(stderr, "index_bench: %s%s%s\n", what, err ? ": " : "", err ? err->message : "");
    exit(1);
}

/* ---- clocks -------------------------------------------------------------- */

typedef struct stamp {
    double cpu, wall;
} stamp;

static stamp now(void)
{
    struct timespec c, w;
    stamp s;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c);
    clock_gettime(CLOCK_MONOTONIC, &w);
    s.cpu = (double)c.tv_sec * 1e3 + (double)c.tv_nsec * 1e-6;
    s.wall = (double)w.tv_sec * 1e3 + (double)w.tv_nsec * 1e-6;
    return s;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Samples of one quantity, CPU and wall. */
typedef struct timing {
    double cpu[MAX_RUNS], wall[MAX_RUNS];
    int n;
} timing;

static void timing_add(timing *t, stamp a, stamp b)
{
    if (t->n >= MAX_RUNS) return;
    t->cpu[t->n] = b.cpu - a.cpu;
    t->wall[t->n] = b.wall - a.wall;
    t->n++;
}

/* ---- a tracking allocator: live and peak bytes of the library ------------ */

typedef struct tracker {
    size_t live, peak;
} tracker;

/* The block size sits in front of the block, in a header as aligned as
 * malloc's own result. */
typedef union block_header {
    size_t size;
    long double align_ld;
    void *align_p;
} block_header;

static void *track_alloc(void *user, size_t size)
{
    tracker *t = (tracker *)user;
    block_header *h;
    if (size > (size_t)-1 - sizeof *h) return NULL;
    h = (block_header *)malloc(sizeof *h + size);
    if (!h) return NULL;
    h->size = size;
    t->live += size;
    if (t->live > t->peak) t->peak = t->live;
    return h + 1;
}

static void track_free(void *user, void *p)
{
    tracker *t = (tracker *)user;
    block_header *h;
    if (!p) return;
    h = (block_header *)p - 1;
    t->live -= h->size;
    free(h);
}

/* ---- the volume ------------------------------------------------------------ */

/* The built-in volume of edge n: read from `cache` if it holds n^3 bytes,
 * else generated (slow for large n) and, when `cache` is given, written
 * there for the next run. */
static uint8_t *load_protein(uint32_t n, const char *cache)
{
    size_t bytes = (size_t)n * n * n;
    uint8_t *buf = (uint8_t *)malloc(bytes);
    FILE *f;
    if (!buf) die("out of memory for the volume", NULL);
    if (cache && (f = fopen(cache, "rb")) != NULL) {
        size_t got = fread(buf, 1, bytes, f);
        int extra = fgetc(f);
        fclose(f);
        if (got == bytes && extra == EOF) return buf;
    }
    if (!wcast_builtin_protein(n, buf)) die("wcast_builtin_protein refused the size", NULL);
    if (cache && (f = fopen(cache, "wb")) != NULL) {
        int ok = fwrite(buf, 1, bytes, f) == bytes;
        if (fclose(f) != 0 || !ok) remove(cache);
    }
    return buf;
}

static wcast_volume *make_volume(const uint8_t *bytes, uint32_t n)
{
    wcast_volume_desc vd;
    wcast_volume *vol = NULL;
    wcast_error err;
    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.dims[0] = vd.dims[1] = vd.dims[2] = n;
    vd.samples = bytes;
    vd.ownership = WCAST_BORROW;
    if (wcast_volume_create(&vd, &vol, &err) != WCAST_OK) die("volume", &err);
    return vol;
}

static wcast_analysis *analyse(const wcast_volume *vol, uint32_t wavelet, tracker *t)
{
    wcast_analysis_options ao;
    wcast_allocator a = {track_alloc, track_free, NULL};
    wcast_analysis *an = NULL;
    wcast_error err;
    a.user = t;
    wcast_error_init(&err);
    wcast_analysis_options_init(&ao);
    ao.wavelet = wavelet;
    ao.allocator = &a;
    if (wcast_analysis_create(vol, &ao, &an, &err) != WCAST_OK) die("analysis", &err);
    return an;
}

static wcast_index *build_index(const wcast_analysis *an, float e, uint32_t guard, tracker *t)
{
    wcast_index_options io;
    wcast_allocator a = {track_alloc, track_free, NULL};
    wcast_index *ix = NULL;
    wcast_error err;
    a.user = t;
    wcast_error_init(&err);
    wcast_index_options_init(&io);
    io.error_bound = e;
    io.rule = WCAST_RULE_FULL;
    io.guard = guard;
    io.allocator = &a;
    if (wcast_index_create(an, &io, &ix, &err) != WCAST_OK) die("index", &err);
    return ix;
}

/* ---- peak RSS in a fresh process ----------------------------------------- */

static long maxrss_kib(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss; /* KiB on Linux */
}

/* Child mode: load, baseline, build, report "baseline_kib peak_kib". */
static int rss_child(uint32_t wavelet, uint32_t n, const char *cache)
{
    uint8_t *bytes = load_protein(n, cache);
    wcast_volume *vol = make_volume(bytes, n);
    tracker t = {0, 0};
    long base, peak;
    wcast_analysis *an;
    wcast_index *ix;
    base = maxrss_kib();
    an = analyse(vol, wavelet, &t);
    ix = build_index(an, INDEX_E, 1, &t);
    peak = maxrss_kib();
    printf("%ld %ld\n", base, peak);
    wcast_index_destroy(ix);
    wcast_analysis_destroy(an);
    wcast_volume_destroy(vol);
    free(bytes);
    return 0;
}

/* Runs this program in child mode; 0 on failure. The parent must still be
 * small (it spawns these before allocating volumes), since a forked child
 * starts with the parent's resident set. */
static int measure_rss(const char *self, uint32_t wavelet, uint32_t n, const char *cache,
                       long *base, long *peak)
{
    int fds[2], status = 0, ok = 0;
    pid_t pid;
    char wbuf[16], nbuf[16], line[128];
    if (pipe(fds) != 0) return 0;
    snprintf(wbuf, sizeof wbuf, "%u", (unsigned)wavelet);
    snprintf(nbuf, sizeof nbuf, "%u", (unsigned)n);
    fflush(NULL);
    pid = fork();
    if (pid < 0) {
        close(fds[0]);
        close(fds[1]);
        return 0;
    }
    if (pid == 0) {
        dup2(fds[1], 1);
        close(fds[0]);
        close(fds[1]);
        execl(self, self, "--rss-child", wbuf, nbuf, cache ? cache : "", (char *)NULL);
        _exit(127);
    }
    close(fds[1]);
    {
        FILE *f = fdopen(fds[0], "r");
        if (f) {
            if (fgets(line, sizeof line, f) && sscanf(line, "%ld %ld", base, peak) == 2) ok = 1;
            fclose(f);
        } else {
            close(fds[0]);
        }
    }
    waitpid(pid, &status, 0);
    return ok && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

/* ---- one row of the table ---------------------------------------------------- */

typedef struct row {
    uint32_t wavelet, n;
    int runs;
    timing analysis, index_off, index_on, build, rethreshold;
    timing rethreshold_each[sizeof rethreshold_e / sizeof rethreshold_e[0]]; /* per E */
    double kept_analysis, kept_index; /* bytes per voxel */
    double heap_peak_mib;             /* largest library heap during a build */
    long rss_base_kib, rss_peak_kib;  /* fresh process; 0 if not measured */
    uint32_t levels;
    uint64_t packed_bytes;            /* wcast_index_get_info of a built index */
} row;

static void measure_row(row *r, const uint8_t *bytes)
{
    wcast_volume *vol = make_volume(bytes, r->n);
    double voxels = (double)r->n * r->n * r->n;
    int run;
    size_t k;
    for (run = 0; run < r->runs; run++) {
        tracker t = {0, 0};
        stamp a, b, c;
        wcast_analysis *an;
        wcast_index *ix;
        a = now();
        an = analyse(vol, r->wavelet, &t);
        b = now();
        ix = build_index(an, INDEX_E, 1, &t);
        c = now();
        timing_add(&r->analysis, a, b);
        timing_add(&r->index_on, b, c);
        timing_add(&r->build, a, c);
        if (run == 0) {
            wcast_analysis_info ai;
            wcast_index_info ii;
            wcast_analysis_info_init(&ai);
            wcast_analysis_get_info(an, &ai, NULL);
            wcast_index_info_init(&ii);
            wcast_index_get_info(ix, &ii, NULL);
            r->levels = ai.levels;
            r->packed_bytes = ii.packed_bytes;
            r->heap_peak_mib = (double)t.peak / (1024.0 * 1024.0);
        }
        {
            size_t before = t.live;
            wcast_index_destroy(ix);
            r->kept_index = (double)(before - t.live) / voxels;
            r->kept_analysis = (double)t.live / voxels;
        }
        a = now();
        ix = build_index(an, INDEX_E, 0, &t);
        b = now();
        timing_add(&r->index_off, a, b);
        wcast_index_destroy(ix);
        for (k = 0; k < sizeof rethreshold_e / sizeof rethreshold_e[0]; k++) {
            a = now();
            ix = build_index(an, rethreshold_e[k], 1, &t);
            b = now();
            timing_add(&r->rethreshold, a, b);
            timing_add(&r->rethreshold_each[k], a, b);
            wcast_index_destroy(ix);
        }
        wcast_analysis_destroy(an);
    }
    wcast_volume_destroy(vol);
}

/* The E whose re-threshold CPU-time median is the largest, and that median. */
static double slowest_rethreshold(row *r, float *e)
{
    double worst = -1.0;
    size_t k;
    for (k = 0; k < sizeof rethreshold_e / sizeof rethreshold_e[0]; k++) {
        double m = median(r->rethreshold_each[k].cpu, r->rethreshold_each[k].n);
        if (m > worst) {
            worst = m;
            *e = rethreshold_e[k];
        }
    }
    return worst;
}

/* "cpu / wall" medians, ms */
static void fmt_timing(char *out, size_t size, timing *t)
{
    double c = median(t->cpu, t->n), w = median(t->wall, t->n);
    if (c < 10 && w < 10) snprintf(out, size, "%.2f / %.2f", c, w);
    else if (c < 100 && w < 100) snprintf(out, size, "%.1f / %.1f", c, w);
    else snprintf(out, size, "%.0f / %.0f", c, w);
}

static void print_table(FILE *f, row *rows, int count)
{
    int i;
    fprintf(f, "| wavelet | size | levels | runs | analysis ms | index ms, guard off | "
               "index ms, guard on | build ms (analysis + guarded index) | re-threshold ms | "
               "re-threshold ms, slowest E | "
               "kept B/voxel (analysis + index) | peak heap MiB | peak RSS MiB above baseline |\n");
    fprintf(f, "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (i = 0; i < count; i++) {
        row *r = &rows[i];
        char an[48], off[48], on[48], build[48], re[48], rss[48];
        float slow_e = 0.0f;
        double slow = slowest_rethreshold(r, &slow_e);
        fmt_timing(an, sizeof an, &r->analysis);
        fmt_timing(off, sizeof off, &r->index_off);
        fmt_timing(on, sizeof on, &r->index_on);
        fmt_timing(build, sizeof build, &r->build);
        fmt_timing(re, sizeof re, &r->rethreshold);
        if (r->rss_peak_kib > 0)
            snprintf(rss, sizeof rss, "%.1f (baseline %.1f)",
                     (double)(r->rss_peak_kib - r->rss_base_kib) / 1024.0,
                     (double)r->rss_base_kib / 1024.0);
        else
            snprintf(rss, sizeof rss, "not measured");
        fprintf(f, "| %s | %u^3 | %u | %d | %s | %s | %s | %s | %s | %.*f (E = %g) | %.3f + %.3f = %.3f | %.1f | %s |\n",
                wavelet_name(r->wavelet), (unsigned)r->n, (unsigned)r->levels, r->runs, an, off, on,
                build, re, slow < 10 ? 2 : 1, slow, (double)slow_e, r->kept_analysis, r->kept_index, r->kept_analysis + r->kept_index,
                r->heap_peak_mib, rss);
    }
}

/* The targets 3 and 4 against this run's medians (CPU time). */
static void print_targets(FILE *f, row *rows, int count)
{
    int i;
    fprintf(f, "Targets (issue 5), CPU-time medians of this run:\n\n");
    for (i = 0; i < count; i++) {
        row *r = &rows[i];
        double voxels = (double)r->n * r->n * r->n;
        double build = median(r->build.cpu, r->build.n), re = median(r->rethreshold.cpu, r->rethreshold.n);
        double kept = r->kept_analysis + r->kept_index;
        uint64_t half = (uint64_t)(((uint64_t)r->n * r->n * r->n + 1) / 2);
        const char *w = wavelet_name(r->wavelet);
        if (r->n == 64)
            fprintf(f, "- %s 64^3 analysis + index (guard on) <= 20 ms: %.2f ms, %s\n", w, build,
                    build <= 20.0 ? "met" : "MISSED");
        if (r->n == 256 && r->wavelet != WCAST_WAVELET_HAAR) {
            double limit = r->wavelet == WCAST_WAVELET_D4 ? 300.0 : 3000.0;
            fprintf(f, "- %s 256^3 analysis + index (guard on), one core, <= %.0f ms: %.0f ms, %s\n", w,
                    limit, build, build <= limit ? "met" : "MISSED");
        }
        if (r->n == 256) {
            float slow_e = 0.0f;
            double slow = slowest_rethreshold(r, &slow_e);
            fprintf(f, "- %s 256^3 re-threshold (full rule, guard on) <= 30 ms: %.1f ms, %s\n", w, re,
                    re <= 30.0 ? "met" : "MISSED");
            fprintf(f, "- %s 256^3 re-threshold for every E of the run (the slowest, E = %g) <= 30 ms: "
                       "%.1f ms, %s\n", w, (double)slow_e, slow, slow <= 30.0 ? "met" : "MISSED");
        }
        if (r->n == 256) {
            fprintf(f, "- %s 256^3 index packed bytes = ceil(voxels / 2) = %llu: %llu, %s\n", w,
                    (unsigned long long)half, (unsigned long long)r->packed_bytes,
                    r->packed_bytes == half ? "met" : "MISSED");
            fprintf(f, "- %s 256^3 kept (analysis + index) <= 1.5 B/voxel: %.3f, %s\n", w, kept,
                    kept <= 1.5 ? "met" : "MISSED");
            if (r->rss_peak_kib > 0) {
                double above = (double)(r->rss_peak_kib - r->rss_base_kib) / 1024.0;
                double limit = 3.0 * 4.0 * voxels / (1024.0 * 1024.0);
                fprintf(f, "- %s 256^3 peak RSS above baseline <= 3x the volume as float (%.0f MiB): "
                           "%.1f MiB, %s\n", w, limit, above, above <= limit ? "met" : "MISSED");
            }
        }
    }
    fprintf(f, "\n");
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: index_bench [options]\n"
            "  --sizes 64,256      edge lengths of the built-in volume\n"
            "  --runs-small N      runs per row for sizes <= 64 (default 11)\n"
            "  --runs-large N      runs per row for larger sizes (default 5; BL33 gets 3)\n"
            "  --cache DIR         keep generated volumes in DIR (protein_N.raw)\n"
            "  --machine TEXT      machine description for the report\n"
            "  --command TEXT      the command that produced the report\n"
            "  --revision TEXT     the code revision measured\n"
            "  --md FILE           also write the report (Markdown) to FILE\n"
            "  --no-rss            skip the fresh-process peak RSS measurement\n");
}

int main(int argc, char **argv)
{
    uint32_t sizes[8] = {64, 256};
    int size_count = 2, runs_small = 11, runs_large = 5, do_rss = 1, i, s, count = 0;
    const char *cache_dir = NULL, *machine = "(not given)", *command = "(not given)";
    const char *revision = "(not given)", *md = NULL;
    char cache[8][512];
    row rows[24];
    time_t started = time(NULL);

    if (argc == 5 && !strcmp(argv[1], "--rss-child"))
        return rss_child((uint32_t)atoi(argv[2]), (uint32_t)atoi(argv[3]),
                         argv[4][0] ? argv[4] : NULL);
    for (i = 1; i < argc; i++) {
        const char *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(argv[i], "--help")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "--no-rss")) {
            do_rss = 0;
        } else if (next && !strcmp(argv[i], "--sizes")) {
            char *p = argv[++i];
            size_count = 0;
            while (*p && size_count < 8) {
                long v = strtol(p, &p, 10);
                if (v < 4 || v > 512) die("--sizes: each size must be in [4, 512]", NULL);
                sizes[size_count++] = (uint32_t)v;
                if (*p == ',') p++;
            }
        } else if (next && !strcmp(argv[i], "--runs-small")) {
            runs_small = atoi(argv[++i]);
        } else if (next && !strcmp(argv[i], "--runs-large")) {
            runs_large = atoi(argv[++i]);
        } else if (next && !strcmp(argv[i], "--cache")) {
            cache_dir = argv[++i];
        } else if (next && !strcmp(argv[i], "--machine")) {
            machine = argv[++i];
        } else if (next && !strcmp(argv[i], "--command")) {
            command = argv[++i];
        } else if (next && !strcmp(argv[i], "--revision")) {
            revision = argv[++i];
        } else if (next && !strcmp(argv[i], "--md")) {
            md = argv[++i];
        } else {
            usage(stderr);
            return 2;
        }
    }
    if (runs_small < 1 || runs_small > MAX_RUNS / 6 || runs_large < 1 || runs_large > MAX_RUNS / 6)
        die("--runs-small and --runs-large must be in [1, 21]", NULL);

    /* Volumes into the cache first, each in a child of its own, so this
     * process stays small for the fresh-process RSS children. */
    for (s = 0; s < size_count; s++) {
        cache[s][0] = 0;
        if (cache_dir) {
            pid_t pid;
            int status = 0;
            snprintf(cache[s], sizeof cache[s], "%s/protein_%u.raw", cache_dir, (unsigned)sizes[s]);
            fflush(NULL);
            pid = fork();
            if (pid == 0) {
                free(load_protein(sizes[s], cache[s]));
                _exit(0);
            }
            if (pid > 0) waitpid(pid, &status, 0);
        }
    }
    for (s = 0; s < size_count; s++)
        for (i = 0; i < 3; i++) {
            row *r = &rows[count++];
            memset(r, 0, sizeof *r);
            r->wavelet = wavelets[i];
            r->n = sizes[s];
            r->runs = sizes[s] <= 64 ? runs_small
                                     : (wavelets[i] == WCAST_WAVELET_BL33 && runs_large > 3 ? 3 : runs_large);
            if (do_rss && !measure_rss("/proc/self/exe", r->wavelet, r->n,
                                       cache[s][0] ? cache[s] : NULL, &r->rss_base_kib,
                                       &r->rss_peak_kib))
                r->rss_base_kib = r->rss_peak_kib = 0;
        }
    count = 0;
    for (s = 0; s < size_count; s++) {
        uint8_t *bytes = load_protein(sizes[s], cache[s][0] ? cache[s] : NULL);
        for (i = 0; i < 3; i++) {
            measure_row(&rows[count], bytes);
            fprintf(stderr, "measured %s %u^3\n", wavelet_name(rows[count].wavelet),
                    (unsigned)rows[count].n);
            count++;
        }
        free(bytes);
    }

    {
        FILE *outs[2];
        int o;
        outs[0] = stdout;
        outs[1] = md ? fopen(md, "w") : NULL;
        if (md && !outs[1]) fprintf(stderr, "index_bench: cannot write %s: %s\n", md, strerror(errno));
        for (o = 0; o < 2; o++) {
            FILE *f = outs[o];
            char date[64];
            if (!f) continue;
            strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", gmtime(&started));
            fprintf(f, "# Index build benchmark\n\n");
            fprintf(f, "Machine: %s. Library %s, revision %s. Run %s with `%s`.\n\n", machine,
                    wcast_version_string(), revision, date, command);
            fprintf(f, "Built-in protein volume (uint8), one thread. Times: medians, "
                       "process CPU ms / wall ms. Index: full rule, E = %g. "
                       "Re-threshold: wcast_index_create on an existing analysis, full rule, "
                       "guard on, E in {0, 1, 2, 5, 10, 20} (the median of all; slowest E: the "
                       "largest of the six E's own medians, CPU). Kept: heap the library holds "
                       "besides the volume after the build. Peak heap: the library's largest "
                       "heap during analysis + guarded index. Peak RSS: getrusage ru_maxrss in "
                       "a fresh process after the build minus before it (the volume loaded).\n\n",
                    (double)INDEX_E);
            print_table(f, rows, count);
            fprintf(f, "\n");
            print_targets(f, rows, count);
        }
        if (outs[1]) fclose(outs[1]);
    }
    return 0;
}

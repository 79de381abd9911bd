/*
 * test_index.c -- proves the analysis and the index build compute what
 * their definitions say:
 *  - the index equals a brute-force evaluation of its definition (own
 *    double 3D DWT with its own mirror, own per-axis coverage by pushing an
 *    impulse through the 1D cascade with |taps|, own basis peaks from the
 *    rows of the analysis operator, then every coefficient checked per
 *    voxel, then the guard by scanning each voxel's ball) on random and
 *    structured volumes, for every wavelet x rule x guard x several E;
 *  - the guard property directly on the library's output;
 *  - nibble packing round-trips; histogram and max_level agree;
 *  - levels never exceed what the dims (and options) allow;
 *  - re-thresholding one analysis equals a fresh analysis + index;
 *  - levels never grow as E decreases;
 *  - constant volumes are smooth at every level (E = 0) for all wavelets,
 *    and any volume at E = FLT_MAX;
 *  - cancellation through the progress callback leaks nothing;
 *  - bad options give the documented statuses;
 *  - on neghip (when present): prints the level histograms.
 */
#include "check.h"
#include "internal.h"
#include "builtin.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* ---- a counting allocator: every test object goes through it ----------- */

static long live_blocks;
static void *count_alloc(void *user, size_t size) { (void)user; live_blocks++; return malloc(size); }
static void count_free(void *user, void *p) { (void)user; if (p) live_blocks--; free(p); }
static const wcast_allocator counting = {count_alloc, count_free, NULL};

static uint32_t rng_state = 987654321u;
static double rng_unit(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return (double)(rng_state >> 8) / 16777216.0;
}

static wcast_volume *make_volume(const uint32_t dims[3], const float *values)
{
    wcast_volume_desc vd;
    wcast_volume *v = NULL;
    wcast_volume_desc_init(&vd);
    vd.sample_type = WCAST_SAMPLE_FLOAT32;
    memcpy(vd.dims, dims, sizeof vd.dims);
    vd.samples = values;
    vd.ownership = WCAST_COPY;
    vd.allocator = &counting;
    CHECK(wcast_volume_create(&vd, &v, NULL) == WCAST_OK, "volume");
    return v;
}

static wcast_analysis *make_analysis(const wcast_volume *v, uint32_t wavelet)
{
    wcast_analysis_options ao;
    wcast_analysis *an = NULL;
    wcast_error err;
    wcast_error_init(&err);
    wcast_analysis_options_init(&ao);
    ao.wavelet = wavelet;
    ao.allocator = &counting;
    CHECK(wcast_analysis_create(v, &ao, &an, &err) == WCAST_OK, "analysis: %s", err.message);
    return an;
}

static wcast_index *make_index(const wcast_analysis *an, float e, uint32_t rule, uint32_t guard)
{
    wcast_index_options io;
    wcast_index *ix = NULL;
    wcast_error err;
    wcast_error_init(&err);
    wcast_index_options_init(&io);
    io.error_bound = e;
    io.rule = rule;
    io.guard = guard;
    io.allocator = &counting;
    CHECK(wcast_index_create(an, &io, &ix, &err) == WCAST_OK, "index: %s", err.message);
    return ix;
}

/* ---- the brute force ---------------------------------------------------- */

#define BF_MAX_LEVELS 8

typedef struct brute {
    uint32_t dims[3], levels, wavelet;
    wcast__filter f;
    double peak_phi[BF_MAX_LEVELS + 1], peak_psi[BF_MAX_LEVELS + 1];
    double tolerance;
    /* per level: cell dims and the 8 subbands (0 = approximation) */
    uint32_t cells[BF_MAX_LEVELS + 1][3];
    double *band[BF_MAX_LEVELS + 1][8];
    /* covers[j][a][v * cells + k] = 1 when cell k covers voxel v on axis a */
    uint8_t *covers[BF_MAX_LEVELS + 1][3];
} brute;

static int64_t bf_mirror(int64_t i, int64_t n)
{
    while (i < 0 || i >= n) {
        if (i < 0) i = -1 - i;
        if (i >= n) i = 2 * n - 1 - i;
    }
    return i;
}

/* One 1D level along `axis` of src (dims d): o = 0 low-pass, 1 high-pass. */
static void bf_pass(const wcast__filter *f, const double *src, const uint32_t d[3], int axis, int o,
                    double *dst)
{
    uint32_t od[3] = {d[0], d[1], d[2]}, x, y, z, t;
    od[axis] = (d[axis] + 1) / 2;
    for (z = 0; z < od[2]; z++)
        for (y = 0; y < od[1]; y++)
            for (x = 0; x < od[0]; x++) {
                uint32_t p[3] = {x, y, z};
                int32_t start = o ? f->high_start : f->low_start;
                double acc = 0;
                for (t = 0; t < f->low_length; t++) {
                    uint32_t q[3] = {x, y, z};
                    q[axis] = (uint32_t)bf_mirror(2 * (int64_t)p[axis] + start + t, d[axis]);
                    acc += (o ? f->high[t] : f->low[t]) * src[q[0] + d[0] * (q[1] + (size_t)d[1] * q[2])];
                }
                dst[x + od[0] * (y + (size_t)od[1] * z)] = acc;
            }
}

/* Peak of the level-j 1D basis function: row k of the level-j analysis
 * operator on a periodic line long enough that it never wraps, found by
 * pulling the unit functional e_k back through the levels one dense
 * matrix-vector product at a time (row' = row * H). */
static double bf_peak(const wcast__filter *f, uint32_t j, int high)
{
    size_t n = (size_t)64 << j, len, i, k;
    double *row = (double *)calloc(n, sizeof *row), *prev = (double *)calloc(n, sizeof *prev);
    double peak = 0;
    uint32_t level, t;
    len = n >> j;
    row[len / 2] = 1.0;
    for (level = j; level >= 1; level--) {
        size_t wide = len * 2;
        int use_high = high && level == j;
        for (i = 0; i < wide; i++) prev[i] = 0;
        for (k = 0; k < len; k++)
            for (t = 0; t < f->low_length; t++) {
                int32_t start = use_high ? f->high_start : f->low_start;
                int64_t pos = (2 * (int64_t)k + start + t) % (int64_t)wide;
                if (pos < 0) pos += (int64_t)wide;
                prev[pos] += row[k] * (use_high ? f->high[t] : f->low[t]);
            }
        memcpy(row, prev, wide * sizeof *row);
        len = wide;
    }
    for (i = 0; i < n; i++) peak = fabs(row[i]) > peak ? fabs(row[i]) : peak;
    free(row);
    free(prev);
    return peak;
}

static void brute_init(brute *b, const uint32_t dims[3], const float *values, uint32_t wavelet)
{
    uint32_t j, cur[3], a, v;
    size_t n = (size_t)dims[0] * dims[1] * dims[2], i;
    double maxabs = 0;
    memset(b, 0, sizeof *b);
    memcpy(b->dims, dims, sizeof b->dims);
    b->wavelet = wavelet;
    wcast__filter_get(wavelet, &b->f);
    b->levels = wcast__dwt_level_cap(dims);
    if (b->levels > BF_MAX_LEVELS) b->levels = BF_MAX_LEVELS;
    memcpy(cur, dims, sizeof cur);
    memcpy(b->cells[0], dims, sizeof cur);
    b->band[0][0] = (double *)malloc(n * sizeof(double));
    for (i = 0; i < n; i++) {
        b->band[0][0][i] = values[i];
        maxabs = fabs(values[i]) > maxabs ? fabs(values[i]) : maxabs;
    }
    /* the documented zero tolerance: 1e-9 * max|value| */
    b->tolerance = 1e-9 * maxabs;
    for (j = 1; j <= b->levels; j++) {
        uint32_t o, h[3], d1[3], d2[3];
        size_t hn;
        for (a = 0; a < 3; a++) h[a] = (cur[a] + 1) / 2;
        memcpy(b->cells[j], h, sizeof h);
        hn = (size_t)h[0] * h[1] * h[2];
        d1[0] = h[0]; d1[1] = cur[1]; d1[2] = cur[2];
        d2[0] = h[0]; d2[1] = h[1]; d2[2] = cur[2];
        for (o = 0; o < 8; o++) {
            double *t1 = (double *)malloc((size_t)h[0] * cur[1] * cur[2] * sizeof(double));
            double *t2 = (double *)malloc((size_t)h[0] * h[1] * cur[2] * sizeof(double));
            b->band[j][o] = (double *)malloc(hn * sizeof(double));
            bf_pass(&b->f, b->band[j - 1][0], cur, 0, (int)(o & 1), t1);
            bf_pass(&b->f, t1, d1, 1, (int)((o >> 1) & 1), t2);
            bf_pass(&b->f, t2, d2, 2, (int)((o >> 2) & 1), b->band[j][o]);
            free(t1);
            free(t2);
        }
        b->peak_phi[j] = bf_peak(&b->f, j, 0);
        b->peak_psi[j] = bf_peak(&b->f, j, 1);
        memcpy(cur, h, sizeof h);
    }
    /* Coverage: an impulse at voxel v pushed through the 1D cascade with
     * |taps| (so nothing cancels); cell k covers v when its level-j low
     * or high output is non-zero. */
    for (a = 0; a < 3; a++) {
        uint32_t nlen = dims[a];
        for (j = 1; j <= b->levels; j++)
            b->covers[j][a] = (uint8_t *)calloc((size_t)nlen * b->cells[j][a], 1);
        for (v = 0; v < nlen; v++) {
            double *sig = (double *)calloc(nlen, sizeof(double)), *lo = (double *)calloc(nlen, sizeof(double));
            double *hi = (double *)calloc(nlen, sizeof(double));
            uint32_t len = nlen, k, t;
            sig[v] = 1.0;
            for (j = 1; j <= b->levels; j++) {
                uint32_t half = (len + 1) / 2;
                for (k = 0; k < half; k++) {
                    double sl = 0, sh = 0;
                    for (t = 0; t < b->f.low_length; t++) {
                        sl += fabs(b->f.low[t]) * sig[bf_mirror(2 * (int64_t)k + b->f.low_start + t, len)];
                        sh += fabs(b->f.high[t]) * sig[bf_mirror(2 * (int64_t)k + b->f.high_start + t, len)];
                    }
                    lo[k] = sl;
                    hi[k] = sh;
                    if (sl > 0 || sh > 0) b->covers[j][a][(size_t)v * b->cells[j][a] + k] = 1;
                }
                memcpy(sig, lo, half * sizeof(double));
                len = half;
            }
            free(sig);
            free(lo);
            free(hi);
        }
    }
}

static void brute_free(brute *b)
{
    uint32_t j, o, a;
    free(b->band[0][0]);
    for (j = 1; j <= b->levels; j++) {
        for (o = 0; o < 8; o++) free(b->band[j][o]);
        for (a = 0; a < 3; a++) free(b->covers[j][a]);
    }
}

/* Does level j pass at voxel (x, y, z)? Checks every coefficient the rule
 * selects, all 7 orientations, normalised by the peaks. */
static int brute_passes(const brute *b, uint32_t j, uint32_t rule, double e, const uint32_t v[3])
{
    const uint32_t *c = b->cells[j];
    uint32_t k0, k1, k2, o;
    for (k2 = 0; k2 < c[2]; k2++)
        for (k1 = 0; k1 < c[1]; k1++)
            for (k0 = 0; k0 < c[0]; k0++) {
                uint32_t k[3] = {k0, k1, k2};
                int selected = 1, a;
                for (a = 0; a < 3; a++) {
                    if (rule == WCAST_RULE_FOOTPRINT) selected &= (v[a] >> j) == k[a];
                    else selected &= b->covers[j][a][(size_t)v[a] * c[a] + k[a]];
                }
                if (!selected) continue;
                for (o = 1; o < 8; o++) {
                    double peak = 1;
                    for (a = 0; a < 3; a++) peak *= ((o >> a) & 1) ? b->peak_psi[j] : b->peak_phi[j];
                    if (fabs(b->band[j][o][k0 + c[0] * (k1 + (size_t)c[1] * k2)]) * peak > e + b->tolerance)
                        return 0;
                }
            }
    return 1;
}

/* The smallest relative distance of any normalised detail to e + tolerance:
 * the library keeps them as float, so a detail within float rounding of
 * the threshold could go either way; the test moves E off such values. */
static double brute_margin(const brute *b, double e)
{
    double best = 1e300, thr = e + b->tolerance;
    uint32_t j, o, a;
    size_t i;
    for (j = 1; j <= b->levels; j++)
        for (o = 1; o < 8; o++) {
            double peak = 1;
            size_t n = (size_t)b->cells[j][0] * b->cells[j][1] * b->cells[j][2];
            for (a = 0; a < 3; a++) peak *= ((o >> a) & 1) ? b->peak_psi[j] : b->peak_phi[j];
            for (i = 0; i < n; i++) {
                double d = fabs(fabs(b->band[j][o][i]) * peak - thr) / (thr > 1 ? thr : 1);
                best = d < best ? d : best;
            }
        }
    return best;
}

/* Levels by the definition: L = largest with 1..L passing (capped), then
 * the guard by scanning each voxel's Chebyshev ball. */
static void brute_levels(const brute *b, uint32_t rule, uint32_t guard, double e, double step,
                         uint32_t max_level, uint8_t *out)
{
    const uint32_t *d = b->dims;
    size_t n = (size_t)d[0] * d[1] * d[2], i;
    uint8_t *raw = (uint8_t *)malloc(n);
    uint32_t top = b->levels < max_level ? b->levels : max_level;
    for (i = 0; i < n; i++) {
        uint32_t v[3] = {(uint32_t)(i % d[0]), (uint32_t)(i / d[0] % d[1]), (uint32_t)(i / d[0] / d[1])};
        uint32_t l = 0;
        while (l < top && brute_passes(b, l + 1, rule, e, v)) l++;
        raw[i] = (uint8_t)l;
    }
    for (i = 0; i < n; i++) {
        int64_t v[3] = {(int64_t)(i % d[0]), (int64_t)(i / d[0] % d[1]), (int64_t)(i / d[0] / d[1])};
        uint32_t l, keep = 0;
        if (!guard) {
            out[i] = raw[i];
            continue;
        }
        for (l = 1; l <= raw[i]; l++) {
            int64_t r = (int64_t)ceil(step * (double)(1u << l)) + 1, x, y, z, ok = 1;
            for (z = v[2] - r; z <= v[2] + r && ok; z++)
                for (y = v[1] - r; y <= v[1] + r && ok; y++)
                    for (x = v[0] - r; x <= v[0] + r && ok; x++) {
                        if (x < 0 || y < 0 || z < 0 || x >= d[0] || y >= d[1] || z >= d[2]) continue;
                        if (raw[x + d[0] * (y + (int64_t)d[1] * z)] < l) ok = 0;
                    }
            if (!ok) break;
            keep = l;
        }
        out[i] = (uint8_t)keep;
    }
    free(raw);
}

/* ---- test volumes -------------------------------------------------------- */

typedef struct test_volume {
    const char *name;
    uint32_t dims[3];
    float *values;
} test_volume;

static float *alloc_values(const uint32_t d[3]) { return (float *)calloc((size_t)d[0] * d[1] * d[2], sizeof(float)); }

/* smooth field + noise in a random sub-box: levels vary across the volume */
static void fill_random(test_volume *t)
{
    uint32_t x, y, z, *d = t->dims;
    double ph[3] = {6.28 * rng_unit(), 6.28 * rng_unit(), 6.28 * rng_unit()};
    uint32_t bx = (uint32_t)(rng_unit() * d[0] / 2), by = (uint32_t)(rng_unit() * d[1] / 2);
    t->values = alloc_values(d);
    for (z = 0; z < d[2]; z++)
        for (y = 0; y < d[1]; y++)
            for (x = 0; x < d[0]; x++) {
                double v = 100 + 40 * sin(0.3 * x + ph[0]) * cos(0.25 * y + ph[1]) + 20 * sin(0.2 * z + ph[2]);
                if (x >= bx && x < bx + d[0] / 3 && y >= by && y < by + d[1] / 3) v += 30 * (rng_unit() - 0.5);
                t->values[x + d[0] * (y + (size_t)d[1] * z)] = (float)v;
            }
}

static void fill_block(test_volume *t)
{
    uint32_t x, y, z, *d = t->dims;
    t->values = alloc_values(d);
    for (z = 4; z < 12; z++)
        for (y = 3; y < 11; y++)
            for (x = 5; x < 13; x++) t->values[x + d[0] * (y + (size_t)d[1] * z)] = 200.0f;
}

static void fill_plate(test_volume *t)
{
    uint32_t x, y, *d = t->dims;
    t->values = alloc_values(d);
    for (y = 0; y < d[1]; y++)
        for (x = 0; x < d[0]; x++) t->values[x + d[0] * (y + (size_t)d[1] * 7)] = 255.0f;
}

/* Boxes of different values, some across the 64-voxel word boundary:
 * runs of identical voxel rows (the build reuses a row's erosion, count and
 * packed bytes when it equals the row before) next to rows that differ. */
static void fill_boxes(test_volume *t)
{
    static const uint32_t box[][7] = {/* x0 x1 y0 y1 z0 z1 value */
                                      {10, 90, 2, 9, 1, 8, 120}, {60, 70, 0, 12, 0, 10, 250},
                                      {100, 128, 5, 7, 3, 9, 40}, {0, 20, 8, 12, 6, 10, 180}};
    uint32_t x, y, z, *d = t->dims, k;
    t->values = alloc_values(d);
    for (k = 0; k < sizeof box / sizeof box[0]; k++)
        for (z = box[k][4]; z < box[k][5] && z < d[2]; z++)
            for (y = box[k][2]; y < box[k][3] && y < d[1]; y++)
                for (x = box[k][0]; x < box[k][1] && x < d[0]; x++)
                    t->values[x + d[0] * (y + (size_t)d[1] * z)] = (float)box[k][6];
}

static void fill_uniform_noise(test_volume *t)
{
    size_t i, n = (size_t)t->dims[0] * t->dims[1] * t->dims[2];
    t->values = alloc_values(t->dims);
    for (i = 0; i < n; i++) t->values[i] = (float)(uint32_t)(256 * rng_unit());
}

/* ---- the equality with the brute force ---------------------------------- */

static void test_against_brute_force(test_volume *t)
{
    static const double e_list[] = {0.0, 1.0, 4.0, 8.0, 15.0};
    uint32_t w;
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2];
    uint8_t *expect = (uint8_t *)malloc(n);
    wcast_volume *vol = make_volume(t->dims, t->values);
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) {
        brute b;
        wcast_analysis *an = make_analysis(vol, w);
        wcast_analysis_info ai;
        size_t e_at;
        uint32_t j;
        brute_init(&b, t->dims, t->values, w);
        wcast_analysis_info_init(&ai);
        wcast_analysis_get_info(an, &ai, NULL);
        CHECK(ai.levels == b.levels, "%s w%u: levels %u vs %u", t->name, (unsigned)w,
              (unsigned)ai.levels, (unsigned)b.levels);
        /* the peaks by an independent route; Haar's are 2^(-j/2) exactly */
        for (j = 1; j <= b.levels; j++) {
            double phi[WCAST_LEVEL_COUNT], psi[WCAST_LEVEL_COUNT];
            wcast__alloc al;
            wcast__alloc_from(&al, NULL, NULL);
            wcast__basis_peaks(&b.f, b.levels, phi, psi, &al, NULL);
            /* same sums in another order: double rounding only */
            CHECK(fabs(phi[j] - b.peak_phi[j]) < 1e-12 && fabs(psi[j] - b.peak_psi[j]) < 1e-12,
                  "w%u level %u peaks %.15g %.15g vs %.15g %.15g", (unsigned)w, (unsigned)j, phi[j],
                  psi[j], b.peak_phi[j], b.peak_psi[j]);
            if (w == WCAST_WAVELET_HAAR) /* 2^(-j/2) is a product of j rounded 1/sqrt2 */
                CHECK(fabs(b.peak_phi[j] - pow(2.0, -0.5 * j)) < 1e-15, "Haar peak level %u", (unsigned)j);
        }
        /* the volume's range is a double of float data: equal up to rounding */
        CHECK(fabs(ai.zero_tolerance - b.tolerance) <= 1e-6 * b.tolerance, "tolerance %g vs %g",
              ai.zero_tolerance, b.tolerance);
        for (e_at = 0; e_at < sizeof e_list / sizeof e_list[0]; e_at++) {
            double e = e_list[e_at];
            /* WCAST_TEST_QUICK (valgrind): E = 0 and 4 only */
            if (getenv("WCAST_TEST_QUICK") && e != 0.0 && e != 4.0) continue;
            uint32_t rule, guard, tries = 0;
            /* float keeps ~7 digits: stay 1e-4 away from every detail */
            while (e > 0 && brute_margin(&b, e) < 1e-4 && tries++ < 50) e *= 1.0037;
            e = (double)(float)e;
            CHECK(brute_margin(&b, e) >= 1e-4 || e == 0, "E %g is clear of the details", e);
            for (rule = 0; rule <= 1; rule++)
                for (guard = 0; guard <= 1; guard++) {
                    wcast_index *ix = make_index(an, (float)e, rule, guard);
                    size_t i, bad = 0, first_bad = 0, positive = 0;
                    if (!ix) continue;
                    brute_levels(&b, rule, guard, e, 0.5, 15, expect);
                    for (i = 0; i < n; i++) {
                        uint32_t got = wcast__index_level_at(ix, i);
                        if (got != expect[i]) {
                            if (!bad) first_bad = i;
                            bad++;
                        }
                        positive += expect[i] > 0;
                    }
                    CHECK(bad == 0,
                          "%s wavelet %u rule %u guard %u E %g: %zu of %zu voxels differ (first %zu: %u vs brute %u)",
                          t->name, (unsigned)w, (unsigned)rule, (unsigned)guard, e, bad, n, first_bad,
                          (unsigned)wcast__index_level_at(ix, first_bad), (unsigned)expect[first_bad]);
                    if (getenv("WCAST_TEST_VERBOSE"))
                        printf("  %s w%u rule %u guard %u E %g: %zu voxels above 0\n", t->name,
                               (unsigned)w, (unsigned)rule, (unsigned)guard, e, positive);
                    wcast_index_destroy(ix);
                }
        }
        /* the cap on stored levels is honoured */
        {
            wcast_index_options io;
            wcast_index *ix = NULL;
            size_t i, bad = 0;
            wcast_index_options_init(&io);
            io.error_bound = 15.0f;
            io.max_level = 1;
            io.guard = 1;
            io.guard_step_voxels = 1.5f;
            CHECK(wcast_index_create(an, &io, &ix, NULL) == WCAST_OK, "index with max_level 1");
            brute_levels(&b, WCAST_RULE_FULL, 1, 15.0, 1.5, 1, expect);
            for (i = 0; ix && i < n; i++) bad += wcast__index_level_at(ix, i) != expect[i];
            CHECK(ix && bad == 0 && ix->max_level <= 1, "%s w%u max_level 1, step 1.5: %zu differ",
                  t->name, (unsigned)w, bad);
            wcast_index_destroy(ix);
        }
        brute_free(&b);
        wcast_analysis_destroy(an);
    }
    wcast_volume_destroy(vol);
    free(expect);
}

/* ---- properties ------------------------------------------------------------ */

/* Guard: every voxel at guarded level l has only unguarded levels >= l in
 * its ball of radius ceil(2^l step)+1, and l + 1 would break that. */
static void test_guard_property(const wcast_analysis *an, float e, float step)
{
    wcast_index_options io;
    wcast_index *g = NULL, *u = NULL;
    const uint32_t *d = an->dims;
    size_t i, n = (size_t)d[0] * d[1] * d[2], violations = 0, not_maximal = 0, above = 0;
    wcast_index_options_init(&io);
    io.error_bound = e;
    io.guard_step_voxels = step;
    io.guard = 0;
    CHECK(wcast_index_create(an, &io, &u, NULL) == WCAST_OK, "unguarded");
    io.guard = 1;
    CHECK(wcast_index_create(an, &io, &g, NULL) == WCAST_OK, "guarded");
    if (!g || !u) goto done;
    for (i = 0; i < n; i++) {
        int64_t v[3] = {(int64_t)(i % d[0]), (int64_t)(i / d[0] % d[1]), (int64_t)(i / d[0] / d[1])};
        uint32_t l = wcast__index_level_at(g, i), lu = wcast__index_level_at(u, i), test;
        above += l > lu;
        for (test = l; test <= l + 1 && test <= 15; test++) {
            int64_t r = (int64_t)ceil(step * (double)(1u << test)) + 1, x, y, z;
            int ok = test <= lu;
            if (test == 0) continue;
            for (z = v[2] - r; z <= v[2] + r && ok; z++)
                for (y = v[1] - r; y <= v[1] + r && ok; y++)
                    for (x = v[0] - r; x <= v[0] + r && ok; x++)
                        if (x >= 0 && y >= 0 && z >= 0 && x < d[0] && y < d[1] && z < d[2] &&
                            wcast__index_level_at(u, (size_t)(x + d[0] * (y + (int64_t)d[1] * z))) < test)
                            ok = 0;
            if (test == l && !ok) violations++;
            if (test == l + 1 && ok) not_maximal++;
        }
    }
    CHECK(violations == 0 && not_maximal == 0 && above == 0,
          "guard E %g step %g: %zu violations, %zu not maximal, %zu above unguarded", (double)e,
          (double)step, violations, not_maximal, above);
done:
    wcast_index_destroy(g);
    wcast_index_destroy(u);
}

static void test_packing(void)
{
    static const uint32_t shapes[][3] = {{3, 5, 7}, {4, 4, 4}, {1, 1, 1}, {2, 3, 1}};
    size_t s;
    wcast__alloc alloc;
    wcast__alloc_from(&alloc, &counting, NULL);
    for (s = 0; s < 4; s++) {
        const uint32_t *d = shapes[s];
        size_t n = (size_t)d[0] * d[1] * d[2], i, bad = 0;
        uint8_t *levels = (uint8_t *)malloc(n);
        uint64_t hist[WCAST_LEVEL_COUNT] = {0}, bytes = 0, sum = 0;
        uint32_t top = 0, x, y, z;
        wcast_index *ix = NULL;
        wcast_index_info info;
        const uint8_t *packed;
        for (i = 0; i < n; i++) {
            levels[i] = (uint8_t)(16 * rng_unit());
            hist[levels[i]]++;
            top = levels[i] > top ? levels[i] : top;
        }
        CHECK(wcast__index_from_levels(levels, d, &alloc, &ix, NULL) == WCAST_OK, "from_levels");
        if (!ix) continue;
        for (z = 0; z < d[2]; z++)
            for (y = 0; y < d[1]; y++)
                for (x = 0; x < d[0]; x++) {
                    uint32_t l = 99;
                    wcast_index_get_level(ix, x, y, z, &l, NULL);
                    bad += l != levels[x + d[0] * (y + d[1] * z)];
                }
        CHECK(bad == 0, "packing %ux%ux%u: %zu wrong", (unsigned)d[0], (unsigned)d[1], (unsigned)d[2], bad);
        packed = wcast_index_packed(ix, &bytes);
        CHECK(bytes == (n + 1) / 2, "packed bytes %llu for %zu voxels", (unsigned long long)bytes, n);
        for (i = 0; i < n; i++) bad += ((i & 1) ? packed[i / 2] >> 4 : packed[i / 2] & 15) != levels[i];
        if (n & 1) bad += (packed[n / 2] >> 4) != 0;
        CHECK(bad == 0, "nibble layout (low = even voxel, odd tail zero)");
        wcast_index_info_init(&info);
        wcast_index_get_info(ix, &info, NULL);
        for (i = 0; i < WCAST_LEVEL_COUNT; i++) sum += info.histogram[i];
        CHECK(sum == n && !memcmp(hist, info.histogram, sizeof hist) && info.max_level == top,
              "histogram and max_level");
        {
            uint32_t l;
            CHECK(wcast_index_get_level(ix, d[0], 0, 0, &l, NULL) == WCAST_ERR_INVALID, "outside");
        }
        wcast_index_destroy(ix);
        levels[n - 1] = 16;
        CHECK(wcast__index_from_levels(levels, d, &alloc, &ix, NULL) == WCAST_ERR_INVALID && !ix,
              "level 16 rejected");
        free(levels);
    }
}

static int equal_index(const wcast_index *a, const wcast_index *b)
{
    return a && b && a->packed_bytes == b->packed_bytes &&
           !memcmp(a->packed, b->packed, a->packed_bytes) && a->max_level == b->max_level &&
           !memcmp(a->histogram, b->histogram, sizeof a->histogram);
}

/* The real covers are non-decreasing in k on every axis and level (the
 * filters are centred on their cells), so each voxel's covering cells are
 * one contiguous run; and every voxel is covered by its own cell. */
static void test_cover_monotone(const wcast_analysis *an)
{
    uint32_t j, a, k;
    size_t bad = 0;
    for (j = 1; j <= an->levels; j++)
        for (a = 0; a < 3; a++)
            for (k = 0; k < an->cell_dims[j][a]; k++) {
                uint32_t own_lo = k << j, own_hi = ((k + 1) << j) - 1;
                if (own_hi >= an->dims[a]) own_hi = an->dims[a] - 1;
                if (k > 0 && (an->cover_lo[j][a][k] < an->cover_lo[j][a][k - 1] ||
                              an->cover_hi[j][a][k] < an->cover_hi[j][a][k - 1]))
                    bad++;
                if (an->cover_lo[j][a][k] > own_lo || an->cover_hi[j][a][k] < own_hi ||
                    an->cover_hi[j][a][k] >= an->dims[a])
                    bad++;
            }
    CHECK(bad == 0, "wavelet %u: %zu covers not monotone or not containing their cell",
          (unsigned)an->wavelet, bad);
}

static void test_rethreshold_and_monotone(const test_volume *t)
{
    static const float es[] = {20.0f, 8.0f, 3.0f, 1.0f, 0.25f, 0.0f};
    wcast_volume *vol = make_volume(t->dims, t->values);
    uint32_t w, rule, guard;
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2];
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) {
        wcast_analysis *an = make_analysis(vol, w);
        for (rule = 0; rule <= 1; rule++)
            for (guard = 0; guard <= 1; guard++) {
                wcast_index *prev = NULL;
                size_t k;
                for (k = 0; k < sizeof es / sizeof es[0]; k++) {
                    wcast_index *ix = make_index(an, es[k], rule, guard);
                    size_t i, grew = 0;
                    uint64_t sum = 0;
                    for (i = 0; i < WCAST_LEVEL_COUNT; i++) sum += ix ? ix->histogram[i] : 0;
                    CHECK(sum == n, "histogram sums to voxels");
                    CHECK(ix && ix->max_level <= an->levels, "max level %u <= %u",
                          ix ? (unsigned)ix->max_level : 99u, (unsigned)an->levels);
                    if (prev && ix)
                        for (i = 0; i < n; i++)
                            grew += wcast__index_level_at(ix, i) > wcast__index_level_at(prev, i);
                    CHECK(grew == 0, "%s w%u rule %u guard %u: %zu voxels grew from E %g to %g",
                          t->name, (unsigned)w, (unsigned)rule, (unsigned)guard, grew,
                          k ? (double)es[k - 1] : 0.0, (double)es[k]);
                    wcast_index_destroy(prev);
                    prev = ix;
                }
                /* prev is at E = 0 now; a fresh analysis gives the same */
                {
                    wcast_analysis *fresh = make_analysis(vol, w);
                    wcast_index *again = make_index(fresh, 0.0f, rule, guard);
                    wcast_index *other = make_index(an, 3.0f, rule, guard);
                    wcast_index *fresh3 = make_index(fresh, 3.0f, rule, guard);
                    CHECK(equal_index(prev, again) && equal_index(other, fresh3),
                          "re-threshold equals fresh analysis + index");
                    wcast_index_destroy(again);
                    wcast_index_destroy(other);
                    wcast_index_destroy(fresh3);
                    wcast_analysis_destroy(fresh);
                }
                wcast_index_destroy(prev);
            }
        if (w == WCAST_WAVELET_HAAR) {
            /* Haar's support is its own cell: the two rules coincide */
            wcast_index *full = make_index(an, 3.0f, WCAST_RULE_FULL, 0);
            wcast_index *foot = make_index(an, 3.0f, WCAST_RULE_FOOTPRINT, 0);
            CHECK(equal_index(full, foot), "Haar: full == footprint");
            wcast_index_destroy(full);
            wcast_index_destroy(foot);
        }
        test_cover_monotone(an);
        test_guard_property(an, 3.0f, 0.5f);
        test_guard_property(an, 8.0f, 1.0f);
        test_guard_property(an, 8.0f, 0.25f);
        wcast_analysis_destroy(an);
    }
    wcast_volume_destroy(vol);
}

/* Float data near the ends of the float range: the transform must not
 * overflow (constant data stays smooth, details stay finite) nor lose
 * small data to underflow. */
static void test_extreme_magnitudes(void)
{
    static const float magnitudes[] = {3.0e38f, 1.0e-30f};
    const uint32_t d[3] = {16, 16, 16};
    size_t n = 16 * 16 * 16, i, m;
    for (m = 0; m < 2; m++) {
        float *values = alloc_values(d);
        wcast_volume *vol;
        wcast_analysis *an;
        wcast_analysis_info ai;
        uint32_t j, w;
        for (i = 0; i < n; i++) values[i] = magnitudes[m];
        vol = make_volume(d, values);
        for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) {
            double worst = 0;
            an = make_analysis(vol, w);
            if (!an) continue;
            wcast_analysis_info_init(&ai);
            wcast_analysis_get_info(an, &ai, NULL);
            for (j = 1; j <= ai.levels; j++) worst = ai.max_detail[j] > worst ? ai.max_detail[j] : worst;
            CHECK(worst <= ai.zero_tolerance, "constant %g, wavelet %u: max detail %g, tolerance %g",
                  (double)magnitudes[m], (unsigned)w, worst, ai.zero_tolerance);
            wcast_analysis_destroy(an);
        }
        wcast_volume_destroy(vol);
        /* A step of half the magnitude between x = 7 and 8 is invisible to
         * Haar until level 4, whose cell spans both halves: by then the
         * approximations have grown by 2^4.5 (past FLT_MAX unless the
         * analysis scales). The normalised detail is exactly half the step. */
        for (i = 0; i < n; i++) values[i] = (i % 16) < 8 ? magnitudes[m] : 0.5f * magnitudes[m];
        vol = make_volume(d, values);
        an = make_analysis(vol, WCAST_WAVELET_HAAR);
        if (an) {
            wcast_analysis_get_info(an, &ai, NULL);
            /* 1e-6: the float working copy rounds each of 12 passes */
            CHECK(ai.levels == 4 && ai.max_detail[1] <= ai.zero_tolerance &&
                      fabs(ai.max_detail[4] - 0.25 * magnitudes[m]) <= 1e-6 * magnitudes[m],
                  "step of %g: level-1 detail %g, level-4 detail %g", 0.5 * magnitudes[m],
                  ai.max_detail[1], ai.max_detail[4]);
            wcast_analysis_destroy(an);
        }
        wcast_volume_destroy(vol);
        free(values);
    }
}

/* The full rule follows the cover intervals exactly, whatever their shape:
 * an analysis with hand-made covers whose sets K(v) of covering cells are
 * not contiguous (the real covers are, see test_cover_monotone) gives the
 * levels of the definition evaluated directly on those covers. */
static void test_irregular_covers(void)
{
    wcast_analysis an;
    wcast_index_options io;
    wcast_index *ix = NULL;
    const uint32_t d[3] = {12, 6, 5};
    uint32_t j, a, k, levels = 2, x, y, z;
    size_t bad = 0, multi_run_axes = 0;
    memset(&an, 0, sizeof an);
    wcast__alloc_from(&an.alloc, NULL, NULL);
    memcpy(an.dims, d, sizeof an.dims);
    an.levels = levels;
    an.wavelet = WCAST_WAVELET_D4;
    for (j = 1; j <= levels; j++) {
        size_t cells;
        for (a = 0; a < 3; a++) {
            uint32_t c = (d[a] + (1u << j) - 1) >> j;
            an.cell_dims[j][a] = c;
            an.cover_lo[j][a] = (uint32_t *)malloc(c * sizeof(uint32_t));
            an.cover_hi[j][a] = (uint32_t *)malloc(c * sizeof(uint32_t));
            for (k = 0; k < c; k++) {
                uint32_t p = (uint32_t)(rng_unit() * d[a]), q = (uint32_t)(rng_unit() * d[a]);
                an.cover_lo[j][a][k] = p < q ? p : q;
                an.cover_hi[j][a][k] = p < q ? q : p;
            }
        }
        cells = (size_t)an.cell_dims[j][0] * an.cell_dims[j][1] * an.cell_dims[j][2];
        an.cell_max[j] = (float *)malloc(cells * sizeof(float));
        for (k = 0; k < cells; k++) an.cell_max[j][k] = (float)(rng_unit() < 0.15 ? 9.0 : 1.0);
    }
    /* some voxel must see a gap in its covering cells, or this test is moot */
    for (j = 1; j <= levels; j++)
        for (a = 0; a < 3; a++) {
            uint32_t v, found = 0;
            for (v = 0; v < d[a] && !found; v++) {
                int state = 0; /* 0 before, 1 inside, 2 after a run */
                for (k = 0; k < an.cell_dims[j][a]; k++) {
                    int in = an.cover_lo[j][a][k] <= v && v <= an.cover_hi[j][a][k];
                    if (in && state == 2) found = 1;
                    if (in) state = 1;
                    else if (state == 1) state = 2;
                }
            }
            multi_run_axes += found;
        }
    CHECK(multi_run_axes > 0, "irregular covers have gaps on %zu axes", multi_run_axes);
    wcast_index_options_init(&io);
    io.error_bound = 5.0f;
    io.guard = 0;
    CHECK(wcast_index_create(&an, &io, &ix, NULL) == WCAST_OK, "index on hand-made covers");
    for (z = 0; ix && z < d[2]; z++)
        for (y = 0; y < d[1]; y++)
            for (x = 0; x < d[0]; x++) {
                uint32_t v[3] = {x, y, z}, level = 0, k0, k1, k2;
                for (j = 1; j <= levels; j++) {
                    const uint32_t *c = an.cell_dims[j];
                    int pass = 1;
                    for (k2 = 0; k2 < c[2]; k2++)
                        for (k1 = 0; k1 < c[1]; k1++)
                            for (k0 = 0; k0 < c[0]; k0++) {
                                uint32_t kk[3] = {k0, k1, k2};
                                int covered = 1;
                                for (a = 0; a < 3; a++)
                                    covered &= an.cover_lo[j][a][kk[a]] <= v[a] && v[a] <= an.cover_hi[j][a][kk[a]];
                                if (covered && an.cell_max[j][k0 + c[0] * (k1 + c[1] * k2)] > 5.0f) pass = 0;
                            }
                    if (!pass) break;
                    level = j;
                }
                bad += wcast__index_level_at(ix, x + d[0] * (y + d[1] * z)) != level;
            }
    CHECK(ix && bad == 0, "irregular covers: %zu voxels differ from the definition", bad);
    wcast_index_destroy(ix);
    for (j = 1; j <= levels; j++) {
        free(an.cell_max[j]);
        for (a = 0; a < 3; a++) {
            free(an.cover_lo[j][a]);
            free(an.cover_hi[j][a]);
        }
    }
}

static void test_constant_volumes(void)
{
    static const uint32_t shapes[][3] = {{41, 41, 41}, {48, 62, 42}, {5, 7, 3}, {256, 256, 4}, {1, 9, 9}};
    size_t s;
    for (s = 0; s < sizeof shapes / sizeof shapes[0]; s++) {
        const uint32_t *d = shapes[s];
        size_t n = (size_t)d[0] * d[1] * d[2], i;
        float *values = alloc_values(d);
        wcast_volume *vol;
        uint32_t w, j;
        for (i = 0; i < n; i++) values[i] = 200.0f;
        vol = make_volume(d, values);
        for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) {
            wcast_analysis *an = make_analysis(vol, w);
            wcast_analysis_info ai;
            uint32_t rule;
            double worst = 0;
            if (!an) continue;
            wcast_analysis_info_init(&ai);
            wcast_analysis_get_info(an, &ai, NULL);
            CHECK(ai.levels == wcast__dwt_level_cap(d), "levels %u", (unsigned)ai.levels);
            if (s == 3) CHECK(ai.levels == 2, "256x256x4 has 2 levels");
            if (s == 4) CHECK(ai.levels == 0, "a dim of 1 gives 0 levels");
            for (j = 1; j <= ai.levels; j++) worst = ai.max_detail[j] > worst ? ai.max_detail[j] : worst;
            CHECK(worst <= ai.zero_tolerance && ai.zero_tolerance > 0,
                  "w%u %ux%ux%u constant: max detail %.3g vs tolerance %.3g", (unsigned)w,
                  (unsigned)d[0], (unsigned)d[1], (unsigned)d[2], worst, ai.zero_tolerance);
            for (rule = 0; rule <= 1; rule++) {
                wcast_index *ix = make_index(an, 0.0f, rule, 1);
                CHECK(ix && ix->histogram[ai.levels] == n, "w%u rule %u: every voxel at level %u",
                      (unsigned)w, (unsigned)rule, (unsigned)ai.levels);
                wcast_index_destroy(ix);
            }
            wcast_analysis_destroy(an);
        }
        wcast_volume_destroy(vol);
        free(values);
    }
}

/* The guard's erosions run specialised for strips of 4 words (rows of
 * 193..256 voxels) and of 64 words (64 words per slice): the guard
 * property, checked voxel by voxel against the unguarded index, on volumes
 * that take those paths. */
static void test_guard_wide(void)
{
    static const uint32_t shapes[][3] = {{256, 8, 6}, {64, 64, 4}};
    size_t s;
    for (s = 0; s < 2; s++) {
        test_volume t;
        wcast_volume *vol;
        wcast_analysis *an;
        t.name = "wide";
        memcpy(t.dims, shapes[s], sizeof t.dims);
        fill_random(&t);
        vol = make_volume(t.dims, t.values);
        an = make_analysis(vol, WCAST_WAVELET_D4);
        if (an) {
            test_guard_property(an, 3.0f, 0.5f);
            test_guard_property(an, 8.0f, 1.0f);
        }
        wcast_analysis_destroy(an);
        wcast_volume_destroy(vol);
        free(t.values);
    }
}

/* The largest error bound: every finite detail is below it (the build
 * compares with the largest float not above E + tolerance, which must not
 * overflow), so every voxel gets the top level, guard or not. */
static void test_largest_bound(const test_volume *t)
{
    wcast_volume *vol = make_volume(t->dims, t->values);
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2];
    uint32_t w, guard;
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) {
        wcast_analysis *an = make_analysis(vol, w);
        for (guard = 0; an && guard <= 1; guard++) {
            wcast_index *ix = make_index(an, FLT_MAX, WCAST_RULE_FULL, guard);
            CHECK(ix && ix->histogram[an->levels] == n && ix->max_level == an->levels,
                  "w%u guard %u E = FLT_MAX: %llu of %zu voxels at level %u", (unsigned)w,
                  (unsigned)guard, ix ? (unsigned long long)ix->histogram[an->levels] : 0ull, n,
                  (unsigned)an->levels);
            wcast_index_destroy(ix);
        }
        wcast_analysis_destroy(an);
    }
    wcast_volume_destroy(vol);
}

/* ---- cancel ------------------------------------------------------------- */

typedef struct progress_log {
    int calls, stop_at;
    float last;
    int decreasing;
} progress_log;

static int32_t progress_cb(void *user, float fraction)
{
    progress_log *p = (progress_log *)user;
    if (fraction < p->last || fraction < 0 || fraction > 1) p->decreasing = 1;
    p->last = fraction;
    return ++p->calls >= p->stop_at;
}

static void test_cancel(const test_volume *t)
{
    long before = live_blocks;
    wcast_volume *vol = make_volume(t->dims, t->values);
    wcast_analysis_options ao;
    wcast_index_options io;
    wcast_analysis *an = NULL;
    wcast_index *ix = NULL;
    progress_log log;
    int stop;
    int total_calls;
    /* how many calls does a full run make? */
    memset(&log, 0, sizeof log);
    log.stop_at = 1 << 30;
    wcast_analysis_options_init(&ao);
    ao.allocator = &counting;
    ao.progress = progress_cb;
    ao.progress_user = &log;
    CHECK(wcast_analysis_create(vol, &ao, &an, NULL) == WCAST_OK, "analysis with progress");
    CHECK(log.calls >= 2 && !log.decreasing && log.last == 1.0f, "analysis progress %d calls",
          log.calls);
    total_calls = log.calls;
    for (stop = 1; stop <= total_calls; stop++) {
        wcast_analysis *c = (wcast_analysis *)&log; /* must be overwritten with NULL */
        wcast_status st;
        long live = live_blocks;
        memset(&log, 0, sizeof log);
        log.stop_at = stop;
        st = wcast_analysis_create(vol, &ao, &c, NULL);
        CHECK(st == WCAST_ERR_CANCELLED && c == NULL && live_blocks == live,
              "analysis cancel at call %d: status %d, leaked %ld", stop, (int)st, live_blocks - live);
    }
    memset(&log, 0, sizeof log);
    log.stop_at = 1 << 30;
    wcast_index_options_init(&io);
    io.error_bound = 5.0f;
    io.allocator = &counting;
    io.progress = progress_cb;
    io.progress_user = &log;
    CHECK(wcast_index_create(an, &io, &ix, NULL) == WCAST_OK, "index with progress");
    CHECK(log.calls >= 2 && !log.decreasing && log.last == 1.0f, "index progress %d calls", log.calls);
    wcast_index_destroy(ix);
    total_calls = log.calls;
    for (stop = 1; stop <= total_calls; stop++) {
        wcast_status st;
        long live = live_blocks;
        ix = (wcast_index *)&log;
        memset(&log, 0, sizeof log);
        log.stop_at = stop;
        st = wcast_index_create(an, &io, &ix, NULL);
        CHECK(st == WCAST_ERR_CANCELLED && ix == NULL && live_blocks == live,
              "index cancel at call %d: status %d, leaked %ld", stop, (int)st, live_blocks - live);
    }
    wcast_analysis_destroy(an);
    wcast_volume_destroy(vol);
    CHECK(live_blocks == before, "%ld blocks leaked across the cancel tests", live_blocks - before);
}

/* ---- bad options ---------------------------------------------------------- */

static void test_bad_options(const test_volume *t)
{
    wcast_volume *vol = make_volume(t->dims, t->values);
    wcast_analysis_options ao;
    wcast_index_options io;
    wcast_analysis *an = NULL;
    wcast_index *ix;
    wcast_error err;
    wcast_allocator half = {count_alloc, NULL, NULL};
    struct { const char *what; float e, step; uint32_t rule, guard, max_level, size; wcast_status st; } cases[] = {
        {"E NaN", NAN, 0.5f, 0, 1, 15, 0, WCAST_ERR_NOT_FINITE},
        {"E inf", INFINITY, 0.5f, 0, 1, 15, 0, WCAST_ERR_NOT_FINITE},
        {"E < 0", -1.0f, 0.5f, 0, 1, 15, 0, WCAST_ERR_INVALID},
        {"rule 2", 1.0f, 0.5f, 2, 1, 15, 0, WCAST_ERR_INVALID},
        {"guard 2", 1.0f, 0.5f, 0, 2, 15, 0, WCAST_ERR_INVALID},
        {"step 0", 1.0f, 0.0f, 0, 1, 15, 0, WCAST_ERR_INVALID},
        {"step 1/128", 1.0f, 1.0f / 128, 0, 1, 15, 0, WCAST_ERR_INVALID},
        {"step 17", 1.0f, 17.0f, 0, 1, 15, 0, WCAST_ERR_INVALID},
        {"step NaN", 1.0f, NAN, 0, 1, 15, 0, WCAST_ERR_NOT_FINITE},
        {"max_level 16", 1.0f, 0.5f, 0, 1, 16, 0, WCAST_ERR_INVALID},
        {"struct_size", 1.0f, 0.5f, 0, 1, 15, 4, WCAST_ERR_STRUCT_SIZE},
        {"step 1/64 ok", 1.0f, 1.0f / 64, 0, 1, 15, 0, WCAST_OK},
        {"step 16 ok", 1.0f, 16.0f, 0, 0, 15, 0, WCAST_OK},
    };
    size_t i;
    wcast_error_init(&err);
    wcast_analysis_options_init(&ao);
    CHECK(wcast_analysis_create(NULL, &ao, &an, &err) == WCAST_ERR_NULL && !an, "NULL volume");
    CHECK(wcast_analysis_create(vol, NULL, &an, &err) == WCAST_ERR_NULL && !an, "NULL opts");
    CHECK(wcast_analysis_create(vol, &ao, NULL, &err) == WCAST_ERR_NULL, "NULL out");
    ao.wavelet = WCAST_WAVELET_NONE;
    CHECK(wcast_analysis_create(vol, &ao, &an, &err) == WCAST_ERR_INVALID && !an && err.message[0],
          "wavelet NONE: %s", err.message);
    ao.wavelet = 7;
    CHECK(wcast_analysis_create(vol, &ao, &an, &err) == WCAST_ERR_INVALID && !an, "wavelet 7");
    wcast_analysis_options_init(&ao);
    ao.max_levels = 16;
    CHECK(wcast_analysis_create(vol, &ao, &an, &err) == WCAST_ERR_INVALID && !an, "max_levels 16");
    wcast_analysis_options_init(&ao);
    ao.struct_size = 8;
    CHECK(wcast_analysis_create(vol, &ao, &an, &err) == WCAST_ERR_STRUCT_SIZE && !an, "struct_size");
    wcast_analysis_options_init(&ao);
    ao.allocator = &half;
    CHECK(wcast_analysis_create(vol, &ao, &an, &err) == WCAST_ERR_INVALID && !an, "half allocator");
    wcast_analysis_options_init(&ao);
    ao.max_levels = 1;
    CHECK(wcast_analysis_create(vol, &ao, &an, &err) == WCAST_OK && an && an->levels == 1,
          "max_levels 1 gives 1 level");
    {
        wcast_analysis_info ai;
        wcast_analysis_info_init(&ai);
        ai.struct_size = 3;
        CHECK(wcast_analysis_get_info(an, &ai, &err) == WCAST_ERR_STRUCT_SIZE, "info size");
        CHECK(wcast_analysis_get_info(NULL, &ai, &err) == WCAST_ERR_NULL, "info NULL");
    }
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        wcast_status st;
        wcast_index_options_init(&io);
        io.error_bound = cases[i].e;
        io.guard_step_voxels = cases[i].step;
        io.rule = cases[i].rule;
        io.guard = cases[i].guard;
        io.max_level = cases[i].max_level;
        if (cases[i].size) io.struct_size = cases[i].size;
        ix = (wcast_index *)&io;
        st = wcast_index_create(an, &io, &ix, &err);
        CHECK(st == cases[i].st && (st == WCAST_OK) == (ix != NULL) &&
                  (st == WCAST_OK || (err.status == st && err.message[0])),
              "%s: status %d (%s)", cases[i].what, (int)st, err.message);
        wcast_index_destroy(ix);
    }
    wcast_index_options_init(&io);
    CHECK(wcast_index_create(NULL, &io, &ix, &err) == WCAST_ERR_NULL && !ix, "NULL analysis");
    CHECK(wcast_index_create(an, NULL, &ix, &err) == WCAST_ERR_NULL && !ix, "NULL options");
    wcast_analysis_destroy(an);
    wcast_volume_destroy(vol);
}

/* ---- neghip ------------------------------------------------------------- */

static void test_neghip(void)
{
    char buf[512];
    const char *path = check_shared_data("neghip_64x64x64_uint8.raw", buf, sizeof buf);
    static const float es[] = {0, 1, 3, 5, 10};
    uint8_t *bytes;
    FILE *f;
    wcast_volume_desc vd;
    wcast_volume *vol = NULL;
    uint32_t w, rule;
    if (!path) {
        SKIP("neghip_64x64x64_uint8.raw not found under ../shared/data");
        return;
    }
    bytes = (uint8_t *)malloc(64 * 64 * 64);
    f = fopen(path, "rb");
    CHECK(f && fread(bytes, 1, 64 * 64 * 64, f) == 64 * 64 * 64, "read neghip");
    if (f) fclose(f);
    wcast_volume_desc_init(&vd);
    vd.dims[0] = vd.dims[1] = vd.dims[2] = 64;
    vd.samples = bytes;
    CHECK(wcast_volume_create(&vd, &vol, NULL) == WCAST_OK, "neghip volume");
    printf("neghip 64^3, guard on, d = 0.5: %% of voxels per level 0..5\n");
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) {
        wcast_analysis *an = make_analysis(vol, w);
        for (rule = 0; rule <= 1 && an; rule++) {
            double above0[5];
            size_t k;
            for (k = 0; k < 5; k++) {
                wcast_index *ix = make_index(an, es[k], rule, 1);
                uint32_t l;
                if (!ix) continue;
                printf("  %-4s %-9s E=%-2g:", w == 1 ? "haar" : w == 2 ? "d4" : "bl33",
                       rule ? "footprint" : "full", (double)es[k]);
                for (l = 0; l <= 5; l++) printf(" %5.1f", 100.0 * (double)ix->histogram[l] / (double)ix->voxels);
                printf("\n");
                above0[k] = 1.0 - (double)ix->histogram[0] / (double)ix->voxels;
                wcast_index_destroy(ix);
            }
            if (w == WCAST_WAVELET_D4 && rule == WCAST_RULE_FULL)
                CHECK(above0[4] > above0[0], "D4 full: E=10 skips more (%.3f) than E=0 (%.3f)",
                      above0[4], above0[0]);
        }
        wcast_analysis_destroy(an);
    }
    wcast_volume_destroy(vol);
    free(bytes);
}

int main(void)
{
    test_volume vols[10] = {
        {"random 8^3", {8, 8, 8}, NULL},          {"random 12x10x9", {12, 10, 9}, NULL},
        {"block 16^3", {16, 16, 16}, NULL},       {"plate 16x12x16", {16, 12, 16}, NULL},
        {"noise 8x9x10", {8, 9, 10}, NULL},       {"random 16x8x11", {16, 8, 11}, NULL},
        /* long enough in x that BL33's 34-voxel level-1 cover does not
         * span the axis, so its high-pass reach (one voxel beyond the
         * low-pass one) matters */
        {"random 64x8x8", {64, 8, 8}, NULL},
        /* rows of several 64-bit words (the index works on bit planes with
         * 64 voxels a word): runs and covers across word boundaries; 144 =
         * 9 x 16 (whole bytes of packed nibbles, a part word at the end)
         * and 130 (neither) */
        {"random 144x6x5", {144, 6, 5}, NULL},
        {"random 130x5x6", {130, 5, 6}, NULL},
        /* whole-word rows (the digits then live in the packed index) that
         * repeat over y */
        {"boxes 128x12x10", {128, 12, 10}, NULL},
    };
    size_t i;
    fill_random(&vols[0]);
    fill_random(&vols[1]);
    fill_block(&vols[2]);
    fill_plate(&vols[3]);
    fill_uniform_noise(&vols[4]);
    fill_random(&vols[5]);
    fill_random(&vols[6]);
    fill_random(&vols[7]);
    fill_random(&vols[8]);
    fill_boxes(&vols[9]);
    for (i = 0; i < 10; i++) test_against_brute_force(&vols[i]);
    test_packing();
    test_rethreshold_and_monotone(&vols[1]);
    test_rethreshold_and_monotone(&vols[2]);
    test_constant_volumes();
    test_extreme_magnitudes();
    test_irregular_covers();
    test_largest_bound(&vols[1]);
    test_guard_wide();
    test_cancel(&vols[5]);
    test_bad_options(&vols[1]);
    test_neghip();
    for (i = 0; i < 10; i++) free(vols[i].values);
    CHECK(live_blocks == 0, "%ld blocks leaked", live_blocks);
    return check_summary("test_index");
}

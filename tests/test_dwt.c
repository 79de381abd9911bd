/*
 * test_dwt.c -- proves the filters and the 3D transform are right:
 *  - the Haar, D4 and BL33 taps: sums, QMF partner, orthogonality (exact
 *    for Haar/D4, within the truncation error for BL33), symmetry, and
 *    BL33 against the table of ALGORITHM.md;
 *  - Haar and D4 coefficients equal PyWavelets' (fixtures/pywt_*.txt, made
 *    by fixtures/make_pywt_fixtures.py) in 1D (double) and 3D (float);
 *  - the periodic transform reconstructs perfectly and conserves energy;
 *  - the symmetric in-place 3D transform equals a naive separable
 *    reference for odd and non-power-of-two dims, and each of its 1D
 *    passes equals wcast__dwt1d line by line, bit for bit;
 *  - constant data gives (normalised) details below the analysis' zero
 *    tolerance for every wavelet and awkward dims;
 *  - the level-count rule.
 *
 * Mapping to PyWavelets (mode='periodization'). Our filters are anchored
 * at 2k + low_start (Haar 0, D4 -1), and PyWavelets starts db2 one sample
 * earlier than a filter anchored at 2k would (the phase note of
 * ALGORITHM.md), which is exactly our D4 phase: so indices agree one to
 * one, cA_pywt[k] = approx[k] for both. Details: our high-pass is
 * g[n] = (-1)^n h[1-n]; for Haar that is PyWavelets' dec_hi (cD =
 * (x0 - x1)/sqrt2), for D4 it is its negative: cD_pywt[k] = -detail[k].
 * A 3D detail has one high-pass factor per 'd' axis, so its sign is
 * (-1)^(number of high-pass axes) for D4 and +1 for Haar.
 */
#include "check.h"
#include "internal.h"

#include <math.h>
#include <string.h>

/* BL33 taps h[0..16] from ALGORITHM.md (5 decimals). */
static const double bl33_table[17] = {.76572,  .43430,  -.05017, -.11013, .03206,  .04211,
                                      -.01717, -.01800, .00868,  .00821,  -.00435, -.00389,
                                      .00219,  .00188,  -.00110, -.00093, .00056};

static uint32_t rng_state = 12345u;
static double rng_unit(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return (double)(rng_state >> 8) / 16777216.0;
}

static void test_taps(void)
{
    uint32_t w;
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) {
        wcast__filter f;
        double sum_lo = 0, sum_hi = 0, even = 0, odd = 0, orth_err = 0, cross_err = 0;
        int m, t, u;
        CHECK(wcast__filter_get(w, &f), "filter %u", (unsigned)w);
        for (t = 0; t < (int)f.low_length; t++) {
            int n = f.low_start + t;
            sum_lo += f.low[t];
            sum_hi += f.high[t];
            if (n % 2 != 0) odd += f.low[t];
            else even += f.low[t];
        }
        /* Sums are built to hold exactly; 1e-14 allows for double rounding
         * of 33 additions. */
        CHECK(fabs(sum_lo - sqrt(2.0)) < 1e-14, "wavelet %u: sum h = %.17g", (unsigned)w, sum_lo);
        CHECK(fabs(sum_hi) < 1e-14, "wavelet %u: sum g = %.3g", (unsigned)w, sum_hi);
        CHECK(fabs(even - sqrt(0.5)) < 1e-14 && fabs(odd - sqrt(0.5)) < 1e-14,
              "wavelet %u: even %.17g odd %.17g (H(pi) = 0 needs both 1/sqrt2)", (unsigned)w,
              even, odd);
        /* Orthogonality of the shifted filters: sum_t h[t] h[t+2m] = delta_m,
         * and the same for g, and h against g for every shift. */
        for (m = -16; m <= 16; m++) {
            double hh = 0, gg = 0, hg = 0;
            for (t = 0; t < (int)f.low_length; t++) {
                u = t + 2 * m;
                if (u >= 0 && u < (int)f.low_length) {
                    hh += f.low[t] * f.low[u];
                    gg += f.high[t] * f.high[u];
                }
                /* g's taps start at high_start, h's at low_start */
                u = t + 2 * m + f.low_start - f.high_start;
                if (u >= 0 && u < (int)f.high_length) hg += f.low[t] * f.high[u];
            }
            if (fabs(hh - (m == 0)) > orth_err) orth_err = fabs(hh - (m == 0));
            if (fabs(gg - (m == 0)) > orth_err) orth_err = fabs(gg - (m == 0));
            if (fabs(hg) > cross_err) cross_err = fabs(hg);
        }
        if (w == WCAST_WAVELET_BL33) {
            /* Truncation to 33 taps costs orthogonality; ALGORITHM.md
             * measured 5.1e-4 after the even/odd renormalisation. 6e-4
             * bounds that with margin yet fails for a wrong derivation
             * (the sum-only normalisation or wrong A(w) give > 1e-3). */
            CHECK(orth_err < 6e-4 && orth_err > 1e-5, "BL33 orthogonality error %.3g", orth_err);
            for (t = 0; t <= 16; t++) {
                CHECK(f.low[16 + t] == f.low[16 - t], "BL33 symmetric at %d", t);
                /* the table has 5 decimals: half a unit of the last place */
                CHECK(fabs(f.low[16 + t] - bl33_table[t]) <= 5.0001e-6,
                      "BL33 h[%d] = %.6f, table %.5f", t, f.low[16 + t], bl33_table[t]);
            }
            CHECK(f.low_start == -16 && f.high_start == -15, "BL33 phases %d %d",
                  (int)f.low_start, (int)f.high_start);
            /* g symmetric about n = 1, i.e. about index t = 16 */
            for (t = 0; t <= 16; t++)
                CHECK(fabs(f.high[16 + t] - f.high[16 - t]) < 1e-17, "g symmetric at %d", t);
        } else {
            /* Haar and D4 are exactly orthogonal up to double rounding. */
            CHECK(orth_err < 1e-15, "wavelet %u orthogonality error %.3g", (unsigned)w, orth_err);
        }
        /* The QMF pair is orthogonal at every shift (exact by the
         * (-1)^n h[1-n] construction, for any h). */
        CHECK(cross_err < 1e-15, "wavelet %u h.g cross error %.3g", (unsigned)w, cross_err);
    }
    {
        wcast__filter f;
        CHECK(!wcast__filter_get(WCAST_WAVELET_NONE, &f), "NONE has no filter");
        CHECK(!wcast__filter_get(99, &f), "unknown wavelet has no filter");
    }
}

static int64_t ref_mirror(int64_t i, int64_t n)
{
    /* reflect repeatedly: -1 -> 0, n -> n-1 */
    while (i < 0 || i >= n) {
        if (i < 0) i = -1 - i;
        if (i >= n) i = 2 * n - 1 - i;
    }
    return i;
}

static void test_mirror(void)
{
    /* half-sample symmetric: ... 1 0 | 0 1 2 3 | 3 2 1 0 | 0 1 ... */
    static const int64_t around4[] = {1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0, 1}; /* i = -2..9 */
    int64_t i, n;
    for (i = -2; i <= 9; i++)
        CHECK(wcast__mirror(i, 4) == around4[i + 2], "mirror(%lld, 4) = %lld", (long long)i,
              (long long)wcast__mirror(i, 4));
    for (n = 1; n <= 7; n++)
        for (i = -40; i <= 40; i++)
            CHECK(wcast__mirror(i, n) == ref_mirror(i, n), "mirror(%lld, %lld)", (long long)i,
                  (long long)n);
}

/* ---- PyWavelets fixtures ------------------------------------------------ */

typedef struct fixture {
    uint32_t dims[3];
    uint32_t levels;
    size_t inputs, coefs;
    double x[1024];
    struct { int j, o[3], k[3]; double v; } c[1100];
} fixture;

static fixture fixture_buf;

static int fixture_load(const char *path, int three_d, fixture *fx)
{
    char line[256];
    FILE *f = fopen(path, "r");
    memset(fx, 0, sizeof *fx);
    fx->dims[0] = fx->dims[1] = fx->dims[2] = 1;
    if (!f) return 0;
    while (fgets(line, sizeof line, f)) {
        unsigned a, b, c;
        double v;
        if (line[0] == '#') continue;
        if (sscanf(line, "dims %u %u %u", &a, &b, &c) == 3) {
            fx->dims[0] = a; fx->dims[1] = b; fx->dims[2] = c;
        } else if (sscanf(line, "n %u", &a) == 1) {
            fx->dims[0] = a;
        } else if (sscanf(line, "levels %u", &a) == 1) {
            fx->levels = a;
        } else if (sscanf(line, "x %lf", &v) == 1 && fx->inputs < 1024) {
            fx->x[fx->inputs++] = v;
        } else if (fx->coefs < 1100) {
            int j, o0, o1, o2, k0, k1, k2;
            if (three_d && sscanf(line, "coef %d %d %d %d %d %d %d %lf", &j, &o0, &o1, &o2, &k0,
                                  &k1, &k2, &v) == 8) {
                fx->c[fx->coefs].j = j;
                fx->c[fx->coefs].o[0] = o0; fx->c[fx->coefs].o[1] = o1; fx->c[fx->coefs].o[2] = o2;
                fx->c[fx->coefs].k[0] = k0; fx->c[fx->coefs].k[1] = k1; fx->c[fx->coefs].k[2] = k2;
                fx->c[fx->coefs++].v = v;
            } else if (!three_d && sscanf(line, "coef %d %d %d %lf", &j, &o0, &k0, &v) == 4) {
                fx->c[fx->coefs].j = j;
                fx->c[fx->coefs].o[0] = o0;
                fx->c[fx->coefs].k[0] = k0;
                fx->c[fx->coefs++].v = v;
            }
        }
    }
    fclose(f);
    return 1;
}

static void test_pywt_1d(uint32_t wavelet, const char *path)
{
    fixture *fx = &fixture_buf;
    wcast__filter f;
    double cur[64], approx[64], detail[6][64], maxerr = 0;
    size_t n, i, j;
    double detail_sign = wavelet == WCAST_WAVELET_D4 ? -1.0 : 1.0;
    if (!fixture_load(path, 0, fx)) {
        CHECK(0, "fixture %s missing", path);
        return;
    }
    CHECK(fx->inputs == 32 && fx->levels == 3 && fx->coefs == 32, "%s: %zu inputs %zu coefs",
          path, fx->inputs, fx->coefs);
    wcast__filter_get(wavelet, &f);
    n = fx->inputs;
    memcpy(cur, fx->x, n * sizeof *cur);
    for (j = 1; j <= fx->levels; j++) {
        wcast__dwt1d(&f, WCAST__BOUNDARY_PERIODIC, cur, n, approx, detail[j]);
        n /= 2;
        memcpy(cur, approx, n * sizeof *cur);
    }
    for (i = 0; i < fx->coefs; i++) {
        int jj = fx->c[i].j, k = fx->c[i].k[0];
        double ours = fx->c[i].o[0] ? detail_sign * detail[jj][k] : cur[k];
        double err = fabs(ours - fx->c[i].v);
        if (err > maxerr) maxerr = err;
    }
    /* double arithmetic on values below 2^12: a few ulps of 4096 is 1e-12 */
    CHECK(maxerr < 1e-11, "%s: 1D max error %.3g", path, maxerr);
}

static void test_pywt_3d(uint32_t wavelet, const char *path)
{
    fixture *fx = &fixture_buf;
    wcast__filter f;
    size_t ext[3], i;
    float *data;
    double *scratch, maxerr = 0, maxval = 0;
    uint32_t h[WCAST_LEVEL_COUNT][3], j;
    if (!fixture_load(path, 1, fx)) {
        CHECK(0, "fixture %s missing", path);
        return;
    }
    CHECK(fx->inputs == 512 && fx->levels == 2 && fx->coefs == 512, "%s: %zu inputs %zu coefs",
          path, fx->inputs, fx->coefs);
    wcast__filter_get(wavelet, &f);
    wcast__dwt3d_extents(fx->dims, ext);
    data = (float *)calloc(ext[0] * ext[1] * ext[2], sizeof *data);
    scratch = (double *)malloc(wcast__dwt3d_scratch_doubles(ext) * sizeof *scratch);
    for (i = 0; i < fx->inputs; i++) {
        size_t x = i % fx->dims[0], y = (i / fx->dims[0]) % fx->dims[1], z = i / fx->dims[0] / fx->dims[1];
        data[x + ext[0] * (y + ext[1] * z)] = (float)fx->x[i];
    }
    wcast__dwt3d(&f, WCAST__BOUNDARY_PERIODIC, data, ext, fx->dims, fx->levels, scratch);
    for (j = 1; j <= fx->levels; j++) {
        int a;
        for (a = 0; a < 3; a++) h[j][a] = fx->dims[a] >> j;
    }
    for (i = 0; i < fx->coefs; i++) {
        int jj = fx->c[i].j, a, highs = 0;
        size_t pos[3];
        double ours, sign;
        for (a = 0; a < 3; a++) {
            pos[a] = (size_t)fx->c[i].o[a] * h[jj][a] + (size_t)fx->c[i].k[a];
            highs += fx->c[i].o[a];
        }
        sign = (wavelet == WCAST_WAVELET_D4 && (highs & 1)) ? -1.0 : 1.0;
        ours = sign * data[pos[0] + ext[0] * (pos[1] + ext[1] * pos[2])];
        if (fabs(ours - fx->c[i].v) > maxerr) maxerr = fabs(ours - fx->c[i].v);
        if (fabs(fx->c[i].v) > maxval) maxval = fabs(fx->c[i].v);
    }
    /* float storage: each of the 6 passes rounds to float (6e-8 relative);
     * 1e-6 of the largest coefficient bounds the accumulated rounding. */
    CHECK(maxerr < 1e-6 * maxval, "%s: 3D max error %.3g (largest %.1f)", path, maxerr, maxval);
    free(data);
    free(scratch);
}

/* ---- perfect reconstruction and energy (periodic) ---------------------- */

static void test_periodic_1d(uint32_t wavelet)
{
    wcast__filter f;
    double x[256], cur[256], a[128], d[256], back[256];
    double energy_in = 0, energy_out = 0, maxerr = 0;
    size_t n = 256, i, levels = 5, len;
    wcast__filter_get(wavelet, &f);
    for (i = 0; i < n; i++) {
        x[i] = 255.0 * rng_unit();
        energy_in += x[i] * x[i];
    }
    /* Forward: keep the details in d at their Mallat positions. */
    memcpy(cur, x, sizeof x);
    for (len = n, i = 0; i < levels; i++, len /= 2) {
        wcast__dwt1d(&f, WCAST__BOUNDARY_PERIODIC, cur, len, a, d + len / 2);
        memcpy(cur, a, len / 2 * sizeof *cur);
    }
    for (i = 0; i < len; i++) energy_out += cur[i] * cur[i];
    for (i = len; i < n; i++) energy_out += d[i] * d[i];
    /* Inverse. */
    for (; len < n; len *= 2) {
        wcast__idwt1d_periodic(&f, cur, d + len, 2 * len, back);
        memcpy(cur, back, 2 * len * sizeof *cur);
    }
    for (i = 0; i < n; i++)
        if (fabs(cur[i] - x[i]) > maxerr) maxerr = fabs(cur[i] - x[i]);
    /* double rounding on values up to 255 through 10 passes */
    CHECK(maxerr < 1e-12, "wavelet %u: 1D reconstruction error %.3g", (unsigned)wavelet, maxerr);
    CHECK(fabs(energy_out - energy_in) < 1e-12 * energy_in,
          "wavelet %u: energy %.17g vs %.17g", (unsigned)wavelet, energy_out, energy_in);
}

static void test_periodic_3d(uint32_t wavelet)
{
    uint32_t dims[3] = {16, 32, 8};
    size_t ext[3], i, n;
    float *data, *orig;
    double *scratch, e_in = 0, e_out = 0, maxerr = 0;
    wcast__filter f;
    wcast__filter_get(wavelet, &f);
    wcast__dwt3d_extents(dims, ext);
    n = ext[0] * ext[1] * ext[2];
    data = (float *)malloc(n * sizeof *data);
    orig = (float *)malloc(n * sizeof *orig);
    scratch = (double *)malloc(wcast__dwt3d_scratch_doubles(ext) * sizeof *scratch);
    for (i = 0; i < n; i++) {
        orig[i] = data[i] = (float)(255.0 * rng_unit());
        e_in += (double)orig[i] * orig[i];
    }
    wcast__dwt3d(&f, WCAST__BOUNDARY_PERIODIC, data, ext, dims, 3, scratch);
    for (i = 0; i < n; i++) e_out += (double)data[i] * data[i];
    wcast__idwt3d_periodic(&f, data, ext, dims, 3, scratch);
    for (i = 0; i < n; i++)
        if (fabs((double)data[i] - orig[i]) > maxerr) maxerr = fabs((double)data[i] - orig[i]);
    /* float storage after each of 18 passes: ~1e-5 of the 255 range */
    CHECK(maxerr < 1e-5 * 255.0, "wavelet %u: 3D reconstruction error %.3g", (unsigned)wavelet,
          maxerr);
    CHECK(fabs(e_out - e_in) < 1e-5 * e_in, "wavelet %u: 3D energy %.9g vs %.9g",
          (unsigned)wavelet, e_out, e_in);
    free(data);
    free(orig);
    free(scratch);
}

/* ---- symmetric transform against a naive reference --------------------- */

/* One 1D symmetric level along axis `axis` of a dense double cube src
 * (dims d), producing low (o = 0) or high (o = 1) with that axis halved. */
static void ref_pass(const wcast__filter *f, const double *src, const uint32_t d[3], int axis,
                     int o, double *dst)
{
    uint32_t od[3] = {d[0], d[1], d[2]}, x, y, z, t;
    od[axis] = (d[axis] + 1) / 2;
    for (z = 0; z < od[2]; z++)
        for (y = 0; y < od[1]; y++)
            for (x = 0; x < od[0]; x++) {
                uint32_t p[3] = {x, y, z};
                double acc = 0;
                int32_t start = o ? f->high_start : f->low_start;
                for (t = 0; t < f->low_length; t++) {
                    uint32_t q[3] = {x, y, z};
                    q[axis] = (uint32_t)ref_mirror(2 * (int64_t)p[axis] + start + t, d[axis]);
                    acc += (o ? f->high[t] : f->low[t]) * src[q[0] + d[0] * (q[1] + (size_t)d[1] * q[2])];
                }
                dst[x + od[0] * (y + (size_t)od[1] * z)] = acc;
            }
}

static void test_symmetric_reference(uint32_t wavelet, const uint32_t dims[3], uint32_t levels)
{
    wcast__filter f;
    size_t ext[3], nv = (size_t)dims[0] * dims[1] * dims[2], i;
    float *data;
    double *scratch, *approx, *t1, *t2, *t3, maxerr = 0, maxval = 0;
    uint32_t cur[3] = {dims[0], dims[1], dims[2]}, j;
    wcast__filter_get(wavelet, &f);
    wcast__dwt3d_extents(dims, ext);
    data = (float *)calloc(ext[0] * ext[1] * ext[2], sizeof *data);
    scratch = (double *)malloc(wcast__dwt3d_scratch_doubles(ext) * sizeof *scratch);
    approx = (double *)malloc(ext[0] * ext[1] * ext[2] * sizeof *approx);
    t1 = (double *)malloc(ext[0] * ext[1] * ext[2] * sizeof *t1);
    t2 = (double *)malloc(ext[0] * ext[1] * ext[2] * sizeof *t2);
    t3 = (double *)malloc(ext[0] * ext[1] * ext[2] * sizeof *t3);
    for (i = 0; i < nv; i++) {
        size_t x = i % dims[0], y = (i / dims[0]) % dims[1], z = i / dims[0] / dims[1];
        approx[i] = (double)(uint32_t)(255.0 * rng_unit());
        data[x + ext[0] * (y + ext[1] * z)] = (float)approx[i];
    }
    for (j = 1; j <= levels; j++) {
        uint32_t h[3], d1[3], d2[3], ox, oy, oz;
        int a;
        wcast__dwt3d_level(&f, WCAST__BOUNDARY_SYMMETRIC, data, ext, cur, scratch);
        for (a = 0; a < 3; a++) h[a] = (cur[a] + 1) / 2;
        d1[0] = h[0]; d1[1] = cur[1]; d1[2] = cur[2];
        d2[0] = h[0]; d2[1] = h[1]; d2[2] = cur[2];
        for (oz = 0; oz < 2; oz++)
            for (oy = 0; oy < 2; oy++)
                for (ox = 0; ox < 2; ox++) {
                    uint32_t x, y, z;
                    ref_pass(&f, approx, cur, 0, (int)ox, t1);
                    ref_pass(&f, t1, d1, 1, (int)oy, t2);
                    ref_pass(&f, t2, d2, 2, (int)oz, t3);
                    for (z = 0; z < h[2]; z++)
                        for (y = 0; y < h[1]; y++)
                            for (x = 0; x < h[0]; x++) {
                                double ref = t3[x + h[0] * (y + (size_t)h[1] * z)];
                                double got = data[(ox * h[0] + x) +
                                                  ext[0] * ((oy * h[1] + y) + ext[1] * (oz * h[2] + z))];
                                if (fabs(ref - got) > maxerr) maxerr = fabs(ref - got);
                                if (fabs(ref) > maxval) maxval = fabs(ref);
                            }
                    if (!ox && !oy && !oz) memcpy(t1, t3, (size_t)h[0] * h[1] * h[2] * sizeof *t3);
                }
        /* next level's input: the reference's own LLL (kept in t1 above) */
        memcpy(approx, t1, (size_t)h[0] * h[1] * h[2] * sizeof *approx);
        /* the float array continues from its own (rounded) LLL: the
         * reference is re-seeded from it so errors do not compound */
        {
            uint32_t x, y, z;
            for (z = 0; z < h[2]; z++)
                for (y = 0; y < h[1]; y++)
                    for (x = 0; x < h[0]; x++)
                        approx[x + h[0] * (y + (size_t)h[1] * z)] = data[x + ext[0] * (y + ext[1] * z)];
        }
        for (a = 0; a < 3; a++) cur[a] = h[a];
    }
    /* One level rounds its three passes to float: 1e-6 relative. */
    CHECK(maxerr < 1e-6 * maxval, "wavelet %u dims %ux%ux%u: symmetric vs reference %.3g (max %.1f)",
          (unsigned)wavelet, (unsigned)dims[0], (unsigned)dims[1], (unsigned)dims[2], maxerr, maxval);
    free(data);
    free(scratch);
    free(approx);
    free(t1);
    free(t2);
    free(t3);
}

/* ---- each 1D pass, bit for bit ------------------------------------------ */

/* One wcast__dwt3d_pass against wcast__dwt1d on every line of the current
 * sub-cube, the line rounded to float afterwards: the pass (SSE2 blocks of
 * eight outputs, lane loops, scalar tails) promises the same sums in the
 * same order, so the floats must be identical, not merely close. Random
 * non-integer data, dims that leave tails at every width. */
static void test_pass_bitwise(uint32_t wavelet, const uint32_t dims[3])
{
    wcast__filter f;
    size_t ext[3], total, i, bad = 0;
    float *data, *expect;
    double *scratch, *line, *approx, *detail;
    uint32_t cur[3] = {dims[0], dims[1], dims[2]}, j;
    wcast__filter_get(wavelet, &f);
    wcast__dwt3d_extents(dims, ext);
    total = ext[0] * ext[1] * ext[2];
    data = (float *)calloc(total, sizeof *data);
    expect = (float *)calloc(total, sizeof *expect);
    scratch = (double *)malloc(wcast__dwt3d_scratch_doubles(ext) * sizeof *scratch);
    line = (double *)malloc(3 * 128 * sizeof *line);
    approx = line + 128;
    detail = approx + 128;
    for (i = 0; i < total; i++) data[i] = (float)(rng_unit() * 2.0 - 0.5);
    for (j = 1; j <= 2; j++) {
        int axis, a;
        for (axis = 0; axis < 3; axis++) {
            /* the lines the pass filters: along x every (y < cur1, z <
             * cur2); along y and z the rows up to the previous passes'
             * even widths (their outputs reach 2h - 1) */
            size_t x_out = 2 * ((cur[0] + 1) / 2), y_out = 2 * ((cur[1] + 1) / 2);
            size_t stride = axis == 0 ? 1 : axis == 1 ? ext[0] : ext[0] * ext[1];
            size_t na = axis == 0 ? cur[1] : x_out, sa = axis == 0 ? ext[0] : 1;
            size_t nb = axis == 2 ? y_out : cur[2], sb = axis == 2 ? ext[0] : ext[0] * ext[1];
            size_t n = cur[axis], h = (n + 1) / 2, p, q, m;
            memcpy(expect, data, total * sizeof *data);
            for (q = 0; q < nb; q++)
                for (p = 0; p < na; p++) {
                    float *base = expect + p * sa + q * sb;
                    for (m = 0; m < n; m++) line[m] = (double)base[m * stride];
                    wcast__dwt1d(&f, WCAST__BOUNDARY_SYMMETRIC, line, n, approx, detail);
                    for (m = 0; m < h; m++) {
                        base[m * stride] = (float)approx[m];
                        base[(h + m) * stride] = (float)detail[m];
                    }
                }
            wcast__dwt3d_pass(&f, WCAST__BOUNDARY_SYMMETRIC, data, ext, cur, axis, scratch);
            for (i = 0; i < total; i++) bad += memcmp(&data[i], &expect[i], sizeof(float)) != 0;
        }
        for (a = 0; a < 3; a++) cur[a] = (cur[a] + 1) / 2;
    }
    CHECK(bad == 0, "wavelet %u dims %ux%ux%u: %zu floats differ from wcast__dwt1d's", (unsigned)wavelet,
          (unsigned)dims[0], (unsigned)dims[1], (unsigned)dims[2], bad);
    free(data);
    free(expect);
    free(scratch);
    free(line);
}

/* ---- constant data ------------------------------------------------------ */

static void test_constant(uint32_t wavelet, const uint32_t dims[3])
{
    const double value = 200.0;
    wcast__filter f;
    wcast__alloc alloc;
    size_t ext[3];
    float *data;
    double *scratch, phi[WCAST_LEVEL_COUNT], psi[WCAST_LEVEL_COUNT], worst = 0;
    /* the analysis' zero tolerance for data of this magnitude (analysis.c) */
    double tolerance = 1e-9 * value, approx_err = 0;
    uint32_t cur[3] = {dims[0], dims[1], dims[2]}, j, levels = wcast__dwt_level_cap(dims);
    size_t x, y, z;
    wcast__alloc_from(&alloc, NULL, NULL);
    wcast__filter_get(wavelet, &f);
    CHECK(wcast__basis_peaks(&f, levels, phi, psi, &alloc, NULL) == WCAST_OK, "peaks");
    wcast__dwt3d_extents(dims, ext);
    data = (float *)calloc(ext[0] * ext[1] * ext[2], sizeof *data);
    scratch = (double *)malloc(wcast__dwt3d_scratch_doubles(ext) * sizeof *scratch);
    for (z = 0; z < dims[2]; z++)
        for (y = 0; y < dims[1]; y++)
            for (x = 0; x < dims[0]; x++) data[x + ext[0] * (y + ext[1] * z)] = (float)value;
    for (j = 1; j <= levels; j++) {
        uint32_t h[3];
        double expect = value * pow(2.0, 1.5 * j);
        int a;
        wcast__dwt3d_level(&f, WCAST__BOUNDARY_SYMMETRIC, data, ext, cur, scratch);
        for (a = 0; a < 3; a++) h[a] = (cur[a] + 1) / 2;
        for (z = 0; z < 2 * h[2]; z++)
            for (y = 0; y < 2 * h[1]; y++)
                for (x = 0; x < 2 * h[0]; x++) {
                    int hx = x >= h[0], hy = y >= h[1], hz = z >= h[2];
                    double v = fabs((double)data[x + ext[0] * (y + ext[1] * z)]);
                    if (hx || hy || hz) {
                        double peak = (hx ? psi[j] : phi[j]) * (hy ? psi[j] : phi[j]) *
                                      (hz ? psi[j] : phi[j]);
                        if (v * peak > worst) worst = v * peak;
                    } else if (fabs(v - expect) > approx_err) {
                        approx_err = fabs(v - expect);
                    }
                }
        for (a = 0; a < 3; a++) cur[a] = h[a];
    }
    CHECK(worst <= tolerance, "wavelet %u dims %ux%ux%u: constant data detail %.3g > %.3g",
          (unsigned)wavelet, (unsigned)dims[0], (unsigned)dims[1], (unsigned)dims[2], worst,
          tolerance);
    /* approximations scale by sum(h)^3 = 2^1.5 per level; float storage */
    CHECK(approx_err <= 1e-6 * value * pow(2.0, 1.5 * levels), "wavelet %u: approx error %.3g",
          (unsigned)wavelet, approx_err);
    free(data);
    free(scratch);
}

static void test_level_cap(void)
{
    static const struct { uint32_t d[3], levels; } cases[] = {
        {{1, 1, 1}, 0},       {{1, 64, 64}, 0},         {{2, 2, 2}, 1},
        {{3, 3, 3}, 1},       {{256, 256, 4}, 2},       {{41, 41, 41}, 5},
        {{48, 62, 42}, 5},    {{5, 7, 3}, 1},           {{32768, 32768, 32768}, 15},
        {{65535, 65535, 65535}, 15}, {{64, 64, 64}, 6}, {{63, 64, 64}, 5},
    };
    size_t i;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++)
        CHECK(wcast__dwt_level_cap(cases[i].d) == cases[i].levels, "level cap %ux%ux%u = %u, want %u",
              (unsigned)cases[i].d[0], (unsigned)cases[i].d[1], (unsigned)cases[i].d[2],
              (unsigned)wcast__dwt_level_cap(cases[i].d), (unsigned)cases[i].levels);
}

int main(void)
{
    static const uint32_t odd_dims[][3] = {{41, 41, 41}, {48, 62, 42}, {5, 7, 3}};
    static const uint32_t ref_dims[][3] = {{5, 7, 3}, {9, 6, 11}, {16, 16, 16}};
    /* widths past and between the blocks of eight, odd and even */
    static const uint32_t pass_dims[][3] = {{37, 21, 19}, {64, 40, 33}, {100, 9, 17}};
    uint32_t w;
    size_t i;
    test_taps();
    test_mirror();
    test_level_cap();
    test_pywt_1d(WCAST_WAVELET_HAAR, "fixtures/pywt_haar_1d.txt");
    test_pywt_1d(WCAST_WAVELET_D4, "fixtures/pywt_d4_1d.txt");
    test_pywt_3d(WCAST_WAVELET_HAAR, "fixtures/pywt_haar_3d.txt");
    test_pywt_3d(WCAST_WAVELET_D4, "fixtures/pywt_d4_3d.txt");
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_D4; w++) {
        test_periodic_1d(w);
        test_periodic_3d(w);
    }
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) {
        for (i = 0; i < 3; i++) test_constant(w, odd_dims[i]);
        for (i = 0; i < 3; i++) test_symmetric_reference(w, ref_dims[i], i == 0 ? 1 : 2);
        for (i = 0; i < 3; i++) test_pass_bitwise(w, pass_dims[i]);
    }
    return check_summary("test_dwt");
}

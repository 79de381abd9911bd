/*
 * dwt.c -- the separable multilevel 3D discrete wavelet transform (Mallat
 * pyramid), in place on a float array, with double accumulation.
 *
 * Layout. The array has extents ext[a] = dims[a] rounded up to even. Level
 * j works on the current approximation, the sub-cube cur[a] =
 * ceil(dims[a] / 2^(j-1)) at the origin, and filters x, then y, then z.
 * Each 1D pass turns a line of n samples into h = ceil(n/2) approximation
 * coefficients at 0..h-1 followed by h details at h..2h-1; 2h <= ext, so
 * odd lengths fit too (the mirrored extension gives an odd line one more
 * coefficient than samples). Afterwards orientation (ox, oy, oz), o = 0
 * low-pass, 1 high-pass, is the h0 x h1 x h2 block at (ox h0, oy h1, oz h2),
 * and the next level continues on the (0,0,0) block.
 *
 * Precision. Samples are stored as float but every filter sum is taken in
 * double, so constant data gives details at double rounding level (about
 * 1e-16 relative per sum), which the analysis' zero tolerance absorbs.
 *
 * Boundaries. SYMMETRIC (half-sample mirror, what the analysis uses) and
 * PERIODIC (only for tests: with even lengths at every level it is an
 * orthogonal transform, so it reconstructs and conserves energy).
 */
#include "internal.h"

#include <string.h>

/* Widest reach of a filter past its 2k anchor, either side, plus one. */
#define DWT_PAD (WCAST__MAX_TAPS + 2)

uint32_t wcast__dwt_level_cap(const uint32_t dims[3])
{
    uint32_t m = dims[0], levels = 0;
    if (dims[1] < m) m = dims[1];
    if (dims[2] < m) m = dims[2];
    while (levels < WCAST_MAX_LEVEL && (m >> (levels + 1)) != 0) levels++;
    return levels;
}

void wcast__dwt3d_extents(const uint32_t dims[3], size_t ext[3])
{
    int a;
    for (a = 0; a < 3; a++) ext[a] = (size_t)dims[a] + (dims[a] & 1u);
}

size_t wcast__dwt3d_scratch_doubles(const size_t ext[3])
{
    /* Two planes of ext[0] x max(ext[1], ext[2]) (input copy and output or
     * accumulators), plus one padded line. */
    size_t tall = ext[1] > ext[2] ? ext[1] : ext[2];
    if (ext[0] > tall) tall = ext[0];
    return 2 * (ext[0] * tall + ext[0]) + ext[0] + 2 * DWT_PAD + 2 * tall;
}

/* Index i of the extended signal, reduced into [0, n). */
static size_t extend_index(int64_t i, size_t n, uint32_t boundary)
{
    if (boundary == WCAST__BOUNDARY_PERIODIC) {
        int64_t r = i % (int64_t)n;
        return (size_t)(r < 0 ? r + (int64_t)n : r);
    }
    return (size_t)wcast__mirror(i, (int64_t)n);
}

void wcast__dwt1d(const wcast__filter *f, uint32_t boundary, const double *in, size_t n,
                  double *approx, double *detail)
{
    size_t k, h = (n + 1) / 2;
    uint32_t t;
    for (k = 0; k < h; k++) {
        double lo = 0.0, hi = 0.0;
        int64_t base = 2 * (int64_t)k;
        for (t = 0; t < f->low_length; t++)
            lo += f->low[t] * in[extend_index(base + f->low_start + (int64_t)t, n, boundary)];
        for (t = 0; t < f->high_length; t++)
            hi += f->high[t] * in[extend_index(base + f->high_start + (int64_t)t, n, boundary)];
        approx[k] = lo;
        detail[k] = hi;
    }
}

void wcast__idwt1d_periodic(const wcast__filter *f, const double *approx, const double *detail,
                            size_t n, double *out)
{
    size_t k, i, h = n / 2;
    uint32_t t;
    for (i = 0; i < n; i++) out[i] = 0.0;
    /* The transpose of the analysis: each coefficient scatters its filter. */
    for (k = 0; k < h; k++) {
        int64_t base = 2 * (int64_t)k;
        for (t = 0; t < f->low_length; t++)
            out[extend_index(base + f->low_start + (int64_t)t, n, WCAST__BOUNDARY_PERIODIC)] +=
                f->low[t] * approx[k];
        for (t = 0; t < f->high_length; t++)
            out[extend_index(base + f->high_start + (int64_t)t, n, WCAST__BOUNDARY_PERIODIC)] +=
                f->high[t] * detail[k];
    }
}

/* x pass on one contiguous line of n floats: extend it once into a padded
 * double buffer so the tap loops need no index arithmetic. */
static void analyse_line(const wcast__filter *f, uint32_t boundary, float *line, size_t n,
                         double *padded)
{
    size_t k, h = (n + 1) / 2;
    int64_t i;
    uint32_t t;
    double *x0 = padded + DWT_PAD; /* x0[i] is sample i of the extended line */
    for (i = -DWT_PAD; i < (int64_t)n + DWT_PAD; i++)
        x0[i] = (double)line[extend_index(i, n, boundary)];
    for (k = 0; k < h; k++) {
        const double *lo_src = x0 + 2 * (int64_t)k + f->low_start;
        const double *hi_src = x0 + 2 * (int64_t)k + f->high_start;
        double lo = 0.0, hi = 0.0;
        for (t = 0; t < f->low_length; t++) lo += f->low[t] * lo_src[t];
        for (t = 0; t < f->high_length; t++) hi += f->high[t] * hi_src[t];
        line[k] = (float)lo;
        line[h + k] = (float)hi;
    }
}

/* y or z pass: n rows of `width` contiguous floats, `stride` apart, are
 * filtered along the row index, all columns at once (the inner loops run
 * over contiguous memory). */
static void analyse_rows(const wcast__filter *f, uint32_t boundary, float *base, size_t stride,
                         size_t n, size_t width, double *plane, double *acc_lo, double *acc_hi)
{
    size_t i, k, w, h = (n + 1) / 2;
    uint32_t t;
    for (i = 0; i < n; i++)
        for (w = 0; w < width; w++) plane[i * width + w] = (double)base[i * stride + w];
    for (k = 0; k < h; k++) {
        float *out_lo = base + k * stride, *out_hi = base + (h + k) * stride;
        for (w = 0; w < width; w++) acc_lo[w] = acc_hi[w] = 0.0;
        for (t = 0; t < f->low_length; t++) {
            const double c = f->low[t];
            const double *row =
                plane + extend_index(2 * (int64_t)k + f->low_start + (int64_t)t, n, boundary) * width;
            for (w = 0; w < width; w++) acc_lo[w] += c * row[w];
        }
        for (t = 0; t < f->high_length; t++) {
            const double c = f->high[t];
            const double *row =
                plane + extend_index(2 * (int64_t)k + f->high_start + (int64_t)t, n, boundary) * width;
            for (w = 0; w < width; w++) acc_hi[w] += c * row[w];
        }
        for (w = 0; w < width; w++) {
            out_lo[w] = (float)acc_lo[w];
            out_hi[w] = (float)acc_hi[w];
        }
    }
}

/* Inverse of analyse_rows for the periodic boundary (n even). */
static void synthesise_rows(const wcast__filter *f, float *base, size_t stride, size_t n,
                            size_t width, double *plane, double *out)
{
    size_t i, k, w, h = n / 2;
    uint32_t t;
    for (i = 0; i < n; i++)
        for (w = 0; w < width; w++) {
            plane[i * width + w] = (double)base[i * stride + w];
            out[i * width + w] = 0.0;
        }
    for (k = 0; k < h; k++) {
        const double *a = plane + k * width, *d = plane + (h + k) * width;
        for (t = 0; t < f->low_length; t++) {
            const double c = f->low[t];
            double *row = out + extend_index(2 * (int64_t)k + f->low_start + (int64_t)t, n,
                                             WCAST__BOUNDARY_PERIODIC) * width;
            for (w = 0; w < width; w++) row[w] += c * a[w];
        }
        for (t = 0; t < f->high_length; t++) {
            const double c = f->high[t];
            double *row = out + extend_index(2 * (int64_t)k + f->high_start + (int64_t)t, n,
                                             WCAST__BOUNDARY_PERIODIC) * width;
            for (w = 0; w < width; w++) row[w] += c * d[w];
        }
    }
    for (i = 0; i < n; i++)
        for (w = 0; w < width; w++) base[i * stride + w] = (float)out[i * width + w];
}

void wcast__dwt3d_pass(const wcast__filter *f, uint32_t boundary, float *data, const size_t ext[3],
                       const uint32_t cur[3], int axis, double *scratch)
{
    size_t x_out = 2 * (((size_t)cur[0] + 1) / 2), y_out = 2 * (((size_t)cur[1] + 1) / 2);
    size_t y, z, plane_size = ext[0] * (ext[1] > ext[2] ? ext[1] : ext[2]);
    double *plane = scratch, *acc_lo = scratch + plane_size, *acc_hi = acc_lo + ext[0];
    if (axis == 0) {
        for (z = 0; z < cur[2]; z++)
            for (y = 0; y < cur[1]; y++)
                analyse_line(f, boundary, data + ext[0] * (y + ext[1] * z), cur[0], scratch);
    } else if (axis == 1) {
        for (z = 0; z < cur[2]; z++)
            analyse_rows(f, boundary, data + ext[0] * ext[1] * z, ext[0], cur[1], x_out, plane,
                         acc_lo, acc_hi);
    } else {
        for (y = 0; y < y_out; y++)
            analyse_rows(f, boundary, data + ext[0] * y, ext[0] * ext[1], cur[2], x_out, plane,
                         acc_lo, acc_hi);
    }
}

void wcast__dwt3d_level(const wcast__filter *f, uint32_t boundary, float *data,
                        const size_t ext[3], const uint32_t cur[3], double *scratch)
{
    int axis;
    for (axis = 0; axis < 3; axis++) wcast__dwt3d_pass(f, boundary, data, ext, cur, axis, scratch);
}

void wcast__idwt3d_level_periodic(const wcast__filter *f, float *data, const size_t ext[3],
                                  const uint32_t cur[3], double *scratch)
{
    size_t y, z, plane_size = ext[0] * (ext[1] > ext[2] ? ext[1] : ext[2]);
    double *plane = scratch, *out = scratch + plane_size;
    /* Undo z, then y, then x: the reverse order of the analysis. */
    for (y = 0; y < cur[1]; y++)
        synthesise_rows(f, data + ext[0] * y, ext[0] * ext[1], cur[2], cur[0], plane, out);
    for (z = 0; z < cur[2]; z++)
        synthesise_rows(f, data + ext[0] * ext[1] * z, ext[0], cur[1], cur[0], plane, out);
    for (z = 0; z < cur[2]; z++)
        for (y = 0; y < cur[1]; y++) /* an x line: rows of width 1, stride 1 */
            synthesise_rows(f, data + ext[0] * (y + ext[1] * z), 1, cur[0], 1, plane, out);
}

/* Size of the current approximation along one axis at level j (1-based). */
static uint32_t level_length(uint32_t n, uint32_t j)
{
    uint32_t i;
    for (i = 1; i < j; i++) n = (n + 1) / 2;
    return n;
}

void wcast__dwt3d(const wcast__filter *f, uint32_t boundary, float *data, const size_t ext[3],
                  const uint32_t dims[3], uint32_t levels, double *scratch)
{
    uint32_t j, cur[3];
    int a;
    for (j = 1; j <= levels; j++) {
        for (a = 0; a < 3; a++) cur[a] = level_length(dims[a], j);
        wcast__dwt3d_level(f, boundary, data, ext, cur, scratch);
    }
}

void wcast__idwt3d_periodic(const wcast__filter *f, float *data, const size_t ext[3],
                            const uint32_t dims[3], uint32_t levels, double *scratch)
{
    uint32_t j, cur[3];
    int a;
    for (j = levels; j >= 1; j--) {
        for (a = 0; a < 3; a++) cur[a] = level_length(dims[a], j);
        wcast__idwt3d_level_periodic(f, data, ext, cur, scratch);
    }
}

wcast_status wcast__basis_peaks(const wcast__filter *f, uint32_t levels,
                                double peak_phi[WCAST_LEVEL_COUNT],
                                double peak_psi[WCAST_LEVEL_COUNT], const wcast__alloc *alloc,
                                wcast_error *err)
{
    /* The level-j basis functions on the infinite line, by the synthesis
     * cascade: phi_j[m] = sum_t h[t] phi_{j-1}[m - 2^(j-1) t] and likewise
     * psi_j with g (offsets dropped: they do not change a peak). Support
     * (L-1)(2^j - 1) + 1. */
    size_t len_max, len_prev, len, m, step;
    double *prev, *next;
    uint32_t j, t;
    if (levels > WCAST_MAX_LEVEL)
        return wcast__fail(err, WCAST_ERR_INVALID, "%u levels exceed 15", (unsigned)levels);
    len_max = (size_t)(f->low_length - 1) * ((1u << levels) - 1u) + 1;
    prev = (double *)wcast__calloc(alloc, len_max, sizeof *prev);
    next = (double *)wcast__calloc(alloc, len_max, sizeof *next);
    if (!prev || !next) {
        wcast__free(alloc, prev);
        wcast__free(alloc, next);
        return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the basis cascade");
    }
    for (j = 0; j < WCAST_LEVEL_COUNT; j++) peak_phi[j] = peak_psi[j] = (j == 0) ? 1.0 : 0.0;
    prev[0] = 1.0;
    len_prev = 1;
    for (j = 1; j <= levels; j++) {
        double phi_peak = 0.0, psi_peak = 0.0;
        step = (size_t)1 << (j - 1);
        len = (size_t)(f->low_length - 1) * step + len_prev;
        /* psi_j first (into next), then phi_j (into next, after taking psi's peak). */
        memset(next, 0, len * sizeof *next);
        for (t = 0; t < f->high_length; t++)
            for (m = 0; m < len_prev; m++) next[m + t * step] += f->high[t] * prev[m];
        for (m = 0; m < len; m++) {
            double v = next[m] < 0 ? -next[m] : next[m];
            if (v > psi_peak) psi_peak = v;
        }
        memset(next, 0, len * sizeof *next);
        for (t = 0; t < f->low_length; t++)
            for (m = 0; m < len_prev; m++) next[m + t * step] += f->low[t] * prev[m];
        for (m = 0; m < len; m++) {
            double v = next[m] < 0 ? -next[m] : next[m];
            if (v > phi_peak) phi_peak = v;
        }
        peak_phi[j] = phi_peak;
        peak_psi[j] = psi_peak;
        {
            double *swap = prev;
            prev = next;
            next = swap;
        }
        len_prev = len;
    }
    wcast__free(alloc, prev);
    wcast__free(alloc, next);
    return WCAST_OK;
}

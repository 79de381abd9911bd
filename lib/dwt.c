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
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

/* The low and high filters over the union of their tap positions (zero
 * where a filter has no tap), so one walk over the inputs feeds both sums.
 * Each sum still adds its own taps in their order, the extra terms being
 * exact zeros, so the results are those of the two separate sums. */
typedef struct union_taps {
    int32_t first;             /* position of union tap 0 relative to 2k */
    uint32_t count;
    double lo[WCAST__MAX_TAPS + 2], hi[WCAST__MAX_TAPS + 2];
} union_taps;

static void union_taps_get(const wcast__filter *f, union_taps *u)
{
    int32_t lo_end = f->low_start + (int32_t)f->low_length;
    int32_t hi_end = f->high_start + (int32_t)f->high_length;
    int32_t first = f->low_start < f->high_start ? f->low_start : f->high_start;
    int32_t end = lo_end > hi_end ? lo_end : hi_end, p;
    u->first = first;
    u->count = (uint32_t)(end - first);
    for (p = first; p < end; p++) {
        uint32_t t = (uint32_t)(p - first);
        u->lo[t] = (p >= f->low_start && p < lo_end) ? f->low[p - f->low_start] : 0.0;
        u->hi[t] = (p >= f->high_start && p < hi_end) ? f->high[p - f->high_start] : 0.0;
    }
}

/* Outputs computed together: their accumulators stay in registers and the
 * lane loops have a constant trip count, which -O2 vectorises. */
#define DWT_LANES 8

#if defined(__SSE2__)
/* The same sums in SSE2, eight outputs of each filter held in eight
 * registers across the whole tap loop (the lane arrays above live in memory
 * when the tap count is not a constant, and each tap then loads and stores
 * every accumulator). Each lane still adds its taps in order, as mul then
 * add (C99 mode: no contraction), so the results are bit for bit those of
 * the portable lane loops, which CPUs without SSE2 run instead. */
typedef struct dwt_acc8 {
    __m128d lo[4], hi[4];
} dwt_acc8;

static inline void acc8_zero(dwt_acc8 *a)
{
    int i;
    for (i = 0; i < 4; i++) a->lo[i] = a->hi[i] = _mm_setzero_pd();
}

static inline void acc8_tap(dwt_acc8 *a, double cl, double ch, __m128d v0, __m128d v1, __m128d v2,
                            __m128d v3)
{
    const __m128d l = _mm_set1_pd(cl), h = _mm_set1_pd(ch);
    a->lo[0] = _mm_add_pd(a->lo[0], _mm_mul_pd(l, v0));
    a->lo[1] = _mm_add_pd(a->lo[1], _mm_mul_pd(l, v1));
    a->lo[2] = _mm_add_pd(a->lo[2], _mm_mul_pd(l, v2));
    a->lo[3] = _mm_add_pd(a->lo[3], _mm_mul_pd(l, v3));
    a->hi[0] = _mm_add_pd(a->hi[0], _mm_mul_pd(h, v0));
    a->hi[1] = _mm_add_pd(a->hi[1], _mm_mul_pd(h, v1));
    a->hi[2] = _mm_add_pd(a->hi[2], _mm_mul_pd(h, v2));
    a->hi[3] = _mm_add_pd(a->hi[3], _mm_mul_pd(h, v3));
}

static inline void store4_ps(float *dst, __m128d a, __m128d b)
{
    _mm_storeu_ps(dst, _mm_movelh_ps(_mm_cvtpd_ps(a), _mm_cvtpd_ps(b)));
}

static inline void acc8_store(const dwt_acc8 *a, float *lo, float *hi)
{
    store4_ps(lo, a->lo[0], a->lo[1]);
    store4_ps(lo + 4, a->lo[2], a->lo[3]);
    store4_ps(hi, a->hi[0], a->hi[1]);
    store4_ps(hi + 4, a->hi[2], a->hi[3]);
}
#endif

/* x pass over `lines` contiguous lines of n floats, `pitch` apart. The
 * extended line is split once into its even and odd samples (as double),
 * through a mirror table made once per pass, so every union tap reads a
 * contiguous run of k. */
static void analyse_lines(const union_taps *u, uint32_t boundary, float *data, size_t pitch,
                          size_t lines, size_t n, double *scratch)
{
    size_t h = (n + 1) / 2, m, k, line;
    size_t span = h + (u->count + 1) / 2; /* entries of each half the outputs read */
    double *even = scratch, *odd = even + span;
    uint32_t *even_at = (uint32_t *)(odd + span), *odd_at = even_at + span, t;
    for (m = 0; m < span; m++) {
        even_at[m] = (uint32_t)extend_index(2 * (int64_t)m + u->first, n, boundary);
        odd_at[m] = (uint32_t)extend_index(2 * (int64_t)m + u->first + 1, n, boundary);
    }
    for (line = 0; line < lines; line++) {
        float *x = data + line * pitch;
        for (m = 0; m < span; m++) {
            even[m] = (double)x[even_at[m]];
            odd[m] = (double)x[odd_at[m]];
        }
        k = 0;
#if defined(__SSE2__)
        for (; k + DWT_LANES <= h; k += DWT_LANES) {
            dwt_acc8 acc;
            acc8_zero(&acc);
            for (t = 0; t < u->count; t++) {
                const double *src = ((t & 1u) ? odd : even) + (t >> 1) + k;
                acc8_tap(&acc, u->lo[t], u->hi[t], _mm_loadu_pd(src), _mm_loadu_pd(src + 2),
                         _mm_loadu_pd(src + 4), _mm_loadu_pd(src + 6));
            }
            acc8_store(&acc, x + k, x + h + k);
        }
#else
        for (; k + DWT_LANES <= h; k += DWT_LANES) {
            double lo[DWT_LANES] = {0}, hi[DWT_LANES] = {0};
            size_t i;
            for (t = 0; t < u->count; t++) {
                const double *src = ((t & 1u) ? odd : even) + (t >> 1) + k;
                const double cl = u->lo[t], ch = u->hi[t];
                for (i = 0; i < DWT_LANES; i++) {
                    lo[i] += cl * src[i];
                    hi[i] += ch * src[i];
                }
            }
            for (i = 0; i < DWT_LANES; i++) {
                x[k + i] = (float)lo[i];
                x[h + k + i] = (float)hi[i];
            }
        }
#endif
        for (; k < h; k++) {
            double lo = 0.0, hi = 0.0;
            for (t = 0; t < u->count; t++) {
                double v = ((t & 1u) ? odd : even)[(t >> 1) + k];
                lo += u->lo[t] * v;
                hi += u->hi[t] * v;
            }
            x[k] = (float)lo;
            x[h + k] = (float)hi;
        }
    }
}

/* y or z pass: n rows of `width` contiguous floats, `stride` apart, are
 * filtered along the row index, all columns at once. The rows are first
 * copied (as float, exactly) into `plane`, since the outputs overwrite
 * rows later outputs still read; a mirror table made once per call maps
 * extended row positions to rows. */
static void analyse_rows(const union_taps *u, uint32_t boundary, float *base, size_t stride,
                         size_t n, size_t width, float *plane, size_t *row_at)
{
    size_t i, k, w, h = (n + 1) / 2, positions = 2 * h + u->count;
    const float *rows[WCAST__MAX_TAPS + 2];
    uint32_t t;
    for (i = 0; i < n; i++) memcpy(plane + i * width, base + i * stride, width * sizeof(float));
    for (i = 0; i < positions; i++)
        row_at[i] = extend_index((int64_t)i + u->first, n, boundary) * width;
    for (k = 0; k < h; k++) {
        float *out_lo = base + k * stride, *out_hi = base + (h + k) * stride;
        for (t = 0; t < u->count; t++) rows[t] = plane + row_at[2 * k + t];
        w = 0;
#if defined(__SSE2__)
        for (; w + DWT_LANES <= width; w += DWT_LANES) {
            dwt_acc8 acc;
            acc8_zero(&acc);
            for (t = 0; t < u->count; t++) {
                const float *r = rows[t] + w;
                const __m128 a = _mm_loadu_ps(r), b = _mm_loadu_ps(r + 4);
                acc8_tap(&acc, u->lo[t], u->hi[t], _mm_cvtps_pd(a), _mm_cvtps_pd(_mm_movehl_ps(a, a)),
                         _mm_cvtps_pd(b), _mm_cvtps_pd(_mm_movehl_ps(b, b)));
            }
            acc8_store(&acc, out_lo + w, out_hi + w);
        }
#else
        for (; w + DWT_LANES <= width; w += DWT_LANES) {
            double lo[DWT_LANES] = {0}, hi[DWT_LANES] = {0};
            for (t = 0; t < u->count; t++) {
                const float *r = rows[t] + w;
                const double cl = u->lo[t], ch = u->hi[t];
                for (i = 0; i < DWT_LANES; i++) {
                    double v = (double)r[i];
                    lo[i] += cl * v;
                    hi[i] += ch * v;
                }
            }
            for (i = 0; i < DWT_LANES; i++) {
                out_lo[w + i] = (float)lo[i];
                out_hi[w + i] = (float)hi[i];
            }
        }
#endif
        for (; w < width; w++) {
            double lo = 0.0, hi = 0.0;
            for (t = 0; t < u->count; t++) {
                double v = (double)rows[t][w];
                lo += u->lo[t] * v;
                hi += u->hi[t] * v;
            }
            out_lo[w] = (float)lo;
            out_hi[w] = (float)hi;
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
    /* plane: up to plane_size floats (half the doubles reserved for it);
     * row table: after the plane, up to tall + 2 DWT_PAD entries */
    float *plane = (float *)scratch;
    size_t *row_at = (size_t *)(scratch + plane_size);
    union_taps u;
    union_taps_get(f, &u);
    if (axis == 0) {
        for (z = 0; z < cur[2]; z++)
            analyse_lines(&u, boundary, data + ext[0] * ext[1] * z, ext[0], cur[1], cur[0], scratch);
    } else if (axis == 1) {
        for (z = 0; z < cur[2]; z++)
            analyse_rows(&u, boundary, data + ext[0] * ext[1] * z, ext[0], cur[1], x_out, plane,
                         row_at);
    } else {
        for (y = 0; y < y_out; y++)
            analyse_rows(&u, boundary, data + ext[0] * y, ext[0] * ext[1], cur[2], x_out, plane,
                         row_at);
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

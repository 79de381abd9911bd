/*
 * analysis.c -- the wavelet analysis: runs the symmetric 3D DWT once and
 * keeps, per level and coefficient cell, only the largest normalised detail
 * over the 7 orientations (what the index thresholds against E), the
 * largest of each row of cells (so the index skips smooth rows), plus the
 * per-axis voxel intervals each cell depends on (for the full rule).
 *
 * Normalisation: a detail d of orientation o at level j changes voxels by
 * at most |d| * max|psi_{j,o}|, the peak of its discrete 3D basis function,
 * which is the product over axes of the 1D peaks (scaling function on
 * low-pass axes, wavelet on high-pass axes). So cell_max reads in data
 * units. The peaks are those of the infinite-line basis functions; near a
 * mirrored face the true basis function folds onto itself, which the index
 * does not model (the guard and the cover intervals are what protect the
 * faces).
 *
 * Zero tolerance: constant data leaves details at double-rounding level,
 * about 1e-15 of the data magnitude after normalisation (test_dwt measures
 * it); 1e-9 * max|value| is far above that and far below any E a user
 * would ask for (uint8 data: 2.6e-7).
 */
#include "internal.h"

#include <math.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#define ZERO_TOLERANCE_RELATIVE 1e-9

void wcast_analysis_options_init(wcast_analysis_options *opts)
{
    if (!opts) return;
    memset(opts, 0, sizeof *opts);
    opts->struct_size = (uint32_t)sizeof *opts;
    opts->wavelet = WCAST_WAVELET_D4;
    opts->max_levels = 0;
}

void wcast_analysis_info_init(wcast_analysis_info *info)
{
    if (!info) return;
    memset(info, 0, sizeof *info);
    info->struct_size = (uint32_t)sizeof *info;
}

void wcast_analysis_destroy(wcast_analysis *analysis)
{
    wcast__alloc alloc;
    uint32_t j;
    int a;
    if (!analysis) return;
    alloc = analysis->alloc;
    for (j = 0; j < WCAST_LEVEL_COUNT; j++) {
        wcast__free(&alloc, analysis->cell_max[j]);
        wcast__free(&alloc, analysis->row_max[j]);
        for (a = 0; a < 3; a++) {
            wcast__free(&alloc, analysis->cover_lo[j][a]);
            wcast__free(&alloc, analysis->cover_hi[j][a]);
        }
    }
    wcast__free(&alloc, analysis);
}

/* Per axis: cover intervals of every level. low_lo/low_hi hold, for the
 * current level, the voxels each approximation coefficient depends on
 * through the low-pass cascade alone (what the next level builds on); a
 * cell's cover adds its high-pass support. Mirrored positions are folded
 * back with the same reflection the transform uses, so the intervals are
 * exactly the supports of the mirrored cascade (the union over taps of
 * contiguous, overlapping intervals is contiguous). */
static void compute_covers(wcast_analysis *an, const wcast__filter *f, int axis,
                                   uint32_t *low_lo, uint32_t *low_hi, uint32_t *next_lo,
                                   uint32_t *next_hi)
{
    uint32_t n_prev = an->dims[axis], j, k, m;
    int32_t low_first = f->low_start, low_last = f->low_start + (int32_t)f->low_length - 1;
    int32_t high_first = f->high_start, high_last = f->high_start + (int32_t)f->high_length - 1;
    for (m = 0; m < n_prev; m++) low_lo[m] = low_hi[m] = m;
    for (j = 1; j <= an->levels; j++) {
        uint32_t cells = an->cell_dims[j][axis];
        uint32_t *cover_lo = an->cover_lo[j][axis], *cover_hi = an->cover_hi[j][axis];
        for (k = 0; k < cells; k++) {
            uint32_t lo = UINT32_MAX, hi = 0, clo = UINT32_MAX, chi = 0;
            int32_t first = low_first < high_first ? low_first : high_first;
            int32_t last = low_last > high_last ? low_last : high_last;
            int32_t t;
            for (t = first; t <= last; t++) {
                size_t p = (size_t)wcast__mirror(2 * (int64_t)k + t, n_prev);
                int in_low = t >= low_first && t <= low_last;
                int in_high = t >= high_first && t <= high_last;
                if (in_low) {
                    if (low_lo[p] < lo) lo = low_lo[p];
                    if (low_hi[p] > hi) hi = low_hi[p];
                }
                if (in_low || in_high) {
                    if (low_lo[p] < clo) clo = low_lo[p];
                    if (low_hi[p] > chi) chi = low_hi[p];
                }
            }
            next_lo[k] = lo;
            next_hi[k] = hi;
            cover_lo[k] = clo;
            cover_hi[k] = chi;
        }
        memcpy(low_lo, next_lo, cells * sizeof *low_lo);
        memcpy(low_hi, next_hi, cells * sizeof *low_hi);
        n_prev = cells;
    }
}

/* Cells handled together: a constant trip count, which -O2 vectorises. */
#define CELL_LANES 8

/* cell_max[j] from the 7 detail blocks of level j in the working array,
 * which holds the data times `scale` (see wcast_analysis_create). In
 * double, so a huge volume's normalised detail can only round to +inf
 * (rough). A NaN (impossible from finite samples, kept defensive) counts as
 * +inf, rough too, which keeps every step a plain maximum. */
static void collect_cell_max(wcast_analysis *an, uint32_t j, const float *data, const size_t ext[3],
                             const double phi[WCAST_LEVEL_COUNT], const double psi[WCAST_LEVEL_COUNT],
                             double scale)
{
    const uint32_t *h = an->cell_dims[j];
    size_t offset[8];
    double peak[8];
    uint32_t o, x, y, z, i;
    float *out = an->cell_max[j];
    double level_max = 0.0;
    for (o = 1; o < 8; o++) {
        uint32_t ox = o & 1u, oy = (o >> 1) & 1u, oz = (o >> 2) & 1u;
        offset[o] = ox * h[0] + ext[0] * (oy * h[1] + ext[1] * (size_t)(oz * h[2]));
        peak[o] = (ox ? psi[j] : phi[j]) * (oy ? psi[j] : phi[j]) * (oz ? psi[j] : phi[j]) / scale;
    }
    for (z = 0; z < h[2]; z++)
        for (y = 0; y < h[1]; y++) {
            const float *row = data + ext[0] * (y + ext[1] * (size_t)z);
            float *dst = out + (size_t)h[0] * (y + (size_t)h[1] * z);
            double row_max[CELL_LANES] = {0}, row_best = 0.0;
            for (x = 0; x + CELL_LANES <= h[0]; x += CELL_LANES) {
                double best[CELL_LANES] = {0};
                for (o = 1; o < 8; o++) {
                    const float *src = row + offset[o] + x;
                    const double p = peak[o];
                    for (i = 0; i < CELL_LANES; i++) {
                        double v = fabs((double)src[i]) * p;
                        v = v == v ? v : HUGE_VAL;
                        best[i] = v > best[i] ? v : best[i];
                    }
                }
                for (i = 0; i < CELL_LANES; i++) {
                    dst[x + i] = (float)best[i];
                    row_max[i] = best[i] > row_max[i] ? best[i] : row_max[i];
                }
            }
            for (; x < h[0]; x++) {
                double best = 0.0;
                for (o = 1; o < 8; o++) {
                    double v = fabs((double)row[offset[o] + x]) * peak[o];
                    v = v == v ? v : HUGE_VAL;
                    best = v > best ? v : best;
                }
                dst[x] = (float)best;
                row_best = best > row_best ? best : row_best;
            }
            for (i = 0; i < CELL_LANES; i++) row_best = row_max[i] > row_best ? row_max[i] : row_best;
            /* rounding to float is monotone: the largest float of the row */
            an->row_max[j][y + (size_t)h[1] * z] = (float)row_best;
            level_max = row_best > level_max ? row_best : level_max;
        }
    an->max_detail[j] = level_max;
}

/* dst[x] = src[x] * scale; SSE2 eight at a time (GCC 12 does not
 * vectorise the byte to float conversion itself). */
static void bytes_to_floats(const uint8_t *src, size_t n, float scale, float *dst)
{
    size_t x = 0;
#if defined(__SSE2__)
    const __m128i zero = _mm_setzero_si128();
    const __m128 s = _mm_set1_ps(scale);
    for (; x + 8 <= n; x += 8) {
        __m128i words = _mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)(const void *)(src + x)), zero);
        __m128 lo = _mm_cvtepi32_ps(_mm_unpacklo_epi16(words, zero));
        __m128 hi = _mm_cvtepi32_ps(_mm_unpackhi_epi16(words, zero));
        _mm_storeu_ps(dst + x, _mm_mul_ps(lo, s));
        _mm_storeu_ps(dst + x + 4, _mm_mul_ps(hi, s));
    }
#endif
    for (; x < n; x++) dst[x] = (float)src[x] * scale;
}

wcast_status wcast_analysis_create(const wcast_volume *volume, const wcast_analysis_options *opts,
                                   wcast_analysis **out, wcast_error *err)
{
    wcast__alloc alloc;
    wcast__filter filter;
    wcast_analysis *an = NULL;
    wcast_status st;
    size_t ext[3], work_count, scratch_count, cells, work_total = 0, work_done = 0;
    float *work = NULL;
    double *scratch = NULL, phi[WCAST_LEVEL_COUNT], psi[WCAST_LEVEL_COUNT], scale;
    uint32_t *axis_tmp = NULL, cap, j, y, z;
    int a;

    if (out) *out = NULL;
    if (!volume || !opts || !out)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_analysis_create: %s is NULL",
                           !volume ? "volume" : !opts ? "opts" : "out");
    if (!wcast__struct_size_ok(opts->struct_size, (uint32_t)sizeof *opts))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_analysis_options.struct_size is %u, expected %u",
                           (unsigned)opts->struct_size, (unsigned)sizeof *opts);
    if (opts->wavelet == WCAST_WAVELET_NONE)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "wavelet NONE has no analysis (it is only for uniform rendering)");
    if (!wcast__filter_get(opts->wavelet, &filter))
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "unknown wavelet %u (HAAR = 1, D4 = 2, BL33 = 3)", (unsigned)opts->wavelet);
    if (opts->max_levels > WCAST_MAX_LEVEL)
        return wcast__fail(err, WCAST_ERR_INVALID, "max_levels %u exceeds %u",
                           (unsigned)opts->max_levels, (unsigned)WCAST_MAX_LEVEL);
    if ((st = wcast__alloc_from(&alloc, opts->allocator, err)) != WCAST_OK) return st;

    an = (wcast_analysis *)wcast__calloc(&alloc, 1, sizeof *an);
    if (!an) return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the analysis");
    an->alloc = alloc;
    an->wavelet = opts->wavelet;
    memcpy(an->dims, volume->dims, sizeof an->dims);
    memcpy(an->spacing, volume->spacing, sizeof an->spacing);
    an->volume_fingerprint = volume->fingerprint;
    an->zero_tolerance = ZERO_TOLERANCE_RELATIVE *
                         fmax(fabs(volume->min_value), fabs(volume->max_value));
    {
        double max_abs = fmax(fabs(volume->min_value), fabs(volume->max_value));
        int exponent = 0;
        if (max_abs > 0.0) frexp(max_abs, &exponent);
        scale = ldexp(1.0, -exponent);
    }
    cap = wcast__dwt_level_cap(volume->dims);
    an->levels = (opts->max_levels != 0 && opts->max_levels < cap) ? opts->max_levels : cap;

    /* Everything the analysis keeps, then the working set; sizes checked. */
    for (j = 1; j <= an->levels; j++) {
        for (a = 0; a < 3; a++) {
            an->cell_dims[j][a] = (an->dims[a] + (1u << j) - 1) >> j;
            an->cover_lo[j][a] = (uint32_t *)wcast__calloc(&alloc, an->cell_dims[j][a], sizeof(uint32_t));
            an->cover_hi[j][a] = (uint32_t *)wcast__calloc(&alloc, an->cell_dims[j][a], sizeof(uint32_t));
            if (!an->cover_lo[j][a] || !an->cover_hi[j][a]) goto no_memory;
        }
        if (!wcast__mul3_size(an->cell_dims[j][0], an->cell_dims[j][1], an->cell_dims[j][2], &cells))
            goto overflow;
        an->cell_max[j] = (float *)wcast__calloc(&alloc, cells, sizeof(float));
        an->row_max[j] = (float *)wcast__calloc(&alloc, (size_t)an->cell_dims[j][1] * an->cell_dims[j][2],
                                                sizeof(float));
        if (!an->cell_max[j] || !an->row_max[j]) goto no_memory;
        work_total += cells;
    }
    wcast__dwt3d_extents(an->dims, ext);
    if (!wcast__mul3_size(ext[0], ext[1], ext[2], &work_count) ||
        work_count > SIZE_MAX / sizeof(float))
        goto overflow;
    scratch_count = wcast__dwt3d_scratch_doubles(ext);
    if (scratch_count > SIZE_MAX / sizeof(double)) goto overflow;
    if (an->levels > 0) {
        work = (float *)wcast__malloc(&alloc, work_count * sizeof(float));
        scratch = (double *)wcast__malloc(&alloc, scratch_count * sizeof(double));
        /* four per-axis temporaries for the cover intervals */
        axis_tmp = (uint32_t *)wcast__calloc(&alloc, 4 * ((size_t)ext[0] + ext[1] + ext[2]), sizeof(uint32_t));
        if (!work || !scratch || !axis_tmp) goto no_memory;
    }
    st = wcast__basis_peaks(&filter, an->levels, phi, psi, &alloc, err);
    if (st != WCAST_OK) goto fail;

    if (an->levels > 0) {
        /* Float working copy, rows at the padded strides, scaled by a power
         * of two that brings max|value| into [0.5, 1): approximations grow
         * by 2^1.5 per level, which would overflow float for data near
         * FLT_MAX, and the scaling is exact, so ordinary data gives the
         * same bits as unscaled. */
        /* uint8: max|value| <= 255 makes scale 2^-8 .. 1, so the float
         * product is exact, the same value as the double one below */
        const float byte_scale = (float)scale;
        for (z = 0; z < an->dims[2]; z++)
            for (y = 0; y < an->dims[1]; y++) {
                float *row = work + ext[0] * (y + ext[1] * (size_t)z);
                size_t first = (size_t)an->dims[0] * (y + (size_t)an->dims[1] * z);
                uint32_t x;
                if (volume->sample_type == WCAST_SAMPLE_UINT8) {
                    const uint8_t *src = (const uint8_t *)volume->samples + first;
                    bytes_to_floats(src, an->dims[0], byte_scale, row);
                    continue;
                }
                wcast__volume_to_float(volume, first, an->dims[0], row);
                for (x = 0; x < an->dims[0]; x++) row[x] = (float)((double)row[x] * scale);
            }
        /* Progress before each 1D pass, in units of level-j cells (a level's
         * cost is proportional to them; level 1 is about 7/8 of the work). */
        for (j = 1; j <= an->levels; j++) {
            uint32_t cur[3];
            size_t level_cells = (size_t)an->cell_dims[j][0] * an->cell_dims[j][1] * an->cell_dims[j][2];
            int axis;
            for (a = 0; a < 3; a++) cur[a] = j == 1 ? an->dims[a] : an->cell_dims[j - 1][a];
            for (axis = 0; axis < 3; axis++) {
                double done = (double)work_done + (double)level_cells * axis / 3.0;
                if (wcast__progress(opts->progress, opts->progress_user,
                                    (float)(done / (double)work_total)))
                    goto cancelled;
                wcast__dwt3d_pass(&filter, WCAST__BOUNDARY_SYMMETRIC, work, ext, cur, axis, scratch);
            }
            collect_cell_max(an, j, work, ext, phi, psi, scale);
            work_done += level_cells;
        }
        for (a = 0; a < 3; a++) {
            size_t n = ext[0] + ext[1] + ext[2];
            compute_covers(an, &filter, a, axis_tmp, axis_tmp + n, axis_tmp + 2 * n,
                           axis_tmp + 3 * n);
        }
    }
    wcast__free(&alloc, work);
    wcast__free(&alloc, scratch);
    wcast__free(&alloc, axis_tmp);
    if (wcast__progress(opts->progress, opts->progress_user, 1.0f)) {
        wcast_analysis_destroy(an);
        return wcast__fail(err, WCAST_ERR_CANCELLED, "analysis cancelled by the progress callback");
    }
    *out = an;
    return wcast__ok(err);

overflow:
    st = wcast__fail(err, WCAST_ERR_OVERFLOW, "analysis of %ux%ux%u: size overflows size_t",
                     (unsigned)an->dims[0], (unsigned)an->dims[1], (unsigned)an->dims[2]);
    goto fail;
no_memory:
    st = wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the analysis of %ux%ux%u",
                     (unsigned)an->dims[0], (unsigned)an->dims[1], (unsigned)an->dims[2]);
    goto fail;
cancelled:
    st = wcast__fail(err, WCAST_ERR_CANCELLED, "analysis cancelled by the progress callback");
fail:
    wcast__free(&alloc, work);
    wcast__free(&alloc, scratch);
    wcast__free(&alloc, axis_tmp);
    wcast_analysis_destroy(an);
    return st;
}

wcast_status wcast_analysis_get_info(const wcast_analysis *analysis, wcast_analysis_info *info,
                                     wcast_error *err)
{
    if (!analysis || !info)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_analysis_get_info: %s is NULL",
                           analysis ? "info" : "analysis");
    if (!wcast__struct_size_ok(info->struct_size, (uint32_t)sizeof *info))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_analysis_info.struct_size is %u, expected %u",
                           (unsigned)info->struct_size, (unsigned)sizeof *info);
    info->wavelet = analysis->wavelet;
    info->levels = analysis->levels;
    memcpy(info->dims, analysis->dims, sizeof info->dims);
    info->volume_fingerprint = analysis->volume_fingerprint;
    info->zero_tolerance = analysis->zero_tolerance;
    memcpy(info->max_detail, analysis->max_detail, sizeof info->max_detail);
    info->max_detail[0] = 0.0;
    return wcast__ok(err);
}

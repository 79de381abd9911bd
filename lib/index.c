/*
 * index.c -- the index volume: one 4-bit level per voxel, nibble-packed.
 * Built from an analysis and an error bound E (rules full / footprint,
 * optional guard), saved to and loaded from a small versioned file.
 */
#define _XOPEN_SOURCE 700 /* POSIX 2008 and realpath */
#include "internal.h"

#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

void wcast_index_options_init(wcast_index_options *opts)
{
    if (!opts) return;
    memset(opts, 0, sizeof *opts);
    opts->struct_size = (uint32_t)sizeof *opts;
    opts->error_bound = 0.0f;
    opts->rule = WCAST_RULE_FULL;
    opts->guard = 1;
    opts->guard_step_voxels = 0.5f;
    opts->max_level = WCAST_MAX_LEVEL;
}

void wcast_index_info_init(wcast_index_info *info)
{
    if (!info) return;
    memset(info, 0, sizeof *info);
    info->struct_size = (uint32_t)sizeof *info;
}

/* Allocates an index of the given dims, with all levels 0 if `zeroed`
 * (else the caller writes every packed byte). */
static wcast_status index_alloc(const uint32_t dims[3], const wcast__alloc *alloc, int zeroed,
                                wcast_index **out, wcast_error *err)
{
    wcast_index *ix = NULL;
    size_t voxels;
    if (!wcast__mul3_size(dims[0], dims[1], dims[2], &voxels))
        return wcast__fail(err, WCAST_ERR_OVERFLOW, "index dims %ux%ux%u overflow size_t",
                           (unsigned)dims[0], (unsigned)dims[1], (unsigned)dims[2]);
    ix = (wcast_index *)wcast__calloc(alloc, 1, sizeof *ix);
    if (!ix) return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the index");
    ix->alloc = *alloc;
    memcpy(ix->dims, dims, sizeof ix->dims);
    ix->voxels = voxels;
    ix->packed_bytes = voxels / 2 + (voxels & 1);
    ix->packed = zeroed ? (uint8_t *)wcast__calloc(alloc, ix->packed_bytes, 1)
                        : (uint8_t *)wcast__malloc(alloc, ix->packed_bytes);
    if (!ix->packed) {
        size_t bytes = ix->packed_bytes;
        wcast__free(alloc, ix);
        return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for %zu bytes of index",
                           bytes);
    }
    *out = ix;
    return WCAST_OK;
}

/* Packs one byte per voxel into nibbles and fills histogram and max_level. */
static void index_pack(wcast_index *ix, const uint8_t *levels)
{
    size_t i, n = ix->voxels;
    memset(ix->histogram, 0, sizeof ix->histogram);
    for (i = 0; i + 1 < n; i += 2) {
        ix->packed[i >> 1] = (uint8_t)((levels[i] & 15u) | ((levels[i + 1] & 15u) << 4));
        ix->histogram[levels[i] & 15u]++;
        ix->histogram[levels[i + 1] & 15u]++;
    }
    if (n & 1) {
        ix->packed[n >> 1] = (uint8_t)(levels[n - 1] & 15u);
        ix->histogram[levels[n - 1] & 15u]++;
    }
    ix->max_level = 0;
    for (i = 0; i < WCAST_LEVEL_COUNT; i++)
        if (ix->histogram[i]) ix->max_level = (uint32_t)i;
}

wcast_status wcast__index_from_levels(const uint8_t *levels, const uint32_t dims[3],
                                      const wcast__alloc *alloc, wcast_index **out,
                                      wcast_error *err)
{
    wcast_status st;
    size_t i;
    wcast_index *ix = NULL;
    if (!levels || !dims || !alloc || !out)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast__index_from_levels: NULL argument");
    *out = NULL;
    if ((st = index_alloc(dims, alloc, 1, &ix, err)) != WCAST_OK) return st;
    for (i = 0; i < ix->voxels; i++)
        if (levels[i] > WCAST_MAX_LEVEL) {
            wcast_index_destroy(ix);
            return wcast__fail(err, WCAST_ERR_INVALID, "level %u at voxel %zu exceeds 15",
                               (unsigned)levels[i], i);
        }
    index_pack(ix, levels);
    ix->guard_step_voxels = 0.5f;
    *out = ix;
    return WCAST_OK;
}

void wcast_index_destroy(wcast_index *index)
{
    wcast__alloc alloc;
    if (!index) return;
    alloc = index->alloc;
    wcast__free(&alloc, index->packed);
    wcast__free(&alloc, index);
}

wcast_status wcast_index_get_info(const wcast_index *index, wcast_index_info *info,
                                  wcast_error *err)
{
    if (!index || !info)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_index_get_info: %s is NULL",
                           index ? "info" : "index");
    if (!wcast__struct_size_ok(info->struct_size, (uint32_t)sizeof *info))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_index_info.struct_size is %u, expected %u",
                           (unsigned)info->struct_size, (unsigned)sizeof *info);
    memcpy(info->dims, index->dims, sizeof info->dims);
    info->wavelet = index->wavelet;
    info->rule = index->rule;
    info->guard = index->guard;
    info->max_level = index->max_level;
    info->error_bound = index->error_bound;
    info->guard_step_voxels = index->guard_step_voxels;
    info->volume_fingerprint = index->volume_fingerprint;
    info->packed_bytes = index->packed_bytes;
    memcpy(info->histogram, index->histogram, sizeof info->histogram);
    return wcast__ok(err);
}

wcast_status wcast_index_get_level(const wcast_index *index, uint32_t x, uint32_t y, uint32_t z,
                                   uint32_t *level, wcast_error *err)
{
    if (!index || !level)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_index_get_level: %s is NULL",
                           index ? "level" : "index");
    if (x >= index->dims[0] || y >= index->dims[1] || z >= index->dims[2])
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "voxel (%u, %u, %u) is outside the index dims %ux%ux%u",
                           (unsigned)x, (unsigned)y, (unsigned)z, (unsigned)index->dims[0],
                           (unsigned)index->dims[1], (unsigned)index->dims[2]);
    *level = wcast__index_level_at(
        index, (size_t)x + (size_t)index->dims[0] * ((size_t)y + (size_t)index->dims[1] * z));
    return wcast__ok(err);
}

const uint8_t *wcast_index_packed(const wcast_index *index, uint64_t *bytes)
{
    if (!index) {
        if (bytes) *bytes = 0;
        return NULL;
    }
    if (bytes) *bytes = index->packed_bytes;
    return index->packed;
}


/* ---- Building the index --------------------------------------------------
 *
 * Level j passes at a voxel when the cells the rule selects all have
 * cell_max <= E + zero_tolerance ("smooth"). With S_l the voxels where
 * levels 1..l all pass (S_l = S_{l-1} minus fail_l), the unguarded level is
 * the largest l with the voxel in S_l. The guard keeps level l where the
 * whole (clipped) Chebyshev ball of radius r_l lies in S_l, i.e. in
 * G_l = erode(S_l, r_l); since r_l grows with l and S_l shrinks, the G_l are
 * nested too and the guarded level is the number of G_l holding the voxel.
 *
 * Everything works on bit planes, one bit per voxel, each row of dims[0]
 * voxels in whole 64-bit words (bit x of word x/64), so a level costs a few
 * word operations per 64 voxels:
 *  - fail_l = OR over rough cells k of their cover box (FULL: the per-axis
 *    cover intervals; FOOTPRINT: the cell's own 2^l block), separably: each
 *    rough cell ORs its x interval into the bit row of its (k1, k2); then
 *    rows are ORed over the cells whose y interval holds each voxel row,
 *    then over z. This is the definition itself (no assumption on the
 *    shape of the covers); voxel rows or slices selecting the same cells as
 *    the previous one reuse its ORed rows, and cell rows whose largest
 *    detail (analysis row_max) is smooth are not read.
 *  - erode: along z and y with word-wise running ANDs (van Herk / Gil-
 *    Werman: two passes per block of 2r+1 rows, whatever r); along x over
 *    the runs of ones of each row (a run [s, e] keeps [s+r, e-r], an end at
 *    the volume's face does not move), a row at a time straight into:
 *  - the level of a voxel, kept in binary, up to four planes: G_l toggles
 *    bit b of the level at every l divisible by 2^b (the thermometer code's
 *    parity), and |G_l| by popcount gives the histogram; packing reads the
 *    planes a word (64 voxels) at a time.
 * A row equal to the row before (most are: the y and z erosions leave the
 * plane piecewise constant across rows) reuses its x erosion, count and
 * packed bytes. Plane bits past dims[0] in a row's last word are always 0.
 * Memory: the packed index, 2 planes (0.25 bytes per voxel when dims[0] is
 * a multiple of 64; the four digit planes then live in the packed index
 * itself, see digit_planes; else 4 more planes) and cell-row buffers, all
 * freed on return. */

typedef uint64_t word_t;
#define WORD_BITS 64u
/* Columns of words handled together by the y and z erosions. */
#define ERODE_STRIP 64u

static size_t word_popcount(word_t w)
{
#if defined(__GNUC__) && defined(__POPCNT__)
    return (size_t)__builtin_popcountll(w);
#else
    /* bits per pair, nibble, byte, then the bytes summed by a multiply */
    w -= (w >> 1) & 0x5555555555555555ull;
    w = (w & 0x3333333333333333ull) + ((w >> 2) & 0x3333333333333333ull);
    w = (w + (w >> 4)) & 0x0f0f0f0f0f0f0f0full;
    return (size_t)((w * 0x0101010101010101ull) >> 56);
#endif
}

/* Index of the lowest set bit of a non-zero word. */
static unsigned word_ctz(word_t w)
{
#if defined(__GNUC__)
    return (unsigned)__builtin_ctzll(w);
#else
    unsigned c = 0;
    while (!(w & 1u)) {
        w >>= 1;
        c++;
    }
    return c;
#endif
}

/* Word loops unrolled by four: -O2's block vectoriser turns each group
 * into vector operations (the trip counts here are mostly small and
 * unknown, which keeps its loop vectoriser away). */
#if defined(__GNUC__)
#define INDEX_INLINE static inline __attribute__((always_inline))
#else
#define INDEX_INLINE static inline
#endif

INDEX_INLINE void words_copy(word_t *restrict d, const word_t *restrict a, size_t n)
{
    size_t w = 0;
    for (; w + 4 <= n; w += 4) {
        d[w] = a[w];
        d[w + 1] = a[w + 1];
        d[w + 2] = a[w + 2];
        d[w + 3] = a[w + 3];
    }
    for (; w < n; w++) d[w] = a[w];
}

INDEX_INLINE void words_and(word_t *restrict d, const word_t *a, const word_t *b, size_t n)
{
    size_t w = 0;
    for (; w + 4 <= n; w += 4) {
        word_t x0 = a[w] & b[w], x1 = a[w + 1] & b[w + 1];
        word_t x2 = a[w + 2] & b[w + 2], x3 = a[w + 3] & b[w + 3];
        d[w] = x0;
        d[w + 1] = x1;
        d[w + 2] = x2;
        d[w + 3] = x3;
    }
    for (; w < n; w++) d[w] = a[w] & b[w];
}

INDEX_INLINE int words_equal(const word_t *a, const word_t *b, size_t n)
{
    word_t diff = 0;
    size_t w;
    for (w = 0; w < n; w++) diff |= a[w] ^ b[w];
    return diff == 0;
}

/* Sets bits [a, b] (inclusive) of a row. */
INDEX_INLINE void row_set_range(word_t *row, size_t a, size_t b)
{
    size_t wa = a / WORD_BITS, wb = b / WORD_BITS, w;
    word_t first = ~(word_t)0 << (a % WORD_BITS);
    word_t last = ~(word_t)0 >> (WORD_BITS - 1 - b % WORD_BITS);
    if (wa == wb) {
        row[wa] |= first & last;
        return;
    }
    row[wa] |= first;
    for (w = wa + 1; w < wb; w++) row[w] = ~(word_t)0;
    row[wb] |= last;
}

/* First position >= pos whose bit is `value` (0 or 1), or n if none. */
INDEX_INLINE size_t row_find(const word_t *row, size_t words, size_t n, size_t pos, int value)
{
    size_t w = pos / WORD_BITS;
    word_t flip = value ? 0 : ~(word_t)0, x;
    if (pos >= n) return n;
    x = (row[w] ^ flip) & (~(word_t)0 << (pos % WORD_BITS));
    while (!x) {
        if (++w >= words) return n;
        x = row[w] ^ flip;
    }
    pos = w * WORD_BITS + word_ctz(x);
    return pos < n ? pos : n;
}

/* x erosion of one row of n voxels by radius r (outside the row counts as
 * in the set). */
static void erode_row(const word_t *in, word_t *out, size_t words, size_t n, size_t r)
{
    size_t w, pos = 0;
    word_t tail = (n % WORD_BITS) ? ~(word_t)0 >> (WORD_BITS - n % WORD_BITS) : ~(word_t)0;
    word_t all = in[words - 1] ^ tail, any = in[words - 1];
    for (w = 0; w + 1 < words; w++) {
        all |= ~in[w];
        any |= in[w];
    }
    if (!all || !any) { /* all in or all out: stays so */
        words_copy(out, in, words);
        return;
    }
    for (w = 0; w < words; w++) out[w] = 0;
    while (pos < n) {
        size_t s = row_find(in, words, n, pos, 1), e, a, end;
        if (s >= n) break;
        e = row_find(in, words, n, s, 0); /* one past the run */
        pos = e;
        a = s == 0 ? 0 : s + r;
        if (e == n) end = n;
        else if (e >= r) end = e - r;
        else continue;
        if (a < end) row_set_range(out, a, end - 1);
    }
}

/* Erosion along one axis of `count` positions, `stride` words apart, each
 * a vector of `width` words: out[i] = AND of in over positions
 * [i - r, i + r] clipped to [0, count). Van Herk / Gil-Werman: with blocks
 * of 2r+1 positions, prefix ANDs g from each block's start and suffix ANDs
 * h to its end give any window as h[first] & g[last]; g comes forward,
 * then h backward, and out[i] as soon as h[i - r] is known. phase[i] = i
 * mod the block length (erode_phases; no division in the loops). Columns
 * go in strips of at most ERODE_STRIP words; g and h hold count *
 * ERODE_STRIP words. out may be in: out[i] is written after in[i] is read. */
/* One strip of erode_axis: columns [c, c + cw). Inlined with cw a
 * constant for the common widths, so its word loops unroll. */
INDEX_INLINE void erode_strip(const word_t *in, word_t *out, size_t count, size_t stride, size_t c,
                              size_t cw, size_t block, size_t r, const uint32_t *phase, word_t *g,
                              word_t *h)
{
    size_t i;
    for (i = 0; i < count; i++) {
        const word_t *src = in + i * stride + c;
        word_t *gi = g + i * cw;
        if (phase[i] == 0) words_copy(gi, src, cw);
        else words_and(gi, gi - cw, src, cw);
    }
    for (i = count; i-- > 0;) {
        const word_t *src = in + i * stride + c;
        word_t *hi = h + i * cw;
        size_t at = i + r, top;
        if (phase[i] == block - 1 || i == count - 1) words_copy(hi, src, cw);
        else words_and(hi, hi + cw, src, cw);
        if (at >= count) continue;
        /* out[at]: window [i, top] */
        top = at + r < count ? at + r : count - 1;
        if (top - i >= block - phase[i]) /* two neighbouring blocks */
            words_and(out + at * stride + c, hi, g + top * cw, cw);
        else if (phase[i] == 0) /* from a block's start */
            words_copy(out + at * stride + c, g + top * cw, cw);
        else /* to a block's end or the line's: where h starts */
            words_copy(out + at * stride + c, hi, cw);
    }
    /* windows clipped at 0: [0, top] lies in the first block */
    for (i = 0; i < r && i < count; i++) {
        size_t top = i + r < count ? i + r : count - 1;
        words_copy(out + i * stride + c, g + top * cw, cw);
    }
}

static void erode_axis(const word_t *in, word_t *out, size_t count, size_t stride, size_t width,
                       size_t r, const uint32_t *phase, word_t *g, word_t *h)
{
    size_t block = 2 * r + 1, c;
    if (r >= count) block = count; /* every window is the whole line */
    for (c = 0; c < width; c += ERODE_STRIP) {
        const size_t cw = width - c < ERODE_STRIP ? width - c : ERODE_STRIP;
        if (cw == ERODE_STRIP) erode_strip(in, out, count, stride, c, ERODE_STRIP, block, r, phase, g, h);
        else if (cw == 4) erode_strip(in, out, count, stride, c, 4, block, r, phase, g, h); /* 256 wide */
        else erode_strip(in, out, count, stride, c, cw, block, r, phase, g, h);
    }
}

/* phase[i] = i mod (2r+1) for i < count (the whole line when r >= count),
 * as erode_axis wants them. */
static void erode_phases(uint32_t *phase, size_t count, size_t r)
{
    size_t block = r >= count ? count : 2 * r + 1, i;
    uint32_t p = 0;
    for (i = 0; i < count; i++) {
        phase[i] = p;
        p = p + 1 == block ? 0 : p + 1;
    }
}

/* For one axis and level: the voxels [lo[k], hi[k]] each cell k selects,
 * inverted into lists: cells of voxel v are cell[first[v] .. first[v+1]). */
typedef struct axis_lists {
    uint32_t *first, *cell;
} axis_lists;

static void axis_lists_free(const wcast__alloc *alloc, axis_lists *l)
{
    wcast__free(alloc, l->first);
    wcast__free(alloc, l->cell);
    l->first = l->cell = NULL;
}

/* Cover (or footprint) interval of cell k on an axis of n voxels. */
static void cell_interval(const wcast_analysis *an, uint32_t rule, uint32_t j, int axis, uint32_t k,
                          uint32_t *lo, uint32_t *hi)
{
    if (rule == WCAST_RULE_FULL) {
        *lo = an->cover_lo[j][axis][k];
        *hi = an->cover_hi[j][axis][k];
    } else {
        uint32_t n = an->dims[axis], end = (k + 1) << j;
        *lo = k << j;
        *hi = (end < n ? end : n) - 1;
    }
    if (*hi >= an->dims[axis]) *hi = an->dims[axis] - 1;
}

static wcast_status axis_lists_build(const wcast_analysis *an, uint32_t rule, uint32_t j, int axis,
                                     const wcast__alloc *alloc, axis_lists *l, wcast_error *err)
{
    uint32_t n = an->dims[axis], cells = an->cell_dims[j][axis], k, v, lo, hi;
    size_t total = 0;
    l->first = (uint32_t *)wcast__calloc(alloc, (size_t)n + 1, sizeof(uint32_t));
    l->cell = NULL;
    if (!l->first) goto no_memory;
    for (k = 0; k < cells; k++) {
        cell_interval(an, rule, j, axis, k, &lo, &hi);
        for (v = lo; v <= hi; v++) l->first[v + 1]++;
    }
    for (v = 0; v < n; v++) l->first[v + 1] += l->first[v];
    total = l->first[n];
    l->cell = (uint32_t *)wcast__malloc(alloc, (total ? total : 1) * sizeof(uint32_t));
    if (!l->cell) goto no_memory;
    for (k = 0; k < cells; k++) { /* k ascending: each list comes out sorted */
        cell_interval(an, rule, j, axis, k, &lo, &hi);
        for (v = lo; v <= hi; v++) l->cell[l->first[v]++] = k;
    }
    for (v = n; v > 0; v--) l->first[v] = l->first[v - 1];
    l->first[0] = 0;
    return WCAST_OK;
no_memory:
    axis_lists_free(alloc, l);
    return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the cover lists");
}

/* Do voxels a and b select the same cells? */
static int same_cells(const axis_lists *l, size_t a, size_t b)
{
    uint32_t n = l->first[a + 1] - l->first[a];
    return n == l->first[b + 1] - l->first[b] &&
           !memcmp(l->cell + l->first[a], l->cell + l->first[b], n * sizeof *l->cell);
}

/* Bit k of bits[k / 64]: whether cell k of the row is rough, !(cell_max
 * <= threshold) (so a NaN is rough); bits past n are 0. */
static void rough_cells(const float *row, size_t n, float threshold, word_t *bits, size_t words)
{
    size_t k = 0, w;
    for (w = 0; w < words; w++) bits[w] = 0;
#if defined(__SSE2__)
    {
        const __m128 t = _mm_set1_ps(threshold);
        for (; k + 4 <= n; k += 4) /* (four bits never straddle a word) */
            bits[k / WORD_BITS] |= (word_t)(unsigned)_mm_movemask_ps(_mm_cmpnle_ps(_mm_loadu_ps(row + k), t))
                                   << (k % WORD_BITS);
    }
#endif
    for (; k < n; k++)
        if (!(row[k] <= threshold)) bits[k / WORD_BITS] |= (word_t)1 << (k % WORD_BITS);
}

/* Removes fail_j from the plane `smooth`: cells with !(cell_max <=
 * threshold) are rough. x_rows: c1*c2 rows, y_rows: n1*c2 rows, each
 * `words` words; x_any / y_any flag non-zero rows; rough: ceil(c0 / 64) words;
 * rep: n1 entries; acc: n1 rows; acc_any: n1 bytes.
 * Returns non-zero if any bit of `smooth` is left. */
static int remove_rough(const wcast_analysis *an, uint32_t rule, uint32_t j, float threshold,
                        const axis_lists *ly, const axis_lists *lz, word_t *smooth, size_t words,
                        word_t *x_rows, uint8_t *x_any, word_t *y_rows, uint8_t *y_any,
                        word_t *rough, uint32_t *rep, word_t *acc, uint8_t *acc_any)
{
    const uint32_t *c = an->cell_dims[j];
    const size_t n1 = an->dims[1], n2 = an->dims[2];
    const float *cm = an->cell_max[j];
    size_t k0, k1, k2, v1, v2, w, cell_rows = (size_t)c[1] * c[2];
    int left = 0;
    /* x: each rough cell ORs its interval into its row: the row's rough
     * cells as bits first (four compares to a movemask), then a run of
     * rough cells at a time. Where neighbouring cells' intervals chain
     * (each starts at or after the one before, by at most one past its
     * end, and ends at or after it: the covers and footprints of every
     * wavelet here) a run sets the union of its intervals at once. */
    const size_t rough_words = (c[0] + WORD_BITS - 1) / WORD_BITS;
    int chained = 1;
    for (k0 = 0; k0 + 1 < c[0] && chained; k0++) {
        uint32_t lo, hi, next_lo, next_hi;
        cell_interval(an, rule, j, 0, (uint32_t)k0, &lo, &hi);
        cell_interval(an, rule, j, 0, (uint32_t)k0 + 1, &next_lo, &next_hi);
        chained = next_lo >= lo && next_lo <= hi + 1 && next_hi >= hi;
    }
    for (k1 = 0; k1 < cell_rows; k1++) {
        const float *row = cm + k1 * c[0];
        word_t *dst = x_rows + k1 * words;
        size_t pos = 0, start;
        uint8_t any = 0;
        if (an->row_max[j] && an->row_max[j][k1] <= threshold) { /* a smooth row */
            x_any[k1] = 0;
            continue;
        }
        for (k0 = 0; k0 < words; k0++) dst[k0] = 0; /* rows read only when x_any */
        rough_cells(row, c[0], threshold, rough, rough_words);
        while ((start = row_find(rough, rough_words, c[0], pos, 1)) < c[0]) {
            uint32_t lo, hi, end_lo, end_hi;
            size_t k;
            pos = row_find(rough, rough_words, c[0], start, 0); /* one past the run */
            if (chained) {
                cell_interval(an, rule, j, 0, (uint32_t)start, &lo, &hi);
                cell_interval(an, rule, j, 0, (uint32_t)(pos - 1), &end_lo, &end_hi);
                row_set_range(dst, lo, end_hi);
            } else {
                for (k = start; k < pos; k++) {
                    cell_interval(an, rule, j, 0, (uint32_t)k, &lo, &hi);
                    row_set_range(dst, lo, hi);
                }
            }
            any = 1;
        }
        x_any[k1] = any;
    }
    /* y: voxel row v1 of cell slice k2 ORs the rows of its cells; voxel
     * rows with the same cells as the one before (most of them: the cells
     * change at two places per 2^j voxels) share its rows through rep */
    for (v1 = 0; v1 < n1; v1++) {
        if (v1 > 0 && same_cells(ly, v1, v1 - 1)) {
            rep[v1] = rep[v1 - 1];
            continue;
        }
        rep[v1] = (uint32_t)v1;
        for (k2 = 0; k2 < c[2]; k2++) {
            word_t *dst = y_rows + (k2 * n1 + v1) * words;
            uint32_t at;
            uint8_t any = 0;
            for (at = ly->first[v1]; at < ly->first[v1 + 1]; at++) {
                size_t src_row = k2 * c[1] + ly->cell[at];
                const word_t *src = x_rows + src_row * words;
                if (!x_any[src_row]) continue;
                if (!any) words_copy(dst, src, words);
                else
                    for (w = 0; w < words; w++) dst[w] |= src[w];
                any = 1;
            }
            y_any[k2 * n1 + v1] = any;
        }
    }
    /* z: voxel slice v2 loses the OR of its cells' rows, made once per run
     * of slices with the same cells (acc, one slice of rows) */
    for (v2 = 0; v2 < n2; v2++) {
        if (v2 == 0 || !same_cells(lz, v2, v2 - 1))
            for (v1 = 0; v1 < n1; v1++) {
                word_t *dst = acc + v1 * words;
                uint32_t at;
                uint8_t any = 0;
                for (at = lz->first[v2]; at < lz->first[v2 + 1]; at++) {
                    size_t src_row = (size_t)lz->cell[at] * n1 + rep[v1];
                    const word_t *src = y_rows + src_row * words;
                    if (!y_any[src_row]) continue;
                    if (!any) words_copy(dst, src, words);
                    else
                        for (w = 0; w < words; w++) dst[w] |= src[w];
                    any = 1;
                }
                acc_any[v1] = any;
            }
        for (v1 = 0; v1 < n1; v1++) {
            word_t *dst = smooth + (v2 * n1 + v1) * words, any = 0;
            const word_t *src = acc + v1 * words;
            if (acc_any[v1])
                for (w = 0; w < words; w++) {
                    dst[w] &= ~src[w];
                    any |= dst[w];
                }
            else
                for (w = 0; w < words; w++) any |= dst[w];
            left |= any != 0;
        }
    }
    return left;
}

/* Bit i of a byte -> bit 4i: 8 voxels' digit -> their 8 nibbles. */
static const uint32_t nibble_spread[256] = {
    0x00000000u, 0x00000001u, 0x00000010u, 0x00000011u, 0x00000100u, 0x00000101u,
    0x00000110u, 0x00000111u, 0x00001000u, 0x00001001u, 0x00001010u, 0x00001011u,
    0x00001100u, 0x00001101u, 0x00001110u, 0x00001111u, 0x00010000u, 0x00010001u,
    0x00010010u, 0x00010011u, 0x00010100u, 0x00010101u, 0x00010110u, 0x00010111u,
    0x00011000u, 0x00011001u, 0x00011010u, 0x00011011u, 0x00011100u, 0x00011101u,
    0x00011110u, 0x00011111u, 0x00100000u, 0x00100001u, 0x00100010u, 0x00100011u,
    0x00100100u, 0x00100101u, 0x00100110u, 0x00100111u, 0x00101000u, 0x00101001u,
    0x00101010u, 0x00101011u, 0x00101100u, 0x00101101u, 0x00101110u, 0x00101111u,
    0x00110000u, 0x00110001u, 0x00110010u, 0x00110011u, 0x00110100u, 0x00110101u,
    0x00110110u, 0x00110111u, 0x00111000u, 0x00111001u, 0x00111010u, 0x00111011u,
    0x00111100u, 0x00111101u, 0x00111110u, 0x00111111u, 0x01000000u, 0x01000001u,
    0x01000010u, 0x01000011u, 0x01000100u, 0x01000101u, 0x01000110u, 0x01000111u,
    0x01001000u, 0x01001001u, 0x01001010u, 0x01001011u, 0x01001100u, 0x01001101u,
    0x01001110u, 0x01001111u, 0x01010000u, 0x01010001u, 0x01010010u, 0x01010011u,
    0x01010100u, 0x01010101u, 0x01010110u, 0x01010111u, 0x01011000u, 0x01011001u,
    0x01011010u, 0x01011011u, 0x01011100u, 0x01011101u, 0x01011110u, 0x01011111u,
    0x01100000u, 0x01100001u, 0x01100010u, 0x01100011u, 0x01100100u, 0x01100101u,
    0x01100110u, 0x01100111u, 0x01101000u, 0x01101001u, 0x01101010u, 0x01101011u,
    0x01101100u, 0x01101101u, 0x01101110u, 0x01101111u, 0x01110000u, 0x01110001u,
    0x01110010u, 0x01110011u, 0x01110100u, 0x01110101u, 0x01110110u, 0x01110111u,
    0x01111000u, 0x01111001u, 0x01111010u, 0x01111011u, 0x01111100u, 0x01111101u,
    0x01111110u, 0x01111111u, 0x10000000u, 0x10000001u, 0x10000010u, 0x10000011u,
    0x10000100u, 0x10000101u, 0x10000110u, 0x10000111u, 0x10001000u, 0x10001001u,
    0x10001010u, 0x10001011u, 0x10001100u, 0x10001101u, 0x10001110u, 0x10001111u,
    0x10010000u, 0x10010001u, 0x10010010u, 0x10010011u, 0x10010100u, 0x10010101u,
    0x10010110u, 0x10010111u, 0x10011000u, 0x10011001u, 0x10011010u, 0x10011011u,
    0x10011100u, 0x10011101u, 0x10011110u, 0x10011111u, 0x10100000u, 0x10100001u,
    0x10100010u, 0x10100011u, 0x10100100u, 0x10100101u, 0x10100110u, 0x10100111u,
    0x10101000u, 0x10101001u, 0x10101010u, 0x10101011u, 0x10101100u, 0x10101101u,
    0x10101110u, 0x10101111u, 0x10110000u, 0x10110001u, 0x10110010u, 0x10110011u,
    0x10110100u, 0x10110101u, 0x10110110u, 0x10110111u, 0x10111000u, 0x10111001u,
    0x10111010u, 0x10111011u, 0x10111100u, 0x10111101u, 0x10111110u, 0x10111111u,
    0x11000000u, 0x11000001u, 0x11000010u, 0x11000011u, 0x11000100u, 0x11000101u,
    0x11000110u, 0x11000111u, 0x11001000u, 0x11001001u, 0x11001010u, 0x11001011u,
    0x11001100u, 0x11001101u, 0x11001110u, 0x11001111u, 0x11010000u, 0x11010001u,
    0x11010010u, 0x11010011u, 0x11010100u, 0x11010101u, 0x11010110u, 0x11010111u,
    0x11011000u, 0x11011001u, 0x11011010u, 0x11011011u, 0x11011100u, 0x11011101u,
    0x11011110u, 0x11011111u, 0x11100000u, 0x11100001u, 0x11100010u, 0x11100011u,
    0x11100100u, 0x11100101u, 0x11100110u, 0x11100111u, 0x11101000u, 0x11101001u,
    0x11101010u, 0x11101011u, 0x11101100u, 0x11101101u, 0x11101110u, 0x11101111u,
    0x11110000u, 0x11110001u, 0x11110010u, 0x11110011u, 0x11110100u, 0x11110101u,
    0x11110110u, 0x11110111u, 0x11111000u, 0x11111001u, 0x11111010u, 0x11111011u,
    0x11111100u, 0x11111101u, 0x11111110u, 0x11111111u,
};

/* Bit i of the low 16 bits -> bit 4i. */
static uint64_t spread16(word_t x)
{
    return (uint64_t)nibble_spread[x & 0xffu] | (uint64_t)nibble_spread[(x >> 8) & 0xffu] << 32;
}

/* Where the level's binary digits live: digit b of voxel row r is the
 * `words` words at base + r * row_pitch + b * plane_pitch. When rows are
 * whole words (n0 % 64 == 0) the four digit rows of row r sit in the
 * packed index itself, exactly over the n0 / 2 bytes that row packs into
 * (row_pitch 4 words-rows, plane_pitch one), which saves four planes of
 * memory; otherwise they are planes of their own. */
typedef struct digit_planes {
    word_t *base;
    size_t row_pitch, plane_pitch;
} digit_planes;

INDEX_INLINE word_t *digit_row(const digit_planes *d, size_t b, size_t r)
{
    return d->base + r * d->row_pitch + b * d->plane_pitch;
}

/* Writes the packed levels from the binary digits 0..digits-1; `tmp` holds
 * 8 * words words. Each row's digits are copied out first, so packing in
 * place overwrites only what has been read. */
static void pack_planes(wcast_index *ix, const digit_planes *dp, size_t digits, size_t words,
                        word_t *tmp)
{
    const size_t n0 = ix->dims[0], rows = (size_t)ix->dims[1] * ix->dims[2];
    const union { uint16_t u; uint8_t c[2]; } probe = {1};
    const int little_endian = probe.c[0] == 1; /* then v's bytes are in memory order */
    size_t r, x, b, t, q;
    /* ix->packed starts zeroed when n0 % 16 != 0; else every byte is written */
    for (r = 0; r < rows; r++) {
        size_t base = r * n0;
        word_t *row = tmp + (r & 1) * 4 * words, *before = tmp + (~r & 1) * 4 * words;
        for (b = 0; b < digits; b++) words_copy(row + b * words, digit_row(dp, b, r), words);
        if (n0 % 16 == 0) { /* 16 voxels -> 8 whole bytes */
            uint8_t *out = ix->packed + base / 2;
            /* a row whose digits equal the row before's: its bytes too (common) */
            if (r > 0 && words_equal(row, before, digits * words)) {
                memcpy(out, out - n0 / 2, n0 / 2);
                continue;
            }
            for (x = 0; x < n0; x += WORD_BITS) {
                word_t d[4];
                uint32_t level = 0, uniform = 1;
                size_t chunks = (n0 - x) / 16 < 4 ? (n0 - x) / 16 : 4;
                for (b = 0; b < digits; b++) {
                    d[b] = row[b * words + x / WORD_BITS];
                    uniform &= d[b] == 0 || d[b] == ~(word_t)0;
                    level |= (uint32_t)(d[b] != 0) << b;
                }
                if (uniform && chunks == 4) { /* 64 voxels of one level: common, levels are smooth */
                    uint64_t v = (uint64_t)level * 0x1111111111111111ull;
                    for (q = 0; q < 4; q++) memcpy(out + x / 2 + 8 * q, &v, 8); /* any byte order */
                    continue;
                }
                for (q = 0; q < chunks; q++) {
                    uint64_t v = 0;
                    for (b = 0; b < digits; b++) v |= spread16(d[b] >> (16 * q)) << b;
                    if (little_endian) memcpy(out + x / 2 + 8 * q, &v, 8);
                    else
                        for (t = 0; t < 8; t++) out[x / 2 + 8 * q + t] = (uint8_t)(v >> (8 * t));
                }
            }
        } else {
            for (x = 0; x < n0; x++) {
                uint32_t level = 0;
                size_t i = base + x;
                for (b = 0; b < digits; b++)
                    level |= (uint32_t)((row[b * words + x / WORD_BITS] >> (x % WORD_BITS)) & 1u) << b;
                ix->packed[i >> 1] |= (uint8_t)((i & 1) ? level << 4 : level);
            }
        }
    }
}

static wcast_status check_index_options(const wcast_index_options *opts, wcast_error *err)
{
    if (!wcast__struct_size_ok(opts->struct_size, (uint32_t)sizeof *opts))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_index_options.struct_size is %u, expected %u",
                           (unsigned)opts->struct_size, (unsigned)sizeof *opts);
    if (!isfinite(opts->error_bound))
        return wcast__fail(err, WCAST_ERR_NOT_FINITE, "error_bound is not finite");
    if (opts->error_bound < 0.0f)
        return wcast__fail(err, WCAST_ERR_INVALID, "error_bound %g is negative",
                           (double)opts->error_bound);
    if (opts->rule != WCAST_RULE_FULL && opts->rule != WCAST_RULE_FOOTPRINT)
        return wcast__fail(err, WCAST_ERR_INVALID, "unknown rule %u (FULL = 0, FOOTPRINT = 1)",
                           (unsigned)opts->rule);
    if (opts->guard > 1)
        return wcast__fail(err, WCAST_ERR_INVALID, "guard is %u, must be 0 or 1",
                           (unsigned)opts->guard);
    if (!isfinite(opts->guard_step_voxels))
        return wcast__fail(err, WCAST_ERR_NOT_FINITE, "guard_step_voxels is not finite");
    if (opts->guard_step_voxels < 1.0f / 64.0f || opts->guard_step_voxels > 16.0f)
        return wcast__fail(err, WCAST_ERR_INVALID, "guard_step_voxels %g is outside [1/64, 16]",
                           (double)opts->guard_step_voxels);
    if (opts->max_level > WCAST_MAX_LEVEL)
        return wcast__fail(err, WCAST_ERR_INVALID, "max_level %u exceeds %u",
                           (unsigned)opts->max_level, (unsigned)WCAST_MAX_LEVEL);
    return WCAST_OK;
}

wcast_status wcast_index_create(const wcast_analysis *analysis, const wcast_index_options *opts,
                                wcast_index **out, wcast_error *err)
{
    wcast__alloc alloc;
    wcast_status st;
    wcast_index *ix = NULL;
    const wcast_analysis *an = analysis;
    word_t *smooth = NULL, *work_a = NULL, *row_buf = NULL, *x_rows = NULL, *y_rows = NULL;
    word_t *g = NULL, *h = NULL, *planes = NULL, *pack_tmp = NULL;
    digit_planes dp = {NULL, 0, 0};
    uint8_t *x_any = NULL, *y_any = NULL;
    axis_lists ly = {NULL, NULL}, lz = {NULL, NULL};
    size_t n0, n1, n2, words = 0, rows, plane_words = 0, i, r, b, digits = 0;
    size_t count[WCAST_LEVEL_COUNT + 1];
    uint32_t top, j, steps, reached = 0;
    float threshold;
    uint8_t *acc_any = NULL;
    word_t *rough = NULL;
    uint32_t *phase = NULL, *rep = NULL;
    word_t *acc = NULL;

    if (out) *out = NULL;
    if (!analysis || !opts || !out)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_index_create: %s is NULL",
                           !analysis ? "analysis" : !opts ? "opts" : "out");
    if ((st = check_index_options(opts, err)) != WCAST_OK) return st;
    if ((st = wcast__alloc_from(&alloc, opts->allocator, err)) != WCAST_OK) return st;
    if ((st = index_alloc(an->dims, &alloc, 0, &ix, err)) != WCAST_OK) return st; /* packing writes it */
    n0 = an->dims[0];
    n1 = an->dims[1];
    n2 = an->dims[2];
    rows = n1 * n2;
    top = an->levels < opts->max_level ? an->levels : opts->max_level;
    {
        /* cells are floats: (double)c <= E + tolerance iff c <= the largest
         * float not above it */
        double bound = (double)opts->error_bound + an->zero_tolerance;
        if (bound >= (double)FLT_MAX) { /* every finite cell is below; inf and NaN are not */
            threshold = FLT_MAX;
        } else {
            threshold = (float)bound;
            if ((double)threshold > bound) threshold = nextafterf(threshold, -INFINITY);
        }
    }
    steps = top + 1; /* levels, then packing */
    memset(count, 0, sizeof count);

    if (top > 0) {
        /* level-1 sizes bound every later level's */
        const uint32_t *c = an->cell_dims[1];
        size_t tallest = n1 > n2 ? n1 : n2, x_count, y_count;
        words = (n0 + WORD_BITS - 1) / WORD_BITS;
        if (!wcast__mul_size(words, rows, &plane_words) ||
            !wcast__mul3_size(words, c[1], c[2], &x_count) ||
            !wcast__mul3_size(words, n1, c[2], &y_count) || plane_words > SIZE_MAX / sizeof(word_t) ||
            x_count > SIZE_MAX / sizeof(word_t) || y_count > SIZE_MAX / sizeof(word_t) ||
            tallest > SIZE_MAX / sizeof(word_t) / ERODE_STRIP)
            goto overflow;
        digits = top >= 8 ? 4 : top >= 4 ? 3 : top >= 2 ? 2 : 1; /* binary digits of top */
        smooth = (word_t *)wcast__malloc(&alloc, plane_words * sizeof(word_t));
        x_rows = (word_t *)wcast__malloc(&alloc, x_count * sizeof(word_t));
        y_rows = (word_t *)wcast__malloc(&alloc, y_count * sizeof(word_t));
        x_any = (uint8_t *)wcast__malloc(&alloc, (size_t)c[1] * c[2]);
        y_any = (uint8_t *)wcast__malloc(&alloc, n1 * c[2]);
        rough = (word_t *)wcast__malloc(&alloc, ((c[0] + WORD_BITS - 1) / WORD_BITS) * sizeof(word_t));
        rep = (uint32_t *)wcast__malloc(&alloc, n1 * sizeof(uint32_t));
        acc = (word_t *)wcast__malloc(&alloc, n1 * words * sizeof(word_t));
        acc_any = (uint8_t *)wcast__malloc(&alloc, n1);
        if (!smooth || !x_rows || !y_rows || !x_any || !y_any || !rough || !rep || !acc || !acc_any)
            goto no_memory;
        pack_tmp = (word_t *)wcast__malloc(&alloc, 8 * words * sizeof(word_t));
        if (!pack_tmp) goto no_memory;
        if (n0 % WORD_BITS == 0) { /* in the packed index: 4 digit rows = one packed row */
            dp.base = (word_t *)(void *)ix->packed;
            dp.row_pitch = 4 * words;
            dp.plane_pitch = words;
        } else {
            if (plane_words > SIZE_MAX / sizeof(word_t) / digits) goto overflow;
            planes = (word_t *)wcast__malloc(&alloc, digits * plane_words * sizeof(word_t));
            if (!planes) goto no_memory;
            dp.base = planes;
            dp.row_pitch = words;
            dp.plane_pitch = plane_words;
        }
        if (opts->guard) {
            work_a = (word_t *)wcast__malloc(&alloc, plane_words * sizeof(word_t));
            row_buf = (word_t *)wcast__malloc(&alloc, words * sizeof(word_t));
            phase = (uint32_t *)wcast__malloc(&alloc, tallest * sizeof(uint32_t));
            g = (word_t *)wcast__malloc(&alloc, tallest * ERODE_STRIP * sizeof(word_t));
            h = (word_t *)wcast__malloc(&alloc, tallest * ERODE_STRIP * sizeof(word_t));
            if (!work_a || !row_buf || !phase || !g || !h) goto no_memory;
        }
        /* S_0: every voxel (bits past n0 stay 0) */
        for (r = 0; r < rows; r++) {
            word_t *row = smooth + r * words;
            for (i = 0; i + 1 < words; i++) row[i] = ~(word_t)0;
            row[words - 1] = (n0 % WORD_BITS) ? ~(word_t)0 >> (WORD_BITS - n0 % WORD_BITS) : ~(word_t)0;
        }
    }

    for (j = 1; j <= top; j++) {
        int left;
        if (wcast__progress(opts->progress, opts->progress_user, (float)(j - 1) / (float)steps))
            goto cancelled;
        if ((st = axis_lists_build(an, opts->rule, j, 1, &alloc, &ly, err)) != WCAST_OK ||
            (st = axis_lists_build(an, opts->rule, j, 2, &alloc, &lz, err)) != WCAST_OK)
            goto fail;
        left = remove_rough(an, opts->rule, j, threshold, &ly, &lz, smooth, words, x_rows, x_any,
                            y_rows, y_any, rough, rep, acc, acc_any);
        axis_lists_free(&alloc, &ly);
        axis_lists_free(&alloc, &lz);
        if (!left) break; /* nobody passes levels 1..j: no higher level either */
        {
            size_t radius = (size_t)ceil(ldexp((double)opts->guard_step_voxels, (int)j)) + 1, z, w;
            size_t toggle[4], fresh = 4; /* digits; 4: none */
            size_t toggles = 0, total = 0;
            if (opts->guard) { /* z into work_a, then y in place */
                erode_phases(phase, n2, radius);
                erode_axis(smooth, work_a, n2, words * n1, words * n1, radius, phase, g, h);
                erode_phases(phase, n1, radius);
                for (z = 0; z < n2; z++)
                    erode_axis(work_a + z * n1 * words, work_a + z * n1 * words, n1, words, words,
                               radius, phase, g, h);
            }
            for (b = 0; b < digits; b++) {
                if (j % (1u << b) != 0) continue;
                if (j == 1u << b) fresh = b; /* digit b's first level: written, not toggled */
                else toggle[toggles++] = b;
            }
            /* x last, a row at a time, straight into the level's binary
             * digits (G_j toggles digit b when 2^b divides j). Most rows
             * equal the row before (the y and z erosions leave the plane
             * piecewise constant across rows), and then so do their x
             * erosion and its count: row_buf and row_count are reused. */
            {
                size_t row_count = 0;
                for (r = 0; r < rows; r++) {
                    const word_t *in = (opts->guard ? work_a : smooth) + r * words, *kept = in;
                    int same = r > 0 && words_equal(in, in - words, words);
                    if (opts->guard) {
                        if (!same) erode_row(in, row_buf, words, n0, radius);
                        kept = row_buf;
                    }
                    if (fresh < 4) words_copy(digit_row(&dp, fresh, r), kept, words);
                    if (!same) {
                        row_count = 0;
                        for (w = 0; w < words; w++) {
                            word_t v = kept[w];
                            if (v) row_count += v == ~(word_t)0 ? WORD_BITS : word_popcount(v);
                        }
                    }
                    total += row_count;
                    if (row_count) {
                        size_t t;
                        for (t = 0; t < toggles; t++) {
                            word_t *dst = digit_row(&dp, toggle[t], r);
                            for (w = 0; w < words; w++) dst[w] ^= kept[w];
                        }
                    }
                }
            }
            count[j] = total;
        }
        if (count[j] == 0) break; /* G_j empty: so are the later, smaller ones */
        reached = j;
    }

    memset(ix->histogram, 0, sizeof ix->histogram);
    ix->histogram[0] = ix->voxels - count[1];
    for (j = 1; j <= reached; j++) ix->histogram[j] = count[j] - count[j + 1];
    ix->max_level = reached;
    /* digits whose first level was reached (the others are 0) */
    for (digits = 0; digits < 4 && reached >= 1u << digits; digits++) continue;
    if (reached == 0 || n0 % 16 != 0) memset(ix->packed, 0, ix->packed_bytes);
    if (reached > 0) pack_planes(ix, &dp, digits, words, pack_tmp);
    ix->wavelet = an->wavelet;
    ix->rule = opts->rule;
    ix->guard = opts->guard;
    ix->error_bound = opts->error_bound;
    ix->guard_step_voxels = opts->guard_step_voxels;
    ix->volume_fingerprint = an->volume_fingerprint;
    st = WCAST_OK;
    goto done;

overflow:
    st = wcast__fail(err, WCAST_ERR_OVERFLOW, "index of %ux%ux%u: size overflows size_t",
                     (unsigned)an->dims[0], (unsigned)an->dims[1], (unsigned)an->dims[2]);
    goto fail;
no_memory:
    st = wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory building the index of %ux%ux%u",
                     (unsigned)an->dims[0], (unsigned)an->dims[1], (unsigned)an->dims[2]);
    goto fail;
cancelled:
    st = wcast__fail(err, WCAST_ERR_CANCELLED, "index build cancelled by the progress callback");
fail:
done:
    axis_lists_free(&alloc, &ly);
    axis_lists_free(&alloc, &lz);
    wcast__free(&alloc, smooth);
    wcast__free(&alloc, work_a);
    wcast__free(&alloc, row_buf);
    wcast__free(&alloc, phase);
    wcast__free(&alloc, x_rows);
    wcast__free(&alloc, y_rows);
    wcast__free(&alloc, x_any);
    wcast__free(&alloc, y_any);
    wcast__free(&alloc, rough);
    wcast__free(&alloc, rep);
    wcast__free(&alloc, acc);
    wcast__free(&alloc, acc_any);
    wcast__free(&alloc, g);
    wcast__free(&alloc, h);
    wcast__free(&alloc, planes);
    wcast__free(&alloc, pack_tmp);
    if (st != WCAST_OK) {
        wcast_index_destroy(ix);
        return st;
    }
    if (wcast__progress(opts->progress, opts->progress_user, 1.0f)) {
        wcast_index_destroy(ix);
        return wcast__fail(err, WCAST_ERR_CANCELLED, "index build cancelled by the progress callback");
    }
    *out = ix;
    return wcast__ok(err);
}

/* ---- The index file ------------------------------------------------------
 *
 * Little-endian, version 1:
 *   offset  size  field
 *        0     8  magic "WCASTIDX"
 *        8     4  version (1)
 *       12     4  header size in bytes (80)
 *       16    12  dims x, y, z
 *       28     4  wavelet          32  4  rule         36  4  guard
 *       40     4  max_level (largest level present, <= 15)
 *       44     4  error bound E, IEEE-754 binary32
 *       48     4  guard step in voxels, binary32
 *       52     4  reserved, 0
 *       56     8  volume fingerprint
 *       64     8  packed bytes = ceil(voxels / 2)
 *       72     8  FNV-1a 64 of bytes 0..71 (so a damaged header is told
 *                 apart from another volume's index before anything is
 *                 allocated)
 *       80     -  packed levels (low nibble = even voxel)
 *   then       8  FNV-1a 64 of header and packed levels
 */
#define INDEX_MAGIC "WCASTIDX"
#define INDEX_VERSION 1u
#define INDEX_HEADER_BYTES 80u

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static void put_u64(uint8_t *p, uint64_t v)
{
    put_u32(p, (uint32_t)v);
    put_u32(p + 4, (uint32_t)(v >> 32));
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t get_u64(const uint8_t *p) { return (uint64_t)get_u32(p) | ((uint64_t)get_u32(p + 4) << 32); }

static uint32_t float_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static float bits_float(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

wcast_status wcast_index_save(const wcast_index *index, const char *path, wcast_error *err)
{
    uint8_t header[INDEX_HEADER_BYTES], tail[8];
    char *tmp = NULL, real[PATH_MAX];
    const char *target = path;
    size_t tmp_size;
    FILE *f = NULL;
    struct stat st;
    uint64_t sum;
    int saved_errno = 0, stream = 0;
    const char *step = "";
    if (!index || !path)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_index_save: %s is NULL", index ? "path" : "index");
    if (!path[0]) return wcast__fail(err, WCAST_ERR_INVALID, "wcast_index_save: empty path");
    memset(header, 0, sizeof header);
    memcpy(header, INDEX_MAGIC, 8);
    put_u32(header + 8, INDEX_VERSION);
    put_u32(header + 12, INDEX_HEADER_BYTES);
    put_u32(header + 16, index->dims[0]);
    put_u32(header + 20, index->dims[1]);
    put_u32(header + 24, index->dims[2]);
    put_u32(header + 28, index->wavelet);
    put_u32(header + 32, index->rule);
    put_u32(header + 36, index->guard);
    put_u32(header + 40, index->max_level);
    put_u32(header + 44, float_bits(index->error_bound));
    put_u32(header + 48, float_bits(index->guard_step_voxels));
    put_u64(header + 56, index->volume_fingerprint);
    put_u64(header + 64, (uint64_t)index->packed_bytes);
    put_u64(header + 72, wcast__fnv1a(WCAST__FNV_OFFSET, header, 72));
    sum = wcast__fnv1a(wcast__fnv1a(WCAST__FNV_OFFSET, header, sizeof header), index->packed,
                       index->packed_bytes);
    put_u64(tail, sum);

    /* Where it goes. A pipe or character device is written as a stream:
     * renaming a file over it would replace it (as root, /dev/stdout), and
     * there is no file to leave half written. Through symbolic links, the
     * file they lead to (the links stay). */
    if (stat(path, &st) == 0) {
        stream = S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode);
        if (S_ISDIR(st.st_mode))
            return wcast__fail(err, WCAST_ERR_IO, "cannot save the index to %s: it is a directory",
                               path);
        if (!stream && !S_ISREG(st.st_mode))
            return wcast__fail(err, WCAST_ERR_IO,
                               "cannot save the index to %s: not a regular file, pipe or terminal",
                               path);
        if (!stream) {
            if (!realpath(path, real))
                return wcast__fail(err, WCAST_ERR_IO, "cannot save the index to %s: %s", path,
                                   strerror(errno));
            target = real;
        }
    } else if (errno == ENOENT && lstat(path, &st) == 0 && S_ISLNK(st.st_mode)) {
        return wcast__fail(err, WCAST_ERR_IO, "cannot save the index to %s: a symbolic link to "
                           "a file that does not exist", path);
    }
    if (stream) {
        /* (no O_CREAT: a pipe removed meanwhile does not become a file) */
        int fd = open(path, O_WRONLY);
        f = fd < 0 ? NULL : fdopen(fd, "wb");
        if (!f) {
            saved_errno = errno;
            if (fd >= 0) close(fd);
            return wcast__fail(err, WCAST_ERR_IO, "cannot save the index to %s: %s", path,
                               strerror(saved_errno));
        }
    } else {
        /* target + ".tmp." + pid + a number, in the same directory so
         * rename() is atomic; O_EXCL, so no existing file or planted link
         * there is followed (and two threads saving at once get two names) */
        int fd = -1, k;
        tmp_size = strlen(target) + 48;
        tmp = (char *)wcast__malloc(&index->alloc, tmp_size);
        if (!tmp) return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for a file name");
        for (k = 0; k < 1000 && fd < 0; k++) {
            snprintf(tmp, tmp_size, "%s.tmp.%ld.%d", target, (long)getpid(), k);
            fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL, 0666);
            if (fd < 0 && errno != EEXIST) break;
        }
        f = fd < 0 ? NULL : fdopen(fd, "wb");
        if (!f) {
            saved_errno = errno;
            if (fd >= 0) {
                close(fd);
                remove(tmp);
            }
            wcast__fail(err, WCAST_ERR_IO, "cannot create %s: %s", tmp, strerror(saved_errno));
            wcast__free(&index->alloc, tmp);
            return WCAST_ERR_IO;
        }
    }
    if (fwrite(header, 1, sizeof header, f) != sizeof header ||
        fwrite(index->packed, 1, index->packed_bytes, f) != index->packed_bytes ||
        fwrite(tail, 1, sizeof tail, f) != sizeof tail) {
        saved_errno = errno;
        step = "write";
    } else if (fflush(f) != 0 || (!stream && fsync(fileno(f)) != 0)) {
        saved_errno = errno;
        step = "flush";
    }
    if (fclose(f) != 0 && !step[0]) {
        saved_errno = errno;
        step = "close";
    }
    if (!stream && !step[0] && rename(tmp, target) != 0) {
        saved_errno = errno;
        step = "rename";
    }
    if (step[0]) {
        if (tmp) remove(tmp);
        wcast__fail(err, WCAST_ERR_IO, "cannot save the index to %s (%s): %s", path, step,
                    strerror(saved_errno ? saved_errno : EIO));
        wcast__free(&index->alloc, tmp);
        return WCAST_ERR_IO;
    }
    wcast__free(&index->alloc, tmp);
    return wcast__ok(err);
}

wcast_status wcast_index_load(const wcast_volume *volume, const char *path,
                              const wcast_allocator *allocator, wcast_index **out, wcast_error *err)
{
    uint8_t header[INDEX_HEADER_BYTES], tail[8];
    wcast__alloc alloc;
    wcast_index *ix = NULL;
    wcast_status st;
    FILE *f;
    size_t got, i;
    uint32_t version, dims[3], wavelet, rule, guard, max_level;
    uint64_t fingerprint, packed_bytes, expected_bytes;
    uint64_t histogram[WCAST_LEVEL_COUNT];
    float error_bound, guard_step;
    int a;

    if (out) *out = NULL;
    if (!volume || !path || !out)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_index_load: %s is NULL",
                           !volume ? "volume" : !path ? "path" : "out");
    if ((st = wcast__alloc_from(&alloc, allocator, err)) != WCAST_OK) return st;
    f = fopen(path, "rb");
    if (!f) return wcast__fail(err, WCAST_ERR_IO, "cannot open %s: %s", path, strerror(errno));
    {
        /* (fopen opens a directory too; its reads then fail) */
        struct stat sb;
        if (fstat(fileno(f), &sb) == 0 && S_ISDIR(sb.st_mode)) {
            fclose(f);
            return wcast__fail(err, WCAST_ERR_IO, "cannot read %s: it is a directory", path);
        }
    }

    got = fread(header, 1, 12, f);
    if (got < 8 || memcmp(header, INDEX_MAGIC, 8) != 0) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s is not a wavecast index (%s)", path,
                         got < 8 ? "shorter than the magic" : "bad magic");
        goto fail;
    }
    if (got < 12) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s: truncated header (%zu of %u bytes)", path,
                         got, INDEX_HEADER_BYTES);
        goto fail;
    }
    version = get_u32(header + 8);
    if (version != INDEX_VERSION) {
        st = wcast__fail(err, WCAST_ERR_FORMAT,
                         "%s: index file version %u, this library reads version %u", path,
                         (unsigned)version, INDEX_VERSION);
        goto fail;
    }
    got = fread(header + 12, 1, sizeof header - 12, f);
    if (got != sizeof header - 12) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s: truncated header (%zu of %u bytes)", path,
                         got + 12, INDEX_HEADER_BYTES);
        goto fail;
    }
    if (get_u64(header + 72) != wcast__fnv1a(WCAST__FNV_OFFSET, header, 72)) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s: header checksum mismatch (corrupt file)", path);
        goto fail;
    }
    for (a = 0; a < 3; a++) dims[a] = get_u32(header + 16 + 4 * a);
    wavelet = get_u32(header + 28);
    rule = get_u32(header + 32);
    guard = get_u32(header + 36);
    max_level = get_u32(header + 40);
    error_bound = bits_float(get_u32(header + 44));
    guard_step = bits_float(get_u32(header + 48));
    fingerprint = get_u64(header + 56);
    packed_bytes = get_u64(header + 64);
    if (get_u32(header + 12) != INDEX_HEADER_BYTES || get_u32(header + 52) != 0 ||
        wavelet > WCAST_WAVELET_BL33 || rule > WCAST_RULE_FOOTPRINT || guard > 1 ||
        max_level > WCAST_MAX_LEVEL || !isfinite(error_bound) || error_bound < 0.0f ||
        !isfinite(guard_step) || guard_step < 1.0f / 64.0f || guard_step > 16.0f) {
        st = wcast__fail(err, WCAST_ERR_FORMAT,
                         "%s: header field out of range (wavelet %u, rule %u, guard %u, max level %u)",
                         path, (unsigned)wavelet, (unsigned)rule, (unsigned)guard, (unsigned)max_level);
        goto fail;
    }
    if (dims[0] != volume->dims[0] || dims[1] != volume->dims[1] || dims[2] != volume->dims[2]) {
        st = wcast__fail(err, WCAST_ERR_MISMATCH, "%s is an index of %ux%ux%u, the volume is %ux%ux%u",
                         path, (unsigned)dims[0], (unsigned)dims[1], (unsigned)dims[2],
                         (unsigned)volume->dims[0], (unsigned)volume->dims[1], (unsigned)volume->dims[2]);
        goto fail;
    }
    if (fingerprint != volume->fingerprint) {
        st = wcast__fail(err, WCAST_ERR_MISMATCH,
                         "%s was built for another volume (fingerprint %016llx, volume %016llx)", path,
                         (unsigned long long)fingerprint, (unsigned long long)volume->fingerprint);
        goto fail;
    }
    expected_bytes = (uint64_t)(volume->voxels / 2 + (volume->voxels & 1));
    if (packed_bytes != expected_bytes) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s: %llu packed bytes, %llu expected", path,
                         (unsigned long long)packed_bytes, (unsigned long long)expected_bytes);
        goto fail;
    }
    /* The header is valid and belongs to this volume: now allocate. */
    if ((st = index_alloc(dims, &alloc, 0, &ix, err)) != WCAST_OK) goto fail; /* read whole below */
    got = fread(ix->packed, 1, ix->packed_bytes, f);
    if (got != ix->packed_bytes || fread(tail, 1, sizeof tail, f) != sizeof tail) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s: truncated (levels or checksum missing)", path);
        goto fail;
    }
    if (fgetc(f) != EOF) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s: unexpected bytes after the checksum", path);
        goto fail;
    }
    if (get_u64(tail) != wcast__fnv1a(wcast__fnv1a(WCAST__FNV_OFFSET, header, sizeof header),
                                      ix->packed, ix->packed_bytes)) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s: checksum mismatch (corrupt file)", path);
        goto fail;
    }
    fclose(f);
    f = NULL;
    /* histogram and max_level from the levels themselves; they must agree
     * with the header, and an odd voxel count leaves the last high nibble 0 */
    memset(histogram, 0, sizeof histogram);
    for (i = 0; i < ix->voxels; i++) histogram[wcast__index_level_at(ix, i)]++;
    memcpy(ix->histogram, histogram, sizeof histogram);
    ix->max_level = 0;
    for (i = 0; i < WCAST_LEVEL_COUNT; i++)
        if (histogram[i]) ix->max_level = (uint32_t)i;
    if (ix->max_level != max_level || ((ix->voxels & 1) && (ix->packed[ix->packed_bytes - 1] >> 4))) {
        st = wcast__fail(err, WCAST_ERR_FORMAT, "%s: levels disagree with the header", path);
        goto fail;
    }
    ix->wavelet = wavelet;
    ix->rule = rule;
    ix->guard = guard;
    ix->error_bound = error_bound;
    ix->guard_step_voxels = guard_step;
    ix->volume_fingerprint = fingerprint;
    *out = ix;
    return wcast__ok(err);
fail:
    if (f) fclose(f);
    wcast_index_destroy(ix);
    return st;
}

/*
 * index.c -- the index volume: one 4-bit level per voxel, nibble-packed.
 * Built from an analysis and an error bound E (rules full / footprint,
 * optional guard), saved to and loaded from a small versioned file.
 */
#define _POSIX_C_SOURCE 200809L
#include "internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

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

/* Allocates an index of the given dims with all levels 0. */
static wcast_status index_alloc(const uint32_t dims[3], const wcast__alloc *alloc,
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
    ix->packed = (uint8_t *)wcast__calloc(alloc, ix->packed_bytes, 1);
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
    if ((st = index_alloc(dims, alloc, &ix, err)) != WCAST_OK) return st;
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
 * cell_max <= E + zero_tolerance ("smooth"); L is the largest L with levels
 * 1..L passing. FULL selects every cell whose cover box (the product of
 * its per-axis cover intervals) contains the voxel, so
 *     fail_j(x,y,z) = OR over k0 in K0(x), k1 in K1(y), k2 in K2(z) of rough_j[k],
 * K_a(v) = { k : cover_lo[j][a][k] <= v <= cover_hi[j][a][k] }: separable,
 * one axis at a time. K_a(v) is a contiguous range of k when the cover
 * bounds are non-decreasing in k (true for cell-centred filters), but the
 * code does not rely on it: it lists K_a(v) as runs of consecutive k and
 * ORs each run in O(1) from prefix counts of rough cells. */

/* Inner blocks: the prefix counts of a pass hold (cells + 1) * block entries. */
#define INDEX_BLOCK 256u

/* K_a(v) for one axis and level, as runs [begin, end) per voxel v. */
typedef struct cover_runs {
    uint32_t *first;           /* voxels + 1 entries: runs of v are first[v]..first[v+1]-1 */
    uint32_t *begin, *end;     /* the runs */
} cover_runs;

static void cover_runs_free(const wcast__alloc *alloc, cover_runs *r)
{
    wcast__free(alloc, r->first);
    wcast__free(alloc, r->begin);
    wcast__free(alloc, r->end);
    memset(r, 0, sizeof *r);
}

static wcast_status cover_runs_build(const wcast_analysis *an, uint32_t j, int axis,
                                     const wcast__alloc *alloc, cover_runs *r, wcast_error *err)
{
    uint32_t n = an->dims[axis], cells = an->cell_dims[j][axis], k, v, runs = 0;
    const uint32_t *lo = an->cover_lo[j][axis], *hi = an->cover_hi[j][axis];
    uint32_t *last = NULL; /* last k seen per voxel, plus one (0: none yet) */
    memset(r, 0, sizeof *r);
    r->first = (uint32_t *)wcast__calloc(alloc, (size_t)n + 1, sizeof(uint32_t));
    last = (uint32_t *)wcast__calloc(alloc, n, sizeof(uint32_t));
    if (!r->first || !last) goto no_memory;
    /* Count runs: a new run starts at k unless k-1 also covered v. */
    for (k = 0; k < cells; k++)
        for (v = lo[k]; v <= hi[k] && v < n; v++) {
            if (last[v] == 0 || last[v] != k) r->first[v + 1]++;
            last[v] = k + 1;
        }
    for (v = 0; v < n; v++) r->first[v + 1] += r->first[v];
    runs = r->first[n];
    r->begin = (uint32_t *)wcast__calloc(alloc, runs ? runs : 1, sizeof(uint32_t));
    r->end = (uint32_t *)wcast__calloc(alloc, runs ? runs : 1, sizeof(uint32_t));
    if (!r->begin || !r->end) goto no_memory;
    /* Fill: `last` now counts the runs written per voxel. */
    memset(last, 0, (size_t)n * sizeof *last);
    for (k = 0; k < cells; k++)
        for (v = lo[k]; v <= hi[k] && v < n; v++) {
            uint32_t at = r->first[v] + last[v];
            if (last[v] != 0 && r->end[at - 1] == k) {
                r->end[at - 1] = k + 1;
            } else {
                r->begin[at] = k;
                r->end[at] = k + 1;
                last[v]++;
            }
        }
    wcast__free(alloc, last);
    return WCAST_OK;
no_memory:
    wcast__free(alloc, last);
    cover_runs_free(alloc, r);
    return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the cover lists");
}

/* The inner loops of the passes, over `width` contiguous entries. They are
 * called with width == INDEX_BLOCK (a constant after inlining) for all but
 * the last block of a line, which lets compilers vectorise them at -O2
 * without a scalar epilogue; `restrict` rules out the aliasing checks. */
static inline void add_flags(uint16_t *restrict p1, const uint16_t *restrict p0,
                             const uint8_t *restrict flags, size_t width)
{
    size_t w;
    for (w = 0; w < width; w++) p1[w] = (uint16_t)(p0[w] + flags[w]);
}

static inline void or_range(uint8_t *restrict out, const uint16_t *restrict pe,
                            const uint16_t *restrict pb, size_t width)
{
    size_t w;
    for (w = 0; w < width; w++) out[w] = (uint8_t)(out[w] | (pe[w] != pb[w]));
}

static inline void add_below(uint16_t *restrict p1, const uint16_t *restrict p0,
                             const uint8_t *restrict levels, uint8_t l, size_t width)
{
    size_t w;
    for (w = 0; w < width; w++) p1[w] = (uint16_t)(p0[w] + (levels[w] < l));
}

static inline void set_if_clear(uint8_t *restrict out, const uint16_t *restrict ph,
                                const uint16_t *restrict pl, uint8_t l, size_t width)
{
    size_t w;
    for (w = 0; w < width; w++) out[w] = ph[w] == pl[w] ? l : out[w];
}

/* Voxels still at level `below` that pass this level move up one; returns
 * non-zero if any did. */
static inline uint8_t advance_levels(uint8_t *restrict levels, const uint8_t *restrict fail,
                                     uint8_t below, size_t count)
{
    size_t i;
    uint8_t any = 0;
    for (i = 0; i < count; i++) {
        uint8_t advance = (uint8_t)((levels[i] == below) & (fail[i] == 0));
        levels[i] = (uint8_t)(levels[i] + advance);
        any |= advance;
    }
    return any;
}

/* One separable OR pass. `in` is [outer][cells][inner] flags, `out` gets
 * [outer][n][inner] with out[o][v][w] = OR over k in K(v) of in[o][k][w]. */
static void range_or_pass(const uint8_t *in, uint8_t *out, size_t outer, size_t cells, size_t n,
                          size_t inner, const cover_runs *runs, uint16_t *prefix)
{
    size_t o, b, k, v, w, r;
    for (o = 0; o < outer; o++)
        for (b = 0; b < inner; b += INDEX_BLOCK) {
            size_t width = inner - b < INDEX_BLOCK ? inner - b : INDEX_BLOCK;
            const uint8_t *src = in + o * cells * inner + b;
            uint8_t *dst = out + o * n * inner + b;
            for (w = 0; w < width; w++) prefix[w] = 0;
            for (k = 0; k < cells; k++) {
                const uint16_t *p0 = prefix + k * width;
                uint16_t *p1 = prefix + (k + 1) * width;
                const uint8_t *row = src + k * inner;
                if (width == INDEX_BLOCK) add_flags(p1, p0, row, INDEX_BLOCK);
                else add_flags(p1, p0, row, width);
            }
            for (v = 0; v < n; v++) {
                uint8_t *row = dst + v * inner;
                for (w = 0; w < width; w++) row[w] = 0;
                for (r = runs->first[v]; r < runs->first[v + 1]; r++) {
                    const uint16_t *pb = prefix + (size_t)runs->begin[r] * width;
                    const uint16_t *pe = prefix + (size_t)runs->end[r] * width;
                    if (width == INDEX_BLOCK) or_range(row, pe, pb, INDEX_BLOCK);
                    else or_range(row, pe, pb, width);
                }
            }
        }
}

/* One separable pass of the guard. `in` and `out` are [outer][n][inner]
 * levels; out[v] = the largest l <= in[v] such that every u on this axis
 * with |u - v| <= radius[l] has in[u] >= l. Applied along x, y, z in turn
 * this gives the largest l whose Chebyshev ball of radius[l] around the
 * voxel holds only levels >= l (the condition is monotone in l because the
 * radius grows with l, so the passes compose). */
static void guard_pass(const uint8_t *in, uint8_t *out, size_t outer, size_t n, size_t inner,
                       const int64_t radius[WCAST_LEVEL_COUNT], uint16_t *prefix)
{
    size_t o, b, v, w;
    for (o = 0; o < outer; o++)
        for (b = 0; b < inner; b += INDEX_BLOCK) {
            size_t width = inner - b < INDEX_BLOCK ? inner - b : INDEX_BLOCK;
            const uint8_t *src = in + o * n * inner + b;
            uint8_t *dst = out + o * n * inner + b;
            uint32_t l, top = 0;
            for (v = 0; v < n; v++) {
                const uint8_t *row = src + v * inner;
                uint8_t *orow = dst + v * inner;
                for (w = 0; w < width; w++) {
                    orow[w] = 0;
                    if (row[w] > top) top = row[w];
                }
            }
            for (l = 1; l <= top; l++) {
                int64_t rad = radius[l];
                /* prefix[v][w]: voxels below v (on this line) with level < l */
                for (w = 0; w < width; w++) prefix[w] = 0;
                if (width == 1) {
                    for (v = 0; v < n; v++) prefix[v + 1] = (uint16_t)(prefix[v] + (src[v * inner] < l));
                } else {
                    for (v = 0; v < n; v++) {
                        const uint8_t *row = src + v * inner;
                        const uint16_t *p0 = prefix + v * width;
                        uint16_t *p1 = prefix + (v + 1) * width;
                        if (width == INDEX_BLOCK) add_below(p1, p0, row, (uint8_t)l, INDEX_BLOCK);
                        else add_below(p1, p0, row, (uint8_t)l, width);
                    }
                }
                for (v = 0; v < n; v++) {
                    int64_t lo = (int64_t)v - rad, hi = (int64_t)v + rad + 1;
                    const uint16_t *pl = prefix + (size_t)(lo < 0 ? 0 : lo) * width;
                    const uint16_t *ph = prefix + (size_t)(hi > (int64_t)n ? (int64_t)n : hi) * width;
                    uint8_t *orow = dst + v * inner;
                    if (width == 1) { /* x pass: no inner loop to set up */
                        if (ph[0] == pl[0]) orow[0] = (uint8_t)l;
                        continue;
                    }
                    if (width == INDEX_BLOCK) set_if_clear(orow, ph, pl, (uint8_t)l, INDEX_BLOCK);
                    else set_if_clear(orow, ph, pl, (uint8_t)l, width);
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
    uint8_t *levels = NULL, *rough = NULL, *pass1 = NULL, *pass2 = NULL, *fail = NULL;
    uint8_t *transposed = NULL; /* two n0 x n1 slices for the guard's x pass */
    uint16_t *prefix = NULL; /* counts <= WCAST_MAX_DIM fit in 16 bits */
    cover_runs runs[3];
    size_t voxels, n0, n1, n2, i, prefix_rows;
    uint32_t top, j, steps, done = 0;
    double threshold;
    int a;

    memset(runs, 0, sizeof runs);
    if (out) *out = NULL;
    if (!analysis || !opts || !out)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_index_create: %s is NULL",
                           !analysis ? "analysis" : !opts ? "opts" : "out");
    if ((st = check_index_options(opts, err)) != WCAST_OK) return st;
    if ((st = wcast__alloc_from(&alloc, opts->allocator, err)) != WCAST_OK) return st;
    if ((st = index_alloc(an->dims, &alloc, &ix, err)) != WCAST_OK) return st;
    voxels = ix->voxels;
    n0 = an->dims[0];
    n1 = an->dims[1];
    n2 = an->dims[2];
    top = an->levels < opts->max_level ? an->levels : opts->max_level;
    threshold = (double)opts->error_bound + an->zero_tolerance;
    steps = top + (opts->guard ? 3 : 0) + 1; /* levels, guard passes, end */

    levels = (uint8_t *)wcast__calloc(&alloc, voxels, 1);
    if (!levels) goto no_memory;
    if (top > 0) {
        /* level-1 sizes bound every later level's */
        const uint32_t *c = an->cell_dims[1];
        size_t tallest = n0 > n1 ? n0 : n1;
        if (n2 > tallest) tallest = n2;
        rough = (uint8_t *)wcast__malloc(&alloc, (size_t)c[0] * c[1] * c[2]);
        fail = (uint8_t *)wcast__malloc(&alloc, voxels);
        if (opts->rule == WCAST_RULE_FULL) {
            pass1 = (uint8_t *)wcast__malloc(&alloc, n0 * c[1] * c[2]);
            pass2 = (uint8_t *)wcast__malloc(&alloc, n0 * n1 * c[2]);
        }
        prefix_rows = tallest + 1;
        prefix = (uint16_t *)wcast__malloc(&alloc, prefix_rows * INDEX_BLOCK * sizeof(uint16_t));
        if (!rough || !fail || !prefix || (opts->rule == WCAST_RULE_FULL && (!pass1 || !pass2)))
            goto no_memory;
    }

    for (j = 1; j <= top; j++) {
        const uint32_t *c = an->cell_dims[j];
        size_t cells = (size_t)c[0] * c[1] * c[2], any_rough = 0, alive = 0;
        const float *cm = an->cell_max[j];
        if (wcast__progress(opts->progress, opts->progress_user, (float)done / (float)steps))
            goto cancelled;
        for (i = 0; i < cells; i++) {
            rough[i] = (uint8_t)!((double)cm[i] <= threshold); /* NaN counts as rough */
            any_rough += rough[i];
        }
        if (!any_rough) {
            memset(fail, 0, voxels);
        } else if (opts->rule == WCAST_RULE_FOOTPRINT) {
            size_t x, y, z, v = 0;
            for (z = 0; z < n2; z++)
                for (y = 0; y < n1; y++) {
                    const uint8_t *row = rough + c[0] * ((y >> j) + c[1] * (z >> j));
                    for (x = 0; x < n0; x++) fail[v++] = row[x >> j];
                }
        } else {
            for (a = 0; a < 3; a++)
                if ((st = cover_runs_build(an, j, a, &alloc, &runs[a], err)) != WCAST_OK) goto fail;
            range_or_pass(rough, pass1, (size_t)c[1] * c[2], c[0], n0, 1, &runs[0], prefix);
            range_or_pass(pass1, pass2, c[2], c[1], n1, n0, &runs[1], prefix);
            range_or_pass(pass2, fail, 1, c[2], n2, n0 * n1, &runs[2], prefix);
            for (a = 0; a < 3; a++) cover_runs_free(&alloc, &runs[a]);
        }
        {
            const uint8_t below = (uint8_t)(j - 1);
            uint8_t any = 0;
            for (i = 0; i + INDEX_BLOCK <= voxels; i += INDEX_BLOCK)
                any |= advance_levels(levels + i, fail + i, below, INDEX_BLOCK);
            any |= advance_levels(levels + i, fail + i, below, voxels - i);
            alive = any;
        }
        done++;
        if (!alive) break; /* nobody reached level j: no higher level can pass */
    }

    if (opts->guard && top > 0) {
        int64_t radius[WCAST_LEVEL_COUNT];
        uint8_t *tmp = fail; /* voxels bytes, free now */
        transposed = (uint8_t *)wcast__malloc(&alloc, 2 * n0 * n1);
        if (!transposed) goto no_memory;
        for (j = 0; j < WCAST_LEVEL_COUNT; j++)
            radius[j] = (int64_t)ceil(ldexp((double)opts->guard_step_voxels, (int)j)) + 1;
        if (wcast__progress(opts->progress, opts->progress_user, (float)(top + 1) / (float)steps))
            goto cancelled;
        /* x pass: per z slice, transposed so the pass runs along rows of
         * y and its inner loops are contiguous (as for y and z) */
        for (i = 0; i < n2; i++) {
            const uint8_t *slice = levels + i * n0 * n1;
            uint8_t *slice_out = tmp + i * n0 * n1;
            size_t x, y;
            for (y = 0; y < n1; y++)
                for (x = 0; x < n0; x++) transposed[x * n1 + y] = slice[y * n0 + x];
            guard_pass(transposed, transposed + n0 * n1, 1, n0, n1, radius, prefix);
            for (y = 0; y < n1; y++)
                for (x = 0; x < n0; x++) slice_out[y * n0 + x] = transposed[n0 * n1 + x * n1 + y];
        }
        if (wcast__progress(opts->progress, opts->progress_user, (float)(top + 2) / (float)steps))
            goto cancelled;
        guard_pass(tmp, levels, n2, n1, n0, radius, prefix);
        if (wcast__progress(opts->progress, opts->progress_user, (float)(top + 3) / (float)steps))
            goto cancelled;
        guard_pass(levels, tmp, 1, n2, n0 * n1, radius, prefix);
        memcpy(levels, tmp, voxels);
    }

    index_pack(ix, levels);
    ix->wavelet = an->wavelet;
    ix->rule = opts->rule;
    ix->guard = opts->guard;
    ix->error_bound = opts->error_bound;
    ix->guard_step_voxels = opts->guard_step_voxels;
    ix->volume_fingerprint = an->volume_fingerprint;
    wcast__free(&alloc, levels);
    wcast__free(&alloc, rough);
    wcast__free(&alloc, pass1);
    wcast__free(&alloc, pass2);
    wcast__free(&alloc, fail);
    wcast__free(&alloc, prefix);
    wcast__free(&alloc, transposed);
    if (wcast__progress(opts->progress, opts->progress_user, 1.0f)) {
        wcast_index_destroy(ix);
        return wcast__fail(err, WCAST_ERR_CANCELLED, "index build cancelled by the progress callback");
    }
    *out = ix;
    return wcast__ok(err);

no_memory:
    st = wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory building the index of %ux%ux%u",
                     (unsigned)an->dims[0], (unsigned)an->dims[1], (unsigned)an->dims[2]);
    goto fail;
cancelled:
    st = wcast__fail(err, WCAST_ERR_CANCELLED, "index build cancelled by the progress callback");
fail:
    for (a = 0; a < 3; a++) cover_runs_free(&alloc, &runs[a]);
    wcast__free(&alloc, levels);
    wcast__free(&alloc, rough);
    wcast__free(&alloc, pass1);
    wcast__free(&alloc, pass2);
    wcast__free(&alloc, fail);
    wcast__free(&alloc, prefix);
    wcast__free(&alloc, transposed);
    wcast_index_destroy(ix);
    return st;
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
    char *tmp = NULL;
    size_t tmp_size;
    FILE *f = NULL;
    uint64_t sum;
    int saved_errno = 0;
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

    /* path + ".tmp." + pid, in the same directory so rename() is atomic */
    tmp_size = strlen(path) + 32;
    tmp = (char *)wcast__malloc(&index->alloc, tmp_size);
    if (!tmp) return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for a file name");
    snprintf(tmp, tmp_size, "%s.tmp.%ld", path, (long)getpid());
    f = fopen(tmp, "wb");
    if (!f) {
        saved_errno = errno;
        wcast__fail(err, WCAST_ERR_IO, "cannot create %s: %s", tmp, strerror(saved_errno));
        wcast__free(&index->alloc, tmp);
        return WCAST_ERR_IO;
    }
    if (fwrite(header, 1, sizeof header, f) != sizeof header ||
        fwrite(index->packed, 1, index->packed_bytes, f) != index->packed_bytes ||
        fwrite(tail, 1, sizeof tail, f) != sizeof tail) {
        saved_errno = errno;
        step = "write";
    } else if (fflush(f) != 0 || fsync(fileno(f)) != 0) {
        saved_errno = errno;
        step = "flush";
    }
    if (fclose(f) != 0 && !step[0]) {
        saved_errno = errno;
        step = "close";
    }
    if (!step[0] && rename(tmp, path) != 0) {
        saved_errno = errno;
        step = "rename";
    }
    if (step[0]) {
        remove(tmp);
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
    if ((st = index_alloc(dims, &alloc, &ix, err)) != WCAST_OK) goto fail;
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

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
        wcast__free(alloc, ix);
        return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for %zu bytes of index",
                           ix->packed_bytes);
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

/* One separable OR pass. `in` is [outer][cells][inner] flags, `out` gets
 * [outer][n][inner] with out[o][v][w] = OR over k in K(v) of in[o][k][w]. */
static void range_or_pass(const uint8_t *in, uint8_t *out, size_t outer, size_t cells, size_t n,
                          size_t inner, const cover_runs *runs, uint32_t *prefix)
{
    size_t o, b, k, v, w, r;
    for (o = 0; o < outer; o++)
        for (b = 0; b < inner; b += INDEX_BLOCK) {
            size_t width = inner - b < INDEX_BLOCK ? inner - b : INDEX_BLOCK;
            const uint8_t *src = in + o * cells * inner + b;
            uint8_t *dst = out + o * n * inner + b;
            for (w = 0; w < width; w++) prefix[w] = 0;
            for (k = 0; k < cells; k++) {
                const uint32_t *p0 = prefix + k * width;
                uint32_t *p1 = prefix + (k + 1) * width;
                const uint8_t *row = src + k * inner;
                for (w = 0; w < width; w++) p1[w] = p0[w] + row[w];
            }
            for (v = 0; v < n; v++) {
                uint8_t *row = dst + v * inner;
                for (w = 0; w < width; w++) row[w] = 0;
                for (r = runs->first[v]; r < runs->first[v + 1]; r++) {
                    const uint32_t *pb = prefix + (size_t)runs->begin[r] * width;
                    const uint32_t *pe = prefix + (size_t)runs->end[r] * width;
                    for (w = 0; w < width; w++) row[w] |= (uint8_t)(pe[w] != pb[w]);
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
                       const int64_t radius[WCAST_LEVEL_COUNT], uint32_t *prefix)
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
                for (v = 0; v < n; v++) {
                    const uint8_t *row = src + v * inner;
                    const uint32_t *p0 = prefix + v * width;
                    uint32_t *p1 = prefix + (v + 1) * width;
                    for (w = 0; w < width; w++) p1[w] = p0[w] + (row[w] < l);
                }
                for (v = 0; v < n; v++) {
                    int64_t lo = (int64_t)v - rad, hi = (int64_t)v + rad + 1;
                    const uint32_t *pl = prefix + (size_t)(lo < 0 ? 0 : lo) * width;
                    const uint32_t *ph = prefix + (size_t)(hi > (int64_t)n ? (int64_t)n : hi) * width;
                    uint8_t *orow = dst + v * inner;
                    for (w = 0; w < width; w++)
                        if (ph[w] == pl[w]) orow[w] = (uint8_t)l;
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
    uint32_t *prefix = NULL;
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
    steps = top + (opts->guard ? top : 0) + 1;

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
        prefix = (uint32_t *)wcast__malloc(&alloc, prefix_rows * INDEX_BLOCK * sizeof(uint32_t));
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
            rough[i] = (uint8_t)((double)cm[i] > threshold);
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
        for (i = 0; i < voxels; i++)
            if (levels[i] == j - 1 && !fail[i]) {
                levels[i] = (uint8_t)j;
                alive++;
            }
        done++;
        if (!alive) break; /* nobody reached level j: no higher level can pass */
    }

    if (opts->guard && top > 0) {
        int64_t radius[WCAST_LEVEL_COUNT];
        uint8_t *tmp = fail; /* voxels bytes, free now */
        for (j = 0; j < WCAST_LEVEL_COUNT; j++)
            radius[j] = (int64_t)ceil(ldexp((double)opts->guard_step_voxels, (int)j)) + 1;
        if (wcast__progress(opts->progress, opts->progress_user, (float)(top + 1) / (float)steps))
            goto cancelled;
        guard_pass(levels, tmp, n1 * n2, n0, 1, radius, prefix);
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
    wcast_index_destroy(ix);
    return st;
}

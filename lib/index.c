/*
 * index.c -- the index volume: one 4-bit level per voxel, nibble-packed.
 * Built from an analysis and an error bound E (rules full / footprint,
 * optional guard), saved to and loaded from a small versioned file.
 */
#include "internal.h"

#include <string.h>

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

/* TODO(index build, save, load): wcast_index_create, wcast_index_save,
 * wcast_index_load are written in this file by the analysis/index work. */

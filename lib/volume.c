/*
 * volume.c -- the scalar volume: validated dims, spacing and samples,
 * copied or borrowed, with its value range and fingerprint.
 */
#include "internal.h"

#include <math.h>
#include <string.h>

void wcast_volume_desc_init(wcast_volume_desc *desc)
{
    if (!desc) return;
    memset(desc, 0, sizeof *desc);
    desc->struct_size = (uint32_t)sizeof *desc;
    desc->sample_type = WCAST_SAMPLE_UINT8;
    desc->spacing[0] = desc->spacing[1] = desc->spacing[2] = 1.0f;
    desc->ownership = WCAST_COPY;
}

void wcast_volume_info_init(wcast_volume_info *info)
{
    if (!info) return;
    memset(info, 0, sizeof *info);
    info->struct_size = (uint32_t)sizeof *info;
}

static size_t sample_size(uint32_t type)
{
    switch (type) {
    case WCAST_SAMPLE_UINT8: return 1;
    case WCAST_SAMPLE_INT16: return 2;
    case WCAST_SAMPLE_UINT16: return 2;
    case WCAST_SAMPLE_FLOAT32: return 4;
    default: return 0;
    }
}

double wcast__volume_value(const wcast_volume *v, size_t i)
{
    switch (v->sample_type) {
    case WCAST_SAMPLE_UINT8: return ((const uint8_t *)v->samples)[i];
    case WCAST_SAMPLE_INT16: return ((const int16_t *)v->samples)[i];
    case WCAST_SAMPLE_UINT16: return ((const uint16_t *)v->samples)[i];
    default: return ((const float *)v->samples)[i];
    }
}

void wcast__volume_to_float(const wcast_volume *v, size_t first, size_t count, float *out)
{
    size_t i;
    switch (v->sample_type) {
    case WCAST_SAMPLE_UINT8: {
        const uint8_t *s = (const uint8_t *)v->samples + first;
        for (i = 0; i < count; i++) out[i] = (float)s[i];
        break;
    }
    case WCAST_SAMPLE_INT16: {
        const int16_t *s = (const int16_t *)v->samples + first;
        for (i = 0; i < count; i++) out[i] = (float)s[i];
        break;
    }
    case WCAST_SAMPLE_UINT16: {
        const uint16_t *s = (const uint16_t *)v->samples + first;
        for (i = 0; i < count; i++) out[i] = (float)s[i];
        break;
    }
    default:
        memcpy(out, (const float *)v->samples + first, count * sizeof(float));
        break;
    }
}

/* The typed loop of wcast__volume_box_range. */
#define BOX_RANGE_LOOP(TYPE)                                                               \
    do {                                                                                   \
        const TYPE *s_ = (const TYPE *)v->samples;                                         \
        TYPE lo_ = s_[lo[0] + sy * lo[1] + sz * lo[2]], hi_ = lo_;                          \
        for (z = lo[2]; z <= hi[2]; z++)                                                   \
            for (y = lo[1]; y <= hi[1]; y++) {                                             \
                const TYPE *row_ = s_ + sy * y + sz * z;                                   \
                for (x = lo[0]; x <= hi[0]; x++) {                                         \
                    if (row_[x] < lo_) lo_ = row_[x];                                      \
                    if (row_[x] > hi_) hi_ = row_[x];                                      \
                }                                                                          \
            }                                                                              \
        if ((double)lo_ < *mn) *mn = (double)lo_;                                          \
        if ((double)hi_ > *mx) *mx = (double)hi_;                                          \
    } while (0)

void wcast__volume_box_range(const wcast_volume *v, const uint32_t lo[3], const uint32_t hi[3],
                             double *mn, double *mx)
{
    const size_t sy = v->dims[0], sz = (size_t)v->dims[0] * v->dims[1];
    uint32_t x, y, z;
    switch (v->sample_type) {
    case WCAST_SAMPLE_UINT8: BOX_RANGE_LOOP(uint8_t); break;
    case WCAST_SAMPLE_INT16: BOX_RANGE_LOOP(int16_t); break;
    case WCAST_SAMPLE_UINT16: BOX_RANGE_LOOP(uint16_t); break;
    default: BOX_RANGE_LOOP(float); break;
    }
}

/* Range scan; for float data also the finiteness check. Returns the index
 * of the first non-finite sample, or voxels if all are finite. */
static size_t scan_range(const wcast_volume *v, double *lo, double *hi)
{
    size_t i, n = v->voxels;
    double mn, mx;
    if (v->sample_type == WCAST_SAMPLE_FLOAT32) {
        const float *s = (const float *)v->samples;
        float fmn = s[0], fmx = s[0];
        for (i = 0; i < n; i++) {
            float x = s[i];
            if (!(x - x == 0.0f)) return i; /* NaN or +-Inf */
            if (x < fmn) fmn = x;
            if (x > fmx) fmx = x;
        }
        *lo = fmn;
        *hi = fmx;
        return n;
    }
    {
        const uint32_t first[3] = {0, 0, 0};
        const uint32_t last[3] = {v->dims[0] - 1, v->dims[1] - 1, v->dims[2] - 1};
        mn = HUGE_VAL;
        mx = -HUGE_VAL;
        wcast__volume_box_range(v, first, last, &mn, &mx);
    }
    *lo = mn;
    *hi = mx;
    return n;
}

wcast_status wcast_volume_create(const wcast_volume_desc *desc, wcast_volume **out,
                                 wcast_error *err)
{
    wcast__alloc alloc;
    wcast_volume *v;
    size_t voxels, bytes, ssize, bad;
    wcast_status st;
    uint32_t header[4];
    int a;

    if (!out) return wcast__fail(err, WCAST_ERR_NULL, "wcast_volume_create: out is NULL");
    *out = NULL;
    if (!desc) return wcast__fail(err, WCAST_ERR_NULL, "wcast_volume_create: desc is NULL");
    if (!wcast__struct_size_ok(desc->struct_size, (uint32_t)sizeof *desc))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_volume_desc.struct_size is %u, expected %u",
                           (unsigned)desc->struct_size, (unsigned)sizeof *desc);
    ssize = sample_size(desc->sample_type);
    if (!ssize)
        return wcast__fail(err, WCAST_ERR_INVALID, "unknown sample type %u",
                           (unsigned)desc->sample_type);
    for (a = 0; a < 3; a++) {
        if (desc->dims[a] == 0)
            return wcast__fail(err, WCAST_ERR_INVALID, "volume dims %ux%ux%u: zero along axis %d",
                               (unsigned)desc->dims[0], (unsigned)desc->dims[1],
                               (unsigned)desc->dims[2], a);
        if (desc->dims[a] > WCAST_MAX_DIM)
            return wcast__fail(err, WCAST_ERR_TOO_LARGE,
                               "volume dims %ux%ux%u: axis %d exceeds the limit %u",
                               (unsigned)desc->dims[0], (unsigned)desc->dims[1],
                               (unsigned)desc->dims[2], a, (unsigned)WCAST_MAX_DIM);
        if (!(desc->spacing[a] > 0.0f) || !isfinite(desc->spacing[a]))
            return wcast__fail(err, isfinite(desc->spacing[a]) ? WCAST_ERR_INVALID
                                                                : WCAST_ERR_NOT_FINITE,
                               "voxel spacing along axis %d is %g; it must be finite and > 0",
                               a, (double)desc->spacing[a]);
    }
    if (!wcast__mul3_size(desc->dims[0], desc->dims[1], desc->dims[2], &voxels) ||
        !wcast__mul_size(voxels, ssize, &bytes))
        return wcast__fail(err, WCAST_ERR_OVERFLOW, "volume dims %ux%ux%u overflow size_t",
                           (unsigned)desc->dims[0], (unsigned)desc->dims[1],
                           (unsigned)desc->dims[2]);
    if ((unsigned long long)voxels > WCAST_MAX_VOXELS)
        return wcast__fail(err, WCAST_ERR_TOO_LARGE,
                           "volume dims %ux%ux%u: %llu voxels exceed the limit %llu",
                           (unsigned)desc->dims[0], (unsigned)desc->dims[1],
                           (unsigned)desc->dims[2], (unsigned long long)voxels,
                           (unsigned long long)WCAST_MAX_VOXELS);
    if (!desc->samples)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_volume_desc.samples is NULL");
    if (desc->ownership != WCAST_COPY && desc->ownership != WCAST_BORROW)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "ownership %u: expected WCAST_COPY (0) or WCAST_BORROW (1)",
                           (unsigned)desc->ownership);
    if ((st = wcast__alloc_from(&alloc, desc->allocator, err)) != WCAST_OK) return st;

    v = (wcast_volume *)wcast__calloc(&alloc, 1, sizeof *v);
    if (!v) return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the volume");
    v->alloc = alloc;
    v->sample_type = desc->sample_type;
    memcpy(v->dims, desc->dims, sizeof v->dims);
    memcpy(v->spacing, desc->spacing, sizeof v->spacing);
    v->voxels = voxels;
    v->sample_bytes = ssize;
    v->samples = desc->samples;

    bad = scan_range(v, &v->min_value, &v->max_value);
    if (bad != voxels) {
        size_t x = bad % v->dims[0], y = (bad / v->dims[0]) % v->dims[1],
               z = bad / ((size_t)v->dims[0] * v->dims[1]);
        wcast__free(&alloc, v);
        return wcast__fail(err, WCAST_ERR_NOT_FINITE,
                           "float volume holds NaN or infinity at voxel (%zu, %zu, %zu)", x, y,
                           z);
    }
    if (desc->ownership == WCAST_COPY) {
        v->owned = wcast__malloc(&alloc, bytes);
        if (!v->owned) {
            wcast__free(&alloc, v);
            return wcast__fail(err, WCAST_ERR_NO_MEMORY,
                               "out of memory copying %zu bytes of samples", bytes);
        }
        memcpy(v->owned, desc->samples, bytes);
        v->samples = v->owned;
    }
    header[0] = v->sample_type;
    header[1] = v->dims[0];
    header[2] = v->dims[1];
    header[3] = v->dims[2];
    v->fingerprint = wcast__fnv1a(wcast__fnv1a(WCAST__FNV_OFFSET, header, sizeof header),
                                  v->samples, bytes);
    *out = v;
    return wcast__ok(err);
}

void wcast_volume_destroy(wcast_volume *volume)
{
    wcast__alloc alloc;
    if (!volume) return;
    alloc = volume->alloc;
    wcast__free(&alloc, volume->owned);
    wcast__free(&alloc, volume);
}

wcast_status wcast_volume_get_info(const wcast_volume *volume, wcast_volume_info *info,
                                   wcast_error *err)
{
    if (!volume || !info)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_volume_get_info: %s is NULL",
                           volume ? "info" : "volume");
    if (!wcast__struct_size_ok(info->struct_size, (uint32_t)sizeof *info))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_volume_info.struct_size is %u, expected %u",
                           (unsigned)info->struct_size, (unsigned)sizeof *info);
    info->sample_type = volume->sample_type;
    memcpy(info->dims, volume->dims, sizeof info->dims);
    memcpy(info->spacing, volume->spacing, sizeof info->spacing);
    info->min_value = volume->min_value;
    info->max_value = volume->max_value;
    info->fingerprint = volume->fingerprint;
    return wcast__ok(err);
}

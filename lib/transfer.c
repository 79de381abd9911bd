/*
 * transfer.c -- the transfer function: validated RGBA control points,
 * sampled into one opacity-corrected table per step level so the ray loop
 * looks colours up instead of calling pow().
 */
#include "internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

static int in_unit(float x) { return x >= 0.0f && x <= 1.0f; }

wcast_status wcast__tf_validate(const wcast_tf_point *points, uint32_t count, wcast_error *err)
{
    uint32_t i;
    if (!points) return wcast__fail(err, WCAST_ERR_NULL, "transfer function: tf_points is NULL");
    if (count < 1 || count > WCAST_MAX_TF_POINTS)
        return wcast__fail(err, count ? WCAST_ERR_TOO_LARGE : WCAST_ERR_INVALID,
                           "transfer function: %u control points; 1..%u are allowed",
                           (unsigned)count, (unsigned)WCAST_MAX_TF_POINTS);
    for (i = 0; i < count; i++) {
        const wcast_tf_point *p = &points[i];
        if (!isfinite(p->value) || !isfinite(p->r) || !isfinite(p->g) || !isfinite(p->b) ||
            !isfinite(p->opacity))
            return wcast__fail(err, WCAST_ERR_NOT_FINITE,
                               "transfer function: point %u has a NaN or infinite field",
                               (unsigned)i);
        if (!in_unit(p->r) || !in_unit(p->g) || !in_unit(p->b) || !in_unit(p->opacity))
            return wcast__fail(err, WCAST_ERR_INVALID,
                               "transfer function: point %u has colour (%g, %g, %g) opacity %g;"
                               " each must be in [0, 1]",
                               (unsigned)i, (double)p->r, (double)p->g, (double)p->b,
                               (double)p->opacity);
        if (i > 0 && !(p->value > points[i - 1].value))
            return wcast__fail(err, WCAST_ERR_INVALID,
                               "transfer function: point %u value %g does not exceed point %u"
                               " value %g; values must be strictly increasing",
                               (unsigned)i, (double)p->value, (unsigned)(i - 1),
                               (double)points[i - 1].value);
    }
    return WCAST_OK;
}

void wcast__tf_eval(const wcast_tf_point *points, uint32_t count, double value, double rgba[4])
{
    uint32_t lo = 0, hi = count - 1;
    const wcast_tf_point *a, *b;
    double t;
    if (value <= points[0].value) {
        a = b = &points[0];
        t = 0.0;
    } else if (value >= points[count - 1].value) {
        a = b = &points[count - 1];
        t = 0.0;
    } else {
        /* points[lo].value < value < points[hi].value */
        while (hi - lo > 1) {
            uint32_t mid = lo + (hi - lo) / 2;
            if (points[mid].value <= value) lo = mid;
            else hi = mid;
        }
        a = &points[lo];
        b = &points[hi];
        t = (value - a->value) / ((double)b->value - a->value);
    }
    rgba[0] = a->r + t * ((double)b->r - a->r);
    rgba[1] = a->g + t * ((double)b->g - a->g);
    rgba[2] = a->b + t * ((double)b->b - a->b);
    rgba[3] = a->opacity + t * ((double)b->opacity - a->opacity);
}

wcast_status wcast__tf_tables_build(const wcast_tf_point *points, uint32_t count,
                                    double value_min, double value_max, double step_world,
                                    double unit_distance, uint32_t levels,
                                    const wcast__alloc *alloc, wcast__tf_tables *out,
                                    wcast_error *err)
{
    const uint32_t n = WCAST__TF_ENTRIES;
    size_t floats;
    float *rgba;
    uint32_t *prefix;
    uint32_t e, l;
    double range = value_max - value_min;

    memset(out, 0, sizeof *out);
    if (levels < 1 || levels > WCAST_LEVEL_COUNT)
        return wcast__fail(err, WCAST_ERR_INVALID, "transfer function: %u step levels",
                           (unsigned)levels);
    if (!wcast__mul3_size(levels, n, 4, &floats))
        return wcast__fail(err, WCAST_ERR_OVERFLOW, "transfer-function tables overflow");
    rgba = (float *)wcast__calloc(alloc, floats, sizeof *rgba);
    prefix = (uint32_t *)wcast__calloc(alloc, (size_t)n + 1, sizeof *prefix);
    if (!rgba || !prefix) {
        wcast__free(alloc, rgba);
        wcast__free(alloc, prefix);
        return wcast__fail(err, WCAST_ERR_NO_MEMORY,
                           "out of memory for the transfer-function tables");
    }
    out->entries = n;
    out->levels = levels;
    out->visible_first = (int32_t)n;
    out->visible_last = -1;
    out->value_min = (float)value_min;
    {
        /* A range too small for a float scale (float data closer than about
         * 1e-35 to constant) maps every value to the first entry, as a
         * constant volume does: an infinite scale made the entries NaN. */
        double scale = range > 0.0 ? (n - 1) / range : 0.0;
        if (!(scale <= FLT_MAX) || !(fabs(value_min * (double)(float)scale) <= 0.5 * FLT_MAX))
            scale = 0.0;
        out->value_scale = (float)scale;
    }
    out->value_offset = (float)(0.5 - value_min * (double)out->value_scale);

    prefix[0] = 0;
    for (e = 0; e < n; e++) {
        double value = range > 0.0 ? value_min + range * e / (n - 1) : value_min;
        double c[4];
        int visible = 0;
        wcast__tf_eval(points, count, value, c);
        for (l = 0; l < levels; l++) {
            /* Opacity of a slab 2^l * d thick, from the opacity per unit. */
            double exponent = ldexp(step_world / unit_distance, (int)l);
            double alpha = 1.0 - pow(1.0 - c[3], exponent);
            float *dst = rgba + ((size_t)l * n + e) * 4;
            if (alpha < 0.0) alpha = 0.0;
            if (alpha > 1.0) alpha = 1.0;
            dst[0] = (float)(c[0] * alpha);
            dst[1] = (float)(c[1] * alpha);
            dst[2] = (float)(c[2] * alpha);
            dst[3] = (float)alpha;
            /* A sample contributes nothing exactly when all four are 0. */
            if (dst[0] != 0.0f || dst[1] != 0.0f || dst[2] != 0.0f || dst[3] != 0.0f)
                visible = 1;
        }
        prefix[e + 1] = prefix[e] + (uint32_t)visible;
        if (visible) {
            if (out->visible_first == (int32_t)n) out->visible_first = (int32_t)e;
            out->visible_last = (int32_t)e;
        }
    }
    out->rgba = rgba;
    out->visible_prefix = prefix;
    return WCAST_OK;
}

void wcast__tf_tables_free(const wcast__alloc *alloc, wcast__tf_tables *tables)
{
    if (!tables) return;
    wcast__free(alloc, tables->rgba);
    wcast__free(alloc, tables->visible_prefix);
    tables->rgba = NULL;
    tables->visible_prefix = NULL;
}

int wcast__tf_range_visible(const wcast__tf_tables *t, int64_t first, int64_t last)
{
    int64_t top = (int64_t)t->entries - 1;
    if (first < 0) first = 0;
    if (last > top) last = top;
    if (first > last) return 0;
    return t->visible_prefix[last + 1] != t->visible_prefix[first];
}

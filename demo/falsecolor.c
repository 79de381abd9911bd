/*
 * falsecolor.c -- diagnostic pictures (see falsecolor.h).
 */
#include "falsecolor.h"

#include <stdlib.h>
#include <string.h>

static const float ramp_stops[5][3] = {
    {0.05f, 0.05f, 0.35f}, /* dark blue */
    {0.10f, 0.45f, 0.95f}, /* blue */
    {0.10f, 0.80f, 0.30f}, /* green */
    {1.00f, 0.85f, 0.10f}, /* yellow */
    {0.90f, 0.10f, 0.05f}, /* red */
};

void falsecolor_ramp(float t, uint8_t rgb[3])
{
    float x;
    int seg, c;
    if (!(t > 0.0f)) t = 0.0f; /* also NaN */
    if (t > 1.0f) t = 1.0f;
    x = t * 4.0f;
    seg = (int)x;
    if (seg > 3) seg = 3;
    x -= (float)seg;
    for (c = 0; c < 3; c++) {
        float v = ramp_stops[seg][c] + (ramp_stops[seg + 1][c] - ramp_stops[seg][c]) * x;
        rgb[c] = (uint8_t)(v * 255.0f + 0.5f);
    }
}

uint32_t falsecolor_legend_height(uint32_t h)
{
    uint32_t l = h / 12;
    return l < 8 ? 8 : l;
}

static uint8_t *alloc_rgb(uint32_t w, uint32_t h, uint32_t *out_h)
{
    uint32_t total = h + falsecolor_legend_height(h);
    uint8_t *img = malloc((size_t)w * total * 3);
    if (img) memset(img, 0, (size_t)w * total * 3);
    *out_h = total;
    return img;
}

uint8_t *falsecolor_levels(const float *mean_level, const uint32_t *samples, uint32_t w,
                           uint32_t h, uint32_t level_scale, uint32_t *out_h)
{
    uint8_t *img = alloc_rgb(w, h, out_h);
    uint32_t x, y, blocks = level_scale + 1;
    size_t i;
    if (!img) return NULL;
    if (level_scale == 0) level_scale = 1;
    for (i = 0; i < (size_t)w * h; i++) {
        uint8_t *p = img + 3 * i;
        if (samples[i] == 0) {
            p[0] = p[1] = p[2] = 40;
        } else {
            falsecolor_ramp(mean_level[i] / (float)level_scale, p);
        }
    }
    for (y = h + 1; y < *out_h; y++)
        for (x = 0; x < w; x++) {
            uint32_t b = (uint32_t)((uint64_t)x * blocks / w);
            uint8_t *p = img + 3 * ((size_t)y * w + x);
            /* a black line between blocks */
            if (x > 0 && (uint32_t)((uint64_t)(x - 1) * blocks / w) != b) continue;
            falsecolor_ramp((float)b / (float)level_scale, p);
        }
    return img;
}

uint8_t *falsecolor_samples(const uint32_t *samples, uint32_t w, uint32_t h,
                            uint32_t *max_out, uint32_t *out_h)
{
    uint8_t *img = alloc_rgb(w, h, out_h);
    uint32_t max = 1, x, y;
    size_t i;
    if (!img) return NULL;
    for (i = 0; i < (size_t)w * h; i++)
        if (samples[i] > max) max = samples[i];
    for (i = 0; i < (size_t)w * h; i++)
        falsecolor_ramp((float)samples[i] / (float)max, img + 3 * i);
    for (y = h + 1; y < *out_h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = img + 3 * ((size_t)y * w + x);
            int k, tick = 0;
            for (k = 0; k <= 4; k++) /* black ticks (upper half) at 0, 1/4, 1/2, 3/4, max */
                tick |= x == (uint32_t)(((uint64_t)k * (w - 1) + 2) / 4);
            if (tick && y < h + 1 + (*out_h - h) / 2) continue;
            falsecolor_ramp(w > 1 ? (float)x / (float)(w - 1) : 0.0f, p);
        }
    *max_out = max;
    return img;
}

uint8_t *falsecolor_difference(const uint8_t *a, const uint8_t *b, uint32_t w, uint32_t h,
                               uint32_t gain, uint32_t *max_diff)
{
    uint8_t *img = malloc((size_t)w * h * 3);
    uint32_t m = 0;
    size_t i;
    int c;
    if (!img) return NULL;
    for (i = 0; i < (size_t)w * h; i++)
        for (c = 0; c < 3; c++) {
            int d = (int)a[4 * i + c] - (int)b[4 * i + c];
            uint32_t v = (uint32_t)(d < 0 ? -d : d);
            if (v > m) m = v;
            v *= gain;
            img[3 * i + c] = (uint8_t)(v > 255 ? 255 : v);
        }
    *max_diff = m;
    return img;
}

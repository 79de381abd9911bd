/*
 * falsecolor.h -- the diagnostic pictures of wavecast-render and -view.
 *
 * One colour ramp for both: dark blue (0) - blue - green - yellow - red (1).
 * Each picture is RGB8, width w, with a legend strip of
 * falsecolor_legend_height(h) rows added below the h image rows.
 */
#ifndef WAVECAST_DEMO_FALSECOLOR_H
#define WAVECAST_DEMO_FALSECOLOR_H

#include <stdint.h>

/* The ramp at t in [0, 1] (clamped), into rgb[3]. */
void falsecolor_ramp(float t, uint8_t rgb[3]);

uint32_t falsecolor_legend_height(uint32_t h);

/* Mean index level per pixel over levels 0..level_scale; pixels whose ray
 * took no samples (samples[i] == 0) are dark gray. The legend has one
 * block per level 0..level_scale. Returns malloc'ed w x *out_h RGB, or
 * NULL when out of memory. */
uint8_t *falsecolor_levels(const float *mean_level, const uint32_t *samples, uint32_t w,
                           uint32_t h, uint32_t level_scale, uint32_t *out_h);

/* Samples per pixel over 0..max (the frame's maximum, at least 1, stored
 * in *max_out). The legend is the continuous ramp with black ticks at 0,
 * 1/4, 1/2, 3/4 and 1. */
uint8_t *falsecolor_samples(const uint32_t *samples, uint32_t w, uint32_t h,
                            uint32_t *max_out, uint32_t *out_h);

/* RGB8 |a - b| * gain per channel of two RGBA8 images (alpha ignored),
 * into a malloc'ed w x h RGB buffer; *max_diff gets the largest channel
 * difference before the gain. */
uint8_t *falsecolor_difference(const uint8_t *a, const uint8_t *b, uint32_t w, uint32_t h,
                               uint32_t gain, uint32_t *max_diff);

#endif

/*
 * font.h -- a tiny 5x7 bitmap font for labelling contact sheets (the demo's and
 * the paper benchmark's):
 * digits, capital letters (lower case is drawn as capitals) and the
 * punctuation the labels use. Unknown characters draw as a hollow box.
 */
#ifndef WAVECAST_DEMO_FONT_H
#define WAVECAST_DEMO_FONT_H

#include <stdint.h>

#define DEMO_FONT_W 5
#define DEMO_FONT_H 7
#define DEMO_FONT_ADVANCE 6 /* glyph width plus one column of space */

/* Draws `text` into an RGB image (w x h, rows tightly packed) with its top
 * left corner at (x, y), each font pixel as a scale x scale block of
 * `color`. Pixels outside the image are clipped. */
void demo_font_draw(uint8_t *rgb, uint32_t w, uint32_t h, int x, int y, const char *text,
                     int scale, const uint8_t color[3]);

/* Width in pixels that demo_font_draw uses for `text` at `scale`. */
int demo_font_width(const char *text, int scale);

#endif

/*
 * bench_png.h -- a minimal PNG writer for the benchmark's contact sheet, so
 * bench/ needs neither libpng nor the demo's code: 8-bit RGB, no filters,
 * one zlib stream in one IDAT chunk (zlib does the deflate and the CRCs).
 */
#ifndef WAVECAST_BENCH_PNG_H
#define WAVECAST_BENCH_PNG_H

#include <stddef.h>
#include <stdint.h>

/* Writes w x h RGB pixels (3 bytes each, rows tightly packed, row 0 at the
 * top) to `path`, through a temporary file beside it that is renamed over
 * `path` only when complete. Returns 0, or -1 with a reason in msg. */
int bench_png_write_rgb(const char *path, const uint8_t *rgb, uint32_t w, uint32_t h,
                        char *msg, size_t msg_size);

#endif

/*
 * png_io.h -- PNG files for the demo programs, through libpng's simplified
 * API (png_image), which keeps libpng's setjmp/longjmp error handling
 * inside libpng and hands errors back as png_image.message.
 */
#ifndef WAVECAST_DEMO_PNG_IO_H
#define WAVECAST_DEMO_PNG_IO_H

#include <stddef.h>
#include <stdint.h>

/* Writes w x h pixels of `channels` bytes (1 gray, 3 RGB, 4 RGBA; 8 bits
 * each), rows `stride` bytes apart, row 0 at the top, to `path`. The bytes
 * go into the file unchanged (no gamma or sRGB conversion). The PNG is
 * written to a temporary file beside `path` and renamed over it only when
 * complete, so a failure leaves no partial file (and an existing `path`
 * untouched); through symbolic links, beside the file they lead to (the
 * links stay). A pipe or character device (/dev/stdout), and "-" for
 * standard output, is written to directly; a directory or a dangling link
 * is refused. Returns 0, or -1
 * with "path: reason" in msg. */
int demo_png_write(const char *path, const uint8_t *pixels, uint32_t w, uint32_t h,
                    size_t stride, int channels, char *msg, size_t msg_size);

/* Checks, before long work, that demo_png_write could create its temporary
 * file beside `path` (creates and removes one; for a pipe or device, that
 * it is writable). Returns 0, or -1 with the same message demo_png_write
 * would give. */
int demo_png_probe(const char *path, char *msg, size_t msg_size);

/* Reads any PNG as 8-bit RGBA, rows tightly packed, row 0 at the top, into
 * a malloc'ed *pixels. Returns 0, or -1 with a message. */
int demo_png_read(const char *path, uint8_t **pixels, uint32_t *w, uint32_t *h, char *msg,
                  size_t msg_size);

#endif

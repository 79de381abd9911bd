/*
 * png_read.c -- demo_png_read (see png_io.h), for the compare tools and tests.
 */
#include "png_io.h"

#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int demo_png_read(const char *path, uint8_t **pixels, uint32_t *w, uint32_t *h, char *msg,
                  size_t msg_size)
{
    png_image image;
    uint8_t *buf;
    size_t size;
    memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path)) {
        snprintf(msg, msg_size, "%s: %s", path, image.message);
        return -1;
    }
    image.format = PNG_FORMAT_RGBA;
    /* Keep the stored 8-bit values: no gamma handling between file and us. */
    image.flags |= PNG_IMAGE_FLAG_COLORSPACE_NOT_sRGB;
    if (image.width > 65536 || image.height > 65536) {
        snprintf(msg, msg_size, "%s: %ux%u is too large", path, image.width, image.height);
        png_image_free(&image);
        return -1;
    }
    size = PNG_IMAGE_SIZE(image);
    buf = malloc(size ? size : 1);
    if (!buf) {
        snprintf(msg, msg_size, "%s: out of memory", path);
        png_image_free(&image);
        return -1;
    }
    if (!png_image_finish_read(&image, NULL, buf, 0, NULL)) {
        snprintf(msg, msg_size, "%s: %s", path, image.message);
        free(buf);
        png_image_free(&image);
        return -1;
    }
    *pixels = buf;
    *w = image.width;
    *h = image.height;
    return 0;
}

/*
 * png_write.c -- demo_png_write (see png_io.h).
 *
 * libpng reports errors by longjmp; its simplified API (png_image_*) does
 * the setjmp itself and returns 0 with image.message set, so no jump ever
 * crosses our frames.
 */
#define _POSIX_C_SOURCE 200809L

#include "png_io.h"

#include <errno.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* path + ".XXXXXX", malloc'ed. */
static char *temp_name(const char *path)
{
    size_t len = strlen(path);
    char *tmp = malloc(len + 8);
    if (!tmp) return NULL;
    memcpy(tmp, path, len);
    memcpy(tmp + len, ".XXXXXX", 8);
    return tmp;
}

/* Creates a temporary file beside `path`; returns its descriptor and sets
 * *tmp (malloc'ed name), or -1 with a message. */
static int create_temp_beside(const char *path, char **tmp, char *msg, size_t msg_size)
{
    int fd;
    *tmp = temp_name(path);
    if (!*tmp) {
        snprintf(msg, msg_size, "%s: out of memory", path);
        return -1;
    }
    fd = mkstemp(*tmp);
    if (fd < 0) {
        snprintf(msg, msg_size, "%s: cannot create a temporary file beside it: %s", path,
                 strerror(errno));
        free(*tmp);
        *tmp = NULL;
    }
    return fd;
}

int demo_png_probe(const char *path, char *msg, size_t msg_size)
{
    char *tmp;
    int fd = create_temp_beside(path, &tmp, msg, msg_size);
    if (fd < 0) return -1;
    close(fd);
    unlink(tmp);
    free(tmp);
    return 0;
}

int demo_png_write(const char *path, const uint8_t *pixels, uint32_t w, uint32_t h,
                    size_t stride, int channels, char *msg, size_t msg_size)
{
    png_image image;
    char *tmp;
    int fd, ok;
    FILE *f;

    if (!path || !pixels || w == 0 || h == 0 || stride < (size_t)w * (size_t)channels ||
        (channels != 1 && channels != 3 && channels != 4) || stride > 0x7fffffff) {
        snprintf(msg, msg_size, "%s: invalid image for PNG writing", path ? path : "(null)");
        return -1;
    }
    fd = create_temp_beside(path, &tmp, msg, msg_size);
    if (fd < 0) return -1;
    (void)fchmod(fd, 0644); /* mkstemp makes it 0600; a picture is for everyone */
    f = fdopen(fd, "wb");
    if (!f) {
        snprintf(msg, msg_size, "%s: %s", path, strerror(errno));
        close(fd);
        unlink(tmp);
        free(tmp);
        return -1;
    }
    memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    image.width = w;
    image.height = h;
    image.format = channels == 4 ? PNG_FORMAT_RGBA
                   : channels == 3 ? PNG_FORMAT_RGB
                                   : PNG_FORMAT_GRAY;
    ok = png_image_write_to_stdio(&image, f, 0, pixels, (png_int_32)stride, NULL);
    if (!ok) {
        snprintf(msg, msg_size, "%s: libpng: %s", path, image.message);
        png_image_free(&image);
        fclose(f);
        unlink(tmp);
        free(tmp);
        return -1;
    }
    if (fflush(f) != 0 || ferror(f)) {
        snprintf(msg, msg_size, "%s: write failed: %s", path, strerror(errno));
        fclose(f);
        unlink(tmp);
        free(tmp);
        return -1;
    }
    if (fclose(f) != 0) {
        snprintf(msg, msg_size, "%s: write failed: %s", path, strerror(errno));
        unlink(tmp);
        free(tmp);
        return -1;
    }
    if (rename(tmp, path) != 0) {
        snprintf(msg, msg_size, "%s: cannot rename the temporary file into place: %s", path,
                 strerror(errno));
        unlink(tmp);
        free(tmp);
        return -1;
    }
    free(tmp);
    return 0;
}

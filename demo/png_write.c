/*
 * png_write.c -- demo_png_write (see png_io.h).
 *
 * libpng reports errors by longjmp; its simplified API (png_image_*) does
 * the setjmp itself and returns 0 with image.message set, so no jump ever
 * crosses our frames.
 */
#define _XOPEN_SOURCE 700 /* realpath */

#include "png_io.h"

#include <errno.h>
#include <fcntl.h>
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

/* Where a PNG for `path` goes. A pipe or character device (/dev/stdout
 * into a pipe or on a terminal) is a stream: written to directly, since
 * renaming a file over it would replace the pipe or device itself (as root,
 * /dev/stdout) and there is no file to leave partial. Anything else is a
 * file, written beside its final path and renamed: through symbolic links
 * the file they lead to, so the links stay. Returns 0 with *file (malloc'ed,
 * NULL for a stream), or -1 with a message. */
static int resolve_target(const char *path, char **file, char *msg, size_t msg_size)
{
    struct stat st;
    *file = NULL;
    if (strcmp(path, "-") == 0) return 0; /* standard output: a stream */
    if (stat(path, &st) == 0) {
        if (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)) return 0;
        if (S_ISDIR(st.st_mode)) {
            snprintf(msg, msg_size, "%s: is a directory", path);
            return -1;
        }
        if (!S_ISREG(st.st_mode)) {
            snprintf(msg, msg_size, "%s: not a regular file, pipe or terminal", path);
            return -1;
        }
        *file = realpath(path, NULL);
        if (!*file) {
            snprintf(msg, msg_size, "%s: cannot resolve the path: %s", path, strerror(errno));
            return -1;
        }
        return 0;
    }
    if (errno == ENOENT && lstat(path, &st) == 0 && S_ISLNK(st.st_mode)) {
        snprintf(msg, msg_size, "%s: a symbolic link to a file that does not exist", path);
        return -1;
    }
    *file = malloc(strlen(path) + 1);
    if (!*file) {
        snprintf(msg, msg_size, "%s: out of memory", path);
        return -1;
    }
    strcpy(*file, path);
    return 0;
}

int demo_png_probe(const char *path, char *msg, size_t msg_size)
{
    char *file, *tmp;
    int fd;
    if (resolve_target(path, &file, msg, msg_size) != 0) return -1;
    if (!file) {
        /* (a stream: opening a pipe would wait for its reader) */
        if (strcmp(path, "-") == 0) {
            int mode = fcntl(STDOUT_FILENO, F_GETFL);
            if (mode < 0 || (mode & O_ACCMODE) == O_RDONLY) {
                snprintf(msg, msg_size, "-: standard output is not open for writing");
                return -1;
            }
            return 0;
        }
        if (access(path, W_OK) != 0) {
            snprintf(msg, msg_size, "%s: %s", path, strerror(errno));
            return -1;
        }
        return 0;
    }
    fd = create_temp_beside(file, &tmp, msg, msg_size);
    free(file);
    if (fd < 0) return -1;
    close(fd);
    unlink(tmp);
    free(tmp);
    return 0;
}

/* The PNG into the open stream f; 0, or -1 with a message. Closes f. */
static int write_png_to(FILE *f, const char *path, const uint8_t *pixels, uint32_t w,
                        uint32_t h, size_t stride, int channels, char *msg, size_t msg_size)
{
    png_image image;
    memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    image.width = w;
    image.height = h;
    image.format = channels == 4 ? PNG_FORMAT_RGBA
                   : channels == 3 ? PNG_FORMAT_RGB
                                   : PNG_FORMAT_GRAY;
    if (!png_image_write_to_stdio(&image, f, 0, pixels, (png_int_32)stride, NULL)) {
        snprintf(msg, msg_size, "%s: libpng: %s", path, image.message);
        png_image_free(&image);
        fclose(f);
        return -1;
    }
    if (fflush(f) != 0 || ferror(f)) {
        snprintf(msg, msg_size, "%s: write failed: %s", path, strerror(errno));
        fclose(f);
        return -1;
    }
    if (fclose(f) != 0) {
        snprintf(msg, msg_size, "%s: write failed: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

int demo_png_write(const char *path, const uint8_t *pixels, uint32_t w, uint32_t h,
                    size_t stride, int channels, char *msg, size_t msg_size)
{
    char *file, *tmp;
    int fd;
    FILE *f;

    if (!path || !pixels || w == 0 || h == 0 || stride < (size_t)w * (size_t)channels ||
        (channels != 1 && channels != 3 && channels != 4) || stride > 0x7fffffff) {
        snprintf(msg, msg_size, "%s: invalid image for PNG writing", path ? path : "(null)");
        return -1;
    }
    if (resolve_target(path, &file, msg, msg_size) != 0) return -1;
    if (!file) {
        /* a stream: no O_CREAT, so a pipe gone meanwhile is not made a file;
         * "-" is standard output (a copy of it, which write_png_to closes) */
        const int to_stdout = strcmp(path, "-") == 0;
        const char *name = to_stdout ? "standard output" : path;
        fd = to_stdout ? dup(STDOUT_FILENO) : open(path, O_WRONLY);
        if (fd < 0 || !(f = fdopen(fd, "wb"))) {
            snprintf(msg, msg_size, "%s: %s", name, strerror(errno));
            if (fd >= 0) close(fd);
            return -1;
        }
        return write_png_to(f, name, pixels, w, h, stride, channels, msg, msg_size);
    }
    fd = create_temp_beside(file, &tmp, msg, msg_size);
    if (fd < 0) {
        /* (the message names the file the links lead to, if any) */
        free(file);
        return -1;
    }
    (void)fchmod(fd, 0644); /* mkstemp makes it 0600; a picture is for everyone */
    f = fdopen(fd, "wb");
    if (!f) {
        snprintf(msg, msg_size, "%s: %s", path, strerror(errno));
        close(fd);
        unlink(tmp);
        free(tmp);
        free(file);
        return -1;
    }
    if (write_png_to(f, path, pixels, w, h, stride, channels, msg, msg_size) != 0) {
        unlink(tmp);
        free(tmp);
        free(file);
        return -1;
    }
    if (rename(tmp, file) != 0) {
        snprintf(msg, msg_size, "%s: cannot rename the temporary file into place: %s", path,
                 strerror(errno));
        unlink(tmp);
        free(tmp);
        free(file);
        return -1;
    }
    free(tmp);
    free(file);
    return 0;
}

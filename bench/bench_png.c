/*
 * bench_png.c -- see bench_png.h. The file layout: the 8-byte signature,
 * then chunks IHDR, IDAT, IEND, each as big-endian length, 4-byte type,
 * data, and a big-endian CRC-32 over type and data.
 */
#define _POSIX_C_SOURCE 200809L
#include "bench_png.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

static void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* One chunk; returns 0 on a write error. */
static int write_chunk(FILE *f, const char type[4], const uint8_t *data, uint32_t len)
{
    uint8_t head[8], tail[4];
    uLong crc = crc32(0L, Z_NULL, 0);
    put_be32(head, len);
    memcpy(head + 4, type, 4);
    crc = crc32(crc, (const Bytef *)type, 4);
    if (len) crc = crc32(crc, data, len);
    put_be32(tail, (uint32_t)crc);
    if (fwrite(head, 1, 8, f) != 8) return 0;
    if (len && fwrite(data, 1, len, f) != len) return 0;
    return fwrite(tail, 1, 4, f) == 4;
}

int bench_png_write_rgb(const char *path, const uint8_t *rgb, uint32_t w, uint32_t h,
                        char *msg, size_t msg_size)
{
    static const uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    uint8_t ihdr[13];
    size_t row_bytes, raw_size, y;
    uLongf packed_size;
    uint8_t *raw = NULL, *packed = NULL;
    char tmp[4096];
    FILE *f = NULL;
    int ok = 0;

    if (w == 0 || h == 0 || w > 65535 || h > 65535) {
        snprintf(msg, msg_size, "%s: bad image size %ux%u", path, (unsigned)w, (unsigned)h);
        return -1;
    }
    if ((size_t)snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid()) >=
        sizeof tmp) {
        snprintf(msg, msg_size, "%s: path too long", path);
        return -1;
    }
    /* Each row is a filter-type byte (0, none) and the pixels. */
    row_bytes = 1 + (size_t)w * 3;
    raw_size = row_bytes * h;
    raw = (uint8_t *)malloc(raw_size);
    packed_size = compressBound((uLong)raw_size);
    packed = (uint8_t *)malloc(packed_size);
    if (!raw || !packed) {
        snprintf(msg, msg_size, "%s: out of memory", path);
        goto done;
    }
    for (y = 0; y < h; y++) {
        raw[y * row_bytes] = 0;
        memcpy(raw + y * row_bytes + 1, rgb + y * (size_t)w * 3, (size_t)w * 3);
    }
    if (compress2(packed, &packed_size, raw, (uLong)raw_size, 9) != Z_OK ||
        packed_size > 0x7fffffffu) {
        snprintf(msg, msg_size, "%s: zlib compression failed", path);
        goto done;
    }
    put_be32(ihdr, w);
    put_be32(ihdr + 4, h);
    ihdr[8] = 8;  /* bits per channel */
    ihdr[9] = 2;  /* colour type: RGB */
    ihdr[10] = 0; /* deflate */
    ihdr[11] = 0; /* adaptive filtering (we use type 0 on every row) */
    ihdr[12] = 0; /* no interlace */
    f = fopen(tmp, "wb");
    if (!f) {
        snprintf(msg, msg_size, "%s: %s", tmp, strerror(errno));
        goto done;
    }
    ok = fwrite(signature, 1, 8, f) == 8 && write_chunk(f, "IHDR", ihdr, 13) &&
         write_chunk(f, "IDAT", packed, (uint32_t)packed_size) &&
         write_chunk(f, "IEND", NULL, 0);
    if (fclose(f) != 0) ok = 0;
    f = NULL;
    if (!ok) {
        snprintf(msg, msg_size, "%s: write failed", tmp);
        remove(tmp);
        goto done;
    }
    if (rename(tmp, path) != 0) {
        snprintf(msg, msg_size, "%s: %s", path, strerror(errno));
        remove(tmp);
        ok = 0;
    }
done:
    free(raw);
    free(packed);
    return ok ? 0 : -1;
}

/*
 * fuzz_readers.c -- the demo's volume readers (raw by name, NRRD, MetaImage,
 * SLC) on hostile files. The first input byte picks the file name (and so
 * the reader); the rest is the file. Promises: success gives exactly
 * dims x type bytes within the caps; failure gives a message and no buffer.
 */
#include "fuzz.h"
#include "volume_io.h"
#include "wavecast.h"

#include <stdio.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const suffixes[] = {"_4x3x2_uint8.raw", "_2x2x2_int16.raw", ".nrrd",
                                           ".nhdr", ".mhd", ".mha", ".slc", ".dat"};
    char msg[512];
    vio_hints hints;
    vio_volume v;
    const char *path;
    int rc;
    size_t want;

    if (size < 1) return 0;
    path = fuzz_temp_file(data + 1, size - 1, suffixes[data[0] % 8u]);
    if (!path) return 0;
    memset(&hints, 0, sizeof hints);
    if (data[0] % 8u == 7u) { /* a raw file with explicit hints */
        hints.dims[0] = 3;
        hints.dims[1] = 2;
        hints.dims[2] = 2;
        hints.type = WCAST_SAMPLE_UINT16;
        hints.endian = VIO_ENDIAN_BIG;
    }
    memset(&v, 0, sizeof v);
    msg[0] = '\0';
    rc = vio_read(path, &hints, &v, msg, sizeof msg);
    remove(path);
    if (rc == 0) {
        want = (size_t)v.dims[0] * v.dims[1] * v.dims[2] * vio_type_size(v.type);
        if (!v.data || v.bytes != want) fuzz_fail("reader: bytes do not match dims x type");
        if (v.dims[0] > WCAST_MAX_DIM || v.dims[1] > WCAST_MAX_DIM || v.dims[2] > WCAST_MAX_DIM)
            fuzz_fail("reader: dims above the cap");
        vio_free(&v);
    } else {
        if (!msg[0]) fuzz_fail("reader failed without a message");
    }
    return 0;
}

/* fuzz_common.c -- temporary files and failure reports for the fuzz targets. */
#define _POSIX_C_SOURCE 200809L
#include "fuzz.h"

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

const char *fuzz_temp_file(const uint8_t *data, size_t size, const char *suffix)
{
    static char path[512];
    const char *dir = getenv("TMPDIR");
    FILE *f;
    snprintf(path, sizeof path, "%s/wcast-fuzz-%ld%s", dir ? dir : "/tmp", (long)getpid(), suffix);
    f = fopen(path, "wb");
    if (!f) return NULL;
    if ((size && fwrite(data, 1, size, f) != size) || fclose(f) != 0) {
        remove(path);
        return NULL;
    }
    return path;
}

void fuzz_fail(const char *what)
{
    fprintf(stderr, "fuzz: broken promise: %s\n", what);
    abort(); /* the fuzzer (or the replay driver) reports the input */
}

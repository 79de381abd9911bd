/*
 * make_index_seeds -- writes the seed corpus of fuzz_index_load
 * (fixtures/fuzz/index_load/): valid index files for the fuzz target's
 * fixed 9x7x5 volume (each wavelet, both rules, guard on and off) and
 * broken ones that must be rejected (truncated, a flipped bit, another
 * volume's index). Run from the repository root:
 *     make build/fuzz/make_index_seeds && build/fuzz/make_index_seeds
 */
#include "wavecast.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static long slurp(const char *path, unsigned char *buf, long cap)
{
    FILE *f = fopen(path, "rb");
    long n;
    if (!f) return -1;
    n = (long)fread(buf, 1, (size_t)cap, f);
    fclose(f);
    return n;
}

static void spit(const char *path, const unsigned char *buf, long n)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(buf, 1, (size_t)n, f) != (size_t)n || fclose(f) != 0) {
        fprintf(stderr, "cannot write %s\n", path);
        exit(1);
    }
}

int main(void)
{
    static uint8_t voxels[9 * 7 * 5], other[9 * 7 * 5];
    static unsigned char buf[1 << 16];
    const char *dir = "fixtures/fuzz/index_load";
    wcast_volume_desc vd;
    wcast_volume *vol = NULL, *vol2 = NULL;
    char path[512];
    uint32_t w, rule, guard;
    size_t i;
    long n;

    for (i = 0; i < sizeof voxels; i++) {
        voxels[i] = (uint8_t)((i * 37u) % 11u * 20u); /* as in fuzz_index_load.c */
        other[i] = (uint8_t)(i % 5u);
    }
    wcast_volume_desc_init(&vd);
    vd.dims[0] = 9;
    vd.dims[1] = 7;
    vd.dims[2] = 5;
    vd.samples = voxels;
    if (wcast_volume_create(&vd, &vol, NULL) != WCAST_OK) return 1;
    vd.samples = other;
    if (wcast_volume_create(&vd, &vol2, NULL) != WCAST_OK) return 1;
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++)
        for (rule = 0; rule <= 1; rule++)
            for (guard = 0; guard <= 1; guard++) {
                wcast_analysis_options ao;
                wcast_index_options io;
                wcast_analysis *an = NULL;
                wcast_index *ix = NULL;
                wcast_error err;
                wcast_error_init(&err);
                wcast_analysis_options_init(&ao);
                ao.wavelet = w;
                wcast_index_options_init(&io);
                io.error_bound = 30.0f;
                io.rule = rule;
                io.guard = guard;
                snprintf(path, sizeof path, "%s/valid_w%u_r%u_g%u.wcidx", dir, (unsigned)w,
                         (unsigned)rule, (unsigned)guard);
                if (wcast_analysis_create(w == WCAST_WAVELET_BL33 && rule ? vol2 : vol, &ao, &an,
                                          &err) ||
                    wcast_index_create(an, &io, &ix, &err) || wcast_index_save(ix, path, &err)) {
                    fprintf(stderr, "%s: %s\n", path, err.message);
                    return 1;
                }
                wcast_index_destroy(ix);
                wcast_analysis_destroy(an);
            }
    /* The BL33/footprint files above belong to the other volume: mismatches. */
    snprintf(path, sizeof path, "%s/valid_w1_r0_g1.wcidx", dir);
    n = slurp(path, buf, (long)sizeof buf);
    if (n <= 0) return 1;
    snprintf(path, sizeof path, "%s/truncated_header.wcidx", dir);
    spit(path, buf, 10);
    snprintf(path, sizeof path, "%s/truncated_payload.wcidx", dir);
    spit(path, buf, n - 5);
    buf[n / 2] ^= 0x10;
    snprintf(path, sizeof path, "%s/flipped_bit.wcidx", dir);
    spit(path, buf, n);
    buf[n / 2] ^= 0x10;
    memcpy(buf, "WCASTIDY", 8);
    snprintf(path, sizeof path, "%s/bad_magic.wcidx", dir);
    spit(path, buf, n);
    wcast_volume_destroy(vol);
    wcast_volume_destroy(vol2);
    printf("wrote seeds to %s\n", dir);
    return 0;
}

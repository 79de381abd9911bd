/*
 * fuzz_index_load.c -- wcast_index_load on hostile files. The input is
 * written to a temporary file and loaded against a fixed 9x7x5 volume.
 * Promises: a documented status; on failure no handle; on success the
 * index has the volume's dims, levels <= 15, and a histogram summing to
 * the voxel count.
 */
#include "fuzz.h"
#include "wavecast.h"

#include <stdio.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t voxels[9 * 7 * 5];
    wcast_volume_desc vd;
    wcast_volume *vol = NULL;
    wcast_index *ix = NULL;
    wcast_index_info info;
    wcast_error err;
    const char *path;
    wcast_status st;
    uint64_t sum = 0;
    size_t i;

    for (i = 0; i < sizeof voxels; i++) voxels[i] = (uint8_t)((i * 37u) % 11u * 20u);
    wcast_volume_desc_init(&vd);
    vd.dims[0] = 9;
    vd.dims[1] = 7;
    vd.dims[2] = 5;
    vd.samples = voxels;
    vd.ownership = WCAST_BORROW;
    if (wcast_volume_create(&vd, &vol, NULL) != WCAST_OK) fuzz_fail("fixed volume");
    path = fuzz_temp_file(data, size, ".wcidx");
    if (!path) {
        wcast_volume_destroy(vol);
        return 0;
    }
    wcast_error_init(&err);
    st = wcast_index_load(vol, path, NULL, &ix, &err);
    remove(path);
    if (!FUZZ_KNOWN_STATUS(st)) fuzz_fail("undocumented status");
    if (st != WCAST_OK) {
        if (ix) fuzz_fail("failed load left a handle");
        if (!err.message[0]) fuzz_fail("failed load without a message");
    } else {
        wcast_index_info_init(&info);
        if (wcast_index_get_info(ix, &info, NULL) != WCAST_OK) fuzz_fail("info");
        if (info.dims[0] != 9 || info.dims[1] != 7 || info.dims[2] != 5) fuzz_fail("dims");
        for (i = 0; i < WCAST_LEVEL_COUNT; i++) sum += info.histogram[i];
        if (sum != sizeof voxels) fuzz_fail("histogram");
        wcast_index_destroy(ix);
    }
    wcast_volume_destroy(vol);
    return 0;
}

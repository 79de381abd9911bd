/*
 * fuzz_tf.c -- the demo's transfer-function file reader on hostile files:
 * the input is written to a temporary file and loaded with tf_load.
 * Promises: success gives 1..WCAST_MAX_TF_POINTS points, finite, strictly
 * increasing in value, colours and opacity in [0, 1] -- points the library
 * accepts (wcast_renderer_create on a small volume must not refuse them);
 * failure gives a message and no points.
 */
#include "fuzz.h"
#include "tf_io.h"
#include "wavecast.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t voxels[4 * 4 * 4];
    wcast_tf_point *points = NULL;
    uint32_t count = 0, i;
    char msg[512];
    const char *path;
    int rc;

    path = fuzz_temp_file(data, size, ".tf");
    if (!path) return 0;
    msg[0] = '\0';
    rc = tf_load(path, 0.0, 255.0, &points, &count, msg, sizeof msg);
    remove(path);
    if (rc != 0) {
        if (points) fuzz_fail("failed load returned points");
        if (!msg[0]) fuzz_fail("failed load without a message");
        return 0;
    }
    if (!points || count < 1 || count > WCAST_MAX_TF_POINTS) fuzz_fail("point count");
    for (i = 0; i < count; i++) {
        const wcast_tf_point *p = &points[i];
        if (!isfinite(p->value) || !(p->r >= 0 && p->r <= 1) || !(p->g >= 0 && p->g <= 1) ||
            !(p->b >= 0 && p->b <= 1) || !(p->opacity >= 0 && p->opacity <= 1))
            fuzz_fail("point out of range");
        if (i && !(p->value > points[i - 1].value)) fuzz_fail("values not increasing");
    }
    {
        wcast_volume_desc vd;
        wcast_render_options ro;
        wcast_volume *vol = NULL;
        wcast_renderer *r = NULL;
        wcast_status st;
        for (i = 0; i < sizeof voxels; i++) voxels[i] = (uint8_t)(i * 4u);
        wcast_volume_desc_init(&vd);
        vd.dims[0] = vd.dims[1] = vd.dims[2] = 4;
        vd.samples = voxels;
        vd.ownership = WCAST_BORROW;
        if (wcast_volume_create(&vd, &vol, NULL) != WCAST_OK) fuzz_fail("fixed volume");
        wcast_render_options_init(&ro);
        ro.tf_points = points;
        ro.tf_point_count = count;
        st = wcast_renderer_create(vol, NULL, &ro, &r, NULL);
        if (st != WCAST_OK) fuzz_fail("the library refused points the reader accepted");
        wcast_renderer_destroy(r);
        wcast_volume_destroy(vol);
    }
    free(points);
    return 0;
}

/*
 * fuzz_api.c -- the core API driven by fuzzed parameters over small fuzzed
 * volumes: sample type, dims (including zero and absurd ones), spacing
 * (including 0, negative, NaN, Inf), wavelet, rule, guard, E, step, the
 * transfer function's points, camera and tile rectangle, with the rest of
 * the input as voxel data. Promises checked: every status is a documented
 * one, a failed create leaves *out NULL, a successful render's counters add
 * up, and nothing crashes, leaks or reads out of bounds (sanitizers).
 */
#include "fuzz.h"
#include "wavecast.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct reader {
    const uint8_t *p;
    size_t n;
};

static uint8_t next(struct reader *r)
{
    uint8_t b = 0;
    if (r->n) {
        b = *r->p++;
        r->n--;
    }
    return b;
}

/* A float that is usually ordinary and sometimes hostile. */
static float next_float(struct reader *r, float scale)
{
    uint8_t b = next(r);
    switch (b) {
    case 255: return (float)NAN;
    case 254: return (float)INFINITY;
    case 253: return -1.0f;
    case 252: return 0.0f;
    case 251: return 1e30f;
    case 250: return 1e-30f;
    default: return (float)b * scale;
    }
}

static void check_status(wcast_status st, const void *out)
{
    if (!FUZZ_KNOWN_STATUS(st)) fuzz_fail("undocumented status");
    if (st != WCAST_OK && out != NULL) fuzz_fail("failed create left a handle");
    if (st == WCAST_OK && out == NULL) fuzz_fail("successful create gave no handle");
}

static uint32_t next_dim(struct reader *r)
{
    uint8_t b = next(r);
    if (b == 255) return 40000u;          /* above the cap */
    if (b == 254) return 0u;              /* zero */
    if (b == 253) return WCAST_MAX_DIM;   /* the cap itself (with others large: too many voxels) */
    return 1u + b % 11u;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct reader r = {data, size};
    wcast_volume_desc vd;
    wcast_analysis_options ao;
    wcast_index_options io;
    wcast_render_options ro;
    wcast_camera cam;
    wcast_frame fr;
    wcast_counters c;
    wcast_error err;
    wcast_tf_point tf[6];
    wcast_volume *vol = NULL;
    wcast_analysis *an = NULL;
    wcast_index *ix = NULL;
    wcast_renderer *ren = NULL;
    uint8_t pixels[16 * 12 * 4];
    uint32_t samples_pp[16 * 12];
    float level_pp[16 * 12];
    void *voxels = NULL;
    size_t voxel_count, bytes, i, ssize;
    wcast_status st;
    uint32_t tf_count, tx, ty, tw, th, level;
    uint64_t sum;

    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.sample_type = next(&r) % 6u; /* 0 and 5 are invalid */
    vd.dims[0] = next_dim(&r);
    vd.dims[1] = next_dim(&r);
    vd.dims[2] = next_dim(&r);
    vd.spacing[0] = next_float(&r, 1.0f / 32.0f);
    vd.spacing[1] = next_float(&r, 1.0f / 32.0f);
    vd.spacing[2] = next_float(&r, 1.0f / 32.0f);
    vd.ownership = next(&r) % 3u; /* 2 is invalid */
    ssize = vd.sample_type == WCAST_SAMPLE_UINT8 ? 1 : vd.sample_type == WCAST_SAMPLE_FLOAT32 ? 4 : 2;
    voxel_count = (size_t)vd.dims[0] * vd.dims[1] * vd.dims[2];
    /* Small volumes get real samples. Dims the library must refuse (zero,
     * above a cap) get a 1-byte buffer, which it must never read. Legal but
     * large volumes are not built: they would only make the fuzzer slow. */
    {
        int refused = vd.dims[0] == 0 || vd.dims[1] == 0 || vd.dims[2] == 0 ||
                      vd.dims[0] > WCAST_MAX_DIM || vd.dims[1] > WCAST_MAX_DIM ||
                      vd.dims[2] > WCAST_MAX_DIM || voxel_count > WCAST_MAX_VOXELS;
        int small = voxel_count <= 4096;
        bytes = small && !refused ? voxel_count * ssize : 1;
        voxels = calloc(bytes, 1);
        if (!voxels) return 0;
        for (i = 0; i < bytes && r.n; i++) ((uint8_t *)voxels)[i] = next(&r);
        vd.samples = next(&r) == 7 ? NULL : voxels;
        if (small || refused) {
            st = wcast_volume_create(&vd, &vol, &err);
            check_status(st, vol);
            if (st == WCAST_OK && refused) fuzz_fail("dims above a cap accepted");
        }
    }

    wcast_analysis_options_init(&ao);
    ao.wavelet = next(&r) % 5u;
    ao.max_levels = next(&r) % 18u;
    st = wcast_analysis_create(vol, &ao, &an, &err);
    check_status(st, an);

    wcast_index_options_init(&io);
    io.error_bound = next_float(&r, 0.25f);
    io.rule = next(&r) % 3u;
    io.guard = next(&r) % 3u;
    io.guard_step_voxels = next_float(&r, 1.0f / 16.0f);
    io.max_level = next(&r) % 17u;
    st = wcast_index_create(an, &io, &ix, &err);
    check_status(st, ix);
    if (ix && vol && wcast_index_get_level(ix, 0, 0, 0, &level, NULL) == WCAST_OK && level > 15)
        fuzz_fail("level above 15");

    tf_count = next(&r) % 7u;
    for (i = 0; i < tf_count; i++) {
        tf[i].value = next_float(&r, 1.0f) + (float)i * 40.0f;
        tf[i].r = next_float(&r, 1.0f / 250.0f);
        tf[i].g = next_float(&r, 1.0f / 250.0f);
        tf[i].b = next_float(&r, 1.0f / 250.0f);
        tf[i].opacity = next_float(&r, 1.0f / 250.0f);
    }
    wcast_render_options_init(&ro);
    ro.mode = next(&r) % 3u;
    ro.step_voxels = next_float(&r, 1.0f / 64.0f);
    ro.tf_points = next(&r) == 9 ? NULL : tf;
    ro.tf_point_count = tf_count;
    ro.early_termination = next_float(&r, 1.0f / 200.0f);
    ro.skip_empty = next(&r) % 4u; /* 3: invalid */
    ro.shading = next(&r) % 4u; /* 3: invalid */
    ro.max_level = next(&r) % 17u;
    st = wcast_renderer_create(vol, ix, &ro, &ren, &err);
    check_status(st, ren);

    wcast_camera_init(&cam);
    if (vol) {
        float az = next_float(&r, 2.0f), el = next_float(&r, 1.0f), zoom = next_float(&r, 0.05f),
              fov = next_float(&r, 1.0f);
        st = wcast_camera_orbit(vol, az, el, zoom, fov, &cam, &err);
        if (!FUZZ_KNOWN_STATUS(st)) fuzz_fail("camera status");
    }
    wcast_frame_init(&fr, 16, 12, pixels);
    fr.samples = next(&r) & 1 ? samples_pp : NULL;
    fr.mean_level = next(&r) & 1 ? level_pp : NULL;
    tx = next(&r) % 20u;
    ty = next(&r) % 16u;
    tw = next(&r) % 20u;
    th = next(&r) % 16u;
    wcast_counters_init(&c);
    st = wcast_render_tile(ren, &cam, &fr, tx, ty, tw, th, &c, &err);
    if (!FUZZ_KNOWN_STATUS(st)) fuzz_fail("render status");
    if (st == WCAST_OK) {
        if (!ren) fuzz_fail("render without renderer succeeded");
        if (tx + tw > 16 || ty + th > 12) fuzz_fail("tile outside the frame accepted");
        for (sum = 0, i = 0; i < WCAST_LEVEL_COUNT; i++) sum += c.samples_per_level[i];
        if (sum != c.samples) fuzz_fail("samples_per_level does not add up");
        if (c.samples + c.skipped_empty + c.skipped_adaptive != c.grid_points)
            fuzz_fail("grid points do not add up");
        if (c.rays != (uint64_t)tw * th) fuzz_fail("ray count");
    }
    wcast_renderer_destroy(ren);
    wcast_index_destroy(ix);
    wcast_analysis_destroy(an);
    wcast_volume_destroy(vol);
    free(voxels);
    return 0;
}

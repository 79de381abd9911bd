/*
 * ffi_reference -- renders the FFI scene (tests/ffi_scene.h) through the C
 * API and writes the RGBA8 pixels to the file named by argv[1].
 */
#include "ffi_scene.h"
#include "wavecast.h"

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    static unsigned char voxels[FFI_N * FFI_N * FFI_N], pixels[FFI_W * FFI_H * 4];
    static const wcast_tf_point tf[] = {
        {0.0f, 0.0f, 0.0f, 0.0f, 0.0f}, {80.0f, 0.2f, 0.5f, 1.0f, 0.1f}, {200.0f, 1.0f, 0.4f, 0.1f, 0.9f}};
    wcast_volume_desc vd;
    wcast_analysis_options ao;
    wcast_index_options io;
    wcast_render_options ro;
    wcast_image_options imo;
    wcast_camera cam;
    wcast_frame fr;
    wcast_error err;
    wcast_volume *vol = NULL;
    wcast_analysis *an = NULL;
    wcast_index *idx = NULL;
    wcast_renderer *r = NULL;
    FILE *f;
    int x, y, z;

    if (argc != 2) return 2;
    for (z = 0; z < FFI_N; z++)
        for (y = 0; y < FFI_N; y++)
            for (x = 0; x < FFI_N; x++) voxels[x + FFI_N * (y + FFI_N * z)] = ffi_voxel(x, y, z);
    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.dims[0] = vd.dims[1] = vd.dims[2] = FFI_N;
    vd.samples = voxels;
    wcast_analysis_options_init(&ao);
    ao.wavelet = WCAST_WAVELET_D4;
    wcast_index_options_init(&io);
    io.error_bound = FFI_E;
    wcast_render_options_init(&ro);
    ro.mode = WCAST_MODE_ADAPTIVE;
    ro.skip_empty = 1;
    ro.tf_points = tf;
    ro.tf_point_count = 3;
    wcast_image_options_init(&imo);
    imo.threads = 1;
    wcast_frame_init(&fr, FFI_W, FFI_H, pixels);
    if (wcast_volume_create(&vd, &vol, &err) || wcast_analysis_create(vol, &ao, &an, &err) ||
        wcast_index_create(an, &io, &idx, &err) || wcast_renderer_create(vol, idx, &ro, &r, &err) ||
        wcast_camera_orbit(vol, 40.0f, 25.0f, 1.2f, 35.0f, &cam, &err) ||
        wcast_render_image(r, &cam, &fr, &imo, NULL, &err)) {
        fprintf(stderr, "ffi_reference: %s\n", err.message);
        return 1;
    }
    f = fopen(argv[1], "wb");
    if (!f || fwrite(pixels, 1, sizeof pixels, f) != sizeof pixels || fclose(f) != 0) return 1;
    wcast_renderer_destroy(r);
    wcast_index_destroy(idx);
    wcast_analysis_destroy(an);
    wcast_volume_destroy(vol);
    return 0;
}

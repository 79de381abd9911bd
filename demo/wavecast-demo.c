/*
 * wavecast-demo -- the main job on the built-in volume, with no files
 * needed: analyse it with each wavelet, build the index for a few error
 * bounds, render the uniform reference and the wavelet-adaptive images, and
 * print how many samples each took, how long, and how far its pixels are
 * from the reference. Images go to --out DIR as PPM.
 *
 *   wavecast-demo [--out DIR] [--size N] [--volume-size N] [--threads N]
 */
#include "builtin.h"
#include "wavecast.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static int write_ppm(const char *path, const uint8_t *rgba, uint32_t w, uint32_t h)
{
    FILE *f = fopen(path, "wb");
    size_t i;
    if (!f) return 0;
    fprintf(f, "P6\n%u %u\n255\n", (unsigned)w, (unsigned)h);
    for (i = 0; i < (size_t)w * h; i++) fwrite(rgba + 4 * i, 1, 3, f);
    return fclose(f) == 0;
}

/* The potential preset: faint blue halo, green and orange shells, a red core. */
static const wcast_tf_point protein_tf[] = {
    {0.0f, 0.0f, 0.0f, 0.0f, 0.0f},   {20.0f, 0.1f, 0.2f, 0.9f, 0.0f},
    {40.0f, 0.2f, 0.4f, 1.0f, 0.02f}, {80.0f, 0.2f, 0.9f, 0.3f, 0.08f},
    {140.0f, 1.0f, 0.6f, 0.1f, 0.25f}, {255.0f, 1.0f, 0.1f, 0.05f, 0.9f},
};

struct run {
    double ms;
    wcast_counters counters;
};

static int render(const wcast_volume *vol, const wcast_index *idx, uint32_t mode, uint32_t skip,
                  uint32_t threads, const wcast_camera *cam, uint32_t size, uint8_t *pixels,
                  struct run *out)
{
    wcast_error err;
    wcast_render_options ro;
    wcast_image_options io;
    wcast_renderer *r = NULL;
    wcast_frame fr;
    double t0;
    int rep;
    wcast_error_init(&err);
    wcast_render_options_init(&ro);
    ro.mode = mode;
    ro.tf_points = protein_tf;
    ro.tf_point_count = (uint32_t)(sizeof protein_tf / sizeof protein_tf[0]);
    ro.skip_empty = skip;
    if (wcast_renderer_create(vol, idx, &ro, &r, &err) != WCAST_OK) {
        fprintf(stderr, "wavecast-demo: renderer: %s\n", err.message);
        return 0;
    }
    wcast_image_options_init(&io);
    io.threads = threads;
    wcast_frame_init(&fr, size, size, pixels);
    out->ms = 1e30;
    /* Best of three: the machine is shared and noisy. */
    for (rep = 0; rep < 3; rep++) {
        t0 = now_ms();
        wcast_counters_init(&out->counters);
        if (wcast_render_image(r, cam, &fr, &io, &out->counters, &err) != WCAST_OK) {
            fprintf(stderr, "wavecast-demo: render: %s\n", err.message);
            wcast_renderer_destroy(r);
            return 0;
        }
        t0 = now_ms() - t0;
        if (t0 < out->ms) out->ms = t0;
    }
    wcast_renderer_destroy(r);
    return 1;
}

int main(int argc, char **argv)
{
    const char *outdir = "build/demo-out";
    uint32_t size = 256, n = WCAST_BUILTIN_SIZE, threads = 0;
    static const uint32_t wavelets[] = {WCAST_WAVELET_HAAR, WCAST_WAVELET_D4, WCAST_WAVELET_BL33};
    static const char *const wavelet_names[] = {"haar", "d4", "bl33"};
    static const float bounds[] = {0.0f, 1.0f, 3.0f, 5.0f, 10.0f};
    uint8_t *data, *ref, *img;
    wcast_error err;
    wcast_volume_desc vd;
    wcast_volume *vol = NULL;
    wcast_camera cam;
    struct run ref_run;
    char path[1024];
    size_t w, b, i, npix;
    int a;

    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--out") && a + 1 < argc) outdir = argv[++a];
        else if (!strcmp(argv[a], "--size") && a + 1 < argc) size = (uint32_t)atoi(argv[++a]);
        else if (!strcmp(argv[a], "--volume-size") && a + 1 < argc) n = (uint32_t)atoi(argv[++a]);
        else if (!strcmp(argv[a], "--threads") && a + 1 < argc) threads = (uint32_t)atoi(argv[++a]);
        else {
            fprintf(stderr, "usage: wavecast-demo [--out DIR] [--size N] [--volume-size N] "
                            "[--threads N]\n");
            return 2;
        }
    }
    if (size < 8 || size > 4096 || n < 4 || n > 512) {
        fprintf(stderr, "wavecast-demo: --size must be 8..4096 and --volume-size 4..512\n");
        return 2;
    }
    if (mkdir(outdir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "wavecast-demo: cannot create %s: %s\n", outdir, strerror(errno));
        return 1;
    }
    npix = (size_t)size * size;
    data = (uint8_t *)malloc((size_t)n * n * n);
    ref = (uint8_t *)malloc(npix * 4);
    img = (uint8_t *)malloc(npix * 4);
    if (!data || !ref || !img || !wcast_builtin_protein(n, data)) {
        fprintf(stderr, "wavecast-demo: out of memory\n");
        return 1;
    }
    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.dims[0] = vd.dims[1] = vd.dims[2] = n;
    vd.samples = data;
    vd.ownership = WCAST_BORROW;
    if (wcast_volume_create(&vd, &vol, &err) != WCAST_OK ||
        wcast_camera_orbit(vol, 30.0f, 20.0f, 1.0f, 0.0f, &cam, &err) != WCAST_OK) {
        fprintf(stderr, "wavecast-demo: %s\n", err.message);
        return 1;
    }
    printf("wavecast %s demo: built-in protein potential %u^3, image %ux%u, step 0.5 voxel.\n"
           "Reference: uniform sampling, every step. Wavelet rows: index (rule full, guard on)\n"
           "plus empty-space skipping.\n\n",
           wcast_version_string(), (unsigned)n, (unsigned)size, (unsigned)size);
    if (!render(vol, NULL, WCAST_MODE_UNIFORM, 0, threads, &cam, size, ref, &ref_run)) return 1;
    snprintf(path, sizeof path, "%s/reference.ppm", outdir);
    write_ppm(path, ref, size, size);
    printf("reference: %llu samples, %.1f ms\n", (unsigned long long)ref_run.counters.samples,
           ref_run.ms);
    {
        struct run skip_run;
        double sum = 0.0;
        int maxerr = 0;
        if (!render(vol, NULL, WCAST_MODE_UNIFORM, 1, threads, &cam, size, img, &skip_run))
            return 1;
        for (i = 0; i < npix * 4; i++) {
            int d = abs((int)img[i] - (int)ref[i]);
            if (d > maxerr) maxerr = d;
            sum += d;
        }
        printf("empty-space skipping alone: %.1f%% of the samples, %.1f%% of the time, "
               "max error %d, mean %.4f\n\n",
               100.0 * (double)skip_run.counters.samples / (double)ref_run.counters.samples,
               100.0 * skip_run.ms / ref_run.ms, maxerr, sum / (double)(npix * 4));
    }
    printf("%-5s %5s %10s %9s %10s %9s %10s %9s\n", "wavelet", "E", "analysis ms", "index ms",
           "samples %", "time %", "max error", "mean err");
    for (w = 0; w < 3; w++) {
        wcast_analysis_options ao;
        wcast_analysis *an = NULL;
        double t0 = now_ms(), analysis_ms;
        wcast_analysis_options_init(&ao);
        ao.wavelet = wavelets[w];
        if (wcast_analysis_create(vol, &ao, &an, &err) != WCAST_OK) {
            fprintf(stderr, "wavecast-demo: analysis: %s\n", err.message);
            return 1;
        }
        analysis_ms = now_ms() - t0;
        for (b = 0; b < sizeof bounds / sizeof bounds[0]; b++) {
            wcast_index_options io;
            wcast_index *idx = NULL;
            struct run run;
            double index_ms, sum = 0.0;
            int maxerr = 0;
            wcast_index_options_init(&io);
            io.error_bound = bounds[b];
            t0 = now_ms();
            if (wcast_index_create(an, &io, &idx, &err) != WCAST_OK) {
                fprintf(stderr, "wavecast-demo: index: %s\n", err.message);
                return 1;
            }
            index_ms = now_ms() - t0;
            if (!render(vol, idx, WCAST_MODE_ADAPTIVE, 1, threads, &cam, size, img, &run)) return 1;
            for (i = 0; i < npix * 4; i++) {
                int d = abs((int)img[i] - (int)ref[i]);
                if (d > maxerr) maxerr = d;
                sum += d;
            }
            printf("%-7s %5.1f %10.1f %9.2f %9.1f%% %8.1f%% %10d %9.4f\n", wavelet_names[w],
                   (double)bounds[b], b == 0 ? analysis_ms : 0.0, index_ms,
                   100.0 * (double)run.counters.samples / (double)ref_run.counters.samples,
                   100.0 * run.ms / ref_run.ms, maxerr, sum / (double)(npix * 4));
            snprintf(path, sizeof path, "%s/%s_E%g.ppm", outdir, wavelet_names[w],
                     (double)bounds[b]);
            write_ppm(path, img, size, size);
            wcast_index_destroy(idx);
        }
        wcast_analysis_destroy(an);
    }
    printf("\nmax/mean error: absolute difference to the reference per pixel channel (0..255).\n"
           "time %%: best-of-3 render time as a share of the reference's, same run.\n"
           "Images: %s/*.ppm\n", outdir);
    wcast_volume_destroy(vol);
    free(data);
    free(ref);
    free(img);
    return 0;
}

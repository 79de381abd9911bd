/*
 * wavecast-demo -- the main job on the built-in volume, with no files
 * needed: analyse it with each wavelet, build the index for a few error
 * bounds, render the uniform reference and the wavelet-adaptive images, and
 * print how many samples each took, how long, and how far its pixels are
 * from the reference. Images go to --out DIR: each frame, and sheet.png,
 * every frame with its difference to the reference, labelled. They are PNG
 * when the build found libpng (WCAST_DEMO_PNG), else PPM, so that `make
 * demo` needs nothing but a C compiler.
 *
 *   wavecast-demo [--out DIR] [--size N] [--volume-size N] [--threads N]
 *   (image N x N, 8..4096, default 256; volume N^3, 4..512, default 64;
 *   threads 0..256, 0 = every processor)
 */
#include "builtin.h"
#include "falsecolor.h"
#include "font.h"
#include "wavecast.h"
#ifdef WCAST_DEMO_PNG
#include "png_io.h"
#endif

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

/* The view: the protein fills most of the frame. */
#define DEMO_ZOOM 1.8f
/* Differences to the reference are a few levels of 255 at most: amplified
 * so that their pattern shows. */
#define DIFF_GAIN 16

#ifdef WCAST_DEMO_PNG
#define IMAGE_EXT "png"
#else
#define IMAGE_EXT "ppm"
#endif

#ifdef WCAST_DEMO_PNG
static int write_file(const char *path, const uint8_t *rgb, uint32_t w, uint32_t h)
{
    char msg[1200];
    if (demo_png_write(path, rgb, w, h, (size_t)w * 3, 3, msg, sizeof msg) == 0) return 1;
    fprintf(stderr, "wavecast-demo: %s\n", msg);
    return 0;
}
#else
static int write_file(const char *path, const uint8_t *rgb, uint32_t w, uint32_t h)
{
    FILE *f = fopen(path, "wb");
    int ok = f && fprintf(f, "P6\n%u %u\n255\n", (unsigned)w, (unsigned)h) > 0 &&
             fwrite(rgb, 3, (size_t)w * h, f) == (size_t)w * h;
    if (f && fclose(f) != 0) ok = 0;
    if (ok) return 1;
    fprintf(stderr, "wavecast-demo: cannot write %s: %s\n", path, strerror(errno));
    if (f) remove(path);
    return 0;
}
#endif

/* Writes w x h RGB pixels to DIR/NAME.png (or .ppm); 0 with a message on
 * stderr when that fails. */
static int write_image(const char *dir, const char *name, const uint8_t *rgb, uint32_t w,
                       uint32_t h)
{
    char path[1024];
    if (snprintf(path, sizeof path, "%s/%s.%s", dir, name, IMAGE_EXT) >= (int)sizeof path) {
        fprintf(stderr, "wavecast-demo: output path too long: %s/%s\n", dir, name);
        return 0;
    }
    return write_file(path, rgb, w, h);
}

/* RGBA to RGB. */
static void to_rgb(const uint8_t *rgba, size_t n, uint8_t *rgb)
{
    size_t i;
    for (i = 0; i < n; i++) memcpy(rgb + 3 * i, rgba + 4 * i, 3);
}

/* The contact sheet: a title band with the reference, then one row per
 * wavelet and one column per E, each frame above its difference to the
 * reference (x DIFF_GAIN), captioned with its samples and errors. */
#define SHEET_MARGIN 8
#define SHEET_MAX_FRAME 1024 /* a sheet of larger frames would take gigabytes */

typedef struct sheet {
    uint8_t *rgb;
    uint32_t w, h, cell; /* cell: the frames' size */
    uint32_t text;       /* font scale: 2 for frames of 200 pixels and more, else 1 */
} sheet;

static void sheet_put(sheet *s, const uint8_t *rgb, uint32_t x0, uint32_t y0)
{
    uint32_t y;
    if (!s->rgb) return;
    for (y = 0; y < s->cell; y++)
        memcpy(s->rgb + 3 * ((size_t)(y0 + y) * s->w + x0), rgb + 3 * (size_t)y * s->cell,
               3 * (size_t)s->cell);
}

static void sheet_text(sheet *s, uint32_t x, uint32_t y, const char *text)
{
    static const uint8_t white[3] = {235, 235, 235};
    if (!s->rgb) return;
    demo_font_draw(s->rgb, s->w, s->h, (int)x, (int)y, text, (int)s->text, white);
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

/* A whole number in lo..hi for option `name`; 0 with a message if not. */
static int parse_count(const char *name, const char *text, uint32_t lo, uint32_t hi, uint32_t *out)
{
    char *end;
    unsigned long v;
    errno = 0;
    v = strtoul(text, &end, 10);
    if (errno || end == text || *end || text[0] == '-' || v < lo || v > hi) {
        fprintf(stderr, "wavecast-demo: %s must be a whole number in %u..%u, not '%s'\n", name,
                (unsigned)lo, (unsigned)hi, text);
        return 0;
    }
    *out = (uint32_t)v;
    return 1;
}

/* max and mean |a - b| over every channel of n RGBA pixels */
static void pixel_error(const uint8_t *a, const uint8_t *b, size_t n, int *max, double *mean)
{
    size_t i;
    double sum = 0.0;
    *max = 0;
    for (i = 0; i < n * 4; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        if (d > *max) *max = d;
        sum += d;
    }
    *mean = sum / (double)(n * 4);
}

int main(int argc, char **argv)
{
    const char *outdir = "build/demo-out";
    uint32_t size = 256, n = WCAST_BUILTIN_SIZE, threads = 0;
    static const uint32_t wavelets[] = {WCAST_WAVELET_HAAR, WCAST_WAVELET_D4, WCAST_WAVELET_BL33};
    static const char *const wavelet_names[] = {"haar", "d4", "bl33"};
    static const float bounds[] = {0.0f, 1.0f, 3.0f, 5.0f, 10.0f};
    enum { BOUNDS = sizeof bounds / sizeof bounds[0] };
    uint8_t *data, *ref, *img, *rgb;
    wcast_error err;
    wcast_volume_desc vd;
    wcast_volume *vol = NULL;
    wcast_camera cam;
    struct run ref_run;
    sheet sh;
    char name[64], text[96];
    size_t w, b, npix;
    uint32_t title_h, row_h, pitch, label_w, line;
    int a, failed = 0;

    for (a = 1; a < argc; a++) {
        const char *opt = argv[a], *value = a + 1 < argc ? argv[a + 1] : NULL;
        int ok = 1;
        if (!strcmp(opt, "--out") && value) outdir = value;
        else if (!strcmp(opt, "--size") && value) ok = parse_count(opt, value, 8, 4096, &size);
        else if (!strcmp(opt, "--volume-size") && value) ok = parse_count(opt, value, 4, 512, &n);
        else if (!strcmp(opt, "--threads") && value) ok = parse_count(opt, value, 0, 256, &threads);
        else {
            fprintf(stderr, "usage: wavecast-demo [--out DIR] [--size N] [--volume-size N] "
                            "[--threads N]\n");
            return 2;
        }
        if (!ok) return 2;
        a++; /* (the value) */
    }
    if (mkdir(outdir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "wavecast-demo: cannot create %s: %s\n", outdir, strerror(errno));
        return 1;
    }
    npix = (size_t)size * size;
    /* the sheet: a title band with the reference, then a row per wavelet */
    sh.cell = size;
    sh.text = size >= 200 ? 2 : 1;
    line = 10 * sh.text;                   /* a line of text: 7 rows and a gap */
    label_w = 5 * DEMO_FONT_ADVANCE * sh.text; /* the wavelet names' column */
    pitch = size + SHEET_MARGIN;
    sh.w = label_w + SHEET_MARGIN + (uint32_t)BOUNDS * pitch;
    title_h = (size > 7 * line ? size : 7 * line) + 2 * SHEET_MARGIN; /* the frame or 7 lines */
    row_h = 2 * size + 2 * line + 2 * SHEET_MARGIN; /* frame, difference, caption */
    sh.h = title_h + 3 * row_h;
    data = (uint8_t *)malloc((size_t)n * n * n);
    ref = (uint8_t *)malloc(npix * 4);
    img = (uint8_t *)malloc(npix * 4);
    rgb = (uint8_t *)malloc(npix * 3);
    sh.rgb = size <= SHEET_MAX_FRAME ? (uint8_t *)calloc((size_t)sh.w * sh.h, 3) : NULL;
    if (!data || !ref || !img || !rgb || (!sh.rgb && size <= SHEET_MAX_FRAME) ||
        !wcast_builtin_protein(n, data)) {
        fprintf(stderr, "wavecast-demo: out of memory\n");
        return 1;
    }
    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.dims[0] = vd.dims[1] = vd.dims[2] = n;
    vd.samples = data;
    vd.ownership = WCAST_BORROW;
    if (wcast_volume_create(&vd, &vol, &err) != WCAST_OK ||
        wcast_camera_orbit(vol, 30.0f, 20.0f, DEMO_ZOOM, 0.0f, &cam, &err) != WCAST_OK) {
        fprintf(stderr, "wavecast-demo: %s\n", err.message);
        return 1;
    }
    printf("wavecast %s demo: built-in protein potential %u^3, image %ux%u, step 0.5 voxel.\n"
           "Reference: uniform sampling, every step. Wavelet rows: index (rule full, guard on)\n"
           "plus empty-space skipping.\n\n",
           wcast_version_string(), (unsigned)n, (unsigned)size, (unsigned)size);
    if (!render(vol, NULL, WCAST_MODE_UNIFORM, 0, threads, &cam, size, ref, &ref_run)) return 1;
    to_rgb(ref, npix, rgb);
    if (!write_image(outdir, "reference", rgb, size, size)) return 1;
    sheet_put(&sh, rgb, label_w + SHEET_MARGIN, SHEET_MARGIN);
    printf("reference: %llu samples, %.1f ms\n", (unsigned long long)ref_run.counters.samples,
           ref_run.ms);
    {
        const uint32_t tx = label_w + 2 * SHEET_MARGIN + size;
        snprintf(text, sizeof text, "WAVECAST DEMO: BUILT-IN PROTEIN %u^3", (unsigned)n);
        sheet_text(&sh, tx, SHEET_MARGIN, text);
        snprintf(text, sizeof text, "LEFT: REFERENCE, UNIFORM STEP 0.5, %llu SAMPLES",
                 (unsigned long long)ref_run.counters.samples);
        sheet_text(&sh, tx, SHEET_MARGIN + 2 * line, text);
        sheet_text(&sh, tx, SHEET_MARGIN + 3 * line,
                   "ROWS: WAVELET INDEX (RULE FULL, GUARD) + SKIPPING");
        sheet_text(&sh, tx, SHEET_MARGIN + 4 * line, "COLUMNS: ERROR BOUND E");
        snprintf(text, sizeof text, "EACH FRAME ABOVE |FRAME - REFERENCE| X %d", DIFF_GAIN);
        sheet_text(&sh, tx, SHEET_MARGIN + 5 * line, text);
        sheet_text(&sh, tx, SHEET_MARGIN + 6 * line,
                   "CAPTIONS: SAMPLES % OF THE REFERENCE, MAX AND MEAN ERROR (0..255)");
    }
    {
        struct run skip_run;
        double mean;
        int maxerr;
        if (!render(vol, NULL, WCAST_MODE_UNIFORM, 1, threads, &cam, size, img, &skip_run))
            return 1;
        pixel_error(img, ref, npix, &maxerr, &mean);
        printf("empty-space skipping alone: %.1f%% of the samples, %.1f%% of the time, "
               "max error %d, mean %.4f\n\n",
               100.0 * (double)skip_run.counters.samples / (double)ref_run.counters.samples,
               100.0 * skip_run.ms / ref_run.ms, maxerr, mean);
    }
    printf("%-5s %5s %10s %9s %10s %9s %10s %9s\n", "wavelet", "E", "analysis ms", "index ms",
           "samples %", "time %", "max error", "mean err");
    for (w = 0; w < 3 && !failed; w++) {
        const uint32_t row_y = title_h + (uint32_t)w * row_h;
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
        sheet_text(&sh, SHEET_MARGIN / 2, row_y + size - 7 * sh.text, wavelet_names[w]);
        for (b = 0; b < BOUNDS && !failed; b++) {
            const uint32_t x0 = label_w + SHEET_MARGIN + (uint32_t)b * pitch;
            wcast_index_options io;
            wcast_index *idx = NULL;
            struct run run;
            double index_ms, mean, samples_pct;
            uint32_t diff_max;
            uint8_t *diff;
            int maxerr;
            wcast_index_options_init(&io);
            io.error_bound = bounds[b];
            t0 = now_ms();
            if (wcast_index_create(an, &io, &idx, &err) != WCAST_OK) {
                fprintf(stderr, "wavecast-demo: index: %s\n", err.message);
                return 1;
            }
            index_ms = now_ms() - t0;
            if (!render(vol, idx, WCAST_MODE_ADAPTIVE, 1, threads, &cam, size, img, &run)) return 1;
            wcast_index_destroy(idx);
            pixel_error(img, ref, npix, &maxerr, &mean);
            samples_pct = 100.0 * (double)run.counters.samples / (double)ref_run.counters.samples;
            printf("%-7s %5.1f %10.1f %9.2f %9.1f%% %8.1f%% %10d %9.4f\n", wavelet_names[w],
                   (double)bounds[b], b == 0 ? analysis_ms : 0.0, index_ms, samples_pct,
                   100.0 * run.ms / ref_run.ms, maxerr, mean);
            to_rgb(img, npix, rgb);
            snprintf(name, sizeof name, "%s_E%g", wavelet_names[w], (double)bounds[b]);
            failed = !write_image(outdir, name, rgb, size, size);
            sheet_put(&sh, rgb, x0, row_y);
            diff = falsecolor_difference(img, ref, size, size, DIFF_GAIN, &diff_max);
            if (!diff) {
                fprintf(stderr, "wavecast-demo: out of memory\n");
                return 1;
            }
            sheet_put(&sh, diff, x0, row_y + size);
            free(diff);
            snprintf(text, sizeof text, "E=%g: %.1f%% SAMPLES", (double)bounds[b], samples_pct);
            sheet_text(&sh, x0, row_y + 2 * size + SHEET_MARGIN / 2, text);
            snprintf(text, sizeof text, "MAX %d MEAN %.3f", maxerr, mean);
            sheet_text(&sh, x0, row_y + 2 * size + SHEET_MARGIN / 2 + line, text);
        }
        wcast_analysis_destroy(an);
    }
    if (!failed && sh.rgb) failed = !write_image(outdir, "sheet", sh.rgb, sh.w, sh.h);
    if (!failed) {
        printf("\nmax/mean error: absolute difference to the reference per pixel channel (0..255).\n"
               "time %%: best-of-3 render time as a share of the reference's, same run.\n"
               "Images: %s/*.%s", outdir, IMAGE_EXT);
        if (sh.rgb)
            printf("; all of them with their differences, labelled: %s/sheet.%s\n", outdir,
                   IMAGE_EXT);
        else
            printf(" (no sheet for frames above %u pixels)\n", (unsigned)SHEET_MAX_FRAME);
    }
    wcast_volume_destroy(vol);
    free(data);
    free(ref);
    free(img);
    free(rgb);
    free(sh.rgb);
    return failed ? 1 : 0;
}

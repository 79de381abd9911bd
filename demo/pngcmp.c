/*
 * pngcmp -- compares two PNGs pixel by pixel (as 8-bit RGBA), for the demo
 * tests and the README figure.
 *
 *   pngcmp A.png B.png                 exit 0 if same size and every byte equal
 *   pngcmp --diff OUT.png --gain G A.png B.png
 *                                      also writes |A - B| * G per RGB channel
 *   pngcmp --tile COLS OUT.png IN...   (no comparison) lays images out in a
 *                                      grid, 4 px white gaps, for figures
 * Prints "same" or "differ: N of M pixels, max channel difference D,
 * mean absolute difference X, first at (x,y)". Exit 0 same, 1 differ,
 * 2 on errors (unreadable file, bad arguments).
 */
#include "png_io.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int tile(int cols, const char *out, int n, char **in)
{
    uint8_t **img = calloc((size_t)n, sizeof *img);
    uint32_t *w = calloc((size_t)n, sizeof *w), *h = calloc((size_t)n, sizeof *h);
    uint32_t cw = 0, ch = 0, gap = 4, rows, W, H;
    uint8_t *canvas;
    char msg[512];
    int i, rc = 2;
    if (!img || !w || !h || cols < 1) goto done;
    for (i = 0; i < n; i++) {
        if (demo_png_read(in[i], &img[i], &w[i], &h[i], msg, sizeof msg)) {
            fprintf(stderr, "pngcmp: %s\n", msg);
            goto done;
        }
        if (w[i] > cw) cw = w[i];
        if (h[i] > ch) ch = h[i];
    }
    rows = (uint32_t)((n + cols - 1) / cols);
    W = (uint32_t)cols * cw + (uint32_t)(cols + 1) * gap;
    H = rows * ch + (rows + 1) * gap;
    canvas = malloc((size_t)W * H * 4);
    if (!canvas) goto done;
    memset(canvas, 255, (size_t)W * H * 4);
    for (i = 0; i < n; i++) {
        uint32_t ox = gap + (uint32_t)(i % cols) * (cw + gap);
        uint32_t oy = gap + (uint32_t)(i / cols) * (ch + gap), y;
        for (y = 0; y < h[i]; y++)
            memcpy(canvas + 4 * ((size_t)(oy + y) * W + ox), img[i] + 4 * (size_t)y * w[i],
                   4 * (size_t)w[i]);
    }
    if (demo_png_write(out, canvas, W, H, 4 * (size_t)W, 4, msg, sizeof msg)) {
        fprintf(stderr, "pngcmp: %s\n", msg);
    } else {
        rc = 0;
    }
    free(canvas);
done:
    if (img)
        for (i = 0; i < n; i++) free(img[i]);
    free(img);
    free(w);
    free(h);
    return rc;
}

int main(int argc, char **argv)
{
    const char *diff = NULL;
    long gain = 1;
    int i = 1;
    uint8_t *a = NULL, *b = NULL;
    uint32_t aw, ah, bw, bh;
    char msg[512];
    uint64_t differ = 0, sum = 0;
    uint32_t maxd = 0, fx = 0, fy = 0;
    size_t p;
    if (argc > 3 && strcmp(argv[1], "--tile") == 0)
        return tile(atoi(argv[2]), argv[3], argc - 4, argv + 4);
    while (i + 1 < argc && argv[i][0] == '-' && argv[i][1] == '-') {
        if (strcmp(argv[i], "--diff") == 0) diff = argv[i + 1];
        else if (strcmp(argv[i], "--gain") == 0) gain = strtol(argv[i + 1], NULL, 10);
        else break;
        i += 2;
    }
    if (argc - i != 2 || gain < 1 || gain > 255) {
        fprintf(stderr, "usage: pngcmp [--diff OUT.png [--gain G]] A.png B.png\n"
                        "       pngcmp --tile COLS OUT.png IN.png...\n");
        return 2;
    }
    if (demo_png_read(argv[i], &a, &aw, &ah, msg, sizeof msg) ||
        demo_png_read(argv[i + 1], &b, &bw, &bh, msg, sizeof msg)) {
        fprintf(stderr, "pngcmp: %s\n", msg);
        free(a);
        return 2;
    }
    if (aw != bw || ah != bh) {
        printf("differ: sizes %ux%u and %ux%u\n", aw, ah, bw, bh);
        free(a);
        free(b);
        return 1;
    }
    for (p = 0; p < (size_t)aw * ah; p++) {
        int c, any = 0;
        for (c = 0; c < 4; c++) {
            int d = (int)a[4 * p + c] - (int)b[4 * p + c];
            uint32_t ad = (uint32_t)(d < 0 ? -d : d);
            if (ad) any = 1;
            if (ad > maxd) maxd = ad;
            sum += ad;
            if (diff && c < 3) {
                uint32_t v = ad * (uint32_t)gain;
                a[4 * p + c] = (uint8_t)(v > 255 ? 255 : v);
            }
        }
        if (diff) a[4 * p + 3] = 255;
        if (any && differ++ == 0) {
            fx = (uint32_t)(p % aw);
            fy = (uint32_t)(p / aw);
        }
    }
    if (diff && demo_png_write(diff, a, aw, ah, 4 * (size_t)aw, 4, msg, sizeof msg)) {
        fprintf(stderr, "pngcmp: %s\n", msg);
        free(a);
        free(b);
        return 2;
    }
    if (differ == 0) printf("same (%ux%u)\n", aw, ah);
    else
        printf("differ: %llu of %llu pixels, max channel difference %u, mean absolute "
               "difference %.4f, first at (%u,%u)\n",
               (unsigned long long)differ, (unsigned long long)aw * ah, maxd,
               (double)sum / (4.0 * (double)aw * ah), fx, fy);
    free(a);
    free(b);
    return differ ? 1 : 0;
}

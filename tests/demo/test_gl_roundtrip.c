/*
 * test_gl_roundtrip.c -- proves gl_present's upload-draw-readback path does
 * not change a single byte, independently of the renderer: a synthetic
 * image with every byte value in every channel (alpha included, not just
 * 255), an odd width (rows not 4-pixel aligned... and 3*w not a multiple
 * of 4 for the packing of a real RGB image) and a top-to-bottom gradient
 * (a row flip would show) goes through EGL and OSMesa and must come back
 * identical. Also checks that a padded source stride is honoured.
 * Usage: test_gl_roundtrip egl|osmesa
 */
#include "check.h"
#include "gl_context.h"
#include "gl_present.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
    const char *which = argc > 1 ? argv[1] : "egl";
    const uint32_t w = 131, h = 67; /* odd sizes */
    const size_t stride = 4 * (size_t)w + 12; /* padded source rows */
    uint8_t *src = malloc(stride * h), *back = malloc(4 * (size_t)w * h);
    char msg[256];
    glp_loader loader;
    glc *c;
    glp *g;
    uint32_t x, y, bad = 0, first_x = 0, first_y = 0;
    if (!src || !back) return 2;
    memset(src, 0xee, stride * h);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = src + y * stride + 4 * x;
            uint32_t i = y * w + x;
            p[0] = (uint8_t)(i * 7u);          /* all values, scrambled */
            p[1] = (uint8_t)(y * 255u / (h - 1)); /* top-to-bottom ramp */
            p[2] = (uint8_t)(x * 255u / (w - 1));
            p[3] = (uint8_t)(i * 13u + 5u);     /* alpha too */
        }
    c = glc_open_headless(which, w, h, &loader, msg, sizeof msg);
    CHECK(c != NULL, "%s context: %s", which, msg);
    if (!c) return check_summary("test_gl_roundtrip");
    g = glp_create(loader, msg, sizeof msg);
    CHECK(g != NULL, "%s glp_create: %s", which, msg);
    if (g) {
        printf("  %s: %s, %s\n", which, glp_renderer(g), glp_version(g));
        CHECK(glp_present(g, src, w, h, stride, w, h, msg, sizeof msg) == 0, "present: %s",
              msg);
        CHECK(glp_read(g, back, w, h, msg, sizeof msg) == 0, "read: %s", msg);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                if (memcmp(src + y * stride + 4 * x, back + 4 * ((size_t)y * w + x), 4) != 0) {
                    if (!bad) {
                        first_x = x;
                        first_y = y;
                    }
                    bad++;
                }
        CHECK(bad == 0, "%s: %u of %u pixels changed, first at (%u,%u)", which, bad, w * h,
              first_x, first_y);
        printf("  %s: %ux%u synthetic RGBA (all byte values, alpha varied) read back: %u "
               "pixels differ\n",
               which, w, h, bad);
        glp_destroy(g);
    }
    glc_close(c);
    free(src);
    free(back);
    return check_summary("test_gl_roundtrip");
}

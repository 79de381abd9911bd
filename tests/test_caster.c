/*
 * test_caster.c -- what the ray caster promises, checked on real renders:
 *  - a brute-force reference (double precision, pow() per sample, its own
 *    ray clipping, grid and compositing) agrees with the renderer pixel by
 *    pixel, uniform and adaptive, shaded and not, for every sample type
 *    (uint8, int16, uint16, float32);
 *  - empty-space skipping is lossless: bit-identical images and the same
 *    grid points, fewer samples (uint8, int16, uint16, float32, several
 *    views including axis-aligned rays that run along block faces); every
 *    block marked empty really is transparent;
 *  - ADAPTIVE with an all-zero index is bit-identical to UNIFORM; a
 *    constant level-L index takes exactly ceil(n / 2^L) samples per ray;
 *    the max_level cap works; counters always add up;
 *  - opacity is per unit distance: a constant slab matches the analytic
 *    1 - (1 - a)^(length / unit), and halving the step converges;
 *  - a 1-voxel-thin plate is visible; early termination saves samples
 *    and changes pixels by at most its bound; orthographic and perspective
 *    cameras hit a centred volume; row 0 is the top of the image;
 *    rows clipped to the columns that can hit drop no hit (orthographic
 *    and perspective)
 *    (rays_hit equals a brute-force slab count);
 *  - golden images of the built-in volume (fixtures/golden_*.ppm) still
 *    come out (WCAST_WRITE_GOLDEN=1 rewrites them, see
 *    fixtures/README-golden.md);
 *  - bad renderer options and bad tiles/frames give the documented status
 *    and a message, and write nothing.
 * Once wcast_index_create exists: the adaptive image with the guard on and
 * E = 0 is within 1/255 of the uniform one (HAAR, D4, BL33; built-in,
 * thin plate, neghip), and samples never increase as E grows.
 */
#include "builtin.h"
#include "check.h"
#include "internal.h"

#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N64 64u

static uint8_t builtin_voxels[N64 * N64 * N64];

/* WCAST_TEST_QUICK=1 (valgrind, TSan runs): fewer views, wavelets and
 * bounds; every property is still checked at least once. */
static int quick;

/* ---- helpers ------------------------------------------------------------- */

static wcast_volume *make_volume(uint32_t type, uint32_t nx, uint32_t ny, uint32_t nz,
                                 const void *samples, const float spacing[3])
{
    wcast_volume_desc vd;
    wcast_volume *v = NULL;
    wcast_error err;
    wcast_error_init(&err);
    wcast_volume_desc_init(&vd);
    vd.sample_type = type;
    vd.dims[0] = nx;
    vd.dims[1] = ny;
    vd.dims[2] = nz;
    if (spacing) memcpy(vd.spacing, spacing, sizeof vd.spacing);
    vd.samples = samples;
    vd.ownership = WCAST_COPY;
    if (wcast_volume_create(&vd, &v, &err) != WCAST_OK)
        fprintf(stderr, "make_volume: %s\n", err.message);
    return v;
}

/* An index from one level per voxel, claimed for `vol`. */
static wcast_index *make_index(const wcast_volume *vol, const uint8_t *levels)
{
    wcast__alloc alloc;
    wcast_index *ix = NULL;
    wcast__alloc_from(&alloc, NULL, NULL);
    if (wcast__index_from_levels(levels, vol->dims, &alloc, &ix, NULL) != WCAST_OK) return NULL;
    ix->volume_fingerprint = vol->fingerprint;
    return ix;
}

static wcast_index *make_constant_index(const wcast_volume *vol, uint8_t level)
{
    uint8_t *levels = (uint8_t *)malloc(vol->voxels);
    wcast_index *ix;
    memset(levels, level, vol->voxels);
    ix = make_index(vol, levels);
    free(levels);
    return ix;
}

/* A blue-to-orange transfer function over 0..255 that is transparent below
 * 20 (so about half the built-in volume is empty space). */
static const wcast_tf_point tf_protein[] = {
    {0.0f, 0.0f, 0.0f, 0.0f, 0.0f},      {20.0f, 0.1f, 0.3f, 1.0f, 0.0f},
    {60.0f, 0.2f, 0.6f, 1.0f, 0.3f},     {120.0f, 1.0f, 0.8f, 0.2f, 0.6f},
    {255.0f, 1.0f, 0.2f, 0.1f, 1.0f}};
#define TF_PROTEIN_COUNT 5u
/* uint8, float32, int16, uint16: the volumes main builds from the same data */
#define SAMPLE_TYPES 4u

/* The same function rescaled to data range [lo, hi] (for int16/float). */
static void tf_rescaled(wcast_tf_point out[TF_PROTEIN_COUNT], double scale, double offset)
{
    uint32_t i;
    for (i = 0; i < TF_PROTEIN_COUNT; i++) {
        out[i] = tf_protein[i];
        out[i].value = (float)(tf_protein[i].value * scale + offset);
    }
}

static void default_options(wcast_render_options *ro)
{
    wcast_render_options_init(ro);
    ro->tf_points = tf_protein;
    ro->tf_point_count = TF_PROTEIN_COUNT;
}

/* default_options for loop variant `mode` (bit 2: adaptive, bit 1:
 * skipping, bit 0: shading) with transfer function tf (tf_protein's points,
 * rescaled for the sample type). */
static void variant_options(wcast_render_options *ro, const wcast_tf_point *tf, unsigned mode)
{
    default_options(ro);
    ro->tf_points = tf;
    ro->mode = (mode & 4) ? WCAST_MODE_ADAPTIVE : WCAST_MODE_UNIFORM;
    ro->skip_empty = (mode >> 1) & 1;
    ro->shading = mode & 1;
}

typedef struct image {
    uint32_t w, h;
    uint8_t *rgba;
    uint32_t *samples;
    float *mean_level;
    wcast_counters counters;
    wcast_status status;
} image;

static void image_free(image *im)
{
    free(im->rgba);
    free(im->samples);
    free(im->mean_level);
    memset(im, 0, sizeof *im);
}

/* Renders a whole w x h image on one thread; reports failures. */
/* >= 0: render() runs the ray loops of this variant (renderer.isa). */
static int force_isa = -1;
/* >= 0: render() has the AVX2 packets load lane by lane (1) or gather (0). */
static int force_lane_loads = -1;
/* >= 0: render() turns the occupancy bounds on (1) or off (0). */
static int force_bounds = -1;
/* 0: render() turns the routing of rays between the adaptive and the
 * uniform loop off (renderer.stepping_count 0); otherwise the default. */
static int force_routing = -1;
/* > 0: render() asks for tiles of this size (wcast_image_options.tile_size). */
static int force_tile_size = 0;
/* 1: the bounds walk every node down to its leaves (no small-node boxes). */
static int force_leaves = 0;
/* 1: render() asks for no counters (im.counters stays zero). */
static int force_uncounted = 0;
/* 1: render() asks for nothing but the pixels: no counters, no per-pixel
 * samples or levels (which lets the renderer sample points that it would
 * otherwise cut from the rays, as a caller's timed frames do). */
static int force_bare = 0;
/* 1: render() zeroes the renderer's precomputed gradients (shading 2), so a
 * test can see that the packets read them. */
static int force_zero_gradients = 0;
/* 1: render() clears renderer.nothing_to_skip, so that the skipping paths
 * run even where no block is empty (as on the occupancy test's random
 * volumes); test_nothing_to_skip renders with 0, as a caller's renderer does. */
static int force_skip_paths = 1;

static image render(const wcast_volume *vol, const wcast_index *ix, const wcast_render_options *ro,
                    const wcast_camera *cam, uint32_t w, uint32_t h)
{
    image im;
    wcast_renderer *r = NULL;
    wcast_frame fr;
    wcast_image_options io;
    wcast_error err;
    memset(&im, 0, sizeof im);
    im.w = w;
    im.h = h;
    im.rgba = (uint8_t *)calloc((size_t)w * h, 4);
    im.samples = (uint32_t *)calloc((size_t)w * h, sizeof *im.samples);
    im.mean_level = (float *)calloc((size_t)w * h, sizeof *im.mean_level);
    wcast_error_init(&err);
    im.status = wcast_renderer_create(vol, ix, ro, &r, &err);
    if (im.status == WCAST_OK) {
        if (force_isa >= 0) r->isa = (uint32_t)force_isa;
        if (force_lane_loads >= 0) r->lane_loads = (uint32_t)force_lane_loads;
        if (force_bounds >= 0) wcast__renderer_use_bounds(r, (uint32_t)force_bounds);
        if (force_leaves) r->occupancy.small_node = 0;
        if (force_routing == 0) r->stepping_count = 0;
        if (force_skip_paths) r->nothing_to_skip = 0;
        if (force_zero_gradients && r->gradients)
            memset(r->gradients, 0, r->volume->voxels * sizeof *r->gradients);
        wcast_frame_init(&fr, w, h, im.rgba);
        fr.samples = force_bare ? NULL : im.samples;
        fr.mean_level = force_bare ? NULL : im.mean_level;
        wcast_image_options_init(&io);
        io.threads = 1;
        if (force_tile_size > 0) io.tile_size = (uint32_t)force_tile_size;
        im.status = wcast_render_image(r, cam, &fr, &io,
                                       force_uncounted || force_bare ? NULL : &im.counters, &err);
    }
    if (im.status != WCAST_OK) fprintf(stderr, "render: %s\n", err.message);
    wcast_renderer_destroy(r);
    return im;
}

static int same_pixels(const image *a, const image *b)
{
    return a->w == b->w && a->h == b->h &&
           memcmp(a->rgba, b->rgba, (size_t)a->w * a->h * 4) == 0;
}

static int max_channel_diff(const image *a, const image *b)
{
    size_t i, n = (size_t)a->w * a->h * 4;
    int m = 0;
    for (i = 0; i < n; i++) {
        int d = abs((int)a->rgba[i] - (int)b->rgba[i]);
        if (d > m) m = d;
    }
    return m;
}

static double mean_sq_diff(const image *a, const image *b)
{
    size_t i, n = (size_t)a->w * a->h * 4;
    double s = 0.0;
    for (i = 0; i < n; i++) {
        double d = (double)a->rgba[i] - (double)b->rgba[i];
        s += d * d;
    }
    return s / (double)n;
}

/* Number of pixels whose colour differs from the (opaque black) background. */
static size_t lit_pixels(const image *im)
{
    size_t i, n = (size_t)im->w * im->h, lit = 0;
    for (i = 0; i < n; i++)
        if (im->rgba[4 * i] || im->rgba[4 * i + 1] || im->rgba[4 * i + 2]) lit++;
    return lit;
}

static int counters_add_up(const wcast_counters *c)
{
    uint64_t sum = 0;
    uint32_t l;
    for (l = 0; l < WCAST_LEVEL_COUNT; l++) sum += c->samples_per_level[l];
    return sum == c->samples &&
           c->samples + c->skipped_empty + c->skipped_adaptive == c->grid_points &&
           c->rays_hit <= c->rays && c->rays_terminated <= c->rays_hit;
}

static void write_ppm(const char *path, const image *im)
{
    FILE *f = fopen(path, "wb");
    size_t i;
    if (!f) return;
    fprintf(f, "P6\n%u %u\n255\n", (unsigned)im->w, (unsigned)im->h);
    for (i = 0; i < (size_t)im->w * im->h; i++) fwrite(im->rgba + 4 * i, 1, 3, f);
    fclose(f);
}

static wcast_camera orbit(const wcast_volume *vol, float az, float el, float zoom, float fov)
{
    wcast_camera cam;
    wcast_camera_orbit(vol, az, el, zoom, fov, &cam, NULL);
    return cam;
}

/* ---- the brute-force reference -------------------------------------------- */

/* Value at voxel coordinates p by trilinear interpolation in double,
 * clamped into the box of voxel centres. */
static double ref_value(const wcast_volume *v, const double p[3])
{
    double q[3], f[3], s = 0.0;
    int64_t c[3];
    int a, corner;
    for (a = 0; a < 3; a++) {
        double top = (double)v->dims[a] - 1.0;
        q[a] = p[a] < 0.0 ? 0.0 : p[a] > top ? top : p[a];
        c[a] = (int64_t)floor(q[a]);
        if (c[a] > (int64_t)v->dims[a] - 2) c[a] = (int64_t)v->dims[a] - 2;
        if (c[a] < 0) c[a] = 0;
        f[a] = q[a] - (double)c[a];
    }
    for (corner = 0; corner < 8; corner++) {
        double w = 1.0;
        int64_t idx[3];
        for (a = 0; a < 3; a++) {
            int bit = (corner >> a) & 1;
            idx[a] = c[a] + bit;
            if (idx[a] > (int64_t)v->dims[a] - 1) idx[a] = (int64_t)v->dims[a] - 1;
            w *= bit ? f[a] : 1.0 - f[a];
        }
        s += w * wcast__volume_value(v, (size_t)idx[0] +
                                            v->dims[0] * ((size_t)idx[1] + v->dims[1] * (size_t)idx[2]));
    }
    return s;
}

/* The reference's ray/box clipping in voxel units: o and dv get the ray's
 * origin and direction in voxels, [*t_enter, *t_exit] is narrowed to the box
 * of voxel centres; returns 0 if the ray runs parallel to and outside a face. */
static int ref_clip(const wcast_volume *v, const double origin[3], const double dir[3],
                    double o[3], double dv[3], double *t_enter, double *t_exit)
{
    int a, hit = 1;
    for (a = 0; a < 3; a++) {
        double top = (double)v->dims[a] - 1.0;
        o[a] = origin[a] / v->spacing[a];
        dv[a] = dir[a] / v->spacing[a];
        if (dv[a] != 0.0) {
            double t1 = -o[a] / dv[a], t2 = (top - o[a]) / dv[a];
            if (t1 > t2) {
                double t = t1;
                t1 = t2;
                t2 = t;
            }
            if (t1 > *t_enter) *t_enter = t1;
            if (t2 < *t_exit) *t_exit = t2;
        } else if (o[a] < 0.0 || o[a] > top) {
            hit = 0;
        }
    }
    return hit;
}

/* One pixel, from the documented model: grid t_i = t0 + i*d, nearest of
 * WCAST__TF_ENTRIES entries over [min, max], alpha = 1 - (1 - a)^(2^L d /
 * unit) by pow(), headlight shading, front-to-back, over the background.
 * Writes the RGBA pixel as doubles in [0, 1] and returns the samples. */
static uint64_t ref_pixel(const wcast_volume *v, const wcast_index *ix,
                          const wcast_render_options *ro, const wcast_camera *cam, uint32_t w,
                          uint32_t h, uint32_t x, uint32_t y, double out[4])
{
    wcast__view view;
    double origin[3], dir[3], o[3], dv[3], t_enter = -HUGE_VAL, t_exit = HUGE_VAL;
    double smin = v->spacing[0], d, unit, range = v->max_value - v->min_value;
    double cr = 0, cg = 0, cb = 0, tr = 1.0, stop;
    const uint32_t entries = WCAST__TF_ENTRIES;
    int64_t k, k0, k1;
    uint64_t samples = 0;
    int a, hit = 1;
    uint32_t max_level = ro->max_level;
    if (v->spacing[1] < smin) smin = v->spacing[1];
    if (v->spacing[2] < smin) smin = v->spacing[2];
    d = (double)ro->step_voxels * smin;
    unit = ro->opacity_unit_distance > 0.0f ? ro->opacity_unit_distance : smin;
    stop = ro->early_termination >= 1.0f ? -1.0 : 1.0 - ro->early_termination;
    if (ix && ix->max_level < max_level) max_level = ix->max_level;

    wcast__view_setup(cam, v, w, h, &view);
    wcast__view_ray(&view, x, y, origin, dir);
    hit = ref_clip(v, origin, dir, o, dv, &t_enter, &t_exit);
    if (cam->projection == WCAST_PROJECTION_PERSPECTIVE && t_enter < 0.0) t_enter = 0.0;
    k0 = (int64_t)ceil(t_enter / d);
    k1 = (int64_t)floor(t_exit / d);
    for (k = k0; hit && t_enter <= t_exit && k <= k1;) {
        double p[3], value, e, c[4], alpha, rgb[3];
        uint32_t level = 0, entry;
        for (a = 0; a < 3; a++) p[a] = o[a] + (double)k * d * dv[a];
        value = ref_value(v, p);
        e = range > 0.0 ? (value - v->min_value) / range * (entries - 1) : 0.0;
        e = floor(e + 0.5);
        if (e < 0) e = 0;
        if (e > entries - 1) e = entries - 1;
        entry = (uint32_t)e;
        wcast__tf_eval(ro->tf_points, ro->tf_point_count,
                       range > 0.0 ? v->min_value + range * entry / (entries - 1) : v->min_value, c);
        if (ix) {
            int64_t vox[3];
            for (a = 0; a < 3; a++) {
                double top = (double)v->dims[a] - 1.0;
                double q = p[a] < 0.0 ? 0.0 : p[a] > top ? top : p[a];
                vox[a] = (int64_t)floor(q);
            }
            level = wcast__index_level_at(ix, (size_t)vox[0] + v->dims[0] * ((size_t)vox[1] +
                                                                           v->dims[1] * (size_t)vox[2]));
            if (level > max_level) level = max_level;
        }
        alpha = 1.0 - pow(1.0 - c[3], ldexp(d / unit, (int)level));
        for (a = 0; a < 3; a++) rgb[a] = c[a] * alpha;
        if (ro->shading && alpha > 0.0) {
            double g[3], g2 = 0.0, nl = 0.0, diffuse = 1.0, spec = 0.0, kk;
            for (a = 0; a < 3; a++) {
                double pp[3], pm[3];
                memcpy(pp, p, sizeof pp);
                memcpy(pm, p, sizeof pm);
                /* the renderer differences around the clamped point */
                {
                    int b;
                    for (b = 0; b < 3; b++) {
                        double top = (double)v->dims[b] - 1.0;
                        pp[b] = pm[b] = p[b] < 0.0 ? 0.0 : p[b] > top ? top : p[b];
                    }
                }
                pp[a] += 1.0;
                pm[a] -= 1.0;
                g[a] = (ref_value(v, pp) - ref_value(v, pm)) / (2.0 * v->spacing[a]);
                g2 += g[a] * g[a];
                nl += g[a] * -dir[a];
            }
            if (g2 > 0.0) {
                diffuse = fabs(nl) / sqrt(g2);
                if (diffuse > 1.0) diffuse = 1.0;
                spec = pow(diffuse, 32.0);
            }
            kk = 0.25 + 0.65 * diffuse;
            for (a = 0; a < 3; a++) rgb[a] = rgb[a] * kk + 0.35 * spec * alpha;
        }
        cr += tr * rgb[0];
        cg += tr * rgb[1];
        cb += tr * rgb[2];
        tr *= 1.0 - alpha;
        samples++;
        if (tr <= stop) break;
        k += (int64_t)1 << level;
    }
    {
        double keep = tr * ro->background[3];
        out[0] = cr + keep * ro->background[0];
        out[1] = cg + keep * ro->background[1];
        out[2] = cb + keep * ro->background[2];
        out[3] = (1.0 - tr) + keep;
        for (a = 0; a < 4; a++) out[a] = out[a] < 0 ? 0 : out[a] > 1 ? 1 : out[a];
    }
    return samples;
}

/* Compares every `every`-th pixel of a render with the reference. The
 * renderer works in float: positions to ~1e-5 voxel, colours to ~1e-6, so
 * after rounding to 8 bits a channel may differ by 1 level, never more. */
static void check_against_reference(const char *what, const wcast_volume *v,
                                    const wcast_index *ix, const wcast_render_options *ro,
                                    const wcast_camera *cam, uint32_t w, uint32_t h,
                                    uint32_t every)
{
    image im = render(v, ix, ro, cam, w, h);
    uint32_t x, y;
    int worst = 0;
    size_t sample_mismatch = 0, checked = 0, lit = 0;
    CHECK(im.status == WCAST_OK, "%s: render failed", what);
    for (y = 0; y < h; y += every)
        for (x = 0; x < w; x += every) {
            double ref[4];
            uint64_t s = ref_pixel(v, ix, ro, cam, w, h, x, y, ref);
            const uint8_t *px = im.rgba + 4 * ((size_t)y * w + x);
            int c;
            for (c = 0; c < 4; c++) {
                int diff = abs((int)px[c] - (int)floor(ref[c] * 255.0 + 0.5));
                if (diff > worst) worst = diff;
            }
            if (px[0] || px[1] || px[2]) lit++;
            /* Without skipping the renderer samples exactly where the model does. */
            if (!ro->skip_empty && s != im.samples[(size_t)y * w + x]) sample_mismatch++;
            checked++;
        }
    CHECK(worst <= 1, "%s: a pixel differs from the reference by %d levels", what, worst);
    CHECK(sample_mismatch == 0, "%s: %zu of %zu pixels took other samples than the reference",
          what, sample_mismatch, checked);
    /* A reference check on a black image proves little. */
    CHECK(lit > checked / 10, "%s: only %zu of %zu checked pixels are lit", what, lit, checked);
    image_free(&im);
}

/* ---- the tests -------------------------------------------------------------- */

static void check_skip_lossless(const char *what, const wcast_volume *vol,
                                const wcast_render_options *base, const wcast_camera *cam);

static void test_reference(const wcast_volume *vol, const wcast_volume *vol_f32,
                           const wcast_volume *vol_i16, const wcast_volume *vol_u16,
                           const wcast_tf_point *tf_f32, const wcast_tf_point *tf_i16,
                           const wcast_tf_point *tf_u16)
{
    wcast_render_options ro;
    wcast_camera ortho = orbit(vol, 30.0f, 20.0f, 1.6f, 0.0f);
    wcast_camera persp = orbit(vol, -50.0f, 35.0f, 1.4f, 40.0f);
    uint8_t *levels = (uint8_t *)malloc(vol->voxels);
    wcast_index *ix;
    size_t i;

    default_options(&ro);
    check_against_reference("uniform ortho u8", vol, NULL, &ro, &ortho, 48, 48, quick ? 6 : 3);
    check_against_reference("uniform persp u8", vol, NULL, &ro, &persp, 48, 40, 3);
    if (quick) {
        free(levels);
        return;
    }
    ro.shading = 1;
    check_against_reference("shaded persp u8", vol, NULL, &ro, &persp, 48, 40, 3);
    ro.shading = 0;
    ro.early_termination = 1.0f;
    ro.step_voxels = 0.3f;
    ro.background[0] = 0.2f;
    ro.background[1] = 0.4f;
    ro.background[2] = 0.6f;
    ro.background[3] = 0.5f;
    check_against_reference("no ET, step 0.3, grey bg", vol, NULL, &ro, &ortho, 40, 40, 3);

    default_options(&ro);
    ro.tf_points = tf_f32;
    check_against_reference("uniform persp f32", vol_f32, NULL, &ro, &persp, 40, 40, 3);
    ro.tf_points = tf_i16;
    ro.shading = 1;
    check_against_reference("shaded ortho i16", vol_i16, NULL, &ro, &ortho, 40, 40, 3);

    /* uint16, CT-like range: the fourth sample type. */
    default_options(&ro);
    ro.tf_points = tf_u16;
    check_against_reference("uniform ortho u16", vol_u16, NULL, &ro, &ortho, 40, 40, 3);
    ro.skip_empty = 1;
    check_against_reference("skip persp u16", vol_u16, NULL, &ro, &persp, 40, 40, 3);
    check_skip_lossless("skip u16", vol_u16, &ro, &persp);

    /* Adaptive with a varied hand-made index (levels 0..3 by 4^3 blocks). */
    for (i = 0; i < vol->voxels; i++) {
        size_t x = i % N64, y = (i / N64) % N64, z = i / (N64 * N64);
        levels[i] = (uint8_t)(((x / 4) * 7 + (y / 4) * 3 + (z / 4) * 5) % 4);
    }
    ix = make_index(vol, levels);
    default_options(&ro);
    ro.mode = WCAST_MODE_ADAPTIVE;
    check_against_reference("adaptive ortho varied index", vol, ix, &ro, &ortho, 48, 48, 3);
    ro.max_level = 2;
    ro.shading = 1;
    check_against_reference("adaptive persp cap 2 shaded", vol, ix, &ro, &persp, 48, 40, 3);
    wcast_index_destroy(ix);
    free(levels);
}

/* Every block the map calls empty holds only values the TF makes
 * transparent (brute force over its voxels and apron), and some are empty. */
static void check_block_map(const char *what, const wcast_volume *vol,
                            const wcast_render_options *base)
{
    wcast_render_options opts = *base;
    const wcast_render_options *ro = &opts;
    wcast_renderer *r = NULL;
    uint32_t b[3];
    size_t empty = 0, wrong = 0, total = 0;
    opts.skip_empty = 1;
    CHECK(wcast_renderer_create(vol, NULL, ro, &r, NULL) == WCAST_OK, "%s: create", what);
    if (!r) return;
    for (b[2] = 0; b[2] < r->block_dims[2]; b[2]++)
        for (b[1] = 0; b[1] < r->block_dims[1]; b[1]++)
            for (b[0] = 0; b[0] < r->block_dims[0]; b[0]++) {
                size_t id = b[0] + r->block_dims[0] * (b[1] + (size_t)r->block_dims[1] * b[2]);
                uint32_t x, y, z;
                total++;
                if (!r->block_empty[id]) continue;
                empty++;
                for (z = b[2] * WCAST__BLOCK; z <= b[2] * WCAST__BLOCK + WCAST__BLOCK && z < vol->dims[2]; z++)
                    for (y = b[1] * WCAST__BLOCK; y <= b[1] * WCAST__BLOCK + WCAST__BLOCK && y < vol->dims[1]; y++)
                        for (x = b[0] * WCAST__BLOCK; x <= b[0] * WCAST__BLOCK + WCAST__BLOCK && x < vol->dims[0]; x++) {
                            double c[4];
                            wcast__tf_eval(ro->tf_points, ro->tf_point_count,
                                           wcast__volume_value(
                                               vol, x + vol->dims[0] * ((size_t)y +
                                                                        vol->dims[1] * (size_t)z)),
                                           c);
                            if (c[3] > 0.0) wrong++;
                        }
            }
    CHECK(wrong == 0, "%s: %zu voxels in 'empty' blocks are visible", what, wrong);
    CHECK(empty > 0 && empty < total, "%s: %zu of %zu blocks empty", what, empty, total);
    /* The stored distance k of each block is the chessboard distance to the
     * nearest occupied block, capped at WCAST__BLOCK_DIST_CAP: brute force
     * over the cube of radius k around it (nothing occupied nearer than k,
     * and one at k unless k is the cap). */
    wrong = 0;
    for (b[2] = 0; b[2] < r->block_dims[2]; b[2]++)
        for (b[1] = 0; b[1] < r->block_dims[1]; b[1]++)
            for (b[0] = 0; b[0] < r->block_dims[0]; b[0]++) {
                size_t id = b[0] + r->block_dims[0] * (b[1] + (size_t)r->block_dims[1] * b[2]);
                uint32_t o[3], lo[3], hi[3], k = r->block_empty[id], a;
                uint32_t best = WCAST__BLOCK_DIST_CAP;
                for (a = 0; a < 3; a++) {
                    lo[a] = b[a] > k ? b[a] - k : 0;
                    hi[a] = b[a] + k < r->block_dims[a] ? b[a] + k : r->block_dims[a] - 1;
                }
                for (o[2] = lo[2]; o[2] <= hi[2]; o[2]++)
                    for (o[1] = lo[1]; o[1] <= hi[1]; o[1]++)
                        for (o[0] = lo[0]; o[0] <= hi[0]; o[0]++) {
                            uint32_t d = 0;
                            if (r->block_empty[o[0] + r->block_dims[0] *
                                                          (o[1] + (size_t)r->block_dims[1] * o[2])])
                                continue;
                            for (a = 0; a < 3; a++) {
                                uint32_t g = b[a] > o[a] ? b[a] - o[a] : o[a] - b[a];
                                if (g > d) d = g;
                            }
                            if (d < best) best = d;
                        }
                if (k > WCAST__BLOCK_DIST_CAP || k != best) wrong++;
            }
    CHECK(wrong == 0, "%s: %zu blocks with a wrong distance to the nearest occupied one", what,
          wrong);
    wcast_renderer_destroy(r);
}

static void check_skip_lossless(const char *what, const wcast_volume *vol,
                                const wcast_render_options *base, const wcast_camera *cam)
{
    wcast_render_options ro = *base;
    image a, b;
    ro.skip_empty = 0;
    a = render(vol, NULL, &ro, cam, 64, 64);
    ro.skip_empty = 1;
    b = render(vol, NULL, &ro, cam, 64, 64);
    CHECK(a.status == WCAST_OK && b.status == WCAST_OK, "%s: render", what);
    CHECK(same_pixels(&a, &b), "%s: skipping changed the image (max diff %d)", what,
          max_channel_diff(&a, &b));
    CHECK(a.counters.grid_points == b.counters.grid_points,
          "%s: grid points %llu vs %llu", what, (unsigned long long)a.counters.grid_points,
          (unsigned long long)b.counters.grid_points);
    CHECK(b.counters.skipped_empty > 0 && b.counters.samples < a.counters.samples,
          "%s: skipping skipped nothing (%llu of %llu)", what,
          (unsigned long long)b.counters.skipped_empty, (unsigned long long)a.counters.samples);
    CHECK(a.counters.skipped_empty == 0 && counters_add_up(&a.counters) &&
              counters_add_up(&b.counters),
          "%s: counters do not add up", what);
    CHECK(a.counters.rays_terminated == b.counters.rays_terminated,
          "%s: terminations differ", what);
    CHECK(lit_pixels(&a) > 64, "%s: image nearly black", what);
    image_free(&a);
    image_free(&b);
}

static void test_skipping(const wcast_volume *vol, const wcast_volume *vol_f32,
                          const wcast_volume *vol_i16, const wcast_tf_point *tf_f32,
                          const wcast_tf_point *tf_i16)
{
    wcast_render_options ro;
    wcast_camera cams[5];
    wcast_camera axis;
    int c;
    cams[0] = orbit(vol, 30.0f, 20.0f, 1.0f, 0.0f);
    cams[1] = orbit(vol, -120.0f, -40.0f, 1.5f, 35.0f);
    /* Rays parallel to the x axis, through voxel centres and block faces. */
    cams[2] = orbit(vol, 0.0f, 0.0f, 1.0f, 0.0f);
    cams[3] = orbit(vol, 90.0f, 0.0f, 2.0f, 50.0f);
    cams[4] = orbit(vol, 45.0f, 35.26439f, 1.2f, 0.0f); /* along the diagonal */
    default_options(&ro);
    for (c = 0; c < (quick ? 1 : 5); c++) {
        char what[64];
        snprintf(what, sizeof what, "skip u8 camera %d", c);
        check_skip_lossless(what, vol, &ro, &cams[c]);
        ro.shading = 1;
        snprintf(what, sizeof what, "skip u8 shaded camera %d", c);
        check_skip_lossless(what, vol, &ro, &cams[c]);
        ro.shading = 0;
    }
    /* An orthographic camera whose rays run exactly along block faces
     * (x = 8, 16, ... in voxel units): the case a geometric jump gets wrong. */
    wcast_camera_init(&axis);
    axis.eye[0] = 31.5f; axis.eye[1] = 31.5f; axis.eye[2] = 200.0f;
    axis.target[0] = 31.5f; axis.target[1] = 31.5f; axis.target[2] = 31.5f;
    axis.up[0] = 0.0f; axis.up[1] = 1.0f; axis.up[2] = 0.0f;
    axis.ortho_height = 64.0f; /* 64 px: pixel centres at 0, 1, ..., 63 */
    check_skip_lossless("skip u8 rays on block faces", vol, &ro, &axis);
    ro.early_termination = 1.0f;
    check_skip_lossless("skip u8 no early termination", vol, &ro, &cams[1]);
    check_block_map("block map u8", vol, &ro);

    default_options(&ro);
    ro.tf_points = tf_f32;
    check_skip_lossless("skip f32", vol_f32, &ro, &cams[0]);
    check_skip_lossless("skip f32 persp", vol_f32, &ro, &cams[1]);
    check_block_map("block map f32", vol_f32, &ro);
    ro.tf_points = tf_i16;
    ro.shading = 1;
    check_skip_lossless("skip i16", vol_i16, &ro, &cams[0]);
    check_skip_lossless("skip i16 persp", vol_i16, &ro, &cams[3]);
    check_block_map("block map i16", vol_i16, &ro);
}

/* ADAPTIVE with skipping: the block map flags exactly the occupied blocks
 * whose points may read a level > 0 (brute force over each block's voxels
 * and apron); with such blocks the adaptive loop runs and the grid is the
 * uniform one; an index stepping only through empty space is recognised
 * and rendered by the uniform loop, identical (pixels and counters) to
 * uniform + skipping. */
/* The stepping flags of the block map only spare index reads: with every
 * occupied block flagged (the index read at every sample) the frame must be
 * the same bits, in both loop implementations. */
static void flags_spare_reads(const char *what, wcast_renderer *r, const wcast_camera *cam,
                              uint32_t w, uint32_t h)
{
    size_t nb = (size_t)r->block_dims[0] * r->block_dims[1] * r->block_dims[2], k;
    int isa;
    for (isa = 0; isa <= (int)wcast__caster_best_isa(); isa++) {
        uint8_t *rgba_a = (uint8_t *)calloc((size_t)w * h, 4), *rgba_b = (uint8_t *)calloc((size_t)w * h, 4);
        uint8_t *saved = (uint8_t *)malloc(nb);
        wcast_frame fa, fb;
        wcast_counters ca, cb;
        int ok = rgba_a && rgba_b && saved;
        r->isa = (uint32_t)isa;
        if (ok) {
            memcpy(saved, r->block_empty, nb);
            wcast_frame_init(&fa, w, h, rgba_a);
            wcast_frame_init(&fb, w, h, rgba_b);
            ok = wcast_render_image(r, cam, &fa, NULL, &ca, NULL) == WCAST_OK;
            for (k = 0; k < nb; k++)
                if (!r->block_empty[k]) r->block_empty[k] = (uint8_t)WCAST__BLOCK_STEPS;
            ok = ok && wcast_render_image(r, cam, &fb, NULL, &cb, NULL) == WCAST_OK;
            memcpy(r->block_empty, saved, nb);
            ok = ok && memcmp(rgba_a, rgba_b, (size_t)w * h * 4) == 0 &&
                 memcmp(&ca, &cb, sizeof ca) == 0;
        }
        CHECK(ok, "%s, isa %d: flagging every occupied block as stepping changes the frame", what,
              isa);
        free(rgba_a);
        free(rgba_b);
        free(saved);
    }
    r->isa = wcast__caster_best_isa();
}

/* Levels 0..3 by 4^3 voxel blocks, everywhere, shifted by a voxel in x:
 * empty-space blocks whose corner voxels lie in one patch get its level,
 * the others (across an x boundary) the flag. */
static uint8_t patch_level(const wcast_volume *vol, size_t i)
{
    size_t x = i % vol->dims[0], y = (i / vol->dims[0]) % vol->dims[1];
    size_t z = i / ((size_t)vol->dims[0] * vol->dims[1]);
    return (uint8_t)((((x + 1) / 4) * 7 + (y / 4) * 3 + (z / 4) * 5) % 4);
}

/* A transfer function that shows every value leaves skipping nothing to
 * skip: the renderer recognises it (nothing_to_skip) and its frames are
 * those without skipping, same pixels and counters, in the uniform mode
 * and in the adaptive one whose index never steps, orthographic and
 * perspective; an index that steps keeps the skipping paths (the map holds
 * its levels), and so does a transfer function hiding some blocks. */
static void test_nothing_to_skip(const wcast_volume *vol)
{
    static const wcast_tf_point all_visible[3] = {
        {0.0f, 0.1f, 0.2f, 0.9f, 0.02f},
        {120.0f, 0.9f, 0.6f, 0.2f, 0.1f},
        {255.0f, 1.0f, 1.0f, 1.0f, 0.6f}};
    const wcast_camera cams[2] = {orbit(vol, 30.0f, 20.0f, 1.0f, 0.0f),
                                  orbit(vol, -120.0f, -40.0f, 1.5f, 35.0f)};
    uint8_t *levels = (uint8_t *)calloc(vol->voxels, 1);
    wcast_index *flat, *varied;
    wcast_render_options ro;
    wcast_renderer *r = NULL;
    size_t i;
    int c, variant;
    CHECK(levels != NULL, "nothing to skip: out of memory");
    if (!levels) return;
    flat = make_index(vol, levels);
    for (i = 0; i < vol->voxels; i++) levels[i] = patch_level(vol, i);
    varied = make_index(vol, levels);
    free(levels);
    /* variant: bit 0 shading, bit 1 adaptive (the flat index), bit 2 skip_empty 2 */
    for (variant = 0; variant < (quick ? 2 : 8); variant++) {
        const wcast_index *ix = (variant & 2) ? flat : NULL;
        default_options(&ro);
        ro.tf_points = all_visible;
        ro.tf_point_count = 3;
        ro.shading = (uint32_t)(variant & 1);
        ro.mode = (variant & 2) ? WCAST_MODE_ADAPTIVE : WCAST_MODE_UNIFORM;
        ro.skip_empty = (variant & 4) ? 2u : 1u;
        CHECK(wcast_renderer_create(vol, ix, &ro, &r, NULL) == WCAST_OK,
              "nothing to skip, variant %d: renderer", variant);
        if (r)
            CHECK(r->nothing_to_skip, "nothing to skip, variant %d: not recognised", variant);
        wcast_renderer_destroy(r);
        r = NULL;
        for (c = 0; c < 2; c++) {
            image a, b;
            wcast_render_options off = ro;
            off.skip_empty = 0;
            force_skip_paths = 0;
            a = render(vol, ix, &off, &cams[c], 48, 48);
            b = render(vol, ix, &ro, &cams[c], 48, 48);
            force_skip_paths = 1;
            CHECK(a.status == WCAST_OK && b.status == WCAST_OK &&
                      same_pixels(&a, &b) &&
                      memcmp(&a.counters, &b.counters, sizeof a.counters) == 0 &&
                      b.counters.skipped_empty == 0 && b.counters.samples > 0,
                  "nothing to skip, variant %d camera %d: not the frame without skipping "
                  "(max diff %d, samples %llu vs %llu)", variant, c, max_channel_diff(&a, &b),
                  (unsigned long long)a.counters.samples, (unsigned long long)b.counters.samples);
            image_free(&a);
            image_free(&b);
        }
    }
    /* An index that steps: the map stays (its levels are read there). */
    default_options(&ro);
    ro.tf_points = all_visible;
    ro.tf_point_count = 3;
    ro.mode = WCAST_MODE_ADAPTIVE;
    ro.skip_empty = 1;
    CHECK(wcast_renderer_create(vol, varied, &ro, &r, NULL) == WCAST_OK && r &&
              r->adaptive_loop && !r->nothing_to_skip,
          "nothing to skip, stepping index: the skipping paths (and its levels) were dropped");
    wcast_renderer_destroy(r);
    r = NULL;
    /* Something to skip (tf_protein hides the low values around the
     * protein): the map and the bounds stay. */
    default_options(&ro);
    ro.skip_empty = 1;
    CHECK(wcast_renderer_create(vol, NULL, &ro, &r, NULL) == WCAST_OK && r &&
              !r->nothing_to_skip,
          "something to skip: skipping was turned off");
    wcast_renderer_destroy(r);
    wcast_index_destroy(flat);
    wcast_index_destroy(varied);
}

static void test_adaptive_skip_loop(const wcast_volume *vol)
{
    wcast_render_options ro;
    wcast_camera cam = orbit(vol, 30.0f, 20.0f, 1.0f, 35.0f);
    wcast_renderer *r = NULL, *ru = NULL;
    uint8_t *levels = (uint8_t *)malloc(vol->voxels);
    wcast_index *ix;
    image uni, uni_skip, ada_skip;
    size_t i, wrong = 0, stepping = 0, uniform = 0;
    uint32_t b[3];
    if (!levels) return;
    default_options(&ro);
    ro.early_termination = 1.0f;
    uni = render(vol, NULL, &ro, &cam, 64, 64);
    ro.skip_empty = 1;
    uni_skip = render(vol, NULL, &ro, &cam, 64, 64);
    CHECK(wcast_renderer_create(vol, NULL, &ro, &ru, NULL) == WCAST_OK, "uniform skip renderer");

    for (i = 0; i < vol->voxels; i++) levels[i] = patch_level(vol, i);
    ix = make_index(vol, levels);
    ro.mode = WCAST_MODE_ADAPTIVE;
    ro.max_level = 2;
    CHECK(ix && wcast_renderer_create(vol, ix, &ro, &r, NULL) == WCAST_OK, "adaptive skip renderer");
    if (r && ru) {
        for (b[2] = 0; b[2] < r->block_dims[2]; b[2]++)
            for (b[1] = 0; b[1] < r->block_dims[1]; b[1]++)
                for (b[0] = 0; b[0] < r->block_dims[0]; b[0]++) {
                    size_t id = b[0] + r->block_dims[0] * (b[1] + (size_t)r->block_dims[1] * b[2]);
                    uint32_t x, y, z, low = 255, high = 0, expect, hi[3], a;
                    /* A point reads the level at its cell's corner: voxels 2b .. 2b + 1
                     * per axis; on the volume's top face the last voxel, in the block
                     * holding the last cell. */
                    for (a = 0; a < 3; a++) {
                        uint32_t last_cell = vol->dims[a] - 2;
                        hi[a] = b[a] * WCAST__BLOCK + WCAST__BLOCK - 1;
                        if (hi[a] >= last_cell) hi[a] = last_cell + 1;
                    }
                    for (z = b[2] * WCAST__BLOCK; z <= hi[2]; z++)
                        for (y = b[1] * WCAST__BLOCK; y <= hi[1]; y++)
                            for (x = b[0] * WCAST__BLOCK; x <= hi[0]; x++) {
                                uint32_t l = levels[x + vol->dims[0] * ((size_t)y + vol->dims[1] * (size_t)z)];
                                l = l < ro.max_level ? l : ro.max_level;
                                if (l < low) low = l;
                                if (l > high) high = l;
                            }
                    /* Empty blocks keep their distance; occupied ones get their one
                     * level (1..3) if all the levels read there are the same, else
                     * the flag (0 if all are 0). */
                    expect = ru->block_empty[id] ? ru->block_empty[id]
                             : high == 0          ? 0
                             : low == high && high <= 3 ? high << WCAST__BLOCK_LEVEL_SHIFT
                                                  : WCAST__BLOCK_STEPS;
                    if (r->block_empty[id] != expect) wrong++;
                    stepping += r->block_empty[id] == WCAST__BLOCK_STEPS;
                    uniform += (r->block_empty[id] & WCAST__BLOCK_LEVEL_MASK) != 0;
                }
        CHECK(wrong == 0 && stepping > 0 && uniform > 0,
              "adaptive block map: %zu blocks wrong, %zu stepping, %zu of one level > 0", wrong,
              stepping, uniform);
        CHECK(r->adaptive_loop == 1, "stepping blocks, yet the adaptive loop is off");
        flags_spare_reads("4^3 patches", r, &cam, 64, 64);
    }
    wcast_renderer_destroy(r);
    r = NULL;
    {
        /* Levels that change from voxel to voxel (a hash), so a block's
         * flag depends on each voxel its points read. */
        wcast_index *fine;
        for (i = 0; i < vol->voxels; i++) levels[i] = (uint8_t)((i * 2654435761u >> 13) % 4);
        fine = make_index(vol, levels);
        CHECK(fine && wcast_renderer_create(vol, fine, &ro, &r, NULL) == WCAST_OK,
              "fine-grained index renderer");
        if (r) flags_spare_reads("voxel-fine levels", r, &cam, 64, 64);
        wcast_renderer_destroy(r);
        r = NULL;
        wcast_index_destroy(fine);
        {
            /* One level everywhere, but above the 3 a block byte holds: every
             * occupied block must keep the flag (the index read). */
            size_t occupied = 0, flagged = 0, k, nb;
            for (i = 0; i < vol->voxels; i++) levels[i] = 5;
            fine = make_index(vol, levels);
            ro.max_level = 6;
            CHECK(fine && wcast_renderer_create(vol, fine, &ro, &r, NULL) == WCAST_OK,
                  "level-5 index renderer");
            if (r) {
                nb = (size_t)r->block_dims[0] * r->block_dims[1] * r->block_dims[2];
                for (k = 0; k < nb; k++) {
                    if (r->block_empty[k] & WCAST__BLOCK_DIST_MASK) continue;
                    occupied++;
                    flagged += r->block_empty[k] == WCAST__BLOCK_STEPS;
                }
                CHECK(occupied > 0 && flagged == occupied,
                      "level 5 everywhere: %zu of %zu occupied blocks flagged", flagged, occupied);
                flags_spare_reads("level 5 everywhere", r, &cam, 64, 64);
            }
            wcast_renderer_destroy(r);
            r = NULL;
            wcast_index_destroy(fine);
            ro.max_level = 2;
        }
        {
            /* Odd dims: the last block's top-face points read the voxel past
             * its cells; views along the axes put ray ends on that face. */
            static uint8_t odd[33 * 33 * 33], odd_levels[33 * 33 * 33];
            static const float axes[3][2] = {{0, 0}, {90, 0}, {0, 90}};
            wcast_volume *ov;
            wcast_index *oix;
            size_t x, y, z;
            int v;
            for (z = 0; z < 33; z++)
                for (y = 0; y < 33; y++)
                    for (x = 0; x < 33; x++) {
                        size_t o = x + 33 * (y + 33 * z);
                        odd[o] = builtin_voxels[(2 * x < 63 ? 2 * x : 63) +
                                                N64 * ((2 * y < 63 ? 2 * y : 63) +
                                                       N64 * (2 * z < 63 ? 2 * z : 63))];
                        /* level 1 on the top voxel planes (and on one inner plane,
                         * so that the renderer runs the adaptive loop at all) */
                        odd_levels[o] = (uint8_t)(x == 32 || y == 32 || z == 32 || x == 5);
                    }
            ov = make_volume(WCAST_SAMPLE_UINT8, 33, 33, 33, odd, NULL);
            oix = ov ? make_index(ov, odd_levels) : NULL;
            CHECK(ov && oix && wcast_renderer_create(ov, oix, &ro, &r, NULL) == WCAST_OK,
                  "odd-dims adaptive renderer");
            for (v = 0; r && v < 3; v++) {
                wcast_camera ac = orbit(ov, axes[v][0], axes[v][1], 1.0f, 0.0f);
                flags_spare_reads("odd dims, top-face levels", r, &ac, 64, 64);
            }
            if (r) {
                /* Rays along z through the voxel centres: the column x = 32
                 * runs inside the top face. */
                wcast_camera ac;
                wcast_camera_init(&ac);
                ac.eye[0] = 16.0f; ac.eye[1] = 16.0f; ac.eye[2] = 200.0f;
                ac.target[0] = 16.0f; ac.target[1] = 16.0f; ac.target[2] = 16.0f;
                ac.up[0] = 0.0f; ac.up[1] = 1.0f; ac.up[2] = 0.0f;
                ac.ortho_height = 33.0f; /* 33 px: pixel centres at 0, 1, ..., 32 */
                flags_spare_reads("odd dims, rays in the top face", r, &ac, 33, 33);
            }
            wcast_renderer_destroy(r);
            r = NULL;
            wcast_index_destroy(oix);
            wcast_volume_destroy(ov);
        }
        for (i = 0; i < vol->voxels; i++) levels[i] = patch_level(vol, i);
    }
    ada_skip = render(vol, ix, &ro, &cam, 64, 64);
    CHECK(ada_skip.status == WCAST_OK && counters_add_up(&ada_skip.counters) &&
              ada_skip.counters.grid_points == uni.counters.grid_points &&
              ada_skip.counters.skipped_adaptive > 0 &&
              ada_skip.counters.samples < uni_skip.counters.samples,
          "varied index + skipping: grid %llu vs %llu, samples %llu vs %llu",
          (unsigned long long)ada_skip.counters.grid_points,
          (unsigned long long)uni.counters.grid_points,
          (unsigned long long)ada_skip.counters.samples,
          (unsigned long long)uni_skip.counters.samples);
    image_free(&ada_skip);
    wcast_index_destroy(ix);

    /* Level 2 only at voxels whose block and its 26 neighbours are empty
     * (distance >= 2 in the uniform map): no occupied block reads them. */
    for (i = 0; ru && i < vol->voxels; i++) {
        size_t x = i % vol->dims[0], y = (i / vol->dims[0]) % vol->dims[1];
        size_t z = i / ((size_t)vol->dims[0] * vol->dims[1]);
        size_t bx = x / WCAST__BLOCK, by = y / WCAST__BLOCK, bz = z / WCAST__BLOCK;
        if (bx >= ru->block_dims[0]) bx = ru->block_dims[0] - 1;
        if (by >= ru->block_dims[1]) by = ru->block_dims[1] - 1;
        if (bz >= ru->block_dims[2]) bz = ru->block_dims[2] - 1;
        levels[i] = ru->block_empty[bx + ru->block_dims[0] * (by + (size_t)ru->block_dims[1] * bz)] >= 2 ? 2 : 0;
    }
    ix = make_index(vol, levels);
    ro.max_level = WCAST_MAX_LEVEL;
    CHECK(ix && ix->max_level == 2 &&
              wcast_renderer_create(vol, ix, &ro, &r, NULL) == WCAST_OK && r->adaptive_loop == 0,
          "an index stepping only through empty space still runs the adaptive loop");
    wcast_renderer_destroy(r);
    ada_skip = render(vol, ix, &ro, &cam, 64, 64);
    CHECK(same_pixels(&ada_skip, &uni_skip) &&
              memcmp(&ada_skip.counters, &uni_skip.counters, sizeof uni.counters) == 0,
          "empty-space-only index + skipping differs from uniform + skipping");
    image_free(&ada_skip);
    wcast_index_destroy(ix);
    wcast_renderer_destroy(ru);
    image_free(&uni_skip);
    image_free(&uni);
    free(levels);
}

/* 1 if both renders worked and their pixels, samples and mean levels per
 * pixel and their counters are all the same. */
static int same_render(const image *a, const image *b)
{
    const size_t n = (size_t)a->w * a->h;
    return a->status == WCAST_OK && b->status == WCAST_OK && same_pixels(a, b) &&
           memcmp(&a->counters, &b->counters, sizeof a->counters) == 0 &&
           memcmp(a->samples, b->samples, sizeof *a->samples * n) == 0 &&
           memcmp(a->mean_level, b->mean_level, sizeof *a->mean_level * n) == 0;
}

/* Renders the frame with *knob = 0 and with *knob = on (then -1 again:
 * the renderer's default); same_render of the two, with the difference
 * told on stderr when they differ. */
static int same_either_way(int *knob, int on, const char *what, const wcast_volume *vol,
                           const wcast_index *ix, const wcast_render_options *ro,
                           const wcast_camera *cam, uint32_t w, uint32_t h)
{
    image a, b;
    int same;
    *knob = 0;
    a = render(vol, ix, ro, cam, w, h);
    *knob = on;
    b = render(vol, ix, ro, cam, w, h);
    *knob = -1;
    same = same_render(&a, &b);
    if (!same && a.status == WCAST_OK && b.status == WCAST_OK)
        fprintf(stderr, "  %s 0/%d: max channel diff %d, samples %llu/%llu, empty %llu/%llu\n",
                what, on, max_channel_diff(&a, &b), (unsigned long long)a.counters.samples,
                (unsigned long long)b.counters.samples,
                (unsigned long long)a.counters.skipped_empty,
                (unsigned long long)b.counters.skipped_empty);
    image_free(&a);
    image_free(&b);
    return same;
}

/* The same frame with the baseline loops and with each faster variant this
 * CPU runs: AVX2 (eight-ray packets where the volume allows) and, with
 * AVX-512, the packets built for its registers; and the packets of each
 * with hardware gathers and with lane-by-lane loads. */
static int isa_same(const wcast_volume *vol, const wcast_index *ix, const wcast_render_options *ro,
                    const wcast_camera *cam, uint32_t w, uint32_t h)
{
    int isa, same = 1;
    for (isa = 1; isa <= (int)wcast__caster_best_isa(); isa++) {
        force_lane_loads = 0;
        same &= same_either_way(&force_isa, isa, isa == 1 ? "AVX2 loops" : "AVX-512 loops", vol,
                                ix, ro, cam, w, h);
        force_isa = isa;
        same &= same_either_way(&force_lane_loads, 1,
                                isa == 1 ? "AVX2 lane loads" : "AVX-512 lane loads", vol, ix, ro,
                                cam, w, h);
    }
    force_isa = force_lane_loads = -1;
    return same;
}

/* Levels 0..3 in patches, so packet lanes step by different 2^L. */
static wcast_index *make_patchy_index(const wcast_volume *vol)
{
    uint8_t *levels = (uint8_t *)malloc(vol->voxels);
    wcast_index *ix;
    size_t i;
    for (i = 0; i < vol->voxels; i++) {
        size_t x = i % vol->dims[0], y = i / vol->dims[0] % vol->dims[1];
        size_t z = i / ((size_t)vol->dims[0] * vol->dims[1]);
        levels[i] = (uint8_t)((x / 5 + 2 * (y / 7) + 3 * (z / 3)) % 4);
    }
    ix = make_index(vol, levels);
    free(levels);
    return ix;
}

/* Precomputed gradients (shading 2). The words against their definition
 * (gradients.c): for every voxel with a neighbour on each side, the central
 * differences along x, y and z as 10-bit two's-complement fields, over a
 * volume whose neighbours differ by up to +-255; 0 elsewhere, and nothing
 * to write in volumes with fewer than 3 voxels on an axis. Then the pixels
 * and counters of shading 2 against shading 1 in every shaded mode, loop
 * variant and form of the loads (bytes: the packets read the words; other
 * types keep none and shade as 1), and, so that this could fail, shading 2
 * with the words zeroed must differ. */
static int gradient_field(uint32_t word, int field)
{
    int v = (int)(word >> (10 * field) & 0x3ffu);
    return v >= 512 ? v - 1024 : v;
}

static void test_precomputed_gradients(const wcast_volume *const vols[SAMPLE_TYPES],
                                       const wcast_tf_point *const tfs[SAMPLE_TYPES])
{
    static const uint32_t shapes[][3] = {{9, 7, 6}, {5, 2, 7}, {3, 3, 3}, {4, 5, 1}};
    static const float views[][4] = {{30, 20, 1, 0}, {0, 90, 1, 0}, {-60, -35, 2.5f, 0},
                                     {123, 71, 3, 60}};
    uint32_t s, v, mode, k, isa, wrong = 0, words = 0, differ = 0, cases = 0, teeth = 0, kept = 0;
    for (s = 0; s < sizeof shapes / sizeof shapes[0]; s++) {
        const uint32_t nx = shapes[s][0], ny = shapes[s][1], nz = shapes[s][2];
        const size_t n = (size_t)nx * ny * nz;
        uint8_t *p = (uint8_t *)malloc(n);
        wcast_volume *small = NULL;
        uint32_t *g = NULL;
        wcast__alloc alloc;
        wcast_error err;
        size_t i;
        CHECK(p != NULL, "voxels");
        if (!p) continue;
        /* extremes next to each other along every axis, and noise */
        for (i = 0; i < n; i++)
            p[i] = (uint8_t)(i % 5 == 0 ? 255 : i % 5 == 2 ? 0 : (i * 2654435761u) >> 24);
        small = make_volume(WCAST_SAMPLE_UINT8, nx, ny, nz, p, NULL);
        wcast_error_init(&err);
        CHECK(small && wcast__alloc_from(&alloc, NULL, &err) == WCAST_OK &&
                  wcast__gradients_build(small, &alloc, &g, &err) == WCAST_OK && g,
              "gradients of %ux%ux%u", (unsigned)nx, (unsigned)ny, (unsigned)nz);
        for (i = 0; g && i < n; i++) {
            const size_t x = i % nx, y = i / nx % ny, z = i / ((size_t)nx * ny);
            const int inside = x >= 1 && x + 1 < nx && y >= 1 && y + 1 < ny && z >= 1 && z + 1 < nz;
            if (!inside) {
                wrong += g[i] != 0;
                continue;
            }
            words++;
            wrong += gradient_field(g[i], 0) != (int)p[i + 1] - (int)p[i - 1] ||
                     gradient_field(g[i], 1) != (int)p[i + nx] - (int)p[i - nx] ||
                     gradient_field(g[i], 2) != (int)p[i + (size_t)nx * ny] - (int)p[i - (size_t)nx * ny] ||
                     g[i] >> 30 != 0;
        }
        if (g) wcast__free(&alloc, g);
        wcast_volume_destroy(small);
        free(p);
    }
    CHECK(wrong == 0 && words == 7 * 5 * 4 + 1, "%u gradient words wrong (%u inside checked)",
          (unsigned)wrong, (unsigned)words);

    for (v = 0; v < SAMPLE_TYPES; v++) {
        const wcast_volume *vol = vols[v];
        wcast_index *patchy = make_patchy_index(vol);
        CHECK(patchy != NULL, "index of volume %u", (unsigned)v);
        for (mode = 0; mode < 4; mode++)
            for (k = 0; k < (quick ? 2u : sizeof views / sizeof views[0]); k++)
                for (isa = 0; isa <= 2 * wcast__caster_best_isa(); isa++) {
                    /* isa 0: the baseline; odd: an ISA with gathers, even: its lane loads */
                    wcast_camera cam = orbit(vol, views[k][0], views[k][1], views[k][2], views[k][3]);
                    wcast_render_options ro;
                    const wcast_index *ix = (mode & 2) ? patchy : NULL;
                    image a, b;
                    /* mode bit 0: skipping, bit 1: adaptive; shaded */
                    variant_options(&ro, tfs[v], 1u | (mode & 1u) << 1 | (mode & 2u) << 1);
                    if (k & 1) ro.early_termination = 0.6f;
                    force_isa = (int)((isa + 1) / 2);
                    force_lane_loads = isa > 0 && isa % 2 == 0;
                    a = render(vol, ix, &ro, &cam, 53, 40);
                    ro.shading = 2;
                    b = render(vol, ix, &ro, &cam, 53, 40);
                    cases++;
                    if (!same_render(&a, &b)) {
                        differ++;
                        fprintf(stderr, "  shading 1/2: volume %u, mode %u, view %u, isa %u: max diff %d\n",
                                (unsigned)v, (unsigned)mode, (unsigned)k, (unsigned)isa,
                                max_channel_diff(&a, &b));
                    }
                    if (v == 0 && isa > 0 && k == 0) {
                        image c;
                        force_zero_gradients = 1;
                        c = render(vol, ix, &ro, &cam, 53, 40);
                        force_zero_gradients = 0;
                        teeth += c.status == WCAST_OK && !same_pixels(&a, &c);
                        image_free(&c);
                    }
                    if (k == 0 && isa == 0) {
                        /* (once per volume and mode: it depends on nothing else) */
                        wcast_renderer *r = NULL;
                        if (wcast_renderer_create(vol, ix, &ro, &r, NULL) == WCAST_OK)
                            kept += (r->gradients != NULL) != (v == 0 && wcast__caster_best_isa() >= 1);
                        else
                            kept++;
                        wcast_renderer_destroy(r);
                    }
                    image_free(&a);
                    image_free(&b);
                }
        wcast_index_destroy(patchy);
    }
    force_isa = force_lane_loads = -1;
    CHECK(differ == 0, "shading 2 differs from 1 in %u of %u cases", (unsigned)differ,
          (unsigned)cases);
    CHECK(kept == 0, "%u renderers keep gradients where they should not, or none where they should",
          (unsigned)kept);
    CHECK(wcast__caster_best_isa() == 0 || teeth == 4 * wcast__caster_best_isa() * 2,
          "zeroed gradients changed %u of %u packet frames", (unsigned)teeth,
          (unsigned)(4 * wcast__caster_best_isa() * 2));
}

/* The baseline loops are the reference for the AVX2 ones (when this CPU
 * has AVX2): the same bits and counters in every mode (uniform/adaptive x
 * skipping x shading) and sample type, for orthographic and perspective
 * views, views along the axes (rays in faces), rows that fill packets only
 * partly (odd widths), lanes that terminate early or step by different
 * levels, and small or flat volumes (two voxels on an axis, or too few for
 * packets). */
/* No loop may make subnormal floats: on x86 every vector operation with a
 * subnormal result costs a microcode assist of about a hundred cycles (the
 * specular power once squared small cosines into them: a fifth of a shaded
 * frame). The underflow flag, raised by any such result, must stay clear
 * over wcast_render_image (threads = 1 renders on this thread), for every
 * loop variant, mode, shading and sample type (vols[0]: the bytes). (Not the renderer's set-up:
 * pow() may underflow to 0 there, once per table entry.) */
static void test_no_subnormals(const wcast_volume *const vols[SAMPLE_TYPES],
                               const wcast_tf_point *const tfs[SAMPLE_TYPES])
{
#ifdef FE_UNDERFLOW
    wcast_index *patchy = make_patchy_index(vols[0]);
    uint32_t isa, v, mode, raised = 0, cases = 0;
    uint8_t *rgba = (uint8_t *)malloc(96 * 80 * 4);
    CHECK(patchy && rgba, "index and image");
    for (isa = 0; patchy && rgba && isa <= wcast__caster_best_isa(); isa++)
        for (v = 0; v < SAMPLE_TYPES; v++)
            for (mode = 0; mode < 8; mode++) {
                wcast_render_options ro;
                wcast_renderer *r = NULL;
                wcast_camera cam = orbit(vols[v], 30.0f + 17.0f * (float)mode, 20, 1.4f, 0);
                wcast_frame fr;
                wcast_image_options io;
                wcast_error err;
                wcast_status st;
                if ((mode & 4) && v > 0) continue; /* the index belongs to vol */
                variant_options(&ro, tfs[v], (unsigned)mode);
                wcast_error_init(&err);
                st = wcast_renderer_create(vols[v], (mode & 4) ? patchy : NULL, &ro, &r, &err);
                CHECK(st == WCAST_OK, "renderer: %s", err.message);
                if (st != WCAST_OK) continue;
                r->isa = isa;
                wcast_frame_init(&fr, 96, 80, rgba);
                wcast_image_options_init(&io);
                io.threads = 1;
                feclearexcept(FE_ALL_EXCEPT);
                st = wcast_render_image(r, &cam, &fr, &io, NULL, &err);
                if (fetestexcept(FE_UNDERFLOW)) {
                    raised++;
                    printf("  underflow: isa %u, volume %u, mode %u\n", (unsigned)isa, (unsigned)v,
                           (unsigned)mode);
                }
                CHECK(st == WCAST_OK, "render: %s", err.message);
                cases++;
                wcast_renderer_destroy(r);
            }
    CHECK(raised == 0, "%u of %u renders made subnormal floats", (unsigned)raised, (unsigned)cases);
    CHECK(cases >= 14, "%u renders checked", (unsigned)cases);
    wcast_index_destroy(patchy);
    free(rgba);
#else
    (void)vols, (void)tfs;
    printf("  (no FE_UNDERFLOW here: subnormal check skipped)\n");
#endif
}

static void test_isa_variants(const wcast_volume *const vols[SAMPLE_TYPES],
                              const wcast_tf_point *const tfs[SAMPLE_TYPES])
{
    static const float views[][4] = {/* azimuth, elevation, zoom, fov */
                                     {30, 20, 1, 0},   {0, 0, 1, 0},    {90, 0, 1.3f, 0},
                                     {0, 90, 1, 0},    {-60, -35, 2.5f, 0}, {30, 20, 1, 35},
                                     {123, 71, 3, 60}, {45, 45, 0.7f, 20}};
    const wcast_volume *vol = vols[0];
    wcast_index *ix = make_constant_index(vol, 1), *patchy = make_patchy_index(vol);
    uint32_t mode, v, k, differ = 0, cases = 0;
    if (wcast__caster_best_isa() == 0) {
        printf("  (this CPU has no AVX2: only the baseline loops exist here)\n");
        wcast_index_destroy(ix);
        wcast_index_destroy(patchy);
        return;
    }
    for (v = 0; v < SAMPLE_TYPES; v++)
        for (mode = 0; mode < 8; mode++)
            for (k = 0; k < (quick ? 2u : sizeof views / sizeof views[0]); k++) {
                wcast_render_options ro;
                wcast_camera cam = orbit(vols[v], views[k][0], views[k][1], views[k][2], views[k][3]);
                if ((mode & 4) && v > 0) continue; /* the indexes belong to vol */
                variant_options(&ro, tfs[v], (unsigned)mode);
                /* every other case terminates rays early */
                if (k & 1) ro.early_termination = 0.6f;
                cases++;
                if (!isa_same(vols[v], (mode & 4) ? ((k & 2) ? patchy : ix) : NULL, &ro, &cam,
                              k & 1 ? 53 : 48, 40))
                    differ++;
            }
    CHECK(differ == 0, "AVX2 loops differ from the baseline in %u of %u cases", (unsigned)differ,
          (unsigned)cases);
    wcast_index_destroy(ix);
    wcast_index_destroy(patchy);
    {
        /* Small and flat volumes: 2 voxels on an axis, odd sizes, and one too
         * small for packets (the AVX2 scalar loops then). */
        static const uint32_t shapes[][3] = {{5, 2, 7}, {2, 9, 4}, {13, 11, 3}, {2, 2, 3}, {3, 3, 2}};
        uint8_t voxels[13 * 11 * 7];
        size_t i;
        uint32_t s;
        for (i = 0; i < sizeof voxels; i++) voxels[i] = (uint8_t)(i * 53 % 251);
        differ = cases = 0;
        for (s = 0; s < sizeof shapes / sizeof shapes[0]; s++) {
            wcast_volume *small = make_volume(WCAST_SAMPLE_UINT8, shapes[s][0], shapes[s][1],
                                              shapes[s][2], voxels, NULL);
            wcast_index *six = small ? make_patchy_index(small) : NULL;
            CHECK(small && six, "small volume %u", (unsigned)s);
            if (!small || !six) {
                wcast_volume_destroy(small);
                wcast_index_destroy(six);
                continue;
            }
            for (mode = 0; mode < 8; mode++)
                for (k = 0; k < sizeof views / sizeof views[0]; k++) {
                    wcast_render_options ro;
                    wcast_camera cam = orbit(small, views[k][0], views[k][1], views[k][2], views[k][3]);
                    variant_options(&ro, tf_protein, (unsigned)mode);
                    cases++;
                    if (!isa_same(small, (mode & 4) ? six : NULL, &ro, &cam, 21, 17)) differ++;
                }
            wcast_index_destroy(six);
            wcast_volume_destroy(small);
        }
        CHECK(differ == 0, "small volumes: AVX2 loops differ from the baseline in %u of %u cases",
              (unsigned)differ, (unsigned)cases);
    }
}

/* The same frame with the occupancy bounds off and on. */
static int bounds_same(const wcast_volume *vol, const wcast_index *ix,
                       const wcast_render_options *ro, const wcast_camera *cam, uint32_t w,
                       uint32_t h)
{
    return same_either_way(&force_bounds, 1, "occupancy bounds", vol, ix, ro, cam, w, h);
}

/* skip_empty 1 against 2 (every gap jumped): the same pixels; the same
 * rays and grid points, the counts adding up, and per pixel at least the
 * samples of 2. With the renderer's jump_empty the same counts too, and
 * so for views without bounds (perspective); else a cut ray samples the
 * points from its first to its last in an occupied block, so never fewer
 * than 2. And 1's pixels alone, asked for without counts, the same as
 * with them. Returns -1 if any of that fails, 1 if 1 took more samples
 * (gaps sampled), else 0; *jumped: whether an orthographic view jumped the
 * gaps by the renderer's choice. */
static int gaps_same(const wcast_volume *vol, const wcast_index *ix,
                     const wcast_render_options *ro, const wcast_camera *cam, uint32_t w,
                     uint32_t h, int *jumped)
{
    wcast_render_options every = *ro;
    wcast_renderer *r = NULL;
    image a = render(vol, ix, ro, cam, w, h), b, c;
    const size_t n = (size_t)w * h;
    size_t k, fewer = 0;
    int jumps = -1, chose = 0, ok;
    every.skip_empty = 2;
    b = render(vol, ix, &every, cam, w, h);
    /* and the pixels alone: the uniform loop's rays then keep the points
     * between their bounds and their occupied ends */
    force_bare = 1;
    c = render(vol, ix, ro, cam, w, h);
    force_bare = 0;
    if (wcast_renderer_create(vol, ix, ro, &r, NULL) == WCAST_OK) {
        chose = r->jump_empty && !r->adaptive_loop &&
                cam->projection == WCAST_PROJECTION_ORTHOGRAPHIC;
        jumps = r->jump_empty || r->adaptive_loop ||
                cam->projection != WCAST_PROJECTION_ORTHOGRAPHIC;
    }
    wcast_renderer_destroy(r);
    ok = jumps >= 0 && a.status == WCAST_OK && b.status == WCAST_OK && same_pixels(&a, &b) &&
         c.status == WCAST_OK && same_pixels(&a, &c) &&
         a.counters.rays == b.counters.rays && a.counters.grid_points == b.counters.grid_points &&
         counters_add_up(&a.counters) && a.counters.samples >= b.counters.samples;
    for (k = 0; ok && k < n; k++) fewer += a.samples[k] < b.samples[k];
    ok = ok && fewer == 0;
    if (ok && jumps) ok = memcmp(&a.counters, &b.counters, sizeof a.counters) == 0;
    *jumped = chose;
    if (!ok && a.status == WCAST_OK && b.status == WCAST_OK)
        fprintf(stderr, "  skip 1/2: max channel diff %d (pixels alone %d), samples %llu/%llu, "
                "%zu pixels fewer, jumps %d\n",
                max_channel_diff(&a, &b), c.status == WCAST_OK ? max_channel_diff(&a, &c) : -1,
                (unsigned long long)a.counters.samples,
                (unsigned long long)b.counters.samples, fewer, jumps);
    ok = ok ? a.counters.samples > b.counters.samples : -1;
    image_free(&a);
    image_free(&b);
    image_free(&c);
    return ok;
}

/* Without counters (rays outside the bounds then get no set-up), the same
 * pixels, samples and mean levels as with them. */
static int uncounted_same(const wcast_volume *vol, const wcast_index *ix,
                          const wcast_render_options *ro, const wcast_camera *cam, uint32_t w,
                          uint32_t h)
{
    image a = render(vol, ix, ro, cam, w, h), b;
    const size_t n = (size_t)w * h;
    int same;
    force_uncounted = 1;
    b = render(vol, ix, ro, cam, w, h);
    force_uncounted = 0;
    same = a.status == WCAST_OK && b.status == WCAST_OK && same_pixels(&a, &b) &&
           memcmp(a.samples, b.samples, sizeof *a.samples * n) == 0 &&
           memcmp(a.mean_level, b.mean_level, sizeof *a.mean_level * n) == 0;
    if (!same && a.status == WCAST_OK && b.status == WCAST_OK)
        fprintf(stderr, "  uncounted: max channel diff %d\n", max_channel_diff(&a, &b));
    image_free(&a);
    image_free(&b);
    return same;
}

/* Whether the point at voxel coordinates p lies in an occupied block, by
 * the caster's rule (cell = floor, clamped to the last one; block = cell / 2). */
static int point_occupied(const wcast_renderer *r, const double p[3])
{
    uint32_t b[3], a;
    for (a = 0; a < 3; a++) {
        double top = (double)(r->volume->dims[a] - 1), cell_max = top > 0.0 ? top - 1.0 : 0.0;
        double c = floor(p[a]);
        if (p[a] < 0.0 || p[a] > top) return 0;
        if (c > cell_max) c = cell_max;
        b[a] = (uint32_t)c / WCAST__BLOCK;
    }
    return (r->block_empty[b[0] + (size_t)r->block_dims[0] * (b[1] + (size_t)r->block_dims[1] * b[2])] &
            WCAST__BLOCK_DIST_MASK) == 0;
}

/* The bounds themselves against a brute force: along every pixel's ray,
 * points 1/64 voxel apart over the whole box; each one in an occupied
 * block must lie within [t_in, t_out]. Returns the pixels checked; counts
 * pixels whose rays meet an occupied block and pixels the bounds call empty. */
static uint32_t bounds_hold(const wcast_renderer *r, const wcast_camera *cam, uint32_t w,
                            uint32_t h, uint32_t isa, uint32_t *bad, uint32_t *occupied_rays,
                            uint32_t *empty_bounds)
{
    wcast__view view;
    double t_in[WCAST__BOUNDS_TILE * WCAST__BOUNDS_TILE], t_out[WCAST__BOUNDS_TILE * WCAST__BOUNDS_TILE];
    uint32_t cx, cy, x, y, checked = 0;
    const wcast_volume *v = r->volume;
    wcast__view_setup(cam, v, w, h, &view);
    for (cy = 0; cy < h; cy += WCAST__BOUNDS_TILE)
        for (cx = 0; cx < w; cx += WCAST__BOUNDS_TILE) {
            uint32_t cw = w - cx < WCAST__BOUNDS_TILE ? w - cx : WCAST__BOUNDS_TILE;
            uint32_t ch = h - cy < WCAST__BOUNDS_TILE ? h - cy : WCAST__BOUNDS_TILE;
            wcast__occupancy_bounds(&r->occupancy, v, &view, isa, cx, cy, cw, ch, t_in, t_out);
            for (y = cy; y < cy + ch; y++)
                for (x = cx; x < cx + cw; x++) {
                    double origin[3], dir[3], o[3], dv[3], t0 = -HUGE_VAL, t1 = HUGE_VAL, t;
                    double lo = t_in[(y - cy) * cw + (x - cx)], hi = t_out[(y - cy) * cw + (x - cx)];
                    double dt = 1.0 / 64.0 * fmin(v->spacing[0], fmin(v->spacing[1], v->spacing[2]));
                    int seen = 0, wrong = 0, a;
                    checked++;
                    if (!(lo <= hi)) (*empty_bounds)++;
                    wcast__view_ray(&view, x, y, origin, dir);
                    if (!ref_clip(v, origin, dir, o, dv, &t0, &t1) || !(t0 <= t1)) continue;
                    for (t = t0; t <= t1 && !wrong; t += dt) {
                        double p[3];
                        for (a = 0; a < 3; a++) p[a] = o[a] + t * dv[a];
                        if (!point_occupied(r, p)) continue;
                        seen = 1;
                        wrong = !(t >= lo && t <= hi);
                    }
                    *occupied_rays += (uint32_t)seen;
                    *bad += (uint32_t)wrong;
                }
        }
    return checked;
}

/* Orthographic rays start and end at the occupancy bounds of their pixel
 * (occupancy.c): the pixels, samples and every counter must be those of
 * the whole rays, in every skipping mode (uniform, adaptive with levels in
 * patches, shaded or not), for both ray-loop variants, views along the
 * axes and oblique ones, frames of several chunks with partial ones, early
 * termination, sparse specks (single bright voxels), data touching the
 * faces, small and flat volumes and anisotropic voxels. The bounds
 * themselves are checked against points along each ray. */
static void test_occupancy_bounds(const wcast_volume *vol, const wcast_volume *vol_f32,
                                  const wcast_tf_point *tf_f32)
{
    static const float views[][3] = {/* azimuth, elevation, zoom */
                                     {30, 20, 1},  {0, 0, 1},     {90, 0, 1.3f}, {0, 90, 1},
                                     {-60, -35, 2.5f}, {123, 71, 3}, {45, 45, 0.7f}, {17, -80, 1.7f}};
    static const uint32_t shapes[][3] = {{64, 64, 64}, {33, 20, 41}, {5, 2, 7}, {2, 9, 4}, {13, 11, 3}};
    wcast_index *patchy = make_patchy_index(vol);
    uint32_t s, mode, k, isa, cases = 0, differ = 0, bad = 0, occ = 0, empty = 0, checked = 0;
    uint32_t gaps_differ = 0, gaps_sampled = 0, gaps_jumped = 0, gaps_cases = 0;
    uint32_t isas = wcast__caster_best_isa() + 1;
    /* specks: a few bright voxels in a dark volume, and a slab on a face */
    uint8_t *specks = (uint8_t *)calloc((size_t)64 * 64 * 64, 1);
    for (s = 0; s < 40; s++) specks[(s * 7919u) % (64u * 64u * 64u)] = 250;
    for (s = 0; s < 64u * 64u; s++) specks[s] = (uint8_t)(s % 3 ? 0 : 200); /* z = 0 face */
    /* and on the far face: the rays between them cross a gap the loops jump */
    for (s = 0; s < 64u * 64u; s++) specks[63u * 64u * 64u + s] = (uint8_t)(s % 5 ? 0 : 220);
    for (s = 0; s < sizeof shapes / sizeof shapes[0] + 2; s++) {
        wcast_volume *own = NULL;
        const wcast_volume *v;
        const wcast_tf_point *tf = tf_protein;
        wcast_index *ix = NULL;
        if (s == 0) v = vol;
        else if (s == 1) {
            v = vol_f32;
            tf = tf_f32;
        } else if (s == 2) {
            own = make_volume(WCAST_SAMPLE_UINT8, 64, 64, 64, specks, NULL);
            v = own;
        } else {
            const uint32_t *d = shapes[s - 2];
            size_t i, n = (size_t)d[0] * d[1] * d[2];
            uint8_t *p = (uint8_t *)malloc(n);
            for (i = 0; i < n; i++) p[i] = builtin_voxels[(i * 2654435761u) % ((size_t)N64 * N64 * N64)] / 2u +
                                       (uint8_t)(i % 11 == 0 ? 100 : 0);
            own = make_volume(WCAST_SAMPLE_UINT8, d[0], d[1], d[2], p, NULL);
            free(p);
            v = own;
        }
        CHECK(v != NULL, "bounds volume %u", (unsigned)s);
        if (!v) continue;
        ix = v == vol ? NULL : make_patchy_index(v);
        for (mode = 0; mode < 4; mode++)
            for (k = 0; k < (quick ? 3u : sizeof views / sizeof views[0]); k++)
                for (isa = 0; isa < 2 * isas; isa++) {
                    wcast_render_options ro;
                    wcast_camera cam = orbit(v, views[k][0], views[k][1], views[k][2], 0.0f);
                    const wcast_index *use = (mode & 2) ? (v == vol ? patchy : ix) : NULL;
                    uint32_t w = k & 1 ? 75 : 64, h = k & 2 ? 45 : 70;
                    if ((mode & 2) && v == vol_f32) continue; /* patchy belongs to vol */
                    /* (the longest group: its shards split it by ISA, and each
                     * shard meets the teeth below with both leaf settings) */
                    if (!check_shard_part(isa)) continue;
                    default_options(&ro);
                    ro.tf_points = tf;
                    ro.mode = (mode & 2) ? WCAST_MODE_ADAPTIVE : WCAST_MODE_UNIFORM;
                    /* (2: the cut rays jump every gap, as whole rays do, so the */
                    /* counts too must be those of the whole rays)               */
                    ro.skip_empty = 2;
                    ro.shading = mode & 1;
                    if (k % 3 == 1) ro.early_termination = 0.6f;
                    /* every ISA with small nodes bounded whole, then leaf by leaf */
                    force_isa = (int)(isa % isas);
                    force_leaves = isa >= isas;
                    cases++;
                    if (!bounds_same(v, use, &ro, &cam, w, h) ||
                        !uncounted_same(v, use, &ro, &cam, w, h)) {
                        differ++;
                        fprintf(stderr, "  (volume %u, mode %u, view %u, isa %u)\n", (unsigned)s,
                                (unsigned)mode, (unsigned)k, (unsigned)isa);
                    }
                    ro.skip_empty = 1;
                    if (isa < isas) {
                        int jumped = 0, how = gaps_same(v, use, &ro, &cam, w, h, &jumped);
                        if (how < 0) {
                            gaps_differ++;
                            fprintf(stderr, "  gaps: (volume %u, mode %u, view %u, isa %u)\n",
                                    (unsigned)s, (unsigned)mode, (unsigned)k, (unsigned)isa);
                        }
                        gaps_cases++;
                        gaps_sampled += how == 1;
                        gaps_jumped += (uint32_t)jumped;
                    }
                    if (isa == 0 && !uncounted_same(v, use, &ro, &cam, w, h)) {
                        differ++;
                        fprintf(stderr, "  uncounted, skip 1: (volume %u, mode %u, view %u, isa %u)\n",
                                (unsigned)s, (unsigned)mode, (unsigned)k, (unsigned)isa);
                    }
                    force_isa = -1;
                    if (mode == 0) {
                        wcast_renderer *r = NULL;
                        if (wcast_renderer_create(v, NULL, &ro, &r, NULL) == WCAST_OK) {
                            if (force_leaves) r->occupancy.small_node = 0;
                            if (force_skip_paths) r->nothing_to_skip = 0;
                            checked += bounds_hold(r, &cam, w, h, isa % isas, &bad, &occ, &empty);
                        }
                        wcast_renderer_destroy(r);
                        force_leaves = 0;
                    }
                }
        wcast_index_destroy(ix);
        wcast_volume_destroy(own);
    }
    free(specks);
    wcast_index_destroy(patchy);
    CHECK(differ == 0, "occupancy bounds change %u of %u renders", (unsigned)differ, (unsigned)cases);
    CHECK(gaps_differ == 0, "skip_empty 1 against 2: %u renders differ", (unsigned)gaps_differ);
    /* Teeth: both ways must occur, gaps sampled (the built-in volume and
     * the random ones: few gaps) and jumped (the specks: mostly gaps), in
     * a shard that compared gaps at all (a shard may get only the leaf-by-
     * leaf ISA cases, which skip that comparison: every shard but the first
     * of two where only the baseline loops exist). */
    CHECK(gaps_cases == 0 || (gaps_sampled > 0 && gaps_jumped > 0),
          "skip_empty 1: %u renders sampled the gaps, %u jumped them", (unsigned)gaps_sampled,
          (unsigned)gaps_jumped);
    CHECK(bad == 0, "occupancy bounds miss an occupied point on %u of %u rays", (unsigned)bad,
          (unsigned)checked);
    /* Teeth: the bounds must drop whole rays (the specks leave most rays
     * empty), and some rays must meet occupied blocks. */
    CHECK(occ > 0 && empty > checked / 10, "occupancy bounds: %u rays meet occupied blocks, %u of %u "
          "called empty", (unsigned)occ, (unsigned)empty, (unsigned)checked);
    printf("  occupancy bounds: %u renders identical; %u rays checked, %u meet occupied blocks, "
           "%u bounded as empty\n", (unsigned)cases, (unsigned)checked, (unsigned)occ, (unsigned)empty);
}

/* Routing: with few blocks that can step, orthographic rays whose pixel no
 * such block covers on screen take the uniform loop. Against the adaptive
 * loop for every ray: the same pixels, per-pixel mean levels and samples
 * per level > 0 (a ray routed wrongly would lose its level-1 and level-2
 * samples), the same rays and grid points; with skip_empty 2 (every gap
 * jumped, in both loops) the same counts altogether. Routed frames split
 * into tiles give the whole frame's pixels and counts. */
static void test_routing(const wcast_volume *vol)
{
    static const float views[][3] = {/* azimuth, elevation, zoom */
                                     {30, 20, 1},  {0, 0, 1}, {90, 0, 3}, {0, 90, 1.3f},
                                     {-60, -35, 2.5f}, {123, 71, 4}, {45, 45, 0.7f}, {17, -80, 1.7f}};
    uint8_t *levels = (uint8_t *)calloc(vol->voxels, 1);
    wcast_render_options ro;
    wcast_renderer *ru = NULL, *r = NULL;
    wcast_index *ix = NULL;
    uint32_t isas = wcast__caster_best_isa() + 1, k, mode, isa, cases = 0, differ = 0;
    uint32_t gaps = 0, stepping = 0;
    size_t b, occupied = 0, blocks, chosen = 0;
    if (!levels) return;
    default_options(&ro);
    ro.skip_empty = 1;
    CHECK(wcast_renderer_create(vol, NULL, &ro, &ru, NULL) == WCAST_OK, "routing: uniform renderer");
    if (!ru) {
        free(levels);
        return;
    }
    blocks = (size_t)ru->block_dims[0] * ru->block_dims[1] * ru->block_dims[2];
    for (b = 0; b < blocks; b++) occupied += ru->block_empty[b] == 0;
    /* Levels in a few occupied blocks spread through the volume: every
     * voxel their points read (2b .. 2b + 2 per axis) at level 1, at level
     * 2 in every other one, and mixed 0/1 in every third (the index read). */
    for (b = 0; b < blocks && occupied; b++) {
        size_t x, y, z, bx = b % ru->block_dims[0], by = b / ru->block_dims[0] % ru->block_dims[1];
        size_t bz = b / ((size_t)ru->block_dims[0] * ru->block_dims[1]);
        if (ru->block_empty[b] || b % (occupied / 9 + 1) != 0) continue;
        for (z = 2 * bz; z <= 2 * bz + 2 && z < vol->dims[2]; z++)
            for (y = 2 * by; y <= 2 * by + 2 && y < vol->dims[1]; y++)
                for (x = 2 * bx; x <= 2 * bx + 2 && x < vol->dims[0]; x++)
                    levels[x + vol->dims[0] * (y + (size_t)vol->dims[1] * z)] =
                        chosen % 3 == 2 ? (uint8_t)((x + y + z) % 2) : (uint8_t)(1 + chosen % 2);
        chosen++;
    }
    wcast_renderer_destroy(ru);
    ix = make_index(vol, levels);
    ro.mode = WCAST_MODE_ADAPTIVE;
    CHECK(ix && wcast_renderer_create(vol, ix, &ro, &r, NULL) == WCAST_OK, "routing: renderer");
    if (r) stepping = r->stepping_count;
    /* Teeth: the renderer routes (few stepping blocks, their neighbours
     * too: a block reads one voxel of the next) */
    CHECK(stepping >= chosen && chosen >= 5 && stepping <= WCAST__ROUTE_BLOCKS,
          "routing: %u stepping blocks listed for %zu chosen", (unsigned)stepping, chosen);
    wcast_renderer_destroy(r);
    for (mode = 0; mode < 4; mode++)
        for (k = 0; k < (quick ? 4u : sizeof views / sizeof views[0]); k++)
            for (isa = 0; isa < isas; isa++) {
                wcast_camera cam = orbit(vol, views[k][0], views[k][1], views[k][2], 0.0f);
                uint32_t w = k & 1 ? 75 : 64, h = k & 2 ? 45 : 70, l;
                image off, on;
                int same;
                ro.skip_empty = mode & 2 ? 2 : 1;
                ro.shading = mode & 1;
                ro.early_termination = k % 3 == 1 ? 0.6f : 0.95f;
                force_isa = (int)isa;
                force_routing = 0;
                off = render(vol, ix, &ro, &cam, w, h);
                force_routing = -1;
                on = render(vol, ix, &ro, &cam, w, h);
                same = off.status == WCAST_OK && on.status == WCAST_OK && same_pixels(&off, &on) &&
                       memcmp(off.mean_level, on.mean_level, sizeof *on.mean_level * w * h) == 0 &&
                       off.counters.rays == on.counters.rays &&
                       off.counters.rays_hit == on.counters.rays_hit &&
                       off.counters.rays_terminated == on.counters.rays_terminated &&
                       off.counters.grid_points == on.counters.grid_points &&
                       counters_add_up(&on.counters) && on.counters.samples >= off.counters.samples;
                for (l = 1; l < WCAST_LEVEL_COUNT; l++)
                    same &= off.counters.samples_per_level[l] == on.counters.samples_per_level[l];
                if (ro.skip_empty == 2) same &= same_render(&off, &on);
                gaps += on.counters.samples > off.counters.samples;
                /* and split into tiles, on two threads' worth of tiles */
                if (isa + 1 == isas && !same_either_way(&force_tile_size, 13, "tiles, routed", vol,
                                                        ix, &ro, &cam, w, h))
                    same = 0;
                cases++;
                if (!same) {
                    differ++;
                    fprintf(stderr, "  routing: mode %u, view %u, isa %u: samples %llu/%llu, "
                            "level 1 %llu/%llu\n", (unsigned)mode, (unsigned)k, (unsigned)isa,
                            (unsigned long long)off.counters.samples,
                            (unsigned long long)on.counters.samples,
                            (unsigned long long)off.counters.samples_per_level[1],
                            (unsigned long long)on.counters.samples_per_level[1]);
                }
                image_free(&off);
                image_free(&on);
            }
    force_isa = -1;
    CHECK(differ == 0, "routing changes %u of %u renders", (unsigned)differ, (unsigned)cases);
    /* Teeth: some routed rays sampled the gaps that the adaptive loop jumps. */
    CHECK(gaps > 0, "routing: no render took the uniform loop's gap samples");
    wcast_index_destroy(ix);
    free(levels);
    printf("  routing: %u stepping blocks, %u renders the same, %u with gap samples\n",
           (unsigned)stepping, (unsigned)cases, (unsigned)gaps);
}

static void test_adaptive_hand_made(const wcast_volume *vol)
{
    wcast_render_options ro;
    wcast_camera cam = orbit(vol, 30.0f, 20.0f, 1.0f, 35.0f);
    wcast_index *zero = make_constant_index(vol, 0);
    image uni, ada, uni_skip, ada_skip;
    uint8_t L;
    uint64_t prev_samples = UINT64_MAX;

    default_options(&ro);
    uni = render(vol, NULL, &ro, &cam, 64, 64);
    ro.mode = WCAST_MODE_ADAPTIVE;
    ada = render(vol, zero, &ro, &cam, 64, 64);
    CHECK(uni.status == WCAST_OK && ada.status == WCAST_OK, "zero-index renders");
    CHECK(same_pixels(&uni, &ada), "adaptive with an all-zero index differs from uniform");
    CHECK(memcmp(&uni.counters, &ada.counters, sizeof uni.counters) == 0,
          "adaptive zero-index counters differ from uniform");
    ro.skip_empty = 1;
    ada_skip = render(vol, zero, &ro, &cam, 64, 64);
    ro.mode = WCAST_MODE_UNIFORM;
    uni_skip = render(vol, NULL, &ro, &cam, 64, 64);
    CHECK(same_pixels(&uni, &ada_skip) && same_pixels(&uni, &uni_skip),
          "zero index + skipping differs from uniform");
    CHECK(memcmp(&uni_skip.counters, &ada_skip.counters, sizeof uni.counters) == 0,
          "zero index + skipping: counters differ from uniform + skipping");
    image_free(&ada);
    image_free(&ada_skip);
    image_free(&uni_skip);
    image_free(&uni);
    wcast_index_destroy(zero);

    /* Constant levels, early termination off: a ray of n grid points takes
     * exactly ceil(n / 2^L) samples, all at level L, and the grid is the
     * same. Samples fall as L grows. */
    default_options(&ro);
    ro.early_termination = 1.0f;
    uni = render(vol, NULL, &ro, &cam, 64, 64);
    for (L = 0; L <= (quick ? 2 : 4); L++) {
        wcast_index *ix = make_constant_index(vol, L);
        size_t p, wrong = 0, wrong_level = 0;
        ro.mode = WCAST_MODE_ADAPTIVE;
        ada = render(vol, ix, &ro, &cam, 64, 64);
        CHECK(ada.status == WCAST_OK, "level %u render", (unsigned)L);
        for (p = 0; p < 64 * 64; p++) {
            uint32_t n = uni.samples[p], expect = (n + (1u << L) - 1) >> L;
            if (ada.samples[p] != expect) wrong++;
            if (ada.samples[p] && ada.mean_level[p] != (float)L) wrong_level++;
        }
        CHECK(wrong == 0, "level %u: %zu pixels took other than ceil(n/2^L) samples",
              (unsigned)L, wrong);
        CHECK(wrong_level == 0, "level %u: %zu pixels report another mean level", (unsigned)L,
              wrong_level);
        CHECK(ada.counters.samples_per_level[L] == ada.counters.samples,
              "level %u: samples not all at level %u", (unsigned)L, (unsigned)L);
        CHECK(ada.counters.grid_points == uni.counters.grid_points && counters_add_up(&ada.counters),
              "level %u: grid points %llu vs %llu", (unsigned)L,
              (unsigned long long)ada.counters.grid_points,
              (unsigned long long)uni.counters.grid_points);
        CHECK(ada.counters.samples <= prev_samples, "level %u: samples increased", (unsigned)L);
        if (L == 1) {
            /* "About half": within one sample per ray of grid/2. */
            CHECK(2 * ada.counters.samples >= uni.counters.samples &&
                      2 * ada.counters.samples <= uni.counters.samples + 2 * uni.counters.rays_hit,
                  "level 1: %llu samples for %llu grid points",
                  (unsigned long long)ada.counters.samples,
                  (unsigned long long)uni.counters.samples);
        }
        prev_samples = ada.counters.samples;
        image_free(&ada);

        /* The cap: a level-4 index rendered with max_level L behaves as level L. */
        if (L < 4 && !quick) {
            wcast_index *ix4 = make_constant_index(vol, 4);
            image capped;
            ro.max_level = L;
            capped = render(vol, ix4, &ro, &cam, 64, 64);
            ada = render(vol, ix, &ro, &cam, 64, 64);
            CHECK(same_pixels(&capped, &ada) &&
                      capped.counters.samples == ada.counters.samples,
                  "max_level %u on a level-4 index differs from a level-%u index",
                  (unsigned)L, (unsigned)L);
            ro.max_level = WCAST_MAX_LEVEL;
            image_free(&capped);
            image_free(&ada);
            wcast_index_destroy(ix4);
        }
        wcast_index_destroy(ix);
    }
    image_free(&uni);
    /* Note: samples are NOT monotone under an arbitrary pointwise increase of
     * levels (level 1 at a voxel can make a ray land on a level-0 voxel it
     * used to jump over with level 2), so only uniform increases are tested
     * here; the E sweep below tests the real index. */
}

/* A constant volume (value range 0) seen along an axis: every sample has
 * opacity a per unit, n = length/d + 1 grid points, so the pixel's alpha is
 * exactly 1 - (1 - a)^((n) d / unit). */
/* Float data all but constant (two values 1e-40 apart, near 1e-33): its
 * value range is too small for a float table scale (4095 / range is above
 * FLT_MAX), so it must render as the constant volume does, every sample
 * at the first entry, in every loop, without NaN entries (the fuzzer found
 * an infinite scale: undefined conversions, caught under UBSan). */
static void test_tiny_range(void)
{
    enum { NX = 6, NY = 5, NZ = 4 };
    static const wcast_tf_point tf[2] = {{-1.0f, 0.9f, 0.5f, 0.2f, 0.3f},
                                         {1.0f, 0.2f, 0.6f, 0.9f, 0.6f}};
    float tiny[NX * NY * NZ], flat[NX * NY * NZ];
    const float base = 1e-33f;
    uint32_t mode, differ = 0, blank = 0, failed = 0;
    size_t i;
    wcast_volume *vt, *vf;
    for (i = 0; i < (size_t)NX * NY * NZ; i++) {
        tiny[i] = i % 3 ? base : nextafterf(base, 1.0f);
        flat[i] = base;
    }
    vt = make_volume(WCAST_SAMPLE_FLOAT32, NX, NY, NZ, tiny, NULL);
    vf = make_volume(WCAST_SAMPLE_FLOAT32, NX, NY, NZ, flat, NULL);
    CHECK(vt && vf, "tiny-range volumes");
    if (!vt || !vf) {
        wcast_volume_destroy(vt);
        wcast_volume_destroy(vf);
        return;
    }
    for (mode = 0; mode < 8; mode++) {
        wcast_render_options ro;
        wcast_camera cam = orbit(vt, 30.0f, 20.0f, 1.0f, mode & 4 ? 35.0f : 0.0f);
        image a, b;
        size_t k, lit = 0;
        default_options(&ro);
        ro.tf_points = tf;
        ro.tf_point_count = 2;
        ro.skip_empty = mode & 1;
        ro.shading = (mode >> 1) & 1;
        a = render(vt, NULL, &ro, &cam, 24, 20);
        b = render(vf, NULL, &ro, &cam, 24, 20);
        failed += a.status != WCAST_OK || b.status != WCAST_OK;
        differ += !same_pixels(&a, &b);
        for (k = 0; a.rgba && k < (size_t)24 * 20; k++) lit += a.rgba[4 * k] != 0;
        blank += lit == 0;
        image_free(&a);
        image_free(&b);
    }
    CHECK(failed == 0, "tiny-range float volume: %u of 8 renders failed", (unsigned)failed);
    CHECK(differ == 0, "tiny-range float volume renders unlike the constant one in %u of 8 "
          "settings", (unsigned)differ);
    CHECK(blank == 0, "tiny-range float volume: %u of 8 images blank", (unsigned)blank);
    printf("  float data 1e-40 from constant renders as constant (8 settings)\n");
    wcast_volume_destroy(vt);
    wcast_volume_destroy(vf);
}

static void test_opacity_units(void)
{
    static uint8_t cube[16 * 16 * 16];
    const float spacing[3] = {0.5f, 0.5f, 0.5f};
    wcast_volume *v;
    wcast_tf_point tf[1] = {{100.0f, 1.0f, 1.0f, 1.0f, 0.1f}};
    wcast_render_options ro;
    wcast_camera cam;
    float steps[3] = {1.0f, 0.5f, 0.25f};
    int s;
    memset(cube, 100, sizeof cube);
    v = make_volume(WCAST_SAMPLE_UINT8, 16, 16, 16, cube, spacing);
    wcast_camera_init(&cam);
    cam.eye[0] = 3.75f; cam.eye[1] = 3.75f; cam.eye[2] = 50.0f;
    cam.target[0] = 3.75f; cam.target[1] = 3.75f; cam.target[2] = 3.75f;
    cam.ortho_height = 4.0f;
    for (s = 0; s < 3; s++) {
        image im;
        double d = steps[s] * 0.5, n, expect_alpha;
        wcast_render_options_init(&ro);
        ro.tf_points = tf;
        ro.tf_point_count = 1;
        ro.step_voxels = steps[s];
        ro.opacity_unit_distance = 2.0f;
        ro.early_termination = 1.0f;
        ro.background[3] = 0.0f;
        im = render(v, NULL, &ro, &cam, 8, 8);
        /* The box spans t in [-3.75, 3.75] about the centre plane; the grid
         * points are the multiples of d in it. */
        n = floor(3.75 / d) - ceil(-3.75 / d) + 1.0;
        expect_alpha = 1.0 - pow(0.9, n * d / 2.0);
        CHECK(im.status == WCAST_OK, "constant cube render");
        CHECK(abs((int)im.rgba[4 * 27 + 3] - (int)floor(expect_alpha * 255.0 + 0.5)) <= 1,
              "step %g: alpha %u, expected %.4f*255", (double)steps[s],
              (unsigned)im.rgba[4 * 27 + 3], expect_alpha);
        CHECK(im.samples[27] == (uint32_t)n, "step %g: %u samples, expected %.0f",
              (double)steps[s], (unsigned)im.samples[27], n);
        image_free(&im);
    }
    wcast_volume_destroy(v);
}

/* Halving the step converges: |I(d) - I(d/2)| < |I(2d) - I(d)|. */
static void test_step_convergence(const wcast_volume *vol)
{
    wcast_render_options ro;
    wcast_camera cam = orbit(vol, 30.0f, 20.0f, 1.5f, 0.0f);
    image i2, i1, ih;
    double far, near;
    default_options(&ro);
    ro.early_termination = 1.0f;
    ro.step_voxels = 1.0f;
    i2 = render(vol, NULL, &ro, &cam, 64, 64);
    ro.step_voxels = 0.5f;
    i1 = render(vol, NULL, &ro, &cam, 64, 64);
    ro.step_voxels = 0.25f;
    ih = render(vol, NULL, &ro, &cam, 64, 64);
    far = mean_sq_diff(&i2, &i1);
    near = mean_sq_diff(&i1, &ih);
    CHECK(near < far && far > 0.0, "step halving does not converge: MSE %g then %g", far, near);
    /* And the images are about equally bright: opacity is per distance. */
    CHECK(mean_sq_diff(&i2, &ih) < 100.0, "step 1 vs 0.25 differ by MSE %g",
          mean_sq_diff(&i2, &ih));
    image_free(&i2);
    image_free(&i1);
    image_free(&ih);
}

/* A plate one voxel thick at x = 16 of a 33^3 volume. */
static void make_plate(uint8_t *p, uint32_t n, uint32_t at)
{
    uint32_t x, y, z;
    memset(p, 0, (size_t)n * n * n);
    for (z = 2; z < n - 2; z++)
        for (y = 2; y < n - 2; y++)
            for (x = 0; x < n; x++) p[x + n * (y + (size_t)n * z)] = x == at ? 255 : 0;
}

static const wcast_tf_point tf_plate[] = {
    {0.0f, 0.0f, 0.0f, 0.0f, 0.0f}, {100.0f, 1.0f, 1.0f, 1.0f, 0.0f}, {255.0f, 1.0f, 1.0f, 1.0f, 1.0f}};

static void test_thin_plate(void)
{
    static uint8_t plate[33 * 33 * 33];
    wcast_volume *v;
    wcast_render_options ro;
    wcast_camera cam;
    image a, b;
    make_plate(plate, 33, 16);
    v = make_volume(WCAST_SAMPLE_UINT8, 33, 33, 33, plate, NULL);
    wcast_render_options_init(&ro);
    ro.tf_points = tf_plate;
    ro.tf_point_count = 3;
    /* Oblique views, so rays cross the plate between voxel centres. */
    cam = orbit(v, 20.0f, 15.0f, 1.0f, 0.0f);
    a = render(v, NULL, &ro, &cam, 48, 48);
    ro.skip_empty = 1;
    b = render(v, NULL, &ro, &cam, 48, 48);
    CHECK(a.rgba[4 * (24 * 48 + 24)] > 100, "thin plate: centre pixel %u is dark",
          (unsigned)a.rgba[4 * (24 * 48 + 24)]);
    CHECK(lit_pixels(&a) > 48 * 48 / 4, "thin plate: only %zu pixels lit", lit_pixels(&a));
    CHECK(same_pixels(&a, &b), "thin plate: skipping lost it");
    image_free(&a);
    image_free(&b);
    cam = orbit(v, 70.0f, -30.0f, 1.0f, 40.0f);
    ro.skip_empty = 0;
    a = render(v, NULL, &ro, &cam, 48, 48);
    CHECK(a.rgba[4 * (24 * 48 + 24)] > 50, "thin plate persp: centre pixel %u is dark",
          (unsigned)a.rgba[4 * (24 * 48 + 24)]);
    image_free(&a);
    wcast_volume_destroy(v);
}

/* Early termination stops a ray once its transmittance T <= 1 - 0.99; what
 * it leaves out is at most T <= 0.01 of colour and alpha (the rest of the
 * ray and the background are each weighted by T), i.e. 2.55 levels, and
 * rounding adds at most 1: <= 3 levels. */
static void test_early_termination(const wcast_volume *vol)
{
    wcast_render_options ro;
    wcast_camera cam = orbit(vol, 30.0f, 20.0f, 1.5f, 0.0f);
    wcast_tf_point dense[TF_PROTEIN_COUNT];
    image off, on;
    uint32_t i;
    for (i = 0; i < TF_PROTEIN_COUNT; i++) {
        dense[i] = tf_protein[i];
        if (dense[i].opacity > 0.0f) dense[i].opacity = 1.0f - 0.3f * (1.0f - dense[i].opacity);
    }
    default_options(&ro);
    ro.tf_points = dense;
    ro.early_termination = 1.0f;
    off = render(vol, NULL, &ro, &cam, 64, 64);
    ro.early_termination = 0.99f;
    on = render(vol, NULL, &ro, &cam, 64, 64);
    CHECK(off.counters.rays_terminated == 0, "ET off still terminated rays");
    CHECK(on.counters.rays_terminated > 100, "ET on terminated only %llu rays",
          (unsigned long long)on.counters.rays_terminated);
    CHECK(on.counters.samples < off.counters.samples, "ET saved no samples");
    CHECK(max_channel_diff(&on, &off) <= 3, "ET changed a pixel by %d levels",
          max_channel_diff(&on, &off));
    CHECK(counters_add_up(&on.counters) && counters_add_up(&off.counters), "ET counters");
    CHECK(on.counters.grid_points < off.counters.grid_points,
          "terminated rays still count all grid points");
    image_free(&off);
    image_free(&on);
}

/* A ball in the middle of a 32^3 volume, plus a marker blob at high z and
 * high y: both projections hit the centre; the blob shows where up and
 * right are (orbit at azimuth 0: eye on +x, up +z, right +y). */
static void test_projections(void)
{
    static uint8_t ball[32 * 32 * 32];
    wcast_volume *v;
    wcast_render_options ro;
    wcast_camera cam;
    image im;
    uint32_t x, y, z, fov;
    for (z = 0; z < 32; z++)
        for (y = 0; y < 32; y++)
            for (x = 0; x < 32; x++) {
                double r = sqrt((x - 15.5) * (x - 15.5) + (y - 15.5) * (y - 15.5) +
                                (z - 15.5) * (z - 15.5));
                double m = sqrt((x - 15.5) * (x - 15.5) + (y - 27.0) * (y - 27.0) +
                                (z - 27.0) * (z - 27.0));
                ball[x + 32 * (y + 32 * z)] = r < 6.0 ? 200 : m < 3.0 ? 250 : 0;
            }
    v = make_volume(WCAST_SAMPLE_UINT8, 32, 32, 32, ball, NULL);
    wcast_render_options_init(&ro);
    ro.tf_points = tf_plate;
    ro.tf_point_count = 3;
    for (fov = 0; fov <= 40; fov += 40) {
        size_t top_right = 0, other = 0, i;
        cam = orbit(v, 0.0f, 0.0f, 1.0f, (float)fov);
        CHECK(cam.projection == (fov ? WCAST_PROJECTION_PERSPECTIVE : WCAST_PROJECTION_ORTHOGRAPHIC),
              "orbit fov %u projection", (unsigned)fov);
        im = render(v, NULL, &ro, &cam, 33, 33);
        CHECK(im.status == WCAST_OK, "projection %u render", (unsigned)fov);
        CHECK(im.rgba[4 * (16 * 33 + 16)] > 150, "fov %u: centre pixel %u not hit",
              (unsigned)fov, (unsigned)im.rgba[4 * (16 * 33 + 16)]);
        CHECK(im.counters.rays == 33 * 33 && im.counters.rays_hit > 0 &&
                  im.counters.rays_hit < im.counters.rays,
              "fov %u: rays %llu hit %llu", (unsigned)fov, (unsigned long long)im.counters.rays,
              (unsigned long long)im.counters.rays_hit);
        /* Marker: lit pixels away from the ball's disc lie top right. */
        for (i = 0; i < 33 * 33; i++) {
            int px = (int)(i % 33), py = (int)(i / 33);
            double rc = sqrt((px - 16.0) * (px - 16.0) + (py - 16.0) * (py - 16.0));
            if (!im.rgba[4 * i] || rc < 6.0) continue;
            if (px > 16 && py < 16) top_right++;
            else other++;
        }
        CHECK(top_right > 4 && other == 0, "fov %u: marker pixels top right %zu, elsewhere %zu",
              (unsigned)fov, top_right, other);
        image_free(&im);
    }
    wcast_volume_destroy(v);
}

/* ---- golden images -------------------------------------------------------- */

static int read_ppm(const char *path, uint32_t *w, uint32_t *h, uint8_t **rgb)
{
    FILE *f = fopen(path, "rb");
    unsigned ww, hh, maxv;
    size_t n;
    if (!f) return 0;
    if (fscanf(f, "P6 %u %u %u", &ww, &hh, &maxv) != 3 || maxv != 255 || fgetc(f) == EOF ||
        ww == 0 || hh == 0 || ww > 4096 || hh > 4096) {
        fclose(f);
        return 0;
    }
    n = (size_t)ww * hh * 3;
    *rgb = (uint8_t *)malloc(n);
    if (fread(*rgb, 1, n, f) != n) {
        free(*rgb);
        fclose(f);
        return 0;
    }
    fclose(f);
    *w = ww;
    *h = hh;
    return 1;
}

/* Golden scenes: 64x64 of the built-in volume, early termination off so
 * that no threshold decision can amplify a last-bit difference. */
static void golden(const wcast_volume *vol, const char *name, int shaded, float fov, int skip)
{
    char path[256];
    wcast_render_options ro;
    wcast_camera cam = orbit(vol, 30.0f, 20.0f, 1.8f, fov);
    image im;
    uint32_t w, h;
    uint8_t *ref = NULL;
    default_options(&ro);
    ro.shading = (uint32_t)shaded;
    ro.early_termination = 1.0f;
    ro.skip_empty = (uint32_t)skip;
    im = render(vol, NULL, &ro, &cam, 64, 64);
    /* Relative to the repository root (where make check runs), or WCAST_FIXTURES. */
    snprintf(path, sizeof path, "%s/%s",
             getenv("WCAST_FIXTURES") ? getenv("WCAST_FIXTURES") : "fixtures", name);
    CHECK(im.status == WCAST_OK, "golden %s render", name);
    if (getenv("WCAST_WRITE_GOLDEN") && atoi(getenv("WCAST_WRITE_GOLDEN")) == 1) {
        write_ppm(path, &im);
        printf("wrote %s\n", path);
    } else if (!read_ppm(path, &w, &h, &ref)) {
        CHECK(0, "golden %s missing or unreadable (run from the repository root or set WCAST_FIXTURES)", path);
    } else {
        size_t i;
        int worst = 0;
        CHECK(w == 64 && h == 64, "golden %s is %ux%u", name, (unsigned)w, (unsigned)h);
        /* <= 1 level per channel: other compilers or libm (pow in the
         * tables, tan/sin/cos in the camera) may round a last bit
         * differently; the picture itself must not change. */
        for (i = 0; w == 64 && h == 64 && i < 64 * 64; i++) {
            int c;
            for (c = 0; c < 3; c++) {
                int d = abs((int)im.rgba[4 * i + c] - (int)ref[3 * i + c]);
                if (d > worst) worst = d;
            }
            /* Opaque background: alpha is always 255. */
            if (im.rgba[4 * i + 3] != 255) worst = 256;
        }
        CHECK(worst <= 1, "golden %s: a channel differs by %d levels", name, worst);
        CHECK(lit_pixels(&im) > 400, "golden %s: image nearly black", name);
        free(ref);
    }
    image_free(&im);
}

/* ---- bad input -------------------------------------------------------------- */

static void expect_create_fails(const char *what, const wcast_volume *vol, const wcast_index *ix,
                                const wcast_render_options *ro, wcast_status expect)
{
    wcast_renderer *r = (wcast_renderer *)&r; /* must become NULL */
    wcast_error err;
    wcast_status st;
    wcast_error_init(&err);
    st = wcast_renderer_create(vol, ix, ro, &r, &err);
    CHECK(st == expect, "%s: status %d, expected %d (%s)", what, (int)st, (int)expect,
          err.message);
    if (expect == WCAST_OK) {
        CHECK(r != NULL && r != (wcast_renderer *)&r, "%s: no renderer", what);
        if (st == WCAST_OK) wcast_renderer_destroy(r);
        return;
    }
    CHECK(r == NULL, "%s: *out not NULL on failure", what);
    CHECK(err.status == expect && err.message[0] != '\0', "%s: no message", what);
    if (st == WCAST_OK) wcast_renderer_destroy(r);
}

static void test_bad_renderer_options(const wcast_volume *vol)
{
    wcast_render_options ro;
    wcast_tf_point bad[3];
    wcast_index *ix;
    uint8_t small_levels[8] = {0};
    wcast__alloc alloc;
    uint32_t small_dims[3] = {2, 2, 2};
    wcast_error err;
    wcast_renderer *r;

    wcast_error_init(&err);
    default_options(&ro);
    CHECK(wcast_renderer_create(vol, NULL, &ro, NULL, &err) == WCAST_ERR_NULL, "NULL out");
    expect_create_fails("NULL volume", NULL, NULL, &ro, WCAST_ERR_NULL);
    expect_create_fails("NULL opts", vol, NULL, NULL, WCAST_ERR_NULL);
    ro.struct_size = 8;
    expect_create_fails("struct_size", vol, NULL, &ro, WCAST_ERR_STRUCT_SIZE);
    default_options(&ro);
    ro.mode = 7;
    expect_create_fails("mode 7", vol, NULL, &ro, WCAST_ERR_INVALID);
    default_options(&ro);
    ro.step_voxels = NAN;
    expect_create_fails("NaN step", vol, NULL, &ro, WCAST_ERR_NOT_FINITE);
    ro.step_voxels = INFINITY;
    expect_create_fails("inf step", vol, NULL, &ro, WCAST_ERR_NOT_FINITE);
    ro.step_voxels = 0.0f;
    expect_create_fails("step 0", vol, NULL, &ro, WCAST_ERR_INVALID);
    ro.step_voxels = 1.0f / 128.0f;
    expect_create_fails("step 1/128", vol, NULL, &ro, WCAST_ERR_INVALID);
    ro.step_voxels = 16.5f;
    expect_create_fails("step 16.5", vol, NULL, &ro, WCAST_ERR_INVALID);
    ro.step_voxels = -0.5f;
    expect_create_fails("negative step", vol, NULL, &ro, WCAST_ERR_INVALID);
    ro.step_voxels = 16.0f;
    expect_create_fails("step 16 is allowed", vol, NULL, &ro, WCAST_OK);
    ro.step_voxels = 1.0f / 64.0f;
    expect_create_fails("step 1/64 is allowed", vol, NULL, &ro, WCAST_OK);

    default_options(&ro);
    ro.tf_points = NULL;
    expect_create_fails("NULL TF", vol, NULL, &ro, WCAST_ERR_NULL);
    default_options(&ro);
    ro.tf_point_count = 0;
    expect_create_fails("0 TF points", vol, NULL, &ro, WCAST_ERR_INVALID);
    ro.tf_point_count = WCAST_MAX_TF_POINTS + 1;
    expect_create_fails("too many TF points", vol, NULL, &ro, WCAST_ERR_TOO_LARGE);
    memcpy(bad, tf_protein, sizeof bad);
    bad[2].value = 10.0f;
    ro.tf_points = bad;
    ro.tf_point_count = 3;
    expect_create_fails("unsorted TF", vol, NULL, &ro, WCAST_ERR_INVALID);
    bad[2].value = bad[1].value;
    expect_create_fails("repeated TF value", vol, NULL, &ro, WCAST_ERR_INVALID);
    memcpy(bad, tf_protein, sizeof bad);
    bad[1].value = NAN;
    expect_create_fails("NaN TF value", vol, NULL, &ro, WCAST_ERR_NOT_FINITE);
    memcpy(bad, tf_protein, sizeof bad);
    bad[1].opacity = NAN;
    expect_create_fails("NaN TF opacity", vol, NULL, &ro, WCAST_ERR_NOT_FINITE);
    memcpy(bad, tf_protein, sizeof bad);
    bad[2].g = 1.5f;
    expect_create_fails("TF colour > 1", vol, NULL, &ro, WCAST_ERR_INVALID);
    memcpy(bad, tf_protein, sizeof bad);
    bad[0].opacity = -0.1f;
    expect_create_fails("TF opacity < 0", vol, NULL, &ro, WCAST_ERR_INVALID);

    default_options(&ro);
    ro.opacity_unit_distance = -1.0f;
    expect_create_fails("negative unit distance", vol, NULL, &ro, WCAST_ERR_INVALID);
    ro.opacity_unit_distance = NAN;
    expect_create_fails("NaN unit distance", vol, NULL, &ro, WCAST_ERR_NOT_FINITE);
    default_options(&ro);
    ro.early_termination = 0.0f;
    expect_create_fails("ET 0", vol, NULL, &ro, WCAST_ERR_INVALID);
    ro.early_termination = 1.01f;
    expect_create_fails("ET > 1", vol, NULL, &ro, WCAST_ERR_INVALID);
    ro.early_termination = NAN;
    expect_create_fails("ET NaN", vol, NULL, &ro, WCAST_ERR_NOT_FINITE);
    default_options(&ro);
    ro.skip_empty = 3;
    expect_create_fails("skip_empty 3", vol, NULL, &ro, WCAST_ERR_INVALID);
    default_options(&ro);
    ro.shading = 3;
    expect_create_fails("shading 3", vol, NULL, &ro, WCAST_ERR_INVALID);
    default_options(&ro);
    ro.max_level = 16;
    expect_create_fails("max_level 16", vol, NULL, &ro, WCAST_ERR_INVALID);
    default_options(&ro);
    ro.background[1] = NAN;
    expect_create_fails("NaN background", vol, NULL, &ro, WCAST_ERR_NOT_FINITE);
    ro.background[1] = 1.5f;
    expect_create_fails("background > 1", vol, NULL, &ro, WCAST_ERR_INVALID);

    /* Adaptive needs a matching index. */
    default_options(&ro);
    ro.mode = WCAST_MODE_ADAPTIVE;
    expect_create_fails("adaptive without index", vol, NULL, &ro, WCAST_ERR_NULL);
    wcast__alloc_from(&alloc, NULL, NULL);
    CHECK(wcast__index_from_levels(small_levels, small_dims, &alloc, &ix, NULL) == WCAST_OK,
          "small index");
    ix->volume_fingerprint = vol->fingerprint;
    expect_create_fails("index dims differ", vol, ix, &ro, WCAST_ERR_MISMATCH);
    wcast_index_destroy(ix);
    ix = make_constant_index(vol, 1);
    ix->volume_fingerprint ^= 1;
    expect_create_fails("index fingerprint differs", vol, ix, &ro, WCAST_ERR_MISMATCH);
    ix->volume_fingerprint ^= 1;
    ix->guard = 1;
    ix->guard_step_voxels = 0.5f;
    ro.step_voxels = 0.75f;
    expect_create_fails("index guard built for a smaller step", vol, ix, &ro,
                        WCAST_ERR_MISMATCH);
    ro.step_voxels = 0.5f;
    expect_create_fails("index guard for this step", vol, ix, &ro, WCAST_OK);
    ix->guard = 0;
    ro.step_voxels = 0.75f;
    expect_create_fails("no guard: any step", vol, ix, &ro, WCAST_OK);
    /* UNIFORM ignores the index, even a wrong one. */
    ro.mode = WCAST_MODE_UNIFORM;
    ix->volume_fingerprint ^= 1;
    r = NULL;
    CHECK(wcast_renderer_create(vol, ix, &ro, &r, &err) == WCAST_OK && r,
          "uniform with an unrelated index: %s", err.message);
    wcast_renderer_destroy(r);
    wcast_index_destroy(ix);
}

static void test_bad_tiles(const wcast_volume *vol)
{
    wcast_render_options ro;
    wcast_renderer *r = NULL;
    wcast_camera cam = orbit(vol, 10.0f, 10.0f, 1.0f, 0.0f), badcam;
    wcast_frame fr, bad;
    wcast_error err;
    wcast_counters c;
    static uint8_t px[16 * 16 * 4];
    size_t i;
    int untouched = 1;
    struct {
        uint32_t x, y, w, h;
    } tiles[] = {{16, 0, 1, 1}, {0, 16, 1, 1}, {0, 0, 17, 1}, {0, 0, 1, 17}, {0, 0, 0, 4},
                 {0, 0, 4, 0},  {15, 0, 2, 1}, {1, 1, UINT32_MAX, 1}, {1, 1, 1, UINT32_MAX}};
    default_options(&ro);
    wcast_error_init(&err);
    CHECK(wcast_renderer_create(vol, NULL, &ro, &r, &err) == WCAST_OK, "create");
    memset(px, 0xab, sizeof px);
    wcast_frame_init(&fr, 16, 16, px);
    for (i = 0; i < sizeof tiles / sizeof tiles[0]; i++) {
        wcast_status st = wcast_render_tile(r, &cam, &fr, tiles[i].x, tiles[i].y, tiles[i].w,
                                            tiles[i].h, &c, &err);
        CHECK(st == WCAST_ERR_INVALID && err.message[0], "tile %zu: status %d", i, (int)st);
    }
    CHECK(wcast_render_tile(NULL, &cam, &fr, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_NULL,
          "NULL renderer");
    CHECK(wcast_render_tile(r, NULL, &fr, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_NULL,
          "NULL camera");
    CHECK(wcast_render_tile(r, &cam, NULL, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_NULL,
          "NULL frame");
    bad = fr;
    bad.rgba = NULL;
    CHECK(wcast_render_tile(r, &cam, &bad, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_NULL,
          "NULL rgba");
    bad = fr;
    bad.struct_size = 4;
    CHECK(wcast_render_tile(r, &cam, &bad, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_STRUCT_SIZE,
          "frame struct_size");
    bad = fr;
    bad.width = 0;
    CHECK(wcast_render_tile(r, &cam, &bad, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_INVALID,
          "frame width 0");
    bad = fr;
    bad.width = WCAST_MAX_IMAGE_DIM + 1;
    bad.rgba_stride = 4 * (size_t)bad.width;
    CHECK(wcast_render_tile(r, &cam, &bad, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_TOO_LARGE,
          "frame too wide");
    bad = fr;
    bad.height = WCAST_MAX_IMAGE_DIM + 1;
    CHECK(wcast_render_tile(r, &cam, &bad, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_TOO_LARGE,
          "frame too tall");
    bad = fr;
    bad.rgba_stride = 63;
    CHECK(wcast_render_tile(r, &cam, &bad, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_INVALID,
          "stride below 4*width");
    bad = fr;
    bad.rgba_stride = SIZE_MAX / 2;
    CHECK(wcast_render_tile(r, &cam, &bad, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_OVERFLOW,
          "stride overflow: %s", err.message);
    badcam = cam;
    badcam.struct_size = 1;
    CHECK(wcast_render_tile(r, &badcam, &fr, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_STRUCT_SIZE,
          "camera struct_size");
    badcam = cam;
    badcam.eye[0] = NAN;
    CHECK(wcast_render_tile(r, &badcam, &fr, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_NOT_FINITE,
          "camera NaN");
    badcam = cam;
    memcpy(badcam.eye, badcam.target, sizeof badcam.eye);
    CHECK(wcast_render_tile(r, &badcam, &fr, 0, 0, 1, 1, NULL, &err) == WCAST_ERR_INVALID,
          "camera eye == target");
    for (i = 0; i < sizeof px; i++)
        if (px[i] != 0xab) untouched = 0;
    CHECK(untouched, "a failed tile call wrote pixels");
    /* A good tile writes only its rectangle. */
    CHECK(wcast_render_tile(r, &cam, &fr, 3, 4, 5, 6, &c, &err) == WCAST_OK, "good tile: %s",
          err.message);
    untouched = 1;
    for (i = 0; i < 16 * 16; i++) {
        uint32_t x = (uint32_t)(i % 16), y = (uint32_t)(i / 16);
        int inside = x >= 3 && x < 8 && y >= 4 && y < 10;
        if (!inside && px[4 * i + 3] != 0xab) untouched = 0;
        if (inside && px[4 * i + 3] != 255) untouched = 0;
    }
    CHECK(untouched && c.rays == 30, "tile wrote outside its rectangle (rays %llu)",
          (unsigned long long)c.rays);
    wcast_renderer_destroy(r);
}

/* Cameras at the edge of float range render (mostly background) without
 * trouble: no overflow in the ray set-up (UBSan runs this too), no hang. */
/* The brute-force slab test of pixel (x, y)'s ray against the box of voxel
 * centres (the test's own, as in ref_pixel): 1 if it hits. */
static int ref_ray_hits(const wcast_volume *v, const wcast__view *view, uint32_t x, uint32_t y)
{
    double origin[3], dir[3], o[3], dv[3], t_enter = -HUGE_VAL, t_exit = HUGE_VAL;
    wcast__view_ray(view, x, y, origin, dir);
    if (!ref_clip(v, origin, dir, o, dv, &t_enter, &t_exit)) return 0;
    if (view->projection == WCAST_PROJECTION_PERSPECTIVE && t_enter < 0.0) t_enter = 0.0;
    return t_enter <= t_exit;
}

/* Rows are clipped to the columns that can hit before any ray is set up
 * (orthographic: a slab test linear in the pixel; perspective: the box's
 * projected outline): no ray that hits may be dropped. Views along the axes
 * (rays parallel to faces), oblique ones, off-centre targets, a speck-sized
 * volume, an eye inside the box, a 1-voxel axis, anisotropic spacing and
 * non-square frames; the renderer's rays_hit must equal the brute-force
 * count and every missed pixel must be the background. */
static void test_row_spans(void)
{
    static const float views[][4] = {/* azimuth, elevation, zoom, ortho height scale */
                                     {0, 0, 1, 1},     {90, 0, 1, 1},   {0, 90, 1, 1},
                                     {45, 0, 1.3f, 1}, {30, 20, 1, 1},  {-60, -35, 2.5f, 1},
                                     {123, 71, 0.7f, 1}, {10, 10, 1, 1e4f}, {180, -89, 4, 1}};
    static const float aniso[3] = {1.0f, 0.5f, 2.25f};
    static const uint32_t shapes[3][3] = {{12, 9, 7}, {1, 6, 5}, {8, 8, 1}};
    uint8_t voxels[12 * 9 * 7];
    wcast_render_options ro;
    size_t i;
    int s, k, sp, fov;
    for (i = 0; i < sizeof voxels; i++) voxels[i] = (uint8_t)(40 + (i * 37) % 200);
    default_options(&ro);
    ro.background[0] = 0.2f;
    ro.background[3] = 1.0f;
    for (s = 0; s < 3; s++)
        for (sp = 0; sp < 2; sp++) {
            wcast_volume *v = make_volume(WCAST_SAMPLE_UINT8, shapes[s][0], shapes[s][1],
                                          shapes[s][2], voxels, sp ? aniso : NULL);
            if (!v) continue;
            for (k = 0; k < 2 * (int)(sizeof views / sizeof views[0]); k++) {
                const int view_k = k / 2;
                wcast_camera cam;
                fov = k % 2 ? 40 : 0;
                cam = orbit(v, views[view_k][0], views[view_k][1], views[view_k][2], (float)fov);
                const uint32_t w = 37, h = 23;
                wcast__view view;
                uint64_t hits = 0;
                size_t wrong_miss = 0;
                uint32_t x, y;
                image im;
                if (!fov) cam.ortho_height *= views[view_k][3];
                else if (views[view_k][3] > 1.0f) cam.fov_y_degrees = 0.01f; /* a speck */
                if (view_k == 5) cam.target[0] += 3.0f; /* off centre */
                im = render(v, NULL, &ro, &cam, w, h);
                if (!fov) {
                    /* The AVX2 four-ray set-up against ray_setup, ray by ray, for
                     * steps below and above a voxel (the grid step's high word). */
                    static const float set_up_steps[] = {0.5f, 2.9f, 16.0f};
                    size_t q;
                    for (q = 0; q < sizeof set_up_steps / sizeof set_up_steps[0]; q++) {
                        wcast_render_options so = ro;
                        wcast_renderer *r = NULL;
                        uint64_t compared = 0, differ = 1;
                        so.step_voxels = set_up_steps[q];
                        if (wcast_renderer_create(v, NULL, &so, &r, NULL) == WCAST_OK)
                            differ = wcast__ray_setup4_mismatches(r, &cam, w, h, &compared);
                        CHECK(differ == 0 && (compared > 0 || wcast__caster_best_isa() == 0),
                              "four-ray set-up %ux%ux%u spacing %d view %d step %g: %llu of %llu "
                              "rays differ",
                              (unsigned)shapes[s][0], (unsigned)shapes[s][1],
                              (unsigned)shapes[s][2], sp, view_k, (double)set_up_steps[q],
                              (unsigned long long)differ, (unsigned long long)compared);
                        wcast_renderer_destroy(r);
                    }
                }
                wcast__view_setup(&cam, v, w, h, &view);
                for (y = 0; y < h; y++)
                    for (x = 0; x < w; x++) {
                        const uint8_t *px = im.rgba + 4 * ((size_t)y * w + x);
                        if (ref_ray_hits(v, &view, x, y)) hits++;
                        else if (px[0] != 51 || px[1] != 0 || px[2] != 0 || px[3] != 255)
                            wrong_miss++;
                    }
                CHECK(im.status == WCAST_OK && im.counters.rays_hit == hits && wrong_miss == 0 &&
                          counters_add_up(&im.counters),
                      "row spans %ux%ux%u spacing %d view %d fov %d: rays_hit %llu, brute force %llu,"
                      " %zu missed pixels not background",
                      (unsigned)shapes[s][0], (unsigned)shapes[s][1], (unsigned)shapes[s][2], sp,
                      view_k, fov,
                      (unsigned long long)im.counters.rays_hit, (unsigned long long)hits,
                      wrong_miss);
                image_free(&im);
            }
            wcast_volume_destroy(v);
        }
}

static void test_extreme_cameras(const wcast_volume *vol)
{
    wcast_render_options ro;
    wcast_camera cam;
    image im;
    float far_away[3] = {1e30f, -3e38f, 1e-30f};
    int k;
    default_options(&ro);
    ro.skip_empty = 1;
    for (k = 0; k < 3; k++) {
        wcast_camera_init(&cam);
        cam.projection = k == 2 ? WCAST_PROJECTION_ORTHOGRAPHIC : WCAST_PROJECTION_PERSPECTIVE;
        cam.eye[0] = 31.5f;
        cam.eye[1] = 31.5f;
        cam.eye[2] = far_away[k];
        cam.target[0] = cam.target[1] = cam.target[2] = 31.5f;
        cam.fov_y_degrees = 1e-3f;
        cam.ortho_height = k == 2 ? 1e-3f : 1.0f;
        im = render(vol, NULL, &ro, &cam, 16, 16);
        CHECK(im.status == WCAST_OK && counters_add_up(&im.counters),
              "extreme camera %d: status %d", k, (int)im.status);
        image_free(&im);
    }
    /* Huge orthographic height: the volume is a speck, every ray is valid. */
    cam = orbit(vol, 10.0f, 10.0f, 1.0f, 0.0f);
    cam.ortho_height = 1e30f;
    im = render(vol, NULL, &ro, &cam, 16, 16);
    CHECK(im.status == WCAST_OK && counters_add_up(&im.counters), "huge ortho height");
    image_free(&im);
}

/* ---- with the real index (once wcast_index_create exists) ----------------- */

static void adaptive_vs_uniform(const char *what, const wcast_volume *vol,
                                const wcast_tf_point *tf, uint32_t tf_count)
{
    static const uint32_t wavelets[3] = {WCAST_WAVELET_HAAR, WCAST_WAVELET_D4,
                                         WCAST_WAVELET_BL33};
    static const float bounds[5] = {0.0f, 1.0f, 3.0f, 5.0f, 10.0f};
    wcast_render_options ro;
    wcast_camera cam = orbit(vol, 30.0f, 20.0f, 1.3f, 30.0f);
    image uni;
    int w, e;
    wcast_render_options_init(&ro);
    ro.tf_points = tf;
    ro.tf_point_count = tf_count;
    uni = render(vol, NULL, &ro, &cam, 64, 64);
    for (w = 0; w < (quick ? 1 : 3); w++) {
        wcast_analysis_options ao;
        wcast_analysis *an = NULL;
        wcast_error err;
        uint64_t prev = UINT64_MAX;
        wcast_error_init(&err);
        wcast_analysis_options_init(&ao);
        ao.wavelet = wavelets[w];
        if (wcast_analysis_create(vol, &ao, &an, &err) != WCAST_OK) {
            CHECK(0, "%s: analysis %u: %s", what, (unsigned)wavelets[w], err.message);
            continue;
        }
        for (e = 0; e < (quick ? 1 : 5); e++) {
            wcast_index_options io;
            wcast_index *ix = NULL;
            image ada;
            wcast_index_options_init(&io);
            io.error_bound = bounds[e];
            if (wcast_index_create(an, &io, &ix, &err) != WCAST_OK) {
                CHECK(0, "%s: index: %s", what, err.message);
                continue;
            }
            ro.mode = WCAST_MODE_ADAPTIVE;
            ada = render(vol, ix, &ro, &cam, 64, 64);
            ro.mode = WCAST_MODE_UNIFORM;
            CHECK(ada.status == WCAST_OK && counters_add_up(&ada.counters), "%s: adaptive",
                  what);
            if (e == 0) {
                image ada_skip;
                /* E = 0 with the guard: only certified-smooth stretches are
                 * stepped over, so the image is the reference up to float
                 * rounding of the longer steps' sample positions: 1 level. */
                CHECK(max_channel_diff(&ada, &uni) <= 1,
                      "%s wavelet %u E=0: adaptive differs from uniform by %d levels", what,
                      (unsigned)wavelets[w], max_channel_diff(&ada, &uni));
                /* The same with empty-space skipping on top. */
                ro.mode = WCAST_MODE_ADAPTIVE;
                ro.skip_empty = 1;
                ada_skip = render(vol, ix, &ro, &cam, 64, 64);
                ro.mode = WCAST_MODE_UNIFORM;
                ro.skip_empty = 0;
                CHECK(ada_skip.status == WCAST_OK && max_channel_diff(&ada_skip, &uni) <= 1 &&
                          ada_skip.counters.samples <= ada.counters.samples,
                      "%s wavelet %u E=0 + skipping: differs by %d levels", what,
                      (unsigned)wavelets[w], max_channel_diff(&ada_skip, &uni));
                image_free(&ada_skip);
            }
            CHECK(ada.counters.samples <= prev,
                  "%s wavelet %u: samples rose from %llu to %llu at E=%g", what,
                  (unsigned)wavelets[w], (unsigned long long)prev,
                  (unsigned long long)ada.counters.samples, (double)bounds[e]);
            printf("  %s wavelet %u E=%-4g samples %5.1f %% of uniform, max diff %d\n", what,
                   (unsigned)wavelets[w], (double)bounds[e],
                   100.0 * (double)ada.counters.samples / (double)uni.counters.samples,
                   max_channel_diff(&ada, &uni));
            prev = ada.counters.samples;
            image_free(&ada);
            wcast_index_destroy(ix);
        }
        wcast_analysis_destroy(an);
    }
    image_free(&uni);
}

static int index_builder_works(const wcast_volume *vol)
{
    wcast_analysis_options ao;
    wcast_index_options io;
    wcast_analysis *an = NULL;
    wcast_index *ix = NULL;
    int ok;
    wcast_analysis_options_init(&ao);
    wcast_index_options_init(&io);
    ao.wavelet = WCAST_WAVELET_HAAR;
    ok = wcast_analysis_create(vol, &ao, &an, NULL) == WCAST_OK &&
         wcast_index_create(an, &io, &ix, NULL) == WCAST_OK;
    wcast_index_destroy(ix);
    wcast_analysis_destroy(an);
    return ok;
}

static void test_real_index(const wcast_volume *vol)
{
    static uint8_t plate[33 * 33 * 33];
    char buf[512];
    const char *neghip;
    wcast_volume *v;
    if (!index_builder_works(vol)) {
        SKIP("wcast_index_create does not work yet: adaptive-vs-uniform test not run");
        return;
    }
    adaptive_vs_uniform("built-in", vol, tf_protein, TF_PROTEIN_COUNT);
    if (quick) return;
    make_plate(plate, 33, 16);
    v = make_volume(WCAST_SAMPLE_UINT8, 33, 33, 33, plate, NULL);
    adaptive_vs_uniform("thin plate", v, tf_plate, 3);
    wcast_volume_destroy(v);
    neghip = check_shared_data("neghip_64x64x64_uint8.raw", buf, sizeof buf);
    if (neghip) {
        static uint8_t data[N64 * N64 * N64];
        FILE *f = fopen(neghip, "rb");
        size_t got = f ? fread(data, 1, sizeof data, f) : 0;
        if (f) fclose(f);
        CHECK(got == sizeof data, "neghip: read %zu bytes", got);
        v = make_volume(WCAST_SAMPLE_UINT8, N64, N64, N64, data, NULL);
        adaptive_vs_uniform("neghip", v, tf_protein, TF_PROTEIN_COUNT);
        wcast_volume_destroy(v);
    } else {
        SKIP("../shared/data/neghip_64x64x64_uint8.raw not found");
    }
}

int main(void)
{
    wcast_volume *vol, *vol_f32, *vol_i16, *vol_u16;
    float *f32 = (float *)malloc(sizeof(float) * N64 * N64 * N64);
    int16_t *i16 = (int16_t *)malloc(sizeof(int16_t) * N64 * N64 * N64);
    uint16_t *u16 = (uint16_t *)malloc(sizeof(uint16_t) * N64 * N64 * N64);
    const float aniso[3] = {1.0f, 0.8f, 1.25f};
    wcast_tf_point tf_f32[TF_PROTEIN_COUNT], tf_i16[TF_PROTEIN_COUNT], tf_u16[TF_PROTEIN_COUNT];
    size_t i;

    quick = getenv("WCAST_TEST_QUICK") && atoi(getenv("WCAST_TEST_QUICK")) == 1;
    CHECK(wcast_builtin_protein(N64, builtin_voxels), "built-in volume");
    /* The same data as float (scaled, offset, non-integer, with anisotropic
     * spacing for variety), as int16 (CT-like negative offset) and as
     * uint16 (CT-like range). */
    CHECK(f32 && i16 && u16, "samples");
    if (!f32 || !i16 || !u16) return check_summary("test_caster");
    for (i = 0; i < N64 * N64 * N64; i++) {
        f32[i] = (float)(builtin_voxels[i] * 0.037 - 3.0);
        i16[i] = (int16_t)(builtin_voxels[i] * 8 - 1024);
        u16[i] = (uint16_t)(builtin_voxels[i] * 200u + 7u);
    }
    tf_rescaled(tf_f32, 0.037, -3.0);
    tf_rescaled(tf_i16, 8.0, -1024.0);
    tf_rescaled(tf_u16, 200.0, 7.0);
    vol = make_volume(WCAST_SAMPLE_UINT8, N64, N64, N64, builtin_voxels, NULL);
    vol_f32 = make_volume(WCAST_SAMPLE_FLOAT32, N64, N64, N64, f32, aniso);
    vol_i16 = make_volume(WCAST_SAMPLE_INT16, N64, N64, N64, i16, NULL);
    vol_u16 = make_volume(WCAST_SAMPLE_UINT16, N64, N64, N64, u16, NULL);
    CHECK(vol && vol_f32 && vol_i16 && vol_u16, "volumes");
    if (!vol || !vol_f32 || !vol_i16 || !vol_u16) return check_summary("test_caster");

    if (getenv("WCAST_WRITE_GOLDEN")) {
        golden(vol, "golden_ortho_64.ppm", 0, 0.0f, 0);
        golden(vol, "golden_persp_shaded_64.ppm", 1, 35.0f, 0);
        return check_summary("test_caster");
    }
    /* Each call is one shard group (check_shard, tests/check.h). */
    if (check_shard()) test_reference(vol, vol_f32, vol_i16, vol_u16, tf_f32, tf_i16, tf_u16);
    if (check_shard()) test_skipping(vol, vol_f32, vol_i16, tf_f32, tf_i16);
    if (check_shard()) test_adaptive_hand_made(vol);
    if (check_shard()) test_adaptive_skip_loop(vol);
    if (check_shard()) test_nothing_to_skip(vol);
    {
        /* every sample type, each with its transfer function */
        const wcast_volume *const typed[SAMPLE_TYPES] = {vol, vol_f32, vol_i16, vol_u16};
        const wcast_tf_point *const typed_tf[SAMPLE_TYPES] = {tf_protein, tf_f32, tf_i16, tf_u16};
        if (check_shard()) {
            test_isa_variants(typed, typed_tf);
            test_no_subnormals(typed, typed_tf);
        }
        if (check_shard()) test_precomputed_gradients(typed, typed_tf);
    }
    test_occupancy_bounds(vol, vol_f32, tf_f32); /* (every shard: check_shard_part) */
    if (check_shard()) test_routing(vol);
    if (check_shard()) test_opacity_units();
    if (check_shard()) test_tiny_range();
    if (check_shard()) test_step_convergence(vol);
    if (check_shard()) test_thin_plate();
    if (check_shard()) test_early_termination(vol);
    if (check_shard()) test_projections();
    if (check_shard()) test_row_spans();
    if (check_shard()) golden(vol, "golden_ortho_64.ppm", 0, 0.0f, 0);
    if (check_shard()) golden(vol, "golden_persp_shaded_64.ppm", 1, 35.0f, 0);
    /* The goldens again with skipping: the same pixels. */
    if (check_shard()) golden(vol, "golden_ortho_64.ppm", 0, 0.0f, 1);
    if (check_shard()) golden(vol, "golden_persp_shaded_64.ppm", 1, 35.0f, 1);
    if (check_shard()) test_bad_renderer_options(vol);
    if (check_shard()) test_bad_tiles(vol);
    if (check_shard()) test_extreme_cameras(vol);
    if (check_shard()) test_real_index(vol);

    wcast_volume_destroy(vol);
    wcast_volume_destroy(vol_f32);
    wcast_volume_destroy(vol_i16);
    wcast_volume_destroy(vol_u16);
    free(f32);
    free(i16);
    free(u16);
    return check_summary("test_caster");
}

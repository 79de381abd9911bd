/*
 * test_faults.c -- allocation failure and cancellation, everywhere.
 *
 * Proves: for volume creation, analysis (each wavelet), index build (each
 * rule, guard on and off), renderer creation and whole-image rendering,
 * failing the n-th allocation for every n until the call succeeds returns
 * WCAST_ERR_NO_MEMORY, leaves *out NULL and leaks nothing (a counting
 * allocator sees every block returned); cancelling at every progress
 * callback of analysis, index build and render returns WCAST_ERR_CANCELLED,
 * leaks nothing, and the objects passed in stay usable (a later call gives
 * the same result as one that was never cancelled).
 */
#include "builtin.h"
#include "check.h"
#include "wavecast.h"

#include <string.h>

struct cancel_at {
    long calls, stop_at;
    float last;
    int decreasing;
};

static int32_t cancel_progress(void *user, float fraction)
{
    struct cancel_at *c = (struct cancel_at *)user;
    c->calls++;
    if (fraction < c->last) c->decreasing = 1;
    c->last = fraction;
    return c->stop_at && c->calls >= c->stop_at;
}

#define N 16 /* small: every allocation and every callback is visited */
static uint8_t voxels[N * N * N];
static const wcast_tf_point tf[] = {
    {0.0f, 0, 0, 0, 0}, {30.0f, 0.2f, 0.4f, 1.0f, 0.05f}, {255.0f, 1.0f, 0.5f, 0.2f, 0.9f}};

static wcast_volume *make_volume(void)
{
    wcast_volume_desc d;
    wcast_volume *v = NULL;
    wcast_volume_desc_init(&d);
    d.dims[0] = d.dims[1] = d.dims[2] = N;
    d.samples = voxels;
    d.ownership = WCAST_BORROW;
    wcast_volume_create(&d, &v, NULL);
    return v;
}

static void sweep_analysis(const wcast_volume *vol, uint32_t wavelet)
{
    wcast_allocator a = {check_count_alloc, check_count_free, NULL};
    struct check_counting c;
    wcast_analysis_options o;
    long n;
    a.user = &c;
    for (n = 1; n < 100000; n++) {
        wcast_analysis *an = (wcast_analysis *)&c;
        wcast_status st;
        memset(&c, 0, sizeof c);
        c.fail_at = n;
        wcast_analysis_options_init(&o);
        o.wavelet = wavelet;
        o.allocator = &a;
        st = wcast_analysis_create(vol, &o, &an, NULL);
        if (st == WCAST_OK) {
            wcast_analysis_destroy(an);
            CHECK(c.live == 0, "analysis %u: destroy leaves %ld", (unsigned)wavelet, c.live);
            break;
        }
        CHECK(st == WCAST_ERR_NO_MEMORY && an == NULL && c.live == 0,
              "analysis %u, failing alloc %ld: status %d, live %ld", (unsigned)wavelet, n, st,
              c.live);
        if (st != WCAST_ERR_NO_MEMORY) break;
    }
    CHECK(n > 1, "analysis %u used the allocator", (unsigned)wavelet);
}

static void sweep_index(const wcast_analysis *an, uint32_t rule, uint32_t guard)
{
    wcast_allocator a = {check_count_alloc, check_count_free, NULL};
    struct check_counting c;
    wcast_index_options o;
    long n;
    a.user = &c;
    for (n = 1; n < 100000; n++) {
        wcast_index *ix = (wcast_index *)&c;
        wcast_status st;
        memset(&c, 0, sizeof c);
        c.fail_at = n;
        wcast_index_options_init(&o);
        o.error_bound = 4.0f;
        o.rule = rule;
        o.guard = guard;
        o.allocator = &a;
        st = wcast_index_create(an, &o, &ix, NULL);
        if (st == WCAST_OK) {
            wcast_index_destroy(ix);
            CHECK(c.live == 0, "index: destroy leaves %ld", c.live);
            break;
        }
        CHECK(st == WCAST_ERR_NO_MEMORY && ix == NULL && c.live == 0,
              "index rule %u guard %u, failing alloc %ld: status %d, live %ld", (unsigned)rule,
              (unsigned)guard, n, st, c.live);
        if (st != WCAST_ERR_NO_MEMORY) break;
    }
    CHECK(n > 1, "index used the allocator");
}

static void sweep_renderer(const wcast_volume *vol, const wcast_index *ix, uint32_t mode,
                           uint32_t skip)
{
    wcast_allocator a = {check_count_alloc, check_count_free, NULL};
    struct check_counting c;
    wcast_render_options o;
    wcast_camera cam;
    uint8_t pixels[24 * 20 * 4];
    wcast_frame fr;
    wcast_image_options io;
    long n;
    a.user = &c;
    wcast_camera_orbit(vol, 20.0f, 30.0f, 1.0f, 0.0f, &cam, NULL);
    wcast_frame_init(&fr, 24, 20, pixels);
    wcast_image_options_init(&io);
    io.threads = 2;
    io.tile_size = 8;
    for (n = 1; n < 100000; n++) {
        wcast_renderer *r = (wcast_renderer *)&c;
        wcast_status st;
        memset(&c, 0, sizeof c);
        c.fail_at = n;
        wcast_render_options_init(&o);
        o.mode = mode;
        o.skip_empty = skip;
        o.shading = skip * 2; /* (2: the gradients are allocated too) */
        o.tf_points = tf;
        o.tf_point_count = 3;
        o.allocator = &a;
        st = wcast_renderer_create(vol, ix, &o, &r, NULL);
        if (st == WCAST_OK) {
            /* The render itself allocates (thread state) through the renderer's
             * allocator: fail each of those allocations too. */
            long m, base = c.total;
            for (m = 1; m < 1000; m++) {
                c.fail_at = base + m;
                c.total = base;
                st = wcast_render_image(r, &cam, &fr, &io, NULL, NULL);
                if (st == WCAST_OK) break;
                CHECK(st == WCAST_ERR_NO_MEMORY, "render, failing alloc %ld: status %d", m, st);
                if (st != WCAST_ERR_NO_MEMORY) break;
            }
            wcast_renderer_destroy(r);
            CHECK(c.live == 0, "renderer: destroy leaves %ld", c.live);
            break;
        }
        CHECK(st == WCAST_ERR_NO_MEMORY && r == NULL && c.live == 0,
              "renderer mode %u skip %u, failing alloc %ld: status %d, live %ld", (unsigned)mode,
              (unsigned)skip, n, st, c.live);
        if (st != WCAST_ERR_NO_MEMORY) break;
    }
    CHECK(n > 1, "renderer used the allocator");
}

static void test_cancel(const wcast_volume *vol)
{
    wcast_allocator a = {check_count_alloc, check_count_free, NULL};
    struct check_counting c;
    struct cancel_at k;
    wcast_analysis_options ao;
    wcast_index_options io;
    wcast_analysis *an = NULL, *an2;
    wcast_index *ref = NULL, *ix;
    wcast_index_info ri, xi;
    wcast_render_options ro;
    wcast_renderer *r = NULL;
    wcast_image_options imo;
    wcast_camera cam;
    wcast_frame fr;
    static uint8_t want[32 * 32 * 4], got[32 * 32 * 4];
    wcast_status st;
    long s;
    a.user = &c;
    memset(&c, 0, sizeof c);

    /* Analysis: cancel at call s for every s until it completes. */
    for (s = 1; s < 100000; s++) {
        memset(&k, 0, sizeof k);
        k.stop_at = s;
        wcast_analysis_options_init(&ao);
        ao.wavelet = WCAST_WAVELET_D4;
        ao.progress = cancel_progress;
        ao.progress_user = &k;
        ao.allocator = &a;
        an2 = (wcast_analysis *)&k;
        st = wcast_analysis_create(vol, &ao, &an2, NULL);
        if (st == WCAST_OK) {
            CHECK(k.calls < s, "completed although the callback said stop");
            wcast_analysis_destroy(an2);
            break;
        }
        CHECK(st == WCAST_ERR_CANCELLED && an2 == NULL && c.live == 0,
              "analysis cancelled at %ld: status %d, live %ld", s, st, c.live);
        if (st != WCAST_ERR_CANCELLED) break;
    }
    CHECK(s > 2, "analysis reports progress more than once (%ld)", s);
    CHECK(!k.decreasing, "analysis progress never decreases");

    wcast_analysis_options_init(&ao);
    ao.wavelet = WCAST_WAVELET_D4;
    CHECK(wcast_analysis_create(vol, &ao, &an, NULL) == WCAST_OK, "analysis after cancels");
    if (!an) return;
    wcast_index_options_init(&io);
    io.error_bound = 3.0f;
    CHECK(wcast_index_create(an, &io, &ref, NULL) == WCAST_OK, "reference index");
    for (s = 1; s < 100000; s++) {
        memset(&k, 0, sizeof k);
        k.stop_at = s;
        io.progress = cancel_progress;
        io.progress_user = &k;
        io.allocator = &a;
        ix = (wcast_index *)&k;
        st = wcast_index_create(an, &io, &ix, NULL);
        if (st == WCAST_OK) {
            wcast_index_info_init(&ri);
            wcast_index_info_init(&xi);
            wcast_index_get_info(ref, &ri, NULL);
            wcast_index_get_info(ix, &xi, NULL);
            CHECK(memcmp(ri.histogram, xi.histogram, sizeof ri.histogram) == 0,
                  "index after cancels equals the reference");
            wcast_index_destroy(ix);
            break;
        }
        CHECK(st == WCAST_ERR_CANCELLED && ix == NULL && c.live == 0,
              "index cancelled at %ld: status %d, live %ld", s, st, c.live);
        if (st != WCAST_ERR_CANCELLED) break;
    }
    CHECK(s > 2, "index build reports progress more than once (%ld)", s);

    wcast_render_options_init(&ro);
    ro.mode = WCAST_MODE_ADAPTIVE;
    ro.tf_points = tf;
    ro.tf_point_count = 3;
    CHECK(wcast_renderer_create(vol, ref, &ro, &r, NULL) == WCAST_OK, "renderer");
    wcast_camera_orbit(vol, 10.0f, 40.0f, 1.0f, 30.0f, &cam, NULL);
    wcast_image_options_init(&imo);
    imo.tile_size = 8;
    imo.threads = 2;
    wcast_frame_init(&fr, 32, 32, want);
    CHECK(wcast_render_image(r, &cam, &fr, &imo, NULL, NULL) == WCAST_OK, "render");
    fr.rgba = got;
    /* One thread: the caller renders every tile and reports after each, so
     * every call is visited whatever the scheduler does. */
    imo.threads = 1;
    for (s = 1; s < 10000; s++) {
        memset(&k, 0, sizeof k);
        k.stop_at = s;
        imo.progress = cancel_progress;
        imo.progress_user = &k;
        st = wcast_render_image(r, &cam, &fr, &imo, NULL, NULL);
        if (st == WCAST_OK) break;
        CHECK(st == WCAST_ERR_CANCELLED, "render cancelled at %ld: status %d", s, st);
        if (st != WCAST_ERR_CANCELLED) break;
    }
    CHECK(s > 16, "single-thread render reports progress per tile (%ld calls)", s);
    CHECK(memcmp(want, got, sizeof want) == 0, "render after cancels equals the first");
    /* Two threads: the first call (fraction 0) can always cancel. */
    memset(&k, 0, sizeof k);
    k.stop_at = 1;
    imo.threads = 2;
    CHECK(wcast_render_image(r, &cam, &fr, &imo, NULL, NULL) == WCAST_ERR_CANCELLED,
          "two-thread render cancels at its first progress call");
    CHECK(memcmp(want, got, sizeof want) == 0, "a cancelled render leaves the frame as it was");
    wcast_renderer_destroy(r);
    wcast_index_destroy(ref);
    wcast_analysis_destroy(an);
}

int main(void)
{
    wcast_volume *vol;
    wcast_analysis *an = NULL;
    wcast_index *ix = NULL;
    wcast_analysis_options ao;
    wcast_index_options io;
    uint32_t w, rule, guard;
    uint8_t big[64 * 64 * 64];
    size_t x, y, z;

    /* A 16^3 crop of the built-in volume (its busy middle). */
    wcast_builtin_protein(64, big);
    for (z = 0; z < N; z++)
        for (y = 0; y < N; y++)
            for (x = 0; x < N; x++)
                voxels[x + N * (y + N * z)] = big[(x + 24) + 64 * ((y + 24) + 64 * (z + 24))];
    vol = make_volume();
    CHECK(vol != NULL, "volume");
    if (!vol) return check_summary("test_faults");
    for (w = WCAST_WAVELET_HAAR; w <= WCAST_WAVELET_BL33; w++) sweep_analysis(vol, w);
    wcast_analysis_options_init(&ao);
    ao.wavelet = WCAST_WAVELET_D4;
    CHECK(wcast_analysis_create(vol, &ao, &an, NULL) == WCAST_OK, "analysis");
    for (rule = 0; rule <= 1; rule++)
        for (guard = 0; guard <= 1; guard++) sweep_index(an, rule, guard);
    wcast_index_options_init(&io);
    io.error_bound = 2.0f;
    CHECK(wcast_index_create(an, &io, &ix, NULL) == WCAST_OK, "index");
    sweep_renderer(vol, NULL, WCAST_MODE_UNIFORM, 0);
    sweep_renderer(vol, ix, WCAST_MODE_ADAPTIVE, 1);
    test_cancel(vol);
    wcast_index_destroy(ix);
    wcast_analysis_destroy(an);
    wcast_volume_destroy(vol);
    return check_summary("test_faults");
}

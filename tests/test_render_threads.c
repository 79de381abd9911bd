/*
 * test_render_threads.c -- whole-image rendering does not depend on how the
 * work is split: for threads 1, 2, 3, 8 and tile sizes 1, 7, 16, 64 the
 * pixels, the per-pixel diagnostics and the counters are bit-identical to
 * a single wcast_render_tile call over the whole frame, and so are an
 * irregular hand-made tiling and tiles rendered concurrently by the
 * caller's own threads. Progress runs on the calling thread, rises to 1;
 * cancelling at the first call returns CANCELLED and writes nothing,
 * cancelling later leaves only correct pixels. Bad image options give the
 * documented status.
 */
#include "builtin.h"
#include "check.h"
#include "internal.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N 64u
#define W 67u /* not a multiple of any tile size tried */
#define H 53u

static const wcast_tf_point tf[] = {{0.0f, 0.0f, 0.0f, 0.0f, 0.0f},
                                    {20.0f, 0.1f, 0.3f, 1.0f, 0.0f},
                                    {60.0f, 0.2f, 0.6f, 1.0f, 0.3f},
                                    {120.0f, 1.0f, 0.8f, 0.2f, 0.6f},
                                    {255.0f, 1.0f, 0.2f, 0.1f, 1.0f}};

static int quick;

typedef struct buffers {
    uint8_t rgba[W * H * 4];
    uint32_t samples[W * H];
    float mean_level[W * H];
} buffers;

static void frame_for(wcast_frame *fr, buffers *b)
{
    memset(b->rgba, 0x5a, sizeof b->rgba);
    memset(b->samples, 0xff, sizeof b->samples);
    memset(b->mean_level, 0, sizeof b->mean_level);
    wcast_frame_init(fr, W, H, b->rgba);
    fr->samples = b->samples;
    fr->mean_level = b->mean_level;
}

static int same(const buffers *a, const buffers *b)
{
    return memcmp(a->rgba, b->rgba, sizeof a->rgba) == 0 &&
           memcmp(a->samples, b->samples, sizeof a->samples) == 0 &&
           memcmp(a->mean_level, b->mean_level, sizeof a->mean_level) == 0;
}

static void counters_sum(wcast_counters *sum, const wcast_counters *c)
{
    uint32_t l;
    sum->rays += c->rays;
    sum->rays_hit += c->rays_hit;
    sum->rays_terminated += c->rays_terminated;
    sum->grid_points += c->grid_points;
    sum->samples += c->samples;
    sum->skipped_empty += c->skipped_empty;
    sum->skipped_adaptive += c->skipped_adaptive;
    for (l = 0; l < WCAST_LEVEL_COUNT; l++) sum->samples_per_level[l] += c->samples_per_level[l];
}

/* ---- progress callbacks ------------------------------------------------- */

typedef struct progress_log {
    pthread_t caller;
    int calls, cancel_at, wrong_thread, decreasing;
    float last;
} progress_log;

static int32_t on_progress(void *user, float fraction)
{
    progress_log *p = (progress_log *)user;
    if (!pthread_equal(pthread_self(), p->caller)) p->wrong_thread++;
    if (fraction < p->last || fraction < 0.0f || fraction > 1.0f) p->decreasing++;
    p->last = fraction;
    p->calls++;
    return p->cancel_at && p->calls >= p->cancel_at;
}

/* ---- concurrent tiles from the caller's threads ----------------------- */

/* A job for a thread of ours: a band of rows (tile_thread) or a whole
 * image with its own threads (image_thread). */
typedef struct render_job {
    const wcast_renderer *r;
    const wcast_camera *cam;
    const wcast_frame *fr;
    uint32_t y0, y1;             /* tile_thread */
    uint32_t threads, tile_size; /* image_thread */
    wcast_counters c;
    wcast_status st;
} render_job;

static void *tile_thread(void *arg)
{
    render_job *j = (render_job *)arg;
    wcast_error err;
    wcast_error_init(&err);
    j->st = wcast_render_tile(j->r, j->cam, j->fr, 0, j->y0, W, j->y1 - j->y0, &j->c, &err);
    return NULL;
}

static void *image_thread(void *arg)
{
    render_job *j = (render_job *)arg;
    wcast_image_options io;
    wcast_error err;
    wcast_error_init(&err);
    wcast_image_options_init(&io);
    io.threads = j->threads;
    io.tile_size = j->tile_size;
    j->st = wcast_render_image(j->r, j->cam, j->fr, &io, &j->c, &err);
    return NULL;
}

static void run_scene(const char *what, const wcast_renderer *r, const wcast_camera *cam)
{
    static const uint32_t threads[4] = {1, 2, 3, 8}, tiles[4] = {1, 7, 16, 64};
    static buffers ref, got;
    static const uint32_t cuts_x[] = {0, 13, 14, 40, W}, cuts_y[] = {0, 5, 30, 31, H};
    wcast_frame fr;
    wcast_counters cref, c, sum;
    wcast_error err;
    wcast_image_options io;
    int t, s, i, j;
    render_job jobs[4];
    pthread_t th[4];

    wcast_error_init(&err);
    /* The reference: one tile, the whole frame. */
    frame_for(&fr, &ref);
    CHECK(wcast_render_tile(r, cam, &fr, 0, 0, W, H, &cref, &err) == WCAST_OK, "%s: whole tile",
          what);
    CHECK(cref.rays == W * H && cref.samples > 1000, "%s: reference rendered %llu samples", what,
          (unsigned long long)cref.samples);

    /* WCAST_TEST_QUICK=1 (valgrind, TSan): threads/tiles 1/1, 3/64, 8/7 only. */
    for (t = 0; t < 4; t++)
        for (s = 0; s < 4; s++) {
            if (quick && !((t == 0 && s == 0) || (t == 2 && s == 3) || (t == 3 && s == 1)))
                continue;
            frame_for(&fr, &got);
            wcast_image_options_init(&io);
            io.threads = threads[t];
            io.tile_size = tiles[s];
            memset(&c, 0x77, sizeof c);
            CHECK(wcast_render_image(r, cam, &fr, &io, &c, &err) == WCAST_OK, "%s: %s", what,
                  err.message);
            CHECK(same(&ref, &got), "%s: threads %u tile %u: image differs", what,
                  (unsigned)threads[t], (unsigned)tiles[s]);
            CHECK(memcmp(&c, &cref, sizeof c) == 0, "%s: threads %u tile %u: counters differ",
                  what, (unsigned)threads[t], (unsigned)tiles[s]);
        }

    /* A hand-made irregular tiling with tile calls. */
    frame_for(&fr, &got);
    wcast_counters_init(&sum);
    for (j = 0; j + 1 < (int)(sizeof cuts_y / sizeof cuts_y[0]); j++)
        for (i = 0; i + 1 < (int)(sizeof cuts_x / sizeof cuts_x[0]); i++) {
            CHECK(wcast_render_tile(r, cam, &fr, cuts_x[i], cuts_y[j], cuts_x[i + 1] - cuts_x[i],
                                    cuts_y[j + 1] - cuts_y[j], &c, &err) == WCAST_OK,
                  "%s: hand tile: %s", what, err.message);
            counters_sum(&sum, &c);
        }
    CHECK(same(&ref, &got), "%s: hand-made tiling differs", what);
    CHECK(memcmp(&sum, &cref, sizeof sum) == 0, "%s: hand-made tiling counters differ", what);

    /* Reentrancy: four threads of ours, one renderer, disjoint bands. */
    frame_for(&fr, &got);
    for (i = 0; i < 4; i++) {
        jobs[i].r = r;
        jobs[i].cam = cam;
        jobs[i].fr = &fr;
        jobs[i].y0 = H * (uint32_t)i / 4;
        jobs[i].y1 = H * (uint32_t)(i + 1) / 4;
        jobs[i].st = -1;
        CHECK(pthread_create(&th[i], NULL, tile_thread, &jobs[i]) == 0, "pthread_create");
    }
    wcast_counters_init(&sum);
    for (i = 0; i < 4; i++) {
        pthread_join(th[i], NULL);
        CHECK(jobs[i].st == WCAST_OK, "%s: concurrent tile %d failed", what, i);
        counters_sum(&sum, &jobs[i].c);
    }
    CHECK(same(&ref, &got), "%s: concurrent tiles differ", what);
    CHECK(memcmp(&sum, &cref, sizeof sum) == 0, "%s: concurrent tile counters differ", what);

    /* Whole images at once on one renderer: one call has the renderer's
     * threads, the others start their own; then the kept threads again,
     * fewer than before. */
    {
        static buffers bufs[3];
        wcast_frame frs[3];
        render_job ij[3];
        for (i = 0; i < 3; i++) {
            ij[i].r = r;
            ij[i].cam = cam;
            frame_for(&frs[i], &bufs[i]);
            ij[i].fr = &frs[i];
            ij[i].threads = (uint32_t)(2 + i);
            ij[i].tile_size = 8;
            ij[i].st = -1;
            CHECK(pthread_create(&th[i], NULL, image_thread, &ij[i]) == 0, "pthread_create");
        }
        for (i = 0; i < 3; i++) {
            pthread_join(th[i], NULL);
            CHECK(ij[i].st == WCAST_OK, "%s: concurrent image %d failed", what, i);
            CHECK(same(&ref, &bufs[i]), "%s: concurrent image %d differs", what, i);
            CHECK(memcmp(&ij[i].c, &cref, sizeof cref) == 0,
                  "%s: concurrent image %d counters differ", what, i);
        }
        for (i = 0; i < 2; i++) {
            ij[0].threads = (uint32_t)(2 + i);
            ij[0].tile_size = i ? 0 : 64; /* (0: automatic) */
            frame_for(&frs[0], &bufs[0]);
            image_thread(&ij[0]);
            CHECK(ij[0].st == WCAST_OK && same(&ref, &bufs[0]) &&
                      memcmp(&ij[0].c, &cref, sizeof cref) == 0,
                  "%s: image on %u kept threads differs", what, (unsigned)ij[0].threads);
        }
    }
}

static void test_progress_and_cancel(const wcast_renderer *r, const wcast_camera *cam)
{
    static buffers ref, got, untouched;
    wcast_frame fr;
    wcast_image_options io;
    wcast_counters c, c_before;
    wcast_error err;
    progress_log log;
    wcast_status st;
    size_t i, written = 0, wrong = 0;

    wcast_error_init(&err);
    frame_for(&fr, &ref);
    wcast_image_options_init(&io);
    io.threads = 3;
    io.tile_size = 8;
    memset(&log, 0, sizeof log);
    log.caller = pthread_self();
    io.progress = on_progress;
    io.progress_user = &log;
    CHECK(wcast_render_image(r, cam, &fr, &io, &c, &err) == WCAST_OK, "progress render");
    CHECK(log.calls >= 2 && log.last == 1.0f && log.decreasing == 0 && log.wrong_thread == 0,
          "progress: %d calls, last %g, %d decreasing, %d off-thread", log.calls,
          (double)log.last, log.decreasing, log.wrong_thread);

    /* Cancel at the first call: nothing rendered, nothing written. */
    frame_for(&fr, &got);
    frame_for(&fr, &untouched);
    fr.rgba = got.rgba;
    fr.samples = got.samples;
    fr.mean_level = got.mean_level;
    memset(&log, 0, sizeof log);
    log.caller = pthread_self();
    log.cancel_at = 1;
    memset(&c_before, 0x33, sizeof c_before);
    c = c_before;
    st = wcast_render_image(r, cam, &fr, &io, &c, &err);
    CHECK(st == WCAST_ERR_CANCELLED && err.status == WCAST_ERR_CANCELLED && err.message[0],
          "cancel at first call: status %d", (int)st);
    CHECK(log.calls == 1, "cancel at first call: %d calls", log.calls);
    CHECK(same(&got, &untouched), "cancel at first call wrote pixels");
    CHECK(memcmp(&c, &c_before, sizeof c) == 0, "cancel wrote counters");

    /* Cancel at the third call: what was written is right, the rest untouched. */
    frame_for(&fr, &got);
    memset(&log, 0, sizeof log);
    log.caller = pthread_self();
    log.cancel_at = 3;
    io.threads = 1;
    st = wcast_render_image(r, cam, &fr, &io, &c, &err);
    CHECK(st == WCAST_ERR_CANCELLED, "cancel at third call: status %d", (int)st);
    for (i = 0; i < W * H; i++) {
        if (got.samples[i] == 0xffffffffu) {
            if (memcmp(got.rgba + 4 * i, untouched.rgba + 4 * i, 4) != 0) wrong++;
        } else {
            written++;
            if (memcmp(got.rgba + 4 * i, ref.rgba + 4 * i, 4) != 0 ||
                got.samples[i] != ref.samples[i])
                wrong++;
        }
    }
    /* One thread, 8x8 tiles: call 1 is the start, call 2 follows tile 1,
     * call 3 follows tile 2 and stops: two full tiles. */
    CHECK(written == 2 * 64 && wrong == 0, "cancel at third call: %zu written, %zu wrong",
          written, wrong);
}

/* A W x H tile (wider than a stack chunk of bounds) takes its bounds
 * buffer from the renderer's allocator; when that fails it bounds in
 * stack chunks instead: the same image and counters, and no error. */
static void test_wide_bounds_fallback(const wcast_volume *vol, const wcast_camera *cam)
{
    static buffers a, b;
    struct check_counting cc = {0, 0, 0};
    wcast_allocator al = {check_count_alloc, check_count_free, NULL};
    wcast_render_options ro;
    wcast_renderer *r = NULL;
    wcast_frame fr;
    wcast_counters ca, cb;
    wcast_error err;
    long before;
    al.user = &cc;
    wcast_error_init(&err);
    wcast_render_options_init(&ro);
    ro.tf_points = tf;
    ro.tf_point_count = 5;
    ro.skip_empty = 1;
    ro.allocator = &al;
    CHECK(wcast_renderer_create(vol, NULL, &ro, &r, &err) == WCAST_OK, "fallback renderer: %s",
          err.message);
    if (!r) return;
    frame_for(&fr, &a);
    before = cc.total;
    CHECK(wcast_render_tile(r, cam, &fr, 0, 0, W, H, &ca, &err) == WCAST_OK, "wide tile: %s",
          err.message);
    CHECK(cc.total == before + 1, "a %ux%u tile asked the allocator %ld times, not once", W, H,
          cc.total - before);
    /* the tile's one allocation fails */
    cc.fail_at = cc.total + 1;
    frame_for(&fr, &b);
    CHECK(wcast_render_tile(r, cam, &fr, 0, 0, W, H, &cb, &err) == WCAST_OK,
          "wide tile, allocator failing: %s", err.message);
    CHECK(cc.total == cc.fail_at, "the failing tile asked the allocator %ld times, not once",
          cc.total - cc.fail_at + 1);
    CHECK(same(&a, &b) && memcmp(&ca, &cb, sizeof ca) == 0 && ca.samples > 1000,
          "wide tile: the stack chunks give another image or counters");
    wcast_renderer_destroy(r);
    CHECK(cc.live == 0, "wide tiles leave %ld blocks", cc.live);
}

static void test_bad_options(const wcast_renderer *r, const wcast_camera *cam)
{
    static buffers b;
    wcast_frame fr;
    wcast_image_options io;
    wcast_error err;
    wcast_counters c;
    wcast_error_init(&err);
    frame_for(&fr, &b);
    CHECK(wcast_render_image(r, cam, &fr, NULL, &c, &err) == WCAST_OK, "NULL opts: %s",
          err.message);
    CHECK(wcast_render_image(r, cam, &fr, NULL, NULL, &err) == WCAST_OK, "NULL counters");
    wcast_image_options_init(&io);
    CHECK(io.threads == 0 && io.tile_size == 0, "image option defaults");
    io.threads = 257;
    CHECK(wcast_render_image(r, cam, &fr, &io, &c, &err) == WCAST_ERR_INVALID && err.message[0],
          "257 threads");
    io.threads = 256;
    CHECK(wcast_render_image(r, cam, &fr, &io, &c, &err) == WCAST_OK, "256 threads: %s",
          err.message);
    io.threads = 2;
    io.tile_size = 0;
    CHECK(wcast_render_image(r, cam, &fr, &io, &c, &err) == WCAST_OK, "tile 0 (automatic)");
    io.tile_size = 1025;
    CHECK(wcast_render_image(r, cam, &fr, &io, &c, &err) == WCAST_ERR_INVALID, "tile 1025");
    io.tile_size = 1024;
    CHECK(wcast_render_image(r, cam, &fr, &io, &c, &err) == WCAST_OK, "tile 1024");
    io.struct_size = 3;
    CHECK(wcast_render_image(r, cam, &fr, &io, &c, &err) == WCAST_ERR_STRUCT_SIZE,
          "image options struct_size");
    CHECK(wcast_render_image(NULL, cam, &fr, NULL, &c, &err) == WCAST_ERR_NULL, "NULL renderer");
    CHECK(wcast_render_image(r, NULL, &fr, NULL, &c, &err) == WCAST_ERR_NULL, "NULL camera");
    CHECK(wcast_render_image(r, cam, NULL, NULL, &c, &err) == WCAST_ERR_NULL, "NULL frame");
    fr.width = WCAST_MAX_IMAGE_DIM + 1;
    CHECK(wcast_render_image(r, cam, &fr, NULL, &c, &err) == WCAST_ERR_TOO_LARGE,
          "frame too large");
    CHECK(wcast_render_image(r, cam, &fr, NULL, &c, NULL) == WCAST_ERR_TOO_LARGE,
          "NULL err is fine");
}

int main(void)
{
    static uint8_t voxels[N * N * N], levels[N * N * N];
    wcast_volume_desc vd;
    wcast_volume *vol = NULL;
    wcast_render_options ro;
    wcast_renderer *uniform = NULL, *adaptive = NULL;
    wcast_index *ix = NULL;
    wcast__alloc alloc;
    wcast_camera ortho, persp;
    wcast_error err;
    size_t i;
    uint32_t n;

    wcast_error_init(&err);
    quick = getenv("WCAST_TEST_QUICK") && atoi(getenv("WCAST_TEST_QUICK")) == 1;
    /* Quick runs use the 32^3 version: an eighth of the voxels to generate. */
    n = quick ? N / 2 : N;
    CHECK(wcast_builtin_protein(n, voxels), "built-in volume");
    wcast_volume_desc_init(&vd);
    vd.dims[0] = vd.dims[1] = vd.dims[2] = n;
    vd.samples = voxels;
    CHECK(wcast_volume_create(&vd, &vol, &err) == WCAST_OK, "volume: %s", err.message);
    if (!vol) return check_summary("test_render_threads");
    /* A varied hand-made index, levels 0..3. */
    for (i = 0; i < (size_t)n * n * n; i++) levels[i] = (uint8_t)((i / 5 + i / (n * 3)) % 4);
    wcast__alloc_from(&alloc, NULL, NULL);
    CHECK(wcast__index_from_levels(levels, vol->dims, &alloc, &ix, &err) == WCAST_OK, "index");
    ix->volume_fingerprint = vol->fingerprint;

    wcast_render_options_init(&ro);
    ro.tf_points = tf;
    ro.tf_point_count = 5;
    ro.skip_empty = 1;
    ro.shading = 1;
    CHECK(wcast_renderer_create(vol, NULL, &ro, &uniform, &err) == WCAST_OK, "uniform: %s",
          err.message);
    ro.mode = WCAST_MODE_ADAPTIVE;
    ro.shading = 0;
    CHECK(wcast_renderer_create(vol, ix, &ro, &adaptive, &err) == WCAST_OK, "adaptive: %s",
          err.message);
    wcast_camera_orbit(vol, 30.0f, 20.0f, 1.4f, 0.0f, &ortho, NULL);
    wcast_camera_orbit(vol, -60.0f, 40.0f, 1.2f, 45.0f, &persp, NULL);
    if (uniform && adaptive) {
        if (!quick) run_scene("uniform shaded skip, ortho", uniform, &ortho);
        run_scene("adaptive skip, perspective", adaptive, &persp);
        test_progress_and_cancel(uniform, &persp);
        test_wide_bounds_fallback(vol, &ortho);
        test_bad_options(uniform, &ortho);
    }
    wcast_renderer_destroy(uniform);
    wcast_renderer_destroy(adaptive);
    wcast_index_destroy(ix);
    wcast_volume_destroy(vol);
    return check_summary("test_render_threads");
}

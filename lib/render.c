#define _POSIX_C_SOURCE 200809L
/*
 * render.c -- whole images: POSIX threads take square tiles from a shared,
 * mutex-protected counter and call wcast_render_tile; the caller's thread
 * works too and reports progress. Every pixel depends only on its own ray,
 * so the image and the (integer) counters do not depend on the threading.
 */
#include "internal.h"

#include <pthread.h>
#include <string.h>

#define MAX_THREADS 256u
#define MAX_TILE_SIZE 1024u

void wcast_image_options_init(wcast_image_options *opts)
{
    if (!opts) return;
    memset(opts, 0, sizeof *opts);
    opts->struct_size = (uint32_t)sizeof *opts;
    opts->threads = 0;
    /* 32: the per-tile set-up (view, clipping of each row) stays small, and
     * a 512x512 frame still has 256 tiles to share between threads */
    opts->tile_size = 32;
}

void wcast_frame_init(wcast_frame *frame, uint32_t width, uint32_t height, uint8_t *rgba)
{
    if (!frame) return;
    memset(frame, 0, sizeof *frame);
    frame->struct_size = (uint32_t)sizeof *frame;
    frame->width = width;
    frame->height = height;
    frame->rgba = rgba;
    frame->rgba_stride = 4u * (size_t)width;
}

void wcast_counters_init(wcast_counters *counters)
{
    if (!counters) return;
    memset(counters, 0, sizeof *counters);
    counters->struct_size = (uint32_t)sizeof *counters;
}

static void counters_add(wcast_counters *sum, const wcast_counters *c)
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

/* What the threads share. Everything below `lock` is guarded by it. */
typedef struct tile_queue {
    const wcast_renderer *renderer;
    const wcast_camera *camera;
    const wcast_frame *frame;
    uint32_t tile_size, tiles_x, tile_count;
    pthread_mutex_t lock;
    uint32_t next_tile, done_tiles;
    int stop;                  /* cancelled or failed: take no more tiles */
    wcast_status status;       /* the first failure */
    wcast_error error;
} tile_queue;

typedef struct worker {
    tile_queue *queue;
    wcast_counters sum;
    pthread_t thread;
} worker;

/* The next tile number, or -1 when there is none or the work stopped. */
static int64_t take_tile(tile_queue *q)
{
    int64_t t = -1;
    pthread_mutex_lock(&q->lock);
    if (!q->stop && q->next_tile < q->tile_count) t = (int64_t)q->next_tile++;
    pthread_mutex_unlock(&q->lock);
    return t;
}

/* Renders tile t; returns the number of tiles done so far. */
static uint32_t run_tile(tile_queue *q, uint32_t t, wcast_counters *sum)
{
    const wcast_frame *f = q->frame;
    uint32_t x = (t % q->tiles_x) * q->tile_size, y = (t / q->tiles_x) * q->tile_size;
    uint32_t w = f->width - x < q->tile_size ? f->width - x : q->tile_size;
    uint32_t h = f->height - y < q->tile_size ? f->height - y : q->tile_size;
    wcast_counters c;
    wcast_error e;
    wcast_status st;
    uint32_t done;
    wcast_error_init(&e);
    st = wcast_render_tile(q->renderer, q->camera, f, x, y, w, h, &c, &e);
    if (st == WCAST_OK) counters_add(sum, &c);
    pthread_mutex_lock(&q->lock);
    if (st != WCAST_OK && q->status == WCAST_OK) {
        q->status = st;
        q->error = e;
        q->stop = 1;
    }
    done = ++q->done_tiles;
    pthread_mutex_unlock(&q->lock);
    return done;
}

static void *worker_main(void *arg)
{
    worker *w = (worker *)arg;
    int64_t t;
    while ((t = take_tile(w->queue)) >= 0) run_tile(w->queue, (uint32_t)t, &w->sum);
    return NULL;
}

wcast_status wcast_render_image(const wcast_renderer *renderer, const wcast_camera *camera,
                                const wcast_frame *frame, const wcast_image_options *opts,
                                wcast_counters *counters, wcast_error *err)
{
    wcast_image_options defaults;
    worker *workers;
    tile_queue q;
    wcast_status st;
    uint32_t threads, started, i, tiles_y;
    int64_t t;
    int cancelled = 0;

    if ((st = wcast__render_check(renderer, camera, frame, err)) != WCAST_OK) return st;
    if (!opts) {
        wcast_image_options_init(&defaults);
        opts = &defaults;
    }
    if (!wcast__struct_size_ok(opts->struct_size, (uint32_t)sizeof *opts))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_image_options.struct_size is %u, expected %u"
                           " (call wcast_image_options_init)",
                           (unsigned)opts->struct_size, (unsigned)sizeof *opts);
    if (opts->threads > MAX_THREADS)
        return wcast__fail(err, WCAST_ERR_INVALID, "threads %u exceeds the limit %u",
                           (unsigned)opts->threads, MAX_THREADS);
    if (opts->tile_size < 1 || opts->tile_size > MAX_TILE_SIZE)
        return wcast__fail(err, WCAST_ERR_INVALID, "tile_size %u is outside 1..%u",
                           (unsigned)opts->tile_size, MAX_TILE_SIZE);

    memset(&q, 0, sizeof q);
    q.renderer = renderer;
    q.camera = camera;
    q.frame = frame;
    q.tile_size = opts->tile_size;
    q.tiles_x = (frame->width + opts->tile_size - 1) / opts->tile_size;
    tiles_y = (frame->height + opts->tile_size - 1) / opts->tile_size;
    q.tile_count = q.tiles_x * tiles_y; /* <= 16384^2: fits */
    q.status = WCAST_OK;
    threads = opts->threads ? opts->threads : wcast__cpu_count();
    if (threads > q.tile_count) threads = q.tile_count;

    if (wcast__progress(opts->progress, opts->progress_user, 0.0f))
        return wcast__fail(err, WCAST_ERR_CANCELLED, "render cancelled before it started");
    workers = (worker *)wcast__calloc(&renderer->alloc, threads, sizeof *workers);
    if (!workers)
        return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for %u render threads",
                           (unsigned)threads);
    if (pthread_mutex_init(&q.lock, NULL) != 0) {
        wcast__free(&renderer->alloc, workers);
        return wcast__fail(err, WCAST_ERR_THREAD, "could not create the tile-queue mutex");
    }

    /* Worker 0 is this thread. If a thread cannot start, the others (and
     * this one) take its tiles: the image is the same. */
    for (i = 0; i < threads; i++) {
        workers[i].queue = &q;
        wcast_counters_init(&workers[i].sum);
    }
    started = 1;
    for (i = 1; i < threads; i++) {
        if (pthread_create(&workers[started].thread, NULL, worker_main, &workers[started]) != 0)
            break;
        started++;
    }

    while ((t = take_tile(&q)) >= 0) {
        uint32_t done = run_tile(&q, (uint32_t)t, &workers[0].sum);
        if (wcast__progress(opts->progress, opts->progress_user,
                            (float)done / (float)q.tile_count)) {
            pthread_mutex_lock(&q.lock);
            q.stop = 1;
            pthread_mutex_unlock(&q.lock);
            cancelled = 1;
            break;
        }
    }
    for (i = 1; i < started; i++) pthread_join(workers[i].thread, NULL);
    pthread_mutex_destroy(&q.lock);

    if (q.status != WCAST_OK || cancelled) {
        wcast__free(&renderer->alloc, workers);
        if (q.status != WCAST_OK) return wcast__fail(err, q.status, "%s", q.error.message);
        return wcast__fail(err, WCAST_ERR_CANCELLED, "render cancelled after %u of %u tiles",
                           (unsigned)q.done_tiles, (unsigned)q.tile_count);
    }
    /* All tiles are done; a stop request now has nothing left to stop. */
    (void)wcast__progress(opts->progress, opts->progress_user, 1.0f);
    if (counters) {
        wcast_counters_init(counters);
        for (i = 0; i < started; i++) counters_add(counters, &workers[i].sum);
    }
    wcast__free(&renderer->alloc, workers);
    return wcast__ok(err);
}

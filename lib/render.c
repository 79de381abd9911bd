#define _POSIX_C_SOURCE 200809L
/*
 * render.c -- whole images: POSIX threads take square tiles from a shared,
 * mutex-protected counter and call wcast_render_tile; the caller's thread
 * works too and reports progress. Every pixel depends only on its own ray,
 * so the image and the (integer) counters do not depend on the threading.
 *
 * The threads are the renderer's: started by the first image that needs
 * them and kept for the next ones (wcast__pool below), because starting a
 * thread and waiting for its end cost more than the whole frame of a
 * small image is worth: on the project's 2-core VM the second thread of a
 * neghip 150x150 frame began 0.19 ms after the frame did and the join took
 * another 0.07 ms, of a 1.57 ms frame.
 */
#include "internal.h"

#include <pthread.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define MAX_THREADS 256u
#define MAX_TILE_SIZE 1024u

void wcast_image_options_init(wcast_image_options *opts)
{
    if (!opts) return;
    memset(opts, 0, sizeof *opts);
    opts->struct_size = (uint32_t)sizeof *opts;
    opts->threads = 0;
    opts->tile_size = 0; /* automatic: see auto_tile_size */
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
    int counting;              /* the caller wants counters (else tiles skip counting work) */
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

/* The tile edge for tile_size 0: the whole frame for one thread and at
 * most WCAST__BOUNDS_WIDE pixels per side; else 64 when the frame has at
 * least six such tiles per thread, else 32. Each tile walks the occupancy
 * pyramid once (occupancy.c), so larger tiles cost less per pixel (neghip
 * 150x150, 1 thread: 2.66 -> 2.51 ms), but the threads then wait longer
 * for the last tile of a frame (150x150 on 2 threads: 9 tiles of 64,
 * 1.35 -> 1.49 ms). */
static uint32_t auto_tile_size(uint32_t width, uint32_t height, uint32_t threads)
{
    uint64_t tiles64 = (uint64_t)((width + 63) / 64) * ((height + 63) / 64);
    /* One thread, a small frame: one tile, bounded in one walk (caster.c). */
    if (threads == 1 && width <= WCAST__BOUNDS_WIDE && height <= WCAST__BOUNDS_WIDE)
        return WCAST__BOUNDS_WIDE;
    return tiles64 >= 6u * (uint64_t)threads ? 64u : 32u;
}

/* ---- the renderer's threads ------------------------------------------------ */

/* Idle workers and a caller waiting for them first spin this long (when
 * no more threads than processors work), then sleep on a condition
 * variable: a frame that follows within it starts at once, where waking
 * a sleeping thread took about as long as starting one. */
#define SPIN_NS 1000000L

typedef struct pool_slot {
    struct wcast__pool *pool;
    uint32_t index;            /* worker `index` renders as the call's worker index + 1 */
    unsigned seen;             /* the last job generation it saw */
} pool_slot;

/* One image at a time: a second concurrent call starts its own threads. */
struct wcast__pool {
    pthread_mutex_t lock;
    pthread_cond_t work_cv, done_cv;
    uint32_t count;            /* threads started */
    pthread_t threads[MAX_THREADS - 1];
    pool_slot slots[MAX_THREADS - 1];
    /* the job, set under the lock; generation and finished are also read
     * without it (atomically) while spinning */
    unsigned generation;
    unsigned finished;         /* workers of this job that are done with it */
    uint32_t wanted;           /* workers 0 .. wanted - 1 take part */
    tile_queue *queue;
    worker *workers;
    int in_use, shutdown, spin;
    uint32_t cpus;             /* online processors when the pool was made */
    pid_t pid;                 /* after fork() the threads are gone: not used then */
};

#if defined(__GNUC__)
#define POOL_LOAD(p) __atomic_load_n((p), __ATOMIC_ACQUIRE)
#define POOL_STORE(p, v) __atomic_store_n((p), (v), __ATOMIC_RELEASE)
#define POOL_CAN_SPIN 1
#else
#define POOL_LOAD(p) (*(p))
#define POOL_STORE(p, v) (*(p) = (v))
#define POOL_CAN_SPIN 0
#endif

static long elapsed_ns(const struct timespec *t0)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (long)(t.tv_sec - t0->tv_sec) * 1000000000L + (t.tv_nsec - t0->tv_nsec);
}

/* Spins until *word != value (1) or SPIN_NS pass (0). */
static int spin_until_changed(const unsigned *word, unsigned value)
{
    struct timespec t0;
    unsigned k = 0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        if (POOL_LOAD(word) != value) return 1;
        if (++k % 64 == 0 && elapsed_ns(&t0) > SPIN_NS) return 0;
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
        __builtin_ia32_pause();
#endif
    }
}

static int64_t take_tile(tile_queue *q);
static uint32_t run_tile(tile_queue *q, uint32_t t, wcast_counters *sum);

static void *pool_main(void *arg)
{
    pool_slot *slot = (pool_slot *)arg;
    struct wcast__pool *p = slot->pool;
    int spin = 0; /* the last job's p->spin */
    for (;;) {
        tile_queue *q;
        worker *w = NULL;
        int64_t t;
        if (POOL_CAN_SPIN && spin) (void)spin_until_changed(&p->generation, slot->seen);
        pthread_mutex_lock(&p->lock);
        while (p->generation == slot->seen && !p->shutdown) pthread_cond_wait(&p->work_cv, &p->lock);
        if (p->shutdown) {
            pthread_mutex_unlock(&p->lock);
            return NULL;
        }
        slot->seen = p->generation;
        spin = p->spin;
        q = p->queue;
        if (slot->index < p->wanted) w = &p->workers[slot->index + 1];
        pthread_mutex_unlock(&p->lock);
        /* (a job cannot end before its wanted workers are done, so none of
         * them misses one; the others may skip generations) */
        if (!w) continue;
        while ((t = take_tile(q)) >= 0) run_tile(q, (uint32_t)t, &w->sum);
        pthread_mutex_lock(&p->lock);
        POOL_STORE(&p->finished, p->finished + 1);
        if (p->finished == p->wanted) pthread_cond_signal(&p->done_cv);
        pthread_mutex_unlock(&p->lock);
    }
}

wcast__pool *wcast__pool_create(const wcast__alloc *alloc)
{
    wcast__pool *p = (wcast__pool *)wcast__calloc(alloc, 1, sizeof *p);
    if (!p) return NULL;
    if (pthread_mutex_init(&p->lock, NULL) != 0) {
        wcast__free(alloc, p);
        return NULL;
    }
    if (pthread_cond_init(&p->work_cv, NULL) != 0) {
        pthread_mutex_destroy(&p->lock);
        wcast__free(alloc, p);
        return NULL;
    }
    if (pthread_cond_init(&p->done_cv, NULL) != 0) {
        pthread_cond_destroy(&p->work_cv);
        pthread_mutex_destroy(&p->lock);
        wcast__free(alloc, p);
        return NULL;
    }
    p->cpus = wcast__cpu_count(); /* (a file read: not every frame) */
    p->pid = getpid();
    return p;
}

void wcast__pool_destroy(const wcast__alloc *alloc, wcast__pool *p)
{
    uint32_t i;
    if (!p) return;
    pthread_mutex_lock(&p->lock);
    p->shutdown = 1;
    POOL_STORE(&p->generation, p->generation + 1); /* (ends the spinning too) */
    pthread_cond_broadcast(&p->work_cv);
    pthread_mutex_unlock(&p->lock);
    if (getpid() == p->pid)
        for (i = 0; i < p->count; i++) pthread_join(p->threads[i], NULL);
    pthread_cond_destroy(&p->done_cv);
    pthread_cond_destroy(&p->work_cv);
    pthread_mutex_destroy(&p->lock);
    wcast__free(alloc, p);
}

/* Hands the queue to up to `helpers` pool threads (starting those still
 * missing); returns how many take part, or -1 if the pool is busy with
 * another call (or unusable: then the caller starts its own threads). */
static int64_t pool_start(wcast__pool *p, tile_queue *q, worker *workers, uint32_t helpers)
{
    if (!p || getpid() != p->pid) return -1;
    pthread_mutex_lock(&p->lock);
    if (p->in_use) {
        pthread_mutex_unlock(&p->lock);
        return -1;
    }
    p->in_use = 1;
    while (p->count < helpers) {
        pool_slot *slot = &p->slots[p->count];
        slot->pool = p;
        slot->index = p->count;
        slot->seen = p->generation;
        if (pthread_create(&p->threads[p->count], NULL, pool_main, slot) != 0) break;
        p->count++;
    }
    p->spin = POOL_CAN_SPIN && p->count + 1 <= p->cpus;
    p->wanted = helpers < p->count ? helpers : p->count;
    p->queue = q;
    p->workers = workers;
    POOL_STORE(&p->finished, 0u);
    POOL_STORE(&p->generation, p->generation + 1);
    pthread_cond_broadcast(&p->work_cv);
    pthread_mutex_unlock(&p->lock);
    return p->wanted;
}

/* Waits until the job's workers are done with it, then releases the pool
 * for the next call. */
static void pool_finish(wcast__pool *p)
{
    unsigned wanted;
    int spin;
    pthread_mutex_lock(&p->lock);
    wanted = p->wanted;
    spin = p->spin;
    pthread_mutex_unlock(&p->lock);
    if (POOL_CAN_SPIN && spin) {
        /* (up to SPIN_NS for each worker that finishes) */
        unsigned seen = POOL_LOAD(&p->finished);
        while (seen < wanted && spin_until_changed(&p->finished, seen))
            seen = POOL_LOAD(&p->finished);
    }
    pthread_mutex_lock(&p->lock);
    while (p->finished < p->wanted) pthread_cond_wait(&p->done_cv, &p->lock);
    p->queue = NULL;
    p->workers = NULL;
    p->in_use = 0;
    pthread_mutex_unlock(&p->lock);
}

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
    st = wcast_render_tile(q->renderer, q->camera, f, x, y, w, h, q->counting ? &c : NULL, &e);
    if (st == WCAST_OK && q->counting) counters_add(sum, &c);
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
    int64_t t, pooled;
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
    if (opts->tile_size > MAX_TILE_SIZE)
        return wcast__fail(err, WCAST_ERR_INVALID, "tile_size %u is outside 0..%u",
                           (unsigned)opts->tile_size, MAX_TILE_SIZE);

    memset(&q, 0, sizeof q);
    q.renderer = renderer;
    q.camera = camera;
    q.frame = frame;
    q.counting = counters != NULL;
    threads = opts->threads ? opts->threads
                            : renderer->pool ? renderer->pool->cpus : wcast__cpu_count();
    q.tile_size = opts->tile_size ? opts->tile_size
                                  : auto_tile_size(frame->width, frame->height, threads);
    q.tiles_x = (frame->width + q.tile_size - 1) / q.tile_size;
    tiles_y = (frame->height + q.tile_size - 1) / q.tile_size;
    q.tile_count = q.tiles_x * tiles_y; /* <= 16384^2: fits */
    q.status = WCAST_OK;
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
    pooled = threads > 1 ? pool_start(renderer->pool, &q, workers, threads - 1) : -1;
    if (pooled >= 0) {
        started += (uint32_t)pooled;
    } else {
        for (i = 1; i < threads; i++) {
            if (pthread_create(&workers[started].thread, NULL, worker_main, &workers[started]) != 0)
                break;
            started++;
        }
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
    if (pooled >= 0)
        pool_finish(renderer->pool);
    else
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

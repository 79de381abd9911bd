/*
 * internal.h -- what the files of lib/ share and the public header hides.
 *
 * Not installed. Tests may include it to reach internal functions (all
 * prefixed wcast__ and hidden from the shared library's symbol table).
 */
#ifndef WAVECAST_INTERNAL_H
#define WAVECAST_INTERNAL_H

#include "wavecast.h"

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__)
#define WCAST_HIDDEN __attribute__((visibility("hidden")))
#define WCAST_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define WCAST_HIDDEN
#define WCAST_PRINTF(f, a)
#endif

/* ---- common.c: errors, allocation, checked arithmetic ------------------ */

/* Records status and a printf-style message in err (if non-NULL and of a
 * known size) and returns status, so callers can `return wcast__fail(...)`. */
WCAST_HIDDEN wcast_status wcast__fail(wcast_error *err, wcast_status status,
                                      const char *fmt, ...) WCAST_PRINTF(3, 4);
/* Marks err as successful (status OK, empty message) and returns WCAST_OK. */
WCAST_HIDDEN wcast_status wcast__ok(wcast_error *err);

/* The allocator an object keeps: a copy of the caller's, or malloc/free. */
typedef struct wcast__alloc {
    void *(*alloc)(void *user, size_t size);
    void (*free)(void *user, void *ptr);
    void *user;
} wcast__alloc;

/* Fills *a from the caller's allocator (NULL -> malloc/free). Returns
 * WCAST_ERR_INVALID if exactly one of alloc/free is NULL. */
WCAST_HIDDEN wcast_status wcast__alloc_from(wcast__alloc *a, const wcast_allocator *user,
                                            wcast_error *err);
/* size 0 allocates 1 byte; returns NULL on failure. */
WCAST_HIDDEN void *wcast__malloc(const wcast__alloc *a, size_t size);
WCAST_HIDDEN void *wcast__calloc(const wcast__alloc *a, size_t count, size_t size);
WCAST_HIDDEN void wcast__free(const wcast__alloc *a, void *ptr);

/* *out = a * b; returns 0 on overflow (and leaves *out unchanged). */
WCAST_HIDDEN int wcast__mul_size(size_t a, size_t b, size_t *out);
WCAST_HIDDEN int wcast__mul3_size(size_t a, size_t b, size_t c, size_t *out);

/* Option-struct size check: accepts exactly `current` (the only size in
 * 0.1) or any listed older size. */
WCAST_HIDDEN int wcast__struct_size_ok(uint32_t size, uint32_t current);

/* FNV-1a 64 over bytes, continuing from h (start with WCAST__FNV_OFFSET). */
#define WCAST__FNV_OFFSET 0xcbf29ce484222325ull
WCAST_HIDDEN uint64_t wcast__fnv1a(uint64_t h, const void *data, size_t size);

/* Progress helper: returns non-zero when the callback asks to stop. */
WCAST_HIDDEN int wcast__progress(wcast_progress_fn fn, void *user, float fraction);

/* Number of online processors (>= 1). */
WCAST_HIDDEN uint32_t wcast__cpu_count(void);

/* ---- volume.c ------------------------------------------------------------ */

struct wcast_volume {
    wcast__alloc alloc;
    uint32_t sample_type;      /* WCAST_SAMPLE_* */
    uint32_t dims[3];
    float spacing[3];
    size_t voxels;             /* dims[0]*dims[1]*dims[2] */
    size_t sample_bytes;       /* bytes per sample */
    const void *samples;       /* x fastest */
    void *owned;               /* samples' copy when WCAST_COPY, else NULL */
    double min_value, max_value;
    uint64_t fingerprint;
};

/* Sample at linear index i as double (no bounds check). */
WCAST_HIDDEN double wcast__volume_value(const wcast_volume *v, size_t i);
/* Lowers *mn and raises *mx to the range of the samples in the box of
 * voxels lo..hi (inclusive, lo <= hi, inside the volume; finite samples). */
WCAST_HIDDEN void wcast__volume_box_range(const wcast_volume *v, const uint32_t lo[3],
                                          const uint32_t hi[3], double *mn, double *mx);

/* Converts voxels [first, first+count) to float into out. */
WCAST_HIDDEN void wcast__volume_to_float(const wcast_volume *v, size_t first, size_t count,
                                         float *out);

/* ---- wavelet.c: filters --------------------------------------------------
 *
 * Analysis filters as correlations: for a signal x of length n (extended by
 * half-sample symmetric mirroring: x[-1] = x[0], x[n] = x[n-1]),
 *     approx[k] = sum_t low[t]  * x[2k + low_start  + t],  t = 0..low_length-1
 *     detail[k] = sum_t high[t] * x[2k + high_start + t],  t = 0..high_length-1
 * for k = 0..ceil(n/2)-1. */
#define WCAST__MAX_TAPS 33
typedef struct wcast__filter {
    uint32_t wavelet;
    int32_t low_start, high_start;
    uint32_t low_length, high_length;
    double low[WCAST__MAX_TAPS];
    double high[WCAST__MAX_TAPS];
} wcast__filter;

/* Fills *f for HAAR, D4 or BL33; returns 0 for an unknown wavelet. */
WCAST_HIDDEN int wcast__filter_get(uint32_t wavelet, wcast__filter *f);

/* Half-sample symmetric reflection of index i into [0, n). */
WCAST_HIDDEN int64_t wcast__mirror(int64_t i, int64_t n);

/* ---- dwt.c: the separable multilevel 3D DWT (see dwt.c for the layout) --- */

#define WCAST__BOUNDARY_SYMMETRIC 0u /* half-sample mirror: what the analysis uses */
#define WCAST__BOUNDARY_PERIODIC  1u /* wrap-around: tests only (orthogonal for even lengths) */

/* floor(log2(min dim)), at most WCAST_MAX_LEVEL (0 when a dim is 1). */
WCAST_HIDDEN uint32_t wcast__dwt_level_cap(const uint32_t dims[3]);

/* One 1D level in double: approx and detail get ceil(n/2) entries each. */
WCAST_HIDDEN void wcast__dwt1d(const wcast__filter *f, uint32_t boundary, const double *in,
                               size_t n, double *approx, double *detail);
/* Inverse of a periodic 1D level (n even; n/2 approx and n/2 detail). */
WCAST_HIDDEN void wcast__idwt1d_periodic(const wcast__filter *f, const double *approx,
                                         const double *detail, size_t n, double *out);

/* In-place 3D array extents for dims: each dim rounded up to even. */
WCAST_HIDDEN void wcast__dwt3d_extents(const uint32_t dims[3], size_t ext[3]);
/* Doubles of scratch the 3D functions below need for these extents. */
WCAST_HIDDEN size_t wcast__dwt3d_scratch_doubles(const size_t ext[3]);
/* One analysis level on the current approximation cur[3] at the origin of
 * data (extents ext): afterwards orientation (ox,oy,oz) is the block of
 * ceil(cur/2) at (ox ceil(cur0/2), oy ceil(cur1/2), oz ceil(cur2/2)). */
WCAST_HIDDEN void wcast__dwt3d_level(const wcast__filter *f, uint32_t boundary, float *data,
                                     const size_t ext[3], const uint32_t cur[3],
                                     double *scratch);
/* The same level one axis at a time (x = 0, then y = 1, then z = 2), so
 * long transforms can report progress between passes. */
WCAST_HIDDEN void wcast__dwt3d_pass(const wcast__filter *f, uint32_t boundary, float *data,
                                    const size_t ext[3], const uint32_t cur[3], int axis,
                                    double *scratch);
/* Inverse of a periodic level whose input cube was cur[3] (all even). */
WCAST_HIDDEN void wcast__idwt3d_level_periodic(const wcast__filter *f, float *data,
                                               const size_t ext[3], const uint32_t cur[3],
                                               double *scratch);
/* `levels` levels in a row (level j works on ceil(dims / 2^(j-1))), and the
 * periodic inverse of that. */
WCAST_HIDDEN void wcast__dwt3d(const wcast__filter *f, uint32_t boundary, float *data,
                               const size_t ext[3], const uint32_t dims[3], uint32_t levels,
                               double *scratch);
WCAST_HIDDEN void wcast__idwt3d_periodic(const wcast__filter *f, float *data,
                                         const size_t ext[3], const uint32_t dims[3],
                                         uint32_t levels, double *scratch);

/* Peaks max|phi_j| and max|psi_j| of the discrete level-j 1D scaling
 * function and wavelet (synthesis cascade on the infinite line), j =
 * 1..levels; [0] = 1. A 3D orientation's peak is the product over axes. */
WCAST_HIDDEN wcast_status wcast__basis_peaks(const wcast__filter *f, uint32_t levels,
                                             double peak_phi[WCAST_LEVEL_COUNT],
                                             double peak_psi[WCAST_LEVEL_COUNT],
                                             const wcast__alloc *alloc, wcast_error *err);

/* ---- analysis.c ------------------------------------------------------------ */

struct wcast_analysis {
    wcast__alloc alloc;
    uint32_t wavelet;
    uint32_t levels;           /* J: levels 1..J exist */
    uint32_t dims[3];
    float spacing[3];
    uint64_t volume_fingerprint;
    double zero_tolerance;
    /* Level j (1..J): cell_dims[j][a] = ceil(dims[a] / 2^j); cell_max[j] holds
     * cell_dims[j][0]*[1]*[2] floats, x fastest: the largest normalised detail
     * magnitude over the 7 orientations of cell k. [0] unused (NULL). */
    uint32_t cell_dims[WCAST_LEVEL_COUNT][3];
    float *cell_max[WCAST_LEVEL_COUNT];
    double max_detail[WCAST_LEVEL_COUNT];
    /* Full rule, per level j and axis a: cell k covers voxels
     * [cover_lo[j][a][k], cover_hi[j][a][k]] (inclusive, within [0, dims)),
     * the voxels its low- or high-pass level-j support depends on through
     * the mirrored cascade. Arrays of cell_dims[j][a] entries. */
    uint32_t *cover_lo[WCAST_LEVEL_COUNT][3];
    uint32_t *cover_hi[WCAST_LEVEL_COUNT][3];
    /* Level j: row_max[j][k1 + cell_dims[j][1] * k2] is the largest cell_max
     * of cell row (k1, k2) (NaN if the row has one), so the index passes
     * over smooth rows without reading them. May be NULL (then it reads). */
    float *row_max[WCAST_LEVEL_COUNT];
};

/* ---- index.c -------------------------------------------------------------- */

struct wcast_index {
    wcast__alloc alloc;
    uint32_t dims[3];
    size_t voxels;
    uint32_t wavelet, rule, guard;
    uint32_t max_level;        /* largest level present */
    float error_bound;
    float guard_step_voxels;
    uint64_t volume_fingerprint;
    uint8_t *packed;           /* ceil(voxels/2) bytes, low nibble = even voxel */
    size_t packed_bytes;
    uint64_t histogram[WCAST_LEVEL_COUNT];
};

/* Level of voxel at linear index i. */
static inline uint32_t wcast__index_level_at(const wcast_index *ix, size_t i)
{
    uint8_t b = ix->packed[i >> 1];
    return (i & 1) ? (uint32_t)(b >> 4) : (uint32_t)(b & 15u);
}

/* Builds an index from unpacked levels (one byte per voxel, each <= 15),
 * filling histogram and max_level. For tests and for the loader. */
WCAST_HIDDEN wcast_status wcast__index_from_levels(const uint8_t *levels, const uint32_t dims[3],
                                                   const wcast__alloc *alloc, wcast_index **out,
                                                   wcast_error *err);

/* ---- transfer.c: transfer-function tables (added by the ray caster) ----- */

/* Entries of each transfer-function table, spread evenly over the volume's
 * value range [min_value, max_value]. */
#define WCAST__TF_ENTRIES 4096u

/* Checks control points: count 1..WCAST_MAX_TF_POINTS, all finite, values
 * strictly increasing, colours and opacity in [0, 1]. */
WCAST_HIDDEN wcast_status wcast__tf_validate(const wcast_tf_point *points, uint32_t count,
                                             wcast_error *err);

/* The piecewise-linear function itself at `value` (clamped outside the
 * points), rgba[3] being the opacity per unit distance. The reference the
 * tables are sampled from. */
WCAST_HIDDEN void wcast__tf_eval(const wcast_tf_point *points, uint32_t count, double value,
                                 double rgba[4]);

typedef struct wcast__tf_tables {
    uint32_t entries;          /* WCAST__TF_ENTRIES */
    uint32_t levels;           /* tables exist for step levels 0..levels-1 */
    float value_min;           /* data value of entry 0 */
    float value_scale;         /* entries per data unit (0 for a constant volume) */
    float value_offset;        /* 0.5 - value_min * value_scale: entry = trunc(value *
                                  value_scale + value_offset), nearest entry, clamped */
    /* entries * levels * 4 floats: at (l * entries + e) * 4, for entry e
     * and level l, (r*alpha_l, g*alpha_l, b*alpha_l, alpha_l) with
     * alpha_l = 1 - (1 - opacity)^(2^l * step / unit_distance). One table
     * per level: most samples are at level 0 (always, where the data has
     * detail), and their table then stays as small as the uniform one. */
    float *rgba;
    /* entries + 1 counts: visible_prefix[k] = entries below k whose alpha
     * is > 0 at some level, so any entry range is tested in O(1). */
    uint32_t *visible_prefix;
    /* The first and last visible entry (entries and -1 when none): the
     * entries outside are 0 in every channel and level. */
    int32_t visible_first, visible_last;
} wcast__tf_tables;

/* Samples the function into tables (nothing allocated on failure). */
WCAST_HIDDEN wcast_status wcast__tf_tables_build(const wcast_tf_point *points, uint32_t count,
                                                 double value_min, double value_max,
                                                 double step_world, double unit_distance,
                                                 uint32_t levels, const wcast__alloc *alloc,
                                                 wcast__tf_tables *out, wcast_error *err);
WCAST_HIDDEN void wcast__tf_tables_free(const wcast__alloc *alloc, wcast__tf_tables *tables);

/* The entry a (trilinearly interpolated) value looks up: nearest entry,
 * clamped to the table. The ray caster inlines the same formula. */
static inline uint32_t wcast__tf_entry(const wcast__tf_tables *t, float value)
{
    float e = value * t->value_scale + t->value_offset;
    float top = (float)(t->entries - 1);
    e = e < 0.0f ? 0.0f : e > top ? top : e;
    return (uint32_t)e;
}

/* 1 if any entry in [first, last] (inclusive, clamped) is visible. */
WCAST_HIDDEN int wcast__tf_range_visible(const wcast__tf_tables *t, int64_t first, int64_t last);

/* ---- camera.c: camera validation and per-pixel rays --------------------- */

/* A camera resolved for one volume and image size. World coordinates. */
typedef struct wcast__view {
    uint32_t projection;
    uint32_t width, height;
    double forward[3], right[3], up[3]; /* orthonormal; up is the image's up */
    double eye[3];             /* perspective: the ray origin */
    double plane_centre[3];    /* orthographic: where the centre pixel's ray crosses
                                  the plane through the volume centre normal to forward */
    double half_width, half_height; /* orthographic: world half extents of the image;
                                       perspective: tangents of the half angles */
} wcast__view;

/* Checks struct_size, projection, finiteness, eye != target, up not parallel
 * to the view direction, fov in (0, 180) or ortho_height > 0. */
WCAST_HIDDEN wcast_status wcast__camera_validate(const wcast_camera *camera, wcast_error *err);
/* For a validated camera. */
WCAST_HIDDEN void wcast__view_setup(const wcast_camera *camera, const wcast_volume *volume,
                                    uint32_t width, uint32_t height, wcast__view *view);
/* The ray through the centre of pixel (x, y), row 0 at the top: origin and
 * unit direction in world space. Orthographic origins lie on the plane
 * through the volume centre, so t = 0 there and the sample grid is stable. */
WCAST_HIDDEN void wcast__view_ray(const wcast__view *view, uint32_t x, uint32_t y,
                                  double origin[3], double direction[3]);

/* ---- caster.c: the renderer ----------------------------------------------- */

/* Empty-space blocks: WCAST__BLOCK^3 trilinear cells (cell c reads voxels c
 * and c+1 per axis). */
#define WCAST__BLOCK_SHIFT 1u
#define WCAST__BLOCK (1u << WCAST__BLOCK_SHIFT)
/* Largest stored distance to an occupied block, in blocks; the bits of a
 * block byte that hold it; and, on occupied blocks of an ADAPTIVE renderer,
 * what the levels its points read are: all the same level L in 1..3 (L in
 * the LEVEL bits), or mixed or higher (the flag STEPS: read the index).
 * Neither: every level there is 0. */
#define WCAST__BLOCK_DIST_CAP 16u
#define WCAST__BLOCK_DIST_MASK 31u
#define WCAST__BLOCK_LEVEL_SHIFT 5u
#define WCAST__BLOCK_LEVEL_MASK (3u << WCAST__BLOCK_LEVEL_SHIFT)
#define WCAST__BLOCK_STEPS 128u
/* The most stepping blocks for which orthographic rays are routed between
 * the adaptive and the uniform loop (renderer.stepping_blocks). */
#define WCAST__ROUTE_BLOCKS 256u

/* ---- gradients.c: the shading's central differences, precomputed -------- */

/* For a uint8 volume: one word per voxel, the differences v[+1] - v[-1]
 * along x, y and z in 10-bit two's-complement fields at bits 0, 10 and 20,
 * for every voxel with a neighbour on each side (0 elsewhere). */
WCAST_HIDDEN wcast_status wcast__gradients_build(const wcast_volume *volume,
                                                 const wcast__alloc *alloc, uint32_t **out,
                                                 wcast_error *err);

/* ---- occupancy.c: per-pixel depth bounds of the occupied blocks --------- */

/* Pixels per side of the rectangles wcast_render_tile bounds at a time on
 * its stack; a tile of at most WCAST__BOUNDS_WIDE per side is bounded in
 * one walk instead, into a buffer from the renderer's allocator (the
 * stack chunks when that fails). */
#define WCAST__BOUNDS_TILE 64u
#define WCAST__BOUNDS_WIDE 160u
#define WCAST__OCCUPANCY_LEVELS 16u

/* A pyramid over the empty-space blocks: level 0 has one byte per leaf (a
 * block), 1 if the leaf is occupied and a face neighbour is not (a
 * "surface" leaf); each higher level halves the grid, and a node's byte
 * has bit x + 2y + 4z set for each child (2n + (x, y, z)) that is nonzero:
 * nonzero where the node holds a surface leaf. */
typedef struct wcast__occupancy {
    uint32_t levels;
    uint32_t small_node;        /* nodes narrower than this on screen (pixels, both
                                   ways) are bounded whole; tests set 0 */
    uint32_t dims[WCAST__OCCUPANCY_LEVELS][3];
    uint8_t *flags[WCAST__OCCUPANCY_LEVELS];
} wcast__occupancy;

/* From the renderer's block codes (caster.c: low bits 0 = occupied). */
WCAST_HIDDEN wcast_status wcast__occupancy_build(wcast__occupancy *o, const uint8_t *block_codes,
                                                 const uint32_t block_dims[3],
                                                 const wcast__alloc *alloc, wcast_error *err);
WCAST_HIDDEN void wcast__occupancy_free(const wcast__alloc *alloc, wcast__occupancy *o);
/* For the orthographic rays of pixels [x0, x0 + w) x [y0, y0 + h) (w, h at
 * most WCAST__BOUNDS_WIDE), row-major: the depths t (world units from the
 * image plane, as ray_setup's) between which every ray point in an occupied
 * block lies, widened by a margin; t_in = +inf, t_out = -inf if none.
 * isa 0: the baseline, 1: AVX2, 2: AVX-512 with 512-bit vectors (the same
 * bounds every way). */
WCAST_HIDDEN void wcast__occupancy_bounds(const wcast__occupancy *o, const wcast_volume *volume,
                                          const wcast__view *view, uint32_t isa, uint32_t x0,
                                          uint32_t y0, uint32_t w, uint32_t h, double *t_in,
                                          double *t_out);

/* Worker threads a renderer keeps for wcast_render_image (render.c). */
typedef struct wcast__pool wcast__pool;
/* NULL when out of memory (or a mutex or condition variable fails). */
WCAST_HIDDEN wcast__pool *wcast__pool_create(const wcast__alloc *alloc);
/* Ends the threads and frees the pool; NULL is a no-op. */
WCAST_HIDDEN void wcast__pool_destroy(const wcast__alloc *alloc, wcast__pool *pool);

struct wcast_renderer {
    wcast__alloc alloc;
    const wcast_volume *volume;
    const wcast_index *index;  /* ADAPTIVE only, else NULL */
    uint32_t mode, shading, skip_empty;
    uint32_t adaptive_loop;    /* 1: rays read the index; 0 for UNIFORM, and for ADAPTIVE with
                                  skipping when no occupied block can step (see caster.c) */
    uint32_t isa;              /* ray loops: 0 baseline, 1 AVX2 (x86, when the CPU has it),
                                  2 AVX2 with the packet loops built for AVX-512 registers;
                                  the same pixels every way (tests switch it) */
    uint32_t lane_loads;       /* AVX2 packets: 1 loads lane by lane where they would gather
                                  (CPUs whose gathers are slow); the same pixels */
    uint32_t max_level;        /* largest step level a ray may use */
    float step_voxels;
    double base_step;          /* d in world units: step_voxels * min(spacing) */
    float opacity_unit_distance;
    float early_termination;
    float background[4];
    uint32_t tf_point_count;
    wcast_tf_point *tf_points; /* a copy */
    wcast__tf_tables tf;
    uint8_t level_cap[WCAST_LEVEL_COUNT]; /* min(L, max_level), a table not a branch */
    float byte_value[256];     /* (float)b: uint8 samples by lookup, not conversion */
    /* skip_empty: blocks along each axis and one byte per block: 0 = the
     * transfer function may be visible over the block's value range, k > 0
     * = every block within chessboard distance k - 1 (k at most
     * WCAST__BLOCK_DIST_CAP) is transparent, so a ray may jump that box.
     * ADAPTIVE: occupied blocks whose points may read a level > 0 hold
     * that level (one level 1..3 everywhere there) or WCAST__BLOCK_STEPS
     * instead of 0; only the STEPS blocks need the index read. */
    uint32_t block_dims[3];
    uint8_t *block_empty;
    /* shading 2 on a uint8 volume: gradients.c's word per voxel, else NULL */
    uint32_t *gradients;
    /* skip_empty: the occupied blocks' surface pyramid; orthographic rays
     * start and end where it says (use_bounds: 0 turns that off, for tests
     * through wcast__renderer_use_bounds; the pixels and counters are the same) */
    wcast__occupancy occupancy;
    uint32_t use_bounds;
    /* skip_empty: 1 if rays cut to the bounds still jump the empty blocks
     * between (skip_empty 2, or enough of them lie there: caster.c,
     * jumps_pay); else those rays sample every point of their cut span. Rays
     * without bounds (perspective, use_bounds 0) always jump. */
    uint32_t jump_empty;
    /* skip_empty without an empty block (and no adaptive loop, which reads
     * levels from the map): frames render as without skipping (caster.c;
     * tests may clear it to run the skipping paths anyway) */
    uint32_t nothing_to_skip;
    /* adaptive_loop with skipping, when few occupied blocks may step (at
     * most WCAST__ROUTE_BLOCKS): their block coordinates (x, y, z), so that
     * orthographic rays whose pixel no such block's box covers on screen
     * can take the uniform loop (caster.c, route_rects); else NULL, 0 */
    uint32_t *stepping_blocks;
    uint32_t stepping_count;
    /* the threads wcast_render_image keeps between calls (render.c) */
    wcast__pool *pool;
};

/* Test hook: 0 makes the renderer march whole rays (as without the
 * occupancy bounds), 1 restores the default. */
WCAST_HIDDEN void wcast__renderer_use_bounds(wcast_renderer *renderer, uint32_t on);

/* The best ray-loop variant this CPU runs (renderer.isa): 0, 1 or 2. */
WCAST_HIDDEN uint32_t wcast__caster_best_isa(void);
/* Whether the AVX2 packets should load lane by lane (renderer.lane_loads). */
WCAST_HIDDEN uint32_t wcast__caster_lane_loads(void);

/* Test hook: sets up every orthographic ray of a width x height frame both
 * four at a time (the AVX2 set-up) and one by one (ray_setup), for every
 * start column, without bounds and cut by test bounds (then one by one
 * through ray_trim); returns how many of the *compared rays differ (hit,
 * empty or not, lead, trail, count, k0, base, step, last, light,
 * inv_step, jump_inv). *compared is 0 without AVX2. */
WCAST_HIDDEN uint64_t wcast__ray_setup4_mismatches(const wcast_renderer *renderer,
                                                   const wcast_camera *camera, uint32_t width,
                                                   uint32_t height, uint64_t *compared);

/* The checks wcast_render_tile makes of renderer, camera and frame (not the
 * tile rectangle), shared with wcast_render_image. */
WCAST_HIDDEN wcast_status wcast__render_check(const wcast_renderer *renderer,
                                              const wcast_camera *camera,
                                              const wcast_frame *frame, wcast_error *err);

#endif /* WAVECAST_INTERNAL_H */

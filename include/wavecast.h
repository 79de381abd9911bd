/*
 * wavecast.h -- wavelet-assisted volume ray casting, the public C API.
 *
 * wavecast renders a 3D scalar volume by ray casting on the CPU. Its
 * distinguishing feature is the method of T. He, "Wavelet-Assisted Volume
 * Ray Casting" (1998): a 3D discrete wavelet transform finds where the data
 * is locally smooth, an *index volume* stores one level L (0..15) per voxel,
 * and rays there step 2^L times the base step d instead of d. One number,
 * the error bound E, trades accuracy for speed: E = 0 reproduces the uniform
 * reference image, larger E takes fewer samples.
 *
 * The data flows one way, one object per box:
 *
 *     wcast_volume --> wcast_analysis --> wcast_index --> wcast_renderer --> RGBA8 pixels
 *     (samples)        (DWT, per          (4 bits per      (transfer fn,
 *                       wavelet, no E)     voxel, per E)    step, options)
 *
 * Usage sketch (error handling shortened):
 *
 *     wcast_error err; wcast_error_init(&err);
 *     wcast_volume_desc vd; wcast_volume_desc_init(&vd);
 *     vd.sample_type = WCAST_SAMPLE_UINT8;
 *     vd.dims[0] = 64; vd.dims[1] = 64; vd.dims[2] = 64;
 *     vd.samples = my_bytes; vd.ownership = WCAST_BORROW;
 *     wcast_volume *vol; wcast_volume_create(&vd, &vol, &err);
 *
 *     wcast_analysis_options ao; wcast_analysis_options_init(&ao);
 *     ao.wavelet = WCAST_WAVELET_D4;
 *     wcast_analysis *an; wcast_analysis_create(vol, &ao, &an, &err);
 *
 *     wcast_index_options io; wcast_index_options_init(&io);
 *     io.error_bound = 3.0f;              // data units: 0..255 for uint8
 *     wcast_index *idx; wcast_index_create(an, &io, &idx, &err);
 *
 *     wcast_render_options ro; wcast_render_options_init(&ro);
 *     ro.mode = WCAST_MODE_ADAPTIVE; ro.tf_points = pts; ro.tf_point_count = n;
 *     wcast_renderer *r; wcast_renderer_create(vol, idx, &ro, &r, &err);
 *
 *     wcast_camera cam; wcast_camera_orbit(vol, 30.0f, 20.0f, 1.0f, 0.0f, &cam);
 *     wcast_frame fr; wcast_frame_init(&fr, 512, 512, pixels);
 *     wcast_counters c; wcast_render_image(r, &cam, &fr, NULL, &c, &err);
 *
 *     wcast_renderer_destroy(r); wcast_index_destroy(idx);
 *     wcast_analysis_destroy(an); wcast_volume_destroy(vol);
 *
 * Conventions that hold for every function:
 *  - Every fallible call returns a wcast_status (WCAST_OK = 0 on success) and
 *    writes results through out-parameters. On failure nothing is written to
 *    *out (it is set to NULL for handles) and nothing is leaked.
 *  - The last parameter `err` may be NULL. When given (and initialised with
 *    wcast_error_init), it receives the status and a one-line message.
 *  - Option structs start with `struct_size`; always call the `_init`
 *    function first, then change fields. Accepted sizes are documented per
 *    struct; any other size gives WCAST_ERR_STRUCT_SIZE.
 *  - Enumerations are passed as uint32_t, booleans as uint32_t 0/1.
 *  - Handles are opaque. Once created, volume, analysis, index and renderer
 *    are immutable: any number of threads may use them concurrently (for
 *    example rendering disjoint tiles). Destroying an object while another
 *    thread uses it, or before the objects built from it, is undefined.
 *  - There is no global state; the library never aborts or prints.
 *
 * Version: 0.1.0 (the API arrived in 0.1.0 unless a comment says otherwise).
 */
#ifndef WAVECAST_H
#define WAVECAST_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Versioning and symbol visibility --------------------------------- */

#define WCAST_VERSION_MAJOR 0
#define WCAST_VERSION_MINOR 1
#define WCAST_VERSION_PATCH 0
/* MAJOR*10000 + MINOR*100 + PATCH, e.g. 100 for 0.1.0. */
#define WCAST_VERSION_NUMBER \
    (WCAST_VERSION_MAJOR * 10000 + WCAST_VERSION_MINOR * 100 + WCAST_VERSION_PATCH)
#define WCAST_VERSION_STRING "0.1.0"

#if defined(_WIN32) && defined(WCAST_BUILD_SHARED)
#define WCAST_API __declspec(dllexport)
#elif defined(__GNUC__) && __GNUC__ >= 4
#define WCAST_API __attribute__((visibility("default")))
#else
#define WCAST_API
#endif

/* The version of the library actually linked, same encoding as the macro. */
WCAST_API uint32_t wcast_version_number(void);
/* "MAJOR.MINOR.PATCH" of the linked library; a static string. */
WCAST_API const char *wcast_version_string(void);

/* ---- Status codes (values are pinned: appended to, never renumbered) --- */

typedef int32_t wcast_status;

#define WCAST_OK                  0
#define WCAST_ERR_NULL            1  /* a required pointer was NULL */
#define WCAST_ERR_INVALID         2  /* an argument is out of range or inconsistent */
#define WCAST_ERR_STRUCT_SIZE     3  /* struct_size not one this version accepts */
#define WCAST_ERR_OVERFLOW        4  /* a size computation would overflow */
#define WCAST_ERR_TOO_LARGE       5  /* above a documented cap (WCAST_MAX_*) */
#define WCAST_ERR_NOT_FINITE      6  /* NaN or infinity in data or options */
#define WCAST_ERR_NO_MEMORY       7  /* an allocation failed */
#define WCAST_ERR_CANCELLED       8  /* the progress callback asked to stop */
#define WCAST_ERR_IO              9  /* a file could not be opened, read or written */
#define WCAST_ERR_FORMAT         10  /* a file is truncated, corrupt or not ours */
#define WCAST_ERR_MISMATCH       11  /* objects (or a file) do not belong together */
#define WCAST_ERR_THREAD         12  /* a thread could not be started */

/* A static, never-NULL English string for any status value. */
WCAST_API const char *wcast_status_string(wcast_status status);

/* Caller-owned error detail. Thread-safe by construction: pass a different
 * one per thread. */
#define WCAST_ERROR_MESSAGE_SIZE 256
typedef struct wcast_error {
    uint32_t struct_size;       /* sizeof(wcast_error) */
    wcast_status status;        /* the status of the last failing call */
    char message[WCAST_ERROR_MESSAGE_SIZE]; /* NUL-terminated, "" on success */
} wcast_error;

/* Sets struct_size, status = WCAST_OK, message = "". */
WCAST_API void wcast_error_init(wcast_error *err);

/* ---- Allocation, progress -------------------------------------------- */

/* An optional allocator. Each object remembers the allocator it was created
 * with and frees through it. NULL anywhere means malloc/free. `alloc` must
 * return memory aligned for any type (as malloc does) or NULL. */
typedef struct wcast_allocator {
    void *(*alloc)(void *user, size_t size);
    void (*free)(void *user, void *ptr);
    void *user;
} wcast_allocator;

/* Progress and cancellation for long work (analysis, index build, whole-
 * image render). Called from the calling thread with fraction in [0, 1],
 * non-decreasing. Return 0 to continue; any other value stops the work and
 * the call returns WCAST_ERR_CANCELLED, leaving its inputs untouched. */
typedef int32_t (*wcast_progress_fn)(void *user, float fraction);

/* ---- Limits ------------------------------------------------------------ */

#define WCAST_MAX_DIM        32768u   /* per axis (the paper's 4-bit bound) */
#define WCAST_MAX_VOXELS     (1ull << 33) /* 8 Gi voxels in all */
#define WCAST_MAX_IMAGE_DIM  16384u   /* image width or height */
#define WCAST_MAX_LEVEL      15u      /* an index level fits in 4 bits */
#define WCAST_LEVEL_COUNT    16u      /* levels 0..15 */
#define WCAST_MAX_TF_POINTS  4096u

/* ---- Volume ------------------------------------------------------------ */

typedef struct wcast_volume wcast_volume;

#define WCAST_SAMPLE_UINT8    1u
#define WCAST_SAMPLE_INT16    2u   /* e.g. CT in Hounsfield units */
#define WCAST_SAMPLE_UINT16   3u
#define WCAST_SAMPLE_FLOAT32  4u   /* must be finite */

#define WCAST_COPY    0u   /* the volume copies the samples (default) */
#define WCAST_BORROW  1u   /* the volume points at the caller's samples, which
                              must stay valid and unchanged until it is destroyed */

typedef struct wcast_volume_desc {
    uint32_t struct_size;      /* sizeof(wcast_volume_desc) */
    uint32_t sample_type;      /* WCAST_SAMPLE_*; default UINT8 */
    uint32_t dims[3];          /* x, y, z, each 1..WCAST_MAX_DIM; default 0 (must be set) */
    float spacing[3];          /* world size of a voxel per axis, > 0; default 1,1,1 */
    const void *samples;       /* dims[0]*dims[1]*dims[2] samples, x fastest, native
                                  endianness, aligned for the sample type */
    uint32_t ownership;        /* WCAST_COPY or WCAST_BORROW */
    const wcast_allocator *allocator; /* NULL: malloc/free; copied into the volume */
} wcast_volume_desc;

WCAST_API void wcast_volume_desc_init(wcast_volume_desc *desc);

/* Creates a volume. Fails with WCAST_ERR_NOT_FINITE (naming the first bad
 * voxel) for NaN/Inf in float data, WCAST_ERR_INVALID for zero dims or bad
 * spacing, WCAST_ERR_TOO_LARGE above the caps. Scans the samples once for
 * their range. */
WCAST_API wcast_status wcast_volume_create(const wcast_volume_desc *desc,
                                           wcast_volume **out, wcast_error *err);
WCAST_API void wcast_volume_destroy(wcast_volume *volume);

typedef struct wcast_volume_info {
    uint32_t struct_size;      /* sizeof(wcast_volume_info) */
    uint32_t sample_type;
    uint32_t dims[3];
    float spacing[3];
    double min_value, max_value; /* range of the samples, in data units */
    uint64_t fingerprint;      /* 64-bit hash of dims, type and samples */
} wcast_volume_info;

/* Fills *info (whose struct_size the caller sets, or wcast_volume_info_init). */
WCAST_API void wcast_volume_info_init(wcast_volume_info *info);
WCAST_API wcast_status wcast_volume_get_info(const wcast_volume *volume,
                                             wcast_volume_info *info, wcast_error *err);

/* ---- Wavelet analysis (independent of the error bound) ----------------- */

typedef struct wcast_analysis wcast_analysis;

#define WCAST_WAVELET_NONE  0u   /* no analysis: only valid for uniform rendering */
#define WCAST_WAVELET_HAAR  1u   /* 2 taps */
#define WCAST_WAVELET_D4    2u   /* Daubechies, 4 taps (PyWavelets "db2") */
#define WCAST_WAVELET_BL33  3u   /* Battle-Lemarie cubic spline, 33 taps */

typedef struct wcast_analysis_options {
    uint32_t struct_size;      /* sizeof(wcast_analysis_options) */
    uint32_t wavelet;          /* HAAR, D4 or BL33; default D4 */
    uint32_t max_levels;       /* 0 (default): floor(log2(min dim)), at most 15 */
    wcast_progress_fn progress; /* may be NULL */
    void *progress_user;
    const wcast_allocator *allocator; /* NULL: malloc/free */
} wcast_analysis_options;

WCAST_API void wcast_analysis_options_init(wcast_analysis_options *opts);

/* Runs the separable multilevel 3D DWT (symmetric, half-sample mirror
 * boundary extension) and keeps, per level j and coefficient cell, only the
 * largest *normalised* detail magnitude over the 7 orientations:
 *     |d_{j,o,k}| * max|psi_{j,o}|
 * where max|psi_{j,o}| is the peak of the discrete level-j 3D basis function
 * of orientation o. This reads in data units: the most that dropping the
 * coefficient changes any voxel. About 0.57 bytes per voxel are kept; the
 * volume need not outlive the analysis. */
WCAST_API wcast_status wcast_analysis_create(const wcast_volume *volume,
                                             const wcast_analysis_options *opts,
                                             wcast_analysis **out, wcast_error *err);
WCAST_API void wcast_analysis_destroy(wcast_analysis *analysis);

typedef struct wcast_analysis_info {
    uint32_t struct_size;
    uint32_t wavelet;
    uint32_t levels;           /* number of DWT levels computed */
    uint32_t dims[3];
    uint64_t volume_fingerprint;
    double zero_tolerance;     /* magnitudes <= E + this count as below E */
    double max_detail[WCAST_LEVEL_COUNT]; /* largest normalised detail per level (1-based; [0] = 0) */
} wcast_analysis_info;

WCAST_API void wcast_analysis_info_init(wcast_analysis_info *info);
WCAST_API wcast_status wcast_analysis_get_info(const wcast_analysis *analysis,
                                               wcast_analysis_info *info, wcast_error *err);

/* ---- Index volume (one 4-bit level per voxel, for one error bound) ----- */

typedef struct wcast_index wcast_index;

#define WCAST_RULE_FULL       0u  /* paper's rule: every coefficient whose filter
                                     support covers the voxel is below E (default) */
#define WCAST_RULE_FOOTPRINT  1u  /* only the coefficient whose own 2^j cell
                                     contains the voxel */

typedef struct wcast_index_options {
    uint32_t struct_size;      /* sizeof(wcast_index_options) */
    float error_bound;         /* E >= 0, finite, in data units; default 0 */
    uint32_t rule;             /* WCAST_RULE_*; default FULL */
    uint32_t guard;            /* 1 (default): keep level l at a voxel only if every
                                  voxel within Chebyshev radius ceil(2^l * step)+1
                                  also has level >= l, so no step leaves the
                                  region certified smooth */
    float guard_step_voxels;   /* the base step d the guard is built for, in voxels
                                  of the smallest spacing; default 0.5. A renderer
                                  with a larger step refuses the index. */
    uint32_t max_level;        /* cap on stored levels, 0..15; default 15 */
    wcast_progress_fn progress;
    void *progress_user;
    const wcast_allocator *allocator;
} wcast_index_options;

WCAST_API void wcast_index_options_init(wcast_index_options *opts);

/* Builds the index: L(voxel) is the largest L such that, for every level
 * j = 1..L, the normalised details that the rule selects are <= E (plus the
 * analysis' zero tolerance), then the guard if asked. Cheap: rebuilding for
 * a new E reuses the analysis and does not redo the transform. */
WCAST_API wcast_status wcast_index_create(const wcast_analysis *analysis,
                                          const wcast_index_options *opts,
                                          wcast_index **out, wcast_error *err);
WCAST_API void wcast_index_destroy(wcast_index *index);

typedef struct wcast_index_info {
    uint32_t struct_size;
    uint32_t dims[3];
    uint32_t wavelet;
    uint32_t rule;
    uint32_t guard;
    uint32_t max_level;        /* largest level present */
    float error_bound;
    float guard_step_voxels;
    uint64_t volume_fingerprint;
    uint64_t packed_bytes;     /* ceil(voxels / 2) */
    uint64_t histogram[WCAST_LEVEL_COUNT]; /* voxels per level */
} wcast_index_info;

WCAST_API void wcast_index_info_init(wcast_index_info *info);
WCAST_API wcast_status wcast_index_get_info(const wcast_index *index,
                                            wcast_index_info *info, wcast_error *err);

/* The level of voxel (x, y, z), through *level. */
WCAST_API wcast_status wcast_index_get_level(const wcast_index *index, uint32_t x,
                                             uint32_t y, uint32_t z, uint32_t *level,
                                             wcast_error *err);

/* Read-only view of the packed levels: voxel v = x + X*(y + Y*z) is the low
 * nibble of byte v/2 when v is even, the high nibble when odd. *bytes gets
 * ceil(voxels/2). Valid while the index lives. NULL if index is NULL. */
WCAST_API const uint8_t *wcast_index_packed(const wcast_index *index, uint64_t *bytes);

/* Writes the index to `path` (a temporary file beside it, then rename), in
 * a small versioned format: magic, version, dims, wavelet, rule, guard, E,
 * volume fingerprint, packed levels, checksum. Through symbolic links the
 * file they lead to is replaced (the links stay); a pipe or character
 * device is written to directly; a directory, a dangling link or another
 * kind of file is refused with WCAST_ERR_IO. */
WCAST_API wcast_status wcast_index_save(const wcast_index *index, const char *path,
                                        wcast_error *err);

/* Reads an index written by wcast_index_save for `volume`. A truncated or
 * corrupt file gives WCAST_ERR_FORMAT, one for another volume (dims or
 * fingerprint) WCAST_ERR_MISMATCH. `allocator` may be NULL. */
WCAST_API wcast_status wcast_index_load(const wcast_volume *volume, const char *path,
                                        const wcast_allocator *allocator,
                                        wcast_index **out, wcast_error *err);

/* ---- Camera ------------------------------------------------------------ */

#define WCAST_PROJECTION_ORTHOGRAPHIC 0u
#define WCAST_PROJECTION_PERSPECTIVE  1u

/* World space: voxel (i, j, k) sits at (i*sx, j*sy, k*sz); the volume is the
 * box between the first and last voxel centres. */
typedef struct wcast_camera {
    uint32_t struct_size;      /* sizeof(wcast_camera) */
    uint32_t projection;       /* WCAST_PROJECTION_*; default ORTHOGRAPHIC */
    float eye[3];              /* world position */
    float target[3];           /* the point looked at (image centre) */
    float up[3];               /* not parallel to target - eye */
    float fov_y_degrees;       /* perspective: vertical field of view, (0, 180) */
    float ortho_height;        /* orthographic: world height of the image, > 0 */
} wcast_camera;

WCAST_API void wcast_camera_init(wcast_camera *camera);

/* A camera orbiting the volume's centre: azimuth about +z, elevation above
 * the xy plane (degrees), framing the whole volume; zoom > 1 magnifies.
 * fov_y_degrees = 0 gives an orthographic camera, otherwise perspective. */
WCAST_API wcast_status wcast_camera_orbit(const wcast_volume *volume, float azimuth_degrees,
                                          float elevation_degrees, float zoom,
                                          float fov_y_degrees, wcast_camera *camera,
                                          wcast_error *err);

/* ---- Renderer ---------------------------------------------------------- */

typedef struct wcast_renderer wcast_renderer;

#define WCAST_MODE_UNIFORM   0u  /* reference: step d everywhere, no index */
#define WCAST_MODE_ADAPTIVE  1u  /* step 2^L * d, L from the index */

/* A transfer-function control point. `value` is in data units; r, g, b in
 * [0, 1]; `opacity` in [0, 1] is the opacity of a slab of thickness
 * `opacity_unit_distance` (as VTK's scalar opacity unit distance), so images
 * converge as the step shrinks. Points must be sorted by value, strictly
 * increasing; between points the function is linear, outside it is clamped. */
typedef struct wcast_tf_point {
    float value, r, g, b, opacity;
} wcast_tf_point;

typedef struct wcast_render_options {
    uint32_t struct_size;      /* sizeof(wcast_render_options) */
    uint32_t mode;             /* WCAST_MODE_*; default UNIFORM */
    float step_voxels;         /* base step d, in voxels of the smallest spacing;
                                  [1/64, 16]; default 0.5 */
    const wcast_tf_point *tf_points; /* copied; 1..WCAST_MAX_TF_POINTS; required */
    uint32_t tf_point_count;
    float opacity_unit_distance; /* world length the opacities refer to, >= 0;
                                  0 (default) means the smallest voxel spacing */
    float early_termination;   /* stop a ray at this accumulated opacity, (0, 1];
                                  default 0.99; 1 disables */
    uint32_t skip_empty;       /* 1: skip blocks where the TF is transparent (lossless;
                                  the renderer then keeps about 0.27 bytes per voxel:
                                  a block map and its surface pyramid); default 0
                                  (the paper's method alone). Orthographic rays then
                                  start and end at the occupied blocks; the empty gaps
                                  between are jumped only if the map has many (else
                                  sampled: faster, same pixels, more samples counted).
                                  2: as 1, but every gap jumped (fewest samples).
                                  A transfer function that hides no block leaves
                                  nothing to skip: frames then render as with 0
                                  (but for ADAPTIVE indexes that step: the map
                                  holds their levels) */
    uint32_t shading;          /* 1: gradient (central differences) headlight shading;
                                  2: the same pixels, from gradients computed once here
                                  (UINT8 volumes on CPUs with AVX2; else as 1): 4 more bytes
                                  per voxel kept; faster only while they fit in the L2
                                  cache (64^3: shaded frames about 8 % faster; 96^3
                                  even; 128^3 and larger slower, 256^3 about 12 %) */
    uint32_t max_level;        /* cap on the step level used, 0..15; default 15 */
    float background[4];       /* RGBA in [0, 1] composited behind; default 0,0,0,1 */
    const wcast_allocator *allocator;
} wcast_render_options;

WCAST_API void wcast_render_options_init(wcast_render_options *opts);

/* Builds the renderer: transfer-function tables (one opacity-corrected table
 * per step level, so no pow() per sample) and, if asked, the empty-block
 * map. `index` is required for ADAPTIVE and ignored for UNIFORM (may be
 * NULL); it must belong to `volume`. The volume (and index) must outlive
 * the renderer. Samples are trilinear; for UINT8, INT16 and UINT16 volumes
 * the x weights are the position's fraction truncated to 14 bits (a value
 * moves by at most 2^-14 of its cell's x difference, 0.016 for bytes), so
 * SIMD interpolates along x in integers. */
WCAST_API wcast_status wcast_renderer_create(const wcast_volume *volume,
                                             const wcast_index *index,
                                             const wcast_render_options *opts,
                                             wcast_renderer **out, wcast_error *err);
WCAST_API void wcast_renderer_destroy(wcast_renderer *renderer);

/* Where a render writes. `rgba` is width*height pixels of 4 bytes (R, G, B,
 * A), rows `rgba_stride` bytes apart, row 0 at the top. The optional
 * per-pixel diagnostics, when non-NULL, hold width*height entries, row 0 at
 * the top, rows tightly packed.
 *
 * A pixel is the ray's composited colour C (associated, alpha A) over the
 * background: rgb = C + (1 - A) * bg.rgb * bg.a, alpha = A + (1 - A) * bg.a,
 * each rounded to 0..255. Values are linear, not sRGB-encoded. */
typedef struct wcast_frame {
    uint32_t struct_size;      /* sizeof(wcast_frame) */
    uint32_t width, height;    /* 1..WCAST_MAX_IMAGE_DIM */
    uint8_t *rgba;             /* required */
    size_t rgba_stride;        /* bytes per row, >= 4*width */
    uint32_t *samples;         /* optional: samples taken per pixel */
    float *mean_level;         /* optional: mean index level of the samples taken */
} wcast_frame;

/* Sets struct_size, width, height, rgba and rgba_stride = 4*width; the
 * diagnostics NULL. */
WCAST_API void wcast_frame_init(wcast_frame *frame, uint32_t width, uint32_t height,
                                uint8_t *rgba);

/* What a render did. Counters add up: samples equals the sum of
 * samples_per_level, and samples + skipped_empty + skipped_adaptive equals
 * grid_points, the positions of the uniform step-d grid inside the volume
 * that rays reached before early termination. */
typedef struct wcast_counters {
    uint32_t struct_size;      /* sizeof(wcast_counters) */
    uint32_t reserved;
    uint64_t rays;             /* pixels whose ray was cast */
    uint64_t rays_hit;         /* rays that entered the volume */
    uint64_t rays_terminated;  /* rays stopped by early termination */
    uint64_t grid_points;
    uint64_t samples;          /* samples taken (TF lookups) */
    uint64_t skipped_empty;    /* grid points skipped in empty blocks */
    uint64_t skipped_adaptive; /* grid points skipped by steps longer than d */
    uint64_t samples_per_level[WCAST_LEVEL_COUNT]; /* samples by step level */
} wcast_counters;

WCAST_API void wcast_counters_init(wcast_counters *counters);

/* Renders the rectangle [tile_x, tile_x+tile_width) x [tile_y, tile_y+tile_height)
 * of the frame, writing only those pixels. Reentrant: threads may render
 * disjoint tiles of one frame with one renderer concurrently. Each pixel
 * depends only on its own ray, so any tiling gives a bit-identical image.
 * `counters` (may be NULL) is overwritten with this tile's counts; NULL
 * also spares the work that only they need (the points of rays that meet
 * no occupied block, and, when the frame asks for no per-pixel samples or
 * levels either, the cut of sampled rays to their occupied ends), so timed
 * frames are faster without: the pixels are the same. It uses
 * about 100 KB of the calling thread's stack (per-pixel depth bounds of up
 * to 64 x 64 pixels at a time). With empty-space skipping, a tile wider or
 * taller than 64 but at most 160 x 160 first asks the renderer's allocator
 * for 16 bytes per pixel, to bound all its pixels at once; if that fails
 * it uses the stack as for larger tiles (the same image). */
WCAST_API wcast_status wcast_render_tile(const wcast_renderer *renderer,
                                         const wcast_camera *camera,
                                         const wcast_frame *frame, uint32_t tile_x,
                                         uint32_t tile_y, uint32_t tile_width,
                                         uint32_t tile_height, wcast_counters *counters,
                                         wcast_error *err);

typedef struct wcast_image_options {
    uint32_t struct_size;      /* sizeof(wcast_image_options) */
    uint32_t threads;          /* 0 (default): the online processor count; at most 256 */
    uint32_t tile_size;        /* square tile edge in pixels, 1..1024, or 0 (default):
                                  on one thread a frame of at most 160 x 160 is one
                                  tile; else 64 when the frame has at least 6 such
                                  tiles per thread, else 32 */
    wcast_progress_fn progress; /* called from the calling thread */
    void *progress_user;
} wcast_image_options;

WCAST_API void wcast_image_options_init(wcast_image_options *opts);

/* Renders the whole frame with `threads` POSIX threads taking tiles from a
 * shared counter. `opts` may be NULL (defaults). The image is bit-identical
 * for any thread count and tile size. On cancel, pixels already rendered are
 * written and the rest are left as they were. The renderer keeps the
 * threads it started for its next images: between frames they spin for up
 * to a millisecond (when there are no more threads than processors), then
 * sleep; wcast_renderer_destroy ends them. Another call on the same
 * renderer while one runs starts threads of its own. `counters` may be
 * NULL, which spares the counting work as in wcast_render_tile. */
WCAST_API wcast_status wcast_render_image(const wcast_renderer *renderer,
                                          const wcast_camera *camera,
                                          const wcast_frame *frame,
                                          const wcast_image_options *opts,
                                          wcast_counters *counters, wcast_error *err);

#ifdef __cplusplus
}
#endif

#endif /* WAVECAST_H */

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

#endif /* WAVECAST_INTERNAL_H */

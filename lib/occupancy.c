/*
 * occupancy.c -- where along each orthographic ray the occupied blocks can
 * be: a per-pixel depth interval, so a ray need not march through the
 * empty space in front of and behind everything visible.
 *
 * The empty-space map (caster.c, build_blocks) says per 2^3-cell block
 * whether the transfer function may show anything there. Rays already jump
 * empty boxes, but a jump costs a whole step of the ray loop, and most of
 * them happen before the first and after the last occupied block (over
 * half the rays of a typical frame never meet one). Here the occupied
 * blocks are grouped into leaves of LEAF_BLOCKS^3 blocks (1: each block is
 * a leaf); a leaf is a *surface* leaf if it is occupied and a face
 * neighbour is not (or lies outside the grid). A ray's first point in an occupied block lies in the
 * closed box of an occupied leaf, and the first such box the ray enters
 * is a surface leaf (its entry point is on the boundary of the union of
 * the boxes, which the faces of surface leaves cover, even with the boxes
 * grown by a margin); likewise the last. So the entry and exit depths over
 * the surface leaves bound every occupied point of the ray.
 *
 * A pyramid of "has a surface leaf" flags (each level halves the grid; a
 * node's byte is the mask of its children that have one) lets
 * a tile visit only the leaves whose screen rectangle meets it; a node
 * small on screen is bounded as one box (it contains its leaves' boxes). The depth
 * of a leaf's box along a pixel's ray is the slab test of ray_setup, in
 * world units from the image plane (t = 0 there, as wcast__view_ray says).
 */
#include "internal.h"

#include <math.h>
#include <string.h>

/* Blocks per leaf along each axis: 1, the blocks themselves, so the bounds
 * are as tight as the map; small nodes are bounded whole (below), which
 * keeps the walk short at low resolutions. Measured on neghip and the
 * 256^3 built-in volume at 150x150 and 512x512 against 2 (4 cells). */
#define LEAF_BLOCKS 1u
/* The leaf boxes grow by this many voxels on every side: far more than
 * the fixed-point grid drifts from the exact ray (below 2^-9 voxel for the
 * longest rays) and the rounding of the slab test here. */
#define BOX_MARGIN (1.0 / 64.0)
/* A node whose screen rectangle (with its apron) spans fewer pixels than
 * this both ways is bounded whole, not leaf by leaf: its few rays gain
 * little from tighter depths than the walk would cost. */
#define SMALL_NODE_PIXELS 6u
/* Pixels added on every side of a node's projected rectangle, for the
 * rounding of the rectangle's own arithmetic (about 1e-12 pixel); the
 * slab test of each pixel in it decides. A whole pixel, as before, made
 * the walk visit 30-70 % more pixels per leaf. Against it (and 10 pixels
 * above), neghip skipping, 1 thread: 150x150 2.05 -> 1.82 ms (zoom 1),
 * 2.30 -> 2.23 (zoom 1.25); 512x512 22.2 -> 22.0 (zoom 1.25). */
#define RECT_APRON 0.05

/* The walk's helpers are inlined into both compilations of it. */
#if defined(__GNUC__)
#define OCC_INLINE static inline __attribute__((always_inline))
#else
#define OCC_INLINE static inline
#endif

void wcast__occupancy_free(const wcast__alloc *alloc, wcast__occupancy *o)
{
    uint32_t k;
    for (k = 0; k < o->levels; k++) wcast__free(alloc, o->flags[k]);
    memset(o, 0, sizeof *o);
}

/* The index of the lowest set bit of m (m != 0). */
OCC_INLINE unsigned lowest_bit(unsigned m)
{
#if defined(__GNUC__)
    return (unsigned)__builtin_ctz(m);
#else
    unsigned k = 0;
    while (!(m >> k & 1u)) k++;
    return k;
#endif
}

OCC_INLINE size_t cell_index(const uint32_t dims[3], uint32_t x, uint32_t y, uint32_t z)
{
    return x + (size_t)dims[0] * (y + (size_t)dims[1] * z);
}

wcast_status wcast__occupancy_build(wcast__occupancy *o, const uint8_t *block_codes,
                                    const uint32_t block_dims[3], const wcast__alloc *alloc,
                                    wcast_error *err)
{
    uint32_t a, x, y, z;
    uint8_t *occupied;
    size_t leaves;
    memset(o, 0, sizeof *o);
    o->small_node = SMALL_NODE_PIXELS;
    for (a = 0; a < 3; a++) o->dims[0][a] = (block_dims[a] + LEAF_BLOCKS - 1) / LEAF_BLOCKS;
    leaves = (size_t)o->dims[0][0] * o->dims[0][1] * o->dims[0][2];
    occupied = (uint8_t *)wcast__calloc(alloc, leaves, 1);
    o->flags[0] = (uint8_t *)wcast__calloc(alloc, leaves, 1);
    o->levels = 1;
    if (!occupied || !o->flags[0]) {
        wcast__free(alloc, occupied);
        wcast__occupancy_free(alloc, o);
        return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the occupancy pyramid");
    }
    for (z = 0; z < block_dims[2]; z++)
        for (y = 0; y < block_dims[1]; y++)
            for (x = 0; x < block_dims[0]; x++)
                if ((block_codes[cell_index(block_dims, x, y, z)] & WCAST__BLOCK_DIST_MASK) == 0)
                    occupied[cell_index(o->dims[0], x / LEAF_BLOCKS, y / LEAF_BLOCKS,
                                        z / LEAF_BLOCKS)] = 1;
    {
        const uint32_t *d = o->dims[0];
        for (z = 0; z < d[2]; z++)
            for (y = 0; y < d[1]; y++)
                for (x = 0; x < d[0]; x++) {
                    size_t i = cell_index(d, x, y, z);
                    int open = 0;
                    if (!occupied[i]) continue;
                    /* a face neighbour empty or outside the grid */
                    open |= x == 0 || !occupied[i - 1];
                    open |= x + 1 == d[0] || !occupied[i + 1];
                    open |= y == 0 || !occupied[i - d[0]];
                    open |= y + 1 == d[1] || !occupied[i + d[0]];
                    open |= z == 0 || !occupied[i - (size_t)d[0] * d[1]];
                    open |= z + 1 == d[2] || !occupied[i + (size_t)d[0] * d[1]];
                    o->flags[0][i] = (uint8_t)open;
                }
    }
    wcast__free(alloc, occupied);
    /* Coarser levels until one node holds the grid. */
    while (o->dims[o->levels - 1][0] > 1 || o->dims[o->levels - 1][1] > 1 ||
           o->dims[o->levels - 1][2] > 1) {
        const uint32_t *fine = o->dims[o->levels - 1];
        uint32_t *coarse = o->dims[o->levels];
        const uint8_t *f;
        uint8_t *c;
        if (o->levels == WCAST__OCCUPANCY_LEVELS) break; /* (never: 2^15 voxels per axis) */
        for (a = 0; a < 3; a++) coarse[a] = (fine[a] + 1) / 2;
        c = (uint8_t *)wcast__calloc(alloc, (size_t)coarse[0] * coarse[1] * coarse[2], 1);
        if (!c) {
            wcast__occupancy_free(alloc, o);
            return wcast__fail(err, WCAST_ERR_NO_MEMORY,
                               "out of memory for the occupancy pyramid");
        }
        f = o->flags[o->levels - 1];
        for (z = 0; z < fine[2]; z++)
            for (y = 0; y < fine[1]; y++)
                for (x = 0; x < fine[0]; x++)
                    if (f[cell_index(fine, x, y, z)])
                        c[cell_index(coarse, x / 2, y / 2, z / 2)] |=
                            (uint8_t)(1u << ((x & 1u) | (y & 1u) << 1 | (z & 1u) << 2));
        o->flags[o->levels++] = c;
    }
    return WCAST_OK;
}

/* What one tile's walk over the pyramid shares. */
typedef struct bounds_walk {
    const wcast__occupancy *o;
    const wcast__view *view;
    double spacing[3], top[3];  /* voxel size; dims - 1 */
    uint32_t x0, y0, w, h;      /* the pixel rectangle */
    double *t_in, *t_out;
    /* pixel (x, y)'s ray origin: row_origin[y - y0] + sx(x) * right */
    double sx[WCAST__BOUNDS_WIDE], row_origin[WCAST__BOUNDS_WIDE][3];
    double inv_forward[3];
    double slope[3];            /* d t / d sx of every face of axis a: -right / forward */
    /* screen position of a world point: sx = p . right - centre_x, pixel
     * x = sx * x_scale + x_offset; rows: y = y_offset - sy * y_scale */
    double centre_x, centre_y, x_scale, x_offset, y_scale, y_offset;
    double abs_right[3], abs_up[3];
    double row_step[3];         /* d t / d row of every face of axis a */
    int avx2;
    int oblique;                /* no axis parallel to the view (all inv_forward != 0) */
    /* A node's screen rectangle without forming its box: the pixel x of the
     * centre of node n of level k is rect_x0[k] + sum_a n[a] rect_dx[k][a]
     * (linear in n), and its box (grown by the margin, not cut to the
     * volume: that only widens the rectangle) spans rect_hx[k] either side,
     * the apron included; rows likewise. */
    double rect_x0[WCAST__OCCUPANCY_LEVELS], rect_dx[WCAST__OCCUPANCY_LEVELS][3];
    double rect_y0[WCAST__OCCUPANCY_LEVELS], rect_dy[WCAST__OCCUPANCY_LEVELS][3];
    double rect_hx[WCAST__OCCUPANCY_LEVELS], rect_hy[WCAST__OCCUPANCY_LEVELS];
} bounds_walk;

/* The box of leaves [n << level, (n + 1) << level) per axis in world
 * coordinates, grown by the margin and cut to the volume's box (every ray
 * point lies in it). */
OCC_INLINE void node_box(const bounds_walk *b, uint32_t level, const uint32_t n[3], double lo[3],
                     double hi[3])
{
    int a;
    for (a = 0; a < 3; a++) {
        double cells = (double)(2u * LEAF_BLOCKS) * (double)((uint64_t)1 << level);
        double l = (double)n[a] * cells - BOX_MARGIN, u = ((double)n[a] + 1.0) * cells + BOX_MARGIN;
        if (l < -BOX_MARGIN) l = -BOX_MARGIN;
        if (u > b->top[a] + BOX_MARGIN) u = b->top[a] + BOX_MARGIN;
        lo[a] = l * b->spacing[a];
        hi[a] = u * b->spacing[a];
    }
}

/* Pixels [*px0, *px1] x [*py0, *py1] of the walk's rectangle whose rays may
 * meet node n of the level (its box's projection widened by the apron); 0 if
 * none. */
OCC_INLINE int node_pixels(const bounds_walk *b, uint32_t level, const uint32_t n[3],
                           uint32_t *px0, uint32_t *px1, uint32_t *py0, uint32_t *py1)
{
    const double last_x = (double)(b->x0 + b->w - 1), last_y = (double)(b->y0 + b->h - 1);
    const double n0 = (double)n[0], n1 = (double)n[1], n2 = (double)n[2];
    const double *dx = b->rect_dx[level], *dy = b->rect_dy[level];
    double cx = b->rect_x0[level] + n0 * dx[0] + n1 * dx[1] + n2 * dx[2];
    double cy = b->rect_y0[level] + n0 * dy[0] + n1 * dy[1] + n2 * dy[2];
    double fx0 = cx - b->rect_hx[level], fx1 = cx + b->rect_hx[level];
    double fy0 = cy - b->rect_hy[level], fy1 = cy + b->rect_hy[level];
    if (!(fx1 >= (double)b->x0 && fx0 <= last_x && fy1 >= (double)b->y0 && fy0 <= last_y))
        return 0;
    /* inside [x0, last]: the truncations are floors of non-negative values */
    *px0 = fx0 <= (double)b->x0 ? b->x0 : (uint32_t)fx0 + ((double)(uint32_t)fx0 < fx0);
    *px1 = fx1 >= last_x ? b->x0 + b->w - 1 : (uint32_t)fx1;
    *py0 = fy0 <= (double)b->y0 ? b->y0 : (uint32_t)fy0 + ((double)(uint32_t)fy0 < fy0);
    *py1 = fy1 >= last_y ? b->y0 + b->h - 1 : (uint32_t)fy1;
    return *px0 <= *px1 && *py0 <= *py1;
}

/* One row's pixels [x0, x1]: enter = max_a (near_a + sx c_a), leave =
 * min_a (far_a + sx c_a); where enter <= leave the ray meets the box. */
OCC_INLINE void leaf_row(const double *sx, double *t_in, double *t_out, uint32_t x0, uint32_t x1,
                     const double near[3], const double far[3], const double c[3])
{
    uint32_t x;
    for (x = x0; x <= x1; x++) {
        double s = sx[x], e0 = near[0] + s * c[0], e1 = near[1] + s * c[1], e2 = near[2] + s * c[2];
        double l0 = far[0] + s * c[0], l1 = far[1] + s * c[1], l2 = far[2] + s * c[2];
        double enter = e0 > e1 ? e0 : e1, leave = l0 < l1 ? l0 : l1;
        enter = e2 > enter ? e2 : enter;
        leave = l2 < leave ? l2 : leave;
        if (enter <= leave) {
            if (enter < t_in[x]) t_in[x] = enter;
            if (leave > t_out[x]) t_out[x] = leave;
        }
    }
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__)) && !defined(WCAST_NO_AVX2)
#define OCC_AVX2 1
#include <immintrin.h>
/* leaf_row's columns x, x + 1, ... of one row four at a time while four
 * are left (near n, far f and the slopes c per axis, broadcast; by value,
 * so that they stay in registers); returns the first column not done. */
__attribute__((target("avx2"))) OCC_INLINE uint32_t row_groups_avx2(
    const double *sx, double *t_in, double *t_out, uint32_t x, uint32_t x1, __m256d n0,
    __m256d n1, __m256d n2, __m256d f0, __m256d f1, __m256d f2, __m256d c0, __m256d c1,
    __m256d c2)
{
    for (; x + 3 <= x1; x += 4) {
        __m256d s = _mm256_loadu_pd(sx + x), a0 = _mm256_mul_pd(s, c0);
        __m256d a1 = _mm256_mul_pd(s, c1), a2 = _mm256_mul_pd(s, c2);
        __m256d enter = _mm256_max_pd(_mm256_max_pd(_mm256_add_pd(n0, a0), _mm256_add_pd(n1, a1)),
                                      _mm256_add_pd(n2, a2));
        __m256d leave = _mm256_min_pd(_mm256_min_pd(_mm256_add_pd(f0, a0), _mm256_add_pd(f1, a1)),
                                      _mm256_add_pd(f2, a2));
        __m256d hit = _mm256_cmp_pd(enter, leave, _CMP_LE_OQ);
        __m256d ti = _mm256_loadu_pd(t_in + x), to = _mm256_loadu_pd(t_out + x);
        _mm256_storeu_pd(t_in + x, _mm256_blendv_pd(ti, _mm256_min_pd(ti, enter), hit));
        _mm256_storeu_pd(t_out + x, _mm256_blendv_pd(to, _mm256_max_pd(to, leave), hit));
    }
    return x;
}

/* leaf_row four pixels at a time (any rounding difference is far inside
 * the margin; the bounds only need to hold, not to match). */
__attribute__((target("avx2"))) OCC_INLINE void leaf_row_avx2(const double *sx, double *t_in,
                                                         double *t_out, uint32_t x0, uint32_t x1,
                                                         const double near[3],
                                                         const double far[3], const double c[3])
{
    const uint32_t x = row_groups_avx2(
        sx, t_in, t_out, x0, x1, _mm256_set1_pd(near[0]), _mm256_set1_pd(near[1]),
        _mm256_set1_pd(near[2]), _mm256_set1_pd(far[0]), _mm256_set1_pd(far[1]),
        _mm256_set1_pd(far[2]), _mm256_set1_pd(c[0]), _mm256_set1_pd(c[1]), _mm256_set1_pd(c[2]));
    if (x <= x1) leaf_row(sx, t_in, t_out, x, x1, near, far, c);
}

/* A leaf's rectangle of rows, when no axis is parallel to the view: the
 * face depths of row y are those of row y0 plus (y - y0) row_step (they
 * are linear in the row; the accumulated rounding is far inside the
 * margin); the last columns of a row through masked loads and stores,
 * which are slow on AMD cores: only there (Zen 5, neghip 150x150 uniform
 * + skipping, 1 thread: the walk's share of the frame 9.1 -> 8.7 %). */
__attribute__((target("avx2"))) OCC_INLINE void leaf_rect_avx2(const bounds_walk *b,
                                                                 const double near[3],
                                                                 const double far[3],
                                                                 uint32_t x0, uint32_t x1,
                                                                 uint32_t y0, uint32_t y1)
{
    const __m256d c0 = _mm256_set1_pd(b->slope[0]), c1 = _mm256_set1_pd(b->slope[1]);
    const __m256d c2 = _mm256_set1_pd(b->slope[2]), r0 = _mm256_set1_pd(b->row_step[0]);
    const __m256d r1 = _mm256_set1_pd(b->row_step[1]), r2 = _mm256_set1_pd(b->row_step[2]);
    const __m256i lane = _mm256_setr_epi64x(0, 1, 2, 3);
    __m256d n0 = _mm256_set1_pd(near[0]), n1 = _mm256_set1_pd(near[1]);
    __m256d n2 = _mm256_set1_pd(near[2]), f0 = _mm256_set1_pd(far[0]);
    __m256d f1 = _mm256_set1_pd(far[1]), f2 = _mm256_set1_pd(far[2]);
    uint32_t x, y;
    for (y = y0; y <= y1; y++) {
        double *t_in = b->t_in + (size_t)y * b->w, *t_out = b->t_out + (size_t)y * b->w;
        x = row_groups_avx2(b->sx, t_in, t_out, x0, x1, n0, n1, n2, f0, f1, f2, c0, c1, c2);
        if (x <= x1) {
            /* lanes x .. x + 3 that are columns of the rectangle */
            const __m256i valid = _mm256_cmpgt_epi64(_mm256_set1_epi64x((int64_t)(x1 - x) + 1), lane);
            __m256d s = _mm256_maskload_pd(b->sx + x, valid), a0 = _mm256_mul_pd(s, c0);
            __m256d a1 = _mm256_mul_pd(s, c1), a2 = _mm256_mul_pd(s, c2);
            __m256d enter = _mm256_max_pd(_mm256_max_pd(_mm256_add_pd(n0, a0), _mm256_add_pd(n1, a1)),
                                          _mm256_add_pd(n2, a2));
            __m256d leave = _mm256_min_pd(_mm256_min_pd(_mm256_add_pd(f0, a0), _mm256_add_pd(f1, a1)),
                                          _mm256_add_pd(f2, a2));
            __m256d hit = _mm256_and_pd(_mm256_cmp_pd(enter, leave, _CMP_LE_OQ),
                                        _mm256_castsi256_pd(valid));
            __m256d ti = _mm256_maskload_pd(t_in + x, valid), to = _mm256_maskload_pd(t_out + x, valid);
            _mm256_maskstore_pd(t_in + x, valid, _mm256_blendv_pd(ti, _mm256_min_pd(ti, enter), hit));
            _mm256_maskstore_pd(t_out + x, valid, _mm256_blendv_pd(to, _mm256_max_pd(to, leave), hit));
        }
        n0 = _mm256_add_pd(n0, r0);
        n1 = _mm256_add_pd(n1, r1);
        n2 = _mm256_add_pd(n2, r2);
        f0 = _mm256_add_pd(f0, r0);
        f1 = _mm256_add_pd(f1, r1);
        f2 = _mm256_add_pd(f2, r2);
    }
}
#if !defined(WCAST_NO_AVX512) && (defined(__clang__) || __GNUC__ >= 7)
#define OCC_AVX512 1
#define OCC_AVX512_ATTR __attribute__((target("avx2,avx512f,avx512vl,avx512bw,avx512dq")))
/* leaf_rect_avx2 eight columns at a time, the last ones through mask
 * registers (the same operations, so the same bounds). */
OCC_AVX512_ATTR OCC_INLINE void leaf_rect_avx512(const bounds_walk *b, const double near[3],
                                                 const double far[3], uint32_t x0, uint32_t x1,
                                                 uint32_t y0, uint32_t y1)
{
    const __m512d c0 = _mm512_set1_pd(b->slope[0]), c1 = _mm512_set1_pd(b->slope[1]);
    const __m512d c2 = _mm512_set1_pd(b->slope[2]), r0 = _mm512_set1_pd(b->row_step[0]);
    const __m512d r1 = _mm512_set1_pd(b->row_step[1]), r2 = _mm512_set1_pd(b->row_step[2]);
    __m512d n0 = _mm512_set1_pd(near[0]), n1 = _mm512_set1_pd(near[1]);
    __m512d n2 = _mm512_set1_pd(near[2]), f0 = _mm512_set1_pd(far[0]);
    __m512d f1 = _mm512_set1_pd(far[1]), f2 = _mm512_set1_pd(far[2]);
    uint32_t x, y;
    for (y = y0; y <= y1; y++) {
        double *t_in = b->t_in + (size_t)y * b->w, *t_out = b->t_out + (size_t)y * b->w;
        for (x = x0; x <= x1; x += 8) {
            /* lanes x .. x + 7 that are columns of the rectangle */
            const uint32_t left = x1 - x + 1;
            const __mmask8 valid = (__mmask8)(left >= 8 ? 0xffu : (1u << left) - 1u);
            __m512d s = _mm512_maskz_loadu_pd(valid, b->sx + x), a0 = _mm512_mul_pd(s, c0);
            __m512d a1 = _mm512_mul_pd(s, c1), a2 = _mm512_mul_pd(s, c2);
            __m512d enter = _mm512_max_pd(_mm512_max_pd(_mm512_add_pd(n0, a0), _mm512_add_pd(n1, a1)),
                                          _mm512_add_pd(n2, a2));
            __m512d leave = _mm512_min_pd(_mm512_min_pd(_mm512_add_pd(f0, a0), _mm512_add_pd(f1, a1)),
                                          _mm512_add_pd(f2, a2));
            const __mmask8 hit = _mm512_mask_cmp_pd_mask(valid, enter, leave, _CMP_LE_OQ);
            __m512d ti = _mm512_maskz_loadu_pd(hit, t_in + x);
            __m512d to = _mm512_maskz_loadu_pd(hit, t_out + x);
            _mm512_mask_storeu_pd(t_in + x, hit, _mm512_min_pd(ti, enter));
            _mm512_mask_storeu_pd(t_out + x, hit, _mm512_max_pd(to, leave));
        }
        n0 = _mm512_add_pd(n0, r0);
        n1 = _mm512_add_pd(n1, r1);
        n2 = _mm512_add_pd(n2, r2);
        f0 = _mm512_add_pd(f0, r0);
        f1 = _mm512_add_pd(f1, r1);
        f2 = _mm512_add_pd(f2, r2);
    }
}
#else
#define OCC_AVX512 0
#endif
#else
#define OCC_AVX2 0
#define OCC_AVX512 0
#endif

/* A leaf's entry and exit depths into the walk's per-pixel bounds, and the
 * walk down the pyramid; once per ISA (one whole walk each, so no call
 * crosses between two encodings). */
#define DEFINE_WALK(SUFFIX, ATTR, ROW, RECT)                                                \
    ATTR static void add_leaf_##SUFFIX(bounds_walk *b, const double lo[3], const double hi[3], \
                                       uint32_t px0, uint32_t px1, uint32_t py0, uint32_t py1) \
    {                                                                                      \
        const wcast__view *v = b->view;                                                    \
        uint32_t y;                                                                        \
        int a;                                                                             \
        if (RECT && b->oblique) {                                                          \
            const double *ro = b->row_origin[py0 - b->y0];                                 \
            double near[3], far[3];                                                        \
            for (a = 0; a < 3; a++) {                                                      \
                const double inv = b->inv_forward[a];                                      \
                double t_lo = (lo[a] - ro[a]) * inv, t_hi = (hi[a] - ro[a]) * inv;         \
                near[a] = inv > 0.0 ? t_lo : t_hi;                                         \
                far[a] = inv > 0.0 ? t_hi : t_lo;                                          \
            }                                                                              \
            LEAF_RECT_##SUFFIX(b, near, far, px0 - b->x0, px1 - b->x0, py0 - b->y0,        \
                               py1 - b->y0);                                               \
            return;                                                                        \
        }                                                                                  \
        for (y = py0; y <= py1; y++) {                                                     \
            const double *ro = b->row_origin[y - b->y0];                                   \
            double near[3], far[3];                                                        \
            int64_t x0 = px0, x1 = px1;                                                    \
            int outside = 0;                                                               \
            for (a = 0; a < 3 && !outside; a++) {                                          \
                const double inv = b->inv_forward[a];                                      \
                if (inv != 0.0) {                                                          \
                    /* t of a face: (face - o) / forward, o = ro + sx right */            \
                    double t_lo = (lo[a] - ro[a]) * inv, t_hi = (hi[a] - ro[a]) * inv;     \
                    near[a] = inv > 0.0 ? t_lo : t_hi;                                     \
                    far[a] = inv > 0.0 ? t_hi : t_lo;                                      \
                } else {                                                                   \
                    /* Parallel to the slab: inside for ro + sx right in [lo, hi], */    \
                    /* an interval of columns, widened by a pixel.                  */    \
                    near[a] = -HUGE_VAL;                                                   \
                    far[a] = HUGE_VAL;                                                     \
                    if (v->right[a] == 0.0) {                                              \
                        outside = ro[a] < lo[a] || ro[a] > hi[a];                          \
                    } else {                                                               \
                        double s1 = (lo[a] - ro[a]) / v->right[a];                         \
                        double s2 = (hi[a] - ro[a]) / v->right[a];                         \
                        double s_lo = s1 < s2 ? s1 : s2, s_hi = s1 < s2 ? s2 : s1;         \
                        double f_lo = (s_lo / v->half_width + 1.0) * 0.5 * v->width - 1.5; \
                        double f_hi = (s_hi / v->half_width + 1.0) * 0.5 * v->width + 0.5; \
                        if (f_lo > (double)x0)                                             \
                            x0 = f_lo > (double)x1 ? x1 + 1 : (int64_t)ceil(f_lo);         \
                        if (f_hi < (double)x1)                                             \
                            x1 = f_hi < (double)x0 ? x0 - 1 : (int64_t)floor(f_hi);        \
                        outside = x0 > x1;                                                 \
                    }                                                                      \
                }                                                                          \
            }                                                                              \
            if (outside) continue;                                                         \
            /* rows of the rectangle, indexed from its first column */                     \
            ROW(b->sx, b->t_in + (size_t)(y - b->y0) * b->w,                               \
                b->t_out + (size_t)(y - b->y0) * b->w, (uint32_t)(x0 - b->x0),             \
                (uint32_t)(x1 - b->x0), near, far, b->slope);                              \
        }                                                                                  \
    }                                                                                      \
                                                                                           \
    /* node n of the level, whose flag is set */                                          \
    ATTR static void walk_##SUFFIX(bounds_walk *b, uint32_t level, const uint32_t n[3])     \
    {                                                                                      \
        const wcast__occupancy *o = b->o;                                                  \
        double lo[3], hi[3];                                                               \
        uint32_t px0, px1, py0, py1, c[3];                                                 \
        if (!node_pixels(b, level, n, &px0, &px1, &py0, &py1)) return;                     \
        if (level == 0 || (px1 - px0 < o->small_node && py1 - py0 < o->small_node)) {     \
            /* (a node this small on screen is bounded as one box: it holds */           \
            /* all its leaves, so its depths bound theirs)                   */           \
            node_box(b, level, n, lo, hi);                                                 \
            add_leaf_##SUFFIX(b, lo, hi, px0, px1, py0, py1);                              \
            return;                                                                        \
        }                                                                                  \
        {                                                                                  \
            /* the flagged children, from this node's child mask */                        \
            unsigned mask = o->flags[level][cell_index(o->dims[level], n[0], n[1], n[2])]; \
            while (mask) {                                                                 \
                const unsigned k = lowest_bit(mask);                                       \
                mask &= mask - 1u;                                                         \
                c[0] = 2 * n[0] + (k & 1u);                                                \
                c[1] = 2 * n[1] + (k >> 1 & 1u);                                           \
                c[2] = 2 * n[2] + (k >> 2);                                                \
                walk_##SUFFIX(b, level - 1, c);                                            \
            }                                                                              \
        }                                                                                  \
    }

#define LEAF_RECT_base(b, near, far, x0, x1, y0, y1)                                       \
    ((void)(b), (void)(near), (void)(far), (void)(x0), (void)(x1), (void)(y0), (void)(y1))
#define LEAF_RECT_avx2 leaf_rect_avx2
DEFINE_WALK(base, , leaf_row, 0)
#if OCC_AVX2
DEFINE_WALK(avx2, __attribute__((target("avx2"))), leaf_row_avx2, 1)
#endif
#if OCC_AVX512
#define LEAF_RECT_avx512 leaf_rect_avx512
DEFINE_WALK(avx512, OCC_AVX512_ATTR, leaf_row_avx2, 1)
#endif

void wcast__occupancy_bounds(const wcast__occupancy *o, const wcast_volume *volume,
                             const wcast__view *view, uint32_t isa, uint32_t x0, uint32_t y0,
                             uint32_t w, uint32_t h, double *t_in, double *t_out)
{
    bounds_walk b;
    uint32_t i, a, n[3];
    size_t k;
    for (k = 0; k < (size_t)w * h; k++) {
        t_in[k] = HUGE_VAL;
        t_out[k] = -HUGE_VAL;
    }
    if (!o->levels) return;
    memset(&b, 0, sizeof b);
    b.o = o;
    b.view = view;
    b.x0 = x0;
    b.y0 = y0;
    b.w = w;
    b.h = h;
    b.t_in = t_in;
    b.t_out = t_out;
    b.avx2 = OCC_AVX2 && isa >= 1;
    b.x_scale = 0.5 * view->width / view->half_width;
    b.x_offset = 0.5 * view->width - 0.5;
    b.y_scale = 0.5 * view->height / view->half_height;
    b.y_offset = 0.5 * view->height - 0.5;
    for (a = 0; a < 3; a++) {
        b.spacing[a] = volume->spacing[a];
        b.top[a] = (double)(volume->dims[a] - 1);
        /* (a direction component this small moves the ray by nothing over the
         * volume: treated as parallel, which is then exact enough) */
        b.inv_forward[a] = fabs(view->forward[a]) > 1e-100 ? 1.0 / view->forward[a] : 0.0;
        b.slope[a] = -view->right[a] * b.inv_forward[a];
        b.abs_right[a] = fabs(view->right[a]);
        /* sy falls by 2 half_height / height per row; o = ... + sy up */
        b.row_step[a] = 2.0 * view->half_height / view->height * view->up[a] * b.inv_forward[a];
        b.abs_up[a] = fabs(view->up[a]);
        b.centre_x += view->plane_centre[a] * view->right[a];
        b.centre_y += view->plane_centre[a] * view->up[a];
    }
    for (i = 0; i < o->levels; i++) {
        double hx = RECT_APRON, hy = RECT_APRON;
        b.rect_x0[i] = b.x_offset - b.centre_x * b.x_scale;
        b.rect_y0[i] = b.y_offset + b.centre_y * b.y_scale;
        for (a = 0; a < 3; a++) {
            const double size = (double)(2u * LEAF_BLOCKS) * (double)((uint64_t)1 << i) *
                                volume->spacing[a];
            const double half = 0.5 * size + BOX_MARGIN * volume->spacing[a];
            b.rect_dx[i][a] = size * view->right[a] * b.x_scale;
            b.rect_dy[i][a] = -size * view->up[a] * b.y_scale;
            b.rect_x0[i] += 0.5 * b.rect_dx[i][a];
            b.rect_y0[i] += 0.5 * b.rect_dy[i][a];
            hx += half * b.abs_right[a] * b.x_scale;
            hy += half * b.abs_up[a] * b.y_scale;
        }
        b.rect_hx[i] = hx;
        b.rect_hy[i] = hy;
    }
    b.oblique = b.inv_forward[0] != 0.0 && b.inv_forward[1] != 0.0 && b.inv_forward[2] != 0.0;
    /* The origins as ray_setup forms them (the rounding differs by far less
     * than the margin): plane_centre + sx right + sy up. */
    for (i = 0; i < w; i++)
        b.sx[i] = (2.0 * ((double)(x0 + i) + 0.5) / view->width - 1.0) * view->half_width;
    for (i = 0; i < h; i++) {
        double sy = (1.0 - 2.0 * ((double)(y0 + i) + 0.5) / view->height) * view->half_height;
        for (a = 0; a < 3; a++) b.row_origin[i][a] = view->plane_centre[a] + sy * view->up[a];
    }
    {
        uint32_t top = o->levels - 1;
        for (n[2] = 0; n[2] < o->dims[top][2]; n[2]++)
            for (n[1] = 0; n[1] < o->dims[top][1]; n[1]++)
                for (n[0] = 0; n[0] < o->dims[top][0]; n[0]++) {
                    if (!o->flags[top][cell_index(o->dims[top], n[0], n[1], n[2])]) continue;
#if OCC_AVX512
                    if (isa >= 2) {
                        walk_avx512(&b, top, n);
                        continue;
                    }
#endif
#if OCC_AVX2
                    if (b.avx2) {
                        walk_avx2(&b, top, n);
                        continue;
                    }
#endif
                    walk_base(&b, top, n);
                }
    }
}

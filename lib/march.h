/*
 * march.h -- what the ray marches share: the march context, rays in and
 * out, the trilinear and shading helpers (macros per sample type), and
 * the instruction sets the loops are compiled for. lib/caster.c sets rays
 * up and picks a loop from the tables declared at the end; lib/march.c
 * holds the scalar loops, lib/packet.h the packets of eight rays, which
 * lib/packet_<isa>.c compile once per instruction set (separate files, so
 * that builds compile them in parallel).
 */
#ifndef WCAST_MARCH_H
#define WCAST_MARCH_H

#include "internal.h"

#include <math.h>
#include <string.h>

/* On x86 with GCC or Clang the loops are compiled twice: for the baseline
 * and for AVX2 (VEX encoding: three-operand forms, fewer register copies;
 * about 14 % faster on the uniform loop), picked at run time. Neither uses
 * FMA (ISO C mode does not contract), so both give the same bits. */
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__)) && !defined(WCAST_NO_AVX2)
#define WCAST__AVX2 1
#define WCAST__AVX2_ATTR __attribute__((target("avx2")))
#else
#define WCAST__AVX2 0
#endif
/* The packet loops (lib/packet.h) are compiled a third time for CPUs with
 * AVX-512 (VL, BW, DQ): still eight lanes of 256 bits and the same
 * operations, but with 32 vector registers instead of 16 the compiler
 * keeps the loop's state out of the stack (neghip 512x512: 3-5 % faster).
 * renderer.isa 2. */
#if WCAST__AVX2 && !defined(WCAST_NO_AVX512) && (defined(__clang__) || __GNUC__ >= 7)
#define WCAST__AVX512 1
#define WCAST__AVX512_ATTR __attribute__((target("avx2,avx512f,avx512vl,avx512bw,avx512dq")))
#else
#define WCAST__AVX512 0
#endif

#if WCAST__AVX2
#include <immintrin.h>
#endif

/* Unrolls the short fixed loops of the packet code (axes, corner rows),
 * so their vectors stay in registers: -O2 leaves them as loops over
 * arrays on the stack (neghip 512x512: 5-9 % of a frame). */
#if defined(__clang__)
#define WCAST__UNROLL _Pragma("unroll")
#elif defined(__GNUC__) && __GNUC__ >= 8
#define WCAST__UNROLL _Pragma("GCC unroll 8")
#else
#define WCAST__UNROLL
#endif

/* Shading constants: ambient, diffuse, specular weights; the specular
 * exponent is 2^SPECULAR_SQUARINGS (32), by repeated squaring. */
#define SHADE_AMBIENT 0.25f
#define SHADE_DIFFUSE 0.65f
#define SHADE_SPECULAR 0.35f
#define SPECULAR_SQUARINGS 5
/* Below this squared cosine the specular term (at most 2^-64) is dropped:
 * squaring further would make subnormal floats, and each vector operation
 * with one costs a microcode assist of about a hundred cycles (neghip shaded
 * 150x150 with skipping: 18 % of the frame). */
#define SPECULAR_FLOOR 0.0625f

/* ---- the ray march --------------------------------------------------------- */

/* What every ray of a tile shares, gathered once. */
typedef struct march_ctx {
    const void *voxels;
    const wcast_index *index;
    const float *tables;        /* entry e, level l at tables + l * level_stride + 4 * e */
    const uint8_t *level_cap;
    const uint8_t *block_empty;
    const uint32_t *gradients;  /* shading 2, uint8: gradients.c's words per voxel, else NULL */
    size_t level_stride;        /* floats per level's table: 4 * entries */
    size_t stride_y, stride_z;  /* voxels between rows and slices */
    size_t next_x, next_y, next_z; /* offsets of the +1 neighbour (0 on a 1-voxel axis) */
    size_t block_dx, block_dy;  /* blocks along x and y */
    float pmax[3];              /* dims - 1: the box of voxel centres (shading clamps to it) */
    int32_t cell_max[3];        /* last trilinear cell per axis */
    float value_scale, value_offset, entry_top;
    /* the table entries outside [visible_first, visible_last] are 0 in every
     * channel and level: a sample there adds nothing */
    int32_t visible_first, visible_last;
    float stop_transmittance;   /* early termination: stop at or below this */
    float gradient_scale[3];    /* 1 / (2 * spacing): voxel differences to world gradient */
    uint32_t inner_cells[3];    /* dims - 3 (or 0): cells c with 1 <= c <= dims - 3, whose
                                   shading neighbours need no clamping, satisfy c - 1 < this */
    int shading;                /* the mode (adaptive, skip_empty) picks the loop */
    int skip_loop;              /* 1: the loops that look up blocks and jump empty ones */
    const float *byte_value;    /* byte_value[b] == (float)b */
    uint32_t level_max;         /* the renderer's cap on step levels */
    /* Every ray handed to the packet loops has the same step, jump_inv and
     * light (orthographic): they are loaded once per call, and rays entering
     * lanes bring only their base and count. */
    int shared_direction;
} march_ctx;

/* Positions along rays are fixed point: voxel coordinates times 2^32 in
 * int64, so grid point i is base + i*step exactly, however it is reached. */
#define FIXED_SHIFT 32
#define FIXED_ONE ((int64_t)1 << FIXED_SHIFT)
/* Integer samples (uint8, int16, uint16) interpolate along x with weights
 * of XWEIGHT_BITS bits, the position's fraction truncated: k0 (2^14 - w) +
 * k1 w is then an exact integer (below 2^24 for bytes, 2^30 for 16 bits),
 * which the packets get from one vpmaddwd per row instead of two
 * conversions and three float operations (neghip 512x512, one thread,
 * unshaded: the reference, skipping and D4 E = 10 each about 9 % faster;
 * the walnut's uint16 6-9 %). The scalar loop forms the same integer and
 * rounds it to float once. A value moves by at most its cell's x
 * difference / 2^14 (0.016 for bytes) against the float fraction. float32
 * samples interpolate with the float fraction. */
#define XWEIGHT_BITS 14
#define XWEIGHT_ONE (1u << XWEIGHT_BITS)
#define XWEIGHT_SHIFT (FIXED_SHIFT - XWEIGHT_BITS)
#define XWEIGHT_SCALE (1.0f / (float)XWEIGHT_ONE)

/* One ray: grid point i at fixed-point voxel coordinates base + i*step,
 * i < count; every point lies in the box of voxel centres (ray_setup). */
typedef struct ray_in {
    int64_t base[3], step[3];
    int64_t count;
    int64_t last[3];            /* grid point count - 1 (ray_fast_range) */
    double inv_step[3];         /* 1 / |step| (0 for step 0): empty-run ends */
    float jump_inv[3];          /* ray packets' empty jumps: points per voxel, shrunk */
    int64_t k0;                 /* grid point i is at depth (k0 + i) d (occupancy bounds) */
    float light[3];             /* world direction towards the eye */
} ray_in;

typedef struct ray_out {
    float rgb[3];               /* associated colour */
    float transmittance;        /* 1 - accumulated opacity */
    int64_t samples, skipped_empty, skipped_adaptive;
    int64_t beyond;             /* a ray that ran to its end: how many points past its
                                   last one its last step (2^L from a sample) went */
    uint64_t level_sum;
    int terminated;
} ray_out;

/* In the shape of maxss/minss; NaN becomes lo. */
static inline float clampf(float x, float lo, float hi)
{
    x = x > lo ? x : lo;
    return x < hi ? x : hi;
}

/* The trilinear cell of a float coordinate already clamped into the box
 * (for the shading's neighbour samples). */
static inline int32_t cell_of(const march_ctx *m, int axis, float p)
{
    int32_t v = (int32_t)p;
    return v < m->cell_max[axis] ? v : m->cell_max[axis];
}

/* Fixed-point coordinate of grid point i along one axis. */
static inline int64_t grid_coord(int64_t base, int64_t step, int64_t i)
{
    return base + i * step;
}

/* Trilinear interpolation of the cell at linear index c, one function per
 * sample type, reading the native samples. */
#define DEFINE_TRILINEAR(SUFFIX, TYPE)                                                     \
    static inline float trilinear_##SUFFIX(const TYPE *v, const march_ctx *m, size_t c,    \
                                           float fx, float fy, float fz)                   \
    {                                                                                      \
        size_t nx = m->next_x, ny = m->next_y, nz = m->next_z;                             \
        float c000 = (float)v[c], c100 = (float)v[c + nx];                                 \
        float c010 = (float)v[c + ny], c110 = (float)v[c + ny + nx];                       \
        float c001 = (float)v[c + nz], c101 = (float)v[c + nz + nx];                       \
        float c011 = (float)v[c + nz + ny], c111 = (float)v[c + nz + ny + nx];             \
        float gx = 1.0f - fx, gy = 1.0f - fy, gz = 1.0f - fz;                              \
        float x00 = c000 * gx + c100 * fx, x10 = c010 * gx + c110 * fx;                    \
        float x01 = c001 * gx + c101 * fx, x11 = c011 * gx + c111 * fx;                    \
        return (x00 * gy + x10 * fy) * gz + (x01 * gy + x11 * fy) * fz;                    \
    }                                                                                      \
    /* The interpolated value at any point (clamped into the box). */                      \
    static inline float value_at_##SUFFIX(const TYPE *v, const march_ctx *m, float px,     \
                                          float py, float pz)                              \
    {                                                                                      \
        int32_t cx, cy, cz;                                                                \
        px = clampf(px, 0.0f, m->pmax[0]);                                                 \
        py = clampf(py, 0.0f, m->pmax[1]);                                                 \
        pz = clampf(pz, 0.0f, m->pmax[2]);                                                 \
        cx = cell_of(m, 0, px);                                                            \
        cy = cell_of(m, 1, py);                                                            \
        cz = cell_of(m, 2, pz);                                                            \
        return trilinear_##SUFFIX(v, m, (size_t)cx + m->stride_y * (size_t)cy +            \
                                            m->stride_z * (size_t)cz,                      \
                                  px - (float)cx, py - (float)cy, pz - (float)cz);         \
    }

/* Shaded colour = associated colour * scale + add (returned by value, so
 * the loop's colour stays in registers). */
typedef struct shade_terms {
    float scale, add;
} shade_terms;

/* Ambient + two-sided diffuse + specular (half vector = light = view
 * direction) for the world gradient g. */
static inline shade_terms headlight(const ray_in *ray, float gx, float gy, float gz, float alpha)
{
    float g2 = gx * gx + gy * gy + gz * gz, diffuse = 1.0f, specular = 0.0f;
    shade_terms t;
    int q;
    if (g2 > 0.0f) {
        /* From the squared cosine: the specular power needs no square root
         * and one squaring fewer, and the diffuse root runs beside it (a
         * shorter dependency chain in the packets: shaded frames 3 % faster). */
        float dot = gx * ray->light[0] + gy * ray->light[1] + gz * ray->light[2];
        float cos2 = clampf(dot * dot / g2, 0.0f, 1.0f);
        diffuse = sqrtf(cos2);
        if (cos2 > SPECULAR_FLOOR) {
            specular = cos2;
            for (q = 1; q < SPECULAR_SQUARINGS; q++) specular *= specular;
        }
    }
    t.scale = SHADE_AMBIENT + SHADE_DIFFUSE * diffuse;
    t.add = SHADE_SPECULAR * specular * alpha;
    return t;
}

/* Headlight shading of a visible sample: the gradient is the central
 * difference of the interpolated field one voxel either side,
 * (T(p + e_a) - T(p - e_a)) / (2 spacing_a). In a cell with a full voxel
 * of neighbours on every side (the usual case) the two points lie in the
 * neighbouring cells at the same fractions, and by linearity their
 * difference is the bilinear interpolation, over the other two axes, of
 * (1 - f) (v[+1] - v[-1]) + f (v[+2] - v[0]) along the axis: no clamping,
 * a third of the arithmetic of six interpolations. Elsewhere the points
 * are clamped into the box and interpolated one by one. */
#define DEFINE_SHADE(ISA, ATTR, SUFFIX, TYPE)                                              \
    ATTR static shade_terms shade_clamped_##ISA##_##SUFFIX(const TYPE *v, const march_ctx *m, \
                                              const ray_in *ray, float px, float py,       \
                                              float pz, float alpha)                       \
    {                                                                                      \
        float gx = (value_at_##SUFFIX(v, m, px + 1.0f, py, pz) -                           \
                    value_at_##SUFFIX(v, m, px - 1.0f, py, pz)) * m->gradient_scale[0];    \
        float gy = (value_at_##SUFFIX(v, m, px, py + 1.0f, pz) -                           \
                    value_at_##SUFFIX(v, m, px, py - 1.0f, pz)) * m->gradient_scale[1];    \
        float gz = (value_at_##SUFFIX(v, m, px, py, pz + 1.0f) -                           \
                    value_at_##SUFFIX(v, m, px, py, pz - 1.0f)) * m->gradient_scale[2];    \
        return headlight(ray, gx, gy, gz, alpha);                                          \
    }                                                                                      \
    ATTR static shade_terms shade_##ISA##_##SUFFIX(const TYPE *v, const march_ctx *m,      \
                                                   const ray_in *ray,                      \
                                      size_t cell, int32_t cx, int32_t cy, int32_t cz,     \
                                      float fx, float fy, float fz, const float k[8],      \
                                      float alpha)                                         \
    {                                                                                      \
        if ((uint32_t)(cx - 1) < m->inner_cells[0] && (uint32_t)(cy - 1) < m->inner_cells[1] && \
            (uint32_t)(cz - 1) < m->inner_cells[2]) {                                      \
            /* k: the cell's corners, x + 2y + 4z, already read by the sample. */         \
            const float *byte_value = m->byte_value;                                       \
            const TYPE *c = v + cell;                                                      \
            const ptrdiff_t sy = (ptrdiff_t)m->stride_y, sz = (ptrdiff_t)m->stride_z;      \
            const float ux = 1.0f - fx, uy = 1.0f - fy, uz = 1.0f - fz;                    \
            float d0, d1, d2, d3, gx, gy, gz;                                              \
            (void)byte_value;                                                              \
            /* along x at the corners (y, z) = 00, 10, 01, 11 */                           \
            d0 = ux * (k[1] - TO_FLOAT_##SUFFIX(c[-1])) + fx * (TO_FLOAT_##SUFFIX(c[2]) - k[0]); \
            d1 = ux * (k[3] - TO_FLOAT_##SUFFIX(c[sy - 1])) +                              \
                 fx * (TO_FLOAT_##SUFFIX(c[sy + 2]) - k[2]);                               \
            d2 = ux * (k[5] - TO_FLOAT_##SUFFIX(c[sz - 1])) +                              \
                 fx * (TO_FLOAT_##SUFFIX(c[sz + 2]) - k[4]);                               \
            d3 = ux * (k[7] - TO_FLOAT_##SUFFIX(c[sz + sy - 1])) +                         \
                 fx * (TO_FLOAT_##SUFFIX(c[sz + sy + 2]) - k[6]);                          \
            gx = (d0 * uy + d1 * fy) * uz + (d2 * uy + d3 * fy) * fz;                      \
            /* along y at the corners (x, z) = 00, 10, 01, 11 */                           \
            d0 = uy * (k[2] - TO_FLOAT_##SUFFIX(c[-sy])) +                                 \
                 fy * (TO_FLOAT_##SUFFIX(c[2 * sy]) - k[0]);                               \
            d1 = uy * (k[3] - TO_FLOAT_##SUFFIX(c[1 - sy])) +                              \
                 fy * (TO_FLOAT_##SUFFIX(c[1 + 2 * sy]) - k[1]);                           \
            d2 = uy * (k[6] - TO_FLOAT_##SUFFIX(c[sz - sy])) +                             \
                 fy * (TO_FLOAT_##SUFFIX(c[sz + 2 * sy]) - k[4]);                          \
            d3 = uy * (k[7] - TO_FLOAT_##SUFFIX(c[sz + 1 - sy])) +                         \
                 fy * (TO_FLOAT_##SUFFIX(c[sz + 1 + 2 * sy]) - k[5]);                      \
            gy = (d0 * ux + d1 * fx) * uz + (d2 * ux + d3 * fx) * fz;                      \
            /* along z at the corners (x, y) = 00, 10, 01, 11 */                           \
            d0 = uz * (k[4] - TO_FLOAT_##SUFFIX(c[-sz])) +                                 \
                 fz * (TO_FLOAT_##SUFFIX(c[2 * sz]) - k[0]);                               \
            d1 = uz * (k[5] - TO_FLOAT_##SUFFIX(c[1 - sz])) +                              \
                 fz * (TO_FLOAT_##SUFFIX(c[1 + 2 * sz]) - k[1]);                           \
            d2 = uz * (k[6] - TO_FLOAT_##SUFFIX(c[sy - sz])) +                             \
                 fz * (TO_FLOAT_##SUFFIX(c[sy + 2 * sz]) - k[2]);                          \
            d3 = uz * (k[7] - TO_FLOAT_##SUFFIX(c[sy + 1 - sz])) +                         \
                 fz * (TO_FLOAT_##SUFFIX(c[sy + 1 + 2 * sz]) - k[3]);                      \
            gz = (d0 * ux + d1 * fx) * uy + (d2 * ux + d3 * fx) * fy;                      \
            return headlight(ray, gx * m->gradient_scale[0], gy * m->gradient_scale[1],    \
                             gz * m->gradient_scale[2], alpha);                            \
        }                                                                                  \
        return shade_clamped_##ISA##_##SUFFIX(v, m, ray, (float)cx + fx, (float)cy + fy,   \
                                      (float)cz + fz, alpha);                              \
    }

/* Which sample types take the 14-bit x weights (XWEIGHT_BITS). */
#define XWEIGHTS_u8 1
#define XWEIGHTS_i16 1
#define XWEIGHTS_u16 1
#define XWEIGHTS_f32 0
/* Sample to float in the loop: bytes through a 256-entry table (a load is
 * cheaper than an integer conversion), wider types by conversion. */
#define TO_FLOAT_u8(x) (byte_value[(x)])
#define TO_FLOAT_i16(x) ((void)byte_value, (float)(x))
#define TO_FLOAT_u16(x) ((void)byte_value, (float)(x))
#define TO_FLOAT_f32(x) ((void)byte_value, (x))

/* DEF(..., variant, adaptive, skip_empty, shading) for the eight variants,
 * numbered adaptive * 4 + skip_empty * 2 + shading (the tables' order). */
#define DEFINE_VARIANTS(DEF, ISA, ATTR, SUFFIX, TYPE)                                      \
    DEF(ISA, ATTR, SUFFIX, TYPE, 0, 0, 0, 0)                                               \
    DEF(ISA, ATTR, SUFFIX, TYPE, 1, 0, 0, 1)                                               \
    DEF(ISA, ATTR, SUFFIX, TYPE, 2, 0, 1, 0)                                               \
    DEF(ISA, ATTR, SUFFIX, TYPE, 3, 0, 1, 1)                                               \
    DEF(ISA, ATTR, SUFFIX, TYPE, 4, 1, 0, 0)                                               \
    DEF(ISA, ATTR, SUFFIX, TYPE, 5, 1, 0, 1)                                               \
    DEF(ISA, ATTR, SUFFIX, TYPE, 6, 1, 1, 0)                                               \
    DEF(ISA, ATTR, SUFFIX, TYPE, 7, 1, 1, 1)

typedef void (*march_fn)(const march_ctx *, const ray_in *, ray_out *, uint64_t *);
typedef void (*packet_fn)(const march_ctx *, const ray_in *, ray_out *, int, uint64_t *);

/* The scalar loops: [isa (0 baseline, 1 AVX2)][sample type - 1][variant] (lib/march.c). */
extern const march_fn wcast__march_table[1 + WCAST__AVX2][4][8];
#if WCAST__AVX2
/* The packets, [sample type - 1][variant], one table per instruction set
 * and form of the loads (lib/packet_<isa>.c). */
extern const packet_fn wcast__packet_avx2[4][8];
extern const packet_fn wcast__packet_avx2_loads[4][8];
#if WCAST__AVX512
extern const packet_fn wcast__packet_avx512[4][8];
extern const packet_fn wcast__packet_avx512_loads[4][8];
#endif
#endif

#endif

/*
 * march.c -- the scalar ray march: one ray at a time, one loop per sample
 * type and mode, compiled for the baseline and (on x86) for AVX2. They are
 * the only loops on CPUs without AVX2 and the reference the packets of
 * lib/packet.h are tested against.
 */
#include "march.h"

/* Empty-space skipping: block distances (see build_blocks) say that every
 * block within chessboard distance dist - 1 of the current one is empty;
 * the ray jumps to the last grid point inside that box of blocks. Exact
 * integer arithmetic: along an axis with step > 0 the cell stays at or
 * below the box's last cell hi while p + j*step < (hi+1) * 2^32; with step
 * < 0 it stays at or above its first cell lo while p + j*step >= lo * 2^32.
 * (The top block also holds coordinates up to the last voxel, where the
 * cell is clamped, and the bottom one starts at 0: no limit there.) The
 * quotient is estimated in double and corrected exactly. */
#if defined(__GNUC__)
#define WCAST__NOINLINE __attribute__((noinline))
#else
#define WCAST__NOINLINE
#endif

/* Kept out of line: inlined, its registers would crowd the sample loop's. */
static WCAST__NOINLINE int64_t empty_run_end(const march_ctx *m, const ray_in *ray,
                                    const double inv_step[3], int64_t i, const uint64_t p[3],
                                    const int32_t cell[3], int32_t dist)
{
    int64_t last = ray->count - 1;
    int axis;
    for (axis = 0; axis < 3; axis++) {
        int64_t step = ray->step[axis], num, abs_step, j;
        int32_t block = cell[axis] >> WCAST__BLOCK_SHIFT;
        double q;
        if (step > 0) {
            int32_t hi = (block + dist) * (int32_t)WCAST__BLOCK - 1;
            if (hi >= m->cell_max[axis]) continue;
            num = (int64_t)(((uint64_t)(hi + 1) << FIXED_SHIFT) - p[axis] - 1);
            abs_step = step;
        } else if (step < 0) {
            int32_t lo = (block - dist + 1) * (int32_t)WCAST__BLOCK;
            if (lo <= 0) continue;
            num = (int64_t)(p[axis] - ((uint64_t)lo << FIXED_SHIFT));
            abs_step = -step;
        } else {
            continue;
        }
        q = (double)num * inv_step[axis];
        if (q >= (double)(last - i)) continue;
        /* |q - num/|step|| < 2^-26 here, so (int64)q is the exact quotient, one
         * above it (fixed by the test) or one below (a shorter jump: safe). */
        j = (int64_t)q;
        if (j * abs_step > num) j--;
        if (i + j < last) last = i + j;
    }
    return last;
}

/* The grid points [*first, *last] of the ray that need no cell clamping
 * (see MARCH_LOOP); an empty range when the ray runs inside a top face. */
static void ray_fast_range(const march_ctx *m, const ray_in *ray, int64_t *first, int64_t *last)
{
    int64_t n = ray->count, lo = 0, hi = n - 1;
    int a, inside_face = m->next_x == 0 || m->next_y == 0 || m->next_z == 0;
    /* Flags combined with & and |, not branches: they vary from ray to ray. */
    for (a = 0; a < 3; a++) {
        int64_t top = (int64_t)(m->cell_max[a] + 1) * FIXED_ONE, step = ray->step[a];
        int at_first = ray->base[a] == top, at_last = ray->last[a] == top;
        inside_face |= (step == 0) & at_first;
        lo = ((step < 0) & at_first) ? 1 : lo;
        hi = ((step > 0) & at_last) ? n - 2 : hi;
    }
    *first = inside_face ? n : lo;
    *last = inside_face ? n - 1 : hi;
}

/* The per-ray loop, one per sample type and mode. Per grid point: cell,
 * (empty block? jump the empty box), trilinear value, table entry, (level
 * from the index), table lookup, (shading), composite. Positions are
 * unsigned: every point lies in the box (coordinates >= 0), so adding a
 * negative step modulo 2^64 is exact and 2^L steps are shifts.
 *
 * A cell is clamped only for points on a box face at the top voxel plane
 * (where the fraction becomes 1 in the last cell). Coordinates are
 * monotonic along a ray, so only its first or last point can lie there,
 * unless the ray runs inside such a face: the loop body comes in two
 * versions, MARCH_LOOP(..., 1, ...) with clamping for those points and
 * MARCH_LOOP(..., 0, ...) without for the rest, which then needs no
 * per-axis limits and reads the +1 neighbours at constant offsets (every
 * axis has >= 2 voxels there). Both compute identical values. */
#define MARCH_LOOP(ISA, SUFFIX, TYPE, ADAPTIVE, SKIP_EMPTY, SHADING, CLAMP, LAST)         \
    while (i <= (LAST)) {                                                                  \
        /* (px, py, pz) == grid_coord(i) exactly, inside the box. */                     \
        int32_t vx = (int32_t)(px >> FIXED_SHIFT), vy = (int32_t)(py >> FIXED_SHIFT);      \
        int32_t vz = (int32_t)(pz >> FIXED_SHIFT);                                         \
        int32_t cx = CLAMP ? (vx < m->cell_max[0] ? vx : m->cell_max[0]) : vx;             \
        int32_t cy = CLAMP ? (vy < m->cell_max[1] ? vy : m->cell_max[1]) : vy;             \
        int32_t cz = CLAMP ? (vz < m->cell_max[2] ? vz : m->cell_max[2]) : vz;             \
        const size_t nx = CLAMP ? m->next_x : 1u, ny = CLAMP ? m->next_y : sy;             \
        const size_t nz = CLAMP ? m->next_z : sz;                                          \
        float fx, fy, fz, value, r, g, b, alpha, k0, k1, k2, k3, k4, k5, k6, k7;           \
        const float *entry;                                                                \
        size_t cell;                                                                       \
        int32_t e;                                                                         \
        uint32_t block_steps = 1;                                                          \
        uint32_t level = 0;                                                                \
        if (SKIP_EMPTY) {                                                                  \
            uint32_t code = block_map[(size_t)(cx >> WCAST__BLOCK_SHIFT) +                 \
                                      block_dx * ((size_t)(cy >> WCAST__BLOCK_SHIFT) +     \
                                                  block_dy * (size_t)(cz >> WCAST__BLOCK_SHIFT))]; \
            int32_t dist = (int32_t)(code & WCAST__BLOCK_DIST_MASK);                       \
            block_steps = code & (WCAST__BLOCK_STEPS | WCAST__BLOCK_LEVEL_MASK);           \
            if (dist == 1) {                                                               \
                /* Next to an occupied block the empty box is one block: stepping */      \
                /* its few points costs less than computing where it ends.         */      \
                skip_e++;                                                                  \
                i++;                                                                       \
                px += dx;                                                                  \
                py += dy;                                                                  \
                pz += dz;                                                                  \
                continue;                                                                  \
            }                                                                              \
            if (dist) {                                                                    \
                uint64_t p[3];                                                             \
                int32_t cells[3];                                                          \
                int64_t end;                                                               \
                p[0] = px;                                                                 \
                p[1] = py;                                                                 \
                p[2] = pz;                                                                 \
                cells[0] = cx;                                                             \
                cells[1] = cy;                                                             \
                cells[2] = cz;                                                             \
                end = empty_run_end(m, ray, ray->inv_step, i, p, cells, dist);             \
                skip_e += end - i + 1;                                                     \
                i = end + 1;                                                               \
                px = (uint64_t)grid_coord(bx, (int64_t)dx, i);                             \
                py = (uint64_t)grid_coord(by, (int64_t)dy, i);                             \
                pz = (uint64_t)grid_coord(bz, (int64_t)dz, i);                             \
                continue;                                                                  \
            }                                                                              \
        }                                                                                  \
        if (CLAMP) {                                                                       \
            fx = (float)(int64_t)(px - ((uint64_t)cx << FIXED_SHIFT)) * fraction_scale;    \
            fy = (float)(int64_t)(py - ((uint64_t)cy << FIXED_SHIFT)) * fraction_scale;    \
            fz = (float)(int64_t)(pz - ((uint64_t)cz << FIXED_SHIFT)) * fraction_scale;    \
        } else {                                                                           \
            fx = (float)(uint32_t)px * fraction_scale;                                     \
            fy = (float)(uint32_t)py * fraction_scale;                                     \
            fz = (float)(uint32_t)pz * fraction_scale;                                     \
        }                                                                                  \
        cell = (size_t)cx + sy * (size_t)cy + sz * (size_t)cz;                             \
        if (ADAPTIVE) {                                                                    \
            /* The voxel's level (without clamping the voxel is the cell's corner), */     \
            /* unless the block map says every level around is 0.                   */     \
            if (!SKIP_EMPTY || block_steps) {                                              \
                size_t v = CLAMP ? (size_t)vx + sy * (size_t)vy + sz * (size_t)vz : cell;  \
                level = (uint32_t)(packed[v >> 1] >> ((v & 1u) << 2)) & 15u;               \
                level = level < level_max ? level : level_max;                             \
            }                                                                              \
            ray_levels[level]++;                                                           \
        }                                                                                  \
        {                                                                                  \
            const TYPE *c = vox + cell;                                                    \
            float gx = 1.0f - fx, gy = 1.0f - fy, gz = 1.0f - fz;                          \
            float x00, x10, x01, x11;                                                      \
            k0 = TO_FLOAT_##SUFFIX(c[0]);                                                  \
            k1 = TO_FLOAT_##SUFFIX(c[nx]);                                                 \
            k2 = TO_FLOAT_##SUFFIX(c[ny]);                                                 \
            k3 = TO_FLOAT_##SUFFIX(c[ny + nx]);                                            \
            k4 = TO_FLOAT_##SUFFIX(c[nz]);                                                 \
            k5 = TO_FLOAT_##SUFFIX(c[nz + nx]);                                            \
            k6 = TO_FLOAT_##SUFFIX(c[nz + ny]);                                            \
            k7 = TO_FLOAT_##SUFFIX(c[nz + ny + nx]);                                       \
            if (XWEIGHTS_##SUFFIX) {                                                       \
                /* integer x sums, rounded once (px - cx 2^32 reaches 2^32 only */        \
                /* on a top face, clamped)                                       */        \
                const int32_t w = (int32_t)(CLAMP ? (uint32_t)((px - ((uint64_t)cx << FIXED_SHIFT)) >> XWEIGHT_SHIFT) \
                                                  : (uint32_t)px >> XWEIGHT_SHIFT);        \
                const int32_t u = (int32_t)XWEIGHT_ONE - w;                                \
                x00 = (float)((int32_t)c[0] * u + (int32_t)c[nx] * w);                     \
                x10 = (float)((int32_t)c[ny] * u + (int32_t)c[ny + nx] * w);               \
                x01 = (float)((int32_t)c[nz] * u + (int32_t)c[nz + nx] * w);               \
                x11 = (float)((int32_t)c[nz + ny] * u + (int32_t)c[nz + ny + nx] * w);     \
            } else {                                                                       \
                x00 = k0 * gx + k1 * fx;                                                   \
                x10 = k2 * gx + k3 * fx;                                                   \
                x01 = k4 * gx + k5 * fx;                                                   \
                x11 = k6 * gx + k7 * fx;                                                   \
            }                                                                              \
            value = (x00 * gy + x10 * fy) * gz + (x01 * gy + x11 * fy) * fz;               \
            if (XWEIGHTS_##SUFFIX) value *= XWEIGHT_SCALE;                                 \
        }                                                                                  \
        /* Nearest entry: truncate, then clamp as integers (the same entry as     */    \
        /* clamping the float first, NaN included, and no float compare branch).  */    \
        e = (int32_t)(value * value_scale + value_offset);                                 \
        e = e > 0 ? e : 0;                                                                 \
        e = e < entry_last ? e : entry_last;                                               \
        entry = tables + level_stride * level + 4u * (uint32_t)e;                          \
        r = entry[0];                                                                      \
        g = entry[1];                                                                      \
        b = entry[2];                                                                      \
        alpha = entry[3];                                                                  \
        if (SHADING && alpha > 0.0f) {                                                     \
            float k[8];                                                                    \
            shade_terms t;                                                                 \
            k[0] = k0;                                                                     \
            k[1] = k1;                                                                     \
            k[2] = k2;                                                                     \
            k[3] = k3;                                                                     \
            k[4] = k4;                                                                     \
            k[5] = k5;                                                                     \
            k[6] = k6;                                                                     \
            k[7] = k7;                                                                     \
            t = shade_##ISA##_##SUFFIX(vox, m, ray, cell, cx, cy, cz, fx, fy, fz, k, alpha); \
            r = r * t.scale + t.add;                                                       \
            g = g * t.scale + t.add;                                                       \
            b = b * t.scale + t.add;                                                       \
        }                                                                                  \
        cr += tr * r;                                                                      \
        cg += tr * g;                                                                      \
        cb += tr * b;                                                                      \
        tr -= tr * alpha;                                                                  \
        if (tr <= stop) {                                                                  \
            terminated = 1;                                                                \
            goto done;                                                                     \
        }                                                                                  \
        /* A predicted branch, not a select: the next position then does not */          \
        /* wait for this sample's index read.                                */          \
        if (!ADAPTIVE || level == 0) {                                                     \
            i++;                                                                           \
            px += dx;                                                                      \
            py += dy;                                                                      \
            pz += dz;                                                                      \
        } else {                                                                           \
            i += (int64_t)1 << level;                                                      \
            px += dx << level;                                                             \
            py += dy << level;                                                             \
            pz += dz << level;                                                             \
        }                                                                                  \
    }

#define DEFINE_MARCH(ISA, ATTR, SUFFIX, TYPE, VARIANT, ADAPTIVE, SKIP_EMPTY, SHADING)     \
    ATTR static void march_##ISA##_##SUFFIX##_##VARIANT(const march_ctx *m, const ray_in *ray, \
                                           ray_out *out, uint64_t *per_level)              \
    {                                                                                      \
        const TYPE *vox = (const TYPE *)m->voxels;                                         \
        const float *byte_value = m->byte_value;                                           \
        const uint32_t level_max = m->level_max;                                           \
        const uint8_t *packed = ADAPTIVE ? m->index->packed : NULL;                        \
        const float *tables = m->tables;                                                   \
        const size_t level_stride = m->level_stride;                                       \
        const size_t sy = m->stride_y, sz = m->stride_z;                                   \
        const int64_t bx = ray->base[0], by = ray->base[1], bz = ray->base[2];             \
        const uint64_t dx = (uint64_t)ray->step[0], dy = (uint64_t)ray->step[1];           \
        const uint64_t dz = (uint64_t)ray->step[2];                                        \
        const float value_offset = m->value_offset, value_scale = m->value_scale;          \
        const int32_t entry_last = (int32_t)m->entry_top;                                  \
        const float stop = m->stop_transmittance;                                          \
        const float fraction_scale = 1.0f / (float)FIXED_ONE;                              \
        const uint8_t *block_map = m->block_empty;                                         \
        const size_t block_dx = m->block_dx, block_dy = m->block_dy;                       \
        float cr = 0.0f, cg = 0.0f, cb = 0.0f, tr = 1.0f;                                  \
        uint64_t px = (uint64_t)bx, py = (uint64_t)by, pz = (uint64_t)bz;                  \
        int64_t i = 0, n = ray->count, samples = 0, skip_e = 0, first_fast, last_fast;     \
        uint64_t level_sum = 0;                                                            \
        uint32_t ray_levels[WCAST_LEVEL_COUNT];                                            \
        int terminated = 0;                                                                \
        (void)packed;                                                                      \
        (void)byte_value;                                                                  \
        (void)level_max;                                                                   \
        (void)block_map;                                                                   \
        (void)block_dx;                                                                    \
        (void)block_dy;                                                                    \
        if (ADAPTIVE) memset(ray_levels, 0, sizeof ray_levels);                            \
        ray_fast_range(m, ray, &first_fast, &last_fast);                                   \
        MARCH_LOOP(ISA, SUFFIX, TYPE, ADAPTIVE, SKIP_EMPTY, SHADING, 1, first_fast - 1)    \
        MARCH_LOOP(ISA, SUFFIX, TYPE, ADAPTIVE, SKIP_EMPTY, SHADING, 0, last_fast)         \
        MARCH_LOOP(ISA, SUFFIX, TYPE, ADAPTIVE, SKIP_EMPTY, SHADING, 1, n - 1)             \
    done:                                                                                  \
        /* Grid points consumed: through the terminating sample, or all n. Without */     \
        /* the index every consumed point was sampled or skipped as empty.         */     \
        if (ADAPTIVE) {                                                                    \
            uint32_t l;                                                                    \
            for (l = 0; l < WCAST_LEVEL_COUNT; l++) {                                      \
                samples += ray_levels[l];                                                  \
                level_sum += (uint64_t)l * ray_levels[l];                                  \
                per_level[l] += ray_levels[l];                                             \
            }                                                                              \
        } else {                                                                           \
            samples = (terminated ? i + 1 : n) - skip_e;                                   \
            per_level[0] += (uint64_t)samples;                                             \
        }                                                                                  \
        out->rgb[0] = cr;                                                                  \
        out->rgb[1] = cg;                                                                  \
        out->rgb[2] = cb;                                                                  \
        out->transmittance = tr;                                                           \
        out->samples = samples;                                                            \
        out->skipped_empty = skip_e;                                                       \
        out->skipped_adaptive = (terminated ? i + 1 : n) - samples - skip_e;               \
        out->level_sum = level_sum;                                                        \
        out->terminated = terminated;                                                      \
        out->beyond = terminated ? 0 : i - n;                                              \
    }

/* Per type, one loop per mode (adaptive, skip_empty, shading), so a loop
 * carries no mode tests, and the unshaded ones no function call (which
 * would force the loop's floats out of registers). */
#define DEFINE_LOOPS(ISA, ATTR, SUFFIX, TYPE)                                              \
    DEFINE_SHADE(ISA, ATTR, SUFFIX, TYPE)                                                  \
    DEFINE_VARIANTS(DEFINE_MARCH, ISA, ATTR, SUFFIX, TYPE)

#define DEFINE_SAMPLE_TYPE(SUFFIX, TYPE)                                                   \
    DEFINE_TRILINEAR(SUFFIX, TYPE)                                                         \
    DEFINE_LOOPS(base, , SUFFIX, TYPE)

DEFINE_SAMPLE_TYPE(u8, uint8_t)
DEFINE_SAMPLE_TYPE(i16, int16_t)
DEFINE_SAMPLE_TYPE(u16, uint16_t)
DEFINE_SAMPLE_TYPE(f32, float)
#if WCAST__AVX2
DEFINE_LOOPS(avx2, WCAST__AVX2_ATTR, u8, uint8_t)
DEFINE_LOOPS(avx2, WCAST__AVX2_ATTR, i16, int16_t)
DEFINE_LOOPS(avx2, WCAST__AVX2_ATTR, u16, uint16_t)
DEFINE_LOOPS(avx2, WCAST__AVX2_ATTR, f32, float)
#endif

/* [isa][sample type - 1][adaptive * 4 + skip_empty * 2 + shading] */
#define MARCH_ROW(ISA, SUFFIX)                                                             \
    {march_##ISA##_##SUFFIX##_0, march_##ISA##_##SUFFIX##_1, march_##ISA##_##SUFFIX##_2,   \
     march_##ISA##_##SUFFIX##_3, march_##ISA##_##SUFFIX##_4, march_##ISA##_##SUFFIX##_5,   \
     march_##ISA##_##SUFFIX##_6, march_##ISA##_##SUFFIX##_7}
#define MARCH_ISA(ISA) {MARCH_ROW(ISA, u8), MARCH_ROW(ISA, i16), MARCH_ROW(ISA, u16), MARCH_ROW(ISA, f32)}
const march_fn wcast__march_table[1 + WCAST__AVX2][4][8] = {
    MARCH_ISA(base),
#if WCAST__AVX2
    MARCH_ISA(avx2),
#endif
};

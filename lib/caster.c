/*
 * caster.c -- the ray caster: renderer construction (transfer-function
 * tables, empty-block map) and wcast_render_tile, which marches one ray per
 * pixel through the volume on a fixed grid of step d, uniformly or with the
 * index volume's 2^L steps, compositing front to back.
 *
 * The sample grid of a ray is t_i = t0 + i*d, t0 the first multiple of d
 * at or after the ray enters the box of voxel centres. Grid point i sits at
 * voxel coordinates base + i*step in 32.32 fixed point: exact integers, so
 * a point has the same coordinates whether reached step by step, by a
 * 2^L step or by a jump over empty space. That is what makes empty-space
 * skipping provably lossless (a run of points is skipped only when all of
 * it lies in a box of empty blocks, computed exactly) and ADAPTIVE with
 * level 0 everywhere bit-identical to UNIFORM.
 *
 * Empty space: blocks of 2^3 cells, each holding its chessboard distance
 * to the nearest occupied block, so a ray jumps the whole empty box around
 * it; next to occupied blocks it steps point by point (cheaper than the
 * box's end). ADAPTIVE renderers also flag the occupied blocks whose
 * points may read a level > 0: elsewhere the index is not read, and with
 * no such block at all the uniform loop runs.
 *
 * Per-ray fixed cost: each tile row is first clipped to the columns whose
 * rays can reach the box (ortho_row_span, persp_row_span, conservative by
 * wide margins); the other pixels get the background without a ray. What
 * a frame's rays share (orthographic direction, step, divisions by powers
 * of two as products) is computed once per tile, by the same operations,
 * so every ray keeps its bits.
 *
 * Two implementations of the march, one reference for the other: the
 * scalar loops (lib/march.c; one ray at a time, the only ones without
 * AVX2) and, on AVX2 CPUs, packets of eight rays of a row, one per vector
 * lane, each lane on its own grid point (lib/packet.h, compiled per
 * instruction set by lib/packet_*.c). The packets repeat the scalar
 * operations lane by lane, so images and counters are the same bits
 * (test_caster compares them in every mode, type and view); they overlap
 * eight compositing chains and interpolate eight samples per instruction.
 * This file sets the rays up and hands them to one of the loops.
 */
#include "march.h"

#include <float.h>
#include <math.h>
#include <string.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* Longest ray, in grid points: keeps (float)i exact (2^24). */
#define MAX_RAY_POINTS (1ll << 24)

void wcast_render_options_init(wcast_render_options *opts)
{
    if (!opts) return;
    memset(opts, 0, sizeof *opts);
    opts->struct_size = (uint32_t)sizeof *opts;
    opts->mode = WCAST_MODE_UNIFORM;
    opts->step_voxels = 0.5f;
    /* 0 stands for the default, the smallest voxel spacing of the volume. */
    opts->opacity_unit_distance = 0.0f;
    opts->early_termination = 0.99f;
    opts->max_level = WCAST_MAX_LEVEL;
    opts->background[3] = 1.0f;
}

/* ---- construction ---------------------------------------------------------- */

static float min_spacing(const wcast_volume *v)
{
    float s = v->spacing[0];
    if (v->spacing[1] < s) s = v->spacing[1];
    if (v->spacing[2] < s) s = v->spacing[2];
    return s;
}

static wcast_status check_options(const wcast_volume *volume, const wcast_render_options *o,
                                  wcast_error *err)
{
    wcast_status st;
    int a;
    if (!wcast__struct_size_ok(o->struct_size, (uint32_t)sizeof *o))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_render_options.struct_size is %u, expected %u"
                           " (call wcast_render_options_init)",
                           (unsigned)o->struct_size, (unsigned)sizeof *o);
    if (o->mode != WCAST_MODE_UNIFORM && o->mode != WCAST_MODE_ADAPTIVE)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "render mode %u: expected UNIFORM (0) or ADAPTIVE (1)",
                           (unsigned)o->mode);
    if (!isfinite(o->step_voxels))
        return wcast__fail(err, WCAST_ERR_NOT_FINITE, "step_voxels is %g; it must be finite",
                           (double)o->step_voxels);
    if (!(o->step_voxels >= 1.0f / 64.0f && o->step_voxels <= 16.0f))
        return wcast__fail(err, WCAST_ERR_INVALID, "step_voxels %g is outside [1/64, 16]",
                           (double)o->step_voxels);
    if ((st = wcast__tf_validate(o->tf_points, o->tf_point_count, err)) != WCAST_OK) return st;
    if (!isfinite(o->opacity_unit_distance))
        return wcast__fail(err, WCAST_ERR_NOT_FINITE, "opacity_unit_distance is not finite");
    if (o->opacity_unit_distance < 0.0f)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "opacity_unit_distance %g must be > 0 (or 0 for the default)",
                           (double)o->opacity_unit_distance);
    if (!isfinite(o->early_termination))
        return wcast__fail(err, WCAST_ERR_NOT_FINITE, "early_termination is not finite");
    if (!(o->early_termination > 0.0f && o->early_termination <= 1.0f))
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "early_termination %g must be in (0, 1] (1 disables it)",
                           (double)o->early_termination);
    if (o->skip_empty > 2)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "skip_empty (%u) is 0 (off), 1 (on) or 2 (on, every gap jumped)",
                           (unsigned)o->skip_empty);
    if (o->shading > 2)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "shading (%u) is 0 (off), 1 (on) or 2 (on, gradients precomputed)",
                           (unsigned)o->shading);
    if (o->max_level > WCAST_MAX_LEVEL)
        return wcast__fail(err, WCAST_ERR_INVALID, "max_level %u exceeds %u",
                           (unsigned)o->max_level, (unsigned)WCAST_MAX_LEVEL);
    for (a = 0; a < 4; a++) {
        if (!isfinite(o->background[a]))
            return wcast__fail(err, WCAST_ERR_NOT_FINITE, "background[%d] is not finite", a);
        if (!(o->background[a] >= 0.0f && o->background[a] <= 1.0f))
            return wcast__fail(err, WCAST_ERR_INVALID, "background[%d] = %g is outside [0, 1]",
                               a, (double)o->background[a]);
    }
    {
        /* The longest ray must fit MAX_RAY_POINTS grid points. */
        double diag2 = 0.0, d = (double)o->step_voxels * min_spacing(volume);
        for (a = 0; a < 3; a++) {
            double e = (double)(volume->dims[a] - 1) * volume->spacing[a];
            diag2 += e * e;
        }
        if (sqrt(diag2) / d + 2.0 > (double)MAX_RAY_POINTS)
            return wcast__fail(err, WCAST_ERR_TOO_LARGE,
                               "a ray through the volume would take %.0f steps of %g voxels;"
                               " at most %lld are supported",
                               sqrt(diag2) / d, (double)o->step_voxels,
                               (long long)MAX_RAY_POINTS);
    }
    return WCAST_OK;
}

static wcast_status check_index(const wcast_volume *volume, const wcast_index *index,
                                const wcast_render_options *o, wcast_error *err)
{
    if (!index)
        return wcast__fail(err, WCAST_ERR_NULL, "ADAPTIVE rendering needs an index (got NULL)");
    if (index->dims[0] != volume->dims[0] || index->dims[1] != volume->dims[1] ||
        index->dims[2] != volume->dims[2])
        return wcast__fail(err, WCAST_ERR_MISMATCH,
                           "index dims %ux%ux%u differ from the volume's %ux%ux%u",
                           (unsigned)index->dims[0], (unsigned)index->dims[1],
                           (unsigned)index->dims[2], (unsigned)volume->dims[0],
                           (unsigned)volume->dims[1], (unsigned)volume->dims[2]);
    if (index->volume_fingerprint != volume->fingerprint)
        return wcast__fail(err, WCAST_ERR_MISMATCH,
                           "index was built for another volume (fingerprint %016llx,"
                           " volume %016llx)",
                           (unsigned long long)index->volume_fingerprint,
                           (unsigned long long)volume->fingerprint);
    if (index->guard && index->guard_step_voxels < o->step_voxels)
        return wcast__fail(err, WCAST_ERR_MISMATCH,
                           "index guard was built for steps up to %g voxels but the renderer"
                           " steps %g: long steps could leave the region certified smooth;"
                           " rebuild the index with guard_step_voxels >= step_voxels",
                           (double)index->guard_step_voxels, (double)o->step_voxels);
    return WCAST_OK;
}

/* The conservative table-entry range of data values in [lo, hi]: widened
 * by the float rounding of trilinear interpolation (a few ulps of the
 * largest magnitude) and of the entry formula (a few ulps of its terms),
 * and by two entries each side, so the empty test can only err towards
 * "not empty". */
static void entry_range(const wcast__tf_tables *t, double lo, double hi, double max_abs,
                        int64_t *first, int64_t *last)
{
    double margin = 32.0 * FLT_EPSILON * max_abs;
    double slack = 8.0 * FLT_EPSILON * (max_abs * fabs(t->value_scale) + fabs(t->value_offset));
    *first = (int64_t)floor((lo - margin) * t->value_scale + t->value_offset - slack) - 2;
    *last = (int64_t)floor((hi + margin) * t->value_scale + t->value_offset + slack) + 2;
}

/* One pass of the capped chessboard distance transform along one axis of
 * the block grid: d'(b) = min over b' on b's line within `cap` of
 * max(|b - b'|, d(b')), capped at `cap`. Three passes (x, y, z) give
 * min over occupied o of max |b - o| per axis, the chessboard distance
 * (max distributes over the min), capped; capping only lowers values,
 * which is safe. `line` holds one line's values (scratch). */
static void distance_pass(uint8_t *dist, const uint32_t dims[3], int axis, uint32_t cap,
                          uint8_t *line)
{
    size_t stride = axis == 0 ? 1 : axis == 1 ? dims[0] : (size_t)dims[0] * dims[1];
    uint32_t len = dims[axis], other0 = dims[axis == 0 ? 1 : 0], other1 = dims[axis == 2 ? 1 : 2];
    size_t s0 = axis == 0 ? dims[0] : 1;
    size_t s1 = axis == 2 ? dims[0] : (size_t)dims[0] * dims[1];
    uint32_t u, w, k;
    for (w = 0; w < other1; w++)
        for (u = 0; u < other0; u++) {
            uint8_t *p = dist + s0 * u + s1 * w;
            for (k = 0; k < len; k++) line[k] = p[stride * k];
            for (k = 0; k < len; k++) {
                uint32_t best = line[k], j, lo = k > cap ? k - cap : 0;
                uint32_t hi = len - 1 - k > cap ? k + cap : len - 1;
                for (j = lo; j <= hi && best > 0; j++) {
                    uint32_t gap = j > k ? j - k : k - j;
                    uint32_t v = line[j] > gap ? line[j] : gap;
                    if (v < best) best = v;
                }
                p[stride * k] = (uint8_t)best;
            }
        }
}

/* ADAPTIVE: marks the occupied blocks where a ray may step longer than d,
 * i.e. some voxel a point of the block's cells reads its level from has a
 * capped level > 0: the voxel at the point's cell corner, voxels 2b ..
 * 2b + 1 per axis, plus the last voxel for the block holding the last cell
 * (points on the volume's top face). If all those levels are one L <= 3,
 * the block holds L and the packets step by it without reading the index
 * (neghip E = 10: a third of the stepping blocks; the built-in 256^3: 99 %);
 * otherwise WCAST__BLOCK_STEPS. Elsewhere every level is 0. Returns how
 * many blocks it marked. */
static size_t mark_stepping_blocks(wcast_renderer *r)
{
    const wcast_index *ix = r->index;
    uint32_t b[3], a;
    size_t stepping = 0;
    for (b[2] = 0; b[2] < r->block_dims[2]; b[2]++)
        for (b[1] = 0; b[1] < r->block_dims[1]; b[1]++)
            for (b[0] = 0; b[0] < r->block_dims[0]; b[0]++) {
                uint8_t *code = &r->block_empty[b[0] + (size_t)r->block_dims[0] *
                                                           (b[1] + (size_t)r->block_dims[1] * b[2])];
                uint32_t lo[3], hi[3], x, y, z, low = 255, high = 0, mixed = 0;
                if (*code) continue;
                for (a = 0; a < 3; a++) {
                    uint32_t last_cell = ix->dims[a] > 1 ? ix->dims[a] - 2 : 0;
                    lo[a] = b[a] * WCAST__BLOCK;
                    hi[a] = lo[a] + WCAST__BLOCK - 1;
                    if (hi[a] >= last_cell) hi[a] = last_cell + 1;
                    if (hi[a] > ix->dims[a] - 1) hi[a] = ix->dims[a] - 1;
                }
                for (z = lo[2]; z <= hi[2] && !mixed; z++)
                    for (y = lo[1]; y <= hi[1] && !mixed; y++)
                        for (x = lo[0]; x <= hi[0] && !mixed; x++) {
                            uint32_t level = r->level_cap[wcast__index_level_at(
                                ix, x + (size_t)ix->dims[0] * (y + (size_t)ix->dims[1] * z))];
                            if (level < low) low = level;
                            if (level > high) high = level;
                            mixed = low != high;
                        }
                if (mixed || high > WCAST__BLOCK_LEVEL_MASK >> WCAST__BLOCK_LEVEL_SHIFT)
                    *code = (uint8_t)WCAST__BLOCK_STEPS;
                else
                    *code = (uint8_t)(high << WCAST__BLOCK_LEVEL_SHIFT);
                stepping += *code != 0;
            }
    return stepping;
}

/* Whether rays cut to the occupancy bounds should still jump the empty
 * blocks inside their span. A jump saves the points it passes, but the
 * packet loop that can jump looks up every point's block first, which
 * costs about a fifth of a plain turn; on the spans the bounds leave, only
 * a gap of many empty blocks pays for that. The share of empty blocks
 * between the first and last occupied block of each line of blocks along
 * x, y and z stands in for the share of empty points in the rays' spans.
 * One thread, 512x512, the loop that jumps against the one that does not
 * (Zen 1): neghip with the potential preset (share 0.16) 11 % slower,
 * with the VTK comparison's transfer function (0.17) 2 % slower, the
 * built-in 256^3 (0.09) 12 %, headmr (0.03) 13 %, nucleon (0) 11 %; the
 * walnut, uint16 (0.26), 5 % faster. */
#define WCAST__JUMPS_PAY_SHARE 0.2
static int jumps_pay(const wcast_renderer *r)
{
    const uint32_t *n = r->block_dims;
    uint64_t spanned = 0, empty = 0;
    uint32_t axis;
    for (axis = 0; axis < 3; axis++) {
        const uint32_t u = (axis + 1) % 3, w = (axis + 2) % 3;
        const size_t stride[3] = {1, n[0], (size_t)n[0] * n[1]};
        uint32_t q[3];
        for (q[w] = 0; q[w] < n[w]; q[w]++)
            for (q[u] = 0; q[u] < n[u]; q[u]++) {
                const uint8_t *line = r->block_empty + q[u] * stride[u] + q[w] * stride[w];
                uint32_t k, first = n[axis], last = 0, gaps = 0;
                for (k = 0; k < n[axis]; k++)
                    if (!(line[k * stride[axis]] & WCAST__BLOCK_DIST_MASK)) {
                        if (first == n[axis]) first = k;
                        else gaps += k - last - 1;
                        last = k;
                    }
                if (first == n[axis]) continue;
                spanned += last - first + 1;
                empty += gaps;
            }
    }
    return (double)empty >= WCAST__JUMPS_PAY_SHARE * (double)spanned && empty > 0;
}

/* Whether the map holds an empty block. */
static int any_block_empty(const wcast_renderer *r)
{
    const size_t blocks = (size_t)r->block_dims[0] * r->block_dims[1] * r->block_dims[2];
    size_t k;
    for (k = 0; k < blocks; k++)
        if (r->block_empty[k] & WCAST__BLOCK_DIST_MASK) return 1;
    return 0;
}

/* The empty-space map, and with an index its stepping blocks (*stepping:
 * how many). */
static wcast_status build_blocks(wcast_renderer *r, size_t *stepping, wcast_error *err)
{
    const wcast_volume *v = r->volume;
    size_t blocks;
    uint32_t b[3], a;
    double max_abs = fabs(v->min_value) > fabs(v->max_value) ? fabs(v->min_value)
                                                              : fabs(v->max_value);
    for (a = 0; a < 3; a++) {
        uint32_t cells = v->dims[a] > 1 ? v->dims[a] - 1 : 1;
        r->block_dims[a] = (cells + WCAST__BLOCK - 1) / WCAST__BLOCK;
    }
    if (!wcast__mul3_size(r->block_dims[0], r->block_dims[1], r->block_dims[2], &blocks))
        return wcast__fail(err, WCAST_ERR_OVERFLOW, "empty-block map size overflows");
    /* + 3: ray packets read a block's code as a 32-bit word. */
    r->block_empty = (uint8_t *)wcast__calloc(&r->alloc, blocks + 3, 1);
    if (!r->block_empty)
        return wcast__fail(err, WCAST_ERR_NO_MEMORY,
                           "out of memory for %zu empty-space blocks", blocks);
    for (b[2] = 0; b[2] < r->block_dims[2]; b[2]++)
        for (b[1] = 0; b[1] < r->block_dims[1]; b[1]++)
            for (b[0] = 0; b[0] < r->block_dims[0]; b[0]++) {
                /* Cells 8b..8b+7 read voxels 8b..8b+8: a one-voxel apron. */
                uint32_t lo[3], hi[3];
                double mn = HUGE_VAL, mx = -HUGE_VAL;
                int64_t first, last;
                for (a = 0; a < 3; a++) {
                    lo[a] = b[a] * WCAST__BLOCK;
                    hi[a] = lo[a] + WCAST__BLOCK;
                    if (hi[a] > v->dims[a] - 1) hi[a] = v->dims[a] - 1;
                }
                wcast__volume_box_range(v, lo, hi, &mn, &mx);
                entry_range(&r->tf, mn, mx, max_abs, &first, &last);
                /* Empty: "infinitely" far from an occupied block, before the transform. */
                r->block_empty[b[0] + (size_t)r->block_dims[0] *
                                          (b[1] + (size_t)r->block_dims[1] * b[2])] =
                    (uint8_t)(wcast__tf_range_visible(&r->tf, first, last) ? 0
                                                                           : WCAST__BLOCK_DIST_CAP);
            }
    {
        uint32_t longest = r->block_dims[0];
        uint8_t *line;
        for (a = 1; a < 3; a++)
            if (r->block_dims[a] > longest) longest = r->block_dims[a];
        line = (uint8_t *)wcast__malloc(&r->alloc, longest);
        if (!line)
            return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the block distances");
        for (a = 0; a < 3; a++)
            distance_pass(r->block_empty, r->block_dims, (int)a, WCAST__BLOCK_DIST_CAP, line);
        wcast__free(&r->alloc, line);
    }
    r->jump_empty = r->skip_empty == 2 || jumps_pay(r);
    *stepping = r->index ? mark_stepping_blocks(r) : 0;
    return WCAST_OK;
}

void wcast_renderer_destroy(wcast_renderer *renderer)
{
    wcast__alloc alloc;
    if (!renderer) return;
    alloc = renderer->alloc;
    wcast__pool_destroy(&alloc, renderer->pool);
    wcast__tf_tables_free(&alloc, &renderer->tf);
    wcast__free(&alloc, renderer->block_empty);
    wcast__free(&alloc, renderer->gradients);
    wcast__free(&alloc, renderer->stepping_blocks);
    wcast__occupancy_free(&alloc, &renderer->occupancy);
    wcast__free(&alloc, renderer->tf_points);
    wcast__free(&alloc, renderer);
}

wcast_status wcast_renderer_create(const wcast_volume *volume, const wcast_index *index,
                                   const wcast_render_options *opts, wcast_renderer **out,
                                   wcast_error *err)
{
    wcast__alloc alloc;
    wcast_renderer *r;
    wcast_status st;
    uint32_t l, levels;
    size_t tf_bytes, stepping = 0; /* blocks that can step (build_blocks) */

    if (!out) return wcast__fail(err, WCAST_ERR_NULL, "wcast_renderer_create: out is NULL");
    *out = NULL;
    if (!volume || !opts)
        return wcast__fail(err, WCAST_ERR_NULL, "wcast_renderer_create: %s is NULL",
                           volume ? "opts" : "volume");
    if ((st = check_options(volume, opts, err)) != WCAST_OK) return st;
    if (opts->mode == WCAST_MODE_ADAPTIVE &&
        (st = check_index(volume, index, opts, err)) != WCAST_OK)
        return st;
    if ((st = wcast__alloc_from(&alloc, opts->allocator, err)) != WCAST_OK) return st;

    r = (wcast_renderer *)wcast__calloc(&alloc, 1, sizeof *r);
    if (!r) return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the renderer");
    r->alloc = alloc;
    r->volume = volume;
    r->mode = opts->mode;
    r->index = opts->mode == WCAST_MODE_ADAPTIVE ? index : NULL;
    r->shading = opts->shading;
    r->skip_empty = opts->skip_empty;
    r->max_level = 0;
    if (r->index)
        r->max_level = opts->max_level < index->max_level ? opts->max_level : index->max_level;
    for (l = 0; l < WCAST_LEVEL_COUNT; l++)
        r->level_cap[l] = (uint8_t)(l < r->max_level ? l : r->max_level);
    for (l = 0; l < 256; l++) r->byte_value[l] = (float)l;
    r->step_voxels = opts->step_voxels;
    r->base_step = (double)opts->step_voxels * min_spacing(volume);
    r->opacity_unit_distance =
        opts->opacity_unit_distance > 0.0f ? opts->opacity_unit_distance : min_spacing(volume);
    r->early_termination = opts->early_termination;
    memcpy(r->background, opts->background, sizeof r->background);

    r->tf_point_count = opts->tf_point_count;
    tf_bytes = (size_t)opts->tf_point_count * sizeof *r->tf_points;
    r->tf_points = (wcast_tf_point *)wcast__malloc(&alloc, tf_bytes);
    if (!r->tf_points) {
        wcast_renderer_destroy(r);
        return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the transfer function");
    }
    memcpy(r->tf_points, opts->tf_points, tf_bytes);
    r->pool = wcast__pool_create(&alloc);
    if (!r->pool) {
        wcast_renderer_destroy(r);
        return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the render threads' pool");
    }

    levels = r->max_level + 1;
    st = wcast__tf_tables_build(r->tf_points, r->tf_point_count, volume->min_value,
                                volume->max_value, r->base_step, r->opacity_unit_distance,
                                levels, &alloc, &r->tf, err);
    if (st == WCAST_OK && r->skip_empty) st = build_blocks(r, &stepping, err);
    if (st == WCAST_OK && r->skip_empty)
        st = wcast__occupancy_build(&r->occupancy, r->block_empty, r->block_dims, &alloc, err);
    r->use_bounds = 1;
    r->adaptive_loop = r->mode == WCAST_MODE_ADAPTIVE;
    r->isa = wcast__caster_best_isa();
    r->lane_loads = wcast__caster_lane_loads();
    /* (only the packet loops read them: not kept on CPUs without AVX2) */
    if (st == WCAST_OK && r->shading == 2 && volume->sample_type == WCAST_SAMPLE_UINT8 &&
        r->isa >= 1)
        st = wcast__gradients_build(volume, &alloc, &r->gradients, err);
    if (st == WCAST_OK && r->adaptive_loop && r->skip_empty) {
        /* Rays sample only in occupied blocks. If none of them may step (often
         * so at small E: the index then steps only through empty space), every
         * sample has level 0 and the uniform loop gives the same pixels and
         * counts without reading the index. Level 0's table entries are the
         * same whatever the number of levels; the loop needs only those. */
        size_t k, blocks = (size_t)r->block_dims[0] * r->block_dims[1] * r->block_dims[2];
        if (stepping > 0 && stepping <= WCAST__ROUTE_BLOCKS) {
            /* Few: the rays that cannot meet one are routed to the uniform loop. */
            r->stepping_blocks = (uint32_t *)wcast__malloc(&alloc, 3 * sizeof(uint32_t) * stepping);
            if (!r->stepping_blocks) {
                wcast_renderer_destroy(r);
                return wcast__fail(err, WCAST_ERR_NO_MEMORY, "out of memory for the stepping blocks");
            }
            for (k = 0; k < blocks; k++)
                if (r->block_empty[k] & (WCAST__BLOCK_STEPS | WCAST__BLOCK_LEVEL_MASK)) {
                    uint32_t *b = r->stepping_blocks + 3 * r->stepping_count++;
                    b[0] = (uint32_t)(k % r->block_dims[0]);
                    b[1] = (uint32_t)(k / r->block_dims[0] % r->block_dims[1]);
                    b[2] = (uint32_t)(k / r->block_dims[0] / r->block_dims[1]);
                }
        }
        if (stepping == 0) {
            wcast__tf_tables_free(&alloc, &r->tf);
            st = wcast__tf_tables_build(r->tf_points, r->tf_point_count, volume->min_value,
                                        volume->max_value, r->base_step,
                                        r->opacity_unit_distance, 1, &alloc, &r->tf, err);
            r->adaptive_loop = 0;
        }
    }
    /* Nothing to skip (the transfer function shows something over every
     * block's values): frames then render as without skipping, the same
     * points and samples, and do not pay for the bounds and the block
     * lookups (neghip 512x512, the VTK scene with every value faintly visible:
     * uniform + skipping 7 % faster, level with the reference). */
    r->nothing_to_skip = st == WCAST_OK && r->skip_empty && !r->adaptive_loop && !any_block_empty(r);
    if (st != WCAST_OK) {
        wcast_renderer_destroy(r);
        return st;
    }
    *out = r;
    return wcast__ok(err);
}

/* [AVX2, AVX2 with lane loads, AVX-512, AVX-512 with lane loads][sample type - 1]
 * [adaptive * 4 + skip_empty * 2 + shading] */
#if WCAST__AVX2
static const packet_fn (*const packet_table[2 + 2 * WCAST__AVX512])[8] = {
    wcast__packet_avx2,
    wcast__packet_avx2_loads,
#if WCAST__AVX512
    wcast__packet_avx512,
    wcast__packet_avx512_loads,
#endif
};
#endif

uint32_t wcast__caster_best_isa(void)
{
#if WCAST__AVX512
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
        __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx2"))
        return 2u;
#endif
#if WCAST__AVX2
    return __builtin_cpu_supports("avx2") ? 1u : 0u;
#else
    return 0u;
#endif
}

uint32_t wcast__caster_lane_loads(void)
{
#if WCAST__AVX2
    /* AMD's gathers are microcode in every Zen so far (measured here on
     * Zen 1, 2, 3 and 5: on Zen 3 the gathering packets made neghip frames
     * 10-19 % slower; on Zen 5 the AVX-512 packets that load lane by lane
     * take 0.79-0.99 of the gathering ones' time on neghip and 0.75-0.90
     * on the built-in 256^3, shaded or not). Intel's are not. */
    return __builtin_cpu_is("amd") ? 1u : 0u;
#else
    return 0u;
#endif
}

/* ---- tiles ------------------------------------------------------------------ */

wcast_status wcast__render_check(const wcast_renderer *renderer, const wcast_camera *camera,
                                 const wcast_frame *frame, wcast_error *err)
{
    wcast_status st;
    size_t last_row;
    if (!renderer) return wcast__fail(err, WCAST_ERR_NULL, "renderer is NULL");
    if ((st = wcast__camera_validate(camera, err)) != WCAST_OK) return st;
    if (!frame) return wcast__fail(err, WCAST_ERR_NULL, "frame is NULL");
    if (!wcast__struct_size_ok(frame->struct_size, (uint32_t)sizeof *frame))
        return wcast__fail(err, WCAST_ERR_STRUCT_SIZE,
                           "wcast_frame.struct_size is %u, expected %u (call wcast_frame_init)",
                           (unsigned)frame->struct_size, (unsigned)sizeof *frame);
    if (!frame->rgba) return wcast__fail(err, WCAST_ERR_NULL, "frame rgba is NULL");
    if (frame->width == 0 || frame->height == 0)
        return wcast__fail(err, WCAST_ERR_INVALID, "frame is %ux%u; both must be >= 1",
                           (unsigned)frame->width, (unsigned)frame->height);
    if (frame->width > WCAST_MAX_IMAGE_DIM || frame->height > WCAST_MAX_IMAGE_DIM)
        return wcast__fail(err, WCAST_ERR_TOO_LARGE, "frame %ux%u exceeds the limit %u per side",
                           (unsigned)frame->width, (unsigned)frame->height,
                           (unsigned)WCAST_MAX_IMAGE_DIM);
    if (frame->rgba_stride < 4u * (size_t)frame->width)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "frame rgba_stride %zu is below 4 * width = %zu", frame->rgba_stride,
                           4u * (size_t)frame->width);
    if (!wcast__mul_size(frame->rgba_stride, (size_t)frame->height - 1, &last_row) ||
        last_row > SIZE_MAX - 4u * (size_t)frame->width)
        return wcast__fail(err, WCAST_ERR_OVERFLOW,
                           "frame rgba_stride %zu times height %u overflows size_t",
                           frame->rgba_stride, (unsigned)frame->height);
    return WCAST_OK;
}

static void march_setup(const wcast_renderer *r, march_ctx *m)
{
    const wcast_volume *v = r->volume;
    int a;
    memset(m, 0, sizeof *m);
    m->voxels = v->samples;
    m->index = r->index;
    m->tables = r->tf.rgba;
    m->level_cap = r->level_cap;
    m->block_empty = r->block_empty;
    m->gradients = r->gradients;
    m->level_stride = (size_t)r->tf.entries * 4u;
    m->stride_y = v->dims[0];
    m->stride_z = (size_t)v->dims[0] * v->dims[1];
    m->next_x = v->dims[0] > 1 ? 1 : 0;
    m->next_y = v->dims[1] > 1 ? m->stride_y : 0;
    m->next_z = v->dims[2] > 1 ? m->stride_z : 0;
    m->block_dx = r->block_dims[0];
    m->block_dy = r->block_dims[1];
    for (a = 0; a < 3; a++) {
        m->pmax[a] = (float)(v->dims[a] - 1);
        m->cell_max[a] = v->dims[a] > 1 ? (int32_t)v->dims[a] - 2 : 0;
        m->gradient_scale[a] = 0.5f / v->spacing[a];
        m->inner_cells[a] = v->dims[a] > 3 ? v->dims[a] - 3 : 0;
    }
    m->value_offset = r->tf.value_offset;
    m->value_scale = r->tf.value_scale;
    m->entry_top = (float)(r->tf.entries - 1);
    m->visible_first = r->tf.visible_first;
    m->visible_last = r->tf.visible_last;
    /* early_termination 1 disables: transmittance never drops below 0. */
    m->stop_transmittance = r->early_termination >= 1.0f ? -1.0f : 1.0f - r->early_termination;
    m->shading = (int)r->shading;
    m->byte_value = r->byte_value;
    m->level_max = r->max_level;
}

/* floor, ceil and round to nearest for |x| < 2^52, inline (the libm calls
 * cost more than the rest of a short ray's set-up). */
static int64_t floor_int(double x)
{
    int64_t t = (int64_t)x;
    return (double)t > x ? t - 1 : t;
}

static int64_t ceil_int(double x)
{
    int64_t t = (int64_t)x;
    return (double)t < x ? t + 1 : t;
}

static int64_t round_int(double x) { return floor_int(x + 0.5); }

/* Whether grid point i lies in the box of voxel centres on every axis. */
static int point_in_box(const wcast_volume *v, const ray_in *ray, int64_t i)
{
    int a;
    for (a = 0; a < 3; a++) {
        int64_t p = grid_coord(ray->base[a], ray->step[a], i);
        if (p < 0 || p > (int64_t)(v->dims[a] - 1) * FIXED_ONE) return 0;
    }
    return 1;
}

/* Rounding the clipped ray to fixed point can leave an end point a few
 * units outside a face it lies on; nudge the axis back by that much (at
 * most 2^-16 voxel). Sets ray->last; returns 1 if both ends (so every
 * point) then lie in the box, as point_in_box would say of each. */
static int nudge_into_box(const wcast_volume *v, ray_in *ray)
{
    const int64_t tolerance = (int64_t)1 << 16;
    int a, inside = 1;
    for (a = 0; a < 3; a++) {
        int64_t first = ray->base[a], last = grid_coord(ray->base[a], ray->step[a], ray->count - 1);
        int64_t lo = first < last ? first : last, hi = first < last ? last : first;
        int64_t top = (int64_t)(v->dims[a] - 1) * FIXED_ONE, shift = 0;
        if (lo < 0 && hi <= top && -lo <= tolerance) shift = lo;
        else if (hi > top && lo >= 0 && hi - top <= tolerance) shift = hi - top;
        ray->base[a] -= shift;
        ray->last[a] = last - shift;
        inside &= lo - shift >= 0 && hi - shift <= top;
    }
    return inside;
}

/* Clips the pixel's ray against the box of voxel centres and lays the
 * step-d grid on it. Returns 0 if the ray misses the box. */
/* What the rays of a frame share. Orthographic rays have one direction:
 * its voxel-space form, grid step and light are computed once, by the same
 * operations as per ray, so the rays come out bit for bit the same. */
typedef struct ray_frame {
    int ortho;
    /* x / s == x * (1 / s) exactly when s is a power of two (both round the
     * same real): then the per-ray divisions by it become products. */
    int spacing_pow2[3], step_pow2;
    double inv_spacing[3], inv_d;
    double inv_step[3];         /* orthographic: as ray_in.inv_step */
    float jump_inv[3];          /* orthographic: as ray_in.jump_inv */
    /* Perspective, the box wholly in front of the eye: its corners on the
     * image plane (tangents sx, sy as in wcast__view_ray). */
    int corners_ok;
    double corner[8][2];
    double dv[3];               /* orthographic: direction / spacing */
    /* orthographic: 1 / dv (0 where dv is 0). The slab test multiplies by
     * it: a ray's face parameters may then differ from a division's in the
     * last bit, which only moves its first or last point across a face, and
     * ray_fit_box settles those. Six divisions per ray were a tenth of a
     * skipping frame. */
    double inv_dv[3];
    int64_t step[3];            /* orthographic: the grid step in fixed point */
    float light[3];             /* orthographic: -direction */
} ray_frame;

/* Whether x is a power of two whose reciprocal is a normal double. */
static int is_pow2(double x)
{
    int e;
    return x > 0.0 && frexp(x, &e) == 0.5 && e > -1020 && e < 1020;
}

/* Points per voxel along an axis for the packets' empty jumps, shrunk by
 * far more than the float rounding of the jump bound; a still axis never
 * limits. */
static float jump_inv(int64_t step)
{
    int64_t s = step < 0 ? -step : step;
    return s ? (float)((double)FIXED_ONE / (double)s * (1.0 - 0x1p-20)) : 0x1p30f;
}

static void ray_frame_setup(const wcast_renderer *r, const wcast__view *view, ray_frame *rf)
{
    int a;
    memset(rf, 0, sizeof *rf);
    rf->ortho = view->projection == WCAST_PROJECTION_ORTHOGRAPHIC;
    for (a = 0; a < 3; a++) {
        rf->spacing_pow2[a] = is_pow2(r->volume->spacing[a]);
        rf->inv_spacing[a] = 1.0 / r->volume->spacing[a];
    }
    rf->step_pow2 = is_pow2(r->base_step);
    rf->inv_d = 1.0 / r->base_step;
    if (!rf->ortho) {
        int k;
        rf->corners_ok = 1;
        for (k = 0; k < 8; k++) {
            double rel[3], along = 0.0, across = 0.0, above = 0.0, length = 0.0;
            for (a = 0; a < 3; a++) {
                double c = (k >> a & 1) ? (double)(r->volume->dims[a] - 1) * r->volume->spacing[a]
                                        : 0.0;
                rel[a] = c - view->eye[a];
                along += rel[a] * view->forward[a];
                across += rel[a] * view->right[a];
                above += rel[a] * view->up[a];
                length += fabs(rel[a]);
            }
            /* Well in front (so is the whole box, and the eye is outside it). */
            if (!(along > 1e-3 * length)) rf->corners_ok = 0;
            else {
                rf->corner[k][0] = across / along;
                rf->corner[k][1] = above / along;
            }
        }
        return;
    }
    for (a = 0; a < 3; a++) {
        rf->dv[a] = view->forward[a] / r->volume->spacing[a];
        rf->inv_dv[a] = rf->dv[a] != 0.0 ? 1.0 / rf->dv[a] : 0.0;
        rf->step[a] = round_int(r->base_step * rf->dv[a] * (double)FIXED_ONE);
        rf->light[a] = (float)-view->forward[a];
        rf->inv_step[a] = rf->step[a] ? 1.0 / fabs((double)rf->step[a]) : 0.0;
        rf->jump_inv[a] = jump_inv(rf->step[a]);
    }
}

static int ray_fit_box(const wcast_volume *v, ray_in *ray);

static int ray_setup(const wcast_renderer *r, const wcast__view *view, const ray_frame *rf,
                     double sy, uint32_t x, uint32_t y, ray_in *ray)
{
    const wcast_volume *v = r->volume;
    double origin[3], dir[3], o[3], dv[3], t_enter = -HUGE_VAL, t_exit = HUGE_VAL;
    double d = r->base_step;
    int64_t k0, k1;
    int a;
    if (rf->ortho) {
        /* wcast__view_ray's orthographic origin, with the row's sy. */
        double sx = (2.0 * ((double)x + 0.5) / view->width - 1.0) * view->half_width;
        for (a = 0; a < 3; a++) {
            origin[a] = view->plane_centre[a] + sx * view->right[a] + sy * view->up[a];
            dir[a] = view->forward[a];
        }
    } else {
        wcast__view_ray(view, x, y, origin, dir);
    }
    for (a = 0; a < 3; a++) {
        double top = (double)(v->dims[a] - 1);
        o[a] = rf->spacing_pow2[a] ? origin[a] * rf->inv_spacing[a] : origin[a] / v->spacing[a];
        dv[a] = rf->ortho ? rf->dv[a] : dir[a] / v->spacing[a];
        if (dv[a] != 0.0) {
            /* Selects, not branches: which face is entered is data. */
            double t1 = rf->ortho ? (0.0 - o[a]) * rf->inv_dv[a] : (0.0 - o[a]) / dv[a];
            double t2 = rf->ortho ? (top - o[a]) * rf->inv_dv[a] : (top - o[a]) / dv[a];
            double lo = t1 < t2 ? t1 : t2, hi = t1 < t2 ? t2 : t1;
            t_enter = lo > t_enter ? lo : t_enter;
            t_exit = hi < t_exit ? hi : t_exit;
        } else if (o[a] < 0.0 || o[a] > top) {
            return 0;
        }
        ray->light[a] = rf->ortho ? rf->light[a] : (float)-dir[a];
    }
    /* Nothing behind the eye. */
    if (view->projection == WCAST_PROJECTION_PERSPECTIVE && t_enter < 0.0) t_enter = 0.0;
    if (!(t_enter <= t_exit)) return 0;
    /* An eye absurdly far away (beyond 2^52 steps) loses all precision in
     * what follows: such a ray misses, which also keeps the integer
     * arithmetic below in range. */
    {
        double enter_steps = rf->step_pow2 ? t_enter * rf->inv_d : t_enter / d;
        double exit_steps = rf->step_pow2 ? t_exit * rf->inv_d : t_exit / d;
        if (!(fabs(enter_steps) < 0x1p52 && fabs(exit_steps) < 0x1p52)) return 0;
        k0 = ceil_int(enter_steps);
        k1 = floor_int(exit_steps);
    }
    ray->count = k1 >= k0 ? k1 - k0 + 1 : 0;
    ray->k0 = k0;
    for (a = 0; a < 3; a++) {
        double base = (o[a] + (double)k0 * d * dv[a]) * (double)FIXED_ONE;
        /* Likewise a base nowhere near the box (|coordinate| <= 2^15 voxels). */
        if (!(fabs(base) < 0x1p50)) return 0;
        ray->step[a] = rf->ortho ? rf->step[a] : round_int(d * dv[a] * (double)FIXED_ONE);
        ray->inv_step[a] = rf->ortho ? rf->inv_step[a]
                           : ray->step[a] ? 1.0 / fabs((double)ray->step[a]) : 0.0;
        ray->jump_inv[a] = rf->ortho ? rf->jump_inv[a] : jump_inv(ray->step[a]);
        ray->base[a] = round_int(base);
    }
    return ray_fit_box(v, ray);
}

/* The end of ray_setup, once count, base and step are set: the loop reads
 * voxels without clamping, so every grid point must lie in the box.
 * Positions are exact and monotonic in i, so the two ends decide; after
 * the nudge an end still outside (never seen) is dropped. Returns 1. */
static int ray_fit_box(const wcast_volume *v, ray_in *ray)
{
    int a, tries;
    if (ray->count > 0 && nudge_into_box(v, ray)) return 1;
    for (tries = 0; ray->count > 0 && !point_in_box(v, ray, 0); tries++) {
        int b;
        if (tries == 3) {
            ray->count = 0;
            break;
        }
        for (b = 0; b < 3; b++) ray->base[b] += ray->step[b];
        ray->k0++;
        ray->count--;
    }
    for (tries = 0; ray->count > 0 && !point_in_box(v, ray, ray->count - 1); tries++) {
        if (tries == 3) {
            ray->count = 0;
            break;
        }
        ray->count--;
    }
    for (a = 0; a < 3; a++) ray->last[a] = grid_coord(ray->base[a], ray->step[a], ray->count - 1);
    return 1;
}

#if WCAST__AVX2
/* Integer-valued doubles below 2^51 in magnitude to int64, exactly. */
WCAST__AVX2_ATTR static inline __m256i setup_to_int64(__m256d x)
{
    const __m256d magic = _mm256_set1_pd(0x1.8p52);
    return _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(x, magic)),
                            _mm256_castpd_si256(magic));
}

/* ray_setup for the orthographic rays of pixels x0 .. x0 + 3 of a row, four
 * at a time: the same operations in the same order (IEEE division, select
 * for select), so the same rays bit for bit. hit[j] as ray_setup's result;
 * a lane whose numbers leave the exact range of the conversions is set up
 * by ray_setup itself. */
/* What ray_setup4_core finds for four rays, lane j each: */
typedef struct setup4_lanes {
    int64_t bases[3][4], counts[4], k0s[4], lasts[3][4];
    int64_t fit[4];   /* nonzero: ray_fit_box would change nothing */
    uint64_t ok[4];   /* nonzero: the ray meets the box (when not bad) */
    uint64_t bad[4];  /* nonzero: leave this ray to ray_setup */
} setup4_lanes;

WCAST__AVX2_ATTR static void ray_setup4_core(const wcast_renderer *r, const wcast__view *view,
                                             const ray_frame *rf, double sy, uint32_t x0,
                                             setup4_lanes *res)
{
    const wcast_volume *v = r->volume;
    const double d = r->base_step;
    __m256d sx, o[3], t_enter = _mm256_set1_pd(-HUGE_VAL), t_exit = _mm256_set1_pd(HUGE_VAL);
    __m256d enter_steps, exit_steps, k0, k1, count, ok, fail;
    __m256i base_i[3], count_i;
    int a;
    ok = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    sx = _mm256_add_pd(_mm256_setr_pd((double)x0, (double)x0 + 1.0, (double)x0 + 2.0, (double)x0 + 3.0),
                       _mm256_set1_pd(0.5));
    sx = _mm256_mul_pd(_mm256_sub_pd(_mm256_div_pd(_mm256_mul_pd(_mm256_set1_pd(2.0), sx),
                                                   _mm256_set1_pd((double)view->width)),
                                     _mm256_set1_pd(1.0)),
                       _mm256_set1_pd(view->half_width));
    WCAST__UNROLL for (a = 0; a < 3; a++) {
        const double top = (double)(v->dims[a] - 1);
        __m256d origin = _mm256_add_pd(_mm256_add_pd(_mm256_set1_pd(view->plane_centre[a]),
                                                     _mm256_mul_pd(sx, _mm256_set1_pd(view->right[a]))),
                                       _mm256_set1_pd(sy * view->up[a]));
        o[a] = rf->spacing_pow2[a] ? _mm256_mul_pd(origin, _mm256_set1_pd(rf->inv_spacing[a]))
                                   : _mm256_div_pd(origin, _mm256_set1_pd(v->spacing[a]));
        if (rf->dv[a] != 0.0) {
            const __m256d inv_dv = _mm256_set1_pd(rf->inv_dv[a]);
            __m256d t1 = _mm256_mul_pd(_mm256_sub_pd(_mm256_setzero_pd(), o[a]), inv_dv);
            __m256d t2 = _mm256_mul_pd(_mm256_sub_pd(_mm256_set1_pd(top), o[a]), inv_dv);
            __m256d less = _mm256_cmp_pd(t1, t2, _CMP_LT_OQ);
            __m256d lo = _mm256_blendv_pd(t2, t1, less), hi = _mm256_blendv_pd(t1, t2, less);
            t_enter = _mm256_blendv_pd(t_enter, lo, _mm256_cmp_pd(lo, t_enter, _CMP_GT_OQ));
            t_exit = _mm256_blendv_pd(t_exit, hi, _mm256_cmp_pd(hi, t_exit, _CMP_LT_OQ));
        } else {
            /* parallel to the faces: outside them is a miss */
            __m256d out = _mm256_or_pd(_mm256_cmp_pd(o[a], _mm256_setzero_pd(), _CMP_LT_OQ),
                                       _mm256_cmp_pd(o[a], _mm256_set1_pd(top), _CMP_GT_OQ));
            ok = _mm256_andnot_pd(out, ok);
        }
    }
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(t_enter, t_exit, _CMP_LE_OQ));
    enter_steps = rf->step_pow2 ? _mm256_mul_pd(t_enter, _mm256_set1_pd(rf->inv_d))
                                : _mm256_div_pd(t_enter, _mm256_set1_pd(d));
    exit_steps = rf->step_pow2 ? _mm256_mul_pd(t_exit, _mm256_set1_pd(rf->inv_d))
                               : _mm256_div_pd(t_exit, _mm256_set1_pd(d));
    {
        /* ray_setup misses beyond 2^52 steps; beyond 2^50 (kept well inside
         * the conversion's range) ray_setup decides. */
        const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_MAX));
        __m256d e = _mm256_and_pd(enter_steps, abs_mask), x = _mm256_and_pd(exit_steps, abs_mask);
        fail = _mm256_or_pd(_mm256_cmp_pd(e, _mm256_set1_pd(0x1p50), _CMP_NLT_UQ),
                            _mm256_cmp_pd(x, _mm256_set1_pd(0x1p50), _CMP_NLT_UQ));
    }
    k0 = _mm256_round_pd(enter_steps, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC);
    k1 = _mm256_round_pd(exit_steps, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    /* the count as ray_setup's int64 difference: exact in double here */
    count = _mm256_blendv_pd(_mm256_setzero_pd(),
                             _mm256_add_pd(_mm256_sub_pd(k1, k0), _mm256_set1_pd(1.0)),
                             _mm256_cmp_pd(k1, k0, _CMP_GE_OQ));
    WCAST__UNROLL for (a = 0; a < 3; a++) {
        __m256d base = _mm256_mul_pd(
            _mm256_add_pd(o[a], _mm256_mul_pd(_mm256_mul_pd(k0, _mm256_set1_pd(d)),
                                              _mm256_set1_pd(rf->dv[a]))),
            _mm256_set1_pd((double)FIXED_ONE));
        __m256d abs_base = _mm256_and_pd(base, _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_MAX)));
        /* ray_setup misses at |base| >= 2^50 */
        ok = _mm256_and_pd(ok, _mm256_cmp_pd(abs_base, _mm256_set1_pd(0x1p50), _CMP_LT_OQ));
        /* round_int: floor(base + 0.5) */
        base_i[a] = setup_to_int64(_mm256_round_pd(_mm256_add_pd(base, _mm256_set1_pd(0.5)),
                                                   _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
        _mm256_storeu_si256((__m256i *)(void *)res->bases[a], base_i[a]);
    }
    count_i = setup_to_int64(_mm256_andnot_pd(fail, count));
    _mm256_storeu_si256((__m256i *)(void *)res->counts, count_i);
    {
        /* ray_fit_box's common case, four at a time: both ends (so every
         * point) already inside the box, nothing to nudge; last = base +
         * (count - 1) step exactly (count - 1 < 2^26, |step| < 2^37 here). */
        const __m256i c1 = _mm256_sub_epi64(count_i, _mm256_set1_epi64x(1));
        __m256i fits = _mm256_and_si256(_mm256_cmpgt_epi64(count_i, _mm256_setzero_si256()),
                                        _mm256_cmpgt_epi64(_mm256_set1_epi64x((int64_t)1 << 26), c1));
        WCAST__UNROLL for (a = 0; a < 3; a++) {
            const int64_t st = rf->step[a], mag = st < 0 ? -st : st;
            const __m256i top = _mm256_set1_epi64x((int64_t)(v->dims[a] - 1) * FIXED_ONE);
            const __m256i minus1 = _mm256_set1_epi64x(-1);
            __m256i prod = _mm256_add_epi64(
                _mm256_mul_epu32(c1, _mm256_set1_epi64x(mag & 0xffffffff)),
                _mm256_slli_epi64(_mm256_mul_epu32(c1, _mm256_set1_epi64x(mag >> 32)), 32));
            __m256i last, lo, hi;
            if (st < 0) prod = _mm256_sub_epi64(_mm256_setzero_si256(), prod);
            last = _mm256_add_epi64(base_i[a], prod);
            lo = st < 0 ? last : base_i[a];
            hi = st < 0 ? base_i[a] : last;
            /* 0 <= lo and hi <= top */
            fits = _mm256_and_si256(fits, _mm256_cmpgt_epi64(lo, minus1));
            fits = _mm256_andnot_si256(_mm256_cmpgt_epi64(hi, top), fits);
            fits = _mm256_and_si256(fits, _mm256_cmpgt_epi64(_mm256_set1_epi64x((int64_t)1 << 37),
                                                              _mm256_set1_epi64x(mag)));
            _mm256_storeu_si256((__m256i *)(void *)res->lasts[a], last);
        }
        _mm256_storeu_si256((__m256i *)(void *)res->fit, fits);
    }
    /* k0 below 2^50 in magnitude where it is used (not failed) */
    _mm256_storeu_si256((__m256i *)(void *)res->k0s, setup_to_int64(_mm256_andnot_pd(fail, k0)));
    _mm256_storeu_si256((__m256i *)(void *)res->ok, _mm256_castpd_si256(ok));
    _mm256_storeu_si256((__m256i *)(void *)res->bad, _mm256_castpd_si256(fail));
}

static int ray_trim(const wcast_renderer *r, ray_in *ray, double t_in, double t_out,
                    int64_t *lead, int64_t *trail);

/* lane * step for int64 lanes with 0 <= lane < 2^26 and |step| < 2^37
 * (ray_setup4_core's fit condition), exactly. */
WCAST__AVX2_ATTR static inline __m256i setup_times_step(__m256i lane, int64_t st)
{
    const int64_t mag = st < 0 ? -st : st;
    __m256i prod = _mm256_add_epi64(
        _mm256_mul_epu32(lane, _mm256_set1_epi64x(mag & 0xffffffff)),
        _mm256_slli_epi64(_mm256_mul_epu32(lane, _mm256_set1_epi64x(mag >> 32)), 32));
    return st < 0 ? _mm256_sub_epi64(_mm256_setzero_si256(), prod) : prod;
}

/* ray_setup (then, with bounds t_in4 / t_out4, ray_trim) for the
 * orthographic rays of pixels x0 .. x0 + 3 of a row. hit[j]: 0 the ray
 * misses, 1 it is set up (and cut) in rays[j], 2 it hits but no point is
 * left between its bounds; lead[j] and trail[j] as ray_trim's (0 without
 * bounds). The rays whose ends ray_fit_box settles take the scalar
 * functions; the others are cut four at a time by ray_trim's arithmetic,
 * operation for operation, so the same rays. */
WCAST__AVX2_ATTR static void ray_setup4_ortho(const wcast_renderer *r, const wcast__view *view,
                                              const ray_frame *rf, double sy, uint32_t x0,
                                              uint32_t y, const double *t_in4,
                                              const double *t_out4, ray_in rays[4], int hit[4],
                                              int64_t lead[4], int64_t trail[4])
{
    setup4_lanes s4;
    int64_t firsts[4] = {0, 0, 0, 0}, lasts[4] = {0, 0, 0, 0}, cut_bases[3][4], cut_lasts[3][4];
    int a, j;
    ray_setup4_core(r, view, rf, sy, x0, &s4);
    if (t_in4) {
        const __m256d tin = _mm256_loadu_pd(t_in4), tout = _mm256_loadu_pd(t_out4);
        const __m256i count = _mm256_loadu_si256((const __m256i *)(const void *)s4.counts);
        const __m256i k0 = _mm256_loadu_si256((const __m256i *)(const void *)s4.k0s);
        /* (counts and k0s below 2^50: exact as doubles, through the magic add) */
        const __m256d magic = _mm256_set1_pd(0x1.8p52);
        const __m256d n = _mm256_sub_pd(
            _mm256_castsi256_pd(_mm256_add_epi64(count, _mm256_castpd_si256(magic))), magic);
        const __m256d k0d = _mm256_sub_pd(
            _mm256_castsi256_pd(_mm256_add_epi64(k0, _mm256_castpd_si256(magic))), magic);
        const __m256d d = _mm256_set1_pd(r->base_step), tiny = _mm256_set1_pd(1e-9);
        const __m256d one = _mm256_set1_pd(1.0), four = _mm256_set1_pd(4.0);
        const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_MAX));
        __m256d zf = _mm256_sub_pd(_mm256_div_pd(tin, d), k0d);
        __m256d zl = _mm256_sub_pd(_mm256_div_pd(tout, d), k0d);
        __m256i first, last;
        /* ray_trim's clamps to [-4, n + 4] (its lanes have t_in <= t_out) */
        zf = _mm256_min_pd(_mm256_max_pd(zf, _mm256_sub_pd(_mm256_setzero_pd(), four)),
                           _mm256_add_pd(n, four));
        zl = _mm256_min_pd(_mm256_max_pd(zl, _mm256_sub_pd(_mm256_setzero_pd(), four)),
                           _mm256_add_pd(n, four));
        zf = _mm256_sub_pd(zf, _mm256_mul_pd(tiny, _mm256_add_pd(_mm256_and_pd(zf, abs_mask), one)));
        zl = _mm256_add_pd(zl, _mm256_mul_pd(tiny, _mm256_add_pd(_mm256_and_pd(zl, abs_mask), one)));
        first = setup_to_int64(_mm256_round_pd(zf, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC));
        last = setup_to_int64(_mm256_round_pd(zl, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
        first = _mm256_blendv_epi8(first, _mm256_setzero_si256(),
                                   _mm256_cmpgt_epi64(_mm256_setzero_si256(), first));
        {
            const __m256i top = _mm256_sub_epi64(count, _mm256_set1_epi64x(1));
            last = _mm256_blendv_epi8(last, top, _mm256_cmpgt_epi64(last, top));
        }
        _mm256_storeu_si256((__m256i *)(void *)firsts, first);
        _mm256_storeu_si256((__m256i *)(void *)lasts, last);
        /* (first and last in [0, count) where they are used) */
        WCAST__UNROLL for (a = 0; a < 3; a++) {
            const __m256i base = _mm256_loadu_si256((const __m256i *)(const void *)s4.bases[a]);
            _mm256_storeu_si256((__m256i *)(void *)cut_bases[a],
                                _mm256_add_epi64(base, setup_times_step(first, rf->step[a])));
            _mm256_storeu_si256((__m256i *)(void *)cut_lasts[a],
                                _mm256_add_epi64(base, setup_times_step(last, rf->step[a])));
        }
    }
    for (j = 0; j < 4; j++) {
        ray_in *ray = &rays[j];
        lead[j] = trail[j] = 0;
        if (s4.bad[j]) {
            /* the rare rays ray_setup decides */
            hit[j] = ray_setup(r, view, rf, sy, x0 + (uint32_t)j, y, ray);
        } else if (!s4.ok[j]) {
            hit[j] = 0;
            continue;
        } else {
            WCAST__UNROLL for (a = 0; a < 3; a++) {
                ray->light[a] = rf->light[a];
                ray->step[a] = rf->step[a];
                ray->inv_step[a] = rf->inv_step[a];
                ray->jump_inv[a] = rf->jump_inv[a];
            }
            if (s4.fit[j] && t_in4) {
                /* cut four at a time above */
                if (!(t_in4[j] <= t_out4[j]) || firsts[j] > lasts[j]) {
                    /* every point empty */
                    lead[j] = s4.counts[j];
                    hit[j] = 2;
                    continue;
                }
                hit[j] = 1;
                lead[j] = firsts[j];
                trail[j] = s4.counts[j] - 1 - lasts[j];
                ray->count = lasts[j] - firsts[j] + 1;
                ray->k0 = s4.k0s[j] + firsts[j];
                WCAST__UNROLL for (a = 0; a < 3; a++) {
                    ray->base[a] = cut_bases[a][j];
                    ray->last[a] = cut_lasts[a][j];
                }
                continue;
            }
            ray->count = s4.counts[j];
            ray->k0 = s4.k0s[j];
            WCAST__UNROLL for (a = 0; a < 3; a++) {
                ray->base[a] = s4.bases[a][j];
                ray->last[a] = s4.lasts[a][j];
            }
            /* (the rays whose ends move: ray_fit_box settles them) */
            hit[j] = s4.fit[j] ? 1 : ray_fit_box(r->volume, ray);
        }
        if (hit[j] && t_in4 && !ray_trim(r, ray, t_in4[j], t_out4[j], &lead[j], &trail[j]))
            hit[j] = 2;
    }
}

/* For four orthographic rays whose occupancy bounds are empty, only what
 * the counters need: hit[j] and the point count of ray_setup's ray. */
WCAST__AVX2_ATTR static void ray_count4_ortho(const wcast_renderer *r, const wcast__view *view,
                                              const ray_frame *rf, double sy, uint32_t x0,
                                              uint32_t y, int64_t counts[4], int hit[4])
{
    setup4_lanes s4;
    int j;
    ray_setup4_core(r, view, rf, sy, x0, &s4);
    for (j = 0; j < 4; j++) {
        counts[j] = 0;
        if (s4.bad[j] || (s4.ok[j] && !s4.fit[j])) {
            /* the rare rays ray_setup decides, or whose ends move */
            ray_in ray;
            hit[j] = ray_setup(r, view, rf, sy, x0 + (uint32_t)j, y, &ray);
            if (hit[j]) counts[j] = ray.count;
            continue;
        }
        hit[j] = s4.ok[j] != 0;
        if (hit[j]) counts[j] = s4.counts[j];
    }
}
#endif

/* Orthographic rays of one image row share a direction and their origins
 * are linear in the pixel's sx, so the box's slab test is linear in sx:
 * the ray hits iff every axis' entry t is at most every other axis' exit
 * t. Returns the pixel columns [*first, *last] outside which every ray of
 * row y certainly misses (ray_setup would return 0): each bound is widened
 * by far more than the rounding of the per-ray test (a 1e-9 relative
 * margin) and by two pixels, and a bound whose slope is too flat for that
 * is dropped. An empty range (first > last) means the whole row misses. */
static void ortho_row_span(const wcast_renderer *r, const wcast__view *view, uint32_t y,
                           int64_t *first, int64_t *last)
{
    const wcast_volume *v = r->volume;
    double sy = (1.0 - 2.0 * ((double)y + 0.5) / view->height) * view->half_height;
    double hw = view->half_width, lo_sx = -HUGE_VAL, hi_sx = HUGE_VAL, x_lo, x_hi;
    /* Per axis: entry t = enter0 + slope sx, exit t = exit0 + slope sx. */
    /* (set for the moving axes, the only ones read; zeroed so that no
     * optimiser level warns) */
    double enter0[3] = {0.0, 0.0, 0.0}, exit0[3] = {0.0, 0.0, 0.0}, slope[3] = {0.0, 0.0, 0.0};
    int a, b, moving[3];
    *first = 0;
    *last = -1;
    for (a = 0; a < 3; a++) {
        double top = (double)(v->dims[a] - 1), s = v->spacing[a];
        double o0 = (view->plane_centre[a] + sy * view->up[a]) / s, q = view->right[a] / s;
        double dv = view->forward[a] / s;
        moving[a] = dv != 0.0;
        if (!moving[a]) {
            /* Parallel to this axis' faces: 0 <= o0 + q sx <= top. */
            double err = 1e-9 * (fabs(o0) + top + fabs(q) * hw) + 1e-300;
            if (fabs(q) * hw <= err) {
                if (o0 < -err || o0 > top + err) return;
                continue;
            }
            if (q > 0.0) {
                lo_sx = fmax(lo_sx, (-o0 - err) / q);
                hi_sx = fmin(hi_sx, (top - o0 + err) / q);
            } else {
                lo_sx = fmax(lo_sx, (top - o0 + err) / q);
                hi_sx = fmin(hi_sx, (-o0 - err) / q);
            }
            continue;
        }
        enter0[a] = ((dv > 0.0 ? 0.0 : top) - o0) / dv;
        exit0[a] = ((dv > 0.0 ? top : 0.0) - o0) / dv;
        slope[a] = -q / dv;
    }
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            /* enter_a(sx) <= exit_b(sx):  alpha + beta sx <= 0. */
            double alpha, beta, err;
            if (a == b || !moving[a] || !moving[b]) continue;
            alpha = enter0[a] - exit0[b];
            beta = slope[a] - slope[b];
            err = 1e-9 * (fabs(enter0[a]) + fabs(exit0[b]) + (fabs(slope[a]) + fabs(slope[b])) * hw) +
                  1e-300;
            if (fabs(beta) * hw <= err) {
                if (alpha > err) return;
                continue;
            }
            if (beta > 0.0) hi_sx = fmin(hi_sx, (err - alpha) / beta);
            else lo_sx = fmax(lo_sx, (err - alpha) / beta);
        }
    if (!(lo_sx <= hi_sx)) return;
    /* Column of sx: sx = (2 (x + 0.5) / width - 1) hw. */
    x_lo = lo_sx == -HUGE_VAL ? -1.0 : (lo_sx / hw + 1.0) * 0.5 * view->width - 0.5;
    x_hi = hi_sx == HUGE_VAL ? (double)view->width : (hi_sx / hw + 1.0) * 0.5 * view->width - 0.5;
    x_lo = fmax(x_lo, -4.0) - 2.0;
    x_hi = fmin(x_hi, (double)view->width + 4.0) + 2.0;
    if (x_hi < x_lo) return;
    *first = floor_int(x_lo);
    *last = ceil_int(x_hi);
}

/* Perspective: the rays that hit pass through the box's outline on the
 * image plane, the convex hull of its projected corners, whose extent
 * along a band of rows is reached on the band's edges or at corners inside
 * it; the hull's edges are among the 28 corner-to-corner segments, all
 * inside the hull, so the extremes over all of them are exact. The band is
 * row y +- 2 rows; the columns are widened by a 1e-9 relative margin and
 * two pixels, far more than the rounding of the per-ray test. Same
 * contract as ortho_row_span. */
static void persp_row_span(const ray_frame *rf, const wcast__view *view, double sy,
                           int64_t *first, int64_t *last)
{
    double row = 2.0 * view->half_height / view->height, band[2], lo = HUGE_VAL, hi = -HUGE_VAL;
    double scale = 1.0, x_lo, x_hi;
    int j, k, e;
    *first = 0;
    *last = (int64_t)view->width;
    if (!rf->corners_ok) return;
    band[0] = sy - 2.0 * row;
    band[1] = sy + 2.0 * row;
    for (j = 0; j < 8; j++) {
        double cy = rf->corner[j][1];
        scale = fmax(scale, fabs(rf->corner[j][0]) + fabs(cy));
        if (cy >= band[0] && cy <= band[1]) {
            lo = fmin(lo, rf->corner[j][0]);
            hi = fmax(hi, rf->corner[j][0]);
        }
        for (k = j + 1; k < 8; k++) {
            double ay = cy, by = rf->corner[k][1];
            for (e = 0; e < 2; e++) {
                double f, x;
                if (!((ay - band[e]) * (by - band[e]) <= 0.0) || ay == by) continue;
                f = (band[e] - ay) / (by - ay);
                x = rf->corner[j][0] + f * (rf->corner[k][0] - rf->corner[j][0]);
                lo = fmin(lo, x);
                hi = fmax(hi, x);
            }
        }
    }
    *last = -1;
    if (!(lo <= hi)) return;
    lo -= 1e-9 * scale;
    hi += 1e-9 * scale;
    /* Column of sx: sx = (2 (x + 0.5) / width - 1) half_width. */
    x_lo = (lo / view->half_width + 1.0) * 0.5 * view->width - 0.5;
    x_hi = (hi / view->half_width + 1.0) * 0.5 * view->width - 0.5;
    x_lo = fmax(x_lo, -4.0) - 2.0;
    x_hi = fmin(x_hi, (double)view->width + 4.0) + 2.0;
    if (!(x_lo <= x_hi)) return;
    *first = floor_int(x_lo);
    *last = ceil_int(x_hi);
}

static uint8_t to_byte(float x)
{
    return (uint8_t)(clampf(x, 0.0f, 1.0f) * 255.0f + 0.5f);
}

/* Ray packets gather with 32-bit offsets from the volume's start and read
 * x and x + 1 of a cell together: every axis needs two voxels and all
 * offsets must fit in int32. With at least 16 voxels the cell where idle
 * lanes read (one below the last) is at least 1; the gathers that need
 * more check their cells and fall back to scalar reads. */
static int packet_ok(const wcast_renderer *r)
{
    const wcast_volume *v = r->volume;
    size_t voxels = (size_t)v->dims[0] * v->dims[1] * v->dims[2];
    return WCAST__AVX2 && (r->isa == 1 || (r->isa == 2 && WCAST__AVX512)) && v->dims[0] >= 2 &&
           v->dims[1] >= 2 && v->dims[2] >= 2 &&
           voxels <= (size_t)INT32_MAX - 16 && voxels >= 16;
}

/* The pixel of a ray that takes no sample (and meets no occupied block):
 * the background over nothing, as finish_ray would write it. */
static void background_pixel(const wcast_frame *frame, uint8_t *row, uint32_t x, uint32_t y,
                             const uint8_t miss[4])
{
    size_t pixel = (size_t)y * frame->width + x;
    memcpy(row + 4 * (size_t)x, miss, 4);
    if (frame->samples) frame->samples[pixel] = 0;
    if (frame->mean_level) frame->mean_level[pixel] = 0.0f;
}

/* The pixel of a finished ray, over the background: rgb = C + (1 - A)
 * bg.rgb bg.a, alpha = A + (1 - A) bg.a, with 1 - A the transmittance;
 * and its entries in the optional per-pixel images. */
static inline void ray_pixel(const wcast_frame *frame, uint32_t x, uint32_t y, const float bg[4],
                             const ray_out *res)
{
    uint8_t *px = frame->rgba + frame->rgba_stride * y + 4 * (size_t)x;
    size_t pixel = (size_t)y * frame->width + x;
    float keep = res->transmittance * bg[3];
#if defined(__SSE2__)
    /* to_byte on the four channels at once: max and min give their second
     * operand for NaN and for equal ones, as clampf does, and the
     * truncating conversion is the C cast's */
    __m128 v = _mm_add_ps(_mm_setr_ps(res->rgb[0], res->rgb[1], res->rgb[2],
                                      1.0f - res->transmittance),
                          _mm_mul_ps(_mm_set1_ps(keep), _mm_setr_ps(bg[0], bg[1], bg[2], 1.0f)));
    __m128i q;
    int32_t word;
    v = _mm_min_ps(_mm_max_ps(v, _mm_setzero_ps()), _mm_set1_ps(1.0f));
    q = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(v, _mm_set1_ps(255.0f)), _mm_set1_ps(0.5f)));
    q = _mm_packs_epi32(q, q);
    word = _mm_cvtsi128_si32(_mm_packus_epi16(q, q));
    memcpy(px, &word, 4);
#else
    px[0] = to_byte(res->rgb[0] + keep * bg[0]);
    px[1] = to_byte(res->rgb[1] + keep * bg[1]);
    px[2] = to_byte(res->rgb[2] + keep * bg[2]);
    px[3] = to_byte((1.0f - res->transmittance) + keep);
#endif
    if (frame->samples)
        frame->samples[pixel] =
            res->samples > (int64_t)UINT32_MAX ? UINT32_MAX : (uint32_t)res->samples;
    if (frame->mean_level)
        frame->mean_level[pixel] =
            res->samples ? (float)((double)res->level_sum / (double)res->samples) : 0.0f;
}

/* A ray's pixel (over the background) and its counters. */
static void finish_ray(const wcast_frame *frame, uint32_t x, uint32_t y, const float bg[4],
                       const ray_out *res, wcast_counters *c)
{
    c->rays++;
    c->rays_terminated += (uint64_t)res->terminated;
    c->samples += (uint64_t)res->samples;
    c->skipped_empty += (uint64_t)res->skipped_empty;
    c->skipped_adaptive += (uint64_t)res->skipped_adaptive;
    c->grid_points += (uint64_t)(res->samples + res->skipped_empty + res->skipped_adaptive);
    ray_pixel(frame, x, y, bg, res);
}

/* Rays queued before one packet call marches them, eight at a time (the
 * next eight enter when all lanes are done; see DEFINE_PACKET_MARCH).
 * Queues of 16 or 64 rays ran as fast as 32 (neghip 150x150 and 512x512). */
#if WCAST__AVX2
#define WCAST__PACKET 32
#else
#define WCAST__PACKET 1
#endif

#if WCAST__AVX2
/* Test bounds for a ray of `count` points from k0 (pattern 0..6): none,
 * all, on grid depths, between them, inverted, between two neighbours,
 * beyond both ends. */
static void setup4_test_bounds(int pattern, int64_t k0, int64_t count, double d,
                               double *t_in, double *t_out)
{
    const double k = (double)k0, c = (double)count;
    switch (pattern) {
    case 0: *t_in = HUGE_VAL; *t_out = -HUGE_VAL; break;
    case 1: *t_in = -1e9; *t_out = 1e9; break;
    case 2: *t_in = (k + (double)(count / 3)) * d; *t_out = (k + (double)(2 * count / 3)) * d; break;
    case 3: *t_in = (k + 0.37 * c) * d; *t_out = (k + 0.61 * c + 0.5) * d; break;
    case 4: *t_in = (k + 0.5 * c) * d; *t_out = *t_in - 0.1 * d; break;
    case 5: *t_in = (k + 2.3) * d; *t_out = (k + 2.6) * d; break;
    default: *t_in = (k - 3.5) * d; *t_out = (k + c + 2.5) * d; break;
    }
}
#endif

uint64_t wcast__ray_setup4_mismatches(const wcast_renderer *renderer, const wcast_camera *camera,
                                      uint32_t width, uint32_t height, uint64_t *compared)
{
    uint64_t bad = 0;
    *compared = 0;
#if WCAST__AVX2
    if (wcast__caster_best_isa() >= 1 && camera->projection == WCAST_PROJECTION_ORTHOGRAPHIC &&
        width >= 4) {
        wcast__view view;
        ray_frame rays;
        uint32_t x, y;
        int j, a, cut;
        wcast__view_setup(camera, renderer->volume, width, height, &view);
        ray_frame_setup(renderer, &view, &rays);
        for (y = 0; y < height; y++) {
            double row_sy = (1.0 - 2.0 * ((double)y + 0.5) / view.height) * view.half_height;
            for (x = 0; x + 4 <= width; x++)
                for (cut = 0; cut < 2; cut++) {
                    /* without bounds, then with test bounds (ray_trim's cut) */
                    ray_in four[4], one[4];
                    int hit[4], want[4];
                    int64_t lead[4], trail[4], want_lead[4], want_trail[4];
                    double t_in[4], t_out[4];
                    for (j = 0; j < 4; j++) {
                        want[j] = ray_setup(renderer, &view, &rays, row_sy, x + (uint32_t)j, y, &one[j]);
                        want_lead[j] = want_trail[j] = 0;
                        setup4_test_bounds((int)((x + (uint32_t)j + 3 * y) % 7),
                                           want[j] ? one[j].k0 : 0, want[j] ? one[j].count : 0,
                                           renderer->base_step, &t_in[j], &t_out[j]);
                        if (cut && want[j] &&
                            !ray_trim(renderer, &one[j], t_in[j], t_out[j], &want_lead[j],
                                      &want_trail[j]))
                            want[j] = 2;
                    }
                    ray_setup4_ortho(renderer, &view, &rays, row_sy, x, y, cut ? t_in : NULL,
                                     cut ? t_out : NULL, four, hit, lead, trail);
                    for (j = 0; j < 4; j++) {
                        int same = want[j] == hit[j];
                        if (same && want[j])
                            same = lead[j] == want_lead[j] && (want[j] == 2 || trail[j] == want_trail[j]);
                        if (same && want[j] == 1) {
                            same = one[j].count == four[j].count && one[j].k0 == four[j].k0;
                            for (a = 0; a < 3; a++)
                                same = same && one[j].base[a] == four[j].base[a] &&
                                       one[j].step[a] == four[j].step[a] &&
                                       one[j].last[a] == four[j].last[a] &&
                                       one[j].light[a] == four[j].light[a] &&
                                       one[j].inv_step[a] == four[j].inv_step[a] &&
                                       one[j].jump_inv[a] == four[j].jump_inv[a];
                        }
                        (*compared)++;
                        bad += !same;
                    }
                }
        }
    }
#else
    (void)renderer;
    (void)camera;
    (void)width;
    (void)height;
#endif
    return bad;
}

/* Rows per band of wcast_render_tile's pixel order. */
#define WCAST__BAND 4u

/* Marches n queued rays (n >= 1) through the eight lanes. */
static void run_packet(const wcast_renderer *r, const march_ctx *m, int adaptive,
                       const ray_in *rays_in, ray_out *rays_out, int n, uint64_t *per_level)
{
#if WCAST__AVX2
    packet_table[(r->isa == 2 ? 2 : 0) + (r->lane_loads != 0)][r->volume->sample_type - 1]
                [(adaptive != 0) * 4 + (m->skip_loop != 0) * 2 + (r->shading != 0)](
        m, rays_in, rays_out, n, per_level);
#else
    (void)r;
    (void)m;
    (void)adaptive;
    (void)rays_in;
    (void)rays_out;
    (void)n;
    (void)per_level;
#endif
}

/* Keeps points first .. last of the ray (0 <= first <= last < count). */
static void ray_keep(ray_in *ray, int64_t first, int64_t last)
{
    const int64_t trail = ray->count - 1 - last;
    int a;
    if (first > 0) {
        for (a = 0; a < 3; a++) ray->base[a] += first * ray->step[a];
        ray->k0 += first;
    }
    ray->count = last - first + 1;
    if (trail)
        for (a = 0; a < 3; a++) ray->last[a] = grid_coord(ray->base[a], ray->step[a], ray->count - 1);
}

/* Cuts a ray to the points between depths t_in and t_out (the occupancy
 * bounds: every point outside lies in an empty block, by the bounds'
 * margin, far more than the 1e-9 relative slack here for the rounding of
 * t / d). Returns 0 if no point is left; *lead and *trail are the points
 * dropped in front and behind. The march visits the same points as over
 * the whole ray, and ray_untrim counts them the same way. (One point more
 * cut at either end changes frames in test_caster; one point of slack at
 * each end, as before, cost neghip 512x512 8 %: a lane jumping once at each
 * end; keeping an adaptive ray's longest step behind t_out cost 5-8 %.) */
static int ray_trim(const wcast_renderer *r, ray_in *ray, double t_in, double t_out,
                    int64_t *lead, int64_t *trail)
{
    const double d = r->base_step, n = (double)ray->count;
    double zf, zl;
    int64_t first, last;
    *lead = ray->count;
    *trail = 0;
    if (!(t_in <= t_out)) return 0;
    /* grid indices of the bounds, clamped before conversion */
    zf = t_in / d - (double)ray->k0;
    zl = t_out / d - (double)ray->k0;
    zf = zf < -4.0 ? -4.0 : zf > n + 4.0 ? n + 4.0 : zf;
    zl = zl < -4.0 ? -4.0 : zl > n + 4.0 ? n + 4.0 : zl;
    first = ceil_int(zf - 1e-9 * (fabs(zf) + 1.0));
    last = floor_int(zl + 1e-9 * (fabs(zl) + 1.0));
    if (first < 0) first = 0;
    if (last > ray->count - 1) last = ray->count - 1;
    if (first > last) return 0;
    *lead = first;
    *trail = ray->count - 1 - last;
    ray_keep(ray, first, last);
    return 1;
}

/* Whether the grid point at 32.32 coordinates p lies in an empty block, by
 * the loops' rule (cell = floor of the position, clamped to the last cell;
 * block = cell / 2). (Axes spelled out, strides from the march context:
 * with a loop over the axes and the renderer's block_dims, GCC multiplied
 * the strides up for every point.) */
static inline int point_empty(const march_ctx *m, const int64_t p[3])
{
    const int32_t vx = (int32_t)((uint64_t)p[0] >> FIXED_SHIFT);
    const int32_t vy = (int32_t)((uint64_t)p[1] >> FIXED_SHIFT);
    const int32_t vz = (int32_t)((uint64_t)p[2] >> FIXED_SHIFT);
    const size_t bx = (uint32_t)(vx < m->cell_max[0] ? vx : m->cell_max[0]) >> WCAST__BLOCK_SHIFT;
    const size_t by = (uint32_t)(vy < m->cell_max[1] ? vy : m->cell_max[1]) >> WCAST__BLOCK_SHIFT;
    const size_t bz = (uint32_t)(vz < m->cell_max[2] ? vz : m->cell_max[2]) >> WCAST__BLOCK_SHIFT;
    return (m->block_empty[bx + m->block_dx * (by + m->block_dy * bz)] & WCAST__BLOCK_DIST_MASK) != 0;
}

/* For rays cut to the bounds that do not jump the gaps inside (march_ctx
 * skip_loop 0): cuts the cut ray further, to its first and last point in
 * an occupied block. Those two points depend only on the ray, not on the
 * bounds (which a tiling changes by its rounding and by which nodes it
 * bounds whole), so the samples, and the counts, are the same however the
 * frame is split. Returns 0 if no point is in an occupied block (then all
 * of the ray is *lead). The bounds are tight, so the two walks are short. */
static int ray_tighten(const march_ctx *m, ray_in *ray, int64_t *lead, int64_t *trail)
{
    int64_t first = 0, last = ray->count - 1, p[3];
    int a;
    /* (one point to the next by adding the step: the same integers as
     * grid_coord, without its products; so the walks end on the new
     * first and last points' coordinates, which ray_keep would compute) */
    for (a = 0; a < 3; a++) p[a] = ray->base[a];
    while (first <= last && point_empty(m, p)) {
        first++;
        for (a = 0; a < 3; a++) p[a] += ray->step[a];
    }
    if (first > last) {
        *lead += ray->count + *trail;
        *trail = 0;
        return 0;
    }
    if (first > 0) {
        for (a = 0; a < 3; a++) ray->base[a] = p[a];
        ray->k0 += first;
    }
    for (a = 0; a < 3; a++) p[a] = ray->last[a];
    while (point_empty(m, p)) {
        last--;
        for (a = 0; a < 3; a++) p[a] -= ray->step[a];
    }
    for (a = 0; a < 3; a++) ray->last[a] = p[a];
    *lead += first;
    *trail += ray->count - 1 - last;
    ray->count = last - first + 1;
    return 1;
}

/* The counts of a cut ray as the whole ray's: the dropped points are
 * empty-skipped (those behind only if the ray ran to its end), except
 * those behind that the ray's last step passed over: on the whole ray the
 * step from its last sample, at level L, skips 2^L - 1 points whatever
 * lies there, and the march then jumps the empty rest. */
static void ray_untrim(ray_out *res, int64_t lead, int64_t trail)
{
    int64_t over = res->beyond < trail ? res->beyond : trail;
    if (res->terminated) {
        res->skipped_empty += lead;
        return;
    }
    res->skipped_adaptive += over;
    res->skipped_empty += lead + trail - over;
}

/* Rays that hit wait in a queue of up to WCAST__PACKET (AVX2: the lanes'),
 * with their pixels and the points cut from them. */
typedef struct ray_queue {
    ray_in in[WCAST__PACKET];
    ray_out out[WCAST__PACKET];
    uint32_t x[WCAST__PACKET], y[WCAST__PACKET];
    int64_t lead[WCAST__PACKET], trail[WCAST__PACKET];
    int n;
} ray_queue;

/* A loop the rays of a tile can take, and its queue: the renderer's own,
 * or (route_rects) the uniform one for rays that meet no stepping block. */
typedef struct ray_path {
    march_ctx m;
    march_fn march;             /* without packets, one ray at a time */
    int adaptive;
    int tighten;                /* cut the rays to their occupied ends (ray_tighten) */
    int count_levels;           /* the caller asked for counters: count samples per level */
    ray_queue q;
} ray_path;

/* Marches the queued rays and writes their pixels and counts. */
static void run_queue(const wcast_renderer *r, ray_path *p, const wcast_frame *frame,
                      const float bg[4], wcast_counters *c)
{
    /* (the counts summed here: the pixel stores may alias the counters,
     * which finish_ray would then load and store for every ray) */
    int64_t terminated = 0, samples = 0, skipped_empty = 0, skipped_adaptive = 0;
    ray_queue *q = &p->q;
    int k;
    run_packet(r, &p->m, p->adaptive, q->in, q->out, q->n,
               p->count_levels ? c->samples_per_level : NULL);
    for (k = 0; k < q->n; k++) {
        ray_out *o = &q->out[k];
        ray_untrim(o, q->lead[k], q->trail[k]);
        terminated += o->terminated;
        samples += o->samples;
        skipped_empty += o->skipped_empty;
        skipped_adaptive += o->skipped_adaptive;
        ray_pixel(frame, q->x[k], q->y[k], bg, o);
    }
    c->rays += (uint64_t)q->n;
    c->rays_terminated += (uint64_t)terminated;
    c->samples += (uint64_t)samples;
    c->skipped_empty += (uint64_t)skipped_empty;
    c->skipped_adaptive += (uint64_t)skipped_adaptive;
    c->grid_points += (uint64_t)(samples + skipped_empty + skipped_adaptive);
    q->n = 0;
}

/* Routing (renderer.stepping_blocks): the pixels whose ray may meet a block
 * that can step, as screen rectangles, one per block: every orthographic
 * ray through a pixel outside them takes only level-0 samples in the
 * adaptive loop, so the uniform loop gives its pixel (empty gaps, which it
 * may sample, add nothing). Which loop a ray takes depends only on the
 * ray, never on the tiling, so neither do the counts. The block's points
 * (cells 2b .. 2b + 1, and the top face) lie in voxels 2b .. 2b + 2, grown
 * by more than the rays' fixed-point drift (2^-9 voxel); the rectangle is
 * its projection, grown by a quarter pixel for the rounding here. */
#define ROUTE_MARGIN (1.0 / 64.0)
#define ROUTE_APRON 0.25
/* Whether chunk pixel (x, y) is marked by route_mark. */
static inline int routed(const uint32_t *bits, uint32_t x, uint32_t y, uint32_t w)
{
    size_t at = (size_t)y * w + x;
    return (int)(bits[at >> 5] >> (at & 31) & 1u);
}

/* The path of the ray through chunk pixel (x, y) of a w-pixel-wide chunk:
 * path[0], or when routing (bits not NULL) path[1] if route_mark left the
 * pixel unmarked. */
static inline ray_path *path_of_ray(ray_path path[2], const uint32_t *bits, uint32_t x,
                                    uint32_t y, uint32_t w)
{
    return bits && !routed(bits, x, y, w) ? &path[1] : &path[0];
}

static double clamp_pixel(double x, uint32_t size)
{
    return x < -1.0 ? -1.0 : x > (double)size ? (double)size : x;
}

static void route_rects(const wcast_renderer *r, const wcast__view *view, int32_t (*rect)[4])
{
    const wcast_volume *v = r->volume;
    const double px = 0.5 * view->width / view->half_width;
    const double py = 0.5 * view->height / view->half_height;
    uint32_t k;
    int a;
    for (k = 0; k < r->stepping_count; k++) {
        const uint32_t *b = r->stepping_blocks + 3 * k;
        double across = 0.0, above = 0.0, wide = 0.0, high = 0.0, x, y;
        for (a = 0; a < 3; a++) {
            double lo = (double)b[a] * WCAST__BLOCK, hi = lo + WCAST__BLOCK;
            double centre, half;
            if (hi > (double)(v->dims[a] - 1)) hi = (double)(v->dims[a] - 1);
            centre = 0.5 * (lo + hi) * v->spacing[a] - view->plane_centre[a];
            half = (0.5 * (hi - lo) + ROUTE_MARGIN) * v->spacing[a];
            across += centre * view->right[a];
            above += centre * view->up[a];
            wide += half * fabs(view->right[a]);
            high += half * fabs(view->up[a]);
        }
        /* pixel x's ray is at across = (2 (x + 0.5) / width - 1) half_width */
        x = (across / view->half_width + 1.0) * 0.5 * view->width - 0.5;
        y = (1.0 - above / view->half_height) * 0.5 * view->height - 0.5;
        /* (clamped to just outside the frame before the conversions) */
        rect[k][0] = (int32_t)ceil_int(clamp_pixel(x - wide * px - ROUTE_APRON, view->width));
        rect[k][1] = (int32_t)floor_int(clamp_pixel(x + wide * px + ROUTE_APRON, view->width));
        rect[k][2] = (int32_t)ceil_int(clamp_pixel(y - high * py - ROUTE_APRON, view->height));
        rect[k][3] = (int32_t)floor_int(clamp_pixel(y + high * py + ROUTE_APRON, view->height));
    }
}

/* The chunk's routing bits (1: the ray may meet a stepping block), row-major. */
static void route_mark(const int32_t (*rect)[4], uint32_t n, uint32_t x0, uint32_t y0, uint32_t w,
                       uint32_t h, uint32_t *bits)
{
    uint32_t k;
    memset(bits, 0, ((size_t)w * h + 31) / 32 * sizeof *bits);
    for (k = 0; k < n; k++) {
        int64_t xa = rect[k][0] > (int32_t)x0 ? rect[k][0] : (int64_t)x0;
        int64_t xb = rect[k][1] < (int64_t)x0 + w - 1 ? rect[k][1] : (int64_t)x0 + w - 1;
        int64_t ya = rect[k][2] > (int32_t)y0 ? rect[k][2] : (int64_t)y0;
        int64_t yb = rect[k][3] < (int64_t)y0 + h - 1 ? rect[k][3] : (int64_t)y0 + h - 1;
        int64_t x, y;
        for (y = ya; y <= yb; y++)
            for (x = xa; x <= xb; x++) {
                size_t at = (size_t)(y - y0) * w + (size_t)(x - x0);
                bits[at >> 5] |= 1u << (at & 31);
            }
    }
}

void wcast__renderer_use_bounds(wcast_renderer *renderer, uint32_t on)
{
    renderer->use_bounds = on != 0;
}

wcast_status wcast_render_tile(const wcast_renderer *renderer, const wcast_camera *camera,
                               const wcast_frame *frame, uint32_t tile_x, uint32_t tile_y,
                               uint32_t tile_width, uint32_t tile_height,
                               wcast_counters *counters, wcast_error *err)
{
    wcast_status st;
    wcast__view view;
    /* path[0]: the renderer's loop; path[1]: the uniform loop for routed rays */
    ray_path path[2];
    wcast_counters c;
    const float *bg;
    uint8_t miss[4];
    ray_frame rays;
    uint32_t x, y, chunk_x, chunk_y, k;
    int packets, setup4, skip, bounds, counting, routing;
    int32_t rect[WCAST__ROUTE_BLOCKS][4];
    uint32_t route_bits[(WCAST__BOUNDS_WIDE * WCAST__BOUNDS_WIDE + 31) / 32];
    const uint32_t *route; /* route_bits when routing, else NULL (path_of_ray) */
    /* the occupancy bounds of the current chunk's pixels: here, or the
     * whole tile's in `wide` */
    double stack_in[WCAST__BOUNDS_TILE * WCAST__BOUNDS_TILE];
    double stack_out[WCAST__BOUNDS_TILE * WCAST__BOUNDS_TILE];
    double *t_in = stack_in, *t_out = stack_out, *wide = NULL;
    uint32_t chunk_side = WCAST__BOUNDS_TILE;
    /* The bounds' walk with 512-bit vectors on AMD's AVX-512 cores, which
     * keep their clock for them (Zen 5, VTK scene, neghip uniform +
     * skipping, 1 thread: the walk's share of the frame at 512x512 5.6 ->
     * 4.6 %, at 150x150 8.1-8.9 -> 7.8-7.9 %); on Intel's, where 512-bit
     * arithmetic can lower the clock for the whole frame, the AVX2 one. */
    uint32_t walk_isa;

    if ((st = wcast__render_check(renderer, camera, frame, err)) != WCAST_OK) return st;
    walk_isa = renderer->isa >= 2 && !renderer->lane_loads ? 1u : renderer->isa;
    if (tile_width == 0 || tile_height == 0 || tile_x >= frame->width ||
        tile_y >= frame->height || tile_width > frame->width - tile_x ||
        tile_height > frame->height - tile_y)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "tile %ux%u at (%u, %u) is empty or not inside the %ux%u frame",
                           (unsigned)tile_width, (unsigned)tile_height, (unsigned)tile_x,
                           (unsigned)tile_y, (unsigned)frame->width, (unsigned)frame->height);
    wcast__view_setup(camera, renderer->volume, frame->width, frame->height, &view);
    skip = renderer->skip_empty && !renderer->nothing_to_skip;
    bounds = renderer->use_bounds && skip && renderer->occupancy.levels &&
             view.projection == WCAST_PROJECTION_ORTHOGRAPHIC;
    routing = bounds && renderer->stepping_count > 0;
    /* Without counters, a ray outside the bounds is only its background
     * pixel: no set-up to count its points (neghip skipping 1 thread:
     * 512x512 4 %, 150x150 2.5 % of the frame); and the packets count no
     * samples per level (ray_path.count_levels). */
    counting = counters != NULL;
    for (k = 0; k < 2; k++) {
        ray_path *p = &path[k];
        march_setup(renderer, &p->m);
        p->adaptive = k == 0 && renderer->adaptive_loop;
        /* Rays cut to the bounds jump the gaps between only where that pays;
         * the adaptive loop always looks blocks up (they hold its levels). */
        p->m.skip_loop = skip && (!bounds || renderer->jump_empty || p->adaptive);
        /* (isa 2 differs only in the packet loops) */
        p->march = wcast__march_table[renderer->isa >= 1 && WCAST__AVX2 ? 1 : 0]
                              [renderer->volume->sample_type - 1]
                              [(p->adaptive != 0) * 4 + (p->m.skip_loop != 0) * 2 +
                               (renderer->shading != 0)];
        /* (every orthographic ray takes ray_frame's step, jump_inv and light) */
        p->m.shared_direction = view.projection == WCAST_PROJECTION_ORTHOGRAPHIC;
        /* Rays cut to the bounds that sample the gaps are cut to their
         * occupied ends, for counts that do not depend on the tiling. Where
         * nothing is counted (no counters, no per-pixel samples or levels)
         * the points between are sampled instead: in empty blocks every
         * table entry is exactly 0, so the pixels are the same (neghip
         * 512x512 uniform + skipping, one thread: 5 % faster). */
        p->tighten = bounds && !p->m.skip_loop &&
                     (counting || frame->samples || frame->mean_level);
        p->count_levels = counting;
        p->q.n = 0;
    }
    route = routing ? route_bits : NULL;
    if (routing) route_rects(renderer, &view, rect);
    ray_frame_setup(renderer, &view, &rays);
    wcast_counters_init(&c);
    bg = renderer->background;
    packets = packet_ok(renderer);
    /* (the packet loops' renderers have AVX2; ray_frame_setup ran) */
    setup4 = packets && view.projection == WCAST_PROJECTION_ORTHOGRAPHIC;
    (void)setup4;

    {
        /* A missing ray's pixel: the background over nothing. */
        float keep = bg[3];
        miss[0] = to_byte(keep * bg[0]);
        miss[1] = to_byte(keep * bg[1]);
        miss[2] = to_byte(keep * bg[2]);
        miss[3] = to_byte(0.0f + keep);
    }

    /* A tile a little larger than a stack chunk is bounded in one walk: a
     * chunk's walk visits the nodes along its edges again, and judges them
     * on their clipped rectangles (neghip skipping 1 thread, one 150x150
     * tile against nine chunks: 1.81 -> 1.72 ms, shaded 1 %). */
    if (bounds && (tile_width > WCAST__BOUNDS_TILE || tile_height > WCAST__BOUNDS_TILE) &&
        tile_width <= WCAST__BOUNDS_WIDE && tile_height <= WCAST__BOUNDS_WIDE) {
        wide = (double *)wcast__malloc(&renderer->alloc,
                                       2 * sizeof *wide * (size_t)tile_width * tile_height);
        if (wide) {
            t_in = wide;
            t_out = wide + (size_t)tile_width * tile_height;
            chunk_side = WCAST__BOUNDS_WIDE;
        }
    }

    /* In chunks of at most chunk_side^2 pixels, each with its bounds. */
    for (chunk_y = tile_y; chunk_y < tile_y + tile_height; chunk_y += chunk_side)
    for (chunk_x = tile_x; chunk_x < tile_x + tile_width; chunk_x += chunk_side) {
    const uint32_t chunk_w = tile_x + tile_width - chunk_x < chunk_side
                                 ? tile_x + tile_width - chunk_x : chunk_side;
    const uint32_t chunk_h = tile_y + tile_height - chunk_y < chunk_side
                                 ? tile_y + tile_height - chunk_y : chunk_side;
    const uint32_t end_x = chunk_x + chunk_w;
    if (bounds)
        wcast__occupancy_bounds(&renderer->occupancy, renderer->volume, &view, walk_isa,
                                chunk_x, chunk_y, chunk_w, chunk_h, t_in, t_out);
    if (routing)
        route_mark((const int32_t(*)[4])rect, renderer->stepping_count, chunk_x, chunk_y, chunk_w,
                   chunk_h, route_bits);
    /* Pixels in bands of WCAST__BAND rows, four columns of the band's rows
     * at a time: the queue then holds 4 x 2 pixel blocks, and so does each
     * packet of eight lanes. Its rays are closer on screen than eight of
     * one row, so their lengths differ less and fewer lanes idle until
     * the longest ends (neghip skipping 1 thread, against rows of eight:
     * 150x150 2.80 -> 2.67 ms, 512x512 shaded 48.6 -> 45.1 ms; bands of 4
     * rows 1-2 % faster than of 2; 2 x 4 blocks were slower). */
    uint32_t band_y, group_x, band_row;
    for (band_y = chunk_y; band_y < chunk_y + chunk_h; band_y += WCAST__BAND) {
    const uint32_t band_rows = chunk_y + chunk_h - band_y < WCAST__BAND ? chunk_y + chunk_h - band_y
                                                                       : WCAST__BAND;
    int64_t spans[WCAST__BAND][2];
    double band_sy[WCAST__BAND];
    for (band_row = 0; band_row < band_rows; band_row++) {
        y = band_y + band_row;
        spans[band_row][0] = 0;
        spans[band_row][1] = (int64_t)frame->width;
        band_sy[band_row] = (1.0 - 2.0 * ((double)y + 0.5) / view.height) * view.half_height;
        if (view.projection == WCAST_PROJECTION_ORTHOGRAPHIC)
            ortho_row_span(renderer, &view, y, &spans[band_row][0], &spans[band_row][1]);
        else
            persp_row_span(&rays, &view, band_sy[band_row], &spans[band_row][0], &spans[band_row][1]);
    }
    for (group_x = chunk_x; group_x < end_x; group_x += 4)
    for (band_row = 0; band_row < band_rows; band_row++) {
        const uint32_t group_end = end_x - group_x < 4 ? end_x : group_x + 4;
        const int64_t span_first = spans[band_row][0], span_last = spans[band_row][1];
        const double row_sy = band_sy[band_row];
        uint8_t *row;
        const double *row_in, *row_out;
        y = band_y + band_row;
        row = frame->rgba + frame->rgba_stride * y;
        /* (indexed by x - chunk_x) */
        row_in = t_in + (size_t)(y - chunk_y) * chunk_w;
        row_out = t_out + (size_t)(y - chunk_y) * chunk_w;
        for (x = group_x; x < group_end; x++) {
            ray_out res;
            memset(&res, 0, sizeof res);
            res.transmittance = 1.0f;
#if WCAST__AVX2
            if (setup4 && x + 3 < group_end && (int64_t)x >= span_first &&
                (int64_t)x + 3 <= span_last) {
                /* Four orthographic rays set up at once (the same rays), in place
                 * at the end of the queue, which the hits are then packed into. */
                ray_in *four, four_routed[4];
                int hit[4], j;
                int64_t lead4[4], trail4[4];
                const double *in4 = row_in + (x - chunk_x), *out4 = row_out + (x - chunk_x);
                if (bounds && !(in4[0] <= out4[0]) && !(in4[1] <= out4[1]) &&
                    !(in4[2] <= out4[2]) && !(in4[3] <= out4[3])) {
                    /* Four rays that meet no occupied block (about half of a
                     * typical frame's): every point is empty-skipped and the
                     * pixel is the background, so only their point counts are
                     * needed, not the rays. */
                    int64_t counts[4];
                    if (!counting) {
                        for (j = 0; j < 4; j++) background_pixel(frame, row, x + (uint32_t)j, y, miss);
                        x += 3;
                        continue;
                    }
                    ray_count4_ortho(renderer, &view, &rays, row_sy, x, y, counts, hit);
                    for (j = 0; j < 4; j++) {
                        c.rays++;
                        c.rays_hit += (uint64_t)hit[j];
                        c.skipped_empty += (uint64_t)counts[j];
                        c.grid_points += (uint64_t)counts[j];
                        background_pixel(frame, row, x + (uint32_t)j, y, miss);
                    }
                    x += 3;
                    continue;
                }
                /* Without routing, in place at the end of the renderer's queue. */
                if (!routing && path[0].q.n + 4 > WCAST__PACKET) run_queue(renderer, &path[0], frame, bg, &c);
                four = routing ? four_routed : path[0].q.in + path[0].q.n;
                /* (set up and cut in place: lead4 and trail4 likewise) */
                ray_setup4_ortho(renderer, &view, &rays, row_sy, x, y, bounds ? in4 : NULL,
                                 bounds ? out4 : NULL, four, hit, lead4, trail4);
                for (j = 0; j < 4; j++) {
                    const uint32_t xj = x + (uint32_t)j;
                    ray_path *p;
                    ray_queue *q;
                    if (!hit[j]) {
                        finish_ray(frame, xj, y, bg, &res, &c);
                        continue;
                    }
                    p = path_of_ray(path, route, xj - chunk_x, y - chunk_y, chunk_w);
                    q = &p->q;
                    c.rays_hit++;
                    if (hit[j] != 2 && p->tighten && !ray_tighten(&p->m, &four[j], &lead4[j], &trail4[j]))
                        hit[j] = 2; /* no point of the span in an occupied block */
                    if (hit[j] == 2) {
                        /* every point empty */
                        res.skipped_empty = lead4[j];
                        finish_ray(frame, xj, y, bg, &res, &c);
                        res.skipped_empty = 0;
                        continue;
                    }
                    q->lead[q->n] = lead4[j];
                    q->trail[q->n] = trail4[j];
                    if (&four[j] != &q->in[q->n]) q->in[q->n] = four[j];
                    q->y[q->n] = y;
                    q->x[q->n++] = xj;
                    /* (in place, the queue fills only at the last of the four) */
                    if (q->n == WCAST__PACKET) run_queue(renderer, p, frame, bg, &c);
                }
                x += 3;
                continue;
            }
#endif
            if ((int64_t)x < span_first || (int64_t)x > span_last ||
                (bounds && !counting && !(row_in[x - chunk_x] <= row_out[x - chunk_x]))) {
                /* Certain to miss, or (uncounted) to meet no occupied block:
                 * what ray_setup's miss, or ray_trim's empty ray, would write. */
                c.rays++;
                background_pixel(frame, row, x, y, miss);
                continue;
            }
            {
                ray_path *p = path_of_ray(path, route, x - chunk_x, y - chunk_y, chunk_w);
                ray_queue *q = &p->q;
                ray_in *ray = &q->in[q->n];
                if (!ray_setup(renderer, &view, &rays, row_sy, x, y, ray)) {
                    finish_ray(frame, x, y, bg, &res, &c);
                    continue;
                }
                c.rays_hit++;
                q->lead[q->n] = q->trail[q->n] = 0;
                if (bounds && (!ray_trim(renderer, ray, row_in[x - chunk_x], row_out[x - chunk_x],
                                         &q->lead[q->n], &q->trail[q->n]) ||
                               (p->tighten &&
                                !ray_tighten(&p->m, ray, &q->lead[q->n], &q->trail[q->n])))) {
                    res.skipped_empty = q->lead[q->n];
                    finish_ray(frame, x, y, bg, &res, &c);
                    res.skipped_empty = 0;
                    continue;
                }
                if (!packets) {
                    /* (the queue holds this one ray, never counted in it) */
                    p->march(&p->m, ray, &res, c.samples_per_level);
                    ray_untrim(&res, q->lead[q->n], q->trail[q->n]);
                    finish_ray(frame, x, y, bg, &res, &c);
                    continue;
                }
                q->y[q->n] = y;
                q->x[q->n++] = x;
                if (q->n == WCAST__PACKET) run_queue(renderer, p, frame, bg, &c);
            }
        }
    }
    }
    for (k = 0; k < 2; k++)
        if (path[k].q.n) run_queue(renderer, &path[k], frame, bg, &c);
    }
    wcast__free(&renderer->alloc, wide);
    if (counters) *counters = c;
    return wcast__ok(err);
}

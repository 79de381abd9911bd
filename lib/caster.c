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
 * scalar loops (one ray at a time; the only ones without AVX2) and, on
 * AVX2 CPUs, packets of eight rays of a row, one per vector lane, each
 * lane on its own grid point (packet_*). The packets repeat the scalar
 * operations lane by lane, so images and counters are the same bits
 * (test_caster compares them in every mode, type and view); they overlap
 * eight compositing chains and interpolate eight samples per instruction.
 */
#include "internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

#if defined(__SSE2__)
#include <emmintrin.h>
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
    if (o->shading > 1)
        return wcast__fail(err, WCAST_ERR_INVALID, "shading (%u) is a boolean: 0 or 1",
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
    if (st != WCAST_OK) {
        wcast_renderer_destroy(r);
        return st;
    }
    *out = r;
    return wcast__ok(err);
}

/* ---- the ray march --------------------------------------------------------- */

/* What every ray of a tile shares, gathered once. */
typedef struct march_ctx {
    const void *voxels;
    const wcast_index *index;
    const float *tables;        /* entry e, level l at tables + l * level_stride + 4 * e */
    const uint8_t *level_cap;
    const uint8_t *block_empty;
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

/* Per type, one loop per mode (adaptive, skip_empty, shading), so a loop
 * carries no mode tests, and the unshaded ones no function call (which
 * would force the loop's floats out of registers). */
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
#define DEFINE_LOOPS(ISA, ATTR, SUFFIX, TYPE)                                              \
    DEFINE_SHADE(ISA, ATTR, SUFFIX, TYPE)                                                  \
    DEFINE_VARIANTS(DEFINE_MARCH, ISA, ATTR, SUFFIX, TYPE)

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
/* The packet loops (below) are compiled a third time for CPUs with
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

#if WCAST__AVX2
#include <immintrin.h>

/* ---- packets of eight rays (AVX2) ----------------------------------------- */

/* On volumes that pass packet_ok, AVX2 renderers march eight rays of a row
 * at once, one ray per lane: each lane keeps its own grid point i, so it
 * takes exactly its ray's samples, steps and empty-space skips, with the
 * scalar loop's operations lane by lane (no FMA, exact conversions): the
 * same bits and counters as the scalar loops (test_isa_variants). The
 * compositing chains of eight rays then overlap, and one instruction does
 * eight interpolations. Differences from the scalar loop, none visible in
 * the result: a lane in an empty block jumps by a cheaper (shorter) bound
 * of its empty box, and lanes without work are masked. */
#define WCAST__LANES 8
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


/* The 8 high (or low) 32-bit halves of the 64-bit lanes of a (rays 0..3)
 * and b (rays 4..7), in ray order. */
#define PACKET_HALVES(a, b, IMM)                                                           \
    _mm256_permute4x64_epi64(_mm256_castps_si256(_mm256_shuffle_ps(                        \
                                 _mm256_castsi256_ps(a), _mm256_castsi256_ps(b), (IMM))),  \
                             0xd8)
#define PACKET_HIGH(a, b) PACKET_HALVES(a, b, 0xdd)
#define PACKET_LOW(a, b) PACKET_HALVES(a, b, 0x88)

/* (float)u of unsigned 32-bit lanes, rounded like the scalar conversion:
 * both halves convert exactly and their sum rounds once. */
WCAST__AVX2_ATTR static inline __m256 packet_u32_to_float_avx2(__m256i u)
{
    __m256 hi = _mm256_cvtepi32_ps(_mm256_srli_epi32(u, 16));
    __m256 lo = _mm256_cvtepi32_ps(_mm256_and_si256(u, _mm256_set1_epi32(0xffff)));
    return _mm256_add_ps(_mm256_mul_ps(hi, _mm256_set1_ps(65536.0f)), lo);
}
#if WCAST__AVX512
/* The same correctly rounded conversion in one instruction. */
WCAST__AVX512_ATTR static inline __m256 packet_u32_to_float_avx512(__m256i u)
{
    return _mm256_cvtepu32_ps(u);
}
#define packet_u32_to_float_avx512_loads packet_u32_to_float_avx512
#endif
/* (the loops that load lane by lane convert as the AVX2 ones) */
#define packet_u32_to_float_avx2_loads packet_u32_to_float_avx2

/* Gathers, or lane-by-lane loads of the same words. On AMD CPUs vpgatherdd
 * is microcode: on Zen 1 an eight-lane gather of words in L1 takes 8.2 ns,
 * eight scalar loads and inserts 3.7 ns. There the renderer runs the
 * packet_avx2_loads_* or packet_avx512_loads_* loops (renderer.lane_loads),
 * whose `loads` argument is 1 (a constant, so each of these picks its form
 * when compiled). */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256i packet_load_lanes(
    const void *base, const int32_t at[WCAST__LANES], int32_t offset, int scale)
{
    const unsigned char *b = (const unsigned char *)base;
    int32_t w[WCAST__LANES];
    __m128i lo, hi;
    int l;
    WCAST__UNROLL for (l = 0; l < WCAST__LANES; l++)
        memcpy(&w[l], b + ((ptrdiff_t)at[l] + offset) * scale, sizeof w[l]);
    lo = _mm_insert_epi32(_mm_insert_epi32(_mm_insert_epi32(_mm_cvtsi32_si128(w[0]), w[1], 1), w[2], 2),
                          w[3], 3);
    hi = _mm_insert_epi32(_mm_insert_epi32(_mm_insert_epi32(_mm_cvtsi32_si128(w[4]), w[5], 1), w[6], 2),
                          w[7], 3);
    return _mm256_inserti128_si256(_mm256_castsi128_si256(lo), hi, 1);
}
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256i packet_loads(
    const void *base, __m256i at, int scale)
{
    int32_t a[WCAST__LANES];
    _mm256_storeu_si256((__m256i *)(void *)a, at);
    return packet_load_lanes(base, a, 0, scale);
}
/* The 32-bit words at base + at * scale (scale 1, 2 or 4). */
#define PACKET_GATHER(loads, base, at, scale)                                              \
    ((loads) ? packet_loads((base), (at), (scale))                                          \
             : _mm256_i32gather_epi32((const int *)(const void *)(base), (at), (scale)))
/* ... on the lanes of `on`, 0 on the others. The loads read those at
 * offset 0: callers gather masked only when some lane has an inner cell,
 * so the volume has at least four samples per axis. */
#define PACKET_GATHER_MASKED(loads, base, at, on, scale)                                   \
    ((loads) ? _mm256_and_si256(packet_loads((base), _mm256_and_si256((at), (on)), (scale)), (on)) \
             : _mm256_mask_i32gather_epi32(_mm256_setzero_si256(),                          \
                                           (const int *)(const void *)(base), (at), (on), (scale)))
#define PACKET_GATHER_PS(loads, base, at)                                                  \
    _mm256_castsi256_ps(PACKET_GATHER(loads, base, at, 4))
#define PACKET_GATHER_MASKED_PS(loads, base, at, on)                                       \
    _mm256_castsi256_ps(PACKET_GATHER_MASKED(loads, base, at, on, 4))

/* (int, frac) += (step_int, step_frac) as 32.32 halves, with the carry:
 * exact modulo 2^64, like base + i * step. */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_step_add(
    __m256i *pos_int, __m256i *pos_frac, __m256i step_int, __m256i step_frac)
{
    const __m256i sign = _mm256_set1_epi32(INT32_MIN);
    __m256i f = _mm256_add_epi32(*pos_frac, step_frac);
    __m256i carry = _mm256_cmpgt_epi32(_mm256_xor_si256(*pos_frac, sign), _mm256_xor_si256(f, sign));
    *pos_int = _mm256_sub_epi32(_mm256_add_epi32(*pos_int, step_int), carry);
    *pos_frac = f;
}

/* packet_step_add of 2^L steps: the step shifted left by L (per lane) as
 * a 64-bit number (its high word takes the low word's top L bits; a shift
 * by 32 gives 0), exact like base + i * step. */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_step_add_shifted(
    __m256i *pos_int, __m256i *pos_frac, __m256i step_int, __m256i step_frac, __m256i shift)
{
    const __m256i back = _mm256_sub_epi32(_mm256_set1_epi32(32), shift);
    packet_step_add(pos_int, pos_frac,
                    _mm256_or_si256(_mm256_sllv_epi32(step_int, shift), _mm256_srlv_epi32(step_frac, back)),
                    _mm256_sllv_epi32(step_frac, shift));
}

/* base + i * step for 64-bit lanes (i: the low 32 bits of each lane, >= 0),
 * exact modulo 2^64 like grid_coord. */
WCAST__AVX2_ATTR static inline __m256i packet_coord(__m256i base, __m256i step, __m256i i)
{
    __m256i low = _mm256_mul_epu32(i, step);
    __m256i high = _mm256_mul_epu32(i, _mm256_srli_epi64(step, 32));
    return _mm256_add_epi64(base, _mm256_add_epi64(low, _mm256_slli_epi64(high, 32)));
}

/* The y and z steps of the scalar trilinear formula from the four rows'
 * x interpolations, scaled (integer samples: by 2^-14, the x weights' sum). */
WCAST__AVX2_ATTR static inline __m256 packet_yz(__m256 x00, __m256 x10, __m256 x01, __m256 x11,
                                                __m256 fy, __m256 fz, __m256 scale)
{
    const __m256 one = _mm256_set1_ps(1.0f);
    __m256 gy = _mm256_sub_ps(one, fy), gz = _mm256_sub_ps(one, fz);
    __m256 y0 = _mm256_add_ps(_mm256_mul_ps(x00, gy), _mm256_mul_ps(x10, fy));
    __m256 y1 = _mm256_add_ps(_mm256_mul_ps(x01, gy), _mm256_mul_ps(x11, fy));
    return _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(y0, gz), _mm256_mul_ps(y1, fz)), scale);
}

/* Where the rows (y, z) = 00, 10, 01, 11 of the lanes' cells start: c,
 * c + sy, c + sz, c + sy + sz. */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_row_starts(
    __m256i c, __m256i sy, __m256i sz, __m256i row[4])
{
    row[0] = c;
    row[1] = _mm256_add_epi32(c, sy);
    row[2] = _mm256_add_epi32(c, sz);
    row[3] = _mm256_add_epi32(row[1], sz);
}

/* The words at the rows' starts (in samples; scale: bytes per sample).
 * Loaded lane by lane, one store of c serves all four rows. */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_gather_rows(
    int loads, const void *base, __m256i c, __m256i sy, __m256i sz, int scale, __m256i words[4])
{
    int q;
    if (loads) {
        const int32_t y = _mm256_cvtsi256_si32(sy), z = _mm256_cvtsi256_si32(sz);
        const int32_t offsets[4] = {0, y, z, y + z};
        int32_t at[WCAST__LANES];
        _mm256_storeu_si256((__m256i *)(void *)at, c);
        WCAST__UNROLL for (q = 0; q < 4; q++) words[q] = packet_load_lanes(base, at, offsets[q], scale);
    } else {
        __m256i row[4];
        packet_row_starts(c, sy, sz, row);
        /* (the gather's scale must be a literal) */
        WCAST__UNROLL for (q = 0; q < 4; q++)
            words[q] = scale == 1 ? _mm256_i32gather_epi32((const int *)base, row[q], 1)
                                  : _mm256_i32gather_epi32((const int *)base, row[q], 2);
    }
}

/* The rows of the lanes' cells: rows (y, z) = 00, 10, 01, 11 start at c,
 * c + sy, c + sz, c + sy + sz, and x, x + 1 sit side by side, so one 32-bit
 * gather per row fetches both (as its top two bytes). */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_row_words_u8(
    int loads, const uint8_t *v, __m256i c, __m256i sy, __m256i sz, __m256i words[4])
{
    /* The word at c - 2 ends with bytes c, c + 1, so it never reads past the
     * last voxel; the caller sees that c >= 2. */
    packet_gather_rows(loads, v, _mm256_sub_epi32(c, _mm256_set1_epi32(2)), sy, sz, 1, words);
}

/* The corners of the lanes' cells (x + 2y + 4z) as floats. */
WCAST__AVX2_ATTR static inline void packet_corners_u8(int loads, const uint8_t *v, __m256i c,
                                                       __m256i sy, __m256i sz, __m256 k[8])
{
    const __m256i low = _mm256_set1_epi32(0xff);
    __m256i w[4];
    int q;
    packet_row_words_u8(loads, v, c, sy, sz, w);
    WCAST__UNROLL for (q = 0; q < 4; q++) {
        k[2 * q] = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(w[q], 16), low));
        k[2 * q + 1] = _mm256_cvtepi32_ps(_mm256_srli_epi32(w[q], 24));
    }
}

/* 16-bit samples: the word at sample c holds c (low half) and c + 1, so
 * each row's gather is already the pair its x sum multiplies. */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_row_words16(
    int loads, const void *v, __m256i c, __m256i sy, __m256i sz, __m256i words[4])
{
    packet_gather_rows(loads, v, c, sy, sz, 2, words);
}

#define DEFINE_PACKET_CORNERS16(SUFFIX, TYPE, LOW, HIGH, SIGNED_PAIRS, OFFSET)              \
    WCAST__AVX2_ATTR static inline void packet_corners_words_##SUFFIX(const __m256i w[4],  \
                                                                      __m256 k[8])         \
    {                                                                                      \
        int q;                                                                             \
        WCAST__UNROLL for (q = 0; q < 4; q++) {                                            \
            k[2 * q] = _mm256_cvtepi32_ps(LOW(w[q]));                                      \
            k[2 * q + 1] = _mm256_cvtepi32_ps(HIGH(w[q]));                                 \
        }                                                                                  \
    }                                                                                      \
    WCAST__AVX2_ATTR static inline void packet_corners_##SUFFIX(                           \
        int loads, const TYPE *v, __m256i c, __m256i sy, __m256i sz, __m256 k[8])          \
    {                                                                                      \
        __m256i w[4];                                                                      \
        packet_row_words16(loads, v, c, sy, sz, w);                                        \
        packet_corners_words_##SUFFIX(w, k);                                               \
    }                                                                                      \
    /* The trilinear value from the rows' words: one vpmaddwd per row gives   */         \
    /* k0 (2^14 - w) + k1 w exactly (below 2^30), the scalar loop's integer   */         \
    /* sums; uint16 pairs are made signed first and the offset added back.    */         \
    WCAST__AVX2_ATTR static inline __m256 packet_value_words_##SUFFIX(const __m256i w[4],  \
                                                                      __m256i pairs,       \
                                                                      __m256 fy, __m256 fz) \
    {                                                                                      \
        __m256 x[4];                                                                       \
        int q;                                                                             \
        WCAST__UNROLL for (q = 0; q < 4; q++)                                              \
            x[q] = _mm256_cvtepi32_ps(_mm256_add_epi32(                                    \
                _mm256_madd_epi16(SIGNED_PAIRS(w[q]), pairs), _mm256_set1_epi32(OFFSET))); \
        return packet_yz(x[0], x[1], x[2], x[3], fy, fz, _mm256_set1_ps(XWEIGHT_SCALE));  \
    }
#define PACKET_LOW_I16(w) _mm256_srai_epi32(_mm256_slli_epi32((w), 16), 16)
#define PACKET_HIGH_I16(w) _mm256_srai_epi32((w), 16)
#define PACKET_LOW_U16(w) _mm256_and_si256((w), _mm256_set1_epi32(0xffff))
#define PACKET_HIGH_U16(w) _mm256_srli_epi32((w), 16)
#define PACKET_SIGNED_I16(w) (w)
/* (u - 2^15 for both halves; the weights sum to 2^14, so + 2^29 after) */
#define PACKET_SIGNED_U16(w) _mm256_xor_si256((w), _mm256_set1_epi32((int32_t)0x80008000u))
DEFINE_PACKET_CORNERS16(i16, int16_t, PACKET_LOW_I16, PACKET_HIGH_I16, PACKET_SIGNED_I16, 0)
DEFINE_PACKET_CORNERS16(u16, uint16_t, PACKET_LOW_U16, PACKET_HIGH_U16, PACKET_SIGNED_U16,
                        (int32_t)1 << 29)

WCAST__AVX2_ATTR static inline void packet_corners_f32(int loads, const float *v, __m256i c,
                                                        __m256i sy, __m256i sz, __m256 k[8])
{
    const __m256i one = _mm256_set1_epi32(1);
    __m256i row[4];
    int q;
    packet_row_starts(c, sy, sz, row);
    WCAST__UNROLL for (q = 0; q < 4; q++) {
        k[2 * q] = PACKET_GATHER_PS(loads, v, row[q]);
        k[2 * q + 1] = PACKET_GATHER_PS(loads, v, _mm256_add_epi32(row[q], one));
    }
}

/* Shaded bytes read the corners as the words at c - 1 (c - 1 .. c + 2 of
 * each row: the x neighbours of the gradient come with them), when every
 * lane has 1 <= c < the last cell (whose top row would end one byte past
 * the volume). Other types: never. */
#define PACKET_WIDE_OK_u8(c, last)                                                         \
    (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_or_si256(                               \
         _mm256_cmpgt_epi32(_mm256_set1_epi32(1), (c)),                                    \
         _mm256_cmpgt_epi32((c), _mm256_set1_epi32((last) - 1))))) == 0)
#define PACKET_WIDE_OK_i16(c, last) ((void)(last), 0)
#define PACKET_WIDE_OK_u16(c, last) ((void)(last), 0)
#define PACKET_WIDE_OK_f32(c, last) ((void)(last), 0)
WCAST__AVX2_ATTR static inline void packet_rows_wide_u8(int loads, const uint8_t *v, __m256i c,
                                                         __m256i sy, __m256i sz, __m256i words[4])
{
    packet_gather_rows(loads, v, _mm256_sub_epi32(c, _mm256_set1_epi32(1)), sy, sz, 1, words);
}
/* The corners k[8] from those words: bytes 1 and 2 of each (stage B takes
 * them only for the turns it shades). */
WCAST__AVX2_ATTR static inline void packet_corners_from_wide_u8(const __m256i words[4], __m256 k[8])
{
    const __m256i low = _mm256_set1_epi32(0xff);
    int q;
    WCAST__UNROLL for (q = 0; q < 4; q++) {
        const __m256i w = words[q];
        k[2 * q] = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(w, 8), low));
        k[2 * q + 1] = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(w, 16), low));
    }
}
#define PACKET_ROWS_WIDE_u8 packet_rows_wide_u8
#define PACKET_ROWS_WIDE_OTHER(loads, v, c, sy, sz, words) ((void)(loads), (void)(v), (void)(words))
#define PACKET_ROWS_WIDE_i16 PACKET_ROWS_WIDE_OTHER
#define PACKET_ROWS_WIDE_u16 PACKET_ROWS_WIDE_OTHER
#define PACKET_ROWS_WIDE_f32 PACKET_ROWS_WIDE_OTHER
#define PACKET_CORNERS_FROM_WIDE_u8 packet_corners_from_wide_u8
#define PACKET_CORNERS_FROM_WIDE_OTHER(words, k) ((void)(words), (void)(k))
#define PACKET_CORNERS_FROM_WIDE_i16 PACKET_CORNERS_FROM_WIDE_OTHER
#define PACKET_CORNERS_FROM_WIDE_u16 PACKET_CORNERS_FROM_WIDE_OTHER
#define PACKET_CORNERS_FROM_WIDE_f32 PACKET_CORNERS_FROM_WIDE_OTHER

/* Bytes read the word at c - 2: a cell below 2 (the first two cells of the
 * volume) sends the packet's corners through scalar reads. */
#define PACKET_GATHER_OK_u8(c)                                                             \
    (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(2), (c)))) == 0)
#define PACKET_GATHER_OK_i16(c) 1
#define PACKET_GATHER_OK_u16(c) 1
#define PACKET_GATHER_OK_f32(c) 1

/* The x weights of integer samples: w = the 32.32 fraction >> 18, 2^14 on
 * a top face (the point's voxel one past its clamped cell, fraction 0), as
 * the 16-bit pairs (2^14 - w, w) of each lane. */
WCAST__AVX2_ATTR static inline __m256i packet_xweight_pairs(__m256i frac_x, __m256i vx, __m256i cx)
{
    __m256i w = _mm256_add_epi32(_mm256_srli_epi32(frac_x, XWEIGHT_SHIFT),
                                 _mm256_slli_epi32(_mm256_sub_epi32(vx, cx), XWEIGHT_BITS));
    return _mm256_or_si256(_mm256_sub_epi32(_mm256_set1_epi32((int32_t)XWEIGHT_ONE), w),
                           _mm256_slli_epi32(w, 16));
}

/* The uint8 trilinear value from the corners as floats (the cells where
 * the rows cannot be gathered, and shading, which needs the corners too):
 * k0 (2^14 - w) + k1 w is exact in float (below 2^24), so it equals the
 * integer sums of packet_value_u8 bit for bit. */
WCAST__AVX2_ATTR static inline __m256 packet_trilinear_xw(const __m256 k[8], __m256i pairs,
                                                          __m256 fy, __m256 fz)
{
    __m256 xf = _mm256_cvtepi32_ps(_mm256_srli_epi32(pairs, 16));
    __m256 xg = _mm256_cvtepi32_ps(_mm256_and_si256(pairs, _mm256_set1_epi32(0xffff)));
    return packet_yz(_mm256_add_ps(_mm256_mul_ps(k[0], xg), _mm256_mul_ps(k[1], xf)),
                     _mm256_add_ps(_mm256_mul_ps(k[2], xg), _mm256_mul_ps(k[3], xf)),
                     _mm256_add_ps(_mm256_mul_ps(k[4], xg), _mm256_mul_ps(k[5], xf)),
                     _mm256_add_ps(_mm256_mul_ps(k[6], xg), _mm256_mul_ps(k[7], xf)), fy, fz,
                     _mm256_set1_ps(XWEIGHT_SCALE));
}

/* The uint8 trilinear value of the lanes' cells (rows as in
 * packet_corners_u8): each row's word moves bytes c, c + 1 to the low
 * halves of its two 16-bit words, and one vpmaddwd with the weight pairs
 * gives k0 (2^14 - w) + k1 w. */
WCAST__AVX2_ATTR static inline __m256 packet_value_u8(int loads, const uint8_t *v, __m256i c,
                                                      __m256i sy, __m256i sz, __m256i pairs,
                                                      __m256 fy, __m256 fz)
{
    __m256 x[4];
    int q;
    if (loads) {
        /* Lane by lane, each row's pair (c, c + 1) is one 16-bit load into
         * word l, and widening the bytes to words gives the same layout. */
        const int32_t y = _mm256_cvtsi256_si32(sy), z = _mm256_cvtsi256_si32(sz);
        const int32_t offsets[4] = {0, y, z, y + z};
        int32_t at[WCAST__LANES];
        int l;
        _mm256_storeu_si256((__m256i *)(void *)at, c);
        WCAST__UNROLL for (q = 0; q < 4; q++) {
            uint16_t two[WCAST__LANES];
            __m128i pairs8;
            WCAST__UNROLL for (l = 0; l < WCAST__LANES; l++)
                memcpy(&two[l], v + at[l] + offsets[q], sizeof two[l]);
            /* (the lane numbers spelled out: the insert needs constants,
             * which an unrolled loop gives only when optimising) */
            pairs8 = _mm_insert_epi16(_mm_cvtsi32_si128(two[0]), two[1], 1);
            pairs8 = _mm_insert_epi16(_mm_insert_epi16(pairs8, two[2], 2), two[3], 3);
            pairs8 = _mm_insert_epi16(_mm_insert_epi16(pairs8, two[4], 4), two[5], 5);
            pairs8 = _mm_insert_epi16(_mm_insert_epi16(pairs8, two[6], 6), two[7], 7);
            x[q] = _mm256_cvtepi32_ps(_mm256_madd_epi16(_mm256_cvtepu8_epi16(pairs8), pairs));
        }
    } else {
        const __m256i spread = _mm256_setr_epi8(2, -128, 3, -128, 6, -128, 7, -128, 10, -128, 11,
                                                -128, 14, -128, 15, -128, 2, -128, 3, -128, 6, -128,
                                                7, -128, 10, -128, 11, -128, 14, -128, 15, -128);
        __m256i w[4];
        packet_row_words_u8(loads, v, c, sy, sz, w);
        WCAST__UNROLL for (q = 0; q < 4; q++)
            x[q] = _mm256_cvtepi32_ps(_mm256_madd_epi16(_mm256_shuffle_epi8(w[q], spread), pairs));
    }
    return packet_yz(x[0], x[1], x[2], x[3], fy, fz, _mm256_set1_ps(XWEIGHT_SCALE));
}

/* packet_value_u8 from the words at c - 1 of the rows (the shaded loops'
 * reads): bytes 1 and 2 are the pair (c, c + 1), the same sums. */
WCAST__AVX2_ATTR static inline __m256 packet_value_wide_u8(const __m256i words[4], __m256i pairs,
                                                           __m256 fy, __m256 fz)
{
    const __m256i spread = _mm256_setr_epi8(1, -128, 2, -128, 5, -128, 6, -128, 9, -128, 10,
                                            -128, 13, -128, 14, -128, 1, -128, 2, -128, 5, -128,
                                            6, -128, 9, -128, 10, -128, 13, -128, 14, -128);
    __m256 x[4];
    int q;
    WCAST__UNROLL for (q = 0; q < 4; q++)
        x[q] = _mm256_cvtepi32_ps(_mm256_madd_epi16(_mm256_shuffle_epi8(words[q], spread), pairs));
    return packet_yz(x[0], x[1], x[2], x[3], fy, fz, _mm256_set1_ps(XWEIGHT_SCALE));
}
#define PACKET_VALUE_WIDE_u8 packet_value_wide_u8
#define PACKET_VALUE_WIDE_OTHER(words, pairs, fy, fz) ((void)(words), (void)(pairs), (fy))
#define PACKET_VALUE_WIDE_i16 PACKET_VALUE_WIDE_OTHER
#define PACKET_VALUE_WIDE_u16 PACKET_VALUE_WIDE_OTHER
#define PACKET_VALUE_WIDE_f32 PACKET_VALUE_WIDE_OTHER

/* The scalar trilinear formula, operation for operation. */
/* The table entries at float offsets e (multiples of 4: r, g, b, a in a
 * row) of the eight lanes, as four channel vectors: one 16-byte load per
 * lane and a 4 x 4 transpose in each half, which here costs well under
 * half of four 8-lane gathers (the same floats, so the same bits). */
WCAST__AVX2_ATTR static inline void packet_rgba(const float *tables, __m256i e, __m256 *r,
                                                __m256 *g, __m256 *b, __m256 *a)
{
    int32_t at[WCAST__LANES];
    __m256 v0, v1, v2, v3, t0, t1, t2, t3;
    _mm256_storeu_si256((__m256i *)(void *)at, e);
    /* v_j = [entry of lane j | entry of lane j + 4] */
    v0 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(tables + at[0])),
                              _mm_loadu_ps(tables + at[4]), 1);
    v1 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(tables + at[1])),
                              _mm_loadu_ps(tables + at[5]), 1);
    v2 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(tables + at[2])),
                              _mm_loadu_ps(tables + at[6]), 1);
    v3 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(tables + at[3])),
                              _mm_loadu_ps(tables + at[7]), 1);
    t0 = _mm256_unpacklo_ps(v0, v1); /* r0 r1 g0 g1 | r4 r5 g4 g5 */
    t1 = _mm256_unpackhi_ps(v0, v1); /* b0 b1 a0 a1 | b4 b5 a4 a5 */
    t2 = _mm256_unpacklo_ps(v2, v3);
    t3 = _mm256_unpackhi_ps(v2, v3);
    *r = _mm256_shuffle_ps(t0, t2, 0x44);
    *g = _mm256_shuffle_ps(t0, t2, 0xee);
    *b = _mm256_shuffle_ps(t1, t3, 0x44);
    *a = _mm256_shuffle_ps(t1, t3, 0xee);
}

WCAST__AVX2_ATTR static inline __m256 packet_trilinear(const __m256 k[8], __m256 fx, __m256 fy,
                                                        __m256 fz)
{
    const __m256 one = _mm256_set1_ps(1.0f);
    __m256 gx = _mm256_sub_ps(one, fx), gy = _mm256_sub_ps(one, fy), gz = _mm256_sub_ps(one, fz);
    __m256 x00 = _mm256_add_ps(_mm256_mul_ps(k[0], gx), _mm256_mul_ps(k[1], fx));
    __m256 x10 = _mm256_add_ps(_mm256_mul_ps(k[2], gx), _mm256_mul_ps(k[3], fx));
    __m256 x01 = _mm256_add_ps(_mm256_mul_ps(k[4], gx), _mm256_mul_ps(k[5], fx));
    __m256 x11 = _mm256_add_ps(_mm256_mul_ps(k[6], gx), _mm256_mul_ps(k[7], fx));
    __m256 y0 = _mm256_add_ps(_mm256_mul_ps(x00, gy), _mm256_mul_ps(x10, fy));
    __m256 y1 = _mm256_add_ps(_mm256_mul_ps(x01, gy), _mm256_mul_ps(x11, fy));
    return _mm256_add_ps(_mm256_mul_ps(y0, gz), _mm256_mul_ps(y1, fz));
}

/* One pair of corners of the gradient along an axis (y or z): the
 * neighbour pairs at cell + minus (x, x + 1: the word's first two bytes)
 * and cell + plus (read as the last two bytes of the word 2 before, so no
 * word reaches past it), and the scalar shade's differences
 * u (k_near - minus) + f (plus - k_far) for x and x + 1. */
WCAST__AVX2_ATTR static inline void packet_pair_diffs(int loads, const int *base, __m256i cell,
                                                       __m256i inner, const int32_t *lane_cell,
                                                       __m256i minus, __m256i plus, __m256 u,
                                                       __m256 f, __m256 k_near0, __m256 k_near1,
                                                       __m256 k_far0, __m256 k_far1, __m256 *d0,
                                                       __m256 *d1)
{
    const __m256i low = _mm256_set1_epi32(0xff);
    __m256i lo, hi;
    if (loads) {
        /* (the offsets are the same in every lane: scalar, added in the loads' addresses) */
        lo = _mm256_and_si256(packet_load_lanes(base, lane_cell, _mm256_cvtsi256_si32(minus), 1), inner);
        hi = _mm256_and_si256(packet_load_lanes(base, lane_cell, _mm256_cvtsi256_si32(plus) - 2, 1), inner);
    } else {
        lo = PACKET_GATHER_MASKED(0, base, _mm256_add_epi32(cell, minus), inner, 1);
        hi = PACKET_GATHER_MASKED(
            0, base, _mm256_sub_epi32(_mm256_add_epi32(cell, plus), _mm256_set1_epi32(2)), inner, 1);
    }
    __m256 minus0 = _mm256_cvtepi32_ps(_mm256_and_si256(lo, low));
    __m256 minus1 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(lo, 8), low));
    __m256 plus0 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(hi, 16), low));
    __m256 plus1 = _mm256_cvtepi32_ps(_mm256_srli_epi32(hi, 24));
    *d0 = _mm256_add_ps(_mm256_mul_ps(u, _mm256_sub_ps(k_near0, minus0)),
                        _mm256_mul_ps(f, _mm256_sub_ps(plus0, k_far0)));
    *d1 = _mm256_add_ps(_mm256_mul_ps(u, _mm256_sub_ps(k_near1, minus1)),
                        _mm256_mul_ps(f, _mm256_sub_ps(plus1, k_far1)));
}


/* headlight() for eight lanes, from the world gradient (gx, gy, gz). */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_headlight(
    const __m256 light[3], __m256 gx, __m256 gy, __m256 gz, __m256 alpha, __m256 *scale,
    __m256 *add)
{
    const __m256 fone = _mm256_set1_ps(1.0f);
    __m256 g2, dot, cos2, diffuse, specular, lit_g;
    int q;
    g2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(gx, gx), _mm256_mul_ps(gy, gy)), _mm256_mul_ps(gz, gz));
    lit_g = _mm256_cmp_ps(g2, _mm256_setzero_ps(), _CMP_GT_OQ);
    dot = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(gx, light[0]), _mm256_mul_ps(gy, light[1])),
                        _mm256_mul_ps(gz, light[2]));
    cos2 = _mm256_div_ps(_mm256_mul_ps(dot, dot), g2);
    /* clampf: NaN becomes 0, as max/min give their second operand then */
    cos2 = _mm256_min_ps(_mm256_max_ps(cos2, _mm256_setzero_ps()), fone);
    diffuse = _mm256_sqrt_ps(cos2);
    specular = _mm256_and_ps(cos2, _mm256_cmp_ps(cos2, _mm256_set1_ps(SPECULAR_FLOOR), _CMP_GT_OQ));
    WCAST__UNROLL for (q = 1; q < SPECULAR_SQUARINGS; q++) specular = _mm256_mul_ps(specular, specular);
    diffuse = _mm256_blendv_ps(fone, diffuse, lit_g);
    specular = _mm256_blendv_ps(_mm256_setzero_ps(), specular, lit_g);
    *scale = _mm256_add_ps(_mm256_set1_ps(SHADE_AMBIENT), _mm256_mul_ps(_mm256_set1_ps(SHADE_DIFFUSE), diffuse));
    *add = _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(SHADE_SPECULAR), specular), alpha);
}

/* The lanes of `lit` whose cell has a voxel of neighbours on every side
 * (1 <= c <= inner_cells on each axis): the shading's fast case. */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256i packet_inner_cells(
    const march_ctx *m, __m256i lit, __m256i cx, __m256i cy, __m256i cz)
{
    const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);
    const __m256i c[3] = {cx, cy, cz};
    __m256i inner = lit;
    int a;
    WCAST__UNROLL for (a = 0; a < 3; a++) {
        inner = _mm256_and_si256(inner, _mm256_cmpgt_epi32(c[a], zero));
        inner = _mm256_and_si256(inner, _mm256_cmpgt_epi32(_mm256_set1_epi32((int32_t)m->inner_cells[a]),
                                                           _mm256_sub_epi32(c[a], one)));
    }
    return inner;
}

/* For the shading's lane-by-lane loads: the lanes' cells, stored once, so
 * each neighbour row's offset (the same in every lane) can go into the loads'
 * addresses. Lanes outside `inner` read at cell (1, 1, 1), whose neighbour
 * words are all inside the volume; their words are masked off afterwards. */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_lane_cells(
    const march_ctx *m, __m256i cell, __m256i inner, int32_t *lane_cell)
{
    const __m256i safe = _mm256_set1_epi32((int32_t)(1 + m->stride_y + m->stride_z));
    _mm256_storeu_si256((__m256i *)(void *)lane_cell, _mm256_blendv_epi8(safe, cell, inner));
}

/* Headlight shading of eight byte samples at once: the scalar shade_* and
 * headlight, operation for operation, for the lit lanes whose cell has a
 * voxel of neighbours on every side (returned as a lane mask; the others go
 * through the scalar function). Masked gathers read only those lanes' words:
 * along x the word at row - 1 holds (c - 1, c, c + 1, c + 2); along y and z
 * the word at the -1 neighbour starts with its pair, the one ending 2 before
 * the +2 neighbour ends with its pair, so no word reaches outside the volume. */
/* (always inlined: in the AVX-512 packets it then shares their 32
 * registers; neghip shaded 150x150 and 512x512: 2 % faster) */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256i packet_shade_u8(
    int loads, const uint8_t *v, const march_ctx *m, const __m256 light[3], __m256i cell, __m256i cx,
    __m256i cy, __m256i cz, __m256 fx, __m256 fy, __m256 fz, const __m256 k[8],
    const __m256i *xwords, __m256 alpha, __m256i lit, __m256 *scale, __m256 *add)
{
    const int *base = (const int *)(const void *)v;
    const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);
    const __m256i low = _mm256_set1_epi32(0xff);
    const __m256i sy = _mm256_set1_epi32((int32_t)m->stride_y);
    const __m256i sz = _mm256_set1_epi32((int32_t)m->stride_z);
    const __m256 fone = _mm256_set1_ps(1.0f);
    const __m256i inner = packet_inner_cells(m, lit, cx, cy, cz);
    __m256i w;
    __m256 ux, uy, uz, d0, d1, d2, d3, gx, gy, gz;
    int32_t lane_cell[WCAST__LANES];
    int q;
    if (_mm256_testz_si256(inner, inner)) return inner;
    if (loads) packet_lane_cells(m, cell, inner, lane_cell);
#define GATHER_AT(OFFSET) PACKET_GATHER_MASKED(loads, base, _mm256_add_epi32(cell, (OFFSET)), inner, 1)
#define BYTE0(x) _mm256_cvtepi32_ps(_mm256_and_si256((x), low))
#define BYTE3(x) _mm256_cvtepi32_ps(_mm256_srli_epi32((x), 24))
#define LERP_DIFF(U, F, KNEAR, MINUS, PLUS, KFAR)                                          \
    _mm256_add_ps(_mm256_mul_ps((U), _mm256_sub_ps((KNEAR), (MINUS))),                     \
                  _mm256_mul_ps((F), _mm256_sub_ps((PLUS), (KFAR))))
    ux = _mm256_sub_ps(fone, fx);
    uy = _mm256_sub_ps(fone, fy);
    uz = _mm256_sub_ps(fone, fz);
    /* along x at the corners (y, z) = 00, 10, 01, 11 */
    {
        __m256 dx[4];
        const __m256i rows[4] = {zero, sy, sz, _mm256_add_epi32(sy, sz)};
        WCAST__UNROLL for (q = 0; q < 4; q++) {
            /* the corners' words, when they were read from c - 1 */
            w = xwords ? xwords[q]
                : loads ? _mm256_and_si256(packet_load_lanes(base, lane_cell,
                                                             _mm256_cvtsi256_si32(rows[q]) - 1, 1),
                                           inner)
                        : GATHER_AT(_mm256_sub_epi32(rows[q], one));
            dx[q] = LERP_DIFF(ux, fx, k[2 * q + 1], BYTE0(w), BYTE3(w), k[2 * q]);
        }
        gx = _mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(dx[0], uy), _mm256_mul_ps(dx[1], fy)), uz),
                           _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(dx[2], uy), _mm256_mul_ps(dx[3], fy)), fz));
    }
    /* along y at the corners (x, z) = 00, 10, 01, 11 */
    packet_pair_diffs(loads, base, cell, inner, lane_cell, _mm256_sub_epi32(zero, sy), _mm256_add_epi32(sy, sy), uy,
                      fy, k[2], k[3], k[0], k[1], &d0, &d1);
    packet_pair_diffs(loads, base, cell, inner, lane_cell, _mm256_sub_epi32(sz, sy),
                      _mm256_add_epi32(sz, _mm256_add_epi32(sy, sy)), uy, fy, k[6], k[7], k[4], k[5],
                      &d2, &d3);
    gy = _mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(d0, ux), _mm256_mul_ps(d1, fx)), uz),
                       _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(d2, ux), _mm256_mul_ps(d3, fx)), fz));
    /* along z at the corners (x, y) = 00, 10, 01, 11 */
    packet_pair_diffs(loads, base, cell, inner, lane_cell, _mm256_sub_epi32(zero, sz), _mm256_add_epi32(sz, sz), uz,
                      fz, k[4], k[5], k[0], k[1], &d0, &d1);
    packet_pair_diffs(loads, base, cell, inner, lane_cell, _mm256_sub_epi32(sy, sz),
                      _mm256_add_epi32(sy, _mm256_add_epi32(sz, sz)), uz, fz, k[6], k[7], k[2], k[3],
                      &d2, &d3);
    gz = _mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(d0, ux), _mm256_mul_ps(d1, fx)), uy),
                       _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(d2, ux), _mm256_mul_ps(d3, fx)), fy));
#undef GATHER_AT
#undef BYTE0
#undef BYTE3
#undef LERP_DIFF
    packet_headlight(light, _mm256_mul_ps(gx, _mm256_set1_ps(m->gradient_scale[0])),
                     _mm256_mul_ps(gy, _mm256_set1_ps(m->gradient_scale[1])),
                     _mm256_mul_ps(gz, _mm256_set1_ps(m->gradient_scale[2])), alpha, scale, add);
    return inner;
}

/* packet_shade_u8 for the other sample types, the same arithmetic: 16-bit
 * samples read each neighbour pair (x, x + 1) as the 32-bit word at x (the
 * word at c - 1 gives c - 1, the one at c + 1 gives c + 2; all inside the
 * volume for an inner cell), floats one sample per gather. Before, these
 * types shaded lane by lane, 4.5 times an unshaded frame's cost on a
 * uint16 CT scan. */
#define DEFINE_PACKET_SHADE_WIDE(SUFFIX, TYPE, PAIR)                                       \
    WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256i packet_shade_##SUFFIX( \
        int loads, const TYPE *v, const march_ctx *m, const __m256 light[3], __m256i cell, __m256i cx, \
        __m256i cy, __m256i cz, __m256 fx, __m256 fy, __m256 fz, const __m256 k[8],         \
        const __m256i *xwords, __m256 alpha, __m256i lit, __m256 *scale, __m256 *add)       \
    {                                                                                      \
        const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);           \
        const __m256i sy = _mm256_set1_epi32((int32_t)m->stride_y);                        \
        const __m256i sz = _mm256_set1_epi32((int32_t)m->stride_z);                        \
        const __m256 fone = _mm256_set1_ps(1.0f);                                          \
        const __m256i rows[4] = {zero, sy, sz, _mm256_add_epi32(sy, sz)};                  \
        const __m256i inner = packet_inner_cells(m, lit, cx, cy, cz);                      \
        __m256 ux, uy, uz, lo, hi, plo, phi, dx[4], d[4], gx, gy, gz;                      \
        int32_t lane_cell[WCAST__LANES];                                                   \
        int q;                                                                             \
        (void)xwords;                                                                      \
        if (_mm256_testz_si256(inner, inner)) return inner;                                \
        if (loads) packet_lane_cells(m, cell, inner, lane_cell);                           \
        ux = _mm256_sub_ps(fone, fx);                                                      \
        uy = _mm256_sub_ps(fone, fy);                                                      \
        uz = _mm256_sub_ps(fone, fz);                                                      \
        /* along x at the corners (y, z) = 00, 10, 01, 11: c - 1 and c + 2 */              \
        WCAST__UNROLL for (q = 0; q < 4; q++) {                                            \
            PAIR(loads, v, cell, lane_cell, _mm256_sub_epi32(rows[q], one), inner, &lo, &hi); \
            PAIR(loads, v, cell, lane_cell, _mm256_add_epi32(rows[q], one), inner, &plo, &phi); \
            dx[q] = PACKET_LERP_DIFF(ux, fx, k[2 * q + 1], lo, phi, k[2 * q]);             \
        }                                                                                  \
        gx = PACKET_BILERP(dx, uy, fy, uz, fz);                                            \
        /* along y at the corners (x, z) = 00, 10, 01, 11: rows y - 1 and y + 2 */         \
        WCAST__UNROLL for (q = 0; q < 2; q++) {                                            \
            const __m256i at = q ? sz : zero;                                              \
            PAIR(loads, v, cell, lane_cell, _mm256_sub_epi32(at, sy), inner, &lo, &hi);     \
            PAIR(loads, v, cell, lane_cell, _mm256_add_epi32(at, _mm256_add_epi32(sy, sy)), inner, \
                 &plo, &phi);                                                              \
            d[2 * q] = PACKET_LERP_DIFF(uy, fy, k[4 * q + 2], lo, plo, k[4 * q]);          \
            d[2 * q + 1] = PACKET_LERP_DIFF(uy, fy, k[4 * q + 3], hi, phi, k[4 * q + 1]);  \
        }                                                                                  \
        gy = PACKET_BILERP(d, ux, fx, uz, fz);                                             \
        /* along z at the corners (x, y) = 00, 10, 01, 11: rows z - 1 and z + 2 */         \
        WCAST__UNROLL for (q = 0; q < 2; q++) {                                            \
            const __m256i at = q ? sy : zero;                                              \
            PAIR(loads, v, cell, lane_cell, _mm256_sub_epi32(at, sz), inner, &lo, &hi);     \
            PAIR(loads, v, cell, lane_cell, _mm256_add_epi32(at, _mm256_add_epi32(sz, sz)), inner, \
                 &plo, &phi);                                                              \
            d[2 * q] = PACKET_LERP_DIFF(uz, fz, k[q * 2 + 4], lo, plo, k[q * 2]);          \
            d[2 * q + 1] = PACKET_LERP_DIFF(uz, fz, k[q * 2 + 5], hi, phi, k[q * 2 + 1]);  \
        }                                                                                  \
        gz = PACKET_BILERP(d, ux, fx, uy, fy);                                             \
        packet_headlight(light, _mm256_mul_ps(gx, _mm256_set1_ps(m->gradient_scale[0])),   \
                         _mm256_mul_ps(gy, _mm256_set1_ps(m->gradient_scale[1])),          \
                         _mm256_mul_ps(gz, _mm256_set1_ps(m->gradient_scale[2])), alpha,   \
                         scale, add);                                                      \
        return inner;                                                                      \
    }
/* u (k_near - minus) + f (plus - k_far), as the scalar shade forms it */
#define PACKET_LERP_DIFF(U, F, KNEAR, MINUS, PLUS, KFAR)                                   \
    _mm256_add_ps(_mm256_mul_ps((U), _mm256_sub_ps((KNEAR), (MINUS))),                     \
                  _mm256_mul_ps((F), _mm256_sub_ps((PLUS), (KFAR))))
/* (d0 u1 + d1 f1) u2 + (d2 u1 + d3 f1) f2 */
#define PACKET_BILERP(D, U1, F1, U2, F2)                                                   \
    _mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps((D)[0], (U1)), _mm256_mul_ps((D)[1], (F1))), (U2)), \
                  _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps((D)[2], (U1)), _mm256_mul_ps((D)[3], (F1))), (F2)))
/* The samples at cell + off and cell + off + 1 of the lanes in `on` (0
 * elsewhere); off is the same in every lane, so the loads lane by lane
 * take it as a scalar on lane_cell (the cells the caller stored). */
#define DEFINE_PACKET_PAIR16(SUFFIX, TYPE, LOW, HIGH)                                      \
    WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_pair_##SUFFIX( \
        int loads, const TYPE *v, __m256i cell, const int32_t *lane_cell, __m256i off,     \
        __m256i on, __m256 *lo, __m256 *hi)                                                \
    {                                                                                      \
        __m256i w = loads ? _mm256_and_si256(packet_load_lanes(v, lane_cell, _mm256_cvtsi256_si32(off), 2), on) \
                          : PACKET_GATHER_MASKED(0, v, _mm256_add_epi32(cell, off), on, 2); \
        *lo = _mm256_cvtepi32_ps(LOW(w));                                                  \
        *hi = _mm256_cvtepi32_ps(HIGH(w));                                                 \
    }
DEFINE_PACKET_PAIR16(i16, int16_t, PACKET_LOW_I16, PACKET_HIGH_I16)
DEFINE_PACKET_PAIR16(u16, uint16_t, PACKET_LOW_U16, PACKET_HIGH_U16)
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_pair_f32(
    int loads, const float *v, __m256i cell, const int32_t *lane_cell, __m256i off, __m256i on,
    __m256 *lo, __m256 *hi)
{
    if (loads) {
        const int32_t o = _mm256_cvtsi256_si32(off);
        *lo = _mm256_castsi256_ps(_mm256_and_si256(packet_load_lanes(v, lane_cell, o, 4), on));
        *hi = _mm256_castsi256_ps(_mm256_and_si256(packet_load_lanes(v, lane_cell, o + 1, 4), on));
    } else {
        const __m256i at = _mm256_add_epi32(cell, off);
        *lo = PACKET_GATHER_MASKED_PS(0, v, at, on);
        *hi = PACKET_GATHER_MASKED_PS(0, v, _mm256_add_epi32(at, _mm256_set1_epi32(1)), on);
    }
}
DEFINE_PACKET_SHADE_WIDE(i16, int16_t, packet_pair_i16)
DEFINE_PACKET_SHADE_WIDE(u16, uint16_t, packet_pair_u16)
DEFINE_PACKET_SHADE_WIDE(f32, float, packet_pair_f32)

/* value_at_u8 for eight lanes: the point clamped into the box, its cell
 * and fractions as cell_of forms them, the trilinear value. *ok: the lanes
 * of `want` it computed (packet_corners_u8 needs cells >= 2). */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256 packet_value_at_u8(
    int loads, const uint8_t *v, const march_ctx *m, __m256 px, __m256 py, __m256 pz, __m256i want,
    __m256i *ok)
{
    const __m256i sy = _mm256_set1_epi32((int32_t)m->stride_y);
    const __m256i sz = _mm256_set1_epi32((int32_t)m->stride_z);
    const __m256i two = _mm256_set1_epi32(2);
    __m256 k[8];
    __m256i cx, cy, cz, cell;
    /* clampf: max and min give their second operand unless the first is larger/smaller */
    px = _mm256_min_ps(_mm256_max_ps(px, _mm256_setzero_ps()), _mm256_set1_ps(m->pmax[0]));
    py = _mm256_min_ps(_mm256_max_ps(py, _mm256_setzero_ps()), _mm256_set1_ps(m->pmax[1]));
    pz = _mm256_min_ps(_mm256_max_ps(pz, _mm256_setzero_ps()), _mm256_set1_ps(m->pmax[2]));
    cx = _mm256_min_epi32(_mm256_cvttps_epi32(px), _mm256_set1_epi32(m->cell_max[0]));
    cy = _mm256_min_epi32(_mm256_cvttps_epi32(py), _mm256_set1_epi32(m->cell_max[1]));
    cz = _mm256_min_epi32(_mm256_cvttps_epi32(pz), _mm256_set1_epi32(m->cell_max[2]));
    cell = _mm256_add_epi32(cx, _mm256_add_epi32(_mm256_mullo_epi32(cy, sy), _mm256_mullo_epi32(cz, sz)));
    *ok = _mm256_and_si256(want, _mm256_cmpgt_epi32(cell, _mm256_set1_epi32(1)));
    packet_corners_u8(loads, v, _mm256_blendv_epi8(two, cell, *ok), sy, sz, k);
    return packet_trilinear(k, _mm256_sub_ps(px, _mm256_cvtepi32_ps(cx)),
                            _mm256_sub_ps(py, _mm256_cvtepi32_ps(cy)),
                            _mm256_sub_ps(pz, _mm256_cvtepi32_ps(cz)));
}

/* shade_clamped for eight lanes (cells next to the volume's faces): the
 * central differences of six clamped interpolations. Returns the lanes of
 * `want` it shaded (the others, rare, go to the scalar function). */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256i packet_shade_clamped_u8(
    int loads, const uint8_t *v, const march_ctx *m, const __m256 light[3], __m256i cx, __m256i cy,
    __m256i cz, __m256 fx, __m256 fy, __m256 fz, __m256 alpha, __m256i want, __m256 *scale,
    __m256 *add)
{
    const __m256 fone = _mm256_set1_ps(1.0f);
    const __m256 px = _mm256_add_ps(_mm256_cvtepi32_ps(cx), fx);
    const __m256 py = _mm256_add_ps(_mm256_cvtepi32_ps(cy), fy);
    const __m256 pz = _mm256_add_ps(_mm256_cvtepi32_ps(cz), fz);
    __m256i ok = want, one_ok;
    __m256 a, b, gx, gy, gz;
    a = packet_value_at_u8(loads, v, m, _mm256_add_ps(px, fone), py, pz, ok, &one_ok);
    ok = _mm256_and_si256(ok, one_ok);
    b = packet_value_at_u8(loads, v, m, _mm256_sub_ps(px, fone), py, pz, ok, &one_ok);
    ok = _mm256_and_si256(ok, one_ok);
    gx = _mm256_mul_ps(_mm256_sub_ps(a, b), _mm256_set1_ps(m->gradient_scale[0]));
    a = packet_value_at_u8(loads, v, m, px, _mm256_add_ps(py, fone), pz, ok, &one_ok);
    ok = _mm256_and_si256(ok, one_ok);
    b = packet_value_at_u8(loads, v, m, px, _mm256_sub_ps(py, fone), pz, ok, &one_ok);
    ok = _mm256_and_si256(ok, one_ok);
    gy = _mm256_mul_ps(_mm256_sub_ps(a, b), _mm256_set1_ps(m->gradient_scale[1]));
    a = packet_value_at_u8(loads, v, m, px, py, _mm256_add_ps(pz, fone), ok, &one_ok);
    ok = _mm256_and_si256(ok, one_ok);
    b = packet_value_at_u8(loads, v, m, px, py, _mm256_sub_ps(pz, fone), ok, &one_ok);
    ok = _mm256_and_si256(ok, one_ok);
    gz = _mm256_mul_ps(_mm256_sub_ps(a, b), _mm256_set1_ps(m->gradient_scale[2]));
    packet_headlight(light, gx, gy, gz, alpha, scale, add);
    return ok;
}

/* The shaded colour (colour * scale + add) on the given lanes. */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) void packet_apply_shade(
    __m256 *r, __m256 *g, __m256 *b, __m256 scale, __m256 add, __m256i lanes)
{
    const __m256 sel = _mm256_castsi256_ps(lanes);
    *r = _mm256_blendv_ps(*r, _mm256_add_ps(_mm256_mul_ps(*r, scale), add), sel);
    *g = _mm256_blendv_ps(*g, _mm256_add_ps(_mm256_mul_ps(*g, scale), add), sel);
    *b = _mm256_blendv_ps(*b, _mm256_add_ps(_mm256_mul_ps(*b, scale), add), sel);
}

/* Inner cells shade eight lanes at once in every sample type; cells next
 * to the volume's faces too for bytes, and lane by lane for the others
 * (few samples). */
#define PACKET_SHADE_u8 packet_shade_u8
#define PACKET_SHADE_i16 packet_shade_i16
#define PACKET_SHADE_u16 packet_shade_u16
#define PACKET_SHADE_f32 packet_shade_f32
#define PACKET_SHADE_CLAMPED_u8 packet_shade_clamped_u8
#define PACKET_SHADE_CLAMPED_OTHER(loads, v, m, light, cx, cy, cz, fx, fy, fz, alpha, lit, scale, add) \
    ((void)(loads), (void)(v), (void)(scale), (void)(add), _mm256_setzero_si256())
#define PACKET_SHADE_CLAMPED_i16 PACKET_SHADE_CLAMPED_OTHER
#define PACKET_SHADE_CLAMPED_u16 PACKET_SHADE_CLAMPED_OTHER
#define PACKET_SHADE_CLAMPED_f32 PACKET_SHADE_CLAMPED_OTHER

/* Splits 8 int64 values into the two 4-lane halves. */

/* What stage B's shading needs of a point that stage A read. */
typedef struct packet_shade_state {
    __m256 k[8], fx, fy, fz;
    __m256i cell, cx, cy, cz, xwords[4];
    int wide;
} packet_shade_state;

/* Which sample types the packets read as 16-bit pairs (packet_row_words16). */
#define WORDS16_u8 0
#define WORDS16_i16 1
#define WORDS16_u16 1
#define WORDS16_f32 0
#define PACKET_CORNERS_WORDS_i16 packet_corners_words_i16
#define PACKET_CORNERS_WORDS_u16 packet_corners_words_u16
#define PACKET_CORNERS_WORDS_u8(w, k) ((void)(w), (void)(k))
#define PACKET_CORNERS_WORDS_f32(w, k) ((void)(w), (void)(k))
#define PACKET_VALUE_WORDS_i16 packet_value_words_i16
#define PACKET_VALUE_WORDS_u16 packet_value_words_u16
#define PACKET_VALUE_WORDS_u8(w, pairs, fy, fz) ((void)(w), (void)(pairs), (void)(fy), (void)(fz), _mm256_setzero_ps())
#define PACKET_VALUE_WORDS_f32 PACKET_VALUE_WORDS_u8

/* The n queued rays, eight lanes at a time: every lane marches its ray
 * (counters and colour in its ray_out, samples per level added to
 * per_level). */
#define DEFINE_PACKET_MARCH(ISA, ATTR, SUFFIX, TYPE, VARIANT, ADAPTIVE, SKIP_EMPTY, SHADING) \
    ATTR static void packet_##ISA##_##SUFFIX##_##VARIANT(const march_ctx *m,               \
                                                            const ray_in *rays,            \
                                                            ray_out *outs, int n,          \
                                                            uint64_t *per_level)           \
    {                                                                                      \
        const TYPE *vox = (const TYPE *)m->voxels;                                         \
        const float *byte_value = m->byte_value;                                           \
        const int loads = LANE_LOADS_##ISA; /* gathers as lane-by-lane loads */            \
        const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);           \
        const __m256i vsy = _mm256_set1_epi32((int32_t)m->stride_y);                       \
        const __m256i vsz = _mm256_set1_epi32((int32_t)m->stride_z);                       \
        const __m256i cell_max_x = _mm256_set1_epi32(m->cell_max[0]);                      \
        const __m256i cell_max_y = _mm256_set1_epi32(m->cell_max[1]);                      \
        const __m256i cell_max_z = _mm256_set1_epi32(m->cell_max[2]);                      \
        /* Where lanes without work read: one below the last cell, so that even */       \
        /* the words reaching c + 2 (shading) stay inside the volume.            */       \
        const int32_t last_cell = m->cell_max[0] + (int32_t)m->stride_y * m->cell_max[1] + \
                                  (int32_t)m->stride_z * m->cell_max[2];                   \
        const __m256i safe_cell = _mm256_set1_epi32(last_cell - 1);                        \
        const __m256 fraction_scale = _mm256_set1_ps(1.0f / (float)FIXED_ONE);             \
        const __m256 value_scale = _mm256_set1_ps(m->value_scale);                         \
        const __m256 value_offset = _mm256_set1_ps(m->value_offset);                       \
        const __m256i entry_last = _mm256_set1_epi32((int32_t)m->entry_top);               \
        const __m256i visible_first = _mm256_set1_epi32(m->visible_first);                 \
        const __m256i visible_last = _mm256_set1_epi32(m->visible_last);                   \
        const __m256i level_stride = _mm256_set1_epi32((int32_t)m->level_stride);         \
        const __m256i level_max = _mm256_set1_epi32((int32_t)m->level_max);                \
        const __m256 stop = _mm256_set1_ps(m->stop_transmittance);                         \
        const __m256i block_dx = _mm256_set1_epi32((int32_t)m->block_dx);                  \
        const __m256i block_dxy = _mm256_set1_epi32((int32_t)(m->block_dx * m->block_dy)); \
        const float *tables = m->tables;                                                   \
        __m256i base_lo[3], base_hi[3], step_lo[3], step_hi[3];                            \
        /* the lanes' current points and steps as 32.32 halves, in ray order */         \
        __m256i pos_int[3], pos_frac[3], step_int[3], step_frac[3];                        \
        int fresh = 1;                                                                     \
        __m256i i, count, samples = zero, skipped = zero, level_sum = zero, done_at = zero; \
        __m256 cr = _mm256_setzero_ps(), cg = _mm256_setzero_ps(), cb = _mm256_setzero_ps(); \
        __m256 tr = _mm256_set1_ps(1.0f);                                                  \
        __m256 inv_step[3], light[3];                                                      \
        __m256i step_down[3];                                                              \
        __m256i alive, stopped_any = zero, level0 = zero, steps = zero;                    \
        __m256i block_bits = zero; /* ADAPTIVE + SKIP_EMPTY: the code's level and STEPS */ \
        __m256i i_end = zero; /* ADAPTIVE: i after each lane's last step on its ray */     \
        /* ADAPTIVE: samples per level 1 .. level_max, per lane, over all n rays */      \
        __m256i level_count[WCAST_LEVEL_COUNT];                                            \
        int a, l;                                                                          \
        (void)byte_value;                                                                  \
        (void)inv_step;                                                                    \
        (void)steps;                                                                       \
        (void)block_bits;                                                                  \
        (void)level0;                                                                      \
        const int count_levels = ADAPTIVE ? (int)m->level_max : 0;                         \
        (void)light;                                                                       \
        (void)step_down;                                                                   \
        (void)level_max;                                                                   \
        (void)block_dx;                                                                    \
        (void)block_dxy;                                                                   \
        /* Lane l marches rays[lane_ray[l]] (-1: none); when all eight are    */       \
        /* done the next eight of the n rays enter. The lanes' ray constants  */           \
        /* are kept here and, as vectors, in the registers.                   */           \
        int lane_ray[WCAST__LANES], next_ray = 0;                                          \
        /* Shared directions: once the first rays brought them, fills copy and */         \
        /* load only bases and counts (neghip 512x512 skipping: 1 % faster). */            \
        const int shared = m->shared_direction;                                            \
        int directions = 0;                                                                \
        unsigned occupied = 0;                                                             \
        int64_t lane_base[3][WCAST__LANES], lane_step[3][WCAST__LANES];                   \
        int32_t lane_count[WCAST__LANES], lane_down[3][WCAST__LANES];                      \
        float lane_inv[3][WCAST__LANES], lane_light[3][WCAST__LANES];                      \
        for (l = 0; l < WCAST__LANES; l++) {                                               \
            lane_ray[l] = -1;                                                              \
            lane_count[l] = 0;                                                             \
            for (a = 0; a < 3; a++) {                                                      \
                lane_base[a][l] = lane_step[a][l] = 0;                                     \
                lane_down[a][l] = 0;                                                       \
                lane_inv[a][l] = 0x1p30f;                                                  \
                lane_light[a][l] = 0.0f;                                                   \
            }                                                                              \
        }                                                                                  \
        i = count = alive = zero;                                                          \
        for (a = 0; a < 3; a++) {                                                          \
            base_lo[a] = base_hi[a] = step_lo[a] = step_hi[a] = zero;                      \
            step_int[a] = step_frac[a] = zero;                                             \
            inv_step[a] = light[a] = _mm256_setzero_ps();                                  \
            step_down[a] = zero;                                                           \
        }                                                                                  \
        for (l = 0; l <= count_levels; l++) level_count[l] = zero;                         \
        {                                                                                  \
        /* Software pipelined: each turn reads the cells and table offsets of the          \
         * lanes' next points (stage A) and composites the points read the turn            \
         * before (stage B), so the long chain of one point (gathers, trilinear,           \
         * offsets, gathers, compositing) overlaps the next one's. The pending             \
         * point: table offsets, whether it has a sample, its empty-skip count,            \
         * level and grid index, and which lanes it is on the ray for. */                  \
        __m256i p_e = zero, p_work = zero, p_skip = zero, p_level = zero, p_i = zero;      \
        int p_leveled = 0; /* ADAPTIVE: whether the pending point's levels were read */   \
        __m256i p_range = zero, p_clear = zero;                                            \
        packet_shade_state shade_state[2]; /* written by stage A, read by B a turn later */ \
        unsigned turn = 0;                                                                 \
        for (;;) {                                                                         \
            /* inrange: lanes whose point is on their ray. Stage A's positions, */        \
            /* reads and steps use it, not alive, so the next point never waits  */       \
            /* on compositing (a terminated lane runs on unseen).                 */       \
            __m256i inrange = _mm256_cmpgt_epi32(count, i);                                \
            __m256i vx, vy, vz, cx, cy, cz, cell, advance, work_r;                         \
            __m256i lo_x, lo_y, lo_z;                                                      \
            __m256 fx, fy, fz;                                                             \
            unsigned todo;                                                                 \
            __m256i e_now = zero, level_now = zero, skip_now = zero;                       \
            __m256i clear_now = zero; /* lanes whose entry adds nothing */                 \
            /* ADAPTIVE: the lanes' 2^L steps this turn as L, when no lane jumps */        \
            __m256i step_shift = zero;                                                     \
            int jumped = 0;                                                                \
            /* ADAPTIVE: whether this turn read levels (else every level is 0,   */     \
            /* and the plain step and counts do; doing the level arithmetic on   */     \
            /* every turn cost neghip at E = 10 with skipping 3 % of a frame)    */     \
            int leveled = 0;                                                               \
            (void)step_shift;                                                              \
            (void)jumped;                                                                  \
            (void)leveled;                                                                 \
            {                                                                              \
                /* busy: lanes with a point to read or composite */                        \
                const unsigned busy = (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(    \
                    _mm256_and_si256(alive, _mm256_or_si256(inrange, p_range))));          \
                /* New rays enter when every lane is done: refilling lanes one by */     \
                /* one (or four at a time) kept fewer lanes idle but cost more    */     \
                /* than it saved (neghip 512x512 with skipping: 7-12 % slower).   */     \
                if (!busy) {                                                               \
                    const unsigned ended = occupied;                                       \
                    unsigned fill = 0;                                                     \
                    if (ended) {                                                           \
                        /* the pixels and counts of the rays that are done */              \
                        float rs[WCAST__LANES], gs[WCAST__LANES], bs[WCAST__LANES];        \
                        float ts[WCAST__LANES];                                            \
                        int32_t ss[WCAST__LANES], ks[WCAST__LANES], ls[WCAST__LANES];      \
                        int32_t ds[WCAST__LANES], zs[WCAST__LANES], es[WCAST__LANES];      \
                        unsigned stopped_bits, e_ = ended;                                 \
                        _mm256_storeu_ps(rs, cr);                                          \
                        _mm256_storeu_ps(gs, cg);                                          \
                        _mm256_storeu_ps(bs, cb);                                          \
                        _mm256_storeu_ps(ts, tr);                                          \
                        _mm256_storeu_si256((__m256i *)(void *)ss, samples);               \
                        _mm256_storeu_si256((__m256i *)(void *)ks, skipped);               \
                        _mm256_storeu_si256((__m256i *)(void *)ls, level_sum);             \
                        _mm256_storeu_si256((__m256i *)(void *)ds, done_at);               \
                        _mm256_storeu_si256((__m256i *)(void *)zs, level0);                \
                        _mm256_storeu_si256((__m256i *)(void *)es, i_end);                 \
                        stopped_bits =                                                     \
                            (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(stopped_any)); \
                        while (e_) {                                                       \
                            ray_out *o;                                                    \
                            int64_t consumed;                                              \
                            l = __builtin_ctz(e_);                                         \
                            e_ &= e_ - 1u;                                                 \
                            o = &outs[lane_ray[l]];                                        \
                            consumed = (stopped_bits >> l & 1u) ? ds[l] : lane_count[l];   \
                            o->rgb[0] = rs[l];                                             \
                            o->rgb[1] = gs[l];                                             \
                            o->rgb[2] = bs[l];                                             \
                            o->transmittance = ts[l];                                      \
                            o->samples = ss[l];                                            \
                            o->skipped_empty = ks[l];                                      \
                            o->skipped_adaptive = consumed - ss[l] - ks[l];                \
                            o->level_sum = (uint64_t)(uint32_t)ls[l];                      \
                            o->terminated = (int)(stopped_bits >> l & 1u);                 \
                            o->beyond = ADAPTIVE && !o->terminated && es[l] > lane_count[l] \
                                            ? es[l] - lane_count[l] : 0;                   \
                            if (ADAPTIVE) {                                                \
                                per_level[0] += (uint64_t)(uint32_t)zs[l];                 \
                            } else {                                                       \
                                per_level[0] += (uint64_t)ss[l];                           \
                            }                                                              \
                            lane_ray[l] = -1;                                              \
                            lane_count[l] = 0;                                             \
                        }                                                                  \
                    }                                                                      \
                    for (l = 0; l < WCAST__LANES && next_ray < n; l++) {                   \
                        const ray_in *r_;                                                  \
                        if (busy >> l & 1u) continue;                                      \
                        r_ = &rays[next_ray];                                              \
                        lane_ray[l] = next_ray++;                                          \
                        fill |= 1u << l;                                                   \
                        lane_count[l] = (int32_t)r_->count;                                \
                        for (a = 0; a < 3; a++) lane_base[a][l] = r_->base[a];             \
                        if (!directions)                                                   \
                            for (a = 0; a < 3; a++) {                                      \
                                lane_inv[a][l] = r_->jump_inv[a];                          \
                                lane_down[a][l] = r_->step[a] < 0 ? -1 : 0;                \
                                lane_step[a][l] = r_->step[a];                             \
                                lane_light[a][l] = r_->light[a];                           \
                            }                                                              \
                    }                                                                      \
                    occupied = busy | fill;                                                \
                    if (!occupied) break;                                                  \
                    if (fill) {                                                            \
                        /* the new rays' constants, and their lanes started afresh */      \
                        int32_t fm_[WCAST__LANES];                                         \
                        __m256i fm;                                                        \
                        for (l = 0; l < WCAST__LANES; l++) fm_[l] = (fill >> l & 1u) ? -1 : 0; \
                        fm = _mm256_loadu_si256((const __m256i *)(const void *)fm_);       \
                        WCAST__UNROLL for (a = 0; a < 3; a++) {                            \
                            base_lo[a] = _mm256_loadu_si256((const __m256i *)(const void *)lane_base[a]); \
                            base_hi[a] = _mm256_loadu_si256((const __m256i *)(const void *)(lane_base[a] + 4)); \
                        }                                                                  \
                        if (!directions) {                                                 \
                        WCAST__UNROLL for (a = 0; a < 3; a++) {                            \
                            step_lo[a] = _mm256_loadu_si256((const __m256i *)(const void *)lane_step[a]); \
                            step_hi[a] = _mm256_loadu_si256((const __m256i *)(const void *)(lane_step[a] + 4)); \
                            step_int[a] = PACKET_HIGH(step_lo[a], step_hi[a]);             \
                            step_frac[a] = PACKET_LOW(step_lo[a], step_hi[a]);             \
                            inv_step[a] = _mm256_loadu_ps(lane_inv[a]);                    \
                            step_down[a] = _mm256_loadu_si256((const __m256i *)(const void *)lane_down[a]); \
                            light[a] = _mm256_loadu_ps(lane_light[a]);                     \
                        }                                                                  \
                        }                                                                  \
                        directions = shared;                                               \
                        count = _mm256_loadu_si256((const __m256i *)(const void *)lane_count); \
                        {                                                                  \
                            const __m256 fmf = _mm256_castsi256_ps(fm);                    \
                            cr = _mm256_andnot_ps(fmf, cr);                                \
                            cg = _mm256_andnot_ps(fmf, cg);                                \
                            cb = _mm256_andnot_ps(fmf, cb);                                \
                            tr = _mm256_blendv_ps(tr, _mm256_set1_ps(1.0f), fmf);          \
                        }                                                                  \
                        samples = _mm256_andnot_si256(fm, samples);                        \
                        skipped = _mm256_andnot_si256(fm, skipped);                        \
                        level_sum = _mm256_andnot_si256(fm, level_sum);                    \
                        done_at = _mm256_andnot_si256(fm, done_at);                        \
                        i_end = _mm256_andnot_si256(fm, i_end);                            \
                        stopped_any = _mm256_andnot_si256(fm, stopped_any);                \
                        level0 = _mm256_andnot_si256(fm, level0);                          \
                        i = _mm256_andnot_si256(fm, i);                                    \
                        alive = _mm256_or_si256(_mm256_andnot_si256(fm, alive),            \
                                                _mm256_and_si256(fm, _mm256_cmpgt_epi32(count, zero))); \
                        p_work = _mm256_andnot_si256(fm, p_work);                          \
                        p_range = _mm256_andnot_si256(fm, p_range);                        \
                        p_skip = _mm256_andnot_si256(fm, p_skip);                          \
                        inrange = _mm256_cmpgt_epi32(count, i);                            \
                        fresh = 1;                                                         \
                    }                                                                      \
                }                                                                          \
            }                                                                              \
            if (fresh) {                                                                   \
                /* Positions of the lanes' points from i: base + i * step, exact. */       \
                __m256i i_lo = _mm256_cvtepu32_epi64(_mm256_castsi256_si128(i));           \
                __m256i i_hi = _mm256_cvtepu32_epi64(_mm256_extracti128_si256(i, 1));      \
                WCAST__UNROLL for (a = 0; a < 3; a++) {                                    \
                    __m256i p_lo = packet_coord(base_lo[a], step_lo[a], i_lo);             \
                    __m256i p_hi = packet_coord(base_hi[a], step_hi[a], i_hi);             \
                    pos_int[a] = PACKET_HIGH(p_lo, p_hi);                                  \
                    pos_frac[a] = PACKET_LOW(p_lo, p_hi);                                  \
                }                                                                          \
                fresh = 0;                                                                 \
            }                                                                              \
            vx = pos_int[0];                                                               \
            vy = pos_int[1];                                                               \
            vz = pos_int[2];                                                               \
            lo_x = pos_frac[0];                                                            \
            lo_y = pos_frac[1];                                                            \
            lo_z = pos_frac[2];                                                            \
            /* Cells: clamped to the last one on the top faces (fraction 1). */           \
            cx = _mm256_min_epi32(vx, cell_max_x);                                         \
            cy = _mm256_min_epi32(vy, cell_max_y);                                         \
            cz = _mm256_min_epi32(vz, cell_max_z);                                         \
            cell = _mm256_add_epi32(cx, _mm256_add_epi32(_mm256_mullo_epi32(cy, vsy),      \
                                                         _mm256_mullo_epi32(cz, vsz)));    \
            cell = _mm256_blendv_epi8(safe_cell, cell, inrange);                           \
            /* Fractions; on a top face the clamped cell adds exactly 1. */               \
            fx = _mm256_add_ps(_mm256_mul_ps(packet_u32_to_float_##ISA(lo_x), fraction_scale),   \
                               _mm256_cvtepi32_ps(_mm256_sub_epi32(vx, cx)));              \
            fy = _mm256_add_ps(_mm256_mul_ps(packet_u32_to_float_##ISA(lo_y), fraction_scale),   \
                               _mm256_cvtepi32_ps(_mm256_sub_epi32(vy, cy)));              \
            fz = _mm256_add_ps(_mm256_mul_ps(packet_u32_to_float_##ISA(lo_z), fraction_scale),   \
                               _mm256_cvtepi32_ps(_mm256_sub_epi32(vz, cz)));              \
            work_r = inrange;                                                              \
            advance = one;                                                                 \
            if (SKIP_EMPTY) {                                                              \
                /* Two independent products: the next point waits on this read. */        \
                __m256i bidx = _mm256_add_epi32(                                           \
                    _mm256_add_epi32(_mm256_srli_epi32(cx, WCAST__BLOCK_SHIFT),            \
                                     _mm256_mullo_epi32(block_dx, _mm256_srli_epi32(cy, WCAST__BLOCK_SHIFT))), \
                    _mm256_mullo_epi32(block_dxy, _mm256_srli_epi32(cz, WCAST__BLOCK_SHIFT))); \
                __m256i code, dist, empty, jump;                                           \
                bidx = _mm256_and_si256(bidx, inrange); /* lanes off their ray: block 0 */ \
                code = PACKET_GATHER(loads, m->block_empty, bidx, 1);                   \
                dist = _mm256_and_si256(code, _mm256_set1_epi32((int32_t)WCAST__BLOCK_DIST_MASK)); \
                empty = _mm256_and_si256(_mm256_cmpgt_epi32(dist, zero), inrange);         \
                steps = _mm256_and_si256(code, _mm256_set1_epi32((int32_t)WCAST__BLOCK_STEPS)); \
                block_bits = _mm256_and_si256(                                             \
                    code, _mm256_set1_epi32((int32_t)(WCAST__BLOCK_STEPS | WCAST__BLOCK_LEVEL_MASK))); \
                work_r = _mm256_andnot_si256(empty, inrange);                              \
                /* A predicted branch: inside occupied space the next point then   */     \
                /* need not wait for the jumps of lanes that have none.            */     \
                if (!_mm256_testz_si256(empty, empty)) {                                   \
                    /* The empty box of chessboard distance d spans blocks b - d + 1 ..  */ \
                    /* b + d - 1 per axis. Points i + j stay in it while j * |step| <    */ \
                    /* the room r to its face ahead; r less a margin above its float     */ \
                    /* error (2^-20 voxel), times the shrunk 1 / |step|, truncated, is a */ \
                    /* j that does: skip points i .. i + j (the scalar loop's exact end  */ \
                    /* can only be as far or farther, and the points are all empty).     */ \
                    const __m256i d2 = _mm256_slli_epi32(dist, WCAST__BLOCK_SHIFT);        \
                    const __m256 margin = _mm256_set1_ps(0x1p-20f);                        \
                    const __m256i cc[3] = {cx, cy, cz};                                    \
                    const __m256 ff[3] = {fx, fy, fz};                                     \
                    __m256 most = _mm256_cvtepi32_ps(_mm256_sub_epi32(count, i));          \
                    WCAST__UNROLL for (a = 0; a < 3; a++) {                                \
                        /* block start (cells) of the lane's block */                      \
                        __m256i start = _mm256_slli_epi32(_mm256_srli_epi32(cc[a], WCAST__BLOCK_SHIFT), \
                                                          WCAST__BLOCK_SHIFT);             \
                        __m256i top = _mm256_add_epi32(start, d2);                         \
                        __m256i bottom = _mm256_sub_epi32(                                 \
                            _mm256_add_epi32(start, _mm256_set1_epi32((int32_t)WCAST__BLOCK)), d2); \
                        __m256 up = _mm256_sub_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(top, cc[a])), ff[a]); \
                        __m256 dn = _mm256_add_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(cc[a], bottom)), ff[a]); \
                        __m256 room = _mm256_blendv_ps(up, dn, _mm256_castsi256_ps(step_down[a])); \
                        most = _mm256_min_ps(most, _mm256_mul_ps(_mm256_sub_ps(room, margin), inv_step[a])); \
                    }                                                                      \
                    jump = _mm256_add_epi32(_mm256_max_epi32(_mm256_cvttps_epi32(most), zero), one); \
                    jump = _mm256_min_epi32(jump, _mm256_sub_epi32(count, i));             \
                    advance = _mm256_blendv_epi8(one, jump, empty);                        \
                    jumped = 1;                                                            \
                    skip_now = _mm256_and_si256(advance, empty);                           \
                }                                                                          \
            }                                                                              \
            todo = (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_and_si256(work_r, alive)));\
            if (todo) {                                                                    \
                __m256 k[8], value;                                                        \
                __m256i e, level = zero;                                                   \
                int wide = 0; /* xwords hold c - 1 .. c + 2 of each row (bytes) */         \
                __m256i xwords[4];                                                         \
                (void)xwords;                                                              \
                (void)wide;                                                                \
                __m256i xpairs = zero; /* integer samples: the x weights */                \
                (void)xpairs;                                                              \
                if (XWEIGHTS_##SUFFIX) xpairs = packet_xweight_pairs(lo_x, vx, cx);        \
                if (WORDS16_##SUFFIX) {                                                    \
                    /* 16-bit: the rows' words give the x sums, and the corners */         \
                    /* when shading needs them                                   */        \
                    __m256i words16[4];                                                    \
                    packet_row_words16(loads, vox, cell, vsy, vsz, words16);                      \
                    if (SHADING) PACKET_CORNERS_WORDS_##SUFFIX(words16, k);                \
                    value = PACKET_VALUE_WORDS_##SUFFIX(words16, xpairs, fy, fz);          \
                } else if (!SHADING && XWEIGHTS_##SUFFIX && PACKET_GATHER_OK_##SUFFIX(cell)) { \
                    /* (the corners are not needed: rows straight to x sums) */            \
                    value = packet_value_u8(loads, (const uint8_t *)(const void *)vox, cell, vsy, \
                                            vsz, xpairs, fy, fz);                          \
                } else {                                                                   \
                if (SHADING && PACKET_WIDE_OK_##SUFFIX(cell, last_cell)) {                 \
                    /* the words only: stage B makes the corners if it shades */           \
                    PACKET_ROWS_WIDE_##SUFFIX(loads, vox, cell, vsy, vsz, xwords);         \
                    wide = 1;                                                              \
                    value = PACKET_VALUE_WIDE_##SUFFIX(xwords, xpairs, fy, fz);            \
                } else {                                                                   \
                if (PACKET_GATHER_OK_##SUFFIX(cell)) {                                     \
                    packet_corners_##SUFFIX(loads, vox, cell, vsy, vsz, k);                \
                } else {                                                                   \
                    float corner[8][WCAST__LANES];                                         \
                    int32_t cells[WCAST__LANES];                                           \
                    const size_t sy = m->stride_y, sz = m->stride_z;                       \
                    int q;                                                                 \
                    _mm256_storeu_si256((__m256i *)(void *)cells, cell);                   \
                    for (l = 0; l < WCAST__LANES; l++) {                                   \
                        const TYPE *c = vox + cells[l];                                    \
                        corner[0][l] = TO_FLOAT_##SUFFIX(c[0]);                            \
                        corner[1][l] = TO_FLOAT_##SUFFIX(c[1]);                            \
                        corner[2][l] = TO_FLOAT_##SUFFIX(c[sy]);                           \
                        corner[3][l] = TO_FLOAT_##SUFFIX(c[sy + 1]);                       \
                        corner[4][l] = TO_FLOAT_##SUFFIX(c[sz]);                           \
                        corner[5][l] = TO_FLOAT_##SUFFIX(c[sz + 1]);                       \
                        corner[6][l] = TO_FLOAT_##SUFFIX(c[sz + sy]);                      \
                        corner[7][l] = TO_FLOAT_##SUFFIX(c[sz + sy + 1]);                  \
                    }                                                                      \
                    for (q = 0; q < 8; q++) k[q] = _mm256_loadu_ps(corner[q]);             \
                }                                                                          \
                value = XWEIGHTS_##SUFFIX ? packet_trilinear_xw(k, xpairs, fy, fz)          \
                                          : packet_trilinear(k, fx, fy, fz);               \
                }                                                                          \
                }                                                                          \
                /* The scalar entry: truncate, then clamp as integers. */                  \
                e = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(value, value_scale), value_offset)); \
                e = _mm256_min_epi32(_mm256_max_epi32(e, zero), entry_last);               \
                clear_now = _mm256_or_si256(_mm256_cmpgt_epi32(visible_first, e),          \
                                            _mm256_cmpgt_epi32(e, visible_last));          \
                e = _mm256_slli_epi32(e, 2);                                               \
                if (ADAPTIVE && (!SKIP_EMPTY || !_mm256_testz_si256(block_bits, work_r))) { \
                    leveled = 1;                                                           \
                    /* (With skipping, only blocks marked in the map have levels > 0, */ \
                    /* and only the STEPS ones need the index read.)                   */ \
                    if (SKIP_EMPTY)                                                        \
                        level = _mm256_srli_epi32(                                         \
                            _mm256_and_si256(block_bits,                                   \
                                             _mm256_set1_epi32((int32_t)WCAST__BLOCK_LEVEL_MASK)), \
                            WCAST__BLOCK_LEVEL_SHIFT);                                     \
                    if (!SKIP_EMPTY || !_mm256_testz_si256(steps, work_r)) {               \
                    /* The level of voxel (vx, vy, vz): its nibble, read as the top   */  \
                    /* byte of the word 3 bytes before it (never past the index's end). */ \
                    __m256i index_level, voxel = _mm256_add_epi32(                         \
                        vx, _mm256_add_epi32(_mm256_mullo_epi32(vy, vsy), _mm256_mullo_epi32(vz, vsz))); \
                    __m256i at, w;                                                         \
                    voxel = _mm256_blendv_epi8(safe_cell, voxel, work_r);                  \
                    at = _mm256_sub_epi32(_mm256_srli_epi32(voxel, 1), _mm256_set1_epi32(3)); \
                    if (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(zero, at)))) { \
                        int32_t vs[WCAST__LANES], lv[WCAST__LANES];                        \
                        _mm256_storeu_si256((__m256i *)(void *)vs, voxel);                 \
                        for (l = 0; l < WCAST__LANES; l++)                                 \
                            lv[l] = (m->index->packed[(uint32_t)vs[l] >> 1] >>             \
                                     (((uint32_t)vs[l] & 1u) << 2)) & 15;                  \
                        index_level = _mm256_loadu_si256((const __m256i *)(const void *)lv); \
                    } else {                                                               \
                        w = PACKET_GATHER(loads, m->index->packed, at, 1);                 \
                        index_level = _mm256_srlv_epi32(                                   \
                            _mm256_srli_epi32(w, 24),                                      \
                            _mm256_slli_epi32(_mm256_and_si256(voxel, one), 2));           \
                        index_level = _mm256_and_si256(index_level, _mm256_set1_epi32(15)); \
                    }                                                                      \
                    level = SKIP_EMPTY ? _mm256_blendv_epi8(level, index_level,            \
                                                            _mm256_cmpgt_epi32(steps, zero)) \
                                       : index_level;                                      \
                    }                                                                      \
                    level = _mm256_and_si256(_mm256_min_epi32(level, level_max), work_r);  \
                    e = _mm256_add_epi32(e, _mm256_mullo_epi32(level, level_stride));      \
                    /* A point at level L steps 2^L grid points (no branch on whether */  \
                    /* any lane is above level 0: mixed levels made it mispredicted).  */  \
                    advance = _mm256_blendv_epi8(advance, _mm256_sllv_epi32(one, level), work_r); \
                    step_shift = level; /* (0 on the lanes without work) */               \
                }                                                                          \
                e_now = e;                                                                 \
                level_now = level;                                                         \
                if (SHADING) {                                                             \
                    /* what the shading of this point needs, for stage B next turn */      \
                    packet_shade_state *sa = &shade_state[turn & 1u];                      \
                    int q;                                                                 \
                    if (wide)                                                              \
                        WCAST__UNROLL for (q = 0; q < 4; q++) sa->xwords[q] = xwords[q];   \
                    else                                                                   \
                        WCAST__UNROLL for (q = 0; q < 8; q++) sa->k[q] = k[q];             \
                    sa->wide = wide;                                                       \
                    sa->fx = fx;                                                           \
                    sa->fy = fy;                                                           \
                    sa->fz = fz;                                                           \
                    sa->cell = cell;                                                       \
                    sa->cx = cx;                                                           \
                    sa->cy = cy;                                                           \
                    sa->cz = cz;                                                           \
                }                                                                          \
            }                                                                              \
            {                                                                              \
                /* stage B: the pending point, for lanes still marching */                 \
                const __m256i work_b = _mm256_and_si256(p_work, alive);                    \
                skipped = _mm256_add_epi32(skipped, _mm256_and_si256(p_skip, alive));      \
                if (!_mm256_testz_si256(work_b, work_b)) {                                 \
                    __m256 r, g, b, alpha;                                                 \
                    const __m256i e = p_e, work = work_b, i_b = p_i;                       \
                    __m256i level = p_level;                                               \
                    /* Turns whose every sample adds nothing skip the table, the  */      \
                    /* shading, the compositing and the termination test (tr does */      \
                    /* not change): in the gaps the uniform loop samples, and     */      \
                    /* where the data is below what the transfer function shows   */      \
                    /* (VTK scene, neghip 512x512: the reference 14 %, E = 0 +    */      \
                    /* skipping 3 % faster). Not in the unshaded loops that jump  */      \
                    /* the gaps, which have few such turns (D4 E = 10: 1-2 %      */      \
                    /* slower with the test).                                      */      \
                    const int adds = (SKIP_EMPTY && !SHADING) || !_mm256_testc_si256(p_clear, work); \
                if (adds) {                                                                \
                packet_rgba(tables, e, &r, &g, &b, &alpha);                                \
                if (SHADING) {                                                             \
                    const packet_shade_state *sh = &shade_state[(turn & 1u) ^ 1u];         \
                if (SHADING) {                                                             \
                    /* Visible samples: eight at a time where the cell is inner (bytes), */ \
                    /* the other lanes by the scalar function.                          */ \
                    __m256i lit_v = _mm256_and_si256(                                      \
                        _mm256_castps_si256(_mm256_cmp_ps(alpha, _mm256_setzero_ps(), _CMP_GT_OQ)), work); \
                    unsigned lit = (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(lit_v)); \
                    /* the corners: stage A kept only the words when it read them wide */ \
                    __m256 k_wide[8];                                                      \
                    const __m256 *kp = sh->k;                                              \
                    if (lit && sh->wide) {                                                 \
                        PACKET_CORNERS_FROM_WIDE_##SUFFIX(sh->xwords, k_wide);             \
                        kp = k_wide;                                                       \
                    }                                                                      \
                    if (lit) {                                                             \
                        /* (zeroed: inlined, the lanes' use is not seen to be set) */      \
                        __m256 sh_scale = _mm256_setzero_ps(), sh_add = sh_scale;          \
                        __m256i done_v = PACKET_SHADE_##SUFFIX(                            \
                            loads, vox, m, light, sh->cell, sh->cx, sh->cy, sh->cz, sh->fx, sh->fy, sh->fz, kp, sh->wide ? sh->xwords : NULL, alpha, lit_v, \
                            &sh_scale, &sh_add);                                           \
                        unsigned done_lanes =                                              \
                            (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(done_v));     \
                        if (done_lanes) {                                                  \
                            packet_apply_shade(&r, &g, &b, sh_scale, sh_add, done_v);      \
                            lit &= ~done_lanes;                                            \
                        }                                                                  \
                        if (lit) {                                                         \
                            /* cells next to the volume's faces: clamped, still 8 at once */ \
                            done_v = PACKET_SHADE_CLAMPED_##SUFFIX(                        \
                                loads, vox, m, light, sh->cx, sh->cy, sh->cz, sh->fx, sh->fy, sh->fz, alpha, \
                                _mm256_andnot_si256(done_v, lit_v), &sh_scale, &sh_add);   \
                            done_lanes = (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(done_v)); \
                            if (done_lanes) {                                              \
                                packet_apply_shade(&r, &g, &b, sh_scale, sh_add, done_v);  \
                                lit &= ~done_lanes;                                        \
                            }                                                              \
                        }                                                                  \
                    }                                                                      \
                    if (lit) {                                                             \
                        float corner[8][WCAST__LANES], fxs[WCAST__LANES], fys[WCAST__LANES]; \
                        float fzs[WCAST__LANES], al[WCAST__LANES];                         \
                        float rs[WCAST__LANES], gs[WCAST__LANES], bs[WCAST__LANES];        \
                        int32_t cells[WCAST__LANES], lx[WCAST__LANES], ly[WCAST__LANES];   \
                        int32_t lz[WCAST__LANES];                                          \
                        int q;                                                             \
                        for (q = 0; q < 8; q++) _mm256_storeu_ps(corner[q], kp[q]);         \
                        _mm256_storeu_ps(fxs, sh->fx);                                     \
                        _mm256_storeu_ps(fys, sh->fy);                                     \
                        _mm256_storeu_ps(fzs, sh->fz);                                     \
                        _mm256_storeu_ps(al, alpha);                                       \
                        _mm256_storeu_ps(rs, r);                                           \
                        _mm256_storeu_ps(gs, g);                                           \
                        _mm256_storeu_ps(bs, b);                                           \
                        _mm256_storeu_si256((__m256i *)(void *)cells, sh->cell);           \
                        _mm256_storeu_si256((__m256i *)(void *)lx, sh->cx);                \
                        _mm256_storeu_si256((__m256i *)(void *)ly, sh->cy);                \
                        _mm256_storeu_si256((__m256i *)(void *)lz, sh->cz);                \
                        while (lit) {                                                      \
                            float kc[8];                                                   \
                            shade_terms t;                                                 \
                            l = __builtin_ctz(lit);                                        \
                            lit &= lit - 1u;                                               \
                            for (q = 0; q < 8; q++) kc[q] = corner[q][l];                  \
                            t = shade_avx2_##SUFFIX(vox, m, &rays[lane_ray[l]], (size_t)cells[l], \
                                                    lx[l], ly[l], lz[l], fxs[l], fys[l],   \
                                                    fzs[l], kc, al[l]);                    \
                            rs[l] = rs[l] * t.scale + t.add;                               \
                            gs[l] = gs[l] * t.scale + t.add;                               \
                            bs[l] = bs[l] * t.scale + t.add;                               \
                        }                                                                  \
                        r = _mm256_loadu_ps(rs);                                           \
                        g = _mm256_loadu_ps(gs);                                           \
                        b = _mm256_loadu_ps(bs);                                           \
                    }                                                                      \
                }                                                                          \
                }                                                                          \
                /* Lanes without a sample composite with weight 0 (their table  */   \
                /* entries are finite, so + 0 * x: no change, bit for bit).      */   \
                {                                                                          \
                    const __m256 weight = _mm256_and_ps(tr, _mm256_castsi256_ps(work));    \
                    cr = _mm256_add_ps(cr, _mm256_mul_ps(weight, r));                      \
                    cg = _mm256_add_ps(cg, _mm256_mul_ps(weight, g));                      \
                    cb = _mm256_add_ps(cb, _mm256_mul_ps(weight, b));                      \
                    tr = _mm256_sub_ps(tr, _mm256_mul_ps(weight, alpha));                  \
                }                                                                          \
                }                                                                          \
                samples = _mm256_sub_epi32(samples, work);                                 \
                if (ADAPTIVE && p_leveled) {                                               \
                    /* Per level, counted in vectors without branches. */                 \
                    level = _mm256_and_si256(level, work);                                 \
                    level0 = _mm256_sub_epi32(level0, _mm256_and_si256(_mm256_cmpeq_epi32(level, zero), work)); \
                    level_sum = _mm256_add_epi32(level_sum, level);                        \
                    for (l = 1; l <= count_levels; l++)                                    \
                        level_count[l] = _mm256_sub_epi32(                                 \
                            level_count[l], _mm256_cmpeq_epi32(level, _mm256_set1_epi32(l))); \
                } else if (ADAPTIVE) {                                                     \
                    level0 = _mm256_sub_epi32(level0, work); /* every level 0 */          \
                }                                                                          \
                if (adds) {                                                                \
                    /* Early termination, lane by lane: the lane ends at this point. */   \
                    __m256i stopped = _mm256_and_si256(                                    \
                        _mm256_castps_si256(_mm256_cmp_ps(tr, stop, _CMP_LE_OQ)), work);   \
                    if (!_mm256_testz_si256(stopped, stopped)) {                           \
                        done_at = _mm256_blendv_epi8(done_at, _mm256_add_epi32(i_b, one), stopped); \
                        stopped_any = _mm256_or_si256(stopped_any, stopped);               \
                        alive = _mm256_andnot_si256(stopped, alive);                       \
                    }                                                                      \
                }                                                                          \
                }                                                                          \
            }                                                                              \
            p_e = e_now;                                                                   \
            p_work = work_r;                                                               \
            p_skip = skip_now;                                                             \
            p_level = level_now;                                                           \
            p_leveled = leveled;                                                           \
            p_i = i;                                                                       \
            p_range = inrange;                                                             \
            p_clear = clear_now;                                                           \
            turn++;                                                                        \
            i = _mm256_add_epi32(i, advance);                                              \
            if (ADAPTIVE) i_end = _mm256_blendv_epi8(i_end, i, inrange);                   \
            {                                                                              \
                /* One point on in every lane (the common case): add the step as  */      \
                /* 32.32 halves with the carry, exactly; otherwise recompute.     */      \
                __m256i not_one = _mm256_xor_si256(advance, one);                          \
                if (!ADAPTIVE && _mm256_testz_si256(not_one, not_one)) {                   \
                    WCAST__UNROLL for (a = 0; a < 3; a++)                                  \
                        packet_step_add(&pos_int[a], &pos_frac[a], step_int[a], step_frac[a]); \
                } else if (ADAPTIVE && !jumped && !leveled) {                              \
                    /* every lane one point on (no jump, no level read; per axis, as */  \
                    /* below)                                                          */  \
                    packet_step_add(&pos_int[0], &pos_frac[0], step_int[0], step_frac[0]); \
                    packet_step_add(&pos_int[1], &pos_frac[1], step_int[1], step_frac[1]); \
                    packet_step_add(&pos_int[2], &pos_frac[2], step_int[2], step_frac[2]); \
                } else if (ADAPTIVE && !jumped) {                                          \
                    /* Steps of 2^L points (axis by axis, not a loop: clang 14 would */   \
                    /* not unroll one here in the adaptive shaded loop, and warned). */   \
                    packet_step_add_shifted(&pos_int[0], &pos_frac[0], step_int[0], step_frac[0], step_shift); \
                    packet_step_add_shifted(&pos_int[1], &pos_frac[1], step_int[1], step_frac[1], step_shift); \
                    packet_step_add_shifted(&pos_int[2], &pos_frac[2], step_int[2], step_frac[2], step_shift); \
                } else {                                                                   \
                    fresh = 1;                                                             \
                }                                                                          \
            }                                                                              \
        }                                                                                  \
        }                                                                                  \
        for (l = 1; l <= count_levels; l++) {                                              \
            uint32_t c_[WCAST__LANES];                                                     \
            _mm256_storeu_si256((__m256i *)(void *)c_, level_count[l]);                    \
            for (a = 0; a < WCAST__LANES; a++) per_level[l] += c_[a];                      \
        }                                                                                  \
    }

#define DEFINE_PACKET_LOOPS(ISA, ATTR, SUFFIX, TYPE)                                       \
    DEFINE_VARIANTS(DEFINE_PACKET_MARCH, ISA, ATTR, SUFFIX, TYPE)
#define DEFINE_PACKET_ISA(ISA, ATTR)                                                       \
    DEFINE_PACKET_LOOPS(ISA, ATTR, u8, uint8_t)                                            \
    DEFINE_PACKET_LOOPS(ISA, ATTR, i16, int16_t)                                           \
    DEFINE_PACKET_LOOPS(ISA, ATTR, u16, uint16_t)                                          \
    DEFINE_PACKET_LOOPS(ISA, ATTR, f32, float)
#define LANE_LOADS_avx2 0
#define LANE_LOADS_avx2_loads 1
#define LANE_LOADS_avx512 0
#define LANE_LOADS_avx512_loads 1
DEFINE_PACKET_ISA(avx2, WCAST__AVX2_ATTR)
DEFINE_PACKET_ISA(avx2_loads, WCAST__AVX2_ATTR)
#if WCAST__AVX512
/* (the helpers above are AVX2 functions inlined into these, and compiled
 * there with the caller's registers) */
DEFINE_PACKET_ISA(avx512, WCAST__AVX512_ATTR)
DEFINE_PACKET_ISA(avx512_loads, WCAST__AVX512_ATTR)
#endif

typedef void (*packet_fn)(const march_ctx *, const ray_in *, ray_out *, int, uint64_t *);
#define PACKET_ROW(ISA, SUFFIX)                                                            \
    {packet_##ISA##_##SUFFIX##_0, packet_##ISA##_##SUFFIX##_1, packet_##ISA##_##SUFFIX##_2, \
     packet_##ISA##_##SUFFIX##_3, packet_##ISA##_##SUFFIX##_4, packet_##ISA##_##SUFFIX##_5, \
     packet_##ISA##_##SUFFIX##_6, packet_##ISA##_##SUFFIX##_7}
#define PACKET_ISA(ISA)                                                                    \
    {PACKET_ROW(ISA, u8), PACKET_ROW(ISA, i16), PACKET_ROW(ISA, u16), PACKET_ROW(ISA, f32)}
/* [AVX2, AVX2 with lane loads, AVX-512, AVX-512 with lane loads][sample type - 1]
 * [adaptive * 4 + skip_empty * 2 + shading] */
static const packet_fn packet_table[2 + 2 * WCAST__AVX512][4][8] = {
    PACKET_ISA(avx2),
    PACKET_ISA(avx2_loads),
#if WCAST__AVX512
    PACKET_ISA(avx512),
    PACKET_ISA(avx512_loads),
#endif
};
#endif

typedef void (*march_fn)(const march_ctx *, const ray_in *, ray_out *, uint64_t *);

/* [isa][sample type - 1][adaptive * 4 + skip_empty * 2 + shading] */
#define MARCH_ROW(ISA, SUFFIX)                                                             \
    {march_##ISA##_##SUFFIX##_0, march_##ISA##_##SUFFIX##_1, march_##ISA##_##SUFFIX##_2,   \
     march_##ISA##_##SUFFIX##_3, march_##ISA##_##SUFFIX##_4, march_##ISA##_##SUFFIX##_5,   \
     march_##ISA##_##SUFFIX##_6, march_##ISA##_##SUFFIX##_7}
#define MARCH_ISA(ISA) {MARCH_ROW(ISA, u8), MARCH_ROW(ISA, i16), MARCH_ROW(ISA, u16), MARCH_ROW(ISA, f32)}
static const march_fn march_table[1 + WCAST__AVX2][4][8] = {
    MARCH_ISA(base),
#if WCAST__AVX2
    MARCH_ISA(avx2),
#endif
};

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
    run_packet(r, &p->m, p->adaptive, q->in, q->out, q->n, c->samples_per_level);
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
    int packets, setup4, bounds, counting, routing;
    int32_t rect[WCAST__ROUTE_BLOCKS][4];
    uint32_t route_bits[(WCAST__BOUNDS_WIDE * WCAST__BOUNDS_WIDE + 31) / 32];
    const uint32_t *route; /* route_bits when routing, else NULL (path_of_ray) */
    /* the occupancy bounds of the current chunk's pixels: here, or the
     * whole tile's in `wide` */
    double stack_in[WCAST__BOUNDS_TILE * WCAST__BOUNDS_TILE];
    double stack_out[WCAST__BOUNDS_TILE * WCAST__BOUNDS_TILE];
    double *t_in = stack_in, *t_out = stack_out, *wide = NULL;
    uint32_t chunk_side = WCAST__BOUNDS_TILE;

    if ((st = wcast__render_check(renderer, camera, frame, err)) != WCAST_OK) return st;
    if (tile_width == 0 || tile_height == 0 || tile_x >= frame->width ||
        tile_y >= frame->height || tile_width > frame->width - tile_x ||
        tile_height > frame->height - tile_y)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "tile %ux%u at (%u, %u) is empty or not inside the %ux%u frame",
                           (unsigned)tile_width, (unsigned)tile_height, (unsigned)tile_x,
                           (unsigned)tile_y, (unsigned)frame->width, (unsigned)frame->height);
    wcast__view_setup(camera, renderer->volume, frame->width, frame->height, &view);
    bounds = renderer->use_bounds && renderer->skip_empty && renderer->occupancy.levels &&
             view.projection == WCAST_PROJECTION_ORTHOGRAPHIC;
    routing = bounds && renderer->stepping_count > 0;
    for (k = 0; k < 2; k++) {
        ray_path *p = &path[k];
        march_setup(renderer, &p->m);
        p->adaptive = k == 0 && renderer->adaptive_loop;
        /* Rays cut to the bounds jump the gaps between only where that pays;
         * the adaptive loop always looks blocks up (they hold its levels). */
        p->m.skip_loop = renderer->skip_empty &&
                         (!bounds || renderer->jump_empty || p->adaptive);
        /* (isa 2 differs only in the packet loops) */
        p->march = march_table[renderer->isa >= 1 && WCAST__AVX2 ? 1 : 0]
                              [renderer->volume->sample_type - 1]
                              [(p->adaptive != 0) * 4 + (p->m.skip_loop != 0) * 2 +
                               (renderer->shading != 0)];
        /* (every orthographic ray takes ray_frame's step, jump_inv and light) */
        p->m.shared_direction = view.projection == WCAST_PROJECTION_ORTHOGRAPHIC;
        /* rays cut to the bounds that sample the gaps are cut to their occupied ends */
        p->tighten = bounds && !p->m.skip_loop;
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
    /* Without counters, a ray outside the bounds is only its background
     * pixel: no set-up to count its points (neghip skipping 1 thread:
     * 512x512 4 %, 150x150 2.5 % of the frame). */
    counting = counters != NULL;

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
        wcast__occupancy_bounds(&renderer->occupancy, renderer->volume, &view, renderer->isa,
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

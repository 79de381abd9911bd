/*
 * packet.h -- the ray march for packets of eight rays, one per vector lane
 * (AVX2 or AVX-512 with 256-bit vectors). Included by lib/packet_<isa>.c,
 * each of which compiles the loops for one instruction set and one form of
 * the loads, and their table, with DEFINE_PACKET_ISA.
 */
#ifndef WCAST_PACKET_H
#define WCAST_PACKET_H

#include "march.h"

#if WCAST__AVX2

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

/* The scalar shading (AVX2), for the lanes the packets shade one by one
 * (DEFINE_PACKET_ISA defines it in every file that compiles packets). */
#define DEFINE_PACKET_SCALAR_SHADE(SUFFIX, TYPE)                                            \
    DEFINE_TRILINEAR(SUFFIX, TYPE)                                                         \
    DEFINE_SHADE(avx2, WCAST__AVX2_ATTR, SUFFIX, TYPE)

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
 * through the scalar function). Masked gathers read the words of the lanes
 * with a sample in such a cell, lit or not (`work`: so that the reads need
 * not wait for the table's alpha; neghip 512x512 shaded, 1-4 % faster):
 * along x the word at row - 1 holds (c - 1, c, c + 1, c + 2); along y and z
 * the word at the -1 neighbour starts with its pair, the one ending 2 before
 * the +2 neighbour ends with its pair, so no word reaches outside the volume. */
/* (always inlined: in the AVX-512 packets it then shares their 32
 * registers; neghip shaded 150x150 and 512x512: 2 % faster) */
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256i packet_shade_u8(
    int loads, const uint8_t *v, const march_ctx *m, const __m256 light[3], __m256i cell, __m256i cx,
    __m256i cy, __m256i cz, __m256 fx, __m256 fy, __m256 fz, const __m256 k[8],
    const __m256i *xwords, __m256 alpha, __m256i work, __m256i lit, __m256 *scale, __m256 *add)
{
    const int *base = (const int *)(const void *)v;
    const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);
    const __m256i low = _mm256_set1_epi32(0xff);
    const __m256i sy = _mm256_set1_epi32((int32_t)m->stride_y);
    const __m256i sz = _mm256_set1_epi32((int32_t)m->stride_z);
    const __m256 fone = _mm256_set1_ps(1.0f);
    /* the lanes whose neighbour words are read: the inner cells of every
     * sample, lit or not, so the reads need not wait for the table's alpha */
    const __m256i reads = packet_inner_cells(m, work, cx, cy, cz);
    const __m256i inner = _mm256_and_si256(reads, lit);
    __m256i w;
    __m256 ux, uy, uz, d0, d1, d2, d3, gx, gy, gz;
    int32_t lane_cell[WCAST__LANES];
    int q;
    if (_mm256_testz_si256(inner, inner)) return inner;
    if (loads) packet_lane_cells(m, cell, reads, lane_cell);
#define GATHER_AT(OFFSET) PACKET_GATHER_MASKED(loads, base, _mm256_add_epi32(cell, (OFFSET)), reads, 1)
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
                                           reads)
                        : GATHER_AT(_mm256_sub_epi32(rows[q], one));
            dx[q] = LERP_DIFF(ux, fx, k[2 * q + 1], BYTE0(w), BYTE3(w), k[2 * q]);
        }
        gx = _mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(dx[0], uy), _mm256_mul_ps(dx[1], fy)), uz),
                           _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(dx[2], uy), _mm256_mul_ps(dx[3], fy)), fz));
    }
    /* along y at the corners (x, z) = 00, 10, 01, 11 */
    packet_pair_diffs(loads, base, cell, reads, lane_cell, _mm256_sub_epi32(zero, sy), _mm256_add_epi32(sy, sy), uy,
                      fy, k[2], k[3], k[0], k[1], &d0, &d1);
    packet_pair_diffs(loads, base, cell, reads, lane_cell, _mm256_sub_epi32(sz, sy),
                      _mm256_add_epi32(sz, _mm256_add_epi32(sy, sy)), uy, fy, k[6], k[7], k[4], k[5],
                      &d2, &d3);
    gy = _mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(d0, ux), _mm256_mul_ps(d1, fx)), uz),
                       _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(d2, ux), _mm256_mul_ps(d3, fx)), fz));
    /* along z at the corners (x, y) = 00, 10, 01, 11 */
    packet_pair_diffs(loads, base, cell, reads, lane_cell, _mm256_sub_epi32(zero, sz), _mm256_add_epi32(sz, sz), uz,
                      fz, k[4], k[5], k[0], k[1], &d0, &d1);
    packet_pair_diffs(loads, base, cell, reads, lane_cell, _mm256_sub_epi32(sy, sz),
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
        const __m256i *xwords, __m256 alpha, __m256i work, __m256i lit, __m256 *scale,     \
        __m256 *add)                                                                       \
    {                                                                                      \
        const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);           \
        const __m256i sy = _mm256_set1_epi32((int32_t)m->stride_y);                        \
        const __m256i sz = _mm256_set1_epi32((int32_t)m->stride_z);                        \
        const __m256 fone = _mm256_set1_ps(1.0f);                                          \
        const __m256i rows[4] = {zero, sy, sz, _mm256_add_epi32(sy, sz)};                  \
        /* the lanes whose neighbour words are read: the inner cells of  */                \
        /* every sample, lit or not (the reads need not wait for alpha)  */                \
        const __m256i reads = packet_inner_cells(m, work, cx, cy, cz);                     \
        const __m256i inner = _mm256_and_si256(reads, lit);                                \
        __m256 ux, uy, uz, lo, hi, plo, phi, dx[4], d[4], gx, gy, gz;                      \
        int32_t lane_cell[WCAST__LANES];                                                   \
        int q;                                                                             \
        (void)xwords;                                                                      \
        if (_mm256_testz_si256(inner, inner)) return inner;                                \
        if (loads) packet_lane_cells(m, cell, reads, lane_cell);                           \
        ux = _mm256_sub_ps(fone, fx);                                                      \
        uy = _mm256_sub_ps(fone, fy);                                                      \
        uz = _mm256_sub_ps(fone, fz);                                                      \
        /* along x at the corners (y, z) = 00, 10, 01, 11: c - 1 and c + 2 */              \
        WCAST__UNROLL for (q = 0; q < 4; q++) {                                            \
            PAIR(loads, v, cell, lane_cell, _mm256_sub_epi32(rows[q], one), reads, &lo, &hi); \
            PAIR(loads, v, cell, lane_cell, _mm256_add_epi32(rows[q], one), reads, &plo, &phi); \
            dx[q] = PACKET_LERP_DIFF(ux, fx, k[2 * q + 1], lo, phi, k[2 * q]);             \
        }                                                                                  \
        gx = PACKET_BILERP(dx, uy, fy, uz, fz);                                            \
        /* along y at the corners (x, z) = 00, 10, 01, 11: rows y - 1 and y + 2 */         \
        WCAST__UNROLL for (q = 0; q < 2; q++) {                                            \
            const __m256i at = q ? sz : zero;                                              \
            PAIR(loads, v, cell, lane_cell, _mm256_sub_epi32(at, sy), reads, &lo, &hi);     \
            PAIR(loads, v, cell, lane_cell, _mm256_add_epi32(at, _mm256_add_epi32(sy, sy)), reads, \
                 &plo, &phi);                                                              \
            d[2 * q] = PACKET_LERP_DIFF(uy, fy, k[4 * q + 2], lo, plo, k[4 * q]);          \
            d[2 * q + 1] = PACKET_LERP_DIFF(uy, fy, k[4 * q + 3], hi, phi, k[4 * q + 1]);  \
        }                                                                                  \
        gy = PACKET_BILERP(d, ux, fx, uz, fz);                                             \
        /* along z at the corners (x, y) = 00, 10, 01, 11: rows z - 1 and z + 2 */         \
        WCAST__UNROLL for (q = 0; q < 2; q++) {                                            \
            const __m256i at = q ? sy : zero;                                              \
            PAIR(loads, v, cell, lane_cell, _mm256_sub_epi32(at, sz), reads, &lo, &hi);     \
            PAIR(loads, v, cell, lane_cell, _mm256_add_epi32(at, _mm256_add_epi32(sz, sz)), reads, \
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
/* packet_shade_u8 from the renderer's precomputed gradient words
 * (gradients.c: the voxels' central differences in 10-bit fields), the same
 * operations on the same exact integers, so the same bits: two words per
 * corner row (the voxels at x and x + 1) instead of eight neighbour words,
 * and no byte unpacking. */
#define PACKET_GRADIENT_FIELD(w, FIELD)                                                    \
    _mm256_cvtepi32_ps(_mm256_srai_epi32(_mm256_slli_epi32((w), 22 - 10 * (FIELD)), 22))
WCAST__AVX2_ATTR static inline __attribute__((always_inline)) __m256i packet_shade_gradients(
    int loads, const uint32_t *grads, const march_ctx *m, const __m256 light[3], __m256i cell,
    __m256i cx, __m256i cy, __m256i cz, __m256 fx, __m256 fy, __m256 fz, __m256 alpha, __m256i work,
    __m256i lit, __m256 *scale, __m256 *add)
{
    const __m256 fone = _mm256_set1_ps(1.0f);
    /* the lanes whose neighbour words are read: the inner cells of every
     * sample, lit or not, so the reads need not wait for the table's alpha */
    const __m256i reads = packet_inner_cells(m, work, cx, cy, cz);
    const __m256i inner = _mm256_and_si256(reads, lit);
    const int32_t sy = (int32_t)m->stride_y, sz = (int32_t)m->stride_z;
    const int32_t rows[4] = {0, sy, sz, sy + sz};
    /* g[row][voxel x or x + 1][axis] */
    __m256 ux, uy, uz, g[4][2][3], d[4], gx, gy, gz;
    int32_t lane_cell[WCAST__LANES];
    int q, a;
    if (_mm256_testz_si256(inner, inner)) return inner;
    packet_lane_cells(m, cell, reads, lane_cell);
    ux = _mm256_sub_ps(fone, fx);
    uy = _mm256_sub_ps(fone, fy);
    uz = _mm256_sub_ps(fone, fz);
    WCAST__UNROLL for (q = 0; q < 4; q++) {
        __m256i w0, w1;
        if (loads) {
            /* each lane's two words in one 8-byte load */
            const uint32_t *row = grads + rows[q];
            int64_t p[WCAST__LANES];
            __m256i lo4, hi4;
            int l;
            WCAST__UNROLL for (l = 0; l < WCAST__LANES; l++) memcpy(&p[l], row + lane_cell[l], 8);
            lo4 = _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_set_epi64x(p[1], p[0])),
                                          _mm_set_epi64x(p[3], p[2]), 1);
            hi4 = _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_set_epi64x(p[5], p[4])),
                                          _mm_set_epi64x(p[7], p[6]), 1);
            w0 = PACKET_LOW(lo4, hi4);
            w1 = PACKET_HIGH(lo4, hi4);
        } else {
            const __m256i at = _mm256_loadu_si256((const __m256i *)(const void *)lane_cell);
            const int *base = (const int *)(const void *)(grads + rows[q]);
            w0 = _mm256_i32gather_epi32(base, at, 4);
            w1 = _mm256_i32gather_epi32(base + 1, at, 4);
        }
        WCAST__UNROLL for (a = 0; a < 3; a++) {
            g[q][0][a] = PACKET_GRADIENT_FIELD(w0, a);
            g[q][1][a] = PACKET_GRADIENT_FIELD(w1, a);
        }
    }
#define LERP2(U, F, A, B) _mm256_add_ps(_mm256_mul_ps((U), (A)), _mm256_mul_ps((F), (B)))
    /* along x at the corner rows (y, z) = 00, 10, 01, 11 */
    WCAST__UNROLL for (q = 0; q < 4; q++) d[q] = LERP2(ux, fx, g[q][0][0], g[q][1][0]);
    gx = PACKET_BILERP(d, uy, fy, uz, fz);
    /* along y at the corners (x, z) = 00, 10, 01, 11 */
    d[0] = LERP2(uy, fy, g[0][0][1], g[1][0][1]);
    d[1] = LERP2(uy, fy, g[0][1][1], g[1][1][1]);
    d[2] = LERP2(uy, fy, g[2][0][1], g[3][0][1]);
    d[3] = LERP2(uy, fy, g[2][1][1], g[3][1][1]);
    gy = PACKET_BILERP(d, ux, fx, uz, fz);
    /* along z at the corners (x, y) = 00, 10, 01, 11 */
    d[0] = LERP2(uz, fz, g[0][0][2], g[2][0][2]);
    d[1] = LERP2(uz, fz, g[0][1][2], g[2][1][2]);
    d[2] = LERP2(uz, fz, g[1][0][2], g[3][0][2]);
    d[3] = LERP2(uz, fz, g[1][1][2], g[3][1][2]);
    gz = PACKET_BILERP(d, ux, fx, uy, fy);
#undef LERP2
    packet_headlight(light, _mm256_mul_ps(gx, _mm256_set1_ps(m->gradient_scale[0])),
                     _mm256_mul_ps(gy, _mm256_set1_ps(m->gradient_scale[1])),
                     _mm256_mul_ps(gz, _mm256_set1_ps(m->gradient_scale[2])), alpha, scale, add);
    return inner;
}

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
/* Which sample types shade from precomputed gradients when the renderer
 * has them (shading 2). */
#define GRADIENTS_OK_u8 1
#define GRADIENTS_OK_i16 0
#define GRADIENTS_OK_u16 0
#define GRADIENTS_OK_f32 0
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
 * per_level; per_level NULL when the caller asked for no counters, which
 * spares the adaptive loops' count per level of every turn that reads
 * levels). */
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
        const int counting = per_level != NULL;                                            \
        /* shaded bytes: the gradient words, if the renderer keeps them */                \
        const uint32_t *grads = SHADING && GRADIENTS_OK_##SUFFIX ? m->gradients : NULL;    \
        (void)grads;                                                                       \
        const int count_levels = ADAPTIVE && counting ? (int)m->level_max : 0;             \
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
                            if (counting)                                                  \
                                per_level[0] += ADAPTIVE ? (uint64_t)(uint32_t)zs[l]       \
                                                         : (uint64_t)ss[l];                \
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
                } else if ((!SHADING || grads) && XWEIGHTS_##SUFFIX && PACKET_GATHER_OK_##SUFFIX(cell)) { \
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
                    if (grads)                                                             \
                        ; /* (the corners are read again if a lane shades by the scalar) */ \
                    else if (wide)                                                         \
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
                    if (lit && sh->wide && !grads) {                                       \
                        PACKET_CORNERS_FROM_WIDE_##SUFFIX(sh->xwords, k_wide);             \
                        kp = k_wide;                                                       \
                    }                                                                      \
                    if (lit) {                                                             \
                        /* (zeroed: inlined, the lanes' use is not seen to be set) */      \
                        __m256 sh_scale = _mm256_setzero_ps(), sh_add = sh_scale;          \
                        __m256i done_v = grads                                             \
                            ? packet_shade_gradients(loads, grads, m, light, sh->cell, sh->cx, sh->cy, \
                                                     sh->cz, sh->fx, sh->fy, sh->fz, alpha, work, lit_v, \
                                                     &sh_scale, &sh_add)                   \
                            : PACKET_SHADE_##SUFFIX(                                       \
                            loads, vox, m, light, sh->cell, sh->cx, sh->cy, sh->cz, sh->fx, sh->fy, sh->fz, kp, sh->wide ? sh->xwords : NULL, alpha, work, lit_v, \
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
                        if (!grads)                                                        \
                            for (q = 0; q < 8; q++) _mm256_storeu_ps(corner[q], kp[q]);     \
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
                            if (grads) {                                                   \
                                /* (stage A kept no corners) */                            \
                                const TYPE *c_ = vox + cells[l];                           \
                                const size_t sy_ = m->stride_y, sz_ = m->stride_z;         \
                                kc[0] = TO_FLOAT_##SUFFIX(c_[0]);                          \
                                kc[1] = TO_FLOAT_##SUFFIX(c_[1]);                          \
                                kc[2] = TO_FLOAT_##SUFFIX(c_[sy_]);                        \
                                kc[3] = TO_FLOAT_##SUFFIX(c_[sy_ + 1]);                    \
                                kc[4] = TO_FLOAT_##SUFFIX(c_[sz_]);                        \
                                kc[5] = TO_FLOAT_##SUFFIX(c_[sz_ + 1]);                    \
                                kc[6] = TO_FLOAT_##SUFFIX(c_[sz_ + sy_]);                  \
                                kc[7] = TO_FLOAT_##SUFFIX(c_[sz_ + sy_ + 1]);              \
                            } else                                                         \
                                for (q = 0; q < 8; q++) kc[q] = corner[q][l];              \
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
                    /* Per level, counted in vectors without branches (the   */           \
                    /* level sum gives the frame's mean levels, so always).  */           \
                    level = _mm256_and_si256(level, work);                                 \
                    if (counting)                                                          \
                        level0 = _mm256_sub_epi32(                                         \
                            level0, _mm256_and_si256(_mm256_cmpeq_epi32(level, zero), work)); \
                    level_sum = _mm256_add_epi32(level_sum, level);                        \
                    for (l = 1; l <= count_levels; l++)                                    \
                        level_count[l] = _mm256_sub_epi32(                                 \
                            level_count[l], _mm256_cmpeq_epi32(level, _mm256_set1_epi32(l))); \
                } else if (ADAPTIVE && counting) {                                         \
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
/* Every loop of one packet form and its table wcast__packet_ISA
 * [sample type - 1][adaptive * 4 + skip_empty * 2 + shading]. (The helpers
 * above are AVX2 functions inlined into these, and compiled there with the
 * caller's registers: with AVX-512's 32 for the avx512 forms.) */
#define DEFINE_PACKET_ISA(ISA, ATTR)                                                       \
    DEFINE_PACKET_SCALAR_SHADE(u8, uint8_t)                                                \
    DEFINE_PACKET_SCALAR_SHADE(i16, int16_t)                                               \
    DEFINE_PACKET_SCALAR_SHADE(u16, uint16_t)                                              \
    DEFINE_PACKET_SCALAR_SHADE(f32, float)                                                 \
    DEFINE_PACKET_LOOPS(ISA, ATTR, u8, uint8_t)                                            \
    DEFINE_PACKET_LOOPS(ISA, ATTR, i16, int16_t)                                           \
    DEFINE_PACKET_LOOPS(ISA, ATTR, u16, uint16_t)                                          \
    DEFINE_PACKET_LOOPS(ISA, ATTR, f32, float)                                             \
    const packet_fn wcast__packet_##ISA[4][8] = PACKET_ISA(ISA);
#define LANE_LOADS_avx2 0
#define LANE_LOADS_avx2_loads 1
#define LANE_LOADS_avx512 0
#define LANE_LOADS_avx512_loads 1

#define PACKET_ROW(ISA, SUFFIX)                                                            \
    {packet_##ISA##_##SUFFIX##_0, packet_##ISA##_##SUFFIX##_1, packet_##ISA##_##SUFFIX##_2, \
     packet_##ISA##_##SUFFIX##_3, packet_##ISA##_##SUFFIX##_4, packet_##ISA##_##SUFFIX##_5, \
     packet_##ISA##_##SUFFIX##_6, packet_##ISA##_##SUFFIX##_7}
#define PACKET_ISA(ISA)                                                                    \
    {PACKET_ROW(ISA, u8), PACKET_ROW(ISA, i16), PACKET_ROW(ISA, u16), PACKET_ROW(ISA, f32)}

#endif
#endif

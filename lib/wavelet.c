/*
 * wavelet.c -- the analysis filters (Haar, Daubechies-4, Battle-Lemarie
 * cubic spline 33) and the half-sample mirror the transform extends with.
 *
 * Phase convention (see internal.h for the correlation form). A low-pass
 * filter h with taps at positions n = low_start .. low_start+L-1 relative to
 * 2k gives approx[k]; the high-pass filter is the orthogonal QMF partner
 *     g[n] = (-1)^n h[1 - n],
 * which lives on n = 2 - low_start - L .. 1 - low_start. The phases are
 * chosen so that the pair is centred on the coefficient's own 2-sample cell
 * {2k, 2k+1}, whose centre is 2k + 1/2:
 *   - Haar, h on {0, 1}: low and high both cover exactly the cell.
 *   - D4, h on {-1 .. 2}: both cover 2k-1 .. 2k+2, centred on 2k + 1/2.
 *   - BL33 (odd length, cannot be centred on a half sample by itself):
 *     h symmetric about 2k (n = -16..16), g symmetric about 2k+1
 *     (n = -15..17); the pair's centre is 2k + 1/2.
 * Centring keeps each detail's dependence on the voxels symmetric about its
 * cell, which is what the index's "cover" intervals and the footprint rule
 * assume, and keeps the mirrored boundary cells balanced.
 */
#include "internal.h"

#include <math.h>
#include <string.h>

/* Daubechies' 4-tap low-pass filter h0..h3 = (1+s3, 3+s3, 3-s3, 1-s3)/(4 sqrt2),
 * the same numbers PyWavelets calls db2 (its rec_lo). */
static void d4_taps(double h[4])
{
    const double s3 = sqrt(3.0), d = 4.0 * sqrt(2.0);
    h[0] = (1.0 + s3) / d;
    h[1] = (3.0 + s3) / d;
    h[2] = (3.0 - s3) / d;
    h[3] = (1.0 - s3) / d;
}

/* A(w) of the cubic-spline Battle-Lemarie construction: the autocorrelation
 * (Euler-Frobenius) polynomial of the cubic B-spline, so A(w) > 0. */
static double bl_a(double w)
{
    return (2416.0 + 2382.0 * cos(w) + 240.0 * cos(2.0 * w) + 2.0 * cos(3.0 * w)) / 5040.0;
}

/* BL33 taps h[n], n = -16..16, stored as out[n + 16].
 * H(w) = sqrt2 cos^4(w/2) sqrt(A(w) / A(2w)) is real and even, so
 *     h[n] = (1/2pi) int H(w) cos(n w) dw,
 * evaluated with the rectangle rule on N equispaced samples of [0, 2pi),
 * which is exact up to the aliased taps h[n + mN]: they decay
 * exponentially (about 0.2x per tap at n = 16), so N = 4096 leaves an
 * aliasing error far below double rounding. The taps are then truncated to
 * |n| <= 16 and, because truncation leaves H(pi) about 1e-3 away from 0
 * (constant data would then produce details), the even and the odd taps are
 * rescaled separately to sum to 1/sqrt2 each: then H(0) = sqrt2 and
 * H(pi) = 0 exactly (up to rounding). */
static void bl33_taps(double out[33])
{
    enum { SAMPLES = 4096 };
    const double two_pi = 6.283185307179586476925286766559;
    double even_sum = 0.0, odd_sum = 0.0, target = sqrt(0.5);
    int n, s;
    for (n = 0; n <= 16; n++) out[16 + n] = 0.0;
    for (s = 0; s < SAMPLES; s++) {
        double w = two_pi * (double)s / (double)SAMPLES;
        double c = cos(0.5 * w), c2 = c * c;
        double hw = sqrt(2.0) * c2 * c2 * sqrt(bl_a(w) / bl_a(2.0 * w));
        for (n = 0; n <= 16; n++) out[16 + n] += hw * cos((double)n * w);
    }
    for (n = 0; n <= 16; n++) {
        out[16 + n] /= (double)SAMPLES;
        out[16 - n] = out[16 + n];
    }
    for (n = -16; n <= 16; n++) {
        if (n % 2 != 0) odd_sum += out[16 + n];
        else even_sum += out[16 + n];
    }
    for (n = -16; n <= 16; n++) out[16 + n] *= (n % 2 != 0) ? target / odd_sum : target / even_sum;
}

int wcast__filter_get(uint32_t wavelet, wcast__filter *f)
{
    double h[WCAST__MAX_TAPS];
    uint32_t length, t;
    int32_t start;
    switch (wavelet) {
    case WCAST_WAVELET_HAAR:
        h[0] = h[1] = sqrt(0.5);
        length = 2;
        start = 0;
        break;
    case WCAST_WAVELET_D4:
        d4_taps(h);
        length = 4;
        start = -1;
        break;
    case WCAST_WAVELET_BL33:
        bl33_taps(h);
        length = 33;
        start = -16;
        break;
    default:
        return 0;
    }
    memset(f, 0, sizeof *f);
    f->wavelet = wavelet;
    f->low_start = start;
    f->low_length = length;
    f->high_start = 2 - start - (int32_t)length;
    f->high_length = length;
    for (t = 0; t < length; t++) f->low[t] = h[t];
    /* g[n] = (-1)^n h[1-n]; with n = high_start + t, 1 - n indexes h at
     * (1 - n) - low_start = length - 1 - t. */
    for (t = 0; t < length; t++) {
        int32_t n = f->high_start + (int32_t)t;
        double v = h[length - 1 - t];
        f->high[t] = (n % 2 != 0) ? -v : v;
    }
    return 1;
}

int64_t wcast__mirror(int64_t i, int64_t n)
{
    int64_t period = 2 * n;
    if (n <= 1) return 0;
    i %= period;
    if (i < 0) i += period;
    return i < n ? i : period - 1 - i;
}

/*
 * test_builtin.c -- the fast built-in volume generator (demo/builtin.c:
 * interpolated kernel tables, exact evaluation only where a voxel's error
 * interval straddles a rounding step) gives exactly the bytes of the
 * definition, evaluated here by brute force the way the generator used to
 * be written (48 exp per voxel, charges summed in order), over the whole
 * volume: at 64^3 (the size the goldens use), odd and tiny sizes, and
 * 128^3 unless WCAST_TEST_QUICK is set; on 2, 3 and 7 threads too (more
 * threads than slices at 4^3), with progress rising to exactly 1. Bad sizes
 * and a NULL buffer are refused. Byte-identical, so no tolerance.
 */
#include "builtin.h"
#include "check.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define REF_ATOMS 48

static uint32_t ref_random(uint32_t *state)
{
    *state = *state * 1664525u + 1013904223u;
    return *state >> 8;
}

static double ref_uniform01(uint32_t *state) { return (double)ref_random(state) / 16777216.0; }

/* The definition, voxel by voxel (the generator before it was made fast). */
static void reference_protein(uint32_t n, uint8_t *out)
{
    double ax[REF_ATOMS], ay[REF_ATOMS], az[REF_ATOMS], q[REF_ATOMS];
    uint32_t seed = 19980101u;
    const double lambda = 0.2, soft = 0.02, scale = 1500.0;
    uint32_t x, y, z;
    int i;
    for (i = 0; i < REF_ATOMS; i++) {
        double r = 0.42 * cbrt(ref_uniform01(&seed));
        double u = 2.0 * ref_uniform01(&seed) - 1.0, t = 6.283185307179586 * ref_uniform01(&seed);
        double s = sqrt(1.0 - u * u);
        ax[i] = 0.5 + r * s * cos(t);
        ay[i] = 0.5 + r * s * sin(t) * 0.85;
        az[i] = 0.5 + r * u * 0.9;
        q[i] = (ref_random(&seed) % 2u) ? 1.0 : -0.95 * (0.5 + r / 0.42);
    }
    for (z = 0; z < n; z++)
        for (y = 0; y < n; y++)
            for (x = 0; x < n; x++) {
                double px = (x + 0.5) / n, py = (y + 0.5) / n, pz = (z + 0.5) / n;
                double phi = 0.0, v;
                for (i = 0; i < REF_ATOMS; i++) {
                    double dx = px - ax[i], dy = py - ay[i], dz = pz - az[i];
                    double r = sqrt(dx * dx + dy * dy + dz * dz + soft * soft);
                    phi += q[i] * exp(-r / lambda) / r;
                }
                v = -phi * scale / 255.0;
                v = v < 0.0 ? 0.0 : v > 255.0 ? 255.0 : v;
                out[(size_t)x + (size_t)n * ((size_t)y + (size_t)n * z)] = (uint8_t)(v + 0.5);
            }
}

typedef struct progress_log {
    int calls, rising;
    float last;
} progress_log;

static void log_progress(void *user, float fraction)
{
    progress_log *p = user;
    p->rising &= fraction > p->last && fraction <= 1.0f;
    p->last = fraction;
    p->calls++;
}

/* The bytes of wcast_builtin_protein_threads(n, threads) against ref. */
static void compare_threads(uint32_t n, uint32_t threads, const uint8_t *ref)
{
    size_t count = (size_t)n * n * n, i, differ = 0;
    uint8_t *out = malloc(count);
    progress_log log = {0, 1, 0.0f};
    CHECK(out != NULL, "memory for %u^3", n);
    if (!out) return;
    CHECK(wcast_builtin_protein_threads(n, out, threads, log_progress, &log) == 1,
          "n = %u on %u threads accepted", n, threads);
    for (i = 0; i < count; i++) differ += out[i] != ref[i];
    CHECK(differ == 0, "%u^3 on %u threads: %zu voxels differ from the definition", n, threads,
          differ);
    CHECK(log.rising && log.last == 1.0f && log.calls >= 1,
          "%u^3 on %u threads: progress %d calls, rising %d, last %g", n, threads, log.calls,
          log.rising, (double)log.last);
    free(out);
}

static void compare_size(uint32_t n)
{
    size_t count = (size_t)n * n * n, i, differ = 0, zeros = 0, first = count;
    uint8_t *fast = malloc(count), *ref = malloc(count);
    CHECK(fast && ref, "memory for %u^3", n);
    if (!fast || !ref) {
        free(fast);
        free(ref);
        return;
    }
    CHECK(wcast_builtin_protein(n, fast) == 1, "n = %u accepted", n);
    reference_protein(n, ref);
    for (i = 0; i < count; i++) {
        if (fast[i] != ref[i]) {
            if (differ++ == 0) first = i;
        }
        zeros += ref[i] == 0;
    }
    CHECK(differ == 0, "%u^3: %zu of %zu voxels differ from the definition (first at %zu: %u vs %u)",
          n, differ, count, first, first < count ? fast[first] : 0, first < count ? ref[first] : 0);
    compare_threads(n, 2, ref);
    compare_threads(n, 3, ref);
    compare_threads(n, 7, ref);
    /* the comparison means something only if the volume is not flat
     * (tiny sizes sample too few points to say) */
    if (n >= 32)
        CHECK(zeros > count / 10 && zeros < count - count / 10, "%u^3: %zu zeros of %zu", n, zeros,
          count);
    free(fast);
    free(ref);
}

int main(void)
{
    uint8_t small[8];
    const char *quick = getenv("WCAST_TEST_QUICK");
    compare_size(WCAST_BUILTIN_SIZE);
    compare_size(37);
    compare_size(5);
    compare_size(4);
    if (!quick || !*quick) compare_size(128);
    CHECK(wcast_builtin_protein(3, small) == 0, "n = 3 refused");
    CHECK(wcast_builtin_protein(513, small) == 0, "n = 513 refused");
    CHECK(wcast_builtin_protein(64, NULL) == 0, "NULL refused");
    return check_summary("test_builtin");
}

/*
 * builtin.c -- a synthetic "negative potential of a small protein".
 *
 * 48 point charges (mostly positive: an iron-sulphur cluster and its
 * residues, so the potential is mostly positive and its negative part forms
 * lobes) sit in a compact cluster. The screened Coulomb potential
 * phi = sum q exp(-r/lambda) / r is evaluated at voxel centres; the volume
 * holds the negative part -phi, scaled to 0..255.
 */
#include "builtin.h"

#include <math.h>
#include <stddef.h>

#define ATOMS 48

/* A small deterministic generator, so the volume is the same everywhere. */
static uint32_t next_random(uint32_t *state)
{
    *state = *state * 1664525u + 1013904223u;
    return *state >> 8;
}

static double uniform01(uint32_t *state) { return (double)next_random(state) / 16777216.0; }

int wcast_builtin_protein(uint32_t n, uint8_t *out)
{
    double ax[ATOMS], ay[ATOMS], az[ATOMS], q[ATOMS];
    uint32_t seed = 19980101u;
    const double lambda = 0.2, soft = 0.02, scale = 1500.0;
    uint32_t x, y, z;
    int i;

    if (n < 4 || n > 512 || !out) return 0;
    for (i = 0; i < ATOMS; i++) {
        /* Positions in the unit cube's middle, a lumpy ball of radius ~0.3. */
        double r = 0.42 * cbrt(uniform01(&seed));
        double u = 2.0 * uniform01(&seed) - 1.0, t = 6.283185307179586 * uniform01(&seed);
        double s = sqrt(1.0 - u * u);
        ax[i] = 0.5 + r * s * cos(t);
        ay[i] = 0.5 + r * s * sin(t) * 0.85;
        az[i] = 0.5 + r * u * 0.9;
        /* Two in three charges positive; negative ones sit nearer the surface. */
        q[i] = (next_random(&seed) % 2u) ? 1.0 : -0.95 * (0.5 + r / 0.42);
    }
    for (z = 0; z < n; z++)
        for (y = 0; y < n; y++)
            for (x = 0; x < n; x++) {
                double px = (x + 0.5) / n, py = (y + 0.5) / n, pz = (z + 0.5) / n;
                double phi = 0.0, v;
                for (i = 0; i < ATOMS; i++) {
                    double dx = px - ax[i], dy = py - ay[i], dz = pz - az[i];
                    double r = sqrt(dx * dx + dy * dy + dz * dz + soft * soft);
                    phi += q[i] * exp(-r / lambda) / r;
                }
                v = -phi * scale / 255.0;
                v = v < 0.0 ? 0.0 : v > 255.0 ? 255.0 : v;
                out[(size_t)x + (size_t)n * ((size_t)y + (size_t)n * z)] = (uint8_t)(v + 0.5);
            }
    return 1;
}

/*
 * builtin.h -- the built-in demo volume: a simulated electrostatic potential
 * of a small protein, in the spirit of the paper's "neghip" dataset, so that
 * `make demo` and the tests need no files.
 */
#ifndef WAVECAST_BUILTIN_H
#define WAVECAST_BUILTIN_H

#include <stdint.h>

/* Default edge length of the built-in volume. */
#define WCAST_BUILTIN_SIZE 64u

/* Fills out[n*n*n] (x fastest) with the negative potential of a fixed,
 * seeded cluster of point charges, screened and quantised to 0..255; about
 * half the voxels are 0, as in neghip. n must be in [4, 512]; returns 0 on
 * bad n, 1 on success. Deterministic: the same n gives the same bytes on
 * every machine (only + - * / and sqrt, exp in double, rounded once). */
int wcast_builtin_protein(uint32_t n, uint8_t *out);

#endif

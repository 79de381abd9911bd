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

/* Called after each z slice of the calling thread's share with the
 * fraction of that share done (the shares are alike). */
typedef void (*wcast_builtin_progress_fn)(void *user, float fraction);

#define WCAST_BUILTIN_MAX_THREADS 64u

/* The same bytes on up to `threads` threads (0 and 1: the caller's only;
 * at most WCAST_BUILTIN_MAX_THREADS), each taking every threads-th z
 * slice; progress may be NULL. */
int wcast_builtin_protein_threads(uint32_t n, uint8_t *out, uint32_t threads,
                                  wcast_builtin_progress_fn progress, void *user);

#endif

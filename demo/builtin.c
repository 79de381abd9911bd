/*
 * builtin.c -- a synthetic "negative potential of a small protein".
 *
 * 48 point charges (mostly positive: an iron-sulphur cluster and its
 * residues, so the potential is mostly positive and its negative part forms
 * lobes) sit in a compact cluster. The screened Coulomb potential
 * phi = sum q exp(-r/lambda) / r is evaluated at voxel centres; the volume
 * holds the negative part -phi, scaled to 0..255.
 *
 * The definition is voxel_exact() (48 exp per voxel: ~8 s at 256^3). The
 * generator gives the same bytes much faster: it sums a table of the kernel
 * (linear interpolation in the squared distance, with a proven bound on the
 * interpolation error) along each row, and only where the error interval
 * of a voxel's value straddles a rounding step, or the table cannot be had,
 * does it fall back to voxel_exact(). Rounding is monotone, so when both
 * ends of the interval round to the same byte the exact value does too.
 */
#include "builtin.h"

#include <math.h>
#include <pthread.h>
#include <stddef.h>
#include <stdlib.h>

#define ATOMS 48

static const double lambda = 0.2, soft = 0.02, scale = 1500.0;

typedef struct atoms {
    double x[ATOMS], y[ATOMS], z[ATOMS], q[ATOMS];
} atoms;

/* A small deterministic generator, so the volume is the same everywhere. */
static uint32_t next_random(uint32_t *state)
{
    *state = *state * 1664525u + 1013904223u;
    return *state >> 8;
}

static double uniform01(uint32_t *state) { return (double)next_random(state) / 16777216.0; }

static void place_atoms(atoms *a)
{
    uint32_t seed = 19980101u;
    int i;
    for (i = 0; i < ATOMS; i++) {
        /* Positions in the unit cube's middle, a lumpy ball of radius ~0.3. */
        double r = 0.42 * cbrt(uniform01(&seed));
        double u = 2.0 * uniform01(&seed) - 1.0, t = 6.283185307179586 * uniform01(&seed);
        double s = sqrt(1.0 - u * u);
        a->x[i] = 0.5 + r * s * cos(t);
        a->y[i] = 0.5 + r * s * sin(t) * 0.85;
        a->z[i] = 0.5 + r * u * 0.9;
        /* Two in three charges positive; negative ones sit nearer the surface. */
        a->q[i] = (next_random(&seed) % 2u) ? 1.0 : -0.95 * (0.5 + r / 0.42);
    }
}

static uint8_t quantise(double phi)
{
    double v = -phi * scale / 255.0;
    v = v < 0.0 ? 0.0 : v > 255.0 ? 255.0 : v;
    return (uint8_t)(v + 0.5);
}

/* The definition of a voxel: charges summed in order, one rounding. */
static uint8_t voxel_exact(const atoms *a, uint32_t n, uint32_t x, uint32_t y, uint32_t z)
{
    double px = (x + 0.5) / n, py = (y + 0.5) / n, pz = (z + 0.5) / n;
    double phi = 0.0;
    int i;
    for (i = 0; i < ATOMS; i++) {
        double dx = px - a->x[i], dy = py - a->y[i], dz = pz - a->z[i];
        double r = sqrt(dx * dx + dy * dy + dz * dz + soft * soft);
        phi += a->q[i] * exp(-r / lambda) / r;
    }
    return quantise(phi);
}

/* ---- the kernel as a function of the squared distance u ------------------- */

/* Tables of the kernel in u with steps 1/8192, 1/2048, 1/512, 1/128: each
 * row of each charge uses the coarsest whose error bound on that row is
 * below TABLE_TARGET (per unit charge; the coarse ones stay in the L1
 * cache, the fine one is for rows near the charge). Within r_near = 0.1 of
 * a charge, rows use exp directly. TABLE_TARGET keeps the bound of a voxel
 * near 1e-3 grey levels, so only ~0.3 % of voxels need voxel_exact. */
#define TABLE_LEVELS 4
#define TABLE_FINE_CELLS_PER_UNIT 8192.0
#ifndef TABLE_TARGET
#define TABLE_TARGET 2e-6
#endif
#define U_NEAR 0.01
/* All voxel centres and charges lie in (0,1)^3, so u < 3. */
#define U_TOP 3.0
/* Covers every rounding error of the table and the sums (terms below 50 in
 * size, 48 of them: a few 1e-12 at most), and exp's ulp, with room. */
#define PHI_SLACK 1e-9

static double kernel(double u)
{
    double r = sqrt(u + soft * soft);
    return exp(-r / lambda) / r;
}

/* d^2/du^2 of kernel(u): with r = sqrt(u + soft^2), g = exp(-r/lambda)/r,
 * A = (1/(lambda r) + 1/r^2)/2:  g'' = g (A^2 + (1/(lambda r^3) + 2/r^4)/4).
 * Every factor is positive and falls with u, so g'' does too: on a table
 * cell its maximum is at the left end. */
static double kernel_d2(double u)
{
    double r = sqrt(u + soft * soft);
    double g = exp(-r / lambda) / r;
    double a = (1.0 / (lambda * r) + 1.0 / (r * r)) / 2.0;
    return g * (a * a + (1.0 / (lambda * r * r * r) + 2.0 / (r * r * r * r)) / 4.0);
}

typedef struct table_cell {
    double value; /* kernel at k * step */
    double slope; /* kernel at (k + 1) * step, minus value */
} table_cell;

typedef struct kernel_table {
    double inv_step;
    size_t cells;
    table_cell *cell;
    double *bound; /* max interpolation error on cells >= k (1 % margin) */
} kernel_table;

static int table_make(kernel_table *t, double cells_per_unit)
{
    double step = 1.0 / cells_per_unit;
    size_t k;
    t->inv_step = cells_per_unit;
    t->cells = (size_t)(U_TOP * cells_per_unit) + 1;
    t->cell = malloc(t->cells * sizeof *t->cell);
    t->bound = malloc(t->cells * sizeof *t->bound);
    if (!t->cell || !t->bound) return 0;
    for (k = 0; k < t->cells; k++) t->cell[k].value = kernel((double)k * step);
    for (k = 0; k < t->cells; k++) {
        double next = k + 1 < t->cells ? t->cell[k + 1].value : kernel((double)(k + 1) * step);
        t->cell[k].slope = next - t->cell[k].value;
        /* linear interpolation on a cell of width h: |error| <= h^2/8 max|g''| */
        t->bound[k] = 1.01 * step * step / 8.0 * kernel_d2((double)k * step);
    }
    return 1;
}

static void table_free(kernel_table *t)
{
    free(t->cell);
    free(t->bound);
}

/* Adds q * kernel from the table to phi[x0..x1). */
static void span_table(const kernel_table *t, double q, double ax, double dyz, const double *px,
                       double *phi, uint32_t x0, uint32_t x1)
{
    const double inv_step = t->inv_step;
    const table_cell *cell = t->cell;
    uint32_t x;
    for (x = x0; x < x1; x++) {
        double dx = px[x] - ax, f = (dx * dx + dyz) * inv_step;
        int k = (int)f; /* f >= 0 and below the table's length, so int is exact */
        double frac = f - (double)k;
        phi[x] += q * (cell[k].value + frac * cell[k].slope);
    }
}

/* The least u = (px[x] - ax)^2 + dyz over x in [x0, x1) (U_TOP if empty),
 * as span_table computes it. u is unimodal in x (each step of it is
 * monotone), so the least is at the span's clamp of the index nearest ax,
 * c = ax n - 1/2; the three integers around c allow for c's rounding. */
static double span_least_u(double ax, double dyz, const double *px, uint32_t n, uint32_t x0,
                           uint32_t x1)
{
    double c = floor(ax * n - 0.5), umin = U_TOP;
    int j;
    if (x0 >= x1) return U_TOP;
    for (j = -1; j <= 1; j++) {
        double cx = c + j, dx, u;
        uint32_t x = cx < x0 ? x0 : cx > x1 - 1 ? x1 - 1 : (uint32_t)cx;
        dx = px[x] - ax;
        u = dx * dx + dyz;
        umin = u < umin ? u : umin;
    }
    return umin;
}

/* One row (y, z) of the volume. */
static void row_fast(const atoms *a, const kernel_table *t, uint32_t n, uint32_t y, uint32_t z,
                     const double *px, double *phi, uint8_t *out)
{
    double err = PHI_SLACK;
    double py = (y + 0.5) / n, pz = (z + 0.5) / n;
    uint32_t x;
    int i;
    for (x = 0; x < n; x++) phi[x] = 0.0;
    for (i = 0; i < ATOMS; i++) {
        double dy = py - a->y[i], dz = pz - a->z[i], dyz = dy * dy + dz * dz;
        double q = a->q[i], ax = a->x[i], w = U_NEAR - dyz, umin, right;
        /* [xa, xb): the voxels of this row near the charge, done with exp;
         * the error bound below holds wherever this span ends */
        uint32_t xa = 0, xb = 0;
        int level;
        if (w > 0.0) {
            double half = sqrt(w) * n, c = ax * n - 0.5;
            double lo = floor(c - half), hi = ceil(c + half) + 1.0;
            xa = lo < 0.0 ? 0 : lo > n ? n : (uint32_t)lo;
            xb = hi < xa ? xa : hi > n ? n : (uint32_t)hi;
        }
        umin = span_least_u(ax, dyz, px, n, 0, xa);
        right = span_least_u(ax, dyz, px, n, xb, n);
        umin = right < umin ? right : umin;
        if (umin < U_TOP) {
            const kernel_table *use;
            double bound;
            for (level = TABLE_LEVELS - 1;; level--) {
                use = &t[level];
                bound = use->bound[(size_t)(umin * use->inv_step)];
                if (bound <= TABLE_TARGET || level == 0) break;
            }
            span_table(use, q, ax, dyz, px, phi, 0, xa);
            span_table(use, q, ax, dyz, px, phi, xb, n);
            err += fabs(q) * bound;
        }
        for (x = xa; x < xb; x++) {
            double dx = px[x] - ax, r = sqrt(dx * dx + dyz + soft * soft);
            phi[x] += q * exp(-r / lambda) / r;
        }
    }
    for (x = 0; x < n; x++) {
        /* phi larger means a smaller value: phi + err gives the low end */
        uint8_t lo = quantise(phi[x] + err), hi = quantise(phi[x] - err);
        out[x] = lo == hi ? lo : voxel_exact(a, n, x, y, z);
    }
}

/* One thread's share: the z slices first, first + stride, ... */
typedef struct slab_job {
    const atoms *a;
    const kernel_table *t;     /* NULL: no tables, the definition voxel by voxel */
    uint32_t n, first, stride;
    uint8_t *out;
    wcast_builtin_progress_fn progress;
    void *user;
} slab_job;

static void *slab_run(void *arg)
{
    const slab_job *j = arg;
    const uint32_t n = j->n, share = (n - j->first + j->stride - 1) / j->stride;
    double px[512], phi[512];
    uint32_t x, y, z, done = 0;
    for (x = 0; x < n; x++) px[x] = (x + 0.5) / n;
    for (z = j->first; z < n; z += j->stride) {
        for (y = 0; y < n; y++) {
            uint8_t *row = j->out + (size_t)n * ((size_t)y + (size_t)n * z);
            if (j->t) {
                row_fast(j->a, j->t, n, y, z, px, phi, row);
            } else {
                for (x = 0; x < n; x++) row[x] = voxel_exact(j->a, n, x, y, z);
            }
        }
        if (j->progress) j->progress(j->user, (float)++done / (float)share);
    }
    return NULL;
}

int wcast_builtin_protein_threads(uint32_t n, uint8_t *out, uint32_t threads,
                                  wcast_builtin_progress_fn progress, void *user)
{
    atoms a;
    kernel_table t[TABLE_LEVELS];
    pthread_t ids[WCAST_BUILTIN_MAX_THREADS];
    slab_job jobs[WCAST_BUILTIN_MAX_THREADS];
    double cells_per_unit = TABLE_FINE_CELLS_PER_UNIT;
    uint32_t k, started = 1;
    int level, have = 1;

    if (n < 4 || n > 512 || !out) return 0;
    if (threads < 1) threads = 1;
    if (threads > WCAST_BUILTIN_MAX_THREADS) threads = WCAST_BUILTIN_MAX_THREADS;
    if (threads > n) threads = n;
    place_atoms(&a);
    for (level = 0; level < TABLE_LEVELS; level++, cells_per_unit /= 4.0)
        have &= table_make(&t[level], cells_per_unit);
    for (k = 0; k < threads; k++) {
        jobs[k].a = &a;
        jobs[k].t = have ? t : NULL;
        jobs[k].n = n;
        jobs[k].first = k;
        jobs[k].stride = threads;
        jobs[k].out = out;
        /* (the calling thread's share reports: all shares are alike) */
        jobs[k].progress = k == 0 ? progress : NULL;
        jobs[k].user = user;
    }
    /* Each voxel is computed alone, so the bytes do not depend on the
     * split; a thread that cannot start leaves its share to the caller. */
    for (k = 1; k < threads; k++) {
        if (pthread_create(&ids[k], NULL, slab_run, &jobs[k]) != 0) break;
        started++;
    }
    slab_run(&jobs[0]);
    for (k = 1; k < started; k++) pthread_join(ids[k], NULL);
    for (k = started; k < threads; k++) slab_run(&jobs[k]);
    for (level = 0; level < TABLE_LEVELS; level++) table_free(&t[level]);
    return 1;
}

int wcast_builtin_protein(uint32_t n, uint8_t *out)
{
    return wcast_builtin_protein_threads(n, out, 1, NULL, NULL);
}

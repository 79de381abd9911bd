/*
 * gradients.c -- the shading's central differences, computed once per
 * renderer (shading 2, uint8 volumes).
 *
 * The shaded packets take a sample's gradient as the trilinear
 * interpolation of the voxels' central differences v[x + 1] - v[x - 1]
 * (per axis) at its cell's eight corners; computed on the fly that is
 * twelve neighbour words per lane and their unpacking. Bytes have
 * differences in -255..255, which fit 10-bit two's-complement fields, so
 * one 32-bit word per voxel holds all three (x in bits 0-9, y 10-19, z
 * 20-29) and a corner row (voxels x and x + 1) is one 8-byte load. The
 * integers are exact, so shading from them gives the same bits.
 */
#include "internal.h"

#define FIELD_MASK 0x3ffu

wcast_status wcast__gradients_build(const wcast_volume *volume, const wcast__alloc *alloc,
                                    uint32_t **out, wcast_error *err)
{
    const uint8_t *v = (const uint8_t *)volume->samples;
    const size_t nx = volume->dims[0], ny = volume->dims[1], nz = volume->dims[2];
    const size_t sy = nx, sz = nx * ny;
    uint32_t *g;
    size_t x, y, z;

    *out = NULL;
    /* Only the voxels with a neighbour on every side are written: the
     * corners of the cells the packets shade this way (1 <= c <= dims - 3,
     * so corners 1 .. dims - 2). The others stay 0 and are never read. */
    g = (uint32_t *)wcast__calloc(alloc, volume->voxels, sizeof *g);
    if (!g)
        return wcast__fail(err, WCAST_ERR_NO_MEMORY,
                           "out of memory for the gradients (%zu voxels, 4 bytes each)",
                           volume->voxels);
    for (z = 1; z + 1 < nz; z++)
        for (y = 1; y + 1 < ny; y++) {
            const size_t row = z * sz + y * sy;
            for (x = 1; x + 1 < nx; x++) {
                const uint8_t *c = v + row + x;
                const uint32_t dx = (uint32_t)((int)c[1] - (int)c[-1]) & FIELD_MASK;
                const uint32_t dy = (uint32_t)((int)c[sy] - (int)c[-(ptrdiff_t)sy]) & FIELD_MASK;
                const uint32_t dz = (uint32_t)((int)c[sz] - (int)c[-(ptrdiff_t)sz]) & FIELD_MASK;
                g[row + x] = dx | dy << 10 | dz << 20;
            }
        }
    *out = g;
    return wcast__ok(err);
}

/*
 * gl_present.h -- the one GL module of wavecast-view: upload a CPU-rendered
 * RGBA8 image to a texture, draw it as a full-screen quad, read pixels back.
 * Shared by the GLFW window, headless EGL and OSMesa; only context creation
 * differs, and each path hands in its own GetProcAddress, so no GL symbol
 * is linked directly (libOSMesa and libGL both export gl*).
 *
 * Exactness: texture GL_RGBA8 (not sRGB), GL_UNPACK/PACK_ALIGNMENT 1,
 * GL_REPLACE, no blending, dithering or framebuffer sRGB, and GL_NEAREST
 * when the texture and the viewport have the same size, so every fragment
 * samples its own texel: the read-back image equals the uploaded one.
 * Row 0 of the image is the top of the picture in memory, on screen and in
 * what glp_read returns (GL's rows run bottom-up; both ends flip).
 */
#ifndef WAVECAST_DEMO_GL_PRESENT_H
#define WAVECAST_DEMO_GL_PRESENT_H

#include <stddef.h>
#include <stdint.h>

typedef void (*glp_proc)(void);
typedef glp_proc (*glp_loader)(const char *name);

typedef struct glp glp;

/* Loads the GL entry points with `load` in the current context and makes
 * the texture. Returns NULL with a message on failure. */
glp *glp_create(glp_loader load, char *msg, size_t msg_size);

/* Uploads w x h RGBA8 pixels (rows `stride` bytes apart, row 0 on top) and
 * draws them over the viewport vw x vh of the current framebuffer. */
int glp_present(glp *g, const uint8_t *rgba, uint32_t w, uint32_t h, size_t stride,
                uint32_t vw, uint32_t vh, char *msg, size_t msg_size);

/* glFinish, then reads the framebuffer's w x h pixels into rgba (4*w bytes
 * per row, row 0 at the top). */
int glp_read(glp *g, uint8_t *rgba, uint32_t w, uint32_t h, char *msg, size_t msg_size);

/* GL_RENDERER / GL_VERSION strings ("" when unknown). */
const char *glp_renderer(const glp *g);
const char *glp_version(const glp *g);

void glp_destroy(glp *g);

#endif

/*
 * gl_context.h -- headless OpenGL contexts for wavecast-view and its tests:
 * Mesa's EGL surfaceless platform (an RGBA8 pbuffer, no display or GPU) and
 * OSMesa (a caller buffer). Each gives the GetProcAddress that gl_present
 * loads its entry points with.
 */
#ifndef WAVECAST_DEMO_GL_CONTEXT_H
#define WAVECAST_DEMO_GL_CONTEXT_H

#include "gl_present.h"

#include <stddef.h>
#include <stdint.h>

typedef struct glc glc;

/* which: "egl" or "osmesa". Makes a w x h RGBA8 context current and sets
 * *loader. Returns NULL with a message on failure. */
glc *glc_open_headless(const char *which, uint32_t w, uint32_t h, glp_loader *loader,
                       char *msg, size_t msg_size);
void glc_close(glc *c);

#endif

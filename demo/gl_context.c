/*
 * gl_context.c -- headless EGL and OSMesa contexts (see gl_context.h).
 */
#include "gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static glp_proc egl_loader(const char *name)
{
    return (glp_proc)eglGetProcAddress(name);
}

static glp_proc osmesa_loader(const char *name)
{
    return (glp_proc)OSMesaGetProcAddress(name);
}

typedef struct egl_ctx {
    EGLDisplay display;
    EGLContext context;
    EGLSurface surface;
} egl_ctx;

static int egl_open(egl_ctx *c, uint32_t w, uint32_t h, char *msg, size_t msg_size)
{
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    static const EGLint config_attrs[] = {
        EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
        EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_NONE};
    EGLint pbuffer_attrs[] = {EGL_WIDTH, (EGLint)w, EGL_HEIGHT, (EGLint)h, EGL_NONE};
    EGLConfig config;
    EGLint major, minor, n = 0;
    memset(c, 0, sizeof *c);
    if (!get_display) {
        snprintf(msg, msg_size, "EGL: no eglGetPlatformDisplayEXT (EGL_EXT_platform_base)");
        return -1;
    }
    c->display = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    if (c->display == EGL_NO_DISPLAY || !eglInitialize(c->display, &major, &minor)) {
        snprintf(msg, msg_size,
                 "EGL: cannot open Mesa's surfaceless display (error 0x%04x); is Mesa's "
                 "libEGL installed?",
                 (unsigned)eglGetError());
        return -1;
    }
    if (!eglChooseConfig(c->display, config_attrs, &config, 1, &n) || n < 1) {
        snprintf(msg, msg_size, "EGL: no RGBA8 pbuffer config for desktop OpenGL");
        eglTerminate(c->display);
        return -1;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        snprintf(msg, msg_size, "EGL: desktop OpenGL API not available");
        eglTerminate(c->display);
        return -1;
    }
    c->context = eglCreateContext(c->display, config, EGL_NO_CONTEXT, NULL);
    c->surface = eglCreatePbufferSurface(c->display, config, pbuffer_attrs);
    if (c->context == EGL_NO_CONTEXT || c->surface == EGL_NO_SURFACE ||
        !eglMakeCurrent(c->display, c->surface, c->surface, c->context)) {
        snprintf(msg, msg_size, "EGL: cannot make a %ux%u pbuffer context (error 0x%04x)", w,
                 h, (unsigned)eglGetError());
        if (c->surface != EGL_NO_SURFACE) eglDestroySurface(c->display, c->surface);
        if (c->context != EGL_NO_CONTEXT) eglDestroyContext(c->display, c->context);
        eglTerminate(c->display);
        return -1;
    }
    return 0;
}

static void egl_close(egl_ctx *c)
{
    eglMakeCurrent(c->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroySurface(c->display, c->surface);
    eglDestroyContext(c->display, c->context);
    eglTerminate(c->display);
}

struct glc {
    int is_egl;
    egl_ctx egl;
    OSMesaContext osmesa;
    uint8_t *buffer;
};

glc *glc_open_headless(const char *which, uint32_t w, uint32_t h, glp_loader *loader,
                       char *msg, size_t msg_size)
{
    glc *c = calloc(1, sizeof *c);
    if (!c) {
        snprintf(msg, msg_size, "out of memory");
        return NULL;
    }
    if (strcmp(which, "egl") == 0) {
        c->is_egl = 1;
        if (egl_open(&c->egl, w, h, msg, msg_size)) {
            free(c);
            return NULL;
        }
        *loader = egl_loader;
        return c;
    }
    if (strcmp(which, "osmesa") != 0) {
        snprintf(msg, msg_size, "unknown headless platform '%s' (egl, osmesa)", which);
        free(c);
        return NULL;
    }
    c->osmesa = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    c->buffer = malloc(4 * (size_t)w * h);
    if (!c->osmesa || !c->buffer ||
        !OSMesaMakeCurrent(c->osmesa, c->buffer, GL_UNSIGNED_BYTE, (GLsizei)w, (GLsizei)h)) {
        snprintf(msg, msg_size, "OSMesa: cannot make a %ux%u RGBA context", w, h);
        if (c->osmesa) OSMesaDestroyContext(c->osmesa);
        free(c->buffer);
        free(c);
        return NULL;
    }
    *loader = osmesa_loader;
    return c;
}

void glc_close(glc *c)
{
    if (!c) return;
    if (c->is_egl) {
        egl_close(&c->egl);
    } else {
        OSMesaDestroyContext(c->osmesa);
        free(c->buffer);
    }
    free(c);
}

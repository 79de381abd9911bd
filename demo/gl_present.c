/*
 * gl_present.c -- texture upload, full-screen quad, read-back (see gl_present.h).
 *
 * Uses the OpenGL 1.1 fixed-function pipeline, which every context the demo
 * makes (GLFW default, EGL compatibility, OSMesa) provides: no shaders and
 * no loader library needed.
 */
#include "gl_present.h"

#include <GL/gl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef GL_FRAMEBUFFER_SRGB
#define GL_FRAMEBUFFER_SRGB 0x8DB9
#endif
#ifndef GL_CLAMP_TO_EDGE
#define GL_CLAMP_TO_EDGE 0x812F
#endif

typedef GLenum(GLAPIENTRY *fn_GetError)(void);
typedef const GLubyte *(GLAPIENTRY *fn_GetString)(GLenum);
typedef void(GLAPIENTRY *fn_Viewport)(GLint, GLint, GLsizei, GLsizei);
typedef void(GLAPIENTRY *fn_ClearColor)(GLfloat, GLfloat, GLfloat, GLfloat);
typedef void(GLAPIENTRY *fn_Clear)(GLbitfield);
typedef void(GLAPIENTRY *fn_Cap)(GLenum);
typedef void(GLAPIENTRY *fn_GenTextures)(GLsizei, GLuint *);
typedef void(GLAPIENTRY *fn_DeleteTextures)(GLsizei, const GLuint *);
typedef void(GLAPIENTRY *fn_BindTexture)(GLenum, GLuint);
typedef void(GLAPIENTRY *fn_TexParameteri)(GLenum, GLenum, GLint);
typedef void(GLAPIENTRY *fn_TexImage2D)(GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum,
                                        GLenum, const void *);
typedef void(GLAPIENTRY *fn_PixelStorei)(GLenum, GLint);
typedef void(GLAPIENTRY *fn_TexEnvi)(GLenum, GLenum, GLint);
typedef void(GLAPIENTRY *fn_MatrixMode)(GLenum);
typedef void(GLAPIENTRY *fn_Void)(void);
typedef void(GLAPIENTRY *fn_Begin)(GLenum);
typedef void(GLAPIENTRY *fn_2f)(GLfloat, GLfloat);
typedef void(GLAPIENTRY *fn_Color4f)(GLfloat, GLfloat, GLfloat, GLfloat);
typedef void(GLAPIENTRY *fn_ReadPixels)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum,
                                        void *);

struct glp {
    fn_GetError GetError;
    fn_GetString GetString;
    fn_Viewport Viewport;
    fn_ClearColor ClearColor;
    fn_Clear Clear;
    fn_Cap Enable, Disable;
    fn_GenTextures GenTextures;
    fn_DeleteTextures DeleteTextures;
    fn_BindTexture BindTexture;
    fn_TexParameteri TexParameteri;
    fn_TexImage2D TexImage2D;
    fn_PixelStorei PixelStorei;
    fn_TexEnvi TexEnvi;
    fn_MatrixMode MatrixMode;
    fn_Void LoadIdentity, End, Finish;
    fn_Begin Begin;
    fn_2f TexCoord2f, Vertex2f;
    fn_Color4f Color4f;
    fn_ReadPixels ReadPixels;
    GLuint texture;
    char renderer[128], version[128];
};

/* Drains the error queue; returns the first error (GL_NO_ERROR if none). */
static GLenum take_error(glp *g)
{
    GLenum first = g->GetError(), e;
    int guard = 0;
    if (first == GL_NO_ERROR) return first;
    while ((e = g->GetError()) != GL_NO_ERROR && ++guard < 64) {}
    return first;
}

glp *glp_create(glp_loader load, char *msg, size_t msg_size)
{
    glp *g = calloc(1, sizeof *g);
    const GLubyte *s;
    if (!g) {
        snprintf(msg, msg_size, "out of memory");
        return NULL;
    }
#define LOAD(member, type, name)                                                 \
    do {                                                                         \
        g->member = (type)load(name);                                            \
        if (!g->member) {                                                        \
            snprintf(msg, msg_size, "GL entry point %s not available", name);   \
            free(g);                                                             \
            return NULL;                                                         \
        }                                                                        \
    } while (0)
    LOAD(GetError, fn_GetError, "glGetError");
    LOAD(GetString, fn_GetString, "glGetString");
    LOAD(Viewport, fn_Viewport, "glViewport");
    LOAD(ClearColor, fn_ClearColor, "glClearColor");
    LOAD(Clear, fn_Clear, "glClear");
    LOAD(Enable, fn_Cap, "glEnable");
    LOAD(Disable, fn_Cap, "glDisable");
    LOAD(GenTextures, fn_GenTextures, "glGenTextures");
    LOAD(DeleteTextures, fn_DeleteTextures, "glDeleteTextures");
    LOAD(BindTexture, fn_BindTexture, "glBindTexture");
    LOAD(TexParameteri, fn_TexParameteri, "glTexParameteri");
    LOAD(TexImage2D, fn_TexImage2D, "glTexImage2D");
    LOAD(PixelStorei, fn_PixelStorei, "glPixelStorei");
    LOAD(TexEnvi, fn_TexEnvi, "glTexEnvi");
    LOAD(MatrixMode, fn_MatrixMode, "glMatrixMode");
    LOAD(LoadIdentity, fn_Void, "glLoadIdentity");
    LOAD(End, fn_Void, "glEnd");
    LOAD(Finish, fn_Void, "glFinish");
    LOAD(Begin, fn_Begin, "glBegin");
    LOAD(TexCoord2f, fn_2f, "glTexCoord2f");
    LOAD(Vertex2f, fn_2f, "glVertex2f");
    LOAD(Color4f, fn_Color4f, "glColor4f");
    LOAD(ReadPixels, fn_ReadPixels, "glReadPixels");
#undef LOAD
    s = g->GetString(GL_RENDERER);
    snprintf(g->renderer, sizeof g->renderer, "%s", s ? (const char *)s : "");
    s = g->GetString(GL_VERSION);
    snprintf(g->version, sizeof g->version, "%s", s ? (const char *)s : "");
    g->GenTextures(1, &g->texture);
    if (take_error(g) != GL_NO_ERROR || g->texture == 0) {
        snprintf(msg, msg_size, "cannot create a GL texture (is a context current?)");
        free(g);
        return NULL;
    }
    return g;
}

int glp_present(glp *g, const uint8_t *rgba, uint32_t w, uint32_t h, size_t stride,
                uint32_t vw, uint32_t vh, char *msg, size_t msg_size)
{
    GLint filter = (w == vw && h == vh) ? GL_NEAREST : GL_LINEAR;
    GLenum e;
    if (stride % 4 != 0 || stride < 4 * (size_t)w) {
        snprintf(msg, msg_size, "image rows must be a multiple of 4 bytes apart");
        return -1;
    }
    take_error(g);
    g->PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    g->PixelStorei(GL_UNPACK_ROW_LENGTH, (GLint)(stride / 4));
    g->BindTexture(GL_TEXTURE_2D, g->texture);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    /* Memory row 0 (the image's top) becomes texture row t = 0. */
    g->TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, (GLsizei)w, (GLsizei)h, 0, GL_RGBA,
                  GL_UNSIGNED_BYTE, rgba);
    g->PixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    e = take_error(g);
    if (e != GL_NO_ERROR) {
        snprintf(msg, msg_size, "texture upload of %ux%u failed (GL error 0x%04x)", w, h,
                 (unsigned)e);
        return -1;
    }
    g->TexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
    g->Disable(GL_BLEND);
    g->Disable(GL_DITHER);
    g->Disable(GL_DEPTH_TEST);
    g->Disable(GL_LIGHTING);
    g->Disable(GL_CULL_FACE);
    g->Enable(GL_TEXTURE_2D);
    take_error(g);
    g->Disable(GL_FRAMEBUFFER_SRGB); /* GL >= 3.0; an older context has none to disable */
    take_error(g);
    g->Viewport(0, 0, (GLsizei)vw, (GLsizei)vh);
    g->MatrixMode(GL_PROJECTION);
    g->LoadIdentity();
    g->MatrixMode(GL_MODELVIEW);
    g->LoadIdentity();
    g->ClearColor(0.0f, 0.0f, 0.0f, 1.0f);
    g->Clear(GL_COLOR_BUFFER_BIT);
    g->Color4f(1.0f, 1.0f, 1.0f, 1.0f);
    /* Screen top (y = +1) shows t = 0, the image's top row. */
    g->Begin(GL_QUADS);
    g->TexCoord2f(0.0f, 1.0f);
    g->Vertex2f(-1.0f, -1.0f);
    g->TexCoord2f(1.0f, 1.0f);
    g->Vertex2f(1.0f, -1.0f);
    g->TexCoord2f(1.0f, 0.0f);
    g->Vertex2f(1.0f, 1.0f);
    g->TexCoord2f(0.0f, 0.0f);
    g->Vertex2f(-1.0f, 1.0f);
    g->End();
    e = take_error(g);
    if (e != GL_NO_ERROR) {
        snprintf(msg, msg_size, "drawing the quad failed (GL error 0x%04x)", (unsigned)e);
        return -1;
    }
    return 0;
}

int glp_read(glp *g, uint8_t *rgba, uint32_t w, uint32_t h, char *msg, size_t msg_size)
{
    size_t row = 4 * (size_t)w;
    uint8_t *tmp = malloc(row * h);
    uint32_t y;
    GLenum e;
    if (!tmp) {
        snprintf(msg, msg_size, "out of memory");
        return -1;
    }
    g->Finish();
    take_error(g);
    g->PixelStorei(GL_PACK_ALIGNMENT, 1);
    g->PixelStorei(GL_PACK_ROW_LENGTH, 0);
    g->ReadPixels(0, 0, (GLsizei)w, (GLsizei)h, GL_RGBA, GL_UNSIGNED_BYTE, tmp);
    e = take_error(g);
    if (e != GL_NO_ERROR) {
        snprintf(msg, msg_size, "glReadPixels failed (GL error 0x%04x)", (unsigned)e);
        free(tmp);
        return -1;
    }
    /* GL's row 0 is the bottom of the framebuffer. */
    for (y = 0; y < h; y++) memcpy(rgba + (size_t)y * row, tmp + (size_t)(h - 1 - y) * row, row);
    free(tmp);
    return 0;
}

const char *glp_renderer(const glp *g)
{
    return g ? g->renderer : "";
}

const char *glp_version(const glp *g)
{
    return g ? g->version : "";
}

void glp_destroy(glp *g)
{
    if (!g) return;
    g->DeleteTextures(1, &g->texture);
    free(g);
}

/*
 * wavecast-view -- shows CPU-rendered wavecast images through OpenGL: in a
 * GLFW window (interactive, or --frames N for scripts), or headless through
 * EGL (Mesa's surfaceless platform) or OSMesa, reading the pixels back to a
 * PNG. Rendering stays on the CPU (wavecast.h); GL only displays. See --help.
 */
#define _POSIX_C_SOURCE 200809L

#include "falsecolor.h"
#include "gl_context.h"
#include "gl_present.h"
#include "png_io.h"
#include "scene.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* While the view moves, frames render at 1/COARSE_FACTOR of the resolution
 * per axis; SETTLE_S seconds after the last move they refine. */
#define COARSE_FACTOR 4
#define SETTLE_S 0.15

static void usage(FILE *f)
{
    fprintf(f,
            "usage: wavecast-view [volume and rendering options of wavecast-render]\n"
            "                     [--headless egl|osmesa -o OUT.png] [--frames N -o OUT.png]\n"
            "                     [--keys KEYS] [--orbit-bench SECONDS]\n\n"
            "Renders on the CPU and shows the image as a GL texture on a full-screen quad.\n\n"
            "%s"
            "Presenting:\n"
            "  (default)            a GLFW window of --size; needs a display\n"
            "  --headless egl       no window: EGL surfaceless pbuffer, read back to -o\n"
            "  --headless osmesa    no window: OSMesa buffer, read back to -o\n"
            "  --frames N           GLFW window: present N frames, read the last one back\n"
            "                       to -o and exit (for scripts and CI under xvfb-run)\n"
            "  --keys KEYS          act as if these keys were typed before the first frame\n"
            "                       (e.g. --keys u++d; also headless), for scripted tests\n"
            "  --orbit-bench S      measure: drag-orbit for S seconds through the mouse's code\n"
            "                       path (1/4 resolution frames, each presented), release,\n"
            "                       refine; prints fps while moving, the refine time and the\n"
            "                       settings as one JSON line (window, or with --headless)\n"
            "  -o OUT.png           where the read-back image goes (headless, --frames);\n"
            "                       in the window, 'p' saves there (default wavecast-view.png)\n"
            "  -h, --help           this text\n\n"
            "Window controls:\n"
            "  left drag orbit        scroll zoom            1/2/3 wavelet haar/d4/bl33\n"
            "  + / -   raise/lower E  u  uniform reference   d  difference to the reference\n"
            "  l  levels image        s  samples image       g  shading\n"
            "  p  save PNG            q / Esc  quit\n"
            "The title says what the viewer does (moving: 1/4 res, refining, still: full res),\n"
            "ms per frame (and fps while moving), samples as %% of the uniform grid points, E.\n"
            "While dragging, frames render at 1/4 resolution; they refine 0.15 s after the\n"
            "last move.\n",
            scene_options_help);
}

/* ---- headless contexts ------------------------------------------------------- */

static glp_proc glfw_loader(const char *name)
{
    return (glp_proc)glfwGetProcAddress(name);
}

/* Shows `rgba` through GL in a headless context and reads it back to out. */
static int present_headless(const char *which, const uint8_t *rgba, uint32_t w, uint32_t h,
                            uint8_t *out, char *msg, size_t msg_size)
{
    char glmsg[256];
    glp_loader loader;
    glc *c = glc_open_headless(which, w, h, &loader, msg, msg_size);
    glp *g;
    int rc = -1;
    if (!c) return -1;
    g = glp_create(loader, glmsg, sizeof glmsg);
    if (!g) {
        snprintf(msg, msg_size, "%s: %s", which, glmsg);
    } else {
        fprintf(stderr, "wavecast-view: %s: %s, %s\n", which, glp_renderer(g), glp_version(g));
        if (glp_present(g, rgba, w, h, 4 * (size_t)w, w, h, glmsg, sizeof glmsg) ||
            glp_read(g, out, w, h, glmsg, sizeof glmsg))
            snprintf(msg, msg_size, "%s: %s", which, glmsg);
        else rc = 0;
        glp_destroy(g);
    }
    glc_close(c);
    return rc;
}

/* ---- the window ---------------------------------------------------------------- */

/* E steps for + and -, in units of (value range / 255), so that for uint8
 * data they are the E values of the paper's discussion. */
static const float e_steps[] = {0, 0.5f, 1, 2, 3, 5, 7, 10, 15, 20, 30, 50, 75, 100};
#define E_STEP_COUNT (sizeof e_steps / sizeof *e_steps)

#define VIEW_NORMAL 0
#define VIEW_DIFF 1
#define VIEW_LEVELS 2
#define VIEW_SAMPLES 3

typedef struct viewer {
    scene_settings s;
    scene sc;
    const char *save_path;
    int e_step;
    float e_unit;
    int view;
    int dirty;                 /* settings or view changed: rebuild/re-render */
    int refine;                /* a coarse frame is on screen */
    int dragging;
    int interactive;           /* a person drives it: frames stay coarse SETTLE_S after a move */
    double last_x, last_y, last_move;
    /* what the title says (viewer_frame keeps these) */
    GLFWwindow *win;           /* NULL headless */
    double last_frame_start, fps, frame_ms, render_ms;
    wcast_counters counters;
    uint32_t rendered_w, rendered_h;
    int rendered_coarse;
    int saves;
    int quit;
    /* the displayed picture */
    uint8_t *shown;
    uint32_t shown_w, shown_h;
    uint32_t last_w, last_h;
    int index_note_shown;      /* --index: its note is printed once */
} viewer;

static void viewer_key(viewer *v, unsigned int cp)
{
    switch (cp) {
    case '1': v->s.wavelet = WCAST_WAVELET_HAAR; break;
    case '2': v->s.wavelet = WCAST_WAVELET_D4; break;
    case '3': v->s.wavelet = WCAST_WAVELET_BL33; break;
    case '+':
    case '=':
        if (v->e_step + 1 < (int)E_STEP_COUNT) v->e_step++;
        break;
    case '-':
        if (v->e_step > 0) v->e_step--;
        break;
    case 'u': v->s.uniform = !v->s.uniform; break;
    case 'd': v->view = v->view == VIEW_DIFF ? VIEW_NORMAL : VIEW_DIFF; break;
    case 'l': v->view = v->view == VIEW_LEVELS ? VIEW_NORMAL : VIEW_LEVELS; break;
    case 's': v->view = v->view == VIEW_SAMPLES ? VIEW_NORMAL : VIEW_SAMPLES; break;
    case 'g': v->s.shading = !v->s.shading; break;
    case 'p': v->saves++; return;
    case 'q': v->quit = 1; return;
    default: return;
    }
    v->s.error_bound = e_steps[v->e_step] * v->e_unit;
    v->dirty = 1;
}

static void on_char(GLFWwindow *win, unsigned int cp)
{
    viewer_key(glfwGetWindowUserPointer(win), cp);
}

static void on_key(GLFWwindow *win, int key, int scancode, int action, int mods)
{
    viewer *v = glfwGetWindowUserPointer(win);
    (void)scancode;
    (void)mods;
    if (key == GLFW_KEY_ESCAPE && action == GLFW_PRESS) v->quit = 1;
}

/* The pointer and wheel, as the GLFW callbacks and --orbit-bench drive them
 * (`now` in seconds of view_clock). */
static void viewer_press(viewer *v, double x, double y)
{
    v->dragging = 1;
    v->last_x = x;
    v->last_y = y;
}

static void viewer_release(viewer *v)
{
    v->dragging = 0;
    v->dirty = 1; /* refine */
}

static void viewer_move(viewer *v, double x, double y, double now)
{
    if (!v->dragging) return;
    v->s.azimuth -= (float)(x - v->last_x) * 0.4f;
    v->s.elevation += (float)(y - v->last_y) * 0.4f;
    if (v->s.elevation > 89.0f) v->s.elevation = 89.0f;
    if (v->s.elevation < -89.0f) v->s.elevation = -89.0f;
    v->last_x = x;
    v->last_y = y;
    v->last_move = now;
    v->dirty = 1;
}

static void viewer_scroll(viewer *v, double dy, double now)
{
    v->s.zoom *= (float)pow(1.1, dy);
    if (v->s.zoom < 0.05f) v->s.zoom = 0.05f;
    if (v->s.zoom > 100.0f) v->s.zoom = 100.0f;
    v->last_move = now;
    v->dirty = 1;
}

static double view_clock(void) { return scene_now_ms() / 1000.0; }

static void on_button(GLFWwindow *win, int button, int action, int mods)
{
    viewer *v = glfwGetWindowUserPointer(win);
    (void)mods;
    if (button != GLFW_MOUSE_BUTTON_LEFT) return;
    if (action == GLFW_PRESS) {
        double x, y;
        glfwGetCursorPos(win, &x, &y);
        viewer_press(v, x, y);
    } else {
        viewer_release(v);
    }
}

static void on_cursor(GLFWwindow *win, double x, double y)
{
    viewer_move(glfwGetWindowUserPointer(win), x, y, view_clock());
}

static void on_scroll(GLFWwindow *win, double dx, double dy)
{
    (void)dx;
    viewer_scroll(glfwGetWindowUserPointer(win), dy, view_clock());
}

/* RGB -> RGBA (alpha 255) into a new buffer. */
static uint8_t *rgb_to_rgba(const uint8_t *rgb, size_t pixels)
{
    uint8_t *out = malloc(pixels * 4);
    size_t i;
    if (!out) return NULL;
    for (i = 0; i < pixels; i++) {
        out[4 * i] = rgb[3 * i];
        out[4 * i + 1] = rgb[3 * i + 1];
        out[4 * i + 2] = rgb[3 * i + 2];
        out[4 * i + 3] = 255;
    }
    return out;
}

/* Renders the current state at w x h into v->shown; keeps the render time
 * and counters for the title. */
static int viewer_render(viewer *v, uint32_t w, uint32_t h, char *msg, size_t msg_size)
{
    size_t pixels = (size_t)w * h;
    uint8_t *rgba = malloc(pixels * 4);
    uint32_t *samples = malloc(pixels * sizeof *samples);
    float *levels = malloc(pixels * sizeof *levels);
    wcast_counters c;
    double ms = 0.0;
    uint8_t *shown = NULL;
    uint32_t shown_h = h;
    int rc = -1;
    if (!rgba || !samples || !levels) {
        snprintf(msg, msg_size, "out of memory");
        goto done;
    }
    if (scene_build(&v->sc, &v->s, msg, msg_size)) goto done;
    if (v->sc.index_file_action && !v->index_note_shown) {
        fprintf(stderr, "wavecast-view: %s\n", v->sc.index_file_note);
        v->index_note_shown = 1;
    }
    wcast_counters_init(&c);
    if (scene_render(&v->sc, &v->s, 0.0f, w, h, rgba, samples, levels, &c, &ms, msg,
                     msg_size))
        goto done;
    if (v->view == VIEW_NORMAL) {
        shown = rgba;
        rgba = NULL;
    } else if (v->view == VIEW_DIFF) {
        /* the same view through the uniform reference renderer */
        uint8_t *ref = malloc(pixels * 4), *rgb;
        uint32_t maxd = 0;
        uint32_t saved = v->s.uniform;
        if (!ref) {
            snprintf(msg, msg_size, "out of memory");
            goto done;
        }
        v->s.uniform = 1;
        if (scene_build(&v->sc, &v->s, msg, msg_size) ||
            scene_render(&v->sc, &v->s, 0.0f, w, h, ref, NULL, NULL, NULL, NULL, msg,
                         msg_size)) {
            v->s.uniform = saved;
            free(ref);
            goto done;
        }
        v->s.uniform = saved;
        rgb = falsecolor_difference(rgba, ref, w, h, 8, &maxd);
        free(ref);
        shown = rgb ? rgb_to_rgba(rgb, pixels) : NULL;
        free(rgb);
    } else {
        uint32_t smax = 0;
        uint32_t level_scale = scene_level_scale(&v->sc);
        uint8_t *rgb;
        rgb = v->view == VIEW_LEVELS
                  ? falsecolor_levels(levels, samples, w, h, level_scale, &shown_h)
                  : falsecolor_samples(samples, w, h, &smax, &shown_h);
        shown = rgb ? rgb_to_rgba(rgb, (size_t)w * shown_h) : NULL;
        free(rgb);
    }
    if (!shown) {
        snprintf(msg, msg_size, "out of memory");
        goto done;
    }
    free(v->shown);
    v->shown = shown;
    v->shown_w = w;
    v->shown_h = shown_h;
    v->render_ms = ms;
    v->counters = c;
    rc = 0;
done:
    free(rgba);
    free(samples);
    free(levels);
    return rc;
}

/* The title: what the viewer is doing (moving at 1/COARSE_FACTOR resolution,
 * refining, still at full resolution), how long a frame takes, and what
 * it renders. `refining` is for the title shown while the full frame is
 * being rendered. */
static void viewer_title(const viewer *v, int refining, char *title, size_t title_size)
{
    char what[96], speed[64];
    const wcast_counters *c = &v->counters;
    if (refining) {
        snprintf(what, sizeof what, "refining to %ux%u ...", v->s.width, v->s.height);
        speed[0] = '\0';
    } else if (v->rendered_coarse) {
        snprintf(what, sizeof what, "moving: 1/%d res (%ux%u)", COARSE_FACTOR, v->rendered_w,
                 v->rendered_h);
        snprintf(speed, sizeof speed, "  %.1f ms/frame, %.0f fps", v->frame_ms, v->fps);
    } else {
        snprintf(what, sizeof what, "still: full res (%ux%u)", v->rendered_w, v->rendered_h);
        snprintf(speed, sizeof speed, "  %.1f ms/frame", v->frame_ms);
    }
    snprintf(title, title_size, "wavecast-view  %s%s  %s E=%g  samples %.1f%%%s%s", what,
             speed,
             v->s.uniform || v->s.wavelet == WCAST_WAVELET_NONE ? "uniform"
                                                                 : scene_wavelet_name(v->s.wavelet),
             (double)v->s.error_bound,
             c->grid_points ? 100.0 * (double)c->samples / (double)c->grid_points : 0.0,
             v->s.shading ? "  shaded" : "",
             v->view == VIEW_DIFF      ? "  [difference x8]"
             : v->view == VIEW_LEVELS  ? "  [levels]"
             : v->view == VIEW_SAMPLES ? "  [samples]"
                                       : "");
}

#define FRAME_NONE 0
#define FRAME_COARSE 1
#define FRAME_FULL 2

/* What the viewport fw x fh needs now: a coarse frame while the view moves
 * (dragging, or within SETTLE_S of the last move when interactive), a full
 * one when it is still and the picture is coarse or out of date. */
static int viewer_due(viewer *v, uint32_t fw, uint32_t fh, double now)
{
    int moving = v->dragging || (v->interactive && now - v->last_move < SETTLE_S);
    if (fw != v->last_w || fh != v->last_h) v->dirty = 1;
    if (v->dirty) return moving ? FRAME_COARSE : FRAME_FULL;
    if (v->refine && !moving) return FRAME_FULL;
    return FRAME_NONE;
}

/* Renders the frame `due` asks for into v->shown and updates the title
 * (the window's too): the one path for the mouse and --orbit-bench. */
static int viewer_frame(viewer *v, int due, uint32_t fw, uint32_t fh, char *title,
                        size_t title_size, char *msg, size_t msg_size)
{
    int coarse = due == FRAME_COARSE;
    uint32_t rw = coarse ? (fw + COARSE_FACTOR - 1) / COARSE_FACTOR : fw;
    uint32_t rh = coarse ? (fh + COARSE_FACTOR - 1) / COARSE_FACTOR : fh;
    double start = view_clock(), interval = start - v->last_frame_start;
    if (!coarse && v->win) {
        /* a full frame takes a while: say so first */
        viewer_title(v, 1, title, title_size);
        glfwSetWindowTitle(v->win, title);
    }
    if (viewer_render(v, rw, rh, msg, msg_size)) return -1;
    v->frame_ms = (view_clock() - start) * 1000.0;
    /* frames per second from the time between frame starts, smoothed; a
     * pause (the view was still) starts it afresh */
    if (coarse && v->rendered_coarse && interval > 0.0 && interval < 0.5)
        v->fps = v->fps > 0.0 ? 0.8 * v->fps + 0.2 / interval : 1.0 / interval;
    else
        v->fps = v->frame_ms > 0.0 ? 1000.0 / v->frame_ms : 0.0;
    v->last_frame_start = start;
    v->rendered_w = rw;
    v->rendered_h = rh;
    v->rendered_coarse = coarse;
    v->dirty = 0;
    /* a coarse frame after a scroll refines by itself; while the button is
     * held, the release refines */
    v->refine = coarse;
    v->last_w = fw;
    v->last_h = fh;
    viewer_title(v, 0, title, title_size);
    if (v->win) glfwSetWindowTitle(v->win, title);
    return 0;
}

/* Where frames go: a GLFW window (swap) or a headless context (read back,
 * so each frame is finished as a swap would). */
typedef struct presenter {
    glp *g;
    GLFWwindow *win;
    uint32_t w, h;
    uint8_t *readback;
    const char *name;
} presenter;

static int present(presenter *p, const viewer *v, char *msg, size_t msg_size)
{
    char glmsg[256];
    if (glp_present(p->g, v->shown, v->shown_w, v->shown_h, 4 * (size_t)v->shown_w, p->w, p->h,
                    glmsg, sizeof glmsg) ||
        (!p->win && glp_read(p->g, p->readback, p->w, p->h, glmsg, sizeof glmsg))) {
        snprintf(msg, msg_size, "%s: %s", p->name, glmsg);
        return -1;
    }
    if (p->win) {
        glfwSwapBuffers(p->win);
        glfwPollEvents();
    }
    return 0;
}

static void json_string(FILE *f, const char *str)
{
    fputc('"', f);
    for (; *str; str++) {
        unsigned char ch = (unsigned char)*str;
        if (ch == '"' || ch == '\\') fprintf(f, "\\%c", ch);
        else if (ch < 0x20) fprintf(f, "\\u%04x", ch);
        else fputc(ch, f);
    }
    fputc('"', f);
}

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* --orbit-bench: a drag orbit (ORBIT_PIXELS_PER_FRAME to the right per
 * frame, through viewer_press/move/release as the mouse does) for
 * `seconds`, every frame rendered by viewer_frame and presented; then the
 * release and the refine to full resolution. One JSON line on stdout. */
#define ORBIT_PIXELS_PER_FRAME 5.0
#define ORBIT_MAX_FRAMES 100000
static int orbit_bench(viewer *v, presenter *p, double seconds, char *msg, size_t msg_size)
{
    char title[320], title_moving[320] = "", version[64];
    double *frame_ms = malloc(ORBIT_MAX_FRAMES * sizeof *frame_ms);
    double start, moving_s, refine_start, refine_ms, median = 0.0, x = 0.0;
    double coarse_samples = 0.0, coarse_grid = 0.0;
    uint32_t frames = 0;
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    int due;
    if (!frame_ms) {
        snprintf(msg, msg_size, "out of memory");
        return -1;
    }
    /* a first full frame builds the analysis and index, outside the timing */
    v->dirty = 1;
    if (viewer_frame(v, FRAME_FULL, p->w, p->h, title, sizeof title, msg, msg_size) ||
        present(p, v, msg, msg_size))
        goto fail;
    viewer_press(v, x, 0.0);
    start = view_clock();
    while (frames < ORBIT_MAX_FRAMES && view_clock() - start < seconds) {
        double t0 = view_clock();
        x += ORBIT_PIXELS_PER_FRAME;
        viewer_move(v, x, 0.0, t0);
        due = viewer_due(v, p->w, p->h, t0);
        if (due != FRAME_COARSE) {
            snprintf(msg, msg_size, "orbit bench: a drag did not ask for a coarse frame");
            goto fail;
        }
        if (viewer_frame(v, due, p->w, p->h, title, sizeof title, msg, msg_size) ||
            present(p, v, msg, msg_size))
            goto fail;
        coarse_samples += (double)v->counters.samples;
        coarse_grid += (double)v->counters.grid_points;
        frame_ms[frames++] = (view_clock() - t0) * 1000.0;
    }
    moving_s = view_clock() - start;
    snprintf(title_moving, sizeof title_moving, "%s", title);
    /* let go after the last move: the refine comes when the view has settled */
    viewer_release(v);
    refine_start = view_clock();
    for (;;) {
        double now = view_clock();
        due = viewer_due(v, p->w, p->h, now);
        if (due == FRAME_NONE) break;
        if (due == FRAME_FULL) refine_start = now;
        if (viewer_frame(v, due, p->w, p->h, title, sizeof title, msg, msg_size) ||
            present(p, v, msg, msg_size))
            goto fail;
        if (due == FRAME_FULL) break;
    }
    refine_ms = (view_clock() - refine_start) * 1000.0;
    if (frames) {
        qsort(frame_ms, frames, sizeof *frame_ms, compare_doubles);
        median = frame_ms[frames / 2];
    }
    snprintf(version, sizeof version, "%d.%d.%d", WCAST_VERSION_MAJOR, WCAST_VERSION_MINOR,
             WCAST_VERSION_PATCH);
    printf("{\"orbit_bench\": {\"present\": ");
    json_string(stdout, p->name);
    printf(", \"gl_renderer\": ");
    json_string(stdout, glp_renderer(p->g));
    printf(", \"volume\": ");
    json_string(stdout, v->s.volume_path ? v->s.volume_path : "builtin");
    printf(", \"dims\": [%u, %u, %u], \"size\": [%u, %u], \"threads\": %u, \"cpus\": %ld, "
           "\"method\": \"%s\", \"E\": %g, \"guard\": %u, \"skip_empty\": %u, \"step\": %g, "
           "\"shading\": %u, \"coarse_factor\": %d, \"coarse_size\": [%u, %u], "
           "\"seconds\": %.3f, \"frames_moving\": %u, \"fps_moving\": %.2f, "
           "\"frame_ms_median\": %.2f, \"coarse_samples_per_frame\": %.0f, "
           "\"coarse_samples_pct\": %.2f, \"refine_ms\": %.2f, \"refine_render_ms\": %.2f, "
           "\"refined_samples\": %llu, \"refined_samples_pct\": %.2f, \"wavecast\": \"%s\", "
           "\"title_moving\": ",
           v->sc.info.dims[0], v->sc.info.dims[1], v->sc.info.dims[2], p->w, p->h,
           v->s.threads ? v->s.threads : (unsigned)(cpus > 0 ? cpus : 0), cpus,
           v->s.uniform || v->s.wavelet == WCAST_WAVELET_NONE ? "uniform"
                                                               : scene_wavelet_name(v->s.wavelet),
           (double)v->s.error_bound, v->s.guard, v->s.skip_empty, (double)v->s.step,
           v->s.shading, COARSE_FACTOR, (p->w + COARSE_FACTOR - 1) / COARSE_FACTOR,
           (p->h + COARSE_FACTOR - 1) / COARSE_FACTOR, moving_s, frames,
           moving_s > 0.0 ? frames / moving_s : 0.0, median,
           frames ? coarse_samples / frames : 0.0,
           coarse_grid > 0.0 ? 100.0 * coarse_samples / coarse_grid : 0.0, refine_ms,
           v->render_ms, (unsigned long long)v->counters.samples,
           v->counters.grid_points
               ? 100.0 * (double)v->counters.samples / (double)v->counters.grid_points
               : 0.0,
           version);
    json_string(stdout, title_moving);
    printf(", \"title_still\": ");
    json_string(stdout, title);
    printf("}}\n");
    fflush(stdout);
    free(frame_ms);
    return 0;
fail:
    free(frame_ms);
    return -1;
}

/* --orbit-bench with --headless egl|osmesa. */
static int run_headless_bench(viewer *v, const char *which, double seconds, char *msg,
                              size_t msg_size)
{
    char glmsg[256];
    glp_loader loader;
    presenter p;
    int rc = -1;
    glc *c = glc_open_headless(which, v->s.width, v->s.height, &loader, msg, msg_size);
    if (!c) return -1;
    memset(&p, 0, sizeof p);
    p.w = v->s.width;
    p.h = v->s.height;
    p.name = which;
    p.g = glp_create(loader, glmsg, sizeof glmsg);
    p.readback = malloc(4 * (size_t)p.w * p.h);
    if (!p.g) {
        snprintf(msg, msg_size, "%s: %s", which, glmsg);
    } else if (!p.readback) {
        snprintf(msg, msg_size, "out of memory");
    } else {
        fprintf(stderr, "wavecast-view: %s: %s, %s\n", which, glp_renderer(p.g),
                glp_version(p.g));
        rc = orbit_bench(v, &p, seconds, msg, msg_size);
    }
    free(p.readback);
    if (p.g) glp_destroy(p.g);
    glc_close(c);
    return rc;
}

static int run_window(viewer *v, uint32_t frames, double bench_s, const char *out,
                      const char *keys, char *msg, size_t msg_size)
{
    GLFWwindow *win;
    glp *g;
    char glmsg[256], title[320];
    uint32_t n = 0;
    int rc = -1;
    if (!glfwInit()) {
        const char *desc = NULL;
        glfwGetError(&desc);
        snprintf(msg, msg_size, "GLFW: cannot initialise (%s); no display? try xvfb-run -a",
                 desc ? desc : "unknown error");
        return -1;
    }
    glfwWindowHint(GLFW_RESIZABLE, frames || bench_s > 0.0 ? GLFW_FALSE : GLFW_TRUE);
    glfwWindowHint(GLFW_ALPHA_BITS, 8);
    glfwWindowHint(GLFW_SRGB_CAPABLE, GLFW_FALSE);
    glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
    win = glfwCreateWindow((int)v->s.width, (int)v->s.height, "wavecast-view", NULL, NULL);
    if (!win) {
        const char *desc = NULL;
        glfwGetError(&desc);
        snprintf(msg, msg_size, "GLFW: cannot create a window (%s)",
                 desc ? desc : "unknown error");
        glfwTerminate();
        return -1;
    }
    glfwMakeContextCurrent(win);
    /* scripts and the benchmark do not wait for the display's refresh */
    glfwSwapInterval(frames || bench_s > 0.0 ? 0 : 1);
    g = glp_create(glfw_loader, glmsg, sizeof glmsg);
    if (!g) {
        snprintf(msg, msg_size, "GLFW: %s", glmsg);
        glfwDestroyWindow(win);
        glfwTerminate();
        return -1;
    }
    fprintf(stderr, "wavecast-view: GLFW %s, %s\n", glp_renderer(g), glp_version(g));
    v->win = win;
    glfwSetWindowUserPointer(win, v);
    glfwSetCharCallback(win, on_char);
    glfwSetKeyCallback(win, on_key);
    glfwSetMouseButtonCallback(win, on_button);
    glfwSetCursorPosCallback(win, on_cursor);
    glfwSetScrollCallback(win, on_scroll);
    for (; keys && *keys; keys++) viewer_key(v, (unsigned char)*keys);
    v->dirty = 1;
    v->interactive = !frames && bench_s <= 0.0;
    if (bench_s > 0.0) {
        int fw, fh;
        presenter p;
        glfwGetFramebufferSize(win, &fw, &fh);
        if ((uint32_t)fw != v->s.width || (uint32_t)fh != v->s.height) {
            snprintf(msg, msg_size, "GLFW: framebuffer is %dx%d, asked for %ux%u", fw, fh,
                     v->s.width, v->s.height);
            goto done;
        }
        memset(&p, 0, sizeof p);
        p.g = g;
        p.win = win;
        p.w = (uint32_t)fw;
        p.h = (uint32_t)fh;
        p.name = "glfw";
        rc = orbit_bench(v, &p, bench_s, msg, msg_size);
        goto done;
    }
    while (!glfwWindowShouldClose(win) && !v->quit) {
        int fw, fh, due;
        glfwGetFramebufferSize(win, &fw, &fh);
        if (fw < 1 || fh < 1) {
            glfwWaitEvents();
            continue;
        }
        if (frames && ((uint32_t)fw != v->s.width || (uint32_t)fh != v->s.height)) {
            snprintf(msg, msg_size, "GLFW: framebuffer is %dx%d, asked for %ux%u", fw, fh,
                     v->s.width, v->s.height);
            goto done;
        }
        due = viewer_due(v, (uint32_t)fw, (uint32_t)fh, view_clock());
        if (due != FRAME_NONE &&
            viewer_frame(v, due, (uint32_t)fw, (uint32_t)fh, title, sizeof title, msg, msg_size))
            goto done;
        if (glp_present(g, v->shown, v->shown_w, v->shown_h, 4 * (size_t)v->shown_w,
                        (uint32_t)fw, (uint32_t)fh, glmsg, sizeof glmsg)) {
            snprintf(msg, msg_size, "GLFW: %s", glmsg);
            goto done;
        }
        if (frames && ++n == frames) {
            /* read the back buffer before the swap makes it undefined */
            uint8_t *px = malloc(4 * (size_t)fw * (size_t)fh);
            if (!px || glp_read(g, px, (uint32_t)fw, (uint32_t)fh, glmsg, sizeof glmsg)) {
                snprintf(msg, msg_size, "GLFW: %s", px ? glmsg : "out of memory");
                free(px);
                goto done;
            }
            if (demo_png_write(out, px, (uint32_t)fw, (uint32_t)fh, 4 * (size_t)fw, 4, msg,
                               msg_size)) {
                free(px);
                goto done;
            }
            free(px);
            fprintf(stderr, "wavecast-view: presented %u frames, wrote %s\n", frames, out);
            rc = 0;
            goto done;
        }
        if (v->saves) {
            uint8_t *px = malloc(4 * (size_t)fw * (size_t)fh);
            v->saves = 0;
            if (px && glp_read(g, px, (uint32_t)fw, (uint32_t)fh, glmsg, sizeof glmsg) == 0 &&
                demo_png_write(v->save_path, px, (uint32_t)fw, (uint32_t)fh, 4 * (size_t)fw,
                               4, glmsg, sizeof glmsg) == 0)
                fprintf(stderr, "wavecast-view: saved %s\n", v->save_path);
            else fprintf(stderr, "wavecast-view: save failed: %s\n", px ? glmsg : "no memory");
            free(px);
        }
        glfwSwapBuffers(win);
        if (frames || v->dirty) glfwPollEvents();
        else if (v->refine) {
            /* the refine is due when the view has settled */
            double wait = SETTLE_S - (view_clock() - v->last_move);
            glfwWaitEventsTimeout(wait > 0.0 ? wait : 0.0);
        } else glfwWaitEventsTimeout(0.25);
    }
    rc = 0;
done:
    v->win = NULL;
    glp_destroy(g);
    glfwDestroyWindow(win);
    glfwTerminate();
    return rc;
}

int main(int argc, char **argv)
{
    viewer v;
    const char *headless = NULL, *out = NULL, *keys = NULL;
    uint32_t frames = 0;
    double bench_s = 0.0;
    char msg[SCENE_MSG_SIZE];
    int i, rc = 1;
    memset(&v, 0, sizeof v);
    scene_settings_init(&v.s);
    for (i = 1; i < argc; i++) {
        int r = scene_parse_option(&v.s, argc, argv, &i, msg, sizeof msg);
        if (r < 0) {
            fprintf(stderr, "wavecast-view: %s\n", msg);
            return 2;
        }
        if (r > 0) continue;
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--headless") == 0 || strcmp(argv[i], "-o") == 0 ||
                   strcmp(argv[i], "--frames") == 0 || strcmp(argv[i], "--keys") == 0 ||
                   strcmp(argv[i], "--orbit-bench") == 0) {
            const char *opt = argv[i];
            if (i + 1 >= argc) {
                fprintf(stderr, "wavecast-view: %s needs a value\n", opt);
                return 2;
            }
            i++;
            if (strcmp(opt, "-o") == 0) out = argv[i];
            else if (strcmp(opt, "--orbit-bench") == 0) {
                char *end;
                bench_s = strtod(argv[i], &end);
                if (end == argv[i] || *end || !(bench_s >= 0.05 && bench_s <= 3600.0)) {
                    fprintf(stderr, "wavecast-view: --orbit-bench: expected seconds in "
                                    "0.05..3600, got '%s'\n",
                            argv[i]);
                    return 2;
                }
            }
            else if (strcmp(opt, "--keys") == 0) keys = argv[i];
            else if (strcmp(opt, "--headless") == 0) {
                headless = argv[i];
                if (strcmp(headless, "egl") != 0 && strcmp(headless, "osmesa") != 0) {
                    fprintf(stderr, "wavecast-view: --headless: expected egl or osmesa, got "
                                    "'%s'\n",
                            headless);
                    return 2;
                }
            } else if (scene_parse_uints(argv[i], ',', &frames, 1) || frames < 1 ||
                       frames > 100000) {
                fprintf(stderr, "wavecast-view: --frames: expected 1..100000, got '%s'\n",
                        argv[i]);
                return 2;
            }
        } else {
            fprintf(stderr, "wavecast-view: unknown option '%s' (see --help)\n", argv[i]);
            return 2;
        }
    }
    if (bench_s > 0.0 && (frames || out || keys)) {
        fprintf(stderr, "wavecast-view: --orbit-bench takes no --frames, -o or --keys\n");
        return 2;
    }
    if ((headless || frames) && !out && bench_s <= 0.0) {
        fprintf(stderr, "wavecast-view: %s needs -o OUT.png\n",
                headless ? "--headless" : "--frames");
        return 2;
    }
    if (headless && frames) {
        fprintf(stderr, "wavecast-view: --frames is for the window, not --headless\n");
        return 2;
    }
    if (scene_check_settings(&v.s, msg, sizeof msg)) {
        fprintf(stderr, "wavecast-view: %s\n", msg);
        return 2;
    }
    if (out && (headless || frames) && demo_png_probe(out, msg, sizeof msg)) {
        fprintf(stderr, "wavecast-view: %s\n", msg);
        return 1;
    }
    if (scene_load(&v.sc, &v.s, msg, sizeof msg)) {
        fprintf(stderr, "wavecast-view: %s\n", msg);
        return 1;
    }
    v.save_path = out ? out : "wavecast-view.png";
    v.e_unit = (float)((v.sc.info.max_value - v.sc.info.min_value) / 255.0);
    if (!(v.e_unit > 0.0f)) v.e_unit = 1.0f;
    /* start at the E step nearest the one asked for */
    {
        size_t k;
        float best = INFINITY;
        for (k = 0; k < E_STEP_COUNT; k++) {
            float d = fabsf(e_steps[k] * v.e_unit - v.s.error_bound);
            if (d < best) {
                best = d;
                v.e_step = (int)k;
            }
        }
    }
    if (headless && bench_s > 0.0) {
        if (run_headless_bench(&v, headless, bench_s, msg, sizeof msg))
            fprintf(stderr, "wavecast-view: %s\n", msg);
        else
            rc = 0;
    } else if (headless) {
        char title[320];
        uint8_t *gl = NULL;
        for (; keys && *keys; keys++) viewer_key(&v, (unsigned char)*keys);
        /* the picture may be taller than --size (a legend strip) */
        if (viewer_render(&v, v.s.width, v.s.height, msg, sizeof msg) == 0 &&
            (gl = malloc(4 * (size_t)v.shown_w * v.shown_h)) == NULL)
            snprintf(msg, sizeof msg, "out of memory");
        v.rendered_w = v.s.width;
        v.rendered_h = v.s.height;
        v.frame_ms = v.render_ms;
        viewer_title(&v, 0, title, sizeof title);
        if (!gl ||
            present_headless(headless, v.shown, v.shown_w, v.shown_h, gl, msg, sizeof msg) ||
            demo_png_write(out, gl, v.shown_w, v.shown_h, 4 * (size_t)v.shown_w, 4, msg,
                           sizeof msg)) {
            fprintf(stderr, "wavecast-view: %s\n", msg);
        } else {
            fprintf(stderr, "wavecast-view: %s: read back %ux%u, wrote %s\n", headless,
                    v.shown_w, v.shown_h, out);
            fprintf(stderr, "wavecast-view: %s\n", title);
            rc = 0;
        }
        free(gl);
    } else {
        if (run_window(&v, frames, bench_s, out, keys, msg, sizeof msg))
            fprintf(stderr, "wavecast-view: %s\n", msg);
        else
            rc = 0;
    }
    free(v.shown);
    scene_free(&v.sc);
    return rc;
}

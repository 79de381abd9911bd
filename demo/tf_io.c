/*
 * tf_io.c -- transfer-function files and presets (see tf_io.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "tf_io.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A TF file is a few lines; anything larger is not one. */
#define TF_MAX_FILE (1u << 20)
#define TF_MAX_LINE 1024u

typedef struct preset_point {
    float t, r, g, b, a; /* t in [0, 1] of the volume's range */
} preset_point;

static const preset_point gray_points[] = {
    {0.00f, 0.0f, 0.0f, 0.0f, 0.00f},
    {1.00f, 1.0f, 1.0f, 1.0f, 0.30f},
};

/* Soft opacity peaks make nested shells, as in the paper's figures; they
 * are wide enough (0.1 of the range) not to alias at the default step. */
static const preset_point potential_points[] = {
    {0.00f, 0.0f, 0.0f, 0.0f, 0.00f}, {0.08f, 0.1f, 0.3f, 1.0f, 0.00f},
    {0.16f, 0.1f, 0.3f, 1.0f, 0.05f}, {0.24f, 0.1f, 0.3f, 1.0f, 0.00f},
    {0.30f, 0.1f, 0.9f, 0.3f, 0.00f}, {0.40f, 0.1f, 0.9f, 0.3f, 0.15f},
    {0.50f, 0.1f, 0.9f, 0.3f, 0.00f}, {0.55f, 1.0f, 0.8f, 0.1f, 0.00f},
    {0.65f, 1.0f, 0.8f, 0.1f, 0.30f}, {0.75f, 1.0f, 0.8f, 0.1f, 0.00f},
    {0.78f, 1.0f, 0.2f, 0.1f, 0.00f}, {1.00f, 1.0f, 0.2f, 0.1f, 0.60f},
};

static const preset_point ct_points[] = {
    {0.00f, 0.0f, 0.0f, 0.0f, 0.00f}, {0.12f, 0.0f, 0.0f, 0.0f, 0.00f},
    {0.20f, 0.8f, 0.5f, 0.4f, 0.01f}, {0.40f, 0.9f, 0.8f, 0.6f, 0.05f},
    {1.00f, 1.0f, 1.0f, 0.95f, 0.60f},
};

typedef struct preset {
    const char *name;
    const preset_point *points;
    uint32_t count;
} preset;

static const preset presets[] = {
    {"gray", gray_points, sizeof gray_points / sizeof *gray_points},
    {"potential", potential_points, sizeof potential_points / sizeof *potential_points},
    {"ct", ct_points, sizeof ct_points / sizeof *ct_points},
};

static const preset *find_preset(const char *name)
{
    size_t i;
    if (strchr(name, '/') || strchr(name, '.')) return NULL;
    for (i = 0; i < sizeof presets / sizeof *presets; i++)
        if (strcmp(name, presets[i].name) == 0) return &presets[i];
    return NULL;
}

int tf_is_preset(const char *name)
{
    return find_preset(name) != NULL;
}

static int in_unit(float v)
{
    return v >= 0.0f && v <= 1.0f;
}

int tf_parse(const char *name, const char *text, wcast_tf_point **points, uint32_t *count,
             char *msg, size_t msg_size)
{
    wcast_tf_point *pts = NULL;
    uint32_t n = 0, cap = 0;
    const char *line = text;
    int line_no = 0;
    while (*line) {
        const char *eol = strchr(line, '\n');
        size_t len = eol ? (size_t)(eol - line) : strlen(line);
        char buf[TF_MAX_LINE + 1], *hash, *p, *end;
        float v[5];
        int k;
        line_no++;
        if (len > TF_MAX_LINE) {
            snprintf(msg, msg_size, "%s:%d: line longer than %u characters", name, line_no,
                     TF_MAX_LINE);
            goto fail;
        }
        memcpy(buf, line, len);
        buf[len] = '\0';
        line = eol ? eol + 1 : line + len;
        hash = strchr(buf, '#');
        if (hash) *hash = '\0';
        p = buf;
        while (*p == ' ' || *p == '\t' || *p == '\r') p++;
        if (*p == '\0') continue;
        for (k = 0; k < 5; k++) {
            double d;
            errno = 0;
            d = strtod(p, &end);
            if (end == p) {
                snprintf(msg, msg_size,
                         "%s:%d: expected 5 numbers 'value r g b a', found %d", name, line_no,
                         k);
                goto fail;
            }
            if (!isfinite(d) || fabs(d) > 3.0e38) {
                snprintf(msg, msg_size, "%s:%d: number %d is not finite", name, line_no,
                         k + 1);
                goto fail;
            }
            v[k] = (float)d;
            p = end;
        }
        while (*p == ' ' || *p == '\t' || *p == '\r') p++;
        if (*p) {
            snprintf(msg, msg_size, "%s:%d: unexpected text after 5 numbers: '%.20s'", name,
                     line_no, p);
            goto fail;
        }
        if (!in_unit(v[1]) || !in_unit(v[2]) || !in_unit(v[3]) || !in_unit(v[4])) {
            snprintf(msg, msg_size, "%s:%d: r g b a must be in [0, 1]", name, line_no);
            goto fail;
        }
        if (n > 0 && !(v[0] > pts[n - 1].value)) {
            snprintf(msg, msg_size,
                     "%s:%d: value %g does not increase (previous point %g)", name, line_no,
                     (double)v[0], (double)pts[n - 1].value);
            goto fail;
        }
        if (n == WCAST_MAX_TF_POINTS) {
            snprintf(msg, msg_size, "%s:%d: more than %u control points", name, line_no,
                     WCAST_MAX_TF_POINTS);
            goto fail;
        }
        if (n == cap) {
            uint32_t ncap = cap ? cap * 2 : 16;
            wcast_tf_point *np = realloc(pts, ncap * sizeof *np);
            if (!np) {
                snprintf(msg, msg_size, "%s: out of memory", name);
                goto fail;
            }
            pts = np;
            cap = ncap;
        }
        pts[n].value = v[0];
        pts[n].r = v[1];
        pts[n].g = v[2];
        pts[n].b = v[3];
        pts[n].opacity = v[4];
        n++;
    }
    if (n == 0) {
        snprintf(msg, msg_size, "%s: no control points", name);
        goto fail;
    }
    *points = pts;
    *count = n;
    return 0;
fail:
    free(pts);
    return -1;
}

static int read_text(const char *path, char **text, char *msg, size_t msg_size)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    size_t n;
    if (!f) {
        snprintf(msg, msg_size, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    buf = malloc(TF_MAX_FILE + 1);
    if (!buf) {
        fclose(f);
        snprintf(msg, msg_size, "%s: out of memory", path);
        return -1;
    }
    n = fread(buf, 1, TF_MAX_FILE + 1, f);
    if (ferror(f)) {
        snprintf(msg, msg_size, "%s: read error", path);
        fclose(f);
        free(buf);
        return -1;
    }
    fclose(f);
    if (n > TF_MAX_FILE) {
        snprintf(msg, msg_size, "%s: larger than %u bytes, not a transfer function", path,
                 TF_MAX_FILE);
        free(buf);
        return -1;
    }
    if (memchr(buf, '\0', n)) {
        snprintf(msg, msg_size, "%s: binary data, not a transfer function", path);
        free(buf);
        return -1;
    }
    buf[n] = '\0';
    *text = buf;
    return 0;
}

int tf_load(const char *spec, double vmin, double vmax, wcast_tf_point **points,
            uint32_t *count, char *msg, size_t msg_size)
{
    const preset *p = find_preset(spec);
    if (p) {
        wcast_tf_point *pts = malloc(p->count * sizeof *pts);
        double range = vmax > vmin ? vmax - vmin : 1.0;
        uint32_t i;
        if (!pts) {
            snprintf(msg, msg_size, "%s: out of memory", spec);
            return -1;
        }
        for (i = 0; i < p->count; i++) {
            pts[i].value = (float)(vmin + range * p->points[i].t);
            pts[i].r = p->points[i].r;
            pts[i].g = p->points[i].g;
            pts[i].b = p->points[i].b;
            pts[i].opacity = p->points[i].a;
            /* float rounding of a huge range could merge neighbours */
            if (i > 0 && !(pts[i].value > pts[i - 1].value)) {
                snprintf(msg, msg_size, "%s: value range too narrow for the preset", spec);
                free(pts);
                return -1;
            }
        }
        *points = pts;
        *count = p->count;
        return 0;
    }
    {
        char *text;
        int rc;
        if (!strchr(spec, '/') && !strchr(spec, '.')) {
            FILE *f = fopen(spec, "rb");
            if (!f) {
                snprintf(msg, msg_size,
                         "%s: neither a file nor a preset (presets: " TF_PRESET_NAMES ")",
                         spec);
                return -1;
            }
            fclose(f);
        }
        if (read_text(spec, &text, msg, msg_size)) return -1;
        rc = tf_parse(spec, text, points, count, msg, msg_size);
        free(text);
        return rc;
    }
}

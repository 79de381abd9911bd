/*
 * tf_io.h -- transfer functions for the demo programs: text files of
 * control points and a few named presets.
 *
 * File format: one control point per line, "value r g b a" (five numbers;
 * value in data units, r g b a in [0, 1], a being the opacity per opacity
 * unit distance), values strictly increasing. '#' starts a comment; blank
 * lines are ignored. At most WCAST_MAX_TF_POINTS points.
 *
 * Presets are defined over the volume's value range [min, max]:
 *   gray       grayscale ramp, opacity rising with the value
 *   potential  for the paper's neghip potential: low values transparent,
 *              four coloured shells (blue, green, yellow, red) at rising values
 *   ct         for CT: air transparent, soft material faint, dense material
 *              (bone, shell) bright and opaque
 */
#ifndef WAVECAST_DEMO_TF_IO_H
#define WAVECAST_DEMO_TF_IO_H

#include "wavecast.h"

#include <stddef.h>
#include <stdint.h>

/* The presets' names, separated by ", " (for messages and --help). */
#define TF_PRESET_NAMES "gray, potential, ct"

/* Loads `spec`: a preset name (when it names one and contains no '/' or
 * '.'), otherwise a file. vmin/vmax: the volume's value range (presets
 * only). *points is malloc'ed. Returns 0, or -1 with "file:line: reason". */
int tf_load(const char *spec, double vmin, double vmax, wcast_tf_point **points,
            uint32_t *count, char *msg, size_t msg_size);

/* Parses TF text (NUL-terminated); `name` is used in messages. */
int tf_parse(const char *name, const char *text, wcast_tf_point **points, uint32_t *count,
             char *msg, size_t msg_size);

/* 1 if name is a preset. */
int tf_is_preset(const char *name);

#endif

/*
 * wavecast-render -- renders a volume file (or the built-in volume) to PNG
 * with wavelet-assisted ray casting; see --help. Uses only wavecast.h.
 */
#define _POSIX_C_SOURCE 200809L

#include "falsecolor.h"
#include "png_io.h"
#include "scene.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void usage(FILE *f)
{
    fprintf(f,
            "usage: wavecast-render [--volume FILE] [--dims X,Y,Z] "
            "[--type uint8|int16|uint16|float32]\n"
            "                       [--endian little|big] [--spacing SX,SY,SZ]\n"
            "                       [--wavelet none|haar|d4|bl33] [--error-bound E] "
            "[--rule full|footprint] [--no-guard]\n"
            "                       [--skip-empty | --skip-every-gap | --no-skip-empty] [--step D] [--size WxH]\n"
            "                       [--view AZ,EL] [--zoom Z] [--perspective FOV_DEG]\n"
            "                       [--tf FILE|PRESET] [--shading [--gradients]] [--threads N] [--repeat N] "
            "[--orbit DEG] [--stats]\n"
            "                       [--levels-image FILE.png] [--samples-image FILE.png] -o "
            "OUT.png\n\n"
            "Renders on the CPU: rays step 2^L times the base step where the index volume\n"
            "says the data is smooth to within E (wavecast.h). E = 0, or --wavelet none,\n"
            "gives the uniform reference image.\n\n%s"
            "Output:\n"
            "  -o OUT.png           the image (RGBA8, linear values), written to a temporary\n"
            "                       file and renamed, so a failure leaves no partial file\n"
            "                       (through symbolic links onto the file they lead to); a\n"
            "                       pipe or terminal, such as /dev/stdout or -, is written\n"
            "                       to directly (so are --levels-image and --samples-image);\n"
            "                       with one %%d (e.g. orbit_%%03d.png; %%%% for a percent\n"
            "                       sign) every frame of --repeat is written, frame k to\n"
            "                       the name with k in it: a turntable\n"
            "  --repeat N           render N frames, orbiting --orbit degrees per frame\n"
            "                       (benchmark, or a turntable with a %%d in -o); OUT.png\n"
            "                       (without %%d) and the counters are the first frame's\n"
            "                       (the others run without counters, as an application's)\n"
            "  --orbit DEG          azimuth step per frame of --repeat, -360..360 (default 3)\n"
            "  --info               read the volume and print one JSON object on stdout: its\n"
            "                       format, dims, type, spacing, value range, fingerprint;\n"
            "                       renders nothing (no -o)\n"
            "  --stats              print one JSON object on stdout: settings, rays, samples,\n"
            "                       samples per level, level histogram, analysis/index/render\n"
            "                       milliseconds (render: median and minimum over --repeat)\n"
            "  --levels-image F     false colour of the mean index level along each ray;\n"
            "                       colour ramp dark blue (level 0) - blue - green - yellow -\n"
            "                       red (level J, the analysis' number of levels); a legend\n"
            "                       strip below the image has one block per level 0..J;\n"
            "                       pixels without samples are dark gray\n"
            "  --samples-image F    false colour of samples taken per pixel, same ramp from 0\n"
            "                       to the frame's maximum (printed on stderr and in --stats);\n"
            "                       the legend strip below has ticks at 0, 1/4, 1/2, 3/4, max\n"
            "  -h, --help           this text\n\n"
            "Exit status: 0 on success, 1 if reading, building or writing fails, 2 for bad\n"
            "options. Progress is shown on stderr when it is a terminal and work is long.\n",
            scene_options_help);
}

/* Whether paths a and b name the same existing file, or are the same
 * string (a file yet to be made). */
static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    if (strcmp(a, b) == 0) return 1;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev &&
           sa.st_ino == sb.st_ino;
}

/* Whether path is what standard output writes to (/dev/stdout, or the
 * file or pipe it was redirected to). */
static int same_as_stdout(const char *path)
{
    struct stat sp, so;
    if (strcmp(path, "-") == 0) return 1;
    return stat(path, &sp) == 0 && fstat(STDOUT_FILENO, &so) == 0 && sp.st_dev == so.st_dev &&
           sp.st_ino == so.st_ino;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Writes s as a JSON string. */
static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') fprintf(f, "\\%c", c);
        else if (c < 0x20) fprintf(f, "\\u%04x", c);
        else fputc(c, f);
    }
    fputc('"', f);
}

static void json_u64_array(FILE *f, const uint64_t *v, int n)
{
    int k;
    fputc('[', f);
    for (k = 0; k < n; k++) fprintf(f, "%s%llu", k ? "," : "", (unsigned long long)v[k]);
    fputc(']', f);
}

/* --info: what was read, as one JSON object. */
static void print_info(FILE *f, const scene_settings *s, const scene *sc)
{
    fprintf(f, "{\"volume\":");
    if (s->volume_path) json_string(f, s->volume_path);
    else fprintf(f, "null");
    fprintf(f, ",\"format\":\"%s\",\"dims\":[%u,%u,%u],\"type\":\"%s\","
               "\"spacing\":[%g,%g,%g],\"value_range\":[%g,%g],\"voxels\":%llu,"
               "\"bytes\":%zu,\"fingerprint\":\"%016llx\",\"crop\":",
            sc->format, sc->info.dims[0], sc->info.dims[1], sc->info.dims[2],
            vio_type_name(sc->info.sample_type), (double)sc->info.spacing[0],
            (double)sc->info.spacing[1], (double)sc->info.spacing[2], sc->info.min_value,
            sc->info.max_value,
            (unsigned long long)sc->info.dims[0] * sc->info.dims[1] * sc->info.dims[2],
            sc->file.bytes, (unsigned long long)sc->info.fingerprint);
    if (s->have_crop)
        fprintf(f, "[[%u,%u],[%u,%u],[%u,%u]]", s->crop[0][0], s->crop[0][1], s->crop[1][0],
                s->crop[1][1], s->crop[2][0], s->crop[2][1]);
    else
        fprintf(f, "null");
    fprintf(f, ",\"analysis_levels\":%u}\n", scene_analysis_levels(sc->info.dims));
}

typedef struct outputs {
    const char *out, *levels, *samples;
    const char *pattern;       /* -o as given; out is frame 0's name */
    uint32_t repeat;
    float orbit;               /* degrees of azimuth per frame */
    int stats;
    int frames;                /* 1: out is a pattern with one %d, every frame is written */
} outputs;

/* -o is a printf pattern of the frame number: 1 if it has one %d (flag 0,
 * width up to 99), so every frame is written; 0 if it has none (only %%,
 * or no % at all: the first frame only); -1 (message) for anything else,
 * which would not be a safe format. */
static int frame_pattern(const char *p, char *msg, size_t msg_size)
{
    int conversions = 0;
    for (; *p; p++) {
        if (*p != '%') continue;
        if (p[1] == '%') {
            p++;
            continue;
        }
        p++;
        if (*p == '0') p++;
        if (*p >= '1' && *p <= '9') p++;
        if (*p >= '0' && *p <= '9') p++;
        if (*p != 'd') {
            snprintf(msg, msg_size,
                     "-o: a frame pattern takes one %%d (as in orbit_%%03d.png, width up to "
                     "99) and %%%% for a percent sign");
            return -1;
        }
        conversions++;
    }
    if (conversions > 1) {
        snprintf(msg, msg_size, "-o: a frame pattern takes one %%d, not %d", conversions);
        return -1;
    }
    return conversions;
}

/* Frame k's file name from the pattern; -1 if it does not fit. */
static int frame_name(const char *pattern, uint32_t k, char *out, size_t size)
{
    int n;
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
#endif
    /* (frame_pattern checked it: at most one %d, else only %%) */
    n = snprintf(out, size, pattern, (int)k);
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
    return n < 0 || (size_t)n >= size ? -1 : 0;
}

int main(int argc, char **argv)
{
    scene_settings s;
    scene sc;
    outputs o = {NULL, NULL, NULL, NULL, 1, 3.0f, 0, 0};
    char first_name[4096], frame_file[4096];
    uint32_t frames_written = 0; /* --repeat frames 1.. written so far (a pattern) */
    char msg[SCENE_MSG_SIZE];
    uint8_t *rgba = NULL, *diag_rgb = NULL, *scratch = NULL;
    uint32_t *samples = NULL;
    float *levels = NULL;
    double *times = NULL;
    wcast_counters first;
    uint32_t samples_max = 0, level_scale = 1, k;
    const char *written[2] = {NULL, NULL};
    int i, rc = 1, info_only = 0;
    size_t pixels;

    scene_settings_init(&s);
    for (i = 1; i < argc; i++) {
        int r = scene_parse_option(&s, argc, argv, &i, msg, sizeof msg);
        if (r < 0) {
            fprintf(stderr, "wavecast-render: %s\n", msg);
            return 2;
        }
        if (r > 0) continue;
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--stats") == 0) {
            o.stats = 1;
        } else if (strcmp(argv[i], "--info") == 0) {
            info_only = 1;
        } else if (strcmp(argv[i], "-o") == 0 || strcmp(argv[i], "--repeat") == 0 ||
                   strcmp(argv[i], "--orbit") == 0 || strcmp(argv[i], "--levels-image") == 0 ||
                   strcmp(argv[i], "--samples-image") == 0) {
            const char *opt = argv[i];
            if (i + 1 >= argc) {
                fprintf(stderr, "wavecast-render: %s needs a value\n", opt);
                return 2;
            }
            i++;
            if (strcmp(opt, "-o") == 0) o.out = argv[i];
            else if (strcmp(opt, "--levels-image") == 0) o.levels = argv[i];
            else if (strcmp(opt, "--samples-image") == 0) o.samples = argv[i];
            else if (strcmp(opt, "--orbit") == 0) {
                if (scene_parse_floats(argv[i], &o.orbit, 1) || !(o.orbit >= -360.0f) ||
                    !(o.orbit <= 360.0f)) {
                    fprintf(stderr, "wavecast-render: --orbit: expected degrees in "
                                    "-360..360, got '%s'\n", argv[i]);
                    return 2;
                }
            } else if (scene_parse_uints(argv[i], ',', &o.repeat, 1) || o.repeat < 1 ||
                     o.repeat > 100000) {
                fprintf(stderr, "wavecast-render: --repeat: expected 1..100000, got '%s'\n",
                        argv[i]);
                return 2;
            }
        } else {
            fprintf(stderr, "wavecast-render: unknown option '%s' (see --help)\n", argv[i]);
            return 2;
        }
    }
    if (info_only) {
        if (o.out || o.levels || o.samples || o.stats || s.index_path) {
            fprintf(stderr, "wavecast-render: --info reads the volume and renders nothing: it "
                            "takes no -o, --stats, images or --index\n");
            return 2;
        }
        if (scene_check_settings(&s, msg, sizeof msg)) {
            fprintf(stderr, "wavecast-render: %s\n", msg);
            return 2;
        }
        if (scene_load(&sc, &s, msg, sizeof msg)) {
            fprintf(stderr, "wavecast-render: %s\n", msg);
            return 1;
        }
        print_info(stdout, &s, &sc);
        scene_free(&sc);
        return fflush(stdout) != 0 || ferror(stdout) ? 1 : 0;
    }
    if (!o.out) {
        fprintf(stderr, "wavecast-render: no output: give -o OUT.png (see --help)\n");
        return 2;
    }
    o.pattern = o.out;
    o.frames = frame_pattern(o.pattern, msg, sizeof msg);
    if (o.frames < 0) {
        fprintf(stderr, "wavecast-render: %s\n", msg);
        return 2;
    }
    if (frame_name(o.pattern, o.repeat - 1, frame_file, sizeof frame_file) ||
        frame_name(o.pattern, 0, first_name, sizeof first_name)) {
        fprintf(stderr, "wavecast-render: -o: the file name is too long\n");
        return 2;
    }
    o.out = first_name;
    if (scene_check_settings(&s, msg, sizeof msg)) {
        fprintf(stderr, "wavecast-render: %s\n", msg);
        return 2;
    }
    /* outputs that would overwrite each other or the stats */
    {
        const char *paths[4];
        int n = 0, a, b;
        paths[n++] = o.out;
        if (o.levels) paths[n++] = o.levels;
        if (o.samples) paths[n++] = o.samples;
        if (s.index_path) paths[n++] = s.index_path;
        for (a = 0; a < n; a++) {
            if (o.stats && same_as_stdout(paths[a])) {
                fprintf(stderr, "wavecast-render: %s is standard output, where --stats writes "
                                "too: give one of them another place\n", paths[a]);
                return 2;
            }
            for (b = a + 1; b < n; b++)
                if (same_file(paths[a], paths[b])) {
                    fprintf(stderr, "wavecast-render: %s and %s are the same file: give each "
                                    "output its own\n", paths[a], paths[b]);
                    return 2;
                }
        }
    }
    /* find an unwritable output before the long work, not after */
    if (demo_png_probe(o.out, msg, sizeof msg) ||
        (o.levels && demo_png_probe(o.levels, msg, sizeof msg)) ||
        (o.samples && demo_png_probe(o.samples, msg, sizeof msg)) ||
        (s.index_path && access(s.index_path, F_OK) != 0 &&
         demo_png_probe(s.index_path, msg, sizeof msg))) {
        fprintf(stderr, "wavecast-render: %s\n", msg);
        return 1;
    }
    if (scene_load(&sc, &s, msg, sizeof msg)) {
        fprintf(stderr, "wavecast-render: %s\n", msg);
        return 1;
    }
    if (scene_build(&sc, &s, msg, sizeof msg)) {
        fprintf(stderr, "wavecast-render: %s\n", msg);
        goto done;
    }
    if (sc.index_file_action) fprintf(stderr, "%s\n", sc.index_file_note);
    pixels = (size_t)s.width * s.height;
    rgba = malloc(pixels * 4);
    times = malloc(o.repeat * sizeof *times);
    if (o.levels || o.samples) {
        samples = malloc(pixels * sizeof *samples);
        levels = malloc(pixels * sizeof *levels);
    }
    if (!rgba || !times || ((o.levels || o.samples) && (!samples || !levels))) {
        fprintf(stderr, "wavecast-render: out of memory for a %ux%u image\n", s.width,
                s.height);
        goto done;
    }
    if (o.repeat > 1) {
        /* frames after the first only time the orbit, or go to their files */
        scratch = malloc(pixels * 4);
        if (!scratch) {
            fprintf(stderr, "wavecast-render: out of memory\n");
            goto done;
        }
    }
    for (k = 0; k < o.repeat; k++) {
        wcast_counters c;
        wcast_counters_init(&c);
        if (scene_render(&sc, &s, o.orbit * (float)k, s.width, s.height, k ? scratch : rgba,
                         k ? NULL : samples, k ? NULL : levels, k ? NULL : &c, &times[k], msg,
                         sizeof msg)) {
            fprintf(stderr, "wavecast-render: %s\n", msg);
            goto done;
        }
        if (k == 0) first = c;
        if (o.frames && k > 0) {
            /* a turntable: frame k now (frame 0 last, with the diagnostics) */
            if (frame_name(o.pattern, k, frame_file, sizeof frame_file) ||
                demo_png_write(frame_file, scratch, s.width, s.height, 4 * (size_t)s.width, 4,
                               msg, sizeof msg)) {
                if (sc.progress) fputc('\n', stderr);
                fprintf(stderr, "wavecast-render: %s\n", msg);
                goto done;
            }
            frames_written = k;
            if (sc.progress) {
                fprintf(stderr, "\rframes    %u of %u", k + 1, o.repeat);
                fflush(stderr);
            }
        }
    }
    if (o.frames && o.repeat > 1 && sc.progress) fputc('\n', stderr);
    /* the analysis' level count, also when --index loaded the index */
    level_scale = scene_level_scale(&sc);
    if (o.levels) {
        uint32_t hh;
        diag_rgb = falsecolor_levels(levels, samples, s.width, s.height, level_scale, &hh);
        if (!diag_rgb ||
            demo_png_write(o.levels, diag_rgb, s.width, hh, 3 * (size_t)s.width, 3, msg,
                           sizeof msg)) {
            fprintf(stderr, "wavecast-render: %s\n", diag_rgb ? msg : "out of memory");
            goto done;
        }
        written[0] = o.levels;
        fprintf(stderr,
                "levels image %s: ramp over levels 0..%u (legend: one block per level)\n",
                o.levels, level_scale);
        free(diag_rgb);
        diag_rgb = NULL;
    }
    if (o.samples) {
        uint32_t hh;
        diag_rgb = falsecolor_samples(samples, s.width, s.height, &samples_max, &hh);
        if (!diag_rgb ||
            demo_png_write(o.samples, diag_rgb, s.width, hh, 3 * (size_t)s.width, 3, msg,
                           sizeof msg)) {
            fprintf(stderr, "wavecast-render: %s\n", diag_rgb ? msg : "out of memory");
            goto done;
        }
        written[1] = o.samples;
        fprintf(stderr,
                "samples image %s: ramp over 0..%u samples per pixel (legend ticks at "
                "quarters)\n",
                o.samples, samples_max);
        free(diag_rgb);
        diag_rgb = NULL;
    }
    if (demo_png_write(o.out, rgba, s.width, s.height, 4 * (size_t)s.width, 4, msg,
                       sizeof msg)) {
        fprintf(stderr, "wavecast-render: %s\n", msg);
        goto done;
    }
    written[0] = written[1] = NULL;
    frames_written = 0; /* (kept from here on, whatever happens) */
    if (o.frames) frame_name(o.pattern, o.repeat - 1, frame_file, sizeof frame_file);
    if (o.stats) {
        double *sorted = malloc(o.repeat * sizeof *sorted);
        double median, minimum;
        wcast_index_info ii;
        FILE *f = stdout;
        long cores = sysconf(_SC_NPROCESSORS_ONLN); /* what threads = 0 means */
        if (!sorted) {
            fprintf(stderr, "wavecast-render: out of memory\n");
            goto done;
        }
        memcpy(sorted, times, o.repeat * sizeof *sorted);
        qsort(sorted, o.repeat, sizeof *sorted, cmp_double);
        median = o.repeat % 2 ? sorted[o.repeat / 2]
                              : 0.5 * (sorted[o.repeat / 2 - 1] + sorted[o.repeat / 2]);
        minimum = sorted[0];
        free(sorted);
        wcast_index_info_init(&ii);
        fprintf(f, "{\"settings\":{\"volume\":");
        if (s.volume_path) json_string(f, s.volume_path);
        else fprintf(f, "null");
        fprintf(f, ",\"format\":\"%s\",\"dims\":[%u,%u,%u],\"type\":\"%s\","
                   "\"spacing\":[%g,%g,%g],\"value_range\":[%g,%g],",
                sc.format, sc.info.dims[0], sc.info.dims[1], sc.info.dims[2],
                vio_type_name(sc.info.sample_type), (double)sc.info.spacing[0],
                (double)sc.info.spacing[1], (double)sc.info.spacing[2], sc.info.min_value,
                sc.info.max_value);
        fprintf(f, "\"crop\":");
        if (s.have_crop)
            fprintf(f, "[[%u,%u],[%u,%u],[%u,%u]],", s.crop[0][0], s.crop[0][1], s.crop[1][0],
                    s.crop[1][1], s.crop[2][0], s.crop[2][1]);
        else
            fprintf(f, "null,");
        fprintf(f, "\"wavelet\":\"%s\",\"mode\":\"%s\",\"error_bound\":%g,\"rule\":\"%s\","
                   "\"guard\":%s,\"skip_empty\":%s,\"skip_every_gap\":%s,\"step\":%g,\"size\":[%u,%u],"
                   "\"view\":[%g,%g],\"zoom\":%g,\"perspective\":%g,\"tf\":",
                scene_wavelet_name(s.wavelet), sc.built_uniform ? "uniform" : "adaptive",
                (double)s.error_bound, s.rule == WCAST_RULE_FULL ? "full" : "footprint",
                s.guard ? "true" : "false", s.skip_empty ? "true" : "false",
                s.skip_empty == 2 ? "true" : "false", (double)s.step,
                s.width, s.height, (double)s.azimuth, (double)s.elevation, (double)s.zoom,
                (double)s.fov);
        json_string(f, s.tf);
        fprintf(f, ",\"tf_range\":[%g,%g]", sc.tf_range[0], sc.tf_range[1]);
        fprintf(f, ",\"tf_points\":%u,\"shading\":%s,\"gradients\":%s,\"threads\":%u,"
                   "\"repeat\":%u,\"orbit\":%g},",
                sc.tf_count, s.shading ? "true" : "false", s.shading && s.gradients ? "true" : "false",
                s.threads ? s.threads : (uint32_t)(cores > 0 ? cores : 1), o.repeat,
                (double)o.orbit);
        fprintf(f, "\"rays\":%llu,\"rays_hit\":%llu,\"rays_terminated\":%llu,"
                   "\"grid_points\":%llu,\"samples\":%llu,\"skipped_empty\":%llu,"
                   "\"skipped_adaptive\":%llu,\"samples_per_level\":",
                (unsigned long long)first.rays, (unsigned long long)first.rays_hit,
                (unsigned long long)first.rays_terminated,
                (unsigned long long)first.grid_points, (unsigned long long)first.samples,
                (unsigned long long)first.skipped_empty,
                (unsigned long long)first.skipped_adaptive);
        json_u64_array(f, first.samples_per_level, WCAST_LEVEL_COUNT);
        fprintf(f, ",\"samples_fraction_of_grid\":%.6f,",
                first.grid_points ? (double)first.samples / (double)first.grid_points : 0.0);
        if (sc.index && wcast_index_get_info(sc.index, &ii, NULL) == WCAST_OK) {
            fprintf(f, "\"levels_histogram\":");
            json_u64_array(f, ii.histogram, WCAST_LEVEL_COUNT);
            fprintf(f, ",\"max_level\":%u,", ii.max_level);
        } else {
            fprintf(f, "\"levels_histogram\":null,\"max_level\":null,");
        }
        fprintf(f, "\"load_ms\":%.3f,\"analysis_ms\":%.3f,\"index_ms\":%.3f,"
                   "\"render_ms\":{\"median\":%.3f,\"min\":%.3f,\"frames\":%u}",
                sc.load_ms, sc.analysis ? sc.analysis_ms : 0.0, sc.index ? sc.index_ms : 0.0,
                median, minimum, o.repeat);
        fprintf(f, ",\"index_file\":");
        if (sc.index_file_action) {
            fprintf(f, "{\"path\":");
            json_string(f, s.index_path);
            fprintf(f, ",\"action\":\"%s\"}", sc.index_file_action);
        } else {
            fprintf(f, "null");
        }
        fprintf(f, ",\"frame_files\":");
        if (o.frames) {
            fputc('[', f);
            json_string(f, first_name);
            fputc(',', f);
            json_string(f, frame_file);
            fputc(']', f);
        } else {
            fprintf(f, "null");
        }
        if (o.levels) fprintf(f, ",\"levels_image_scale\":[0,%u]", level_scale);
        if (o.samples) fprintf(f, ",\"samples_image_max\":%u", samples_max);
        fprintf(f, "}\n");
        if (fflush(f) != 0 || ferror(f)) {
            fprintf(stderr, "wavecast-render: writing the stats failed\n");
            goto done;
        }
    }
    if (o.frames)
        fprintf(stderr, "wrote %u frame%s, %s .. %s (%g degrees apart)\n", o.repeat,
                o.repeat == 1 ? "" : "s", first_name, frame_file, (double)o.orbit);
    rc = 0;
done:
    /* a failure after diagnostics or frames were written takes them back */
    for (k = 0; k < 2; k++)
        if (written[k]) unlink(written[k]);
    for (k = 1; rc != 0 && k <= frames_written; k++)
        if (frame_name(o.pattern, k, frame_file, sizeof frame_file) == 0) unlink(frame_file);
    free(diag_rgb);
    free(scratch);
    free(rgba);
    free(samples);
    free(levels);
    free(times);
    scene_free(&sc);
    return rc;
}

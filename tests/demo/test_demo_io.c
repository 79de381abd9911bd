/*
 * test_demo_io.c -- proves the demo's file readers, TF parser and PNG
 * writer do what demo/volume_io.h, tf_io.h and png_io.h promise:
 *  - each fixture in fixtures/demo/ (raw by name and by hints, both byte
 *    orders, NRRD attached/detached/gzip/byte skip (also -1)/line skip/
 *    CRLF header/old "datafile" key, MetaImage with HeaderSize -1,
 *    MetaImage pair and compressed LOCAL, SLC with and without RLE) decodes
 *    to the values make_fixtures.py wrote, recomputed here from the same
 *    formulas, with the header's spacing;
 *  - the shared real datasets agree across formats: the nucleon NRRD pair
 *    equals the nucleon raw, the head MRI .mhd equals the headmr raw, and
 *    the interior [1..64]^3 of neghip.slc equals the neghip raw;
 *  - every bad fixture is rejected with a message that names the file and
 *    says what is wrong, and leaves the output untouched;
 *  - volumes that come through a FIFO or on standard input read exactly as
 *    their files do (the format told by content alone), and bad streams,
 *    terminals and FIFOs nobody writes to give a message, not a hang;
 *  - gzip files and gzip streams read as what they hold (the format from
 *    the name without .gz, or the content); cut or damaged ones are said so;
 *  - TF files parse, bad ones are rejected with file:line, presets are
 *    sorted and span the volume range;
 *  - the false-colour pictures follow their documented scale: level 0 and
 *    level J map to the ramp's ends, no-sample pixels are dark gray, the
 *    legend strip shows one block per level, the samples scale tops at the
 *    frame's maximum, differences are |a - b| x gain, clamped;
 *  - PNG write/read round-trips bytes exactly (gray, RGB, RGBA, padded
 *    stride) and a failed write leaves no file behind.
 * Run from the repository root (fixtures/demo/ and ../shared/data).
 */
#define _XOPEN_SOURCE 700 /* posix_openpt and POSIX 2008 */

#include "check.h"
#include "falsecolor.h"
#include "png_io.h"
#include "tf_io.h"
#include "volume_io.h"

#include <dirent.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#define FIX "fixtures/demo/"
#define NX 5
#define NY 4
#define NZ 3
#define NV (NX * NY * NZ)

static char msg[512];

static int read_ok(const char *path, const vio_hints *h, vio_volume *v)
{
    msg[0] = '\0';
    memset(v, 0, sizeof *v);
    if (vio_read(path, h, v, msg, sizeof msg) != 0) {
        CHECK(0, "%s should read: %s", path, msg);
        return 0;
    }
    return 1;
}

static void check_shape(const char *path, const vio_volume *v, uint32_t type, float sx,
                        float sy, float sz)
{
    CHECK(v->dims[0] == NX && v->dims[1] == NY && v->dims[2] == NZ, "%s: dims %ux%ux%u", path,
          v->dims[0], v->dims[1], v->dims[2]);
    CHECK(v->type == type, "%s: type %s", path, vio_type_name(v->type));
    CHECK(v->bytes == (size_t)NV * vio_type_size(type), "%s: %zu bytes", path, v->bytes);
    /* spacings are short decimals in the headers: float parsing is exact */
    CHECK(v->spacing[0] == sx && v->spacing[1] == sy && v->spacing[2] == sz,
          "%s: spacing %g %g %g", path, (double)v->spacing[0], (double)v->spacing[1],
          (double)v->spacing[2]);
}

static void check_u8(const char *path, const vio_hints *h, float sx, float sy, float sz)
{
    vio_volume v;
    int i, bad = 0;
    if (!read_ok(path, h, &v)) return;
    check_shape(path, &v, WCAST_SAMPLE_UINT8, sx, sy, sz);
    for (i = 0; i < NV && v.bytes == NV; i++)
        bad += ((const uint8_t *)v.data)[i] != (uint8_t)((7 * i + 3) % 256);
    CHECK(bad == 0, "%s: %d wrong voxels", path, bad);
    vio_free(&v);
}

static void check_u16(const char *path, const vio_hints *h, float sx, float sy, float sz)
{
    vio_volume v;
    int i, bad = 0;
    if (!read_ok(path, h, &v)) return;
    check_shape(path, &v, WCAST_SAMPLE_UINT16, sx, sy, sz);
    for (i = 0; i < NV && v.bytes == 2 * NV; i++)
        bad += ((const uint16_t *)v.data)[i] != (uint16_t)(1000 * i + 11);
    CHECK(bad == 0, "%s: %d wrong voxels", path, bad);
    vio_free(&v);
}

static void check_i16(const char *path, float sx, float sy, float sz)
{
    vio_volume v;
    int i, bad = 0;
    if (!read_ok(path, NULL, &v)) return;
    check_shape(path, &v, WCAST_SAMPLE_INT16, sx, sy, sz);
    for (i = 0; i < NV && v.bytes == 2 * NV; i++)
        bad += ((const int16_t *)v.data)[i] != (int16_t)(500 * i - 15000);
    CHECK(bad == 0, "%s: %d wrong voxels", path, bad);
    vio_free(&v);
}

static void check_f32(const char *path, float sx, float sy, float sz)
{
    vio_volume v;
    int i, bad = 0;
    if (!read_ok(path, NULL, &v)) return;
    check_shape(path, &v, WCAST_SAMPLE_FLOAT32, sx, sy, sz);
    /* 0.25*i - 3 is exact in float: compare exactly */
    for (i = 0; i < NV && v.bytes == 4 * NV; i++)
        bad += ((const float *)v.data)[i] != 0.25f * (float)i - 3.0f;
    CHECK(bad == 0, "%s: %d wrong voxels", path, bad);
    vio_free(&v);
}

/* The SLC fixtures hold slc_vals_5x4x3_uint8.raw. */
static void check_slc(const char *path)
{
    vio_volume v, ref;
    if (!read_ok(path, NULL, &v)) return;
    if (!read_ok(FIX "slc_vals_5x4x3_uint8.raw", NULL, &ref)) {
        vio_free(&v);
        return;
    }
    check_shape(path, &v, WCAST_SAMPLE_UINT8, 1.0f, 1.0f, 2.5f);
    CHECK(v.bytes == ref.bytes && memcmp(v.data, ref.data, ref.bytes) == 0,
          "%s differs from slc_vals", path);
    vio_free(&v);
    vio_free(&ref);
}

static void check_bad(const char *path, const vio_hints *h, const char *word)
{
    vio_volume v;
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    memset(&v, 0x5a, sizeof v);
    msg[0] = '\0';
    CHECK(vio_read(path, h, &v, msg, sizeof msg) != 0, "%s must be rejected", path);
    CHECK(strstr(msg, base) != NULL, "%s: message names the file: '%s'", path, msg);
    CHECK(strstr(msg, word) != NULL, "%s: message says '%s': '%s'", path, word, msg);
    {
        unsigned char pattern[sizeof v];
        memset(pattern, 0x5a, sizeof pattern);
        CHECK(memcmp(&v, pattern, sizeof v) == 0, "%s: output written on failure", path);
    }
    printf("  rejected %-28s %s\n", base, msg);
}

static int read_shared(const char *name, vio_volume *v)
{
    char buf[512];
    const char *p = check_shared_data(name, buf, sizeof buf);
    if (!p) {
        SKIP("../shared/data/%s not present", name);
        return 0;
    }
    return read_ok(p, NULL, v);
}

static void test_shared(void)
{
    vio_volume a, b;
    if (read_shared("nucleon_nrrd/nucleon.nrrd", &a)) {
        if (read_shared("nucleon_41x41x41_uint8.raw", &b)) {
            CHECK(a.dims[0] == 41 && a.dims[1] == 41 && a.dims[2] == 41, "nucleon dims");
            CHECK(a.bytes == b.bytes && memcmp(a.data, b.data, a.bytes) == 0,
                  "nucleon NRRD pair differs from nucleon raw");
            printf("  nucleon.nrrd == nucleon_41x41x41_uint8.raw (%zu bytes)\n", a.bytes);
            vio_free(&b);
        }
        vio_free(&a);
    }
    if (read_shared("headmr_mhd/HeadMRVolume.mhd", &a)) {
        if (read_shared("headmr_48x62x42_uint8.raw", &b)) {
            CHECK(a.dims[0] == 48 && a.dims[1] == 62 && a.dims[2] == 42, "headmr dims");
            CHECK(a.spacing[0] == 4.0f && a.spacing[1] == 4.0f && a.spacing[2] == 4.0f,
                  "headmr spacing from ElementSpacing");
            CHECK(a.bytes == b.bytes && memcmp(a.data, b.data, a.bytes) == 0,
                  "HeadMRVolume.mhd differs from headmr raw");
            printf("  HeadMRVolume.mhd == headmr_48x62x42_uint8.raw (%zu bytes)\n", a.bytes);
            vio_free(&b);
        }
        vio_free(&a);
    }
    if (read_shared("neghip.slc", &a)) {
        if (read_shared("neghip_64x64x64_uint8.raw", &b)) {
            size_t x, y, z, bad = 0, border_nonzero = 0;
            const uint8_t *s = a.data, *r = b.data;
            CHECK(a.dims[0] == 66 && a.dims[1] == 66 && a.dims[2] == 66, "neghip.slc dims");
            if (a.dims[0] == 66 && a.dims[1] == 66 && a.dims[2] == 66 && b.bytes == 262144) {
                for (z = 0; z < 66; z++)
                    for (y = 0; y < 66; y++)
                        for (x = 0; x < 66; x++) {
                            uint8_t sv = s[x + 66 * (y + 66 * z)];
                            if (x >= 1 && x <= 64 && y >= 1 && y <= 64 && z >= 1 && z <= 64)
                                bad += sv != r[(x - 1) + 64 * ((y - 1) + 64 * (z - 1))];
                            else
                                border_nonzero += sv != 0;
                        }
            }
            CHECK(bad == 0, "neghip.slc interior: %zu voxels differ from the raw", bad);
            CHECK(border_nonzero == 0, "neghip.slc border: %zu nonzero", border_nonzero);
            printf("  neghip.slc interior == neghip_64x64x64_uint8.raw, border all 0\n");
            vio_free(&b);
        }
        vio_free(&a);
    }
}

static void test_readers(void)
{
    vio_hints h;
    memset(&h, 0, sizeof h);
    check_u8(FIX "tiny_5x4x3_uint8.raw", NULL, 1, 1, 1);
    check_u16(FIX "tiny_5x4x3_uint16.raw", NULL, 1, 1, 1);
    check_f32(FIX "tiny_5x4x3_float32.raw", 1, 1, 1);
    h.dims[0] = NX; h.dims[1] = NY; h.dims[2] = NZ;
    h.type = WCAST_SAMPLE_UINT16;
    h.endian = VIO_ENDIAN_BIG;
    check_u16(FIX "tiny_big_uint16.raw", &h, 1, 1, 1);
    check_u16(FIX "attached_be.nrrd", NULL, 1, 2, 3);
    check_i16(FIX "attached_gzip.nrrd", 1, 2, 0.5f);
    check_u8(FIX "detached.nhdr", NULL, 0.5f, 0.5f, 2);
    check_f32(FIX "detached_skip.nhdr", 1, 1, 1);
    check_u8(FIX "detached_lineskip.nhdr", NULL, 1, 1, 1);
    check_f32(FIX "detached_skip_end.nhdr", 1, 1, 1);
    check_u8(FIX "crlf.nrrd", NULL, 1, 1, 1);
    check_f32(FIX "skip_end.mhd", 1, 1, 1);
    check_u16(FIX "tiny.mhd", NULL, 2, 2, 4);
    check_i16(FIX "tiny_zlib.mha", 1, 1, 1);
    check_slc(FIX "tiny_rle.slc");
    check_slc(FIX "tiny_plain.slc");
    printf("  read %d good fixtures\n", 16);
}

static void test_bad(void)
{
    vio_hints h;
    memset(&h, 0, sizeof h);
    check_bad(FIX "no_such_volume.nrrd", NULL, "cannot open");
    check_bad(FIX "bad_6x4x3_uint8.raw", NULL, "truncated");
    check_bad(FIX "tiny_big_uint16.raw", NULL, "without dims");
    h.dims[0] = 5; h.dims[1] = 4; h.dims[2] = 2;
    check_bad(FIX "tiny_5x4x3_uint8.raw", &h, "size mismatch");
    h.dims[0] = 40000; h.dims[1] = 4; h.dims[2] = 2;
    check_bad(FIX "tiny_5x4x3_uint8.raw", &h, "must be 1..32768");
    check_bad(FIX "bad_truncated.nrrd", NULL, "truncated");
    check_bad(FIX "bad_longer.nrrd", NULL, "size mismatch");
    check_bad(FIX "bad_encoding.nrrd", NULL, "unknown encoding");
    check_bad(FIX "bad_bzip2.nrrd", NULL, "not supported");
    check_bad(FIX "bad_dims_overflow.nrrd", NULL, "must be 1..32768");
    check_bad(FIX "bad_voxels_overflow.nrrd", NULL, "more than the limit");
    check_bad(FIX "bad_huge_number.nrrd", NULL, "too large");
    check_bad(FIX "bad_dimension.nrrd", NULL, "dimension must be 3");
    check_bad(FIX "bad_type.nrrd", NULL, "not supported");
    check_bad(FIX "bad_no_endian.nrrd", NULL, "endian");
    check_bad(FIX "bad_gzip_truncated.nrrd", NULL, "truncated");
    check_bad(FIX "bad_gzip_corrupt.nrrd", NULL, "corrupt");
    check_bad(FIX "bad_missing_data.nhdr", NULL, "cannot open");
    check_bad(FIX "bad_mismatch.nhdr", NULL, "truncated");
    check_bad(FIX "bad_no_blank.nrrd", NULL, "no blank line");
    check_bad(FIX "bad_mismatch.mhd", NULL, "size mismatch");
    check_bad(FIX "bad_type.mhd", NULL, "not supported");
    check_bad(FIX "bad_rle_overrun.slc", NULL, "past the end");
    check_bad(FIX "bad_rle_short.slc", NULL, "corrupt RLE");
    check_bad(FIX "bad_rle_early_end.slc", NULL, "fewer bytes");
    check_bad(FIX "bad_truncated.slc", NULL, "truncated");
    check_bad(FIX "bad_magic.slc", NULL, "not an SLC");
}

/* ---- volumes from streams ------------------------------------------------ */

/* Starts a child that writes `file` into `fifo` (opening it blocks until
 * the reader comes) and exits; like check_pipe_reader it runs cat and
 * gives up after 20 s. */
static pid_t pipe_writer(const char *file, const char *fifo)
{
    pid_t child;
    fflush(NULL);
    child = fork();
    if (child == 0) {
        int out;
        alarm(20);
        out = open(fifo, O_WRONLY);
        if (out < 0 || dup2(out, STDOUT_FILENO) < 0) _exit(1);
        execlp("cat", "cat", file, (char *)NULL);
        _exit(1);
    }
    return child;
}

static int writer_done(pid_t child)
{
    int status = 0;
    return child > 0 && waitpid(child, &status, 0) == child && WIFEXITED(status) &&
           WEXITSTATUS(status) == 0;
}

static char stream_dir[256];

/* Reads `file` through a FIFO named `name` (no extension: the content
 * must tell the format). Returns vio_read's result; msg holds its message. */
static int read_fifo(const char *file, const char *name, const vio_hints *h, vio_volume *v)
{
    char fifo[512];
    pid_t child;
    int rc;
    snprintf(fifo, sizeof fifo, "%s/%s", stream_dir, name);
    unlink(fifo);
    if (mkfifo(fifo, 0600) != 0) {
        CHECK(0, "mkfifo %s failed", fifo);
        return -1;
    }
    child = pipe_writer(file, fifo);
    msg[0] = '\0';
    memset(v, 0, sizeof *v);
    rc = vio_read(fifo, h, v, msg, sizeof msg);
    CHECK(writer_done(child), "%s: the writer of %s did not finish", fifo, file);
    unlink(fifo);
    return rc;
}

/* The same volume through a FIFO as from the file itself. */
/* Whether two reads gave the same volume: format, shape, spacing, samples. */
static int same_volume(const vio_volume *a, const vio_volume *b)
{
    return strcmp(a->format, b->format) == 0 && memcmp(a->dims, b->dims, sizeof a->dims) == 0 &&
           a->type == b->type && memcmp(a->spacing, b->spacing, sizeof a->spacing) == 0 &&
           a->bytes == b->bytes && memcmp(a->data, b->data, a->bytes) == 0;
}

static void check_stream_same(const char *file, const vio_hints *h)
{
    vio_volume a, b;
    if (!read_ok(file, h, &a)) return;
    if (read_fifo(file, "stream", h, &b) != 0) {
        CHECK(0, "%s through a FIFO should read: %s", file, msg);
    } else {
        CHECK(same_volume(&a, &b), "%s: another volume through a FIFO (format %s, not %s)",
              file, b.format, a.format);
        vio_free(&b);
    }
    vio_free(&a);
}

static void check_stream_bad(const char *file, const vio_hints *h, const char *word)
{
    vio_volume v;
    CHECK(read_fifo(file, "stream", h, &v) != 0, "%s through a FIFO must be rejected", file);
    CHECK(strstr(msg, "stream") != NULL && strstr(msg, word) != NULL,
          "%s through a FIFO: message names the stream and says '%s': '%s'", file, word, msg);
    printf("  rejected %-28s %s\n", "FIFO", msg);
}

/* vio_read("-") with standard input coming from `file` through a pipe. */
static int read_stdin(const char *file, const vio_hints *h, vio_volume *v)
{
    int fds[2], saved = dup(STDIN_FILENO), rc;
    pid_t child;
    if (saved < 0 || pipe(fds) != 0) {
        CHECK(0, "pipe failed");
        return -1;
    }
    fflush(NULL);
    child = fork();
    if (child == 0) {
        alarm(20);
        close(fds[0]);
        if (dup2(fds[1], STDOUT_FILENO) < 0) _exit(1);
        execlp("cat", "cat", file, (char *)NULL);
        _exit(1);
    }
    close(fds[1]);
    dup2(fds[0], STDIN_FILENO);
    close(fds[0]);
    msg[0] = '\0';
    memset(v, 0, sizeof *v);
    rc = vio_read("-", h, v, msg, sizeof msg);
    dup2(saved, STDIN_FILENO);
    close(saved);
    CHECK(writer_done(child), "the writer of %s to standard input did not finish", file);
    return rc;
}

/* Writes file, gzip-compressed (cut to `keep` bytes unless 0, or with
 * one byte flipped at `flip` unless 0), to stream_dir/name. */
static int write_gz(const char *file, const char *name, size_t keep, size_t flip, char *out,
                    size_t out_size)
{
    FILE *f = fopen(file, "rb");
    unsigned char buf[4096];
    size_t n;
    gzFile gz;
    snprintf(out, out_size, "%s/%s", stream_dir, name);
    gz = gzopen(out, "wb");
    if (!f || !gz) {
        if (f) fclose(f);
        if (gz) gzclose(gz);
        CHECK(0, "cannot write %s", out);
        return -1;
    }
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) gzwrite(gz, buf, (unsigned)n);
    fclose(f);
    gzclose(gz);
    if (keep || flip) {
        FILE *g = fopen(out, "r+b");
        long size;
        if (!g) return -1;
        fseek(g, 0, SEEK_END);
        size = ftell(g);
        if (flip && (long)flip < size) {
            int c;
            fseek(g, (long)flip, SEEK_SET);
            c = fgetc(g);
            fseek(g, (long)flip, SEEK_SET);
            fputc(c ^ 0xff, g);
        }
        fclose(g);
        if (keep && (long)keep < size && truncate(out, (off_t)keep) != 0) return -1;
    }
    return 0;
}

/* A gzip-compressed copy of `file` reads as the file does: from its own
 * name with .gz, and through a FIFO (no name at all) unless its dims come
 * from the name. */
static void check_gzip_same(const char *file, const vio_hints *h, int dims_by_name)
{
    char gz[512];
    const char *base = strrchr(file, '/');
    char name[300];
    vio_volume a, b;
    snprintf(name, sizeof name, "%s.gz", base ? base + 1 : file);
    if (write_gz(file, name, 0, 0, gz, sizeof gz)) return;
    if (read_ok(file, h, &a)) {
        if (read_ok(gz, h, &b)) {
            CHECK(same_volume(&a, &b), "%s differs from %s", gz, file);
            vio_free(&b);
        }
        if (dims_by_name) {
            /* (no name through a FIFO: see check_stream_bad) */
        } else if (read_fifo(gz, "stream", h, &b) == 0) {
            CHECK(same_volume(&a, &b), "%s through a FIFO differs from %s", gz, file);
            vio_free(&b);
        } else {
            CHECK(0, "%s through a FIFO should read: %s", gz, msg);
        }
        vio_free(&a);
    }
    unlink(gz);
}

/* A gzip copy of file, cut or damaged as write_gz does, must be rejected
 * with `word` in the message. */
static void check_gzip_bad(const char *file, const char *name, size_t keep, size_t flip,
                           const char *word)
{
    char gz[512];
    vio_volume v;
    if (write_gz(file, name, keep, flip, gz, sizeof gz)) return;
    CHECK(vio_read(gz, NULL, &v, msg, sizeof msg) != 0 && strstr(msg, word) != NULL,
          "%s: message should say '%s': %s", name, word, msg);
    printf("  rejected %-28s %s\n", name, msg);
    unlink(gz);
}

static void test_gzip(void)
{
    vio_hints h;
    memset(&h, 0, sizeof h);
    check_gzip_same(FIX "attached_be.nrrd", NULL, 0);
    check_gzip_same(FIX "attached_gzip.nrrd", NULL, 0); /* gzip around gzip encoding */
    check_gzip_same(FIX "tiny_zlib.mha", NULL, 0);
    check_gzip_same(FIX "tiny_rle.slc", NULL, 0);
    check_gzip_same(FIX "tiny_5x4x3_uint8.raw", NULL, 1); /* dims from the name before .gz */
    check_gzip_same(FIX "tiny_5x4x3_float32.raw", NULL, 1);
    h.dims[0] = NX; h.dims[1] = NY; h.dims[2] = NZ;
    h.type = WCAST_SAMPLE_UINT16;
    h.endian = VIO_ENDIAN_BIG;
    check_gzip_same(FIX "tiny_big_uint16.raw", &h, 0);
    printf("  gzip files and gzip streams read as their content\n");
    /* a cut or damaged gzip file: said so; so is content shorter than
     * the name promises */
    check_gzip_bad(FIX "tiny_5x4x3_float32.raw", "cut_5x4x3_float32.raw.gz", 30, 0,
                   "truncated gzip data");
    check_gzip_bad(FIX "tiny_5x4x3_float32.raw", "bad_5x4x3_float32.raw.gz", 0, 20,
                   "corrupt gzip data");
    check_gzip_bad(FIX "tiny_5x4x3_uint8.raw", "tiny_6x4x3_uint8.raw.gz", 0, 0,
                   "truncated: the inflated data has 60 bytes");
    /* endless input stops one byte past what the raw volume needs: 16 MB
     * of zeros in 16 kB of gzip named as 4^3, and /dev/zero */
    {
        char bomb[512];
        static unsigned char zeros[65536];
        gzFile gz;
        int k;
        vio_hints h4;
        vio_volume v;
        snprintf(bomb, sizeof bomb, "%s/bomb_4x4x4_uint8.raw.gz", stream_dir);
        gz = gzopen(bomb, "wb9");
        CHECK(gz != NULL, "cannot write %s", bomb);
        if (gz) {
            for (k = 0; k < 256; k++) gzwrite(gz, zeros, sizeof zeros);
            gzclose(gz);
            CHECK(vio_read(bomb, NULL, &v, msg, sizeof msg) != 0 &&
                      strstr(msg, "the inflated data has more than the 64 bytes") != NULL,
                  "gzip bomb: %s", msg);
            printf("  rejected %-28s %s\n", "gzip bomb", msg);
            unlink(bomb);
        }
        memset(&h4, 0, sizeof h4);
        h4.dims[0] = h4.dims[1] = h4.dims[2] = 64;
        if (access("/dev/zero", R_OK) == 0) {
            CHECK(vio_read("/dev/zero", &h4, &v, msg, sizeof msg) != 0 &&
                      strstr(msg, "stream has more than the 262144 bytes") != NULL,
                  "/dev/zero: %s", msg);
            printf("  rejected %-28s %s\n", "/dev/zero", msg);
        }
    }
}

/* A header followed by an endless stream (a writer that never stops, like
 * `cat x.nhdr /dev/zero`): the copy stops one byte past the payload the
 * header gives, with a size mismatch, instead of filling the disk. Also for
 * a compressed payload (zlib's worst case for its size bounds the copy),
 * SLC (what its header's dims can take), and data that skips lines, which
 * needs all of it: the writer then stops after 8 MB, and that much is read. */
static pid_t endless_writer(const char *fifo, const char *header, size_t limit)
{
    pid_t child;
    fflush(NULL);
    child = fork();
    if (child == 0) {
        static char zeros[65536];
        size_t sent = 0;
        int out;
        alarm(20);
        signal(SIGPIPE, SIG_IGN); /* a write after the reader closed fails instead */
        out = open(fifo, O_WRONLY);
        if (out < 0 || write(out, header, strlen(header)) != (ssize_t)strlen(header)) _exit(1);
        while (limit == 0 || sent < limit) {
            if (write(out, zeros, sizeof zeros) != (ssize_t)sizeof zeros) _exit(0);
            sent += sizeof zeros;
        }
        _exit(0);
    }
    return child;
}

static void check_endless(const char *what, const char *header, size_t limit, const char *word)
{
    char fifo[512];
    pid_t child;
    int status = 0, rc;
    vio_volume v;
    snprintf(fifo, sizeof fifo, "%s/endless", stream_dir);
    unlink(fifo);
    if (mkfifo(fifo, 0600) != 0) {
        CHECK(0, "mkfifo %s failed", fifo);
        return;
    }
    child = endless_writer(fifo, header, limit);
    msg[0] = '\0';
    memset(&v, 0, sizeof v);
    rc = vio_read(fifo, NULL, &v, msg, sizeof msg);
    CHECK(rc != 0 && strstr(msg, word) != NULL, "%s: should say '%s': %s", what, word, msg);
    printf("  rejected %-28s %s\n", what, msg);
    if (rc == 0) vio_free(&v);
    /* (reading ended: the writer gets EPIPE, or has stopped at its limit) */
    CHECK(child > 0 && waitpid(child, &status, 0) == child && WIFEXITED(status) &&
              WEXITSTATUS(status) == 0,
          "%s: the writer did not end", what);
    unlink(fifo);
}

static void test_endless_streams(void)
{
    check_endless("NRRD + endless zeros",
                  "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n", 0,
                  "stream has more than the 64 data bytes after offset");
    check_endless("NRRD byte skip + endless",
                  "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 4 4\nendian: little\n"
                  "encoding: raw\nbyte skip: 10\n\n", 0,
                  "stream has more than the 128 data bytes after offset");
    check_endless("MetaImage + endless zeros",
                  "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
                  "ElementDataFile = LOCAL\n", 0,
                  "stream has more than the 64 data bytes after offset");
    /* zeros are no zlib stream: the copy ends, and inflating says so */
    check_endless("MetaImage zlib + endless",
                  "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
                  "CompressedData = True\nElementDataFile = LOCAL\n", 0,
                  "corrupt compressed data");
    /* 33 header bytes, no icon, 4 slices of 16 voxels (RLE: 2 * 16 + 64 each),
     * 4096 of trailing space */
    check_endless("SLC + endless zeros", "11111 4 4 4 8\n1 1 1\n0 0 0 0 0 0\nX", 0,
                  "stream holds more than the 4193 bytes an SLC volume");
    check_endless("SLC RLE + endless zeros", "11111 4 4 4 8\n1 1 1\n0 0 0 1 0 0\nX", 0,
                  "stream holds more than the 4513 bytes an SLC volume");
    check_endless("NRRD line skip + 8 MB",
                  "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"
                  "line skip: 1\n\n", 8u << 20, "truncated: fewer than 1 lines to skip");
}

typedef struct read_progress {
    int calls, in_order;
    float last;
} read_progress;

static void note_progress(void *user, float fraction)
{
    read_progress *p = user;
    p->in_order &= fraction >= p->last && fraction >= 0.0f && fraction <= 1.0f;
    p->last = fraction;
    p->calls++;
}

/* vio_hints.progress: a raw stream of known size reports up to exactly 1;
 * a gzip file (6 MB inflated, so several chunks) in order within 0..1. */
static void test_read_progress(void)
{
    static uint8_t data[6u << 20];
    char path[512], gz[512];
    vio_hints h;
    vio_volume v;
    read_progress p = {0, 1, 0.0f};
    size_t i;
    FILE *f;
    for (i = 0; i < sizeof data; i++) data[i] = (uint8_t)(i * 2654435761u >> 24);
    snprintf(path, sizeof path, "%s/prog_256x256x96_uint8.raw", stream_dir);
    f = fopen(path, "wb");
    if (!f || fwrite(data, 1, sizeof data, f) != sizeof data) {
        if (f) fclose(f);
        CHECK(0, "cannot write %s", path);
        return;
    }
    fclose(f);
    memset(&h, 0, sizeof h);
    h.dims[0] = 256; h.dims[1] = 256; h.dims[2] = 96;
    h.progress = note_progress;
    h.progress_user = &p;
    if (read_fifo(path, "stream", &h, &v) == 0) {
        CHECK(v.bytes == sizeof data && memcmp(v.data, data, sizeof data) == 0,
              "raw stream with progress: data");
        vio_free(&v);
    } else {
        CHECK(0, "raw stream with progress: %s", msg);
    }
    CHECK(p.calls > 10 && p.in_order && p.last == 1.0f,
          "raw stream progress: %d calls, in order %d, last %g", p.calls, p.in_order,
          (double)p.last);
    if (write_gz(path, "prog_256x256x96_uint8.raw.gz", 0, 0, gz, sizeof gz) == 0) {
        read_progress q = {0, 1, 0.0f};
        h.progress_user = &q;
        if (read_ok(gz, &h, &v)) vio_free(&v);
        CHECK(q.calls > 10 && q.in_order && q.last > 0.5f,
              "gzip progress: %d calls, in order %d, last %g", q.calls, q.in_order,
              (double)q.last);
        unlink(gz);
    }
    unlink(path);
    printf("  progress while copying a stream (%d calls) and inflating\n", p.calls);
}

static void test_streams(void)
{
    vio_hints h;
    vio_volume v, ref;
    char cwd[1024], fifo[512];
    memset(&h, 0, sizeof h);
    snprintf(stream_dir, sizeof stream_dir, "/tmp/wcast_streams.XXXXXX");
    if (!mkdtemp(stream_dir)) {
        CHECK(0, "mkdtemp failed");
        return;
    }
    /* A reader that blocks on a FIFO would hang the test: end it instead. */
    alarm(120);

    /* every format that fits in one file, by content alone */
    check_stream_same(FIX "attached_be.nrrd", NULL);
    check_stream_same(FIX "attached_gzip.nrrd", NULL);
    check_stream_same(FIX "crlf.nrrd", NULL);
    check_stream_same(FIX "tiny_zlib.mha", NULL);
    check_stream_same(FIX "tiny_rle.slc", NULL);
    check_stream_same(FIX "tiny_plain.slc", NULL);
    {
        char buf[512];
        const char *p = check_shared_data("neghip.slc", buf, sizeof buf);
        if (p) check_stream_same(p, NULL);
        else SKIP("../shared/data/neghip.slc not present");
    }
    h.dims[0] = NX; h.dims[1] = NY; h.dims[2] = NZ;
    check_stream_same(FIX "tiny_5x4x3_uint8.raw", &h);
    h.type = WCAST_SAMPLE_UINT16;
    h.endian = VIO_ENDIAN_BIG;
    check_stream_same(FIX "tiny_big_uint16.raw", &h);

    /* a detached header's data file is looked up from the current directory */
    if (getcwd(cwd, sizeof cwd) && chdir(FIX) == 0) {
        char abs_file[1400];
        snprintf(abs_file, sizeof abs_file, "%s/" FIX "detached.nhdr", cwd);
        if (read_fifo(abs_file, "stream", NULL, &v) == 0) {
            CHECK(v.dims[0] == NX && v.spacing[0] == 0.5f, "detached.nhdr via FIFO: shape");
            vio_free(&v);
        } else {
            CHECK(0, "detached.nhdr via FIFO from its directory: %s", msg);
        }
        CHECK(chdir(cwd) == 0, "chdir back");
    }
    CHECK(read_fifo(FIX "detached.nhdr", "stream", NULL, &v) != 0 &&
              strstr(msg, "tiny_5x4x3_uint8.raw): cannot open") != NULL,
          "detached.nhdr via FIFO elsewhere: names the data file it looked for: %s", msg);
    printf("  rejected %-28s %s\n", "FIFO detached", msg);

    /* standard input */
    memset(&h, 0, sizeof h);
    h.dims[0] = NX; h.dims[1] = NY; h.dims[2] = NZ;
    if (read_stdin(FIX "tiny_5x4x3_uint8.raw", &h, &v) == 0) {
        if (read_ok(FIX "tiny_5x4x3_uint8.raw", &h, &ref)) {
            CHECK(v.bytes == ref.bytes && memcmp(v.data, ref.data, v.bytes) == 0,
                  "standard input: data differ from the file");
            vio_free(&ref);
        }
        vio_free(&v);
    } else {
        CHECK(0, "standard input should read: %s", msg);
    }
    CHECK(read_stdin(FIX "attached_gzip.nrrd", NULL, &v) == 0 && strcmp(v.format, "nrrd") == 0,
          "gzip NRRD on standard input: %s", msg);
    vio_free(&v);
    h.dims[0] = NX + 1; /* the file holds 5x4x3 */
    CHECK(read_stdin(FIX "bad_6x4x3_uint8.raw", &h, &v) != 0 &&
              strstr(msg, "standard input: truncated: stream has") != NULL,
          "short standard input: %s", msg);
    printf("  rejected %-28s %s\n", "short stdin", msg);

    /* bad streams */
    check_stream_bad(FIX "tiny_5x4x3_uint8.raw", NULL, "without dims: give --dims");
    check_stream_bad(FIX "bad_6x4x3_uint8.raw", &h, "truncated");
    check_stream_bad(FIX "bad_gzip_truncated.nrrd", NULL, "truncated");

    /* a terminal is refused, not waited on */
    {
        int master = posix_openpt(O_RDWR | O_NOCTTY);
        const char *slave_name;
        if (master >= 0 && grantpt(master) == 0 && unlockpt(master) == 0 &&
            (slave_name = ptsname(master)) != NULL) {
            int slave = open(slave_name, O_RDWR | O_NOCTTY), saved = dup(STDIN_FILENO);
            CHECK(vio_read(slave_name, NULL, &v, msg, sizeof msg) != 0 &&
                      strstr(msg, "is a terminal") != NULL,
                  "a terminal as the volume: %s", msg);
            printf("  rejected %-28s %s\n", "terminal", msg);
            if (slave >= 0 && saved >= 0) {
                dup2(slave, STDIN_FILENO);
                CHECK(vio_read("-", NULL, &v, msg, sizeof msg) != 0 &&
                          strstr(msg, "standard input is a terminal") != NULL,
                      "- with a terminal on standard input: %s", msg);
                dup2(saved, STDIN_FILENO);
            }
            if (slave >= 0) close(slave);
            if (saved >= 0) close(saved);
        } else {
            SKIP("no pseudo-terminal here");
        }
        if (master >= 0) close(master);
    }

    /* vio_detect_format reads a regular file's magic, but not a FIFO's:
     * with no writer, opening it would block (and alarm would end us) */
    snprintf(fifo, sizeof fifo, "%s/waiting.nrrd", stream_dir);
    if (mkfifo(fifo, 0600) == 0) {
        CHECK(strcmp(vio_detect_format(fifo), "nrrd") == 0, "a FIFO is judged by its name");
        unlink(fifo);
    }
    snprintf(fifo, sizeof fifo, "%s/waiting", stream_dir);
    if (mkfifo(fifo, 0600) == 0) {
        CHECK(strcmp(vio_detect_format(fifo), "raw") == 0, "a FIFO without a name's hint");
        unlink(fifo);
    }
    test_gzip();
    test_endless_streams();
    test_read_progress();
    alarm(0);
    CHECK(rmdir(stream_dir) == 0, "%s left files behind", stream_dir);
}

static void test_tf(void)
{
    wcast_tf_point *p = NULL;
    uint32_t n = 0, i;
    static const char *const bad[][2] = {
        {FIX "bad_order.tf", ":3: value 50 does not increase"},
        {FIX "bad_range.tf", ":2: r g b a must be in [0, 1]"},
        {FIX "bad_count.tf", ":1: expected 5 numbers"},
        {FIX "bad_text.tf", ":1: unexpected text"},
        {FIX "bad_empty.tf", "no control points"},
        {FIX "bad_nan.tf", ":2: number 1 is not finite"},
        {FIX "no_such.tf", "cannot open"},
        {"rainbow", "neither a file nor a preset"},
    };
    static const char *const presets[] = {"gray", "potential", "ct"};
    CHECK(tf_load(FIX "good.tf", 0, 255, &p, &n, msg, sizeof msg) == 0, "good.tf: %s", msg);
    CHECK(n == 3, "good.tf has 3 points, got %u", n);
    if (n == 3) {
        CHECK(p[1].value == 100.0f && p[1].r == 1.0f && p[1].g == 0.5f && p[1].b == 0.0f &&
                  p[1].opacity == 0.25f,
              "good.tf point 2 (comment after it)");
        CHECK(p[2].value == 255.0f && p[2].opacity == 1.0f, "good.tf point 3");
    }
    free(p);
    for (i = 0; i < sizeof bad / sizeof *bad; i++) {
        p = NULL;
        msg[0] = '\0';
        CHECK(tf_load(bad[i][0], 0, 255, &p, &n, msg, sizeof msg) != 0, "%s must fail",
              bad[i][0]);
        CHECK(strstr(msg, bad[i][1]) != NULL, "%s: message '%s' lacks '%s'", bad[i][0], msg,
              bad[i][1]);
        CHECK(p == NULL, "%s: no points on failure", bad[i][0]);
        printf("  rejected %-28s %s\n", bad[i][0], msg);
    }
    for (i = 0; i < 3; i++) {
        uint32_t k;
        int sorted = 1;
        p = NULL;
        CHECK(tf_load(presets[i], -1000, 3000, &p, &n, msg, sizeof msg) == 0, "%s: %s",
              presets[i], msg);
        if (!p) continue;
        for (k = 1; k < n; k++) sorted &= p[k].value > p[k - 1].value;
        CHECK(sorted, "preset %s sorted", presets[i]);
        CHECK(p[0].value == -1000.0f && p[n - 1].value == 3000.0f,
              "preset %s spans the range: %g..%g", presets[i], (double)p[0].value,
              (double)p[n - 1].value);
        CHECK(p[0].opacity == 0.0f, "preset %s: lowest value transparent", presets[i]);
        free(p);
    }
}

/* Counts entries in dir whose name starts with prefix. */
static int count_prefix(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d) return -1;
    while ((e = readdir(d)) != NULL) n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return n;
}

/* Whether path holds a PNG of test_png's 7 x 5 RGBA image img. */
static int png_holds(const char *path, const uint8_t *img)
{
    uint8_t *back = NULL;
    uint32_t w = 0, h = 0;
    int same = demo_png_read(path, &back, &w, &h, msg, sizeof msg) == 0 && w == 7 && h == 5 &&
               memcmp(back, img, 7 * 5 * 4) == 0;
    free(back);
    return same;
}

/* Targets other than a plain path: through a symbolic link the file it
 * leads to is replaced and the link stays; a dangling link is refused; a
 * pipe is written to as a stream and stays a pipe (renaming a file over it,
 * as over /dev/stdout, would replace it). */
static void test_png_targets(const char *dir, const uint8_t *img)
{
    char target[600], link[600], fifo[600], copy[600];
    struct stat st;
    pid_t child;
    snprintf(target, sizeof target, "%s/target.png", dir);
    snprintf(link, sizeof link, "%s/link.png", dir);
    CHECK(demo_png_write(target, img, 7, 5, 28, 4, msg, sizeof msg) == 0, "write: %s", msg);
    CHECK(symlink("target.png", link) == 0, "symlink");
    {
        /* a different image through the link */
        uint8_t other[7 * 5 * 4];
        memset(other, 99, sizeof other);
        CHECK(demo_png_write(link, other, 7, 5, 28, 4, msg, sizeof msg) == 0, "via link: %s", msg);
        CHECK(lstat(link, &st) == 0 && S_ISLNK(st.st_mode), "the link is still a link");
        CHECK(!png_holds(target, img) && png_holds(target, other), "target rewritten");
        CHECK(demo_png_write(link, img, 7, 5, 28, 4, msg, sizeof msg) == 0, "via link: %s", msg);
        CHECK(png_holds(target, img), "the link's target holds the new image");
        CHECK(count_prefix(dir, "target.png.") == 0 && count_prefix(dir, "link.png.") == 0,
              "no temporaries beside the link or its target");
    }
    unlink(link);
    CHECK(symlink("missing.png", link) == 0, "symlink");
    msg[0] = '\0';
    CHECK(demo_png_write(link, img, 7, 5, 28, 4, msg, sizeof msg) != 0 &&
              strstr(msg, "symbolic link") != NULL, "dangling link refused: %s", msg);
    CHECK(demo_png_probe(link, msg, sizeof msg) != 0, "probe refuses the dangling link too");
    CHECK(lstat(link, &st) == 0 && S_ISLNK(st.st_mode) && access(link, F_OK) != 0,
          "the dangling link left as it was");
    unlink(link);
    unlink(target);
    /* a pipe: a child copies what comes through it into a file */
    snprintf(fifo, sizeof fifo, "%s/pipe.png", dir);
    snprintf(copy, sizeof copy, "%s/copy.png", dir);
    CHECK(mkfifo(fifo, 0600) == 0, "mkfifo");
    CHECK(demo_png_probe(fifo, msg, sizeof msg) == 0, "probe a pipe: %s", msg);
    child = check_pipe_reader(fifo, copy);
    CHECK(child > 0, "fork");
    if (child > 0) {
        int still_fifo, got;
        CHECK(demo_png_write(fifo, img, 7, 5, 28, 4, msg, sizeof msg) == 0, "into a pipe: %s",
              msg);
        got = check_pipe_reader_finish(child, fifo, &still_fifo);
        CHECK(still_fifo, "the pipe is still a pipe");
        CHECK(got, "the reader got the stream");
        CHECK(png_holds(copy, img), "the PNG came through the pipe whole");
        CHECK(count_prefix(dir, "pipe.png.") == 0, "no temporary beside the pipe");
    }
    unlink(fifo);
    unlink(copy);
    printf("  PNG through a symbolic link, onto a dangling one (refused), into a pipe\n");
}

static void test_png(void)
{
    char dir[] = "/tmp/wcast-png-XXXXXX", path[600];
    uint8_t img[7 * 5 * 4 + 5 * 3];
    int ch, i;
    if (!mkdtemp(dir)) {
        CHECK(0, "mkdtemp");
        return;
    }
    for (i = 0; i < (int)sizeof img; i++) img[i] = (uint8_t)(i * 37 + 11);
    for (ch = 1; ch <= 4; ch++) {
        uint8_t *back = NULL;
        uint32_t w = 0, h = 0, x, y;
        size_t stride = 7 * (size_t)ch + 3; /* padded rows */
        int bad = 0;
        if (ch == 2) continue;
        snprintf(path, sizeof path, "%s/img%d.png", dir, ch);
        CHECK(demo_png_write(path, img, 7, 5, stride, ch, msg, sizeof msg) == 0, "write: %s",
              msg);
        CHECK(demo_png_read(path, &back, &w, &h, msg, sizeof msg) == 0, "read: %s", msg);
        if (!back) continue;
        CHECK(w == 7 && h == 5, "size %ux%u", w, h);
        for (y = 0; y < 5; y++)
            for (x = 0; x < 7; x++) {
                const uint8_t *s = img + y * stride + x * (size_t)ch;
                const uint8_t *b = back + 4 * (y * 7 + x);
                if (ch == 1) bad += b[0] != s[0] || b[1] != s[0] || b[2] != s[0] || b[3] != 255;
                if (ch == 3) bad += b[0] != s[0] || b[1] != s[1] || b[2] != s[2] || b[3] != 255;
                if (ch == 4) bad += memcmp(b, s, 4) != 0;
            }
        CHECK(bad == 0, "%d channels: %d pixels changed in the round trip", ch, bad);
        free(back);
    }
    CHECK(count_prefix(dir, "img") == 3, "exactly the 3 PNGs, no temporaries left");
    /* failure: a directory that does not exist -> message, no file */
    snprintf(path, sizeof path, "%s/missing/out.png", dir);
    msg[0] = '\0';
    CHECK(demo_png_write(path, img, 7, 5, 28, 4, msg, sizeof msg) != 0, "unwritable path");
    CHECK(strstr(msg, "out.png") != NULL, "message names the file: %s", msg);
    CHECK(access(path, F_OK) != 0, "no output file after failure");
    printf("  unwritable PNG path: %s\n", msg);
    /* failure at the rename (the target is a directory): no temporary left */
    snprintf(path, sizeof path, "%s/adir", dir);
    CHECK(mkdir(path, 0755) == 0, "mkdir");
    msg[0] = '\0';
    CHECK(demo_png_write(path, img, 7, 5, 28, 4, msg, sizeof msg) != 0, "rename onto a dir");
    CHECK(count_prefix(dir, "adir") == 1, "temporary removed after a failed rename");
    CHECK(strstr(msg, "is a directory") != NULL, "says it is a directory: %s", msg);
    printf("  PNG onto a directory: %s\n", msg);
    rmdir(path);
    test_png_targets(dir, img);
    for (i = 1; i <= 4; i++) {
        if (i == 2) continue;
        snprintf(path, sizeof path, "%s/img%d.png", dir, i);
        unlink(path);
    }
    rmdir(dir);
}

static void test_falsecolor(void)
{
    /* 4x2 image: levels 0, 3, 6, none | 1.5, 6, 0, 6 with J = 6 */
    const float lv[8] = {0, 3, 6, 0, 1.5f, 6, 0, 6};
    const uint32_t sm[8] = {10, 20, 40, 0, 5, 80, 1, 40};
    uint8_t lo[3], hi[3], mid[3];
    uint32_t hh = 0, smax = 0, maxd = 0;
    uint8_t *img;
    uint8_t a[8] = {10, 200, 30, 255, 0, 0, 0, 255}, b[8] = {12, 100, 30, 0, 0, 0, 0, 0};
    falsecolor_ramp(0.0f, lo);
    falsecolor_ramp(1.0f, hi);
    falsecolor_ramp(0.5f, mid);
    CHECK(lo[0] == 13 && lo[1] == 13 && lo[2] == 89, "ramp(0) dark blue: %u %u %u", lo[0],
          lo[1], lo[2]);
    CHECK(hi[0] == 230 && hi[1] == 26 && hi[2] == 13, "ramp(1) red: %u %u %u", hi[0], hi[1],
          hi[2]);
    CHECK(mid[1] > mid[0] && mid[1] > mid[2], "ramp(0.5) green");
    img = falsecolor_levels(lv, sm, 4, 2, 6, &hh);
    CHECK(img != NULL && hh == 2 + falsecolor_legend_height(2), "levels: legend rows %u", hh);
    if (img) {
        CHECK(memcmp(img, lo, 3) == 0, "level 0 -> ramp start");
        CHECK(memcmp(img + 6, hi, 3) == 0, "level J -> ramp end");
        CHECK(memcmp(img + 3, mid, 3) == 0, "level J/2 -> ramp middle");
        CHECK(img[9] == 40 && img[10] == 40 && img[11] == 40, "no samples -> dark gray");
        /* legend row: 7 blocks over 4 pixels; first pixel is level 0 */
        CHECK(memcmp(img + 3 * 4 * (hh - 1), lo, 3) == 0, "legend starts at level 0");
        free(img);
    }
    img = falsecolor_samples(sm, 4, 2, &smax, &hh);
    CHECK(img != NULL && smax == 80, "samples max %u", smax);
    if (img) {
        CHECK(memcmp(img + 3 * 5, hi, 3) == 0, "max samples -> ramp end");
        CHECK(memcmp(img + 3 * 3, lo, 3) == 0, "0 samples -> ramp start");
        free(img);
    }
    img = falsecolor_difference(a, b, 2, 1, 3, &maxd);
    CHECK(img != NULL && maxd == 100, "difference max %u (alpha ignored)", maxd);
    if (img) {
        CHECK(img[0] == 6 && img[1] == 255 && img[2] == 0 && img[3] == 0,
              "difference x3 clamped: %u %u %u", img[0], img[1], img[2]);
        free(img);
    }
}

int main(void)
{
    test_readers();
    test_bad();
    test_shared();
    test_streams();
    test_tf();
    test_png();
    test_falsecolor();
    return check_summary("test_demo_io");
}

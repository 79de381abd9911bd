/*
 * volume_io.c -- raw, NRRD, MetaImage and VolVis SLC readers (see volume_io.h).
 *
 * Layout of the file: shared helpers (messages, numbers, files, inflate,
 * byte order), then one section per format, then vio_read.
 */
#define _POSIX_C_SOURCE 200809L

#include "volume_io.h"

#include "wavecast.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

/* ---- helpers ------------------------------------------------------------- */

#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
static int fail(char *msg, size_t msg_size, const char *fmt, ...)
{
    va_list ap;
    if (msg && msg_size) {
        va_start(ap, fmt);
        vsnprintf(msg, msg_size, fmt, ap);
        va_end(ap);
    }
    return -1;
}

const char *vio_type_name(uint32_t type)
{
    switch (type) {
    case WCAST_SAMPLE_UINT8: return "uint8";
    case WCAST_SAMPLE_INT16: return "int16";
    case WCAST_SAMPLE_UINT16: return "uint16";
    case WCAST_SAMPLE_FLOAT32: return "float32";
    default: return "?";
    }
}

size_t vio_type_size(uint32_t type)
{
    switch (type) {
    case WCAST_SAMPLE_UINT8: return 1;
    case WCAST_SAMPLE_INT16:
    case WCAST_SAMPLE_UINT16: return 2;
    case WCAST_SAMPLE_FLOAT32: return 4;
    default: return 0;
    }
}

uint32_t vio_parse_type(const char *name)
{
    if (strcmp(name, "uint8") == 0) return WCAST_SAMPLE_UINT8;
    if (strcmp(name, "int16") == 0) return WCAST_SAMPLE_INT16;
    if (strcmp(name, "uint16") == 0) return WCAST_SAMPLE_UINT16;
    if (strcmp(name, "float32") == 0) return WCAST_SAMPLE_FLOAT32;
    return 0;
}

int vio_check_dims(const char *what, const uint32_t dims[3], uint32_t type, size_t *bytes,
                   char *msg, size_t msg_size)
{
    uint64_t voxels = 1;
    size_t size = vio_type_size(type);
    int i;
    if (size == 0) return fail(msg, msg_size, "%s: unknown sample type", what);
    for (i = 0; i < 3; i++) {
        if (dims[i] < 1 || dims[i] > WCAST_MAX_DIM)
            return fail(msg, msg_size, "%s: dimension %u is %u, must be 1..%u", what, i,
                        dims[i], WCAST_MAX_DIM);
        voxels *= dims[i]; /* <= 2^45 after three factors of <= 2^15: no overflow */
    }
    if (voxels > WCAST_MAX_VOXELS)
        return fail(msg, msg_size, "%s: %ux%ux%u = %llu voxels, more than the limit %llu",
                    what, dims[0], dims[1], dims[2], (unsigned long long)voxels,
                    (unsigned long long)WCAST_MAX_VOXELS);
    if (voxels > SIZE_MAX / size)
        return fail(msg, msg_size, "%s: %llu voxels do not fit in memory on this machine",
                    what, (unsigned long long)voxels);
    *bytes = (size_t)voxels * size;
    return 0;
}

/* Parses an unsigned decimal at *p (after spaces/tabs) into *v <= max;
 * advances *p. Returns 0 on success, -1 if there is no number, -2 if it
 * is larger than max. */
static int parse_u64(const char **p, uint64_t max, uint64_t *v)
{
    const char *s = *p;
    uint64_t x = 0;
    int any = 0, big = 0;
    while (*s == ' ' || *s == '\t') s++;
    if (*s == '+') s++;
    while (*s >= '0' && *s <= '9') {
        unsigned d = (unsigned)(*s - '0');
        if (x > (UINT64_MAX - d) / 10) big = 1;
        else x = x * 10 + d;
        any = 1;
        s++;
    }
    if (!any) return -1;
    *p = s;
    if (big || x > max) return -2;
    *v = x;
    return 0;
}

/* Parses a signed integer in [lo, hi]. */
static int parse_i64(const char **p, int64_t lo, int64_t hi, int64_t *v)
{
    const char *s = *p;
    int neg = 0;
    uint64_t m;
    int r;
    while (*s == ' ' || *s == '\t') s++;
    if (*s == '-') {
        neg = 1;
        s++;
    }
    r = parse_u64(&s, (uint64_t)INT64_MAX, &m);
    if (r) return r;
    *p = s;
    if ((neg && -(int64_t)m < lo) || (!neg && (int64_t)m > hi)) return -2;
    *v = neg ? -(int64_t)m : (int64_t)m;
    return 0;
}

/* Parses a double (strtod, within the current token) at *p. */
static int parse_double(const char **p, double *v)
{
    char *end;
    const char *s = *p;
    while (*s == ' ' || *s == '\t') s++;
    errno = 0;
    *v = strtod(s, &end);
    if (end == s) return -1;
    *p = end;
    return 0;
}

static const char *skip_blank(const char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    return s;
}

/* Three dims "X Y Z" (separator: spaces) from s; nothing else may follow. */
static int parse_dims3(const char *file, const char *field, const char *s, uint32_t dims[3],
                       char *msg, size_t msg_size)
{
    int i, r;
    for (i = 0; i < 3; i++) {
        uint64_t v;
        r = parse_u64(&s, UINT32_MAX, &v);
        if (r == -2)
            return fail(msg, msg_size, "%s: %s: value %d is too large (limit %u per axis)",
                        file, field, i + 1, WCAST_MAX_DIM);
        if (r) return fail(msg, msg_size, "%s: %s: expected 3 sizes", file, field);
        dims[i] = (uint32_t)v;
    }
    if (*skip_blank(s))
        return fail(msg, msg_size, "%s: %s: expected exactly 3 sizes (a 3D volume)", file,
                    field);
    return 0;
}

static int parse_spacing3(const char *file, const char *field, const char *s, float sp[3],
                          int allow_nan, char *msg, size_t msg_size)
{
    int i;
    for (i = 0; i < 3; i++) {
        double v;
        s = skip_blank(s);
        if (allow_nan && strncmp(s, "nan", 3) == 0) {
            v = 1.0; /* NRRD: "nan" marks an axis without spacing */
            s += 3;
        } else if (parse_double(&s, &v)) {
            return fail(msg, msg_size, "%s: %s: expected 3 numbers", file, field);
        }
        if (!(v > 0.0) || !(v < 1e30))
            return fail(msg, msg_size, "%s: %s: spacing %g must be positive and finite",
                        file, field, v);
        sp[i] = (float)v;
    }
    if (*skip_blank(s))
        return fail(msg, msg_size, "%s: %s: expected exactly 3 numbers", file, field);
    return 0;
}

/* An open input file. A stream (pipe, terminal, character device, "-"
 * for standard input) is copied once into an anonymous temporary file, so
 * that the readers can learn its size, seek in it and read its start twice,
 * as they do with a regular file. */
/* Where a copy reads from: a stream, or gzip data through zlib. */
typedef struct spool_source {
    FILE *f;                   /* a stream (closed at the end unless it is stdin) */
    gzFile gz;                 /* or gzip data */
} spool_source;

typedef struct vio_input {
    const char *path;          /* as given, for messages */
    FILE *f;                   /* what the readers read: the file, or a copy */
    uint64_t size;             /* bytes in f (so far, while partial) */
    int stream;                /* 1: copied from a stream, has no directory */
    int gzip;                  /* 1: f holds the inflated content of a gzip file */
    /* A copy is made only as far as the reader needs (input_fill): a raw
     * volume of known size never copies more than one byte past it, so
     * /dev/zero, or a gzip bomb named like a raw volume, ends there. */
    int partial;               /* 1: `more` may still hold bytes for f */
    spool_source more;
    /* while copying: vio_hints.progress, and what tells the fraction done */
    void (*progress)(void *user, float fraction);
    void *progress_user;
    uint64_t gzip_bytes;       /* a gzip file's compressed size, or 0 */
    uint64_t expect;           /* the bytes f must end up with, or 0 */
} vio_input;

/* The most a stream or an inflated gzip file may hold: the largest float
 * volume, plus room for a header and for compressed data that came out
 * larger than its input, and never more than this machine's memory (the
 * samples must fit there in the end). */
static uint64_t spool_limit(void)
{
    uint64_t cap = (uint64_t)WCAST_MAX_VOXELS * 4u + (1u << 26);
#if defined(_SC_PHYS_PAGES) && defined(_SC_PAGESIZE)
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0 && (uint64_t)pages < cap / (uint64_t)page)
        cap = (uint64_t)pages * (uint64_t)page;
#endif
    if (cap > SIZE_MAX) cap = SIZE_MAX;
    return cap;
}

/* zlib's message without its "<fd:N>: " prefix. */
static const char *gz_message(gzFile gz, int *code)
{
    const char *m = gzerror(gz, code), *colon;
    if (*code == Z_ERRNO) return strerror(errno);
    if (m && strncmp(m, "<fd:", 4) == 0 && (colon = strstr(m, ": ")) != NULL) m = colon + 2;
    return m ? m : "zlib error";
}

static void close_source(spool_source *src)
{
    if (src->gz) gzclose(src->gz);
    if (src->f && src->f != stdin) fclose(src->f);
    src->gz = NULL;
    src->f = NULL;
}

/* Copies from in->more to the end of in->f until in->f holds `need` bytes
 * (UINT64_MAX: all) or the source ends. */
static int input_fill(vio_input *in, uint64_t need, char *msg, size_t msg_size)
{
    enum { CHUNK = 65536 };
    const char *what = in->gzip ? "gzip data" : "stream";
    const uint64_t limit = spool_limit();
    unsigned char *buf;
    int ended = 0;
    if (!in->partial || in->size >= need) return 0;
    buf = malloc(CHUNK);
    if (!buf) return fail(msg, msg_size, "%s: out of memory", in->path);
    if (fseeko(in->f, 0, SEEK_END) != 0) {
        free(buf);
        return fail(msg, msg_size, "%s: cannot copy the %s: %s", in->path, what,
                    strerror(errno));
    }
    while (in->size < need) {
        size_t n, want = need - in->size < CHUNK ? (size_t)(need - in->size) : CHUNK;
        if (in->more.gz) {
            int got = gzread(in->more.gz, buf, (unsigned)want), code;
            if (got < 0) {
                fail(msg, msg_size, "%s: corrupt gzip data (%s)", in->path,
                     gz_message(in->more.gz, &code));
                goto bad;
            }
            n = (size_t)got;
        } else {
            n = fread(buf, 1, want, in->more.f);
        }
        if (n == 0) {
            ended = 1;
            break;
        }
        in->size += n;
        if (in->size > limit) {
            fail(msg, msg_size,
                 "%s: the %s holds more than the largest volume this machine can hold "
                 "(%llu bytes)",
                 in->path, what, (unsigned long long)limit);
            goto bad;
        }
        if (fwrite(buf, 1, n, in->f) != n) {
            fail(msg, msg_size, "%s: cannot copy the %s to a temporary file: %s", in->path,
                 what, strerror(errno));
            goto bad;
        }
        if (in->progress) {
            double done = -1.0;
            if (in->more.gz && in->gzip_bytes)
                done = (double)gzoffset(in->more.gz) / (double)in->gzip_bytes;
            else if (in->expect)
                done = (double)in->size / (double)in->expect;
            if (done >= 0.0) in->progress(in->progress_user, done > 1.0 ? 1.0f : (float)done);
        }
    }
    if (ended && in->more.gz) {
        /* a gzip member cut short reads as its end; zlib says so here */
        int code;
        const char *why = gz_message(in->more.gz, &code);
        if (code != Z_OK) {
            fail(msg, msg_size, "%s: %s gzip data (%s)", in->path,
                 code == Z_BUF_ERROR ? "truncated" : "corrupt", why);
            goto bad;
        }
    } else if (ended && ferror(in->more.f)) {
        fail(msg, msg_size, "%s: read error", in->path);
        goto bad;
    }
    if (fflush(in->f) != 0) {
        fail(msg, msg_size, "%s: cannot copy the %s to a temporary file: %s", in->path, what,
             strerror(errno));
        goto bad;
    }
    free(buf);
    if (ended) {
        close_source(&in->more);
        in->partial = 0;
    }
    return 0;
bad:
    free(buf);
    return -1;
}

/* Starts a copy of `src` as in->f, an unlinked temporary file, with the
 * first VIO_MAX_HEADER bytes (all it takes to tell a format). Takes src. */
static int input_copy(vio_input *in, spool_source src, char *msg, size_t msg_size)
{
    FILE *to = tmpfile();
    if (!to) {
        int err = errno;
        close_source(&src);
        return fail(msg, msg_size, "%s: cannot make a temporary copy: %s", in->path,
                    strerror(err));
    }
    in->f = to;
    in->size = 0;
    in->more = src;
    in->partial = 1;
    return input_fill(in, VIO_MAX_HEADER, msg, msg_size);
}

static void close_input(vio_input *in)
{
    if (in->f) fclose(in->f);
    in->f = NULL;
    close_source(&in->more);
    in->partial = 0;
}

/* in->f holds gzip data (magic 1f 8b): from now on in is what that
 * inflates to. Concatenated members are read as one, like gunzip does. */
static int gunzip_input(vio_input *in, char *msg, size_t msg_size)
{
    spool_source src;
    int fd = -1;
    /* (all of a compressed stream first: zlib reads it from the copy) */
    if (input_fill(in, UINT64_MAX, msg, msg_size)) return -1;
    /* (zlib reads the descriptor, whose offset stdio's buffering moved;
     * input_fill flushed what it wrote) */
    if ((fd = dup(fileno(in->f))) < 0 || lseek(fd, 0, SEEK_SET) != 0) {
        int err = errno;
        if (fd >= 0) close(fd);
        return fail(msg, msg_size, "%s: cannot read the gzip data: %s", in->path,
                    strerror(err));
    }
    in->gzip_bytes = in->size; /* (what zlib's offsets count) */
    src.f = NULL;
    src.gz = gzdopen(fd, "rb");
    if (!src.gz) {
        close(fd);
        return fail(msg, msg_size, "%s: out of memory for zlib", in->path);
    }
    fclose(in->f); /* (the descriptor zlib holds keeps the data) */
    in->f = NULL;
    in->gzip = 1;
    return input_copy(in, src, msg, msg_size);
}

/* Opens path ("-": standard input) into *in; a directory is refused. */
static int open_input(const char *path, vio_input *in, char *msg, size_t msg_size)
{
    struct stat st;
    spool_source src;
    FILE *f;
    memset(in, 0, sizeof *in);
    in->path = path;
    src.gz = NULL;
    if (strcmp(path, "-") == 0) {
        /* Waiting for someone to type a volume would look like a hang. */
        if (isatty(STDIN_FILENO))
            return fail(msg, msg_size, "-: standard input is a terminal; pipe a volume into it");
        in->path = "standard input";
        in->stream = 1;
        src.f = stdin;
        return input_copy(in, src, msg, msg_size);
    }
    f = fopen(path, "rb");
    if (!f) return fail(msg, msg_size, "%s: cannot open: %s", path, strerror(errno));
    if (fstat(fileno(f), &st) != 0) {
        int err = errno;
        fclose(f);
        return fail(msg, msg_size, "%s: cannot stat: %s", path, strerror(err));
    }
    if (S_ISDIR(st.st_mode)) {
        fclose(f);
        return fail(msg, msg_size, "%s: is a directory", path);
    }
    if (S_ISREG(st.st_mode)) {
        in->f = f;
        in->size = (uint64_t)st.st_size;
        return 0;
    }
    if (isatty(fileno(f))) {
        fclose(f);
        return fail(msg, msg_size, "%s: is a terminal, not a volume", path);
    }
    in->stream = 1;
    src.f = f;
    return input_copy(in, src, msg, msg_size);
}

/* Opens a header's detached data file; messages name both files, as
 * "HEADER (data file DATA): what is wrong". */
static int open_data_file(const char *header, const char *data_path, vio_input *data,
                          char *msg, size_t msg_size)
{
    char why[1024];
    size_t skip = strlen(data_path);
    if (open_input(data_path, data, why, sizeof why) == 0) return 0;
    /* open_input's messages start with "DATA: " */
    if (strncmp(why, data_path, skip) != 0) skip = 0;
    else if (strncmp(why + skip, ": ", 2) == 0) skip += 2;
    return fail(msg, msg_size, "%s (data file %s): %s", header, data_path, why + skip);
}

/* Where a header format's data is: *data is the detached file data_path
 * (opened here; the caller closes it) or, when that is NULL, in itself,
 * copied (when a stream) as far as the payload can reach: `bytes` samples'
 * bytes `skip` bytes after data_offset. Raw data is copied one byte past
 * them, so that an endless stream after a header (`cat x.nhdr /dev/zero`)
 * stops there with a size mismatch instead of filling the disk;
 * compressed data as far as zlib's worst case for that many bytes can
 * take; data found by its end (skip -1) or after skipped lines, all of it.
 * `where` names it for messages. */
static int open_payload(vio_input *in, const char *data_path, uint64_t data_offset, int64_t skip,
                        int compressed, size_t bytes, vio_input *data, char *where,
                        size_t where_size, char *msg, size_t msg_size)
{
    uint64_t need = UINT64_MAX, start = data_offset + (skip > 0 ? (uint64_t)skip : 0u);
    if (skip >= 0 && start >= data_offset) {
        /* (deflate's stored blocks add 5 bytes per 64 kB; a gzip or zlib
         * wrapper and its trailer, a few dozen) */
        uint64_t room = compressed ? (uint64_t)bytes + (uint64_t)bytes / 1024u + 65536u
                                   : (uint64_t)bytes + 1u;
        if (room <= UINT64_MAX - start) need = start + room;
    }
    if (!data_path) {
        snprintf(where, where_size, "%s", in->path);
        if (input_fill(in, need, msg, msg_size)) return -1;
        *data = *in;
    } else {
        snprintf(where, where_size, "%s (data file %s)", in->path, data_path);
        if (open_data_file(in->path, data_path, data, msg, msg_size)) return -1;
        if (input_fill(data, need, msg, msg_size)) return -1;
    }
    if (!compressed && need != UINT64_MAX && data->partial && data->size >= need)
        return fail(msg, msg_size,
                    "%s: size mismatch: the stream has more than the %zu data bytes after "
                    "offset %llu that the header needs",
                    where, bytes, (unsigned long long)start);
    return 0;
}

/* Reads up to VIO_MAX_HEADER bytes of the input's start, NUL-terminated;
 * *len gets the count read. */
static int read_head(const vio_input *in, char **head, size_t *len, char *msg,
                     size_t msg_size)
{
    char *buf = malloc(VIO_MAX_HEADER + 1);
    size_t n;
    if (!buf) return fail(msg, msg_size, "%s: out of memory", in->path);
    if (fseeko(in->f, 0, SEEK_SET) != 0) {
        free(buf);
        return fail(msg, msg_size, "%s: seek failed", in->path);
    }
    n = fread(buf, 1, VIO_MAX_HEADER, in->f);
    if (ferror(in->f)) {
        free(buf);
        return fail(msg, msg_size, "%s: read error", in->path);
    }
    buf[n] = '\0';
    *head = buf;
    *len = n;
    return 0;
}

static int seek_to(FILE *f, uint64_t offset)
{
    if (offset > (uint64_t)LLONG_MAX) return -1;
    return fseeko(f, (off_t)offset, SEEK_SET);
}

/* Reads exactly `bytes` raw bytes at `offset` of f (whose size is
 * file_size) into a new buffer. The data must end the file exactly. */
static int read_raw_exact(FILE *f, const char *path, uint64_t file_size, uint64_t offset,
                          size_t bytes, void **out, char *msg, size_t msg_size)
{
    void *buf;
    if (offset > file_size || file_size - offset < bytes)
        return fail(msg, msg_size,
                    "%s: truncated: %llu data bytes after offset %llu, the header needs %zu",
                    path, (unsigned long long)(offset > file_size ? 0 : file_size - offset),
                    (unsigned long long)offset, bytes);
    if (file_size - offset > bytes)
        return fail(msg, msg_size,
                    "%s: size mismatch: %llu data bytes after offset %llu, the header "
                    "needs %zu",
                    path, (unsigned long long)(file_size - offset), (unsigned long long)offset,
                    bytes);
    buf = malloc(bytes ? bytes : 1);
    if (!buf) return fail(msg, msg_size, "%s: out of memory for %zu bytes", path, bytes);
    if (seek_to(f, offset) != 0 || fread(buf, 1, bytes, f) != bytes) {
        free(buf);
        return fail(msg, msg_size, "%s: read error", path);
    }
    *out = buf;
    return 0;
}

/* Inflates a gzip or zlib stream starting at `offset` of f into exactly
 * `bytes` bytes. More or less data than that is an error. */
static int read_inflate(FILE *f, const char *path, uint64_t offset, size_t bytes, void **out,
                        char *msg, size_t msg_size)
{
    enum { CHUNK = 65536 };
    unsigned char *in, *buf;
    unsigned char extra[256];
    z_stream zs;
    size_t produced = 0;
    int ret = Z_OK, rc = -1;

    if (seek_to(f, offset) != 0) return fail(msg, msg_size, "%s: seek failed", path);
    in = malloc(CHUNK);
    buf = malloc(bytes ? bytes : 1);
    if (!in || !buf) {
        free(in);
        free(buf);
        return fail(msg, msg_size, "%s: out of memory for %zu bytes", path, bytes);
    }
    memset(&zs, 0, sizeof zs);
    if (inflateInit2(&zs, 15 + 32) != Z_OK) { /* 15 + 32: detect gzip or zlib */
        free(in);
        free(buf);
        return fail(msg, msg_size, "%s: zlib init failed", path);
    }
    for (;;) {
        if (zs.avail_in == 0) {
            size_t n = fread(in, 1, CHUNK, f);
            if (ferror(f)) {
                fail(msg, msg_size, "%s: read error", path);
                goto done;
            }
            if (n == 0) {
                fail(msg, msg_size,
                     "%s: truncated compressed data: got %zu of %zu bytes", path, produced,
                     bytes);
                goto done;
            }
            zs.next_in = in;
            zs.avail_in = (uInt)n;
        }
        if (produced < bytes) {
            size_t room = bytes - produced;
            zs.next_out = buf + produced;
            zs.avail_out = room > UINT_MAX ? UINT_MAX : (uInt)room;
        } else {
            /* Full: anything more the stream yields is a size mismatch. */
            zs.next_out = extra;
            zs.avail_out = sizeof extra;
        }
        {
            uInt before = zs.avail_out;
            ret = inflate(&zs, Z_NO_FLUSH);
            if (produced < bytes) produced += before - zs.avail_out;
            else if (before != zs.avail_out) {
                fail(msg, msg_size,
                     "%s: size mismatch: compressed data holds more than the %zu bytes the "
                     "header gives",
                     path, bytes);
                goto done;
            }
        }
        if (ret == Z_STREAM_END) break;
        if (ret != Z_OK && ret != Z_BUF_ERROR) {
            fail(msg, msg_size, "%s: corrupt compressed data (%s)", path,
                 zs.msg ? zs.msg : "zlib error");
            goto done;
        }
    }
    if (produced != bytes) {
        fail(msg, msg_size,
             "%s: size mismatch: compressed data holds %zu bytes, the header gives %zu",
             path, produced, bytes);
        goto done;
    }
    rc = 0;
done:
    inflateEnd(&zs);
    free(in);
    if (rc == 0) *out = buf;
    else free(buf);
    return rc;
}

/* The data of a header format (NRRD, MetaImage): `bytes` bytes starting
 * `skip` bytes after data_offset, or, when skip is -1, the last `bytes`
 * bytes of the file (raw data only: `no_tail_msg` says so otherwise); zlib
 * or gzip compressed when `compressed`. `where` names the data in messages. */
static int read_payload(FILE *f, const char *path, const char *where, uint64_t data_size,
                        uint64_t data_offset, int64_t skip, int compressed,
                        const char *no_tail_msg, size_t bytes, void **out, char *msg,
                        size_t msg_size)
{
    if (skip == -1) {
        if (compressed) return fail(msg, msg_size, "%s: %s", path, no_tail_msg);
        if (data_size < bytes)
            return fail(msg, msg_size, "%s: truncated: %llu bytes, the header needs %zu", where,
                        (unsigned long long)data_size, bytes);
        data_offset = data_size - bytes;
    } else {
        data_offset += (uint64_t)skip;
    }
    if (compressed) return read_inflate(f, where, data_offset, bytes, out, msg, msg_size);
    return read_raw_exact(f, where, data_size, data_offset, bytes, out, msg, msg_size);
}

static int host_is_little(void)
{
    const uint16_t one = 1;
    unsigned char c;
    memcpy(&c, &one, 1);
    return c == 1;
}

/* Brings multi-byte samples in file order `endian` to host order. */
static void to_host_order(void *data, size_t bytes, size_t sample_size, int endian)
{
    unsigned char *p = data;
    size_t i;
    int file_little = endian != VIO_ENDIAN_BIG;
    if (sample_size < 2 || file_little == host_is_little()) return;
    for (i = 0; i + sample_size <= bytes; i += sample_size) {
        unsigned char t;
        if (sample_size == 2) {
            t = p[i]; p[i] = p[i + 1]; p[i + 1] = t;
        } else {
            t = p[i]; p[i] = p[i + 3]; p[i + 3] = t;
            t = p[i + 1]; p[i + 1] = p[i + 2]; p[i + 2] = t;
        }
    }
}

/* The directory part of path joined with name (name absolute: as is). */
static char *join_dir(const char *path, const char *name)
{
    const char *slash = strrchr(path, '/');
    size_t dlen = slash ? (size_t)(slash - path) + 1 : 0;
    size_t nlen = strlen(name);
    char *s;
    if (name[0] == '/') dlen = 0;
    s = malloc(dlen + nlen + 1);
    if (!s) return NULL;
    memcpy(s, path, dlen);
    memcpy(s + dlen, name, nlen + 1);
    return s;
}

static int ieq(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b)) return 0;
    return *a == *b;
}

static const char *extension(const char *path)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    if (!dot || (slash && dot < slash)) return "";
    return dot + 1;
}

/* Splits the header text into lines in place: returns the next line (NUL
 * terminated, trailing \r and blanks removed) and advances *cursor, or
 * NULL at the end of text. */
static char *next_line(char **cursor, char *end)
{
    char *s = *cursor, *e, *t;
    if (s >= end) return NULL;
    e = memchr(s, '\n', (size_t)(end - s));
    if (!e) e = end;
    *cursor = e < end ? e + 1 : end;
    *e = '\0';
    t = e;
    while (t > s && (t[-1] == '\r' || t[-1] == ' ' || t[-1] == '\t')) *--t = '\0';
    return s;
}

/* ---- raw --------------------------------------------------------------- */

/* Finds "_XxYxZ_TYPE" in the file name (the last such pattern wins). */
static int dims_from_name(const char *path, uint32_t dims[3], uint32_t *type)
{
    const char *base = strrchr(path, '/');
    const char *s;
    int found = 0;
    base = base ? base + 1 : path;
    for (s = base; *s; s++) {
        const char *p = s + 1;
        uint64_t v[3];
        char tname[16];
        size_t n = 0;
        int i;
        if (*s != '_') continue;
        for (i = 0; i < 3; i++) {
            if (parse_u64(&p, UINT32_MAX, &v[i]) != 0) break;
            if (i < 2 && *p++ != 'x') break;
        }
        if (i < 3 || *p != '_') continue;
        p++;
        while (n + 1 < sizeof tname && (isalnum((unsigned char)p[n]))) {
            tname[n] = p[n];
            n++;
        }
        tname[n] = '\0';
        if (!vio_parse_type(tname)) continue;
        dims[0] = (uint32_t)v[0];
        dims[1] = (uint32_t)v[1];
        dims[2] = (uint32_t)v[2];
        *type = vio_parse_type(tname);
        found = 1;
    }
    return found;
}

static int read_raw(vio_input *in, const vio_hints *h, vio_volume *out, char *msg,
                    size_t msg_size)
{
    const char *path = in->path;
    uint32_t dims[3] = {0, 0, 0}, type = 0;
    size_t bytes;
    if (!in->stream) dims_from_name(path, dims, &type);
    if (h && h->dims[0]) memcpy(dims, h->dims, sizeof dims);
    if (h && h->type) type = h->type;
    if (!dims[0])
        return fail(msg, msg_size,
                    in->stream ? "%s: raw stream without dims: give --dims X,Y,Z"
                               : "%s: raw file without dims: give --dims X,Y,Z or name it like "
                                 "name_64x64x64_uint8.raw",
                    path);
    if (!type) type = WCAST_SAMPLE_UINT8; /* no type anywhere: bytes */
    if (vio_check_dims(path, dims, type, &bytes, msg, msg_size)) return -1;
    /* (a copy goes one byte past the size, enough to say it is too long) */
    in->expect = bytes;
    if (input_fill(in, (uint64_t)bytes + 1u, msg, msg_size)) return -1;
    if (in->size != bytes) {
        const char *what = in->gzip ? "the inflated data" : in->stream ? "stream" : "file";
        if (in->partial)
            return fail(msg, msg_size, "%s: size mismatch: %s has more than the %zu bytes "
                                       "%ux%ux%u %s needs",
                        path, what, bytes, dims[0], dims[1], dims[2], vio_type_name(type));
        return fail(msg, msg_size, "%s: %s: %s has %llu bytes, %ux%ux%u %s needs %zu", path,
                    in->size < bytes ? "truncated" : "size mismatch", what,
                    (unsigned long long)in->size, dims[0], dims[1], dims[2],
                    vio_type_name(type), bytes);
    }
    if (read_raw_exact(in->f, path, in->size, 0, bytes, &out->data, msg, msg_size)) return -1;
    to_host_order(out->data, bytes, vio_type_size(type), h ? h->endian : VIO_ENDIAN_UNSET);
    memcpy(out->dims, dims, sizeof dims);
    out->type = type;
    out->bytes = bytes;
    out->format = "raw";
    return 0;
}

/* ---- NRRD -------------------------------------------------------------- */

static uint32_t nrrd_type(const char *s)
{
    static const char *const u8[] = {"uchar", "unsigned char", "uint8", "uint8_t"};
    static const char *const i16[] = {"short", "short int", "signed short",
                                      "signed short int", "int16", "int16_t"};
    static const char *const u16[] = {"ushort", "unsigned short", "unsigned short int",
                                      "uint16", "uint16_t"};
    size_t i;
    for (i = 0; i < sizeof u8 / sizeof *u8; i++)
        if (strcmp(s, u8[i]) == 0) return WCAST_SAMPLE_UINT8;
    for (i = 0; i < sizeof i16 / sizeof *i16; i++)
        if (strcmp(s, i16[i]) == 0) return WCAST_SAMPLE_INT16;
    for (i = 0; i < sizeof u16 / sizeof *u16; i++)
        if (strcmp(s, u16[i]) == 0) return WCAST_SAMPLE_UINT16;
    if (strcmp(s, "float") == 0) return WCAST_SAMPLE_FLOAT32;
    return 0;
}

/* "(a,b,c) (d,e,f) (g,h,i)": spacing = length of each vector. */
static int nrrd_space_directions(const char *file, const char *s, float sp[3], char *msg,
                                 size_t msg_size)
{
    int axis, c;
    for (axis = 0; axis < 3; axis++) {
        double len2 = 0.0;
        s = skip_blank(s);
        if (strncmp(s, "none", 4) == 0)
            return fail(msg, msg_size, "%s: space directions: axis %d is 'none'", file, axis);
        if (*s++ != '(')
            return fail(msg, msg_size, "%s: space directions: expected '(' for axis %d",
                        file, axis);
        for (c = 0; c < 3; c++) {
            double v;
            if (parse_double(&s, &v) || !isfinite(v))
                return fail(msg, msg_size, "%s: space directions: bad number in axis %d",
                            file, axis);
            len2 += v * v;
            s = skip_blank(s);
            if (*s == ',' && c < 2) s++;
            else if (*s == ')' && c == 2) s++;
            else
                return fail(msg, msg_size,
                            "%s: space directions: axis %d must be (x,y,z) with 3 numbers",
                            file, axis);
        }
        if (!(len2 > 0.0) || !(len2 < 1e60))
            return fail(msg, msg_size, "%s: space directions: axis %d has zero length", file,
                        axis);
        sp[axis] = (float)sqrt(len2);
    }
    if (*skip_blank(s))
        return fail(msg, msg_size, "%s: space directions: expected 3 vectors (3D)", file);
    return 0;
}

/* Skips `lines` newline-terminated lines at offset of f; returns the new offset. */
static int skip_lines(FILE *f, uint64_t offset, uint64_t lines, uint64_t *new_offset)
{
    int c;
    uint64_t pos = offset;
    if (seek_to(f, offset) != 0) return -1;
    while (lines > 0) {
        c = fgetc(f);
        if (c == EOF) return -1;
        pos++;
        if (c == '\n') lines--;
    }
    *new_offset = pos;
    return 0;
}

static int read_nrrd(vio_input *in, vio_volume *out, char *msg, size_t msg_size)
{
    const char *path = in->path;
    char *head = NULL, *cursor, *end, *line;
    size_t head_len;
    uint64_t data_offset = 0, line_skip = 0;
    int64_t byte_skip = 0;
    int have_dim = 0, have_type = 0, have_sizes = 0, have_enc = 0, have_spacing = 0;
    int have_dirs = 0, have_endian = 0, have_skip = 0, have_lskip = 0, ended = 0;
    int gzip = 0, endian = VIO_ENDIAN_UNSET, line_no = 0;
    uint32_t dims[3] = {0, 0, 0}, type = 0;
    float spacing[3] = {1.0f, 1.0f, 1.0f};
    char *data_file = NULL, *data_path = NULL;
    char where[2 * 1024];
    size_t bytes;
    vio_input data;
    int rc = -1;

    memset(&data, 0, sizeof data);
    if (read_head(in, &head, &head_len, msg, msg_size)) return -1;
    end = head + head_len;
    cursor = head;
    line = next_line(&cursor, end);
    line_no = 1;
    if (!line || strncmp(line, "NRRD000", 7) != 0 || line[7] < '1' || line[7] > '5' ||
        line[8] != '\0') {
        fail(msg, msg_size, "%s: not a NRRD file (first line must be NRRD0001..NRRD0005)",
             path);
        goto done;
    }
    while ((line = next_line(&cursor, end)) != NULL) {
        char *colon, *key, *value;
        line_no++;
        if (line[0] == '\0') {
            ended = 1;
            break;
        }
        if (line[0] == '#') continue;
        if (strstr(line, ":=")) continue; /* key/value pairs: not ours to interpret */
        colon = strstr(line, ": ");
        if (!colon) {
            fail(msg, msg_size, "%s:%d: expected 'field: value'", path, line_no);
            goto done;
        }
        *colon = '\0';
        key = line;
        value = colon + 2;
        value = (char *)skip_blank(value);
#define ONCE(flag)                                                                   \
    do {                                                                             \
        if (flag) {                                                                  \
            fail(msg, msg_size, "%s:%d: field '%s' given twice", path, line_no, key); \
            goto done;                                                               \
        }                                                                            \
        flag = 1;                                                                    \
    } while (0)
        if (strcmp(key, "dimension") == 0) {
            uint64_t d;
            const char *p = value;
            ONCE(have_dim);
            if (parse_u64(&p, 16, &d) || *skip_blank(p) || d != 3) {
                fail(msg, msg_size, "%s:%d: dimension must be 3, is '%s'", path, line_no,
                     value);
                goto done;
            }
        } else if (strcmp(key, "type") == 0) {
            ONCE(have_type);
            type = nrrd_type(value);
            if (!type) {
                fail(msg, msg_size,
                     "%s:%d: type '%s' not supported (use uchar, short, ushort or float)",
                     path, line_no, value);
                goto done;
            }
        } else if (strcmp(key, "sizes") == 0) {
            ONCE(have_sizes);
            if (parse_dims3(path, "sizes", value, dims, msg, msg_size)) goto done;
        } else if (strcmp(key, "endian") == 0) {
            ONCE(have_endian);
            if (strcmp(value, "little") == 0) endian = VIO_ENDIAN_LITTLE;
            else if (strcmp(value, "big") == 0) endian = VIO_ENDIAN_BIG;
            else {
                fail(msg, msg_size, "%s:%d: endian must be little or big, is '%s'", path,
                     line_no, value);
                goto done;
            }
        } else if (strcmp(key, "encoding") == 0) {
            ONCE(have_enc);
            if (strcmp(value, "raw") == 0) gzip = 0;
            else if (strcmp(value, "gzip") == 0 || strcmp(value, "gz") == 0) gzip = 1;
            else if (strcmp(value, "ascii") == 0 || strcmp(value, "text") == 0 ||
                     strcmp(value, "txt") == 0 || strcmp(value, "hex") == 0 ||
                     strcmp(value, "bzip2") == 0 || strcmp(value, "bz2") == 0) {
                fail(msg, msg_size,
                     "%s:%d: encoding '%s' not supported (use raw or gzip)", path, line_no,
                     value);
                goto done;
            } else {
                fail(msg, msg_size, "%s:%d: unknown encoding '%s' (known: raw, gzip)", path,
                     line_no, value);
                goto done;
            }
        } else if (strcmp(key, "spacings") == 0) {
            ONCE(have_spacing);
            if (parse_spacing3(path, "spacings", value, spacing, 1, msg, msg_size))
                goto done;
        } else if (strcmp(key, "space directions") == 0) {
            ONCE(have_dirs);
            if (nrrd_space_directions(path, value, spacing, msg, msg_size)) goto done;
        } else if (strcmp(key, "data file") == 0 || strcmp(key, "datafile") == 0) {
            if (data_file) {
                fail(msg, msg_size, "%s:%d: field '%s' given twice", path, line_no, key);
                goto done;
            }
            if (strncmp(value, "LIST", 4) == 0 || strchr(value, ' ') || strchr(value, '%')) {
                fail(msg, msg_size,
                     "%s:%d: multi-file data ('%s') not supported: give one file", path,
                     line_no, value);
                goto done;
            }
            if (value[0] == '\0') {
                fail(msg, msg_size, "%s:%d: empty data file name", path, line_no);
                goto done;
            }
            data_file = value;
        } else if (strcmp(key, "byte skip") == 0 || strcmp(key, "byteskip") == 0) {
            const char *p = value;
            ONCE(have_skip);
            if (parse_i64(&p, -1, INT64_MAX, &byte_skip) || *skip_blank(p)) {
                fail(msg, msg_size, "%s:%d: byte skip must be an integer >= -1", path,
                     line_no);
                goto done;
            }
        } else if (strcmp(key, "line skip") == 0 || strcmp(key, "lineskip") == 0) {
            const char *p = value;
            ONCE(have_lskip);
            if (parse_u64(&p, UINT32_MAX, &line_skip) || *skip_blank(p)) {
                fail(msg, msg_size, "%s:%d: line skip must be an integer >= 0", path,
                     line_no);
                goto done;
            }
        }
        /* Other fields (content, kinds, space, origin, units, ...) do not
         * change the samples. */
#undef ONCE
    }
    if (!ended && !data_file) {
        if (head_len == VIO_MAX_HEADER)
            fail(msg, msg_size, "%s: header longer than %u bytes", path, VIO_MAX_HEADER);
        else
            fail(msg, msg_size,
                 "%s: header has no blank line before the data and no 'data file'", path);
        goto done;
    }
    if (!have_dim || !have_type || !have_sizes || !have_enc) {
        fail(msg, msg_size, "%s: missing required field '%s'", path,
             !have_dim ? "dimension" : !have_type ? "type" : !have_sizes ? "sizes"
                                                                          : "encoding");
        goto done;
    }
    if (vio_type_size(type) > 1 && !have_endian) {
        fail(msg, msg_size, "%s: missing field 'endian' (needed for %s samples)", path,
             vio_type_name(type));
        goto done;
    }
    if (vio_check_dims(path, dims, type, &bytes, msg, msg_size)) goto done;

    if (data_file) {
        data_path = join_dir(in->stream ? "" : path, data_file);
        if (!data_path) {
            fail(msg, msg_size, "%s: out of memory", path);
            goto done;
        }
        data_offset = 0;
    } else {
        data_offset = (uint64_t)(cursor - head);
    }
    if (open_payload(in, data_path, data_offset, line_skip ? -1 : byte_skip, gzip, bytes, &data,
                     where, sizeof where, msg, msg_size))
        goto done;
    if (line_skip && skip_lines(data.f, data_offset, line_skip, &data_offset)) {
        fail(msg, msg_size, "%s: truncated: fewer than %llu lines to skip",
             where, (unsigned long long)line_skip);
        goto done;
    }
    if (read_payload(data.f, path, where, data.size, data_offset, byte_skip, gzip,
                     "byte skip -1 is only allowed with raw encoding", bytes, &out->data, msg,
                     msg_size))
        goto done;
    to_host_order(out->data, bytes, vio_type_size(type), endian);
    memcpy(out->dims, dims, sizeof dims);
    memcpy(out->spacing, spacing, sizeof spacing);
    out->type = type;
    out->bytes = bytes;
    out->format = "nrrd";
    rc = 0;
done:
    if (data_path) close_input(&data);
    free(data_path);
    free(head);
    return rc;
}

/* ---- MetaImage ------------------------------------------------------------ */

static uint32_t meta_type(const char *s)
{
    if (strcmp(s, "MET_UCHAR") == 0) return WCAST_SAMPLE_UINT8;
    if (strcmp(s, "MET_SHORT") == 0) return WCAST_SAMPLE_INT16;
    if (strcmp(s, "MET_USHORT") == 0) return WCAST_SAMPLE_UINT16;
    if (strcmp(s, "MET_FLOAT") == 0) return WCAST_SAMPLE_FLOAT32;
    return 0;
}

static int meta_bool(const char *s, int *v)
{
    if (ieq(s, "True") || strcmp(s, "1") == 0) *v = 1;
    else if (ieq(s, "False") || strcmp(s, "0") == 0) *v = 0;
    else return -1;
    return 0;
}

static int read_meta(vio_input *in, vio_volume *out, char *msg, size_t msg_size)
{
    const char *path = in->path;
    char *head = NULL, *cursor, *end, *line, *data_file = NULL, *data_path = NULL;
    char where[2 * 1024];
    size_t head_len, bytes;
    uint64_t data_offset = 0;
    int64_t header_size = 0;
    int have_ndims = 0, have_dims = 0, have_type = 0, have_spacing = 0, have_size = 0;
    int msb = 0, compressed = 0, line_no = 0, local = 0;
    uint32_t dims[3] = {0, 0, 0}, type = 0;
    float spacing[3] = {1.0f, 1.0f, 1.0f}, elem_size[3] = {1.0f, 1.0f, 1.0f};
    vio_input data;
    int rc = -1;

    memset(&data, 0, sizeof data);
    if (read_head(in, &head, &head_len, msg, msg_size)) return -1;
    end = head + head_len;
    cursor = head;
    while ((line = next_line(&cursor, end)) != NULL) {
        char *eq, *key, *value, *t;
        line_no++;
        if (line[0] == '\0' || line[0] == '#') continue;
        eq = strchr(line, '=');
        if (!eq) {
            fail(msg, msg_size, "%s:%d: expected 'Key = Value'", path, line_no);
            goto done;
        }
        t = eq;
        while (t > line && (t[-1] == ' ' || t[-1] == '\t')) t--;
        *t = '\0';
        key = line;
        value = (char *)skip_blank(eq + 1);
        if (ieq(key, "NDims")) {
            uint64_t n;
            const char *p = value;
            have_ndims = 1;
            if (parse_u64(&p, 16, &n) || *skip_blank(p) || n != 3) {
                fail(msg, msg_size, "%s:%d: NDims must be 3, is '%s'", path, line_no, value);
                goto done;
            }
        } else if (ieq(key, "DimSize")) {
            have_dims = 1;
            if (parse_dims3(path, "DimSize", value, dims, msg, msg_size)) goto done;
        } else if (ieq(key, "ElementType")) {
            have_type = 1;
            type = meta_type(value);
            if (!type) {
                fail(msg, msg_size,
                     "%s:%d: ElementType '%s' not supported (MET_UCHAR, MET_SHORT, "
                     "MET_USHORT, MET_FLOAT)",
                     path, line_no, value);
                goto done;
            }
        } else if (ieq(key, "ElementSpacing")) {
            have_spacing = 1;
            if (parse_spacing3(path, "ElementSpacing", value, spacing, 0, msg, msg_size))
                goto done;
        } else if (ieq(key, "ElementSize")) {
            have_size = 1;
            if (parse_spacing3(path, "ElementSize", value, elem_size, 0, msg, msg_size))
                goto done;
        } else if (ieq(key, "ElementByteOrderMSB") || ieq(key, "BinaryDataByteOrderMSB")) {
            if (meta_bool(value, &msb)) {
                fail(msg, msg_size, "%s:%d: %s must be True or False", path, line_no, key);
                goto done;
            }
        } else if (ieq(key, "CompressedData")) {
            if (meta_bool(value, &compressed)) {
                fail(msg, msg_size, "%s:%d: CompressedData must be True or False", path,
                     line_no);
                goto done;
            }
        } else if (ieq(key, "BinaryData")) {
            int binary;
            if (meta_bool(value, &binary) || !binary) {
                fail(msg, msg_size, "%s:%d: only BinaryData = True is supported", path,
                     line_no);
                goto done;
            }
        } else if (ieq(key, "ElementNumberOfChannels")) {
            if (strcmp(value, "1") != 0) {
                fail(msg, msg_size, "%s:%d: only one channel per voxel is supported", path,
                     line_no);
                goto done;
            }
        } else if (ieq(key, "HeaderSize")) {
            const char *p = value;
            if (parse_i64(&p, -1, INT64_MAX, &header_size) || *skip_blank(p)) {
                fail(msg, msg_size, "%s:%d: HeaderSize must be an integer >= -1", path,
                     line_no);
                goto done;
            }
        } else if (ieq(key, "ElementDataFile")) {
            /* The last key: what follows is data (LOCAL) or nothing. */
            if (value[0] == '\0') {
                fail(msg, msg_size, "%s:%d: empty ElementDataFile", path, line_no);
                goto done;
            }
            if (ieq(value, "LOCAL")) local = 1;
            else if (strncmp(value, "LIST", 4) == 0 || strchr(value, '%')) {
                fail(msg, msg_size, "%s:%d: multi-file data ('%s') not supported", path,
                     line_no, value);
                goto done;
            } else data_file = value;
            break;
        }
        /* ObjectType, Offset, TransformMatrix, AnatomicalOrientation, ...
         * do not change the samples. */
    }
    if (!data_file && !local) {
        fail(msg, msg_size, "%s: no ElementDataFile (it must be the last key)", path);
        goto done;
    }
    if (!have_ndims || !have_dims || !have_type) {
        fail(msg, msg_size, "%s: missing key '%s'", path,
             !have_ndims ? "NDims" : !have_dims ? "DimSize" : "ElementType");
        goto done;
    }
    if (!have_spacing && have_size) memcpy(spacing, elem_size, sizeof spacing);
    if (vio_check_dims(path, dims, type, &bytes, msg, msg_size)) goto done;
    if (local) {
        data_offset = (uint64_t)(cursor - head);
    } else {
        data_path = join_dir(in->stream ? "" : path, data_file);
        if (!data_path) {
            fail(msg, msg_size, "%s: out of memory", path);
            goto done;
        }
    }
    if (open_payload(in, data_path, data_offset, header_size, compressed, bytes, &data, where,
                     sizeof where, msg, msg_size))
        goto done;
    if (read_payload(data.f, path, where, data.size, data_offset, header_size, compressed,
                     "HeaderSize -1 cannot be used with compressed data", bytes, &out->data,
                     msg, msg_size))
        goto done;
    to_host_order(out->data, bytes, vio_type_size(type),
                  msb ? VIO_ENDIAN_BIG : VIO_ENDIAN_LITTLE);
    memcpy(out->dims, dims, sizeof dims);
    memcpy(out->spacing, spacing, sizeof spacing);
    out->type = type;
    out->bytes = bytes;
    out->format = "metaimage";
    rc = 0;
done:
    if (data_path) close_input(&data);
    free(data_path);
    free(head);
    return rc;
}

/* ---- VolVis SLC ------------------------------------------------------------ */

typedef struct slc_cursor {
    const unsigned char *p, *end;
} slc_cursor;

static void slc_skip_space(slc_cursor *c)
{
    while (c->p < c->end && isspace(*c->p)) c->p++;
}

/* An ASCII token (up to 63 chars) into tok; 0 if there is none. */
static int slc_token(slc_cursor *c, char tok[64])
{
    size_t n = 0;
    slc_skip_space(c);
    while (c->p < c->end && !isspace(*c->p) && n < 63) tok[n++] = (char)*c->p++;
    tok[n] = '\0';
    return n > 0 && (c->p >= c->end || isspace(*c->p));
}

static int slc_uint(slc_cursor *c, uint64_t max, uint64_t *v)
{
    char tok[64];
    const char *p = tok;
    if (!slc_token(c, tok)) return -1;
    if (parse_u64(&p, max, v) || *p) return -1;
    return 0;
}

/* Decodes one RLE slice of `n` input bytes into exactly `plane` bytes. */
static int slc_rle(const unsigned char *in, size_t n, unsigned char *out, size_t plane,
                   const char **why)
{
    size_t i = 0, o = 0;
    while (i < n) {
        unsigned c = in[i++];
        size_t run = c & 0x7fu;
        if (run == 0) break;
        if (run > plane - o) {
            *why = "a run goes past the end of the slice";
            return -1;
        }
        if (c & 0x80u) {
            if (run > n - i) {
                *why = "a literal run goes past the slice's data";
                return -1;
            }
            memcpy(out + o, in + i, run);
            i += run;
        } else {
            if (i >= n) {
                *why = "a repeat run has no value byte";
                return -1;
            }
            memset(out + o, in[i++], run);
        }
        o += run;
    }
    if (o != plane) {
        *why = "the slice decodes to fewer bytes than x*y";
        return -1;
    }
    return 0;
}

/* The header up to the icon: magic, dims and bits into v[0..4], the voxel
 * sizes, then unit, source, modification, compression and the icon's size
 * into v[5..10]; c is left after the 'X' that starts the icon. */
static int slc_header(slc_cursor *c, const char *path, uint64_t v[11], float spacing[3],
                      char *msg, size_t msg_size)
{
    static const char *const names[] = {"magic", "x size", "y size", "z size",
                                        "bits per voxel"};
    char tok[64];
    int i;
    for (i = 0; i < 5; i++) {
        if (slc_uint(c, UINT32_MAX, &v[i])) {
            if (i == 0) return fail(msg, msg_size, "%s: not an SLC file (no magic number)", path);
            return fail(msg, msg_size, "%s: SLC header: bad or missing %s", path, names[i]);
        }
    }
    if (v[0] != 11111)
        return fail(msg, msg_size, "%s: not an SLC file (magic %llu, expected 11111)", path,
                    (unsigned long long)v[0]);
    if (v[4] != 8)
        return fail(msg, msg_size, "%s: SLC with %llu bits per voxel not supported (8 only)",
                    path, (unsigned long long)v[4]);
    for (i = 0; i < 3; i++) {
        double sp;
        const char *p = tok;
        if (!slc_token(c, tok) || parse_double(&p, &sp) || *p || !(sp > 0.0) || !(sp < 1e30))
            return fail(msg, msg_size, "%s: SLC header: bad voxel size %d", path, i);
        spacing[i] = (float)sp;
    }
    /* unit type, data source, data modification, compression, icon w, icon h */
    for (i = 5; i < 11; i++)
        if (slc_uint(c, UINT32_MAX, &v[i]))
            return fail(msg, msg_size, "%s: SLC header: truncated or bad number", path);
    if (v[8] > 1)
        return fail(msg, msg_size, "%s: SLC compression %llu unknown (0 = none, 1 = RLE)", path,
                    (unsigned long long)v[8]);
    slc_skip_space(c);
    if (c->p >= c->end || *c->p != 'X')
        return fail(msg, msg_size, "%s: SLC header: missing 'X' before the icon", path);
    c->p++;
    return 0;
}

/* How much of a stream an SLC file can take, from its header (in the first
 * VIO_MAX_HEADER bytes, which input_copy holds): the header, the icon, and
 * per slice its bytes, or with RLE a count and at most 2 bytes per voxel
 * (runs of one), then a little trailing space. A stream that holds more
 * is refused there, so an endless one stops (it used to be copied up to
 * the largest volume). 0: no bound (the header is bad; the full read says
 * why). */
static uint64_t slc_stream_bound(vio_input *in)
{
    unsigned char head[VIO_MAX_HEADER];
    size_t n;
    uint64_t v[11], plane, slices;
    float spacing[3];
    char ignored[8];
    slc_cursor c;
    int i;
    if (fseeko(in->f, 0, SEEK_SET) != 0) return 0;
    n = fread(head, 1, sizeof head, in->f);
    c.p = head;
    c.end = head + n;
    if (slc_header(&c, in->path, v, spacing, ignored, sizeof ignored)) return 0;
    for (i = 1; i <= 3; i++)
        if (v[i] < 1 || v[i] > WCAST_MAX_DIM) return 0;
    if (v[9] > 4096 || v[10] > 4096) return 0;
    plane = v[1] * v[2];
    slices = v[8] ? v[3] * (2u * plane + 64u) : v[3] * plane;
    return (uint64_t)(c.p - head) + 3u * v[9] * v[10] + slices + 4096u;
}

static int read_slc(vio_input *in, vio_volume *out, char *msg, size_t msg_size)
{
    const char *path = in->path;
    uint64_t file_size, v[12], bound = in->partial ? slc_stream_bound(in) : 0;
    unsigned char *file = NULL, *data = NULL;
    slc_cursor c;
    uint32_t dims[3];
    float spacing[3];
    size_t bytes, plane, z;
    int i, rc = -1;

    if (input_fill(in, bound ? bound + 1u : (uint64_t)WCAST_MAX_VOXELS + (1u << 26) + 1u, msg,
                   msg_size))
        return -1;
    if (bound && in->partial && in->size > bound)
        return fail(msg, msg_size,
                    "%s: size mismatch: the stream holds more than the %llu bytes an SLC "
                    "volume of this header can take",
                    path, (unsigned long long)bound);
    file_size = in->size;
    if (file_size > (uint64_t)WCAST_MAX_VOXELS + (1u << 26) || file_size > SIZE_MAX)
        return fail(msg, msg_size, "%s: file too large for an SLC volume", path);
    file = malloc((size_t)file_size + 1);
    if (!file) return fail(msg, msg_size, "%s: out of memory", path);
    if (fseeko(in->f, 0, SEEK_SET) != 0 ||
        fread(file, 1, (size_t)file_size, in->f) != (size_t)file_size) {
        free(file);
        return fail(msg, msg_size, "%s: read error", path);
    }
    c.p = file;
    c.end = file + file_size;
    if (slc_header(&c, path, v, spacing, msg, msg_size)) goto done;
    if (v[9] > 4096 || v[10] > 4096 ||
        (uint64_t)(c.end - c.p) < 3u * v[9] * v[10]) {
        fail(msg, msg_size, "%s: truncated: icon of %llux%llu does not fit", path,
             (unsigned long long)v[9], (unsigned long long)v[10]);
        goto done;
    }
    c.p += 3u * v[9] * v[10];
    for (i = 0; i < 3; i++) dims[i] = v[1 + i] > UINT32_MAX ? 0 : (uint32_t)v[1 + i];
    for (i = 0; i < 3; i++) {
        if (v[1 + i] > WCAST_MAX_DIM) {
            fail(msg, msg_size, "%s: dimension %d is %llu, must be 1..%u", path, i,
                 (unsigned long long)v[1 + i], WCAST_MAX_DIM);
            goto done;
        }
    }
    if (vio_check_dims(path, dims, WCAST_SAMPLE_UINT8, &bytes, msg, msg_size)) goto done;
    plane = (size_t)dims[0] * dims[1];
    data = malloc(bytes);
    if (!data) {
        fail(msg, msg_size, "%s: out of memory for %zu bytes", path, bytes);
        goto done;
    }
    for (z = 0; z < dims[2]; z++) {
        if (v[8] == 0) {
            if ((size_t)(c.end - c.p) < plane) {
                fail(msg, msg_size, "%s: truncated in slice %zu", path, z);
                goto done;
            }
            memcpy(data + z * plane, c.p, plane);
            c.p += plane;
        } else {
            uint64_t n;
            const char *why = "";
            if (slc_uint(&c, (uint64_t)(c.end - c.p), &n)) {
                fail(msg, msg_size,
                     "%s: truncated or bad byte count for slice %zu", path, z);
                goto done;
            }
            slc_skip_space(&c);
            if (c.p >= c.end || *c.p != 'X') {
                fail(msg, msg_size, "%s: slice %zu: missing 'X' after the byte count", path,
                     z);
                goto done;
            }
            c.p++;
            if ((uint64_t)(c.end - c.p) < n) {
                fail(msg, msg_size, "%s: truncated: slice %zu needs %llu bytes, %zu left",
                     path, z, (unsigned long long)n, (size_t)(c.end - c.p));
                goto done;
            }
            if (slc_rle(c.p, (size_t)n, data + z * plane, plane, &why)) {
                fail(msg, msg_size, "%s: corrupt RLE in slice %zu: %s", path, z, why);
                goto done;
            }
            c.p += n;
        }
    }
    slc_skip_space(&c);
    if (c.p != c.end) {
        fail(msg, msg_size, "%s: size mismatch: %zu bytes after the last slice", path,
             (size_t)(c.end - c.p));
        goto done;
    }
    out->data = data;
    data = NULL;
    memcpy(out->dims, dims, sizeof dims);
    memcpy(out->spacing, spacing, sizeof spacing);
    out->type = WCAST_SAMPLE_UINT8;
    out->bytes = bytes;
    out->format = "slc";
    rc = 0;
done:
    free(data);
    free(file);
    return rc;
}

/* ---- dispatch ---------------------------------------------------------------- */

/* A stream has no name to go by, so its content decides: a MetaImage
 * header starts with one of its keys and '=', an SLC file with its magic
 * number 11111. (Regular files keep to their extension, so a raw volume
 * whose bytes happen to read like that is still raw.) */
static const char *sniff_stream(const char *head, size_t n)
{
    static const char *const meta_keys[] = {"ObjectType", "NDims", "DimSize",
                                            "ElementType", "Comment"};
    size_t i = 0, k;
    while (i < n && isspace((unsigned char)head[i])) i++;
    if (n - i >= 6 && memcmp(head + i, "11111", 5) == 0 && isspace((unsigned char)head[i + 5]))
        return "slc";
    for (k = 0; k < sizeof meta_keys / sizeof meta_keys[0]; k++) {
        size_t len = strlen(meta_keys[k]), j = i + len;
        if (n - i < len || memcmp(head + i, meta_keys[k], len) != 0) continue;
        while (j < n && (head[j] == ' ' || head[j] == '\t')) j++;
        if (j < n && head[j] == '=') return "metaimage";
    }
    return "raw";
}

/* The reader for an input whose first n bytes are head. */
static const char *format_of(const char *path, const char *head, size_t n, int stream)
{
    const char *ext = extension(path);
    if (n >= 7 && memcmp(head, "NRRD000", 7) == 0) return "nrrd";
    if (ieq(ext, "nrrd") || ieq(ext, "nhdr")) return "nrrd";
    if (ieq(ext, "mhd") || ieq(ext, "mha")) return "metaimage";
    if (ieq(ext, "slc")) return "slc";
    return stream ? sniff_stream(head, n) : "raw";
}

const char *vio_detect_format(const char *path)
{
    struct stat st;
    char magic[8] = {0};
    size_t n = 0;
    /* Reading a stream here would take bytes that vio_read needs. */
    if (strcmp(path, "-") != 0 && stat(path, &st) == 0 && S_ISREG(st.st_mode)) {
        FILE *f = fopen(path, "rb");
        if (f) {
            n = fread(magic, 1, 7, f);
            fclose(f);
        }
    }
    return format_of(path, magic, n, 0);
}

/* The first bytes of in (up to size); -1 on a read error. */
static int peek(vio_input *in, char *head, size_t size, size_t *n)
{
    if (fseeko(in->f, 0, SEEK_SET) != 0) return -1;
    *n = fread(head, 1, size, in->f);
    return ferror(in->f) || fseeko(in->f, 0, SEEK_SET) != 0 ? -1 : 0;
}

int vio_read(const char *path, const vio_hints *hints, vio_volume *out, char *msg,
             size_t msg_size)
{
    const char *format;
    char head[64], *name = NULL;
    size_t n;
    vio_input in;
    int rc;
    vio_volume v;
    memset(&v, 0, sizeof v);
    v.spacing[0] = v.spacing[1] = v.spacing[2] = 1.0f;
    if (!path || !out) return fail(msg, msg_size, "no file given");
    if (open_input(path, &in, msg, msg_size)) return -1;
    if (hints) {
        in.progress = hints->progress;
        in.progress_user = hints->progress_user;
    }
    if (peek(&in, head, sizeof head, &n) == 0 && n >= 2 && (unsigned char)head[0] == 0x1f &&
        (unsigned char)head[1] == 0x8b) {
        /* gzip: the file inside decides, named without its ".gz" */
        size_t len = strlen(path);
        if (gunzip_input(&in, msg, msg_size)) {
            close_input(&in);
            return -1;
        }
        name = malloc(len + 1);
        if (!name) {
            close_input(&in);
            return fail(msg, msg_size, "%s: out of memory", path);
        }
        memcpy(name, path, len + 1);
        if (len > 3 && ieq(name + len - 3, ".gz")) name[len - 3] = '\0';
    }
    if (peek(&in, head, sizeof head, &n) != 0) {
        close_input(&in);
        free(name);
        return fail(msg, msg_size, "%s: read error", path);
    }
    format = format_of(name ? name : path, head, n, in.stream);
    free(name);
    if (strcmp(format, "nrrd") == 0) rc = read_nrrd(&in, &v, msg, msg_size);
    else if (strcmp(format, "metaimage") == 0) rc = read_meta(&in, &v, msg, msg_size);
    else if (strcmp(format, "slc") == 0) rc = read_slc(&in, &v, msg, msg_size);
    else rc = read_raw(&in, hints, &v, msg, msg_size);
    close_input(&in);
    if (rc == 0) *out = v;
    return rc;
}

void vio_free(vio_volume *v)
{
    if (!v) return;
    free(v->data);
    v->data = NULL;
    v->bytes = 0;
}

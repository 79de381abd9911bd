/*
 * volume_io.h -- volume file readers for the demo programs.
 *
 * Reads headerless raw, NRRD (attached or detached header, raw or gzip
 * encoding), MetaImage (.mhd/.mha) and VolVis .slc (uncompressed or RLE),
 * each also as a whole gzip file, from files, pipes or standard input,
 * into one malloc'ed buffer of native-endian samples, x fastest, as
 * wcast_volume_create wants them. Every input is treated as hostile:
 * headers are parsed within a fixed size, every size is checked against
 * the library's caps before anything is allocated, and the data must have
 * exactly the length the header promises.
 *
 * On failure the functions return -1 and write "FILE: what is wrong" into
 * msg; nothing is allocated then.
 */
#ifndef WAVECAST_DEMO_VOLUME_IO_H
#define WAVECAST_DEMO_VOLUME_IO_H

#include <stddef.h>
#include <stdint.h>

#define VIO_ENDIAN_UNSET  0
#define VIO_ENDIAN_LITTLE 1
#define VIO_ENDIAN_BIG    2

/* The longest header (NRRD, MetaImage, SLC text part) we accept. */
#define VIO_MAX_HEADER 65536u

/* What the command line says about a raw file (header formats ignore it;
 * the caller rejects such combinations). Zeroed = nothing given. */
typedef struct vio_hints {
    uint32_t dims[3];          /* all 0: take them from the file name */
    uint32_t type;             /* WCAST_SAMPLE_*, 0: from the file name */
    int endian;                /* VIO_ENDIAN_*, UNSET: little */
    /* NULL, or called while a stream is copied or gzip data inflated, with
     * the fraction done (0..1) where it is known: for a gzip file from its
     * compressed size, for a raw stream from the size it must have */
    void (*progress)(void *user, float fraction);
    void *progress_user;
} vio_hints;

typedef struct vio_volume {
    void *data;                /* malloc'ed, native endianness */
    size_t bytes;
    uint32_t dims[3];
    uint32_t type;             /* WCAST_SAMPLE_* */
    float spacing[3];          /* from the header, else 1,1,1 */
    const char *format;        /* "raw", "nrrd", "metaimage", "slc" (static) */
} vio_volume;

/* Reads `path`, choosing the reader by its first bytes ("NRRD000") or its
 * extension (.nrrd .nhdr .mhd .mha .slc); anything else is raw.
 * `path` may be "-" (standard input) or a pipe or other stream: it is
 * copied once into an unlinked temporary file, and with no extension to go
 * by, a MetaImage key or the SLC magic at its start picks those readers. A
 * raw stream needs hints->dims; a detached header's data file is looked up
 * from the current directory. A terminal is refused, not waited on.
 * A gzip file or stream (magic 1f 8b) is inflated the same way first and
 * then read by its name without ".gz" or its content. Copies go only as
 * far as the reader needs: one byte past a raw volume's size, at most the
 * machine's memory otherwise. */
int vio_read(const char *path, const vio_hints *hints, vio_volume *out, char *msg,
             size_t msg_size);

/* Which reader vio_read would use for `path` ("raw", "nrrd", ...); reads
 * at most a few bytes of a regular file, and none of a stream (they would
 * be lost to vio_read), which is judged by its name alone. Returns "raw"
 * when the file cannot be opened. */
const char *vio_detect_format(const char *path);

void vio_free(vio_volume *v);

/* "uint8" etc. for WCAST_SAMPLE_*, "?" otherwise. */
const char *vio_type_name(uint32_t type);
/* Bytes per sample, 0 for an unknown type. */
size_t vio_type_size(uint32_t type);
/* Parses "uint8|int16|uint16|float32"; returns 0 if unknown. */
uint32_t vio_parse_type(const char *name);

/* Checks dims against WCAST_MAX_DIM / WCAST_MAX_VOXELS and computes the
 * byte count; returns -1 (message naming `what`) if they do not fit. */
int vio_check_dims(const char *what, const uint32_t dims[3], uint32_t type, size_t *bytes,
                   char *msg, size_t msg_size);

#endif

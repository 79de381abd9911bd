/*
 * test_index_file.c -- proves wcast_index_save / wcast_index_load keep an
 * index exactly and refuse anything else with the documented status:
 *  - save then load gives back the same levels and fields, no temp file
 *    is left, saving over an existing file replaces it;
 *  - a file truncated at every length, any single flipped bit, a wrong
 *    magic, an unknown version, a header claiming level 16, trailing
 *    bytes: WCAST_ERR_FORMAT, nothing returned, nothing leaked;
 *  - an index of another volume (other dims, or same dims other data):
 *    WCAST_ERR_MISMATCH;
 *  - an unwritable path: WCAST_ERR_IO with the system's reason, and
 *    nothing left behind; a missing file or a directory: WCAST_ERR_IO;
 *  - through a symbolic link the file it leads to is replaced and the link
 *    stays; a dangling link is refused; a pipe is written as a stream and
 *    stays a pipe; a file planted at the temporary name is not followed.
 */
#include "check.h"
#include "internal.h"

#include <dirent.h>
#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static long live_blocks;
static void *count_alloc(void *user, size_t size) { (void)user; live_blocks++; return malloc(size); }
static void count_free(void *user, void *p) { (void)user; if (p) live_blocks--; free(p); }
static const wcast_allocator counting = {count_alloc, count_free, NULL};

static char dir[256];

static wcast_volume *make_volume(const uint32_t dims[3], uint32_t seed)
{
    size_t n = (size_t)dims[0] * dims[1] * dims[2], i;
    uint8_t *bytes = (uint8_t *)malloc(n);
    wcast_volume_desc vd;
    wcast_volume *v = NULL;
    for (i = 0; i < n; i++) {
        /* smooth ramps with a rough corner, so the index has several levels */
        size_t x = i % dims[0], y = i / dims[0] % dims[1];
        seed = seed * 1664525u + 1013904223u;
        bytes[i] = (uint8_t)(x * 3 + y * 2 + ((x < 4 && y < 4) ? (seed >> 26) : 0));
    }
    wcast_volume_desc_init(&vd);
    memcpy(vd.dims, dims, sizeof vd.dims);
    vd.samples = bytes;
    vd.allocator = &counting;
    CHECK(wcast_volume_create(&vd, &v, NULL) == WCAST_OK, "volume");
    free(bytes);
    return v;
}

static wcast_index *make_index(const wcast_volume *v, uint32_t wavelet, float e, uint32_t rule,
                               uint32_t guard, float step)
{
    wcast_analysis_options ao;
    wcast_index_options io;
    wcast_analysis *an = NULL;
    wcast_index *ix = NULL;
    wcast_analysis_options_init(&ao);
    ao.wavelet = wavelet;
    ao.allocator = &counting;
    CHECK(wcast_analysis_create(v, &ao, &an, NULL) == WCAST_OK, "analysis");
    wcast_index_options_init(&io);
    io.error_bound = e;
    io.rule = rule;
    io.guard = guard;
    io.guard_step_voxels = step;
    io.allocator = &counting;
    CHECK(wcast_index_create(an, &io, &ix, NULL) == WCAST_OK, "index");
    wcast_analysis_destroy(an);
    return ix;
}

static int same_index(const wcast_index *a, const wcast_index *b)
{
    return a && b && !memcmp(a->dims, b->dims, sizeof a->dims) && a->wavelet == b->wavelet &&
           a->rule == b->rule && a->guard == b->guard && a->max_level == b->max_level &&
           a->error_bound == b->error_bound && a->guard_step_voxels == b->guard_step_voxels &&
           a->volume_fingerprint == b->volume_fingerprint && a->packed_bytes == b->packed_bytes &&
           !memcmp(a->packed, b->packed, a->packed_bytes) &&
           !memcmp(a->histogram, b->histogram, sizeof a->histogram);
}

/* Entries of `dir` other than . and .. */
static int dir_entries(void)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d) return -1;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
    closedir(d);
    return n;
}

static unsigned char *read_all(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf;
    long n;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = (unsigned char *)malloc((size_t)n + 1);
    *size = fread(buf, 1, (size_t)n, f);
    fclose(f);
    return buf;
}

static void write_all(const char *path, const unsigned char *buf, size_t size)
{
    FILE *f = fopen(path, "wb");
    CHECK(f && fwrite(buf, 1, size, f) == size, "write %s", path);
    if (f) fclose(f);
}

/* Overwrites one byte of an existing file in place. */
static void patch_byte(const char *path, size_t at, unsigned char value)
{
    FILE *f = fopen(path, "r+b");
    CHECK(f && fseek(f, (long)at, SEEK_SET) == 0 && fputc(value, f) == value, "patch %s", path);
    if (f) fclose(f);
}

/* Loads path for vol and checks the status; no index and no leak on failure. */
static void expect_load(const wcast_volume *vol, const char *path, wcast_status want, const char *what,
                        const char *must_mention)
{
    wcast_index *ix = (wcast_index *)&live_blocks;
    wcast_error err;
    long live = live_blocks;
    wcast_status st;
    wcast_error_init(&err);
    st = wcast_index_load(vol, path, &counting, &ix, &err);
    if (want == WCAST_OK) {
        CHECK(st == WCAST_OK && ix != NULL && err.status == WCAST_OK, "%s: status %d (%s)", what,
              (int)st, err.message);
        if (st == WCAST_OK) wcast_index_destroy(ix);
        return;
    }
    CHECK(st == want && ix == NULL && live_blocks == live && err.status == want && err.message[0] &&
              (!must_mention || strstr(err.message, must_mention)),
          "%s: status %d, want %d (%s)", what, (int)st, (int)want, err.message);
}

/* Rewrites the header checksum after editing header bytes, so the edit
 * itself is what the loader sees. */
static void fix_header_checksum(unsigned char *buf)
{
    uint64_t h = wcast__fnv1a(WCAST__FNV_OFFSET, buf, 72);
    int i;
    for (i = 0; i < 8; i++) buf[72 + i] = (unsigned char)(h >> (8 * i));
}

static void test_round_trip(const wcast_volume *vol)
{
    static const struct { uint32_t wavelet, rule, guard; float e, step; } cases[] = {
        {WCAST_WAVELET_D4, WCAST_RULE_FULL, 1, 3.0f, 0.5f},
        {WCAST_WAVELET_BL33, WCAST_RULE_FOOTPRINT, 0, 7.5f, 0.25f},
        {WCAST_WAVELET_HAAR, WCAST_RULE_FULL, 1, 4.0f, 2.0f},
    };
    char path[512];
    size_t c;
    snprintf(path, sizeof path, "%s/round.idx", dir);
    for (c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        wcast_index *ix = make_index(vol, cases[c].wavelet, cases[c].e, cases[c].rule,
                                     cases[c].guard, cases[c].step);
        wcast_index *back = NULL;
        wcast_error err;
        wcast_error_init(&err);
        CHECK(wcast_index_save(ix, path, &err) == WCAST_OK, "save: %s", err.message);
        CHECK(dir_entries() == 1, "only the index file in the directory (%d entries)", dir_entries());
        CHECK(wcast_index_load(vol, path, &counting, &back, &err) == WCAST_OK, "load: %s", err.message);
        CHECK(same_index(ix, back), "case %zu: loaded index equals the saved one", c);
        CHECK(ix && ix->max_level > 0, "case %zu: the index is not trivial (max level %u)", c,
              ix ? (unsigned)ix->max_level : 0u);
        wcast_index_destroy(back);
        wcast_index_destroy(ix);
    }
    remove(path);
}

static void test_rejections(const wcast_volume *vol, const wcast_volume *other_data,
                            const wcast_volume *other_dims)
{
    char path[512], bad[512];
    wcast_index *ix = make_index(vol, WCAST_WAVELET_D4, 2.0f, WCAST_RULE_FULL, 1, 0.5f);
    unsigned char *buf, *copy;
    size_t size = 0, len, bit, flips_missed = 0;
    snprintf(path, sizeof path, "%s/good.idx", dir);
    snprintf(bad, sizeof bad, "%s/bad.idx", dir);
    CHECK(wcast_index_save(ix, path, NULL) == WCAST_OK, "save");
    buf = read_all(path, &size);
    CHECK(buf && size == 80 + ix->packed_bytes + 8, "file size %zu", size);
    if (!buf) return;
    copy = (unsigned char *)malloc(size + 16);
    expect_load(vol, path, WCAST_OK, "the good file", NULL);

    /* Truncated at every length. (Files are shrunk and patched in place,
     * not rewritten: replacing a file's contents makes some filesystems,
     * ext4 among them, flush it on close, which costs milliseconds each.) */
    write_all(bad, buf, size);
    for (len = size; len-- > 0;) {
        wcast_index *out = NULL;
        long live = live_blocks;
        CHECK(truncate(bad, (off_t)len) == 0, "truncate");
        CHECK(wcast_index_load(vol, bad, &counting, &out, NULL) == WCAST_ERR_FORMAT && !out &&
                  live_blocks == live,
              "truncated to %zu bytes", len);
    }
    /* every single bit flipped */
    write_all(bad, buf, size);
    for (bit = 0; bit < size * 8; bit++) {
        wcast_index *out = NULL;
        long live = live_blocks;
        int ok;
        patch_byte(bad, bit / 8, (unsigned char)(buf[bit / 8] ^ (1u << (bit % 8))));
        ok = wcast_index_load(vol, bad, &counting, &out, NULL) == WCAST_ERR_FORMAT && !out &&
             live_blocks == live;
        if (!ok) flips_missed++;
        wcast_index_destroy(out);
        patch_byte(bad, bit / 8, buf[bit / 8]);
    }
    CHECK(flips_missed == 0, "%zu of %zu bit flips not rejected as FORMAT", flips_missed, size * 8);
    expect_load(vol, bad, WCAST_OK, "the restored file", NULL);

    memcpy(copy, buf, size);
    memcpy(copy, "WCASTIDY", 8);
    write_all(bad, copy, size);
    expect_load(vol, bad, WCAST_ERR_FORMAT, "wrong magic", "magic");

    memcpy(copy, buf, size);
    copy[8] = 2;
    fix_header_checksum(copy);
    write_all(bad, copy, size);
    expect_load(vol, bad, WCAST_ERR_FORMAT, "version 2", "version 2");

    memcpy(copy, buf, size);
    copy[40] = 16; /* max_level */
    fix_header_checksum(copy);
    write_all(bad, copy, size);
    expect_load(vol, bad, WCAST_ERR_FORMAT, "max level 16", NULL);

    memcpy(copy, buf, size);
    copy[size] = 0;
    write_all(bad, copy, size + 1);
    expect_load(vol, bad, WCAST_ERR_FORMAT, "trailing byte", NULL);

    expect_load(other_data, path, WCAST_ERR_MISMATCH, "same dims, other data", "fingerprint");
    expect_load(other_dims, path, WCAST_ERR_MISMATCH, "other dims", NULL);

    snprintf(bad, sizeof bad, "%s/does-not-exist.idx", dir);
    expect_load(vol, bad, WCAST_ERR_IO, "missing file", "No such file");
    expect_load(vol, dir, WCAST_ERR_IO, "a directory", "directory");
    remove(bad);
    snprintf(bad, sizeof bad, "%s/bad.idx", dir);
    remove(bad);

    /* saving over an existing file replaces it */
    {
        wcast_index *other = make_index(vol, WCAST_WAVELET_HAAR, 9.0f, WCAST_RULE_FULL, 0, 0.5f);
        wcast_index *back = NULL;
        CHECK(wcast_index_save(other, path, NULL) == WCAST_OK, "save over");
        CHECK(wcast_index_load(vol, path, NULL, &back, NULL) == WCAST_OK && same_index(back, other),
              "the new index replaced the old");
        wcast_index_destroy(back);
        wcast_index_destroy(other);
    }
    remove(path);
    CHECK(dir_entries() == 0, "directory empty again (%d entries)", dir_entries());
    free(buf);
    free(copy);
    wcast_index_destroy(ix);
}

static void test_unwritable(const wcast_volume *vol)
{
    wcast_index *ix = make_index(vol, WCAST_WAVELET_D4, 1.0f, WCAST_RULE_FULL, 1, 0.5f);
    char path[512], sub[512];
    wcast_error err;
    wcast_error_init(&err);
    /* a directory that does not exist: fopen of the temp file fails */
    snprintf(path, sizeof path, "%s/no-such-dir/x.idx", dir);
    CHECK(wcast_index_save(ix, path, &err) == WCAST_ERR_IO && strstr(err.message, "No such file"),
          "missing directory: %s", err.message);
    CHECK(dir_entries() == 0, "nothing left behind (%d entries)", dir_entries());
    /* the target is a directory: refused, and no temp file left */
    snprintf(sub, sizeof sub, "%s/target", dir);
    CHECK(mkdir(sub, 0700) == 0, "mkdir");
    CHECK(wcast_index_save(ix, sub, &err) == WCAST_ERR_IO && strstr(err.message, "directory"),
          "target is a directory: %s", err.message);
    CHECK(dir_entries() == 1, "only the directory is left (%d entries)", dir_entries());
    rmdir(sub);
    CHECK(wcast_index_save(NULL, path, &err) == WCAST_ERR_NULL, "NULL index");
    CHECK(wcast_index_save(ix, NULL, &err) == WCAST_ERR_NULL, "NULL path");
    {
        wcast_index *out = NULL;
        CHECK(wcast_index_load(NULL, path, NULL, &out, &err) == WCAST_ERR_NULL && !out, "NULL volume");
        CHECK(wcast_index_load(vol, NULL, NULL, &out, &err) == WCAST_ERR_NULL && !out, "NULL path");
    }
    wcast_index_destroy(ix);
}

static int is_kind(const char *path, int link, int fifo)
{
    struct stat st;
    if (lstat(path, &st) != 0) return 0;
    return link ? S_ISLNK(st.st_mode) : fifo ? S_ISFIFO(st.st_mode) : S_ISREG(st.st_mode);
}

/* Paths that are not plain files (see the top of the file). */
static void test_targets(const wcast_volume *vol)
{
    wcast_index *ix = make_index(vol, WCAST_WAVELET_D4, 2.0f, WCAST_RULE_FULL, 1, 0.5f);
    wcast_index *other = make_index(vol, WCAST_WAVELET_HAAR, 9.0f, WCAST_RULE_FULL, 0, 0.5f);
    wcast_index *back = NULL;
    char target[512], link[512], fifo[512], copy[512], planted[600], bait[512];
    wcast_error err;
    pid_t child;
    wcast_error_init(&err);
    snprintf(target, sizeof target, "%s/real.idx", dir);
    snprintf(link, sizeof link, "%s/link.idx", dir);
    CHECK(wcast_index_save(other, target, NULL) == WCAST_OK, "save");
    CHECK(symlink("real.idx", link) == 0, "symlink");
    CHECK(wcast_index_save(ix, link, &err) == WCAST_OK, "save through a link: %s", err.message);
    CHECK(is_kind(link, 1, 0) && is_kind(target, 0, 0), "the link stays a link to the file");
    CHECK(wcast_index_load(vol, target, NULL, &back, NULL) == WCAST_OK && same_index(back, ix),
          "the link's target holds the new index");
    wcast_index_destroy(back);
    back = NULL;
    CHECK(dir_entries() == 2, "no temporary left (%d entries)", dir_entries());
    remove(link);
    remove(target);
    CHECK(symlink("missing.idx", link) == 0, "symlink");
    CHECK(wcast_index_save(ix, link, &err) == WCAST_ERR_IO && strstr(err.message, "symbolic link"),
          "dangling link refused: %s", err.message);
    CHECK(is_kind(link, 1, 0) && dir_entries() == 1, "the dangling link left alone");
    remove(link);

    /* a file planted at the first temporary name (here a link to bait) */
    snprintf(bait, sizeof bait, "%s/bait", dir);
    snprintf(planted, sizeof planted, "%s.tmp.%ld.0", target, (long)getpid());
    {
        FILE *b = fopen(bait, "w");
        CHECK(b && fputs("bait", b) >= 0 && fclose(b) == 0, "bait");
    }
    CHECK(symlink("bait", planted) == 0, "plant");
    CHECK(wcast_index_save(ix, target, &err) == WCAST_OK, "save beside a planted file: %s",
          err.message);
    {
        size_t size = 0;
        unsigned char *b = read_all(bait, &size);
        CHECK(b && size == 4 && memcmp(b, "bait", 4) == 0, "the planted link was not followed");
        free(b);
    }
    CHECK(is_kind(planted, 1, 0) && dir_entries() == 3, "the planted link left, no other file");
    remove(planted);
    remove(bait);
    remove(target);

    /* a pipe: a child copies what comes through into a file */
    snprintf(fifo, sizeof fifo, "%s/pipe.idx", dir);
    snprintf(copy, sizeof copy, "%s/copy.idx", dir);
    CHECK(mkfifo(fifo, 0600) == 0, "mkfifo");
    child = check_pipe_reader(fifo, copy);
    CHECK(child > 0, "fork");
    if (child > 0) {
        int still_fifo, got;
        CHECK(wcast_index_save(ix, fifo, &err) == WCAST_OK, "save into a pipe: %s", err.message);
        got = check_pipe_reader_finish(child, fifo, &still_fifo);
        CHECK(still_fifo, "the pipe is still a pipe");
        CHECK(got, "the reader got the stream");
        CHECK(wcast_index_load(vol, copy, NULL, &back, NULL) == WCAST_OK && same_index(back, ix),
              "the index came through the pipe whole");
        wcast_index_destroy(back);
    }
    remove(fifo);
    remove(copy);
    CHECK(dir_entries() == 0, "directory empty again (%d entries)", dir_entries());
    wcast_index_destroy(ix);
    wcast_index_destroy(other);
}

int main(void)
{
    static const uint32_t dims[3] = {13, 11, 9}, dims2[3] = {13, 11, 10};
    wcast_volume *vol, *other_data, *other_dims;
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/wcast-index-file-XXXXXX", tmp ? tmp : "/tmp");
    if (!mkdtemp(dir)) {
        CHECK(0, "mkdtemp %s", dir);
        return check_summary("test_index_file");
    }
    vol = make_volume(dims, 1);          /* 1287 voxels: an odd count */
    other_data = make_volume(dims, 2);
    other_dims = make_volume(dims2, 1);
    test_round_trip(vol);
    test_rejections(vol, other_data, other_dims);
    test_unwritable(vol);
    test_targets(vol);
    wcast_volume_destroy(vol);
    wcast_volume_destroy(other_data);
    wcast_volume_destroy(other_dims);
    CHECK(live_blocks == 0, "%ld blocks leaked", live_blocks);
    rmdir(dir);
    return check_summary("test_index_file");
}

/*
 * test_api.c -- the ABI basics and the volume object under bad input.
 *
 * Proves: the runtime version equals the header macros; every status has
 * its own static string; error detail is filled and cleared; volume
 * creation rejects NULLs, wrong struct sizes, zero/oversized dims, bad
 * spacing, unknown enums, NaN/Inf samples with the documented status and a
 * message, leaking nothing (a counting allocator sees every byte returned);
 * copy and borrow behave as named; an allocator that fails gives
 * WCAST_ERR_NO_MEMORY with nothing leaked.
 */
#include "check.h"
#include "internal.h"

#include <math.h>
#include <string.h>

static void test_version_and_status(void)
{
    int i, j;
    char buf[32];
    CHECK(wcast_version_number() == WCAST_VERSION_NUMBER, "runtime %u vs header %u",
          (unsigned)wcast_version_number(), (unsigned)WCAST_VERSION_NUMBER);
    snprintf(buf, sizeof buf, "%d.%d.%d", WCAST_VERSION_MAJOR, WCAST_VERSION_MINOR,
             WCAST_VERSION_PATCH);
    CHECK(strcmp(wcast_version_string(), buf) == 0, "%s vs %s", wcast_version_string(), buf);
    CHECK(strcmp(WCAST_VERSION_STRING, buf) == 0, "macro string %s", WCAST_VERSION_STRING);
    for (i = 0; i <= WCAST_ERR_THREAD; i++) {
        CHECK(wcast_status_string(i) != NULL && wcast_status_string(i)[0], "status %d", i);
        for (j = 0; j < i; j++)
            CHECK(strcmp(wcast_status_string(i), wcast_status_string(j)) != 0,
                  "statuses %d and %d share a string", i, j);
    }
    CHECK(strcmp(wcast_status_string(-5), "unknown status") == 0, "negative status");
    CHECK(strcmp(wcast_status_string(9999), "unknown status") == 0, "large status");
}

static wcast_status make(const wcast_volume_desc *d, wcast_volume **v, wcast_error *e)
{
    *v = (wcast_volume *)(uintptr_t)1; /* must be reset to NULL on failure */
    return wcast_volume_create(d, v, e);
}

static void expect_fail(const wcast_volume_desc *d, wcast_status want, const char *needle,
                        const char *what)
{
    wcast_error e;
    wcast_volume *v;
    wcast_status st;
    wcast_error_init(&e);
    st = make(d, &v, &e);
    CHECK(st == want, "%s: status %d (%s), want %d", what, st, e.message, want);
    CHECK(v == NULL, "%s: out not cleared", what);
    CHECK(e.status == want, "%s: err.status %d", what, e.status);
    CHECK(e.message[0] != '\0', "%s: empty message", what);
    if (needle) CHECK(strstr(e.message, needle) != NULL, "%s: message '%s' lacks '%s'", what,
                      e.message, needle);
    if (st == WCAST_OK) wcast_volume_destroy(v);
}

static void test_volume_bad_input(void)
{
    uint8_t bytes[64] = {0};
    float floats[8] = {0};
    wcast_volume_desc d;
    wcast_volume *v = NULL;
    wcast_allocator half = {check_count_alloc, NULL, NULL};

    CHECK(wcast_volume_create(NULL, &v, NULL) == WCAST_ERR_NULL, "NULL desc");
    wcast_volume_desc_init(&d);
    CHECK(wcast_volume_create(&d, NULL, NULL) == WCAST_ERR_NULL, "NULL out");
    d.dims[0] = d.dims[1] = d.dims[2] = 4;
    d.samples = bytes;

    d.struct_size = 12;
    expect_fail(&d, WCAST_ERR_STRUCT_SIZE, "struct_size", "small struct_size");
    d.struct_size = (uint32_t)sizeof d + 8;
    expect_fail(&d, WCAST_ERR_STRUCT_SIZE, "struct_size", "large struct_size");
    d.struct_size = (uint32_t)sizeof d;

    d.dims[1] = 0;
    expect_fail(&d, WCAST_ERR_INVALID, "zero", "zero dim");
    d.dims[1] = WCAST_MAX_DIM + 1;
    expect_fail(&d, WCAST_ERR_TOO_LARGE, "limit", "dim above cap");
    d.dims[0] = d.dims[1] = d.dims[2] = WCAST_MAX_DIM; /* 2^45 voxels */
    expect_fail(&d, WCAST_ERR_TOO_LARGE, "voxels", "voxel count above cap");
    d.dims[0] = d.dims[1] = d.dims[2] = 4;

    d.spacing[2] = 0.0f;
    expect_fail(&d, WCAST_ERR_INVALID, "spacing", "zero spacing");
    d.spacing[2] = -1.0f;
    expect_fail(&d, WCAST_ERR_INVALID, "spacing", "negative spacing");
    d.spacing[2] = (float)NAN;
    expect_fail(&d, WCAST_ERR_NOT_FINITE, "spacing", "NaN spacing");
    d.spacing[2] = (float)INFINITY;
    expect_fail(&d, WCAST_ERR_NOT_FINITE, "spacing", "infinite spacing");
    d.spacing[2] = 1.0f;

    d.sample_type = 77;
    expect_fail(&d, WCAST_ERR_INVALID, "sample type", "unknown type");
    d.sample_type = WCAST_SAMPLE_UINT8;
    d.ownership = 5;
    expect_fail(&d, WCAST_ERR_INVALID, "ownership", "bad ownership");
    d.ownership = WCAST_COPY;
    d.samples = NULL;
    expect_fail(&d, WCAST_ERR_NULL, "samples", "NULL samples");
    d.samples = bytes;
    d.allocator = &half;
    expect_fail(&d, WCAST_ERR_INVALID, "allocator", "half an allocator");
    d.allocator = NULL;

    d.sample_type = WCAST_SAMPLE_FLOAT32;
    d.dims[0] = d.dims[1] = d.dims[2] = 2;
    d.samples = floats;
    floats[5] = (float)NAN;
    expect_fail(&d, WCAST_ERR_NOT_FINITE, "(1, 0, 1)", "NaN sample names its voxel");
    floats[5] = (float)-INFINITY;
    expect_fail(&d, WCAST_ERR_NOT_FINITE, "NaN or infinity", "-Inf sample");
    floats[5] = 3.0f;
    CHECK(make(&d, &v, NULL) == WCAST_OK, "finite float volume");
    wcast_volume_destroy(v);
    wcast_volume_destroy(NULL); /* must be a no-op */
}

static void test_volume_info_copy_borrow(void)
{
    int16_t ct[3 * 2 * 5];
    wcast_volume_desc d;
    wcast_volume *copy = NULL, *borrow = NULL;
    wcast_volume_info info;
    wcast_error e;
    uint64_t fp_before;
    size_t i;
    for (i = 0; i < 30; i++) ct[i] = (int16_t)(-1000 + 97 * (int)i);
    wcast_volume_desc_init(&d);
    d.sample_type = WCAST_SAMPLE_INT16;
    d.dims[0] = 3;
    d.dims[1] = 2;
    d.dims[2] = 5;
    d.spacing[0] = 0.5f;
    d.spacing[2] = 2.5f;
    d.samples = ct;
    wcast_error_init(&e);
    CHECK(wcast_volume_create(&d, &copy, &e) == WCAST_OK, "copy: %s", e.message);
    CHECK(e.status == WCAST_OK && e.message[0] == '\0', "success clears err");
    d.ownership = WCAST_BORROW;
    CHECK(wcast_volume_create(&d, &borrow, &e) == WCAST_OK, "borrow: %s", e.message);
    if (!copy || !borrow) return;

    wcast_volume_info_init(&info);
    CHECK(wcast_volume_get_info(copy, &info, &e) == WCAST_OK, "info");
    CHECK(info.dims[0] == 3 && info.dims[1] == 2 && info.dims[2] == 5, "dims");
    CHECK(info.spacing[0] == 0.5f && info.spacing[1] == 1.0f && info.spacing[2] == 2.5f,
          "spacing");
    CHECK(info.min_value == -1000.0 && info.max_value == -1000.0 + 97 * 29, "range %g %g",
          info.min_value, info.max_value);
    CHECK(info.sample_type == WCAST_SAMPLE_INT16, "type");
    fp_before = info.fingerprint;
    CHECK(borrow->samples == (const void *)ct, "borrow points at the caller's samples");
    CHECK(copy->samples != (const void *)ct, "copy holds its own samples");
    ct[7] = 1234; /* the copy must not see this; a new volume must fingerprint differently */
    CHECK(((const int16_t *)copy->samples)[7] != 1234, "copy unaffected");
    {
        wcast_volume *other = NULL;
        d.ownership = WCAST_COPY;
        CHECK(wcast_volume_create(&d, &other, NULL) == WCAST_OK, "other");
        wcast_volume_info_init(&info);
        wcast_volume_get_info(other, &info, NULL);
        CHECK(info.fingerprint != fp_before, "fingerprint sees one changed sample");
        wcast_volume_destroy(other);
    }
    info.struct_size = 3;
    CHECK(wcast_volume_get_info(copy, &info, &e) == WCAST_ERR_STRUCT_SIZE, "info size");
    CHECK(wcast_volume_get_info(NULL, &info, &e) == WCAST_ERR_NULL, "info NULL volume");
    CHECK(wcast_volume_get_info(copy, NULL, &e) == WCAST_ERR_NULL, "info NULL info");
    wcast_volume_destroy(copy);
    wcast_volume_destroy(borrow);
}

static void test_allocator(void)
{
    uint8_t bytes[27];
    wcast_allocator a;
    struct check_counting c;
    wcast_volume_desc d;
    wcast_volume *v;
    long n;
    memset(bytes, 9, sizeof bytes);
    wcast_volume_desc_init(&d);
    d.dims[0] = d.dims[1] = d.dims[2] = 3;
    d.samples = bytes;
    d.allocator = &a;
    a.alloc = check_count_alloc;
    a.free = check_count_free;
    a.user = &c;
    /* Fail every allocation in turn until creation succeeds. */
    for (n = 1; n < 10; n++) {
        wcast_status st;
        memset(&c, 0, sizeof c);
        c.fail_at = n;
        v = NULL;
        st = wcast_volume_create(&d, &v, NULL);
        if (st == WCAST_OK) {
            CHECK(c.live > 0, "allocations went through the allocator");
            wcast_volume_destroy(v);
            CHECK(c.live == 0, "destroy frees all: %ld live", c.live);
            break;
        }
        CHECK(st == WCAST_ERR_NO_MEMORY, "failing allocation %ld: status %d", n, st);
        CHECK(v == NULL && c.live == 0, "failing allocation %ld leaked %ld", n, c.live);
    }
    CHECK(n < 10 && n >= 2, "creation needs 1..8 allocations, took %ld", n);
}

int main(void)
{
    wcast_error e;
    test_version_and_status();
    test_volume_bad_input();
    test_volume_info_copy_borrow();
    test_allocator();
    wcast_error_init(NULL); /* no-op */
    wcast_error_init(&e);
    CHECK(e.struct_size == sizeof e && e.status == 0 && e.message[0] == 0, "error init");
    CHECK(wcast__fail(&e, WCAST_ERR_IO, "x %d", 5) == WCAST_ERR_IO && !strcmp(e.message, "x 5"),
          "fail formats");
    e.struct_size = 1; /* an unknown size is never written */
    wcast__fail(&e, WCAST_ERR_NULL, "y");
    CHECK(!strcmp(e.message, "x 5"), "unknown err size left alone");
    return check_summary("test_api");
}

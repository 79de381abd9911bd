#define _POSIX_C_SOURCE 200809L
/*
 * common.c -- status strings, error detail, allocation, checked arithmetic:
 * the small services every other file of lib/ leans on.
 */
#include "internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

uint32_t wcast_version_number(void) { return WCAST_VERSION_NUMBER; }
const char *wcast_version_string(void) { return WCAST_VERSION_STRING; }

const char *wcast_status_string(wcast_status status)
{
    switch (status) {
    case WCAST_OK: return "success";
    case WCAST_ERR_NULL: return "a required pointer is NULL";
    case WCAST_ERR_INVALID: return "invalid argument";
    case WCAST_ERR_STRUCT_SIZE: return "unsupported struct_size (call the _init function)";
    case WCAST_ERR_OVERFLOW: return "size computation overflows";
    case WCAST_ERR_TOO_LARGE: return "larger than the documented limit";
    case WCAST_ERR_NOT_FINITE: return "NaN or infinity";
    case WCAST_ERR_NO_MEMORY: return "out of memory";
    case WCAST_ERR_CANCELLED: return "cancelled by the progress callback";
    case WCAST_ERR_IO: return "input/output error";
    case WCAST_ERR_FORMAT: return "file is truncated, corrupt or of another format";
    case WCAST_ERR_MISMATCH: return "objects or file do not belong together";
    case WCAST_ERR_THREAD: return "could not start a thread";
    default: return "unknown status";
    }
}

void wcast_error_init(wcast_error *err)
{
    if (!err) return;
    memset(err, 0, sizeof *err);
    err->struct_size = (uint32_t)sizeof *err;
}

static int error_usable(const wcast_error *err)
{
    return err && err->struct_size == (uint32_t)sizeof *err;
}

wcast_status wcast__fail(wcast_error *err, wcast_status status, const char *fmt, ...)
{
    if (error_usable(err)) {
        va_list ap;
        err->status = status;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    }
    return status;
}

wcast_status wcast__ok(wcast_error *err)
{
    if (error_usable(err)) {
        err->status = WCAST_OK;
        err->message[0] = '\0';
    }
    return WCAST_OK;
}

static void *default_alloc(void *user, size_t size) { (void)user; return malloc(size); }
static void default_free(void *user, void *ptr) { (void)user; free(ptr); }

wcast_status wcast__alloc_from(wcast__alloc *a, const wcast_allocator *user, wcast_error *err)
{
    if (!user || (!user->alloc && !user->free)) {
        a->alloc = default_alloc;
        a->free = default_free;
        a->user = NULL;
        return WCAST_OK;
    }
    if (!user->alloc || !user->free)
        return wcast__fail(err, WCAST_ERR_INVALID,
                           "allocator: alloc and free must both be set or both be NULL");
    a->alloc = user->alloc;
    a->free = user->free;
    a->user = user->user;
    return WCAST_OK;
}

void *wcast__malloc(const wcast__alloc *a, size_t size)
{
    return a->alloc(a->user, size ? size : 1);
}

void *wcast__calloc(const wcast__alloc *a, size_t count, size_t size)
{
    size_t bytes;
    void *p;
    if (!wcast__mul_size(count, size, &bytes)) return NULL;
    p = wcast__malloc(a, bytes);
    if (p) memset(p, 0, bytes);
    return p;
}

void wcast__free(const wcast__alloc *a, void *ptr)
{
    if (ptr) a->free(a->user, ptr);
}

int wcast__mul_size(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a) return 0;
    *out = a * b;
    return 1;
}

int wcast__mul3_size(size_t a, size_t b, size_t c, size_t *out)
{
    size_t ab;
    return wcast__mul_size(a, b, &ab) && wcast__mul_size(ab, c, out);
}

int wcast__struct_size_ok(uint32_t size, uint32_t current)
{
    /* Version 0.1 is the first release: only the current layout exists. */
    return size == current;
}

uint64_t wcast__fnv1a(uint64_t h, const void *data, size_t size)
{
    const unsigned char *p = (const unsigned char *)data;
    size_t i;
    for (i = 0; i < size; i++) {
        h ^= p[i];
        h *= 0x100000001b3ull;
    }
    return h;
}

int wcast__progress(wcast_progress_fn fn, void *user, float fraction)
{
    if (!fn) return 0;
    if (fraction < 0.0f) fraction = 0.0f;
    if (fraction > 1.0f) fraction = 1.0f;
    return fn(user, fraction) != 0;
}

uint32_t wcast__cpu_count(void)
{
#ifdef _SC_NPROCESSORS_ONLN
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    if (n >= 1) return n > 256 ? 256u : (uint32_t)n;
#endif
    return 1;
}

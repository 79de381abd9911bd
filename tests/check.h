/*
 * check.h -- the smallest test harness that does the job: CHECK counts and
 * reports, check_summary() prints "N passed, N failed" and gives the exit
 * status. Each test program opens with a comment saying what it proves.
 */
#ifndef WAVECAST_CHECK_H
#define WAVECAST_CHECK_H

#include <stdio.h>
#include <stdlib.h>

static int check_passed_count, check_failed_count;

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        if (cond) {                                                             \
            check_passed_count++;                                               \
        } else {                                                                \
            check_failed_count++;                                               \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);     \
            fprintf(stderr, __VA_ARGS__);                                       \
            fputc('\n', stderr);                                                \
        }                                                                       \
    } while (0)

/* A skipped part of a test, with the reason. Never used in CI for data
 * that CI has (tests/run.sh turns a skip into a failure when CI=true and
 * WCAST_STRICT_SKIP is set). */
#define SKIP(...)                                                               \
    do {                                                                        \
        fprintf(stderr, "SKIP %s:%d: ", __FILE__, __LINE__);                    \
        fprintf(stderr, __VA_ARGS__);                                           \
        fputc('\n', stderr);                                                    \
    } while (0)

static inline int check_summary(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, check_passed_count, check_failed_count);
    return check_failed_count ? EXIT_FAILURE : EXIT_SUCCESS;
}

/* One shard of a long test program, for runs side by side (tests/run_one.sh).
 * With WCAST_TEST_SHARD=k/n, each call of check_shard() is one group of
 * checks, numbered from 0 in the order of the calls (the same in every
 * shard: call it unconditionally), and only the groups g with g % n == k
 * run; check_shard_part(i) splits the cases of a group that every shard
 * runs, true for the cases i with i % n == k. Without it everything runs.
 * A malformed value fails the program. */
static inline int check_shard_of(int *n)
{
    static int k = 0, count = 1, parsed = 0;
    if (!parsed) {
        const char *s = getenv("WCAST_TEST_SHARD");
        char tail;
        parsed = 1;
        if (s && *s && (sscanf(s, "%d/%d%c", &k, &count, &tail) != 2 || count < 1 || k < 0 ||
                        k >= count)) {
            CHECK(0, "WCAST_TEST_SHARD=%s is not k/n with 0 <= k < n", s);
            k = 0;
            count = 1;
        }
    }
    *n = count;
    return k;
}
static inline int check_shard(void)
{
    static int group = -1;
    int n, k = check_shard_of(&n);
    group++;
    return group % n == k;
}
static inline int check_shard_part(unsigned i)
{
    int n, k = check_shard_of(&n);
    return i % (unsigned)n == (unsigned)k;
}

/* Path of a file in ../shared/data, or NULL if it is not there. */
static inline const char *check_shared_data(const char *name, char *buf, size_t size)
{
    const char *dir = getenv("WCAST_SHARED_DATA");
    FILE *f;
    snprintf(buf, size, "%s/%s", dir ? dir : "../shared/data", name);
    f = fopen(buf, "rb");
    if (!f) return NULL;
    fclose(f);
    return buf;
}

/* A counting allocator for wcast_allocator: live blocks, allocations made,
 * and optionally the n-th allocation (1-based) made to fail. */
struct check_counting {
    long live, total;
    long fail_at; /* 0: never fail */
};

static inline void *check_count_alloc(void *user, size_t size)
{
    struct check_counting *c = (struct check_counting *)user;
    c->total++;
    if (c->fail_at && c->total == c->fail_at) return NULL;
    c->live++;
    return malloc(size);
}

static inline void check_count_free(void *user, void *ptr)
{
    ((struct check_counting *)user)->live--;
    free(ptr);
}

#if defined(_POSIX_C_SOURCE)
#include <fcntl.h>
#include <unistd.h>
/* Starts a child that copies what comes through the FIFO into the file
 * `copy` and exits; returns its pid (-1 if fork failed). It runs cat, not
 * code of ours: under valgrind a forked copy of the test would report the
 * parent's blocks as its own leaks. It gives up after 20 s without a
 * writer (alarm, kept across exec). */
static inline pid_t check_pipe_reader(const char *fifo, const char *copy)
{
    pid_t child;
    fflush(NULL);
    child = fork();
    if (child == 0) {
        int out = open(copy, O_WRONLY | O_CREAT | O_TRUNC, 0600);
        alarm(20);
        if (out < 0 || dup2(out, STDOUT_FILENO) < 0) _exit(1);
        execlp("cat", "cat", fifo, (char *)NULL);
        _exit(1);
    }
    return child;
}

/* After the write: whether `fifo` is still a FIFO (*still_fifo) and the
 * reader got everything (returns 1 if it exited 0). A FIFO replaced by a
 * file never gets a writer, so its reader is killed first, not waited for. */
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
static inline int check_pipe_reader_finish(pid_t child, const char *fifo, int *still_fifo)
{
    struct stat st;
    int status = 0;
    *still_fifo = lstat(fifo, &st) == 0 && S_ISFIFO(st.st_mode);
    if (!*still_fifo) kill(child, SIGKILL);
    return waitpid(child, &status, 0) == child && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}
#endif

#endif

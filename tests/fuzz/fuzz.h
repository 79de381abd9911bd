/*
 * fuzz.h -- what every fuzz target shares. Each target defines
 * LLVMFuzzerTestOneInput; built with clang -fsanitize=fuzzer it is a
 * libFuzzer binary (make fuzz), built with replay.c it is a plain program
 * that runs every file of the corpus directories given (make check).
 */
#ifndef WAVECAST_FUZZ_H
#define WAVECAST_FUZZ_H

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Writes data to a per-process temporary file whose name ends in `suffix`
 * and returns its path (static buffer), or NULL. */
const char *fuzz_temp_file(const uint8_t *data, size_t size, const char *suffix);

/* A status the library documents (0..12). */
#define FUZZ_KNOWN_STATUS(st) ((st) >= 0 && (st) <= 12)

/* Stops loudly: a fuzz target found a broken promise (not a crash). */
void fuzz_fail(const char *what);

#endif

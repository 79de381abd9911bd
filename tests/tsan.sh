#!/bin/sh
# Builds the threaded render test under ThreadSanitizer and runs it: the
# whole-image renderer's threads must not race.
set -u
B=${B:-build}
T=$B/tsan
if ! make -s B="$T" CFLAGS="-O1 -g -fsanitize=thread" LDFLAGS="-fsanitize=thread" \
    "$T/tests/test_render_threads" >"$T.log" 2>&1; then
    cat "$T.log"; echo "tsan: 0 passed, 1 failed"; exit 1
fi
if TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" WCAST_TEST_QUICK=1 \
    "$T/tests/test_render_threads" > "$T/out" 2>&1; then
    echo "tsan: 1 passed, 0 failed"
else
    tail -n 60 "$T/out"; echo "tsan: 0 passed, 1 failed"; exit 1
fi

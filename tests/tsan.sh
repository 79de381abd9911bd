#!/bin/sh
# Builds the threaded tests under ThreadSanitizer and runs them: the
# whole-image renderer's threads, and the built-in volume's, must not race.
set -u
B=${B:-build}
T=$B/tsan
TESTS="test_render_threads test_builtin"
targets=""
for t in $TESTS; do targets="$targets $T/tests/$t"; done
. tests/parallel.sh
# shellcheck disable=SC2086
if ! make -s -j"$(test_jobs)" B="$T" CFLAGS="-O1 -g -fno-var-tracking -fsanitize=thread" LDFLAGS="-fsanitize=thread" \
    $targets >"$T.log" 2>&1; then
    cat "$T.log"; echo "tsan: 0 passed, 1 failed"; exit 1
fi
pass=0; fail=0
for t in $TESTS; do
    if TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" WCAST_TEST_QUICK=1 \
        "$T/tests/$t" > "$T/$t.out" 2>&1; then
        pass=$((pass + 1))
    else
        fail=$((fail + 1)); echo "FAIL under TSan: $t"; tail -n 60 "$T/$t.out"
    fi
done
echo "tsan: $pass passed, $fail failed"
[ "$fail" = 0 ]

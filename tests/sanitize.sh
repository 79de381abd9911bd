#!/bin/sh
# Builds the library, every unit test, the demo's reader/PNG test and the
# fuzz replay drivers under AddressSanitizer and UndefinedBehaviorSanitizer
# (no recovery: the first report fails the test) in a separate build tree,
# and runs them all, replaying the fuzz corpora too.
set -u
B=${B:-build}
S=$B/asan
. tests/parallel.sh
# -fno-var-tracking: the variable-location pass took 250 of the 470 s GCC 12
# spent on the packet loops here (-ftime-report), and reports keep their
# function names and lines (line tables) without it.
flags="-O1 -g -fno-var-tracking -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
if ! make -s -j"$(test_jobs)" B="$S" CFLAGS="$flags" LDFLAGS="-fsanitize=address,undefined" tests fuzz-replay \
    "$S/demo/test_demo_io" >"$S.log" 2>&1; then
    cat "$S.log"; echo "sanitize: 0 passed, 1 failed"; exit 1
fi
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
progs=$(unit_test_entries "$S")
# shellcheck disable=SC2086
run_each "$S" out "" $progs
# shellcheck disable=SC2086
report_each "$S" out "under ASan+UBSan" $progs
if B="$S" sh tests/fuzz/replay.sh > "$S/replay.out" 2>&1; then pass=$((pass + 1)); else
    fail=$((fail + 1)); echo "FAIL fuzz replay under ASan+UBSan:"; grep -B2 -A12 "runtime error\|ERROR" "$S/replay.out" | head -40; fi
echo "sanitize: $pass passed, $fail failed"
[ "$fail" = 0 ] && [ "$pass" -gt 0 ]

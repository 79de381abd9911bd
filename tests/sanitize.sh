#!/bin/sh
# Builds the library and every unit test under AddressSanitizer and
# UndefinedBehaviorSanitizer (no recovery: the first report fails the
# test) in a separate build tree, and runs them all.
set -u
B=${B:-build}
S=$B/asan
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
if ! make -s B="$S" CFLAGS="$flags" LDFLAGS="-fsanitize=address,undefined" tests >"$S.log" 2>&1; then
    cat "$S.log"; echo "sanitize: 0 passed, 1 failed"; exit 1
fi
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
pass=0; fail=0
for t in "$S"/tests/test_*; do
    [ -x "$t" ] || continue
    if "$t" > "$S/$(basename "$t").out" 2>&1; then pass=$((pass + 1)); else
        fail=$((fail + 1)); echo "FAIL under ASan+UBSan: $t"; tail -n 40 "$S/$(basename "$t").out"; fi
done
echo "sanitize: $pass passed, $fail failed"
[ "$fail" = 0 ] && [ "$pass" -gt 0 ]

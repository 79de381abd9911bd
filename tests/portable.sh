#!/bin/sh
# Builds the library and the unit tests with the x86 SIMD code compiled out
# (-DWCAST_NO_AVX2: what a compiler or CPU family without the AVX2 paths
# gets) and runs them: the portable C99 loops alone must build warning-free
# and pass the same assertions (the packet-only checks then skip).
set -u
B=${B:-build}
T=$B/portable
TESTS="test_api test_camera test_dwt test_index test_index_file test_caster test_faults test_render_threads test_builtin"
targets=""
for t in $TESTS; do targets="$targets $T/tests/$t"; done
. tests/parallel.sh
# shellcheck disable=SC2086
if ! make -s -j"$(test_jobs)" B="$T" CPPFLAGS="-DWCAST_NO_AVX2" $targets >"$T.log" 2>&1; then
    cat "$T.log"; echo "portable: 0 passed, 1 failed"; exit 1
fi
pass=0; fail=0
for t in $TESTS; do
    if "$T/tests/$t" > "$T/$t.out" 2>&1; then
        pass=$((pass + 1))
    else
        fail=$((fail + 1)); echo "FAIL without the SIMD paths: $t"; tail -n 60 "$T/$t.out"
    fi
done
# The build must really be the portable one: no AVX2 loop compiled in.
if nm "$T/libwavecast.a" 2>/dev/null | grep -qE " [tTrRdD] .*packet_avx2"; then
    fail=$((fail + 1)); echo "FAIL: $T/libwavecast.a still holds AVX2 packet loops"
fi
echo "portable: $pass passed, $fail failed"
[ "$fail" = 0 ]

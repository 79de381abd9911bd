#!/bin/sh
# Builds the library and the unit tests with the x86 SIMD code compiled out
# (-DWCAST_NO_AVX2: what a compiler or CPU family without the AVX2 paths
# gets) and runs them: the portable C99 loops alone must build warning-free
# and pass the same assertions (the packet-only checks then skip).
set -u
B=${B:-build}
P=$B/portable
. tests/parallel.sh
if ! make -s -j"$(test_jobs)" B="$P" CPPFLAGS="-DWCAST_NO_AVX2" tests >"$P.log" 2>&1; then
    cat "$P.log"; echo "portable: 0 passed, 1 failed"; exit 1
fi
progs=$(unit_test_entries "$P")
# shellcheck disable=SC2086
run_each "$P" out "" $progs
# shellcheck disable=SC2086
report_each "$P" out "without the SIMD paths" $progs
# The build must really be the portable one: no AVX2 loop compiled in.
if nm "$P/libwavecast.a" | grep -qE " [tTrRdD] .*packet_avx2"; then
    fail=$((fail + 1)); echo "FAIL: $P/libwavecast.a still holds AVX2 packet loops"
fi
echo "portable: $pass passed, $fail failed"
[ "$fail" = 0 ] && [ "$pass" -gt 0 ]

#!/bin/sh
# ABI checks: the shared library exports exactly the committed symbol list
# (tests/abi/symbols.txt), which is exactly what the header declares with
# WCAST_API; the static library defines no global symbol outside the
# wcast_ prefix; the soname follows the major version; and abidiff finds no
# change to a public type or function against the committed baseline of the
# last release (types private to lib/, behind opaque handles, may change).
set -u
B=${B:-build}
so=$B/libwavecast.so
a=$B/libwavecast.a
fail=0; pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL abi: $*"; fail=$((fail + 1)); }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

grep 'WCAST_API' include/wavecast.h | grep -o 'wcast_[a-z_0-9]*(' | tr -d '(' | sort -u > "$tmp/header"
if diff -u tests/abi/symbols.txt "$tmp/header" > "$tmp/d1"; then ok; else
    bad "header declarations differ from tests/abi/symbols.txt:"; cat "$tmp/d1"; fi

nm -D --defined-only "$so" | awk '$2 ~ /^[TDBRVW]$/ {print $3}' | sort -u > "$tmp/exported"
if diff -u tests/abi/symbols.txt "$tmp/exported" > "$tmp/d2"; then ok; else
    bad "symbols exported by $so differ from the list:"; cat "$tmp/d2"; fi

nm -g --defined-only "$a" 2>/dev/null | awk 'NF == 3 {print $3}' | grep -v '^wcast_' > "$tmp/leaks"
if [ -s "$tmp/leaks" ]; then bad "static library defines symbols outside wcast_:"; cat "$tmp/leaks"; else ok; fi

major=$(sed -n 's/^#define WCAST_VERSION_MAJOR \([0-9]*\).*/\1/p' include/wavecast.h)
soname=$(readelf -d "$so" | sed -n 's/.*Library soname: \[\(.*\)\].*/\1/p')
if [ "$soname" = "libwavecast.so.$major" ]; then ok; else bad "soname '$soname', want libwavecast.so.$major"; fi

baseline=$(ls tests/abi/libwavecast-*.abi 2>/dev/null | sort -V | tail -n 1)
if ! command -v abidiff >/dev/null 2>&1; then
    if [ "${CI:-}" = true ]; then bad "abidiff (abigail-tools) is missing in CI"; else
        echo "SKIP abi: abidiff not installed (apt-get install abigail-tools)"; fi
elif [ -z "$baseline" ]; then
    bad "no ABI baseline tests/abi/libwavecast-*.abi committed"
else
    abidiff --no-added-syms --headers-dir1 include --headers-dir2 include "$baseline" "$so" > "$tmp/abidiff"; rc=$?
    # abidiff's exit status is a bit field: 4 = ABI changed, 8 = incompatible.
    if [ $((rc & 8)) -ne 0 ] || [ $((rc & 1)) -ne 0 ] || [ $((rc & 4)) -ne 0 ]; then
        bad "abidiff against $baseline reports changes (status $rc):"; cat "$tmp/abidiff"
    else ok; fi
fi
echo "abi: $pass passed, $fail failed"
[ "$fail" = 0 ]

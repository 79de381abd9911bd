#!/bin/sh
# Runs the core unit tests and the demo's reader/PNG test under valgrind
# memcheck: no invalid access, no uninitialised use, no leak.
# WCAST_TEST_QUICK=1 asks tests for their small cases (valgrind is ~30x
# slower).
set -u
B=${B:-build}
if ! command -v valgrind >/dev/null 2>&1; then
    if [ "${CI:-}" = true ]; then echo "valgrind missing in CI"; exit 1; fi
    echo "SKIP valgrind: not installed"; exit 0
fi
export WCAST_TEST_QUICK=1
. tests/parallel.sh
progs=""
# test_caster, the longest, runs as two shards
for t in "$B"/tests/test_* "$B/demo/test_demo_io"; do
    case "$t" in
        */test_caster) progs="$progs $t@0/2 $t@1/2" ;;
        *) [ -x "$t" ] && progs="$progs $t" ;;
    esac
done
# shellcheck disable=SC2086
run_each "$B" valgrind "valgrind -q --error-exitcode=99 --leak-check=full \
--show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect" $progs
pass=0; fail=0
for t in $progs; do
    if [ "$(status_of "$B" valgrind "$t")" = 0 ]; then pass=$((pass + 1)); else
        fail=$((fail + 1)); echo "FAIL under valgrind: $t"; tail -n 40 "$(out_of "$B" valgrind "$t")"; fi
done
echo "valgrind: $pass passed, $fail failed"
[ "$fail" = 0 ] && [ "$pass" -gt 0 ]

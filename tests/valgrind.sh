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
progs=$(unit_test_entries "$B")
# shellcheck disable=SC2086
run_each "$B" valgrind "valgrind -q --error-exitcode=99 --leak-check=full \
--show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect" $progs
# shellcheck disable=SC2086
report_each "$B" valgrind "under valgrind" $progs
echo "valgrind: $pass passed, $fail failed"
[ "$fail" = 0 ] && [ "$pass" -gt 0 ]

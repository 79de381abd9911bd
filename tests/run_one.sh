#!/bin/sh
# run_one.sh DIR SUFFIX WRAPPER ENTRY: one entry of run_each (tests/parallel.sh).
. tests/parallel.sh
out=$(out_of "$1" "$2" "$4")
rm -f "$out.rc"
WCAST_TEST_SHARD=$(shard_of "$4")
export WCAST_TEST_SHARD
# shellcheck disable=SC2086
$3 "$(prog_of "$4")" > "$out" 2>&1
echo $? > "$out.rc"

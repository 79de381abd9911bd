#!/bin/sh
# run_one.sh DIR SUFFIX WRAPPER ENTRY: one entry of run_each (tests/parallel.sh).
. tests/parallel.sh
out=$(out_of "$1" "$2" "$4")
rm -f "$out.rc"
case "$4" in
    *@*) WCAST_TEST_SHARD=${4##*@}; export WCAST_TEST_SHARD; prog=${4%@*} ;;
    *) prog=$4 ;;
esac
# shellcheck disable=SC2086
$3 "$prog" > "$out" 2>&1
echo $? > "$out.rc"

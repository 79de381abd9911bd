#!/bin/sh
# Runs each test program (or .sh script) given, prints its output, and ends
# with the plain closing line "N passed, N failed" counting programs.
passed=0; failed=0; failed_names=""
for t in "$@"; do
    case "$t" in
        *.sh) cmd="sh $t" ;;
        *) cmd="$t" ;;
    esac
    start=$(date +%s)
    if $cmd; then
        passed=$((passed + 1)); r=ok
    else
        failed=$((failed + 1)); r=FAILED; failed_names="$failed_names $t"
    fi
    echo "== $r $t ($(( $(date +%s) - start )) s)"
done
[ -n "$failed_names" ] && echo "failed:$failed_names"
echo "tests: $passed passed, $failed failed"
[ "$failed" = 0 ]

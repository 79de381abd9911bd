# Sourced by tests/sanitize.sh and tests/valgrind.sh. run_each DIR SUFFIX
# WRAPPER ENTRY...: runs `WRAPPER PROGRAM` for every entry, as many at a
# time as there are CPUs (WCAST_TEST_JOBS overrides), with its output in
# out_of DIR SUFFIX ENTRY and its exit status beside it (.rc); the caller
# then reports them in the order given. An entry PROGRAM@k/n runs one
# shard of a long test program (WCAST_TEST_SHARD=k/n, tests/check.h), so
# that its shards share the CPUs too. (Each test makes its own temporary
# directories, so they can run side by side; under valgrind, which runs a
# program's threads on one CPU, two at a time halve the step's time.)
# WRAPPER is split into words; the paths must not contain spaces.
test_jobs() {
    echo "${WCAST_TEST_JOBS:-$(nproc 2>/dev/null || echo 1)}"
}
# An entry's program, and its shard k/n (empty for a whole program).
prog_of() {
    echo "${1%@*}"
}
shard_of() {
    case "$1" in *@*) echo "${1##*@}" ;; esac
}
# The output file of an entry: DIR/NAME.SUFFIX, or DIR/NAME.k-of-n.SUFFIX.
out_of() {
    shard=$(shard_of "$3")
    echo "$1/$(basename "$(prog_of "$3")")${shard:+.${shard%/*}-of-${shard#*/}}.$2"
}
run_each() {
    dir=$1; suffix=$2; wrapper=$3; shift 3
    for entry in "$@"; do printf '%s\n' "$entry"; done |
        xargs -P "$(test_jobs)" -I{} sh tests/run_one.sh "$dir" "$suffix" "$wrapper" {}
}
# The exit status run_each recorded for an entry (99 when none was).
status_of() {
    cat "$(out_of "$1" "$2" "$3").rc" 2>/dev/null || echo 99
}
# The entries of build tree B's unit tests and the demo's reader/PNG test;
# test_caster, the longest, as two shards.
unit_test_entries() {
    for t in "$1"/tests/test_* "$1/demo/test_demo_io"; do
        case "$t" in
            */test_caster) printf ' %s@0/2 %s@1/2' "$t" "$t" ;;
            *) [ -x "$t" ] && printf ' %s' "$t" ;;
        esac
    done
}
# report_each DIR SUFFIX WHAT ENTRY...: counts the entries run_each passed
# into pass and fail, and prints "FAIL WHAT: ENTRY" and the end of the
# output of each that failed.
report_each() {
    dir=$1; suffix=$2; what=$3; shift 3
    pass=0; fail=0
    for entry in "$@"; do
        if [ "$(status_of "$dir" "$suffix" "$entry")" = 0 ]; then pass=$((pass + 1)); else
            fail=$((fail + 1)); echo "FAIL $what: $entry"; tail -n 40 "$(out_of "$dir" "$suffix" "$entry")"; fi
    done
}

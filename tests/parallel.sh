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
# The output file of an entry: DIR/NAME.SUFFIX, or DIR/NAME.k-of-n.SUFFIX.
out_of() {
    case "$3" in
        *@*) shard=${3##*@}; echo "$1/$(basename "${3%@*}").${shard%/*}-of-${shard#*/}.$2" ;;
        *) echo "$1/$(basename "$3").$2" ;;
    esac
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

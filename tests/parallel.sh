# Sourced by tests/sanitize.sh and tests/valgrind.sh. run_each DIR SUFFIX
# WRAPPER PROGRAM...: runs `WRAPPER PROGRAM` for every program, as many at
# a time as there are CPUs (WCAST_TEST_JOBS overrides), with its output in
# DIR/NAME.SUFFIX and its exit status in DIR/NAME.SUFFIX.rc; the caller
# then reports them in the order given. (Each test makes its own temporary
# directories, so they can run side by side; under valgrind, which runs a
# program's threads on one CPU, two at a time halve the step's time.)
# WRAPPER is split into words; the paths must not contain spaces.
test_jobs() {
    echo "${WCAST_TEST_JOBS:-$(nproc 2>/dev/null || echo 1)}"
}
run_each() {
    dir=$1; suffix=$2; wrapper=$3; shift 3
    for prog in "$@"; do printf '%s\n' "$prog"; done |
        xargs -P "$(test_jobs)" -I{} sh -c \
            'out="$1/$(basename "$3").$2"; rm -f "$out.rc"; $4 "$3" > "$out" 2>&1; echo $? > "$out.rc"' \
            sh "$dir" "$suffix" {} "$wrapper"
}
# The exit status run_each recorded for PROGRAM (99 when none was).
status_of() {
    cat "$1/$(basename "$3").$2.rc" 2>/dev/null || echo 99
}

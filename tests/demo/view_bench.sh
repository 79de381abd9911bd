#!/bin/sh
# wavecast-view --orbit-bench (the interactive measurement of issue 5):
# headless through EGL and OSMesa, and in a GLFW window under Xvfb, a short
# orbit of a 32^3 built-in volume prints one well-formed JSON line in which
# frames were drawn while moving (fps > 0), the moving frames are the
# coarse ones (1/4 size per axis, fewer samples than the refined frame),
# the titles say "moving: 1/4 res" and "still: full res", and the settings
# asked for are echoed. Bad values are refused with a message. Never
# asserts speed. If no X display can be had for GLFW, says so (fails when
# CI=true).
B=${B:-build}
V="$B/wavecast-view"
T=$(mktemp -d /tmp/wcast-viewbench.XXXXXX) || exit 2
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

num() { sed -n "s/.*\"$1\": \([-0-9.e+]*\).*/\1/p" "$2"; }
str() { sed -n "s/.*\"$1\": \"\([^\"]*\)\".*/\1/p" "$2"; }

check_line() { # NAME FILE PRESENT
    f=$2
    if [ "$(wc -l <"$f")" -ne 1 ] || ! grep -q '^{"orbit_bench": {.*}}$' "$f"; then
        bad "$1: not one JSON line: $(head -c 300 "$f")"; return
    fi
    if command -v python3 >/dev/null 2>&1; then
        python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$f" 2>"$T/perr" && ok ||
            bad "$1: not JSON: $(cat "$T/perr")"
    fi
    [ "$(str present "$f")" = "$3" ] && ok || bad "$1: present is '$(str present "$f")'"
    awk -v f="$(num fps_moving "$f")" -v n="$(num frames_moving "$f")" \
        'BEGIN { exit !(f > 0 && n >= 1) }' && ok || bad "$1: no frames while moving"
    c=$(num coarse_samples_per_frame "$f"); r=$(num refined_samples "$f")
    awk -v c="$c" -v r="$r" 'BEGIN { exit !(c > 0 && c < r) }' && ok ||
        bad "$1: coarse frames ($c samples) not fewer than the refined one ($r)"
    awk -v m="$(num refine_ms "$f")" 'BEGIN { exit !(m > 0) }' && ok || bad "$1: no refine time"
    grep -q '"size": \[48, 40\]' "$f" && grep -q '"coarse_size": \[12, 10\]' "$f" &&
        grep -q '"dims": \[32, 32, 32\]' "$f" && grep -q '"threads": 2' "$f" &&
        grep -q '"method": "d4", "E": 5' "$f" && ok || bad "$1: settings not echoed: $(cat "$f")"
    case "$(str title_moving "$f")" in
        *"moving: 1/4 res (12x10)"*fps*"d4 E=5"*) ok ;;
        *) bad "$1: title while moving: $(str title_moving "$f")" ;;
    esac
    case "$(str title_still "$f")" in
        *"still: full res (48x40)"*"ms/frame"*) ok ;;
        *) bad "$1: title when still: $(str title_still "$f")" ;;
    esac
}

OPTS="--dims 32,32,32 --size 48x40 --threads 2 --error-bound 5"
for p in egl osmesa; do
    # shellcheck disable=SC2086
    if "$V" $OPTS --headless $p --orbit-bench 0.5 >"$T/$p.json" 2>"$T/err"; then
        check_line "$p" "$T/$p.json" $p
    else
        bad "$p: $(cat "$T/err")"
    fi
done

# GLFW: the same in a window, under Xvfb unless a display is already there
if command -v xvfb-run >/dev/null 2>&1; then
    # shellcheck disable=SC2086
    xvfb-run -a -s "-screen 0 640x480x24" "$V" $OPTS --orbit-bench 0.5 >"$T/glfw.json" 2>"$T/err"
    rc=$?
elif [ -n "${DISPLAY:-}" ]; then
    # shellcheck disable=SC2086
    "$V" $OPTS --orbit-bench 0.5 >"$T/glfw.json" 2>"$T/err"
    rc=$?
else
    echo "no X display: xvfb-run not installed and DISPLAY unset" >"$T/err"; rc=77
fi
if [ $rc -eq 0 ]; then
    check_line glfw "$T/glfw.json" glfw
elif grep -q "no X display\|cannot initialise\|cannot create a window" "$T/err"; then
    if [ "${CI:-}" = true ]; then bad "GLFW orbit bench not tested (CI=true): $(cat "$T/err")"
    else echo "SKIP: GLFW orbit bench not tested: $(cat "$T/err")"; fi
else
    bad "glfw: exit $rc: $(cat "$T/err")"
fi

# bad use: clear message, non-zero exit, nothing on stdout
for arg in 0 -1 abc 1x 99999; do
    "$V" --dims 8,8,8 --headless egl --orbit-bench "$arg" >"$T/out" 2>"$T/err"; rc=$?
    [ $rc -eq 2 ] && grep -q "orbit-bench: expected seconds" "$T/err" && [ ! -s "$T/out" ] && ok ||
        bad "--orbit-bench $arg: exit $rc: $(cat "$T/err")"
done
"$V" --dims 8,8,8 --headless egl --orbit-bench 1 -o "$T/x.png" >"$T/out" 2>"$T/err"; rc=$?
[ $rc -eq 2 ] && grep -q "takes no" "$T/err" && [ ! -e "$T/x.png" ] && ok || bad "--orbit-bench with -o"
"$V" --dims 8,8,8 --orbit-bench >"$T/out" 2>"$T/err"; rc=$?
[ $rc -eq 2 ] && grep -q "needs a value" "$T/err" && ok || bad "--orbit-bench without a value"

echo "view_bench.sh: $pass passed, $fail failed"
[ $fail -eq 0 ]

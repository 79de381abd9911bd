#!/bin/sh
# wavecast-view's three GL paths show the CPU image unchanged: the picture
# read back from GL (headless EGL, OSMesa, and a GLFW window under Xvfb)
# equals wavecast-render's PNG for the same options, byte for byte (RGBA).
# Two scenes: the default, and a non-square, shaded, perspective one.
# If no X display can be had for GLFW, says so, and fails when CI=true.
B=${B:-build}
R="$B/wavecast-render"
V="$B/wavecast-view"
CMP="$B/demo/pngcmp"
T=$(mktemp -d /tmp/wcast-gl.XXXXXX) || exit 2
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

check_path() { # NAME CPU.png GL.png
    if "$CMP" "$2" "$3" >"$T/cmp" 2>&1; then
        ok; echo "  $1: read back equals the CPU image ($(cat "$T/cmp"))"
    else
        bad "$1: $(cat "$T/cmp")"
    fi
}

i=0
for opts in "--size 96x96" "--size 123x77 --shading --perspective 35 --view 120,-30 --error-bound 4"; do
    i=$((i + 1))
    # shellcheck disable=SC2086
    if ! "$R" $opts -o "$T/cpu$i.png" 2>"$T/err"; then bad "cpu render: $(cat "$T/err")"; continue; fi
    for p in egl osmesa; do
        # shellcheck disable=SC2086
        if "$V" $opts --headless $p -o "$T/$p$i.png" 2>"$T/err"; then
            check_path "$p ($opts)" "$T/cpu$i.png" "$T/$p$i.png"
        else
            bad "$p: $(cat "$T/err")"
        fi
    done
    # GLFW: a real window, under Xvfb unless a display is already there
    if command -v xvfb-run >/dev/null 2>&1; then
        # shellcheck disable=SC2086
        xvfb-run -a -s "-screen 0 640x480x24" "$V" $opts --frames 3 -o "$T/glfw$i.png" 2>"$T/err"
        rc=$?
    elif [ -n "${DISPLAY:-}" ]; then
        # shellcheck disable=SC2086
        "$V" $opts --frames 3 -o "$T/glfw$i.png" 2>"$T/err"
        rc=$?
    else
        msg="no X display: xvfb-run not installed and DISPLAY unset; GLFW path not tested"
        if [ "${CI:-}" = true ]; then bad "$msg (CI=true)"; else echo "SKIP: $msg"; fi
        continue
    fi
    if [ $rc -eq 0 ] && [ -s "$T/glfw$i.png" ]; then
        check_path "glfw, 3 frames ($opts)" "$T/cpu$i.png" "$T/glfw$i.png"
    elif grep -q "cannot initialise\|cannot create a window" "$T/err"; then
        msg="GLFW could not get a display: $(cat "$T/err")"
        if [ "${CI:-}" = true ]; then bad "$msg (CI=true)"; else echo "SKIP: $msg"; fi
    else
        bad "glfw: exit $rc: $(cat "$T/err")"
    fi
done

# bad use: clear message, non-zero exit, no file
"$V" --headless vulkan -o "$T/x.png" 2>"$T/err"; rc=$?
[ $rc -ne 0 ] && grep -q "expected egl or osmesa" "$T/err" && [ ! -e "$T/x.png" ] && ok || bad "--headless vulkan"
"$V" --headless egl 2>"$T/err"; rc=$?
[ $rc -ne 0 ] && grep -q "needs -o" "$T/err" && ok || bad "--headless without -o"
"$V" --headless osmesa --size 32x32 -o /nonexistent-dir/x.png 2>"$T/err"; rc=$?
[ $rc -ne 0 ] && grep -q "cannot create a temporary file" "$T/err" && ok || bad "unwritable -o: $(cat "$T/err")"

echo "gl_present.sh: $pass passed, $fail failed"
[ $fail -eq 0 ]

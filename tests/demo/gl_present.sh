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

# glfw_run ARGS...: wavecast-view in a window; 77 (after saying why) when
# no display can be had and CI is not true.
glfw_run() {
    if command -v xvfb-run >/dev/null 2>&1; then
        xvfb-run -a -s "-screen 0 640x480x24" "$V" "$@" 2>"$T/err"
    elif [ -n "${DISPLAY:-}" ]; then
        "$V" "$@" 2>"$T/err"
    else
        echo "no X display: xvfb-run not installed and DISPLAY unset" >"$T/err"
        false
    fi
    r=$?
    if [ $r -ne 0 ] && grep -q "no X display\|cannot initialise\|cannot create a window" "$T/err"; then
        if [ "${CI:-}" = true ]; then bad "GLFW path not tested (CI=true): $(cat "$T/err")"; return 1; fi
        echo "SKIP: GLFW path not tested: $(cat "$T/err")"
        return 77
    fi
    return $r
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
    # shellcheck disable=SC2086
    glfw_run $opts --frames 3 -o "$T/glfw$i.png"
    rc=$?
    if [ $rc -eq 0 ] && [ -s "$T/glfw$i.png" ]; then
        check_path "glfw, 3 frames ($opts)" "$T/cpu$i.png" "$T/glfw$i.png"
    elif [ $rc -eq 77 ]; then
        continue
    else
        bad "glfw: exit $rc: $(cat "$T/err")"
    fi
done

# GLFW window keys (typed through --keys before the first frame) change the
# picture exactly as the equivalent wavecast-render options do.
S="--size 80x64 --error-bound 5"
keys_case() { # KEYS DESCRIPTION RENDER-OPTIONS...
    k=$1; d=$2; shift 2
    # shellcheck disable=SC2086
    "$R" --size 80x64 "$@" -o "$T/kcpu.png" 2>"$T/err" || { bad "render $*: $(cat "$T/err")"; return; }
    # shellcheck disable=SC2086
    glfw_run $S --frames 2 --keys "$k" -o "$T/kgl.png"
    rc=$?
    [ $rc -eq 77 ] && return
    [ $rc -eq 0 ] || { bad "glfw --keys $k: $(cat "$T/err")"; return; }
    check_path "glfw key '$k' ($d)" "$T/kcpu.png" "$T/kgl.png"
}
keys_case u "uniform reference" --wavelet none
keys_case 1 "wavelet haar" --wavelet haar --error-bound 5
keys_case 3 "wavelet bl33" --wavelet bl33 --error-bound 5
keys_case ++ "E 5 -> 10" --error-bound 10
keys_case - "E 5 -> 3" --error-bound 3
keys_case g "shading" --error-bound 5 --shading

# --index: the viewer loads the index wavecast-render saved (so it makes no
# analysis), and a key that changes E then builds the analysis it skipped
if "$R" $S --index "$T/k.wci" -o "$T/kcpu.png" 2>"$T/err" &&
    "$V" $S --index "$T/k.wci" --headless egl -o "$T/kix.png" 2>"$T/err" &&
    grep -q "index loaded from" "$T/err"; then
    check_path "egl with --index loaded" "$T/kcpu.png" "$T/kix.png"
else
    bad "--index in the viewer: $(cat "$T/err")"
fi
"$R" --size 80x64 --error-bound 10 -o "$T/kcpu.png" 2>"$T/err" || bad "render E=10: $(cat "$T/err")"
glfw_run $S --index "$T/k.wci" --frames 2 --keys ++ -o "$T/kgl.png"
rc=$?
if [ $rc -eq 0 ]; then check_path "glfw --index, then E 5 -> 10" "$T/kcpu.png" "$T/kgl.png"
elif [ $rc -ne 77 ]; then bad "glfw --index --keys ++: $(cat "$T/err")"; fi
# 'd' shows |adaptive - uniform| x 8, as pngcmp --diff --gain 8 computes it
if "$R" --size 80x64 --error-bound 5 -o "$T/a.png" 2>/dev/null &&
   "$R" --size 80x64 --wavelet none -o "$T/u.png" 2>/dev/null; then
    "$CMP" --diff "$T/kcpu.png" --gain 8 "$T/a.png" "$T/u.png" >/dev/null
    glfw_run $S --frames 2 --keys d -o "$T/kgl.png"
    rc=$?
    if [ $rc -eq 0 ]; then check_path "glfw key 'd' (difference x8)" "$T/kcpu.png" "$T/kgl.png"
    elif [ $rc -ne 77 ]; then bad "glfw --keys d: $(cat "$T/err")"; fi
fi

# The views behind keys u, l, s and d, headless (no display needed): the
# uniform reference, the levels and samples images (with their legend
# strips) equal wavecast-render's files, the difference view equals
# pngcmp --diff --gain 8 of the adaptive and the uniform image.
"$R" --size 80x64 --error-bound 5 --levels-image "$T/hl.png" --samples-image "$T/hs.png" \
    -o "$T/ha.png" 2>/dev/null && "$R" --size 80x64 --wavelet none -o "$T/hu.png" &&
    "$CMP" --diff "$T/hd.png" --gain 8 "$T/ha.png" "$T/hu.png" >/dev/null
for p in egl osmesa; do
    for k in u l s d; do
        case $k in u) want=hu ;; l) want=hl ;; s) want=hs ;; d) want=hd ;; esac
        if "$V" $S --headless $p --keys $k -o "$T/hk.png" 2>"$T/err"; then
            check_path "$p key '$k'" "$T/$want.png" "$T/hk.png"
        else
            bad "$p --keys $k: $(cat "$T/err")"
        fi
    done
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

#!/bin/sh
# wavecast-demo, the main job of `make demo`, on a small built-in volume: it
# writes every frame and the labelled sheet as PNG; its table keeps the
# method's promises (E = 0 within 1/255 of the reference, samples never
# rising with E); E = 0's frame is the reference's and E = 10's is not
# (so the comparison is not vacuous), and neither is black; bad options
# and unwritable outputs give a message and a non-zero exit.
B=${B:-build}
D="$B/wavecast-demo"
CMP="$B/demo/pngcmp"
T=$(mktemp -d /tmp/wcast-demo.XXXXXX) || exit 2
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

if "$D" --size 40 --volume-size 24 --threads 2 --out "$T/out" >"$T/table" 2>"$T/err"; then ok
else bad "demo run: $(cat "$T/err")"; fi

# every frame and the sheet, as PNG
n=0
for f in reference sheet haar_E0 haar_E1 haar_E3 haar_E5 haar_E10 d4_E0 d4_E1 d4_E3 d4_E5 d4_E10 \
         bl33_E0 bl33_E1 bl33_E3 bl33_E5 bl33_E10; do
    if [ "$(od -An -tx1 -N8 "$T/out/$f.png" 2>/dev/null | tr -d ' \n')" = 89504e470d0a1a0a ]; then
        n=$((n + 1)); else bad "no PNG $f.png"; fi
done
[ "$n" = 17 ] && ok
# the sheet holds a title band and three rows of frame + difference: at
# least 5 frames wide and 7 high (width, height: big-endian at bytes 16, 20)
dims=$(od -An -tu1 -j16 -N8 "$T/out/sheet.png" 2>/dev/null |
       awk '{ printf "%d %d", (($1*256+$2)*256+$3)*256+$4, (($5*256+$6)*256+$7)*256+$8 }')
set -- $dims
if [ "${1:-0}" -ge 200 ] && [ "${2:-0}" -ge 280 ]; then ok; else bad "sheet is ${1:-?} x ${2:-?}"; fi

# the table: 15 rows (wavelet, E, analysis ms, index ms, samples %, time %, max, mean)
rows=$(awk '$1 ~ /^(haar|d4|bl33)$/' "$T/table" | wc -l)
[ "$rows" = 15 ] && ok || bad "table has $rows rows, not 15"
awk '$1 ~ /^(haar|d4|bl33)$/ && $2 == 0.0 && $7 > 1 { print; bad = 1 } END { exit bad }' "$T/table" \
    >"$T/e0" && ok || bad "E = 0 more than 1/255 from the reference: $(cat "$T/e0")"
awk '$1 ~ /^(haar|d4|bl33)$/ { s = $5 + 0; if ($1 == w && s > last + 1e-9) { print; bad = 1 }
     w = $1; last = s } END { exit bad }' "$T/table" >"$T/mono" && ok ||
    bad "samples rose with E: $(cat "$T/mono")"

# pictures: E = 0 is the reference, E = 10 is not, and the reference is not black
if [ -x "$CMP" ]; then
    # (pngcmp: 0 same, 1 differ, 2 error)
    "$CMP" "$T/out/reference.png" "$T/out/d4_E0.png" >/dev/null; rc=$?
    [ "$rc" = 0 ] && ok || bad "d4 E=0 against the reference: pngcmp exit $rc"
    "$CMP" "$T/out/reference.png" "$T/out/haar_E10.png" >/dev/null; rc=$?
    [ "$rc" = 1 ] && ok || bad "haar E=10 against the reference: pngcmp exit $rc"
    # a black image of the same size: the reference's difference to itself
    "$CMP" --diff "$T/black.png" --gain 1 "$T/out/reference.png" "$T/out/reference.png" >/dev/null
    "$CMP" "$T/out/reference.png" "$T/black.png" >/dev/null; rc=$?
    [ "$rc" = 1 ] && ok || bad "the reference against black: pngcmp exit $rc"
else
    bad "no $CMP"
fi

# bad input: a message and a non-zero exit
"$D" --size 3 >/dev/null 2>"$T/err"; rc=$?
[ "$rc" = 2 ] && grep -q "size" "$T/err" && ok || bad "--size 3: exit $rc, $(cat "$T/err")"
for arg in "--size 12abc" "--volume-size -8" "--threads x" "--size 99999999999999999999"; do
    # shellcheck disable=SC2086
    "$D" $arg --out "$T/never" >/dev/null 2>"$T/err"; rc=$?
    [ "$rc" = 2 ] && grep -q "whole number" "$T/err" && [ ! -e "$T/never" ] && ok ||
        bad "$arg: exit $rc, $(cat "$T/err")"
done
"$D" --bogus >/dev/null 2>"$T/err"; rc=$?
[ "$rc" = 2 ] && grep -q "usage" "$T/err" && ok || bad "--bogus: exit $rc"
: > "$T/file"
"$D" --size 16 --volume-size 8 --out "$T/file/sub" >/dev/null 2>"$T/err"; rc=$?
[ "$rc" = 1 ] && grep -q "cannot create" "$T/err" && ok || bad "out under a file: exit $rc, $(cat "$T/err")"
mkdir -p "$T/taken/sheet.png"
"$D" --size 16 --volume-size 8 --out "$T/taken" >/dev/null 2>"$T/err"; rc=$?
[ "$rc" = 1 ] && grep -q "sheet.png" "$T/err" && ok || bad "sheet path a directory: exit $rc, $(cat "$T/err")"

echo "demo: $pass passed, $fail failed"
[ "$fail" = 0 ]

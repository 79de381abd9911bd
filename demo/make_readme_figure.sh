#!/bin/sh
# Makes docs/neghip-E.png, the README's picture: the paper's neghip dataset
# rendered by wavecast-render, the uniform reference next to E = 1, 5, 10
# (top row), and below each adaptive image its difference to the reference
# (|difference| x GAIN per channel; bottom-left: the index levels for E = 5).
# Prints the commands it runs and, per E, the samples taken and the error.
# Usage: sh demo/make_readme_figure.sh [BUILD_DIR]   (after make demo-programs)
set -eu
B=${1:-build}
R="$B/wavecast-render"
CMP="$B/demo/pngcmp"
DATA=../shared/data/neghip_64x64x64_uint8.raw
GAIN=16
OUT=docs/neghip-E.png
[ -f "$DATA" ] || { echo "make_readme_figure: $DATA not found" >&2; exit 1; }
T=$(mktemp -d /tmp/wcast-fig.XXXXXX)
trap 'rm -rf "$T"' EXIT
COMMON="--volume $DATA --size 256x256 --view 30,20 --zoom 1.2 --tf potential"
stat() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["samples"], d["grid_points"], d["render_ms"]["median"])' "$1"; }

echo "\$ $R $COMMON --wavelet none -o uniform.png"
$R $COMMON --wavelet none --stats --repeat 3 -o "$T/ref.png" >"$T/ref.json"
set -- $(stat "$T/ref.json"); ref_samples=$1
echo "  uniform: $ref_samples samples, $3 ms"
tiles="$T/ref.png"
diffs=""
for E in 1 5 10; do
    extra=""
    [ "$E" = 5 ] && extra="--levels-image $T/levels5.png"
    echo "\$ $R $COMMON --wavelet d4 --error-bound $E -o E$E.png $extra"
    # shellcheck disable=SC2086
    $R $COMMON --wavelet d4 --error-bound $E --stats --repeat 3 $extra -o "$T/E$E.png" >"$T/E$E.json" 2>/dev/null
    set -- $(stat "$T/E$E.json")
    cmp=$("$CMP" --diff "$T/d$E.png" --gain $GAIN "$T/E$E.png" "$T/ref.png" || true)
    pct=$(python3 -c "print('%.1f' % (100.0 * $1 / $ref_samples))")
    echo "  E=$E: $1 samples ($pct % of uniform), $3 ms; vs uniform: $cmp"
    tiles="$tiles $T/E$E.png"
    diffs="$diffs $T/d$E.png"
done
mkdir -p docs
# shellcheck disable=SC2086
"$CMP" --tile 4 "$OUT" $tiles "$T/levels5.png" $diffs
echo "wrote $OUT (top: uniform, E=1, E=5, E=10; bottom: index levels at E=5, differences x$GAIN)"

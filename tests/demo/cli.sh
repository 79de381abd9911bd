#!/bin/sh
# wavecast-render, the command line: every reader (fixtures, and the shared
# datasets when present) renders, formats that hold the same samples render
# the same image pixel for pixel, every option is accepted and does what it
# says where a script can see it, and every bad input (truncated file, size
# mismatch, unknown NRRD encoding, dims overflow, missing file, bad TF file,
# unwritable output, bad option values) gives a message naming the problem,
# a non-zero exit and no output file.
B=${B:-build}
R="$B/wavecast-render"
CMP="$B/demo/pngcmp"
F=fixtures/demo
D=../shared/data
T=$(mktemp -d /tmp/wcast-cli.XXXXXX) || exit 2
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# run DESC ARGS...: must exit 0 and write $T/out.png
run() {
    desc=$1; shift
    rm -f "$T/out.png"
    if "$R" "$@" -o "$T/out.png" 2>"$T/err" >"$T/stdout" && [ -s "$T/out.png" ]; then ok
    else bad "$desc: exit/output ($(cat "$T/err"))"; fi
}
# same DESC A.png B.png: pixel-identical
same() {
    if "$CMP" "$2" "$3" >"$T/cmp" 2>&1; then ok; else bad "$1: $(cat "$T/cmp")"; fi
}
# differ DESC A.png B.png: not identical (so "same" checks are not vacuous)
differ() {
    if "$CMP" "$2" "$3" >"$T/cmp" 2>&1; then bad "$1: images are identical"; else ok; fi
}
# reject DESC EXPECTED ARGS...: non-zero exit, message with EXPECTED, no file
# (with IN=FILE set, FILE comes down a pipe on standard input)
reject() {
    desc=$1; want=$2; shift 2
    rm -f "$T/out.png"
    cat "${IN:-/dev/null}" | "$R" "$@" 2>"$T/err" >/dev/null
    rc=$?
    if [ $rc -eq 0 ]; then bad "$desc: exit 0"; return; fi
    if ! grep -qF -- "$want" "$T/err"; then bad "$desc: message lacks '$want': $(cat "$T/err")"; return; fi
    if [ -e "$T/out.png" ]; then bad "$desc: left an output file"; return; fi
    if ls "$T" | grep -q '\.png\.'; then bad "$desc: left a temporary file"; return; fi
    ok
    echo "  rejected ($desc, exit $rc): $(head -c 160 "$T/err" | head -n 1)"
}
S="--size 48x40"
O="-o $T/out.png"

# --- help names every option of the issue
"$R" --help >"$T/help" 2>&1 && ok || bad "--help exit"
for o in --volume --dims --type --endian --spacing --wavelet --error-bound --rule --no-guard \
         --skip-empty --no-skip-empty --step --size --view --zoom --perspective --tf --shading \
         --threads --repeat --orbit --stats --levels-image --samples-image --index --crop --info -o; do
    grep -q -- "$o" "$T/help" && ok || bad "--help does not describe $o"
done

# --- readers: fixtures, equal samples => equal images
run "builtin" $S; cp "$T/out.png" "$T/builtin.png"
run "raw u16 by name" $S --volume $F/tiny_5x4x3_uint16.raw; cp "$T/out.png" "$T/u16.png"
run "raw u16 big-endian by options" $S --volume $F/tiny_big_uint16.raw --dims 5,4,3 --type uint16 --endian big
same "raw --endian big == little" "$T/u16.png" "$T/out.png"
run "raw u16 spacing 1,2,3" $S --volume $F/tiny_5x4x3_uint16.raw --spacing 1,2,3; cp "$T/out.png" "$T/u16s.png"
differ "spacing changes the image" "$T/u16.png" "$T/u16s.png"
run "big-endian file read as little" $S --volume $F/tiny_big_uint16.raw --dims 5,4,3 --type uint16
differ "byte order matters" "$T/u16.png" "$T/out.png"
run "nrrd attached big-endian" $S --volume $F/attached_be.nrrd
same "attached_be.nrrd == raw with its spacing" "$T/u16s.png" "$T/out.png"
run "raw u16 spacing 2,2,4" $S --volume $F/tiny_5x4x3_uint16.raw --spacing 2,2,4; cp "$T/out.png" "$T/u16m.png"
run "metaimage pair" $S --volume $F/tiny.mhd
same "tiny.mhd == raw with its spacing" "$T/u16m.png" "$T/out.png"
run "raw u8 spacing" $S --volume $F/tiny_5x4x3_uint8.raw --spacing 0.5,0.5,2; cp "$T/out.png" "$T/u8s.png"
run "nrrd detached (datafile)" $S --volume $F/detached.nhdr
same "detached.nhdr == raw with its spacing" "$T/u8s.png" "$T/out.png"
run "nrrd gzip int16" $S --volume $F/attached_gzip.nrrd; cp "$T/out.png" "$T/gz.png"
run "metaimage compressed LOCAL int16" $S --volume $F/tiny_zlib.mha --spacing 1,2,0.5
same "attached_gzip.nrrd == tiny_zlib.mha" "$T/gz.png" "$T/out.png"
run "nrrd float byte skip" $S --volume $F/detached_skip.nhdr; cp "$T/out.png" "$T/f1.png"
run "raw float32" $S --volume $F/tiny_5x4x3_float32.raw
same "detached_skip.nhdr == float raw" "$T/f1.png" "$T/out.png"
run "metaimage HeaderSize -1" $S --volume $F/skip_end.mhd
same "skip_end.mhd == float raw" "$T/f1.png" "$T/out.png"
run "nrrd line skip" $S --volume $F/detached_lineskip.nhdr; cp "$T/out.png" "$T/ls.png"
run "raw u8" $S --volume $F/tiny_5x4x3_uint8.raw
same "detached_lineskip.nhdr == u8 raw" "$T/ls.png" "$T/out.png"
run "slc rle" $S --volume $F/tiny_rle.slc; cp "$T/out.png" "$T/slc.png"
run "slc plain" $S --volume $F/tiny_plain.slc; same "RLE slc == plain slc" "$T/slc.png" "$T/out.png"
run "slc values raw" $S --volume $F/slc_vals_5x4x3_uint8.raw --spacing 1,1,2.5
same "tiny_rle.slc == its raw" "$T/slc.png" "$T/out.png"

# --- a volume down a pipe ("-" or a FIFO) renders as the file does
piped() {
    desc=$1; file=$2; shift 2
    rm -f "$T/out.png"
    if cat "$file" | "$R" "$@" -o "$T/out.png" 2>"$T/err"; then ok
    else bad "$desc: $(cat "$T/err")"; fi
}
piped "gzip nrrd on standard input" $F/attached_gzip.nrrd $S --volume -
same "gzip nrrd from a pipe == from the file" "$T/gz.png" "$T/out.png"
piped "raw u8 on standard input" $F/tiny_5x4x3_uint8.raw $S --volume - --dims 5,4,3
same "raw from a pipe == from the file" "$T/ls.png" "$T/out.png"
piped "rle slc on standard input" $F/tiny_rle.slc $S --volume -
same "slc from a pipe == from the file" "$T/slc.png" "$T/out.png"
if command -v gzip >/dev/null 2>&1; then
    gzip -c $F/tiny_5x4x3_uint8.raw >"$T/tiny_5x4x3_uint8.raw.gz"
    run "gzip raw, dims from the name before .gz" $S --volume "$T/tiny_5x4x3_uint8.raw.gz"
    same "raw.gz == raw" "$T/ls.png" "$T/out.png"
    gzip -c $F/tiny_rle.slc | head -c 40 >"$T/cut.slc.gz"
    reject "cut gzip volume" "truncated gzip data" $S --volume "$T/cut.slc.gz" $O
    IN="$T/cut.slc.gz" reject "cut gzip stream" "standard input: truncated gzip data" \
        $S --volume - $O
    gzip -c $F/tiny_rle.slc >"$T/rle.slc.gz"
    piped "gzip slc on standard input" "$T/rle.slc.gz" $S --volume -
    same "gzip stream == slc" "$T/slc.png" "$T/out.png"
else
    echo "SKIP: gzip missing, gzip volumes on the command line not tested"
fi
mkfifo "$T/vol"
timeout 20 sh -c "cat $F/tiny_5x4x3_uint16.raw >'$T/vol'" &
run "raw u16 from a FIFO" $S --volume "$T/vol" --dims 5,4,3 --type uint16
wait
same "raw from a FIFO == from the file" "$T/u16.png" "$T/out.png"
rm -f "$T/vol"
IN=$F/tiny_5x4x3_uint8.raw reject "raw stream without dims" "without dims: give --dims" \
    $S --volume - $O
IN=$F/attached_gzip.nrrd reject "nrrd stream with --dims" "are for raw files" \
    $S --volume - --dims 5,4,3 $O
IN=$F/tiny_5x4x3_uint8.raw reject "short raw stream" "truncated: stream has 60 bytes" \
    $S --volume - --dims 5,4,4 $O

if [ -f $D/nucleon_nrrd/nucleon.nrrd ]; then
    run "nucleon nrrd" $S --volume $D/nucleon_nrrd/nucleon.nrrd; cp "$T/out.png" "$T/n1.png"
    run "nucleon raw" $S --volume $D/nucleon_41x41x41_uint8.raw
    same "nucleon NRRD pair == raw" "$T/n1.png" "$T/out.png"
    run "headmr mhd" $S --volume $D/headmr_mhd/HeadMRVolume.mhd; cp "$T/out.png" "$T/h1.png"
    run "headmr raw" $S --volume $D/headmr_48x62x42_uint8.raw --spacing 4,4,4
    same "HeadMRVolume.mhd == headmr raw (spacing 4)" "$T/h1.png" "$T/out.png"
    run "neghip slc" $S --volume $D/neghip.slc
    run "walnut uint16 ct" $S --volume $D/walnut_128x96x114_uint16.raw --tf ct
else
    echo "SKIP: ../shared/data not present (shared-dataset renders)"
fi

# --- options
for w in none haar d4 bl33; do run "--wavelet $w" $S --wavelet $w; done
run "uniform reference" $S --wavelet none; cp "$T/out.png" "$T/uni.png"
run "options galore" $S --rule footprint --no-guard --skip-empty --step 1 --view 10,5 \
    --zoom 2 --perspective 40 --tf gray --shading --error-bound 3
run "--no-skip-empty after --skip-empty" $S --skip-empty --no-skip-empty
run "--tf file" $S --tf $F/good.tf
run "--tf ct" $S --tf ct
run "--size" --size 37x23
"$CMP" "$T/out.png" "$T/out.png" | grep -q "37x23" && ok || bad "--size 37x23 gives a 37x23 PNG"
run "threads 1" $S --threads 1 --error-bound 5; cp "$T/out.png" "$T/t1.png"
run "threads 2" $S --threads 2 --error-bound 5
same "--threads 1 == --threads 2 (bit-identical)" "$T/t1.png" "$T/out.png"
run "skip-empty" $S --skip-empty --wavelet none
same "--skip-empty is lossless" "$T/uni.png" "$T/out.png"
run "diagnostics" $S --error-bound 5 --levels-image "$T/lv.png" --samples-image "$T/sm.png"
[ -s "$T/lv.png" ] && [ -s "$T/sm.png" ] && ok || bad "--levels-image/--samples-image files"
# 40 rows + an 8-row legend strip (falsecolor_legend_height(40) = 8)
"$CMP" "$T/lv.png" "$T/lv.png" | grep -q "48x48" && ok || bad "levels image has the legend strip"
grep -q "levels image" "$T/err" && grep -q "samples per pixel" "$T/err" && ok || bad "scales printed"

# --stats and --repeat: one JSON object with the promised fields
run "stats E=5" $S --stats --repeat 3 --error-bound 5; cp "$T/stdout" "$T/s5.json"
run "stats E=0" $S --stats --error-bound 0; cp "$T/stdout" "$T/s0.json"
if command -v python3 >/dev/null 2>&1; then
    if python3 - "$T/s5.json" "$T/s0.json" <<'PY'
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
for k in ("rays", "samples", "samples_per_level", "analysis_ms", "index_ms", "render_ms",
          "levels_histogram", "settings", "grid_points"):
    assert k in a, k
assert a["render_ms"]["frames"] == 3 and a["render_ms"]["min"] <= a["render_ms"]["median"]
assert a["settings"]["error_bound"] == 5 and a["settings"]["wavelet"] == "d4"
assert a["settings"]["size"] == [48, 40] and a["settings"]["repeat"] == 3
assert a["rays"] == 48 * 40 and a["settings"]["threads"] >= 1
assert sum(a["samples_per_level"]) == a["samples"]
assert a["samples"] + a["skipped_empty"] + a["skipped_adaptive"] == a["grid_points"]
assert sum(a["levels_histogram"]) == 64 ** 3
assert a["samples"] < b["samples"], "E=5 must take fewer samples than E=0"
print("  stats: E=5 takes %d samples, E=0 %d (of %d grid points)" % (a["samples"], b["samples"], b["grid_points"]))
PY
    then ok; else bad "--stats JSON"; fi
else
    echo "SKIP: python3 missing, --stats JSON not parsed"
fi

# --- progress bar: on a terminal for long work, never into a pipe or file
run "long render, stderr not a terminal" --size 2048x1024 --step 0.0625 --shading --threads 1
if grep -q "render *\[" "$T/err"; then bad "progress bar drawn into a file"; else ok; fi
if command -v script >/dev/null 2>&1; then
    # script(1) gives the command a pseudo-terminal; the bar appears after
    # 0.3 s, and this render (1/16-voxel steps, shaded) takes ~3 s on the
    # 2-core VM, so the test does not depend on the caster's speed
    script -qec "$R --size 2048x1024 --step 0.0625 --shading --threads 1 -o $T/out.png" /dev/null >"$T/tty" 2>&1
    if tr '\r' '\n' <"$T/tty" | grep -q "render *\[#*\] 100%"; then ok; else bad "no progress bar on a terminal: $(head -c 200 "$T/tty")"; fi
else
    echo "SKIP: script(1) missing, progress bar on a terminal not tested"
fi

# --- bad input: message, non-zero exit, no output file
reject "missing file" "cannot open" $S --volume $F/no_such.raw $O
reject "volume is a directory" "is a directory" $S --volume $F $O
reject "truncated nrrd" "truncated" $S --volume $F/bad_truncated.nrrd $O
reject "truncated slc" "truncated" $S --volume $F/bad_truncated.slc $O
reject "truncated gzip" "truncated compressed" $S --volume $F/bad_gzip_truncated.nrrd $O
reject "size mismatch nrrd" "size mismatch" $S --volume $F/bad_longer.nrrd $O
reject "size mismatch raw" "size mismatch" $S --volume $F/tiny_5x4x3_uint8.raw --dims 5,4,2 $O
reject "size mismatch mhd" "size mismatch" $S --volume $F/bad_mismatch.mhd $O
reject "unknown nrrd encoding" "unknown encoding" $S --volume $F/bad_encoding.nrrd $O
reject "unsupported nrrd encoding" "not supported" $S --volume $F/bad_bzip2.nrrd $O
reject "dims overflow (axis)" "must be 1..32768" $S --volume $F/bad_dims_overflow.nrrd $O
reject "dims overflow (voxels)" "more than the limit" $S --volume $F/bad_voxels_overflow.nrrd $O
reject "dims overflow (number)" "too large" $S --volume $F/bad_huge_number.nrrd $O
reject "corrupt rle" "corrupt RLE" $S --volume $F/bad_rle_overrun.slc $O
reject "bad tf order" "does not increase" $S --tf $F/bad_order.tf $O
reject "bad tf range" "must be in [0, 1]" $S --tf $F/bad_range.tf $O
reject "unknown preset" "neither a file nor a preset" $S --tf rainbow $O
reject "unwritable output" "cannot create a temporary file" $S -o /nonexistent-dir/out.png
reject "unwritable levels image" "cannot create a temporary file" $S --levels-image /nonexistent-dir/l.png $O
reject "unwritable samples image" "cannot create a temporary file" $S --samples-image /nonexistent-dir/s.png $O
reject "no -o" "no output" $S
reject "unknown option" "unknown option" $S --frobnicate $O
reject "bad size" "--size" --size 0x5 $O
reject "bad step" "--step" $S --step 100 $O
reject "bad wavelet" "--wavelet" $S --wavelet d6 $O
reject "negative E" "--error-bound" $S --error-bound -1 $O
reject "NaN E" "--error-bound" $S --error-bound nan $O
reject "bad view" "--view" $S --view a,b $O
reject "bad threads" "--threads" $S --threads 0 $O
reject "bad repeat" "--repeat" $S --repeat 0 $O
reject "bad perspective" "--perspective" $S --perspective 180 $O
reject "bad zoom" "--zoom" $S --zoom 0 $O
reject "bad dims" "--dims" $S --dims 4,4 $O
reject "bad type" "--type" $S --type int64 $O
reject "bad endian" "--endian" $S --endian middle $O
reject "bad spacing" "--spacing" $S --spacing 1,0,1 $O
reject "--dims with a header format" "for raw files" $S --volume $F/attached_be.nrrd --dims 5,4,3 $O
reject "value missing" "needs a value" $S -o

reject "output is a directory" "is a directory" $S -o "$T"
reject "--stats and -o on standard output" "is standard output" $S --stats -o /dev/stdout
reject "two images in one file" "are the same file" $S --levels-image "$T/out.png" $O
ln -s missing.png "$T/dangling.png"
reject "dangling link" "symbolic link" $S -o "$T/dangling.png"
[ -L "$T/dangling.png" ] && ok || bad "the dangling link was replaced"
rm -f "$T/dangling.png"

# --- outputs that are not plain files: a link's target is written (the
# link stays), a pipe is written to as a stream (and stays a pipe)
run "plain output" $S; cp "$T/out.png" "$T/plain.png"
echo OLD >"$T/target.png"
ln -s target.png "$T/link.png"
if "$R" $S -o "$T/link.png" 2>"$T/err" && [ -L "$T/link.png" ]; then ok
else bad "output through a link: $(cat "$T/err")"; fi
same "output through a link" "$T/plain.png" "$T/target.png"
mkfifo "$T/pipe.png"
timeout 20 cat "$T/pipe.png" >"$T/piped.png" &
reader=$!
if "$R" $S -o "$T/pipe.png" 2>"$T/err" && [ -p "$T/pipe.png" ]; then ok
else bad "output into a pipe: $(cat "$T/err")"; kill $reader 2>/dev/null; fi
wait $reader
same "output into a pipe" "$T/plain.png" "$T/piped.png"
if ls "$T" | grep -q '\.png\.'; then bad "a temporary file left beside a link or pipe"; else ok; fi

# --- --index FILE: built and saved once, then loaded (no analysis), giving
# the same pictures; replaced when made for other settings or another
# volume; a file that is not an index, or a directory, is refused
X="$T/neghip.wci"
IX="--wavelet bl33 --error-bound 5 --index $X --levels-image $T/lv1.png"
run "--index: first run saves" $S $IX --stats
cp "$T/out.png" "$T/ix1.png"; cp "$T/stdout" "$T/ix1.json"
grep -q "index saved to $X" "$T/err" && [ -s "$X" ] && ok || bad "--index did not save: $(cat "$T/err")"
head -c 1000 "$X" >"$T/short.wci"   # (the 64^3 index has 131 k bytes)
IX="--wavelet bl33 --error-bound 5 --index $X --levels-image $T/lv2.png"
run "--index: second run loads" $S $IX --stats
cp "$T/stdout" "$T/ix2.json"
grep -q "index loaded from $X" "$T/err" && ok || bad "--index did not load: $(cat "$T/err")"
same "--index: loaded index renders as the built one" "$T/ix1.png" "$T/out.png"
same "--index: levels image too (same scale without an analysis)" "$T/lv1.png" "$T/lv2.png"
if command -v python3 >/dev/null 2>&1; then
    if python3 - "$T/ix1.json" "$T/ix2.json" "$X" <<'PY'
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
assert a["index_file"] == {"path": sys.argv[3], "action": "saved"}, a["index_file"]
assert b["index_file"] == {"path": sys.argv[3], "action": "loaded"}, b["index_file"]
assert a["analysis_ms"] > 0 and b["analysis_ms"] == 0, (a["analysis_ms"], b["analysis_ms"])
assert a["levels_histogram"] == b["levels_histogram"] and a["samples"] == b["samples"]
assert a["levels_image_scale"] == b["levels_image_scale"]
PY
    then ok; else bad "--index JSON"; fi
fi
run "--index: other settings replace it" $S --wavelet bl33 --error-bound 3 --index "$X"
grep -q "held an index for other settings (bl33 E=5" "$T/err" && grep -q "rebuilt and saved" "$T/err" \
    && ok || bad "--index with another E: $(cat "$T/err")"
run "--index: then it loads for them" $S --wavelet bl33 --error-bound 3 --index "$X"
grep -q "index loaded" "$T/err" && ok || bad "--index after replacing: $(cat "$T/err")"
if [ -f $D/neghip_64x64x64_uint8.raw ]; then
    # the same dims as the built-in volume, other samples: the fingerprint tells
    run "--index: a volume of the same size replaces it" $S --volume $D/neghip_64x64x64_uint8.raw \
        --wavelet bl33 --error-bound 3 --index "$X"
    grep -q "was built for another volume (fingerprint" "$T/err" && ok \
        || bad "--index, same dims, other samples: $(cat "$T/err")"
fi
run "--index: another volume replaces it" $S --volume $F/tiny_5x4x3_uint8.raw --wavelet bl33 \
    --error-bound 3 --index "$X"
grep -Eq "built for another volume|is an index of 64x64x64" "$T/err" && ok || bad "--index, other volume: $(cat "$T/err")"
cp $F/tiny_5x4x3_uint8.raw "$T/notindex.raw"
reject "--index on a file that is not an index" "not overwriting it" $S --index "$T/notindex.raw" $O
cmp -s $F/tiny_5x4x3_uint8.raw "$T/notindex.raw" && ok || bad "--index overwrote a file that was no index"
reject "--index on a truncated index" "truncated" $S --index "$T/short.wci" $O
reject "--index on a directory" "is a directory" $S --index "$T" $O
reject "--index without a wavelet" "has no index to keep" $S --wavelet none --index "$T/u.wci" $O
reject "--index where the image goes" "are the same file" $S --index "$T/out.png" $O
reject "--index in a missing directory" "cannot create" $S --index "$T/no/dir.wci" $O

# --- turntables: -o with one %d writes every frame of --repeat, frame k at
# azimuth 30 + k --orbit, the same image as a single render from there
mkdir "$T/tt"
run_tt() { "$R" "$@" 2>"$T/err" && ok || bad "turntable $*: $(cat "$T/err")"; }
run_tt $S --repeat 4 --orbit 90 --error-bound 5 -o "$T/tt/orbit_%03d.png"
n=$(ls "$T/tt" | grep -c '^orbit_00[0-3]\.png$')
[ "$n" = 4 ] && [ "$(ls "$T/tt" | wc -l)" = 4 ] && ok || bad "turntable wrote: $(ls "$T/tt")"
grep -q "wrote 4 frames" "$T/err" && ok || bad "turntable message: $(cat "$T/err")"
run "frame 2 of the turntable, rendered alone" $S --view 210,20 --error-bound 5
same "turntable frame 2 == --view 210,20" "$T/out.png" "$T/tt/orbit_002.png"
run "frame 0 of the turntable, rendered alone" $S --error-bound 5
same "turntable frame 0 == the default view" "$T/out.png" "$T/tt/orbit_000.png"
differ "turntable frames differ" "$T/tt/orbit_001.png" "$T/tt/orbit_002.png"
run_tt $S -o "$T/tt/100%%.png"
[ -s "$T/tt/100%.png" ] && ok || bad "-o with %% is a literal percent sign: $(ls "$T/tt")"
for p in "a%s.png" "a%d%d.png" "a%.png" "a%-3d.png" "a%100d.png"; do
    reject "bad frame pattern $p" "frame pattern takes one %d" $S -o "$T/tt/$p"
done
reject "--orbit out of range" "--orbit: expected degrees" $S --orbit 400 $O
reject "--orbit not a number" "--orbit: expected degrees" $S --orbit nan $O
# a frame that cannot be written takes the frames before it back
rm -rf "$T/tt"; mkdir -p "$T/tt/f_2.png"
reject "turntable frame 2 onto a directory" "is a directory" $S --repeat 4 -o "$T/tt/f_%d.png"
[ "$(ls "$T/tt")" = "f_2.png" ] && ok || bad "frames left after a failed turntable: $(ls "$T/tt")"

# --crop: the box alone, as a file holding just those voxels renders (a TF
# file of data values, since the presets span the whole volume's range)
run "--crop the whole volume" $S --crop 0:64,0:64,0:64; cp "$T/out.png" "$T/crop_all.png"
same "--crop of everything == no crop" "$T/builtin.png" "$T/crop_all.png"
if command -v python3 >/dev/null 2>&1; then
    python3 - $F/tiny_5x4x3_uint8.raw "$T/box_3x2x2_uint8.raw" <<'PY'
import sys
d = open(sys.argv[1], "rb").read()
box = bytes(d[x + 5 * (y + 4 * z)] for z in range(1, 3) for y in range(1, 3) for x in range(1, 4))
open(sys.argv[2], "wb").write(box)
PY
    run "--crop 1:4,1:3,1:3 of tiny" $S --volume $F/tiny_5x4x3_uint8.raw --tf $F/good.tf \
        --crop 1:4,1:3,1:3 --stats
    cp "$T/out.png" "$T/crop_box.png"
    grep -q '"crop":\[\[1,4\],\[1,3\],\[1,3\]\]' "$T/stdout" && grep -q '"dims":\[3,2,2\]' "$T/stdout" \
        && ok || bad "--crop in --stats: $(head -c 300 "$T/stdout")"
    run "the box as its own file" $S --volume "$T/box_3x2x2_uint8.raw" --tf $F/good.tf
    same "--crop == a file of the box's voxels" "$T/crop_box.png" "$T/out.png"
fi
if command -v python3 >/dev/null 2>&1; then
    run "--crop with a preset" $S --crop 0:16,0:16,0:16 --stats; cp "$T/stdout" "$T/c1.json"
    run "no crop" $S --stats; cp "$T/stdout" "$T/c0.json"
    python3 - "$T/c0.json" "$T/c1.json" <<'PY' && ok || bad "--crop: the preset's range"
import json, sys
whole, box = (json.load(open(p)) for p in sys.argv[1:])
# the box's own range is narrower, its preset still spans the whole volume's
assert box["settings"]["tf_range"] == whole["settings"]["value_range"], box["settings"]
assert box["settings"]["value_range"] != whole["settings"]["value_range"]
assert box["settings"]["dims"] == [16, 16, 16]
PY
fi
reject "--crop past the end" "goes past the volume's 64 voxels" $S --crop 0:65,0:64,0:64 $O
reject "--crop empty" "each start below its end" $S --crop 3:3,0:64,0:64 $O
reject "--crop malformed" "expected X0:X1,Y0:Y1,Z0:Z1" $S --crop 0:4,0:4 $O

# --info: the volume's facts as JSON, nothing rendered; the same samples in
# two formats have the same fingerprint, a crop its own dims
if command -v python3 >/dev/null 2>&1; then
    rm -f "$T/out.png"
    "$R" --info --volume $F/tiny.mhd >"$T/i1.json" 2>"$T/err" &&
        "$R" --info --volume $F/tiny_5x4x3_uint16.raw >"$T/i2.json" 2>>"$T/err" &&
        "$R" --info --volume $F/tiny_5x4x3_uint16.raw --crop 1:3,0:4,0:3 >"$T/i3.json" 2>>"$T/err" &&
        python3 - "$T/i1.json" "$T/i2.json" "$T/i3.json" <<'PY' && ok || bad "--info: $(cat "$T/err")"
import json, sys
mhd, raw, box = (json.load(open(p)) for p in sys.argv[1:])
assert mhd["format"] == "metaimage" and raw["format"] == "raw", (mhd, raw)
assert mhd["dims"] == raw["dims"] == [5, 4, 3] and mhd["type"] == raw["type"] == "uint16"
assert mhd["fingerprint"] == raw["fingerprint"] and mhd["spacing"] == [2, 2, 4]
assert box["dims"] == [2, 4, 3] and box["crop"] == [[1, 3], [0, 4], [0, 3]]
assert box["fingerprint"] != raw["fingerprint"] and raw["bytes"] == 120
PY
    [ ! -e "$T/out.png" ] || bad "--info wrote an image"
fi
reject "--info with -o" "renders nothing" --info $O
reject "--info of a missing file" "cannot open" --info --volume $F/no_such.raw

# -o - is standard output
if "$R" $S -o - >"$T/dash.png" 2>"$T/err"; then ok; else bad "-o -: $(cat "$T/err")"; fi
same "-o - writes the PNG to standard output" "$T/plain.png" "$T/dash.png"
[ ! -e ./- ] && ok || bad "-o - made a file named -"
reject "--stats with -o -" "is standard output" $S --stats -o -
reject "--index -" "--index: expected a file name" $S --index - $O

# a failing run leaves an existing output file as it was
echo OLD >"$T/keep.png"
"$R" $S --volume $F/bad_truncated.nrrd -o "$T/keep.png" 2>/dev/null
[ $? -ne 0 ] && [ "$(cat "$T/keep.png")" = OLD ] && ok || bad "existing output changed by a failed run"

echo "cli.sh: $pass passed, $fail failed"
[ $fail -eq 0 ]

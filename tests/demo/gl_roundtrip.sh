#!/bin/sh
# The GL upload/read-back path alone (no renderer): a synthetic RGBA image
# through headless EGL and OSMesa must come back byte for byte
# (tests/demo/test_gl_roundtrip.c).
B=${B:-build}
status=0
for p in egl osmesa; do
    "$B/demo/test_gl_roundtrip" $p || status=1
done
exit $status

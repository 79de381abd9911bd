#!/bin/sh
# The FFI test: Python ctypes against the shared library, compared with the
# C render of the same scene. Skips (with a message) only outside CI when
# python3 is missing.
set -u
B=${B:-build}
if ! command -v python3 >/dev/null 2>&1; then
    if [ "${CI:-}" = true ]; then echo "ffi: python3 missing in CI"; exit 1; fi
    echo "SKIP ffi: python3 not installed"; exit 0
fi
"$B/tests/ffi_reference" "$B/ffi_reference.rgba" || { echo "ffi: C reference failed"; exit 1; }
python3 tests/ffi_ctypes.py "$B/libwavecast.so" "$B/ffi_reference.rgba"

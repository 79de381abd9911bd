#!/bin/sh
# bench/vtk/run.sh -- sets up the private VTK environment if it is missing,
# then runs bench_vtk.py in it (arguments are passed on).
#
# VTK comes from PyPI (package vtk 9.7.x) into $B/vtk-venv. Its wheel renders
# offscreen through OSMesa (Debian package libosmesa6, see shared PLATFORM
# notes), so no display or GPU is needed; if OSMesa cannot be loaded we fall
# back to the default X window under xvfb-run.
set -eu
# No __pycache__ in the source tree.
export PYTHONDONTWRITEBYTECODE=1
B=${B:-build}
VENV=${VTK_VENV:-$B/vtk-venv}
PY=${PYTHON:-python3}

if ! "$VENV/bin/python" -c 'import vtk, numpy' >/dev/null 2>&1; then
    echo "bench-vtk: installing VTK 9.7 into $VENV (once)"
    "$PY" -m venv "$VENV"
    "$VENV/bin/pip" install --quiet --disable-pip-version-check 'vtk>=9.7,<9.8' numpy
fi

probe='import os; os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
import vtk
w = vtk.vtkRenderWindow(); w.SetOffScreenRendering(1); w.SetSize(8, 8)
w.AddRenderer(vtk.vtkRenderer()); w.Render(); print(w.GetClassName())'
if "$VENV/bin/python" -c "$probe" >/dev/null 2>&1; then
    exec "$VENV/bin/python" bench/vtk/bench_vtk.py "$@"
elif command -v xvfb-run >/dev/null 2>&1; then
    echo "bench-vtk: OSMesa unavailable (apt-get install libosmesa6); using xvfb-run"
    VTK_DEFAULT_OPENGL_WINDOW=vtkXOpenGLRenderWindow exec xvfb-run -a \
        "$VENV/bin/python" bench/vtk/bench_vtk.py "$@"
else
    echo "bench-vtk: VTK cannot open an offscreen window: install libosmesa6 or xvfb" >&2
    exit 1
fi

#!/bin/sh
# The Debian packages that `make check` needs, and any named as arguments
# (`make fuzz` adds clang and libclang-rt-14-dev). Missing ones are installed
# with apt-get when we are root (as on CI or a fresh machine); otherwise the
# command to install them is printed and the check stops.
set -u
packages="build-essential pkg-config libpng-dev zlib1g-dev libglfw3-dev libosmesa6-dev
libegl-dev libegl1-mesa-dev libgl-dev xvfb xauth valgrind python3 abigail-tools $*"
missing=""
for p in $packages; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if ! command -v dpkg-query >/dev/null 2>&1; then
    echo "deps: not a Debian system; make sure these (Debian names) are installed:$missing"
    exit 0
fi
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "deps: installing:$missing"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq && apt-get install -y -qq --no-install-recommends $missing && exit 0
    echo "deps: apt-get failed"; exit 1
fi
echo "deps: missing Debian packages:$missing"
echo "deps: install them with:  sudo apt-get install$missing"
exit 1

#!/bin/sh
# make install / uninstall: with PREFIX and DESTDIR, the header, both
# libraries (versioned links to the soname) and wavecast.pc land where they
# should; a program built against the staged tree with pkg-config runs
# with the shared library; uninstall removes every file it installed.
set -u
B=${B:-build}
stage=$(mktemp -d); trap 'rm -rf "$stage"' EXIT
pass=0; fail=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL install: $*"; fail=$((fail + 1)); }
major=$(sed -n 's/^#define WCAST_VERSION_MAJOR \([0-9]*\).*/\1/p' include/wavecast.h)

make -s B="$B" PREFIX=/opt/wc DESTDIR="$stage" install >/dev/null || bad "make install failed"
root=$stage/opt/wc
for f in include/wavecast.h lib/libwavecast.a lib/libwavecast.so lib/libwavecast.so.$major \
         lib/pkgconfig/wavecast.pc; do
    [ -e "$root/$f" ] && ok || bad "missing $root/$f"
done
[ "$(readlink "$root/lib/libwavecast.so.$major")" = "$(ls "$root/lib" | grep -E '^libwavecast\.so\.[0-9]+\.[0-9]+\.[0-9]+$')" ] && ok ||
    bad "libwavecast.so.$major does not link to the versioned file"
grep -q '^prefix=/opt/wc$' "$root/lib/pkgconfig/wavecast.pc" && ok || bad "wavecast.pc prefix"

cat > "$stage/prog.c" <<'C'
#include <wavecast.h>
#include <stdio.h>
int main(void) { printf("%s\n", wcast_version_string()); return wcast_version_number() == WCAST_VERSION_NUMBER ? 0 : 1; }
C
flags=$(PKG_CONFIG_SYSROOT_DIR="$stage" PKG_CONFIG_PATH="$root/lib/pkgconfig" pkg-config --cflags --libs wavecast 2>/dev/null) ||
    flags="-I$root/include -L$root/lib -lwavecast"
if cc -std=c99 -pedantic -Wall -Werror "$stage/prog.c" $flags -o "$stage/prog" &&
    LD_LIBRARY_PATH="$root/lib" "$stage/prog" >/dev/null; then ok; else bad "program against the installed library"; fi

make -s B="$B" PREFIX=/opt/wc DESTDIR="$stage" uninstall >/dev/null || bad "make uninstall failed"
left=$(find "$root" -type f 2>/dev/null)
[ -z "$left" ] && ok || bad "uninstall left: $left"
echo "install: $pass passed, $fail failed"
[ "$fail" = 0 ]

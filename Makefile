# wavecast -- GNU Makefile.
#   make            static and shared library
#   make demo       build and run the demo on the built-in volume
#   make check      build and run every test (see tests/run.sh)
#   make install    PREFIX=/usr/local DESTDIR= libdir=$(PREFIX)/lib
#   V=1             show the commands
# User CFLAGS/CPPFLAGS/LDFLAGS are respected; warnings are errors.

VERSION_MAJOR := $(shell sed -n 's/^\#define WCAST_VERSION_MAJOR \([0-9]*\).*/\1/p' include/wavecast.h)
VERSION_MINOR := $(shell sed -n 's/^\#define WCAST_VERSION_MINOR \([0-9]*\).*/\1/p' include/wavecast.h)
VERSION_PATCH := $(shell sed -n 's/^\#define WCAST_VERSION_PATCH \([0-9]*\).*/\1/p' include/wavecast.h)
VERSION       := $(VERSION_MAJOR).$(VERSION_MINOR).$(VERSION_PATCH)

PREFIX     ?= /usr/local
exec_prefix ?= $(PREFIX)
libdir     ?= $(exec_prefix)/lib
includedir ?= $(PREFIX)/include
bindir     ?= $(exec_prefix)/bin
pkgconfigdir ?= $(libdir)/pkgconfig
DESTDIR    ?=

CC       ?= cc
CFLAGS   ?= -O2 -g
WARNINGS := -Wall -Wextra -pedantic -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes
STD      := -std=c99
ALL_CFLAGS := $(STD) $(WARNINGS) -fvisibility=hidden -fPIC $(CFLAGS)
ALL_CPPFLAGS := -Iinclude $(CPPFLAGS)
LIBS     := -lm -lpthread

ifeq ($(V),1)
Q :=
else
Q := @
endif

B ?= build
SONAME   := libwavecast.so.$(VERSION_MAJOR)
SHARED   := $(B)/libwavecast.so.$(VERSION)
STATIC   := $(B)/libwavecast.a

LIB_SRC  := $(sort $(wildcard lib/*.c))
LIB_OBJ  := $(patsubst lib/%.c,$(B)/lib/%.o,$(LIB_SRC))
TEST_SRC := $(sort $(wildcard tests/test_*.c))
TEST_BIN := $(patsubst tests/%.c,$(B)/tests/%,$(TEST_SRC))
# Programs and tests may use the built-in demo volume.
BUILTIN_OBJ := $(B)/demo/builtin.o

.PHONY: all lib demo deps check check-run check-quick tests install uninstall clean bench
all: lib
lib: $(STATIC) $(SHARED) $(B)/wavecast.pc

$(B)/lib/%.o: lib/%.c include/wavecast.h $(wildcard lib/*.h)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CPPFLAGS) $(ALL_CFLAGS) -c $< -o $@

$(STATIC): $(LIB_OBJ)
	@$(if $(Q),echo "  AR      $@")
	$(Q)rm -f $@ && $(AR) rcs $@ $^

$(SHARED): $(LIB_OBJ)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) -shared -Wl,-soname,$(SONAME) $(ALL_CFLAGS) $(LDFLAGS) $^ -o $@ $(LIBS)
	$(Q)ln -sf $(notdir $(SHARED)) $(B)/$(SONAME)
	$(Q)ln -sf $(notdir $(SHARED)) $(B)/libwavecast.so

PC_SED = sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(libdir)|' \
	    -e 's|@INCLUDEDIR@|$(includedir)|' -e 's|@VERSION@|$(VERSION)|'
$(B)/wavecast.pc: wavecast.pc.in include/wavecast.h
	@mkdir -p $(@D)
	$(Q)$(PC_SED) $< > $@

$(B)/demo/%.o: demo/%.c include/wavecast.h
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CPPFLAGS) -Idemo $(ALL_CFLAGS) -D_POSIX_C_SOURCE=200809L -c $< -o $@

# Tests link the objects statically so they may reach internal functions.
$(B)/tests/%: tests/%.c tests/check.h $(STATIC) $(BUILTIN_OBJ)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CPPFLAGS) -Ilib -Idemo -Itests $(ALL_CFLAGS) -D_POSIX_C_SOURCE=200809L \
	    $< $(BUILTIN_OBJ) $(STATIC) $(LDFLAGS) $(LIBS) -o $@

# The main job writes PNG when libpng is there, else PPM: `make demo` needs
# only a C compiler. The test compile (with demo/demo.mk's libpng flags) runs
# when the demo is built, once: the first expansion keeps its answer.
DEMO_HAS_PNG = $(eval DEMO_HAS_PNG := $(shell printf '\043include <png.h>\nint main(void) { return png_access_version_number() == 0; }\n' | \
    $(CC) -x c - -o /dev/null $(DEMO_PKG_CFLAGS) $(DEMO_PNG_LIBS) >/dev/null 2>&1 && echo 1))$(DEMO_HAS_PNG)
$(B)/wavecast-demo: demo/wavecast-demo.c demo/font.c demo/font.h demo/falsecolor.c demo/falsecolor.h \
                    demo/png_write.c demo/png_io.h $(BUILTIN_OBJ) $(STATIC)
	@$(if $(Q),echo "  CC      $<$(if $(DEMO_HAS_PNG),, (no libpng: PPM images))")
	$(Q)$(CC) $(ALL_CPPFLAGS) -Idemo $(ALL_CFLAGS) -D_POSIX_C_SOURCE=200809L \
	    $(if $(DEMO_HAS_PNG),-DWCAST_DEMO_PNG $(DEMO_PKG_CFLAGS)) \
	    $< demo/font.c demo/falsecolor.c $(if $(DEMO_HAS_PNG),demo/png_write.c) $(BUILTIN_OBJ) \
	    $(STATIC) $(LDFLAGS) $(if $(DEMO_HAS_PNG),$(DEMO_PNG_LIBS)) $(LIBS) -o $@

# The public header must compile as C++ too.
CXX ?= c++
TEST_BIN += $(B)/tests/header_cxx
$(B)/tests/header_cxx: tests/header_cxx.cpp include/wavecast.h $(STATIC)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CXX     $<")
	$(Q)$(CXX) -std=c++11 -Wall -Wextra -pedantic -Werror -Iinclude $< $(STATIC) $(LDFLAGS) $(LIBS) -o $@

# The C half of the FFI test (tests/ffi.sh).
$(B)/tests/ffi_reference: tests/ffi_reference.c tests/ffi_scene.h $(STATIC)
	@mkdir -p $(@D)
	$(Q)$(CC) $(ALL_CPPFLAGS) -Itests $(ALL_CFLAGS) $< $(STATIC) $(LDFLAGS) $(LIBS) -o $@


# The demo programs of demo/ (CLI, GL viewer) bring their own rules, and so
# do the benchmarks (make bench, not part of make check).
-include demo/demo.mk
-include bench/bench.mk
-include bench/vtk/vtk.mk
-include bench/perf.mk
-include bench/caster.mk
-include bench/view.mk
include tests/fuzz/fuzz.mk

tests: $(TEST_BIN) $(B)/tests/ffi_reference $(FUZZ_REPLAY)

# make demo and make check build with one job per CPU, unless make already
# runs jobs (-j).
JOBS ?= $(shell nproc 2>/dev/null || echo 1)
PARALLEL = $(if $(findstring jobserver,$(MAKEFLAGS)),,-j$(JOBS))

demo:
	$(Q)$(MAKE) --no-print-directory $(PARALLEL) $(B)/wavecast-demo
	$(B)/wavecast-demo --out $(B)/demo-out

# Unit tests, then the ABI, the demo programs' scripts, the unit tests built
# without the SIMD paths, and the same tests under ASan+UBSan, valgrind and
# (threads) TSan.
CHECK_SCRIPTS := tests/abi.sh tests/install.sh tests/ffi.sh tests/bench_notes.sh tests/fuzz/replay.sh $(DEMO_CHECK_SCRIPTS) tests/portable.sh tests/sanitize.sh tests/valgrind.sh tests/tsan.sh
# Installs missing Debian packages when root (tests/deps.sh), so make check
# works on a fresh machine with nothing done before it.
deps:
	$(Q)sh tests/deps.sh

check: deps
	$(Q)$(MAKE) --no-print-directory $(PARALLEL) check-run

check-run: lib tests $(DEMO_CHECK_DEPS)
	$(Q)B=$(B) sh tests/run.sh $(TEST_BIN) $(CHECK_SCRIPTS)

# The unit tests alone (fast).
check-quick: lib tests
	$(Q)B=$(B) sh tests/run.sh $(TEST_BIN)

install: lib
	install -d $(DESTDIR)$(libdir) $(DESTDIR)$(includedir) $(DESTDIR)$(pkgconfigdir)
	install -m 644 include/wavecast.h $(DESTDIR)$(includedir)/wavecast.h
	install -m 644 $(STATIC) $(DESTDIR)$(libdir)/libwavecast.a
	install -m 755 $(SHARED) $(DESTDIR)$(libdir)/$(notdir $(SHARED))
	ln -sf $(notdir $(SHARED)) $(DESTDIR)$(libdir)/$(SONAME)
	ln -sf $(notdir $(SHARED)) $(DESTDIR)$(libdir)/libwavecast.so
	$(PC_SED) wavecast.pc.in > $(DESTDIR)$(pkgconfigdir)/wavecast.pc

uninstall:
	rm -f $(DESTDIR)$(includedir)/wavecast.h $(DESTDIR)$(libdir)/libwavecast.a \
	      $(DESTDIR)$(libdir)/$(notdir $(SHARED)) $(DESTDIR)$(libdir)/$(SONAME) \
	      $(DESTDIR)$(libdir)/libwavecast.so $(DESTDIR)$(pkgconfigdir)/wavecast.pc

clean:
	rm -rf $(B)

# demo/demo.mk -- the demo programs (wavecast-render, wavecast-view), their
# helpers and tests. Included by the top Makefile; uses its B, STATIC,
# ALL_CPPFLAGS, ALL_CFLAGS, LDFLAGS, LIBS and Q.
#
# Needs (Debian): libpng-dev zlib1g-dev libglfw3-dev libegl-dev libosmesa6-dev;
# the GLFW test also xvfb and xauth.

DEMO_PKG_CFLAGS := $(shell pkg-config --cflags libpng zlib 2>/dev/null)
DEMO_PNG_LIBS   := $(shell pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz)
DEMO_GL_CFLAGS  := $(shell pkg-config --cflags glfw3 egl osmesa 2>/dev/null)
DEMO_GL_LIBS    := $(shell pkg-config --libs glfw3 egl osmesa 2>/dev/null || echo -lglfw -lEGL -lOSMesa)

DEMO_HDRS := $(wildcard demo/*.h) include/wavecast.h
DEMO_CC = $(CC) $(ALL_CPPFLAGS) -Idemo $(DEMO_PKG_CFLAGS) $(ALL_CFLAGS) -D_POSIX_C_SOURCE=200809L

# Demo helper objects (the lead's pattern rule compiles demo/%.c; these
# add the header dependencies it does not know about).
DEMO_IO_OBJ := $(B)/demo/volume_io.o $(B)/demo/tf_io.o $(B)/demo/png_write.o $(B)/demo/png_read.o
$(DEMO_IO_OBJ) $(B)/demo/scene.o $(B)/demo/gl_present.o $(B)/demo/gl_context.o: $(DEMO_HDRS)
$(B)/demo/gl_present.o $(B)/demo/gl_context.o: ALL_CPPFLAGS += $(DEMO_GL_CFLAGS)

$(B)/demo/test_demo_io: tests/demo/test_demo_io.c tests/check.h $(DEMO_IO_OBJ) $(B)/demo/falsecolor.o $(DEMO_HDRS)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(DEMO_CC) -Itests $< $(DEMO_IO_OBJ) $(B)/demo/falsecolor.o $(LDFLAGS) $(DEMO_PNG_LIBS) $(LIBS) -o $@


DEMO_RENDER_OBJ := $(B)/demo/scene.o $(B)/demo/falsecolor.o $(DEMO_IO_OBJ) $(BUILTIN_OBJ)
$(B)/demo/falsecolor.o: $(DEMO_HDRS)

$(B)/wavecast-render: demo/wavecast-render.c $(DEMO_RENDER_OBJ) $(STATIC) $(DEMO_HDRS)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(DEMO_CC) $< $(DEMO_RENDER_OBJ) $(STATIC) $(LDFLAGS) $(DEMO_PNG_LIBS) $(LIBS) -o $@

DEMO_GL_OBJ := $(B)/demo/gl_present.o $(B)/demo/gl_context.o

$(B)/wavecast-view: demo/wavecast-view.c $(DEMO_RENDER_OBJ) $(DEMO_GL_OBJ) $(STATIC) $(DEMO_HDRS)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(DEMO_CC) $(DEMO_GL_CFLAGS) $< $(DEMO_RENDER_OBJ) $(DEMO_GL_OBJ) $(STATIC) $(LDFLAGS) \
	    $(DEMO_GL_LIBS) $(DEMO_PNG_LIBS) $(LIBS) -o $@

$(B)/demo/test_gl_roundtrip: tests/demo/test_gl_roundtrip.c tests/check.h $(DEMO_GL_OBJ) $(DEMO_HDRS)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(DEMO_CC) $(DEMO_GL_CFLAGS) -Itests $< $(DEMO_GL_OBJ) $(LDFLAGS) $(DEMO_GL_LIBS) -o $@

# Small PNG tools for the tests and the README figure.
$(B)/demo/pngcmp: demo/pngcmp.c $(B)/demo/png_read.o $(B)/demo/png_write.o $(DEMO_HDRS)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(DEMO_CC) $< $(B)/demo/png_read.o $(B)/demo/png_write.o $(LDFLAGS) $(DEMO_PNG_LIBS) -o $@

DEMO_CHECK_DEPS := $(B)/demo/test_demo_io $(B)/demo/test_gl_roundtrip $(B)/demo/pngcmp \
    $(B)/wavecast-render $(B)/wavecast-view $(B)/wavecast-demo
DEMO_CHECK_SCRIPTS := tests/demo/io.sh tests/demo/gl_roundtrip.sh tests/demo/cli.sh \
    tests/demo/gl_present.sh tests/demo/view_bench.sh tests/demo/demo.sh

.PHONY: demo-programs
demo-programs: $(B)/wavecast-render $(B)/wavecast-view $(B)/demo/pngcmp

# Regenerates docs/neghip-E.png (needs ../shared/data and python3).
.PHONY: demo-figure
demo-figure: demo-programs
	sh demo/make_readme_figure.sh $(B)

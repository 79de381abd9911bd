# bench/view.mk -- `make bench-view`: the GL viewer's frames per second
# while orbiting the built-in 256^3 volume at 512x512 on 2 threads, in a
# GLFW window under xvfb-run and headless EGL (bench/view.sh, issue 5
# target 5). Not part of make check. Included by the top Makefile.
#   make bench-view                          rewrites bench/view.md (~1.5 min)
#   make bench-view VIEW_BENCH_SECONDS=10    longer orbits

.PHONY: bench-view
VIEW_BENCH_SECONDS ?= 5
VIEW_BENCH_MD ?= bench/view.md
VIEW_BENCH_REVISION ?= $(shell git rev-parse --short HEAD 2>/dev/null || echo unknown)$(shell \
    git diff --quiet HEAD -- lib include demo bench/view.sh 2>/dev/null || echo -modified)

bench-view: $(B)/wavecast-view
	$(Q)sh bench/view.sh $(B)/wavecast-view $(VIEW_BENCH_MD) $(VIEW_BENCH_SECONDS) \
	    "$(VIEW_BENCH_REVISION)"

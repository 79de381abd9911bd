# bench/bench.mk -- `make bench`: the paper's Table 1, Table 2 and Fig. 4 from
# our library, against simpler methods (bench/paper_bench.c). Not part of
# make check. Included by the top Makefile (-include bench/bench.mk).
#   make bench                         full run (~10 min on 2 cores): rewrites bench/paper.md,
#                                      bench/paper.csv, docs/fig4*.png, docs/quality_speed.png
#   make bench-quick                   a short run into $(B)/bench-quick/, leaves the
#                                      committed report alone
#   make bench-notes                   puts bench/discussion.md into bench/paper.md in place
#                                      of the copy the last run embedded (no measuring)
#   make bench BENCH_ARGS="--errors 0,1,3,5,10,20"   extra options (paper_bench --help)
# The plot needs gnuplot (not needed by make check); without it the step is skipped.

.PHONY: bench-quick bench-notes
BENCH_ARGS ?=
# Named in the report; override when running from an export without .git.
# "-modified" when lib/, include/, demo/builtin.c or this benchmark differ from that commit.
BENCH_REVISION ?= $(shell git rev-parse --short HEAD 2>/dev/null || echo unknown)$(shell \
    git diff --quiet HEAD -- lib include demo/builtin.c $(BENCH_SRC) bench/bench.mk 2>/dev/null \
    || echo -modified)
BENCH_BIN := $(B)/bench/paper_bench
BENCH_SRC := bench/paper_bench.c bench/bench_png.c demo/font.c
# The benchmark always builds with -O2 (after the user's CFLAGS, so it wins).
BENCH_CFLAGS := $(ALL_CFLAGS) -O2

$(BENCH_BIN): $(BENCH_SRC) bench/bench_png.h demo/font.h include/wavecast.h \
              demo/builtin.h $(BUILTIN_OBJ) $(STATIC)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $@")
	$(Q)$(CC) $(ALL_CPPFLAGS) -Idemo -Ibench $(BENCH_CFLAGS) -D_POSIX_C_SOURCE=200809L \
	    -DBENCH_CFLAGS='"$(strip $(CFLAGS))"' $(BENCH_SRC) $(BUILTIN_OBJ) $(STATIC) \
	    $(LDFLAGS) -lz $(LIBS) -o $@

# $(1): output dir for data; $(2): report; $(3): CSV; $(4): fig4; $(5): fig4 footprint;
# $(6): plot PNG; $(7): extra arguments.
define bench_run
	@mkdir -p $(1) $(dir $(2)) $(dir $(4)) $(dir $(6))
	$(Q){ lscpu 2>/dev/null | head -n 12 || uname -a; echo; date -u; } > $(1)/machine.txt
	$(Q)$(BENCH_BIN) --machine $(1)/machine.txt --discussion bench/discussion.md \
	    --md $(2) --csv $(3) --fig4 $(4) --fig4-footprint $(5) \
	    --plot-data $(1)/plot --plot-png $(6) --revision "$(BENCH_REVISION)" $(7)
	$(Q)if command -v gnuplot >/dev/null 2>&1; then \
	    gnuplot -e "panels='$(1)/plot.gp'; outfile='$(6)'" bench/plot.gp && echo "wrote $(6)"; \
	else echo "gnuplot not found: $(6) not made"; fi
endef

bench: $(BENCH_BIN)
	$(call bench_run,$(B)/bench,bench/paper.md,bench/paper.csv,docs/fig4.png,docs/fig4_footprint.png,docs/quality_speed.png,$(BENCH_ARGS))

bench-quick: $(BENCH_BIN)
	$(call bench_run,$(B)/bench-quick,$(B)/bench-quick/paper.md,$(B)/bench-quick/paper.csv,$(B)/bench-quick/fig4.png,$(B)/bench-quick/fig4_footprint.png,$(B)/bench-quick/quality_speed.png,--quick $(BENCH_ARGS))

bench-notes:
	$(Q)sh bench/embed_notes.sh bench/paper.md bench/discussion.md

# bench/caster.mk -- `make bench-caster`: the ray caster's samples/s per core,
# skipping/adaptive/shading variants and 1-vs-2-thread scaling
# (bench/caster_bench.c, issue 5). Not part of make check. Included by the
# top Makefile (-include bench/caster.mk).
#   make bench-caster                          rewrites bench/caster.md (a few minutes; the
#                                              first run also generates the 256^3 volume,
#                                              ~8 s, cached in $(B)/bench/)
#   make bench-caster CASTER_BENCH_ARGS="--quick --reps 3"   64^3 only (see --help)

.PHONY: bench-caster
CASTER_BENCH_ARGS ?=
CASTER_BENCH_BIN := $(B)/bench/caster_bench
CASTER_BENCH_MD ?= bench/caster.md
CASTER_BENCH_REVISION ?= $(shell git rev-parse --short HEAD 2>/dev/null || echo unknown)$(shell \
    git diff --quiet HEAD -- lib include demo/builtin.c bench/caster_bench.c 2>/dev/null || echo -modified)
CASTER_BENCH_MACHINE ?= $(shell lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -n 1), \
    $(shell nproc 2>/dev/null || echo ?) CPUs, load $(shell cut -d' ' -f1-3 /proc/loadavg 2>/dev/null), \
    $(shell $(CC) --version 2>/dev/null | head -n 1), CFLAGS $(strip $(CFLAGS))

# Always -O2 (after the user's CFLAGS, so it wins), like the other benchmarks.
$(CASTER_BENCH_BIN): bench/caster_bench.c include/wavecast.h demo/builtin.h $(BUILTIN_OBJ) $(STATIC)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $@")
	$(Q)$(CC) $(ALL_CPPFLAGS) -Idemo $(ALL_CFLAGS) -O2 -D_POSIX_C_SOURCE=200809L \
	    $< $(BUILTIN_OBJ) $(STATIC) $(LDFLAGS) $(LIBS) -o $@

bench-caster: $(CASTER_BENCH_BIN)
	$(Q)$(CASTER_BENCH_BIN) --cache $(B)/bench --md $(CASTER_BENCH_MD) \
	    --machine "$(strip $(CASTER_BENCH_MACHINE))" --revision "$(CASTER_BENCH_REVISION)" \
	    --command "$(strip make bench-caster $(CASTER_BENCH_ARGS))" $(CASTER_BENCH_ARGS)

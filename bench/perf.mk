# bench/perf.mk -- `make bench-index`: analysis and index build times and
# memory (bench/index_bench.c, issue 5 targets 3 and 4). Not part of make
# check nor of make bench. Included by the top Makefile (-include bench/perf.mk).
#   make bench-index                    rewrites bench/index.md (~1 min; the first run
#                                       also generates the 256^3 volume, ~8 s, cached
#                                       in $(B)/bench/)
#   make bench-index INDEX_BENCH_ARGS="--sizes 64 --no-rss"   extra options (--help)

.PHONY: bench-index
INDEX_BENCH_ARGS ?=
INDEX_BENCH_BIN := $(B)/bench/index_bench
INDEX_BENCH_REVISION ?= $(shell git rev-parse --short HEAD 2>/dev/null || echo unknown)$(shell \
    git diff --quiet HEAD -- lib include demo/builtin.c bench/index_bench.c 2>/dev/null || echo -modified)
INDEX_BENCH_MACHINE ?= $(shell lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -n 1), \
    $(shell nproc 2>/dev/null || echo ?) CPUs, load $(shell cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)

# Always -O2 (after the user's CFLAGS, so it wins), like the other benchmarks.
$(INDEX_BENCH_BIN): bench/index_bench.c include/wavecast.h demo/builtin.h $(BUILTIN_OBJ) $(STATIC)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $@")
	$(Q)$(CC) $(ALL_CPPFLAGS) -Idemo $(ALL_CFLAGS) -O2 -D_POSIX_C_SOURCE=200809L \
	    $< $(BUILTIN_OBJ) $(STATIC) $(LDFLAGS) $(LIBS) -o $@

bench-index: $(INDEX_BENCH_BIN)
	$(Q)$(INDEX_BENCH_BIN) --cache $(B)/bench --md bench/index.md \
	    --machine "$(strip $(INDEX_BENCH_MACHINE))" --revision "$(INDEX_BENCH_REVISION)" \
	    --command "$(strip make bench-index $(INDEX_BENCH_ARGS))" $(INDEX_BENCH_ARGS)

# Fuzz targets: each tests/fuzz/fuzz_NAME.c builds twice --
#   $(B)/fuzz/replay_NAME   plain program replaying fixtures/fuzz/NAME/ (make check)
#   $(B)/fuzz/libfuzzer_NAME  clang libFuzzer + ASan + UBSan binary (make fuzz)
FUZZ_TARGETS := api index_load readers tf
FUZZ_REPLAY  := $(patsubst %,$(B)/fuzz/replay_%,$(FUZZ_TARGETS))
FUZZ_SECONDS ?= 60
FUZZ_CC      ?= clang
FUZZ_FLAGS   := -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
                -std=c99 -D_POSIX_C_SOURCE=200809L -Iinclude -Ilib -Idemo -Itests/fuzz
# The readers live in demo/ and need zlib.
FUZZ_EXTRA_readers := demo/volume_io.c
FUZZ_LIBS_readers  := -lz
FUZZ_EXTRA_tf := demo/tf_io.c

$(B)/fuzz/replay_%: tests/fuzz/fuzz_%.c tests/fuzz/replay.c tests/fuzz/fuzz_common.c tests/fuzz/fuzz.h $(STATIC)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $@")
	$(Q)$(CC) $(ALL_CPPFLAGS) -Ilib -Idemo -Itests/fuzz $(ALL_CFLAGS) -D_POSIX_C_SOURCE=200809L \
	    $< tests/fuzz/replay.c tests/fuzz/fuzz_common.c $(FUZZ_EXTRA_$*) $(STATIC) \
	    $(LDFLAGS) $(FUZZ_LIBS_$*) $(LIBS) -o $@

# The library is compiled once for all targets, one object per file (so
# make -j compiles the packet loops side by side), instrumented for
# coverage and the sanitizers; each target links it with its own driver.
FUZZ_LIB_FLAGS := -g -O1 -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all \
                  -std=c99 -Iinclude
FUZZ_LIB_OBJ := $(patsubst lib/%.c,$(B)/fuzz/lib/%.o,$(LIB_SRC))
# (kept after the build, so the next make fuzz relinks only)
.SECONDARY: $(FUZZ_LIB_OBJ)
$(B)/fuzz/lib/%.o: lib/%.c include/wavecast.h $(wildcard lib/*.h)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CLANG   $<")
	$(Q)$(FUZZ_CC) $(FUZZ_LIB_FLAGS) -c $< -o $@

$(B)/fuzz/libfuzzer_%: tests/fuzz/fuzz_%.c tests/fuzz/fuzz_common.c tests/fuzz/fuzz.h $(FUZZ_LIB_OBJ)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CLANG   $@")
	$(Q)$(FUZZ_CC) $(FUZZ_FLAGS) $< tests/fuzz/fuzz_common.c $(FUZZ_EXTRA_$*) $(FUZZ_LIB_OBJ) \
	    $(FUZZ_LIBS_$*) -lm -lpthread -o $@

fuzz-replay: $(FUZZ_REPLAY)

# clang with libFuzzer (Debian 12: clang 14), installed like make check's
# packages when missing (tests/deps.sh); skipped when FUZZ_CC is another
# compiler, which is then the caller's to provide.
FUZZ_DEBIAN_PACKAGES := clang libclang-rt-14-dev
fuzz-deps:
	$(Q)if [ "$(FUZZ_CC)" = clang ]; then sh tests/deps.sh $(FUZZ_DEBIAN_PACKAGES); fi

# Runs each target for FUZZ_SECONDS on a scratch copy of its seed corpus.
# (The deps first, then the build, as make check does.)
fuzz: fuzz-deps
	$(Q)$(MAKE) --no-print-directory $(PARALLEL) fuzz-run

fuzz-run: $(patsubst %,$(B)/fuzz/libfuzzer_%,$(FUZZ_TARGETS))
	@for t in $(FUZZ_TARGETS); do \
	    mkdir -p $(B)/fuzz/corpus_$$t && cp -n fixtures/fuzz/$$t/* $(B)/fuzz/corpus_$$t/ 2>/dev/null; \
	    echo "== fuzzing $$t for $(FUZZ_SECONDS) s"; \
	    if (cd $(B)/fuzz && ./libfuzzer_$$t -max_total_time=$(FUZZ_SECONDS) -timeout=10 \
	        -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=8192 -print_final_stats=1 \
	        corpus_$$t > fuzz_$$t.log 2>&1); then \
	        grep -E "^Done|number_of_executed_units|peak_rss" $(B)/fuzz/fuzz_$$t.log; \
	    else \
	        grep -E -A30 "ERROR|SUMMARY|crash-|leak-|timeout-" $(B)/fuzz/fuzz_$$t.log | head -60; exit 1; \
	    fi; \
	done

.PHONY: fuzz fuzz-deps fuzz-run fuzz-replay

# Seed writers (run by hand; their output is committed).
$(B)/fuzz/make_index_seeds: tests/fuzz/make_index_seeds.c $(STATIC)
	@mkdir -p $(@D)
	$(Q)$(CC) $(ALL_CPPFLAGS) $(ALL_CFLAGS) $< $(STATIC) $(LDFLAGS) $(LIBS) -o $@

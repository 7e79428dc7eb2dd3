# mk/bench.mk — issue 8: the benchmark driver (bench/bench_run.c, the C API
# with step timing and an allocation counter) for `make bench` (bench/run.py).
# `make bench-build` builds it alone; `make bench` builds it through `build`.
.PHONY: bench-build
BENCH_RUN := $(BUILD)/bench/bench_run

$(BENCH_RUN): bench/bench_run.c tests/c/alloc_count.h $(LIBEDL) $(CORE_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< -L$(BUILD)/lib -ledl -Wl,-rpath,'$$ORIGIN/../lib' -lm

# bench_ab: two builds timed against each other in one process (docs/performance.md,
# "Measuring"); it opens them with dlopen, so it links no libedl of its own.
BENCH_AB := $(BUILD)/bench/bench_ab
$(BENCH_AB): bench/bench_ab.c $(CORE_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< -ldl

bench-build: $(BENCH_RUN) $(BENCH_AB)
build: $(BENCH_RUN) $(BENCH_AB)

# make bench-quick: 3 repetitions, 20 s fixed-step windows, a shorter scaling series.
.PHONY: bench-quick
bench-quick: deps build
	@$(PY) bench/run.py --build $(BUILD) --quick

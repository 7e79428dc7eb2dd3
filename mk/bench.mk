# mk/bench.mk — issue 8: the benchmark driver (bench/bench_run.c, the C API
# with step timing and an allocation counter) for `make bench` (bench/run.py).
# `make bench-build` builds it alone; `make bench` builds it through `build`.
.PHONY: bench-build
BENCH_RUN := $(BUILD)/bench/bench_run

$(BENCH_RUN): bench/bench_run.c tests/c/alloc_count.h $(LIBEDL) $(CORE_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< -L$(BUILD)/lib -ledl -Wl,-rpath,'$$ORIGIN/../lib' -lm

bench-build: $(BENCH_RUN)
build: $(BENCH_RUN)

# make bench-quick: 3 repetitions, 20 s fixed-step windows, a shorter scaling series.
.PHONY: bench-quick
bench-quick: deps build
	@$(PY) bench/run.py --build $(BUILD) --quick

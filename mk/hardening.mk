# mk/hardening.mk — issue 9: sanitizer builds, fuzzing, valgrind.
#
#   make test-asan      core, plugins, tools and C tests with ASan+UBSan in
#                       build-asan/ (never touches build/); runs the C tests
#                       and shipped-engine cycle runs under them, leaks on.
#   make fuzz           libFuzzer harnesses (tests/fuzz/) for the CSV reader,
#                       the table loader and the model-file parser, plus the
#                       CAN frame fuzz loop (Python), FUZZ_SECONDS each
#                       (default 60).  Figures in build-fuzz/summary.txt;
#                       crashes of this run in build-fuzz/artifacts/<harness>/
#                       (cleared at each run: copy them to
#                       tests/fuzz-regressions/<harness>/).
#   make test-valgrind  valgrind --leak-check=full on a cycle run of each
#                       shipped engine (normal build).
.PHONY: test-asan asan-build asan-inner fuzz fuzz-build test-valgrind

ASAN_BUILD   := build-asan
ASAN_CFLAGS  := -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
ASAN_ENV     := ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1:fast_unwind_on_malloc=0 \
                UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
                LSAN_OPTIONS=suppressions=$(CURDIR)/tests/fuzz/lsan.supp:print_suppressions=0

# Engine cycle runs shared by test-asan and test-valgrind:
# MODEL|CYCLE|options, '+' standing for a blank in the options.
HARDEN_RUNS := data/engines/we2011/we2011.yaml|tests/data/hardening/we2011_cycle.csv|--dt-out+0.5 \
               data/engines/truck13l/truck13l.yaml|tests/data/hardening/truck13l_cycle.csv|--dt-out+0.5 \
               data/examples/blowdown.yaml|data/examples/blowdown_cycle.csv|--init-given+--dt-out+0.1
HARDEN_RUNS_QUOTED = $(foreach r,$(HARDEN_RUNS),'$(r)')

# The sub-make gets its flags from the environment so the Makefile's own
# "CFLAGS +=" still applies (a command-line CFLAGS would replace it).
asan-build:
	env CFLAGS='$(ASAN_CFLAGS)' $(MAKE) --no-print-directory BUILD=$(ASAN_BUILD) PGO=0 asan-inner

# (evaluated in the sub-make, where BUILD=build-asan)
asan-inner: $(LIBEDL) $(PLUGINS) $(CLIS) $(TEST_PLUGINS) $(CTESTS)

# C tests use paths like build/plugins and data/... from the repository
# root: they run in build-asan/root, a tree of links to the repository with
# build -> build-asan, so they load the instrumented plugins.
test-asan: asan-build
	@root=$(ASAN_BUILD)/root; rm -rf $$root; mkdir -p $$root; \
	for f in $(CURDIR)/* $(CURDIR)/.venv; do \
	  case $$(basename $$f) in build|build-*) ;; *) ln -s $$f $$root/ ;; esac; done; \
	ln -s $(CURDIR)/$(ASAN_BUILD) $$root/build; \
	pass=0; fail=0; failed=""; \
	for t in $(ASAN_BUILD)/tests/test_*; do \
	  n=$$(basename $$t); \
	  if out=$$(cd $$root && env $(ASAN_ENV) EDL_BUILD=build timeout 900 build/tests/$$n 2>&1); then \
	    pass=$$((pass+1)); echo "PASS asan $$n  ($$(echo "$$out" | tail -n1))"; \
	  else fail=$$((fail+1)); failed="$$failed $$n"; echo "FAIL asan $$n"; echo "$$out" | tail -n 40 | sed 's/^/    /'; fi; \
	done; \
	for r in $(HARDEN_RUNS_QUOTED); do \
	  model=$${r%%|*}; rest=$${r#*|}; cyc=$${rest%%|*}; opts=$${rest#*|}; opts=$${opts//+/ }; \
	  [ -f $$model ] && [ -f $$cyc ] || { echo "SKIP asan run $$model (missing)"; continue; }; \
	  out=$(ASAN_BUILD)/run-$$(basename $$model .yaml).csv; \
	  if log=$$(cd $$root && env $(ASAN_ENV) timeout 900 build/bin/edl-run $$model --cycle $$cyc --out $(CURDIR)/$$out $$opts --quiet 2>&1) \
	     && [ $$(wc -l < $$out) -gt 2 ]; then \
	    pass=$$((pass+1)); echo "PASS asan edl-run $$model ($$(($$(wc -l < $$out)-1)) rows)"; \
	  else fail=$$((fail+1)); failed="$$failed edl-run:$$model"; echo "FAIL asan edl-run $$model"; echo "$$log" | tail -n 40 | sed 's/^/    /'; fi; \
	done; \
	echo; [ -z "$$failed" ] || echo "failed:$$failed"; \
	echo "asan: $$pass passed, $$fail failed"; [ $$fail -eq 0 ]

# ---- fuzzing ---------------------------------------------------------------------
FUZZ_SECONDS ?= 60
FUZZ_BUILD   := build-fuzz
FUZZ_CC      := clang
FUZZ_CFLAGS  := -g -O1 -std=c99 -D_POSIX_C_SOURCE=200809L -fno-omit-frame-pointer \
                -Ilibedl/include -I/usr/include/suitesparse -Itests/c
FUZZ_HARNESSES := csv table model
FUZZ_CORE_OBJ := $(patsubst libedl/src/%.c,$(FUZZ_BUILD)/obj/%.o,$(CORE_SRC))
FUZZ_BINS := $(patsubst %,$(FUZZ_BUILD)/bin/fuzz_%,$(FUZZ_HARNESSES))

$(FUZZ_BUILD)/obj/%.o: libedl/src/%.c $(CORE_HDR)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fPIC -fsanitize=fuzzer-no-link,address,undefined -c $< -o $@

$(FUZZ_BUILD)/bin/fuzz_%: tests/fuzz/fuzz_%.c tests/fuzz/entries.h $(FUZZ_CORE_OBJ)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer,address,undefined -o $@ $< $(FUZZ_CORE_OBJ) \
	  $(LDLIBS_CORE) -rdynamic

.SECONDARY: $(FUZZ_CORE_OBJ)
fuzz-build: $(FUZZ_BINS)

# Seeds: the shipped data and tests/data (by harness), the regression
# inputs (but not the open-* ones: known bugs not fixed yet, they would stop
# the run at once), and tests/fuzz/seeds/<harness>/.  The working corpus grows in
# build-fuzz/corpus/<harness>/ across runs.
fuzz: fuzz-build build
	@set -u; mkdir -p $(FUZZ_BUILD); summary=$(FUZZ_BUILD)/summary.txt; : > $$summary; crashed=0; \
	for h in $(FUZZ_HARNESSES); do \
	  seeds=$(FUZZ_BUILD)/seeds/$$h; corpus=$(FUZZ_BUILD)/corpus/$$h; art=$(FUZZ_BUILD)/artifacts/$$h; \
	  rm -rf $$seeds $$art; mkdir -p $$seeds $$corpus $$art; \
	  case $$h in \
	    csv|table) find data tests/data -name '*.csv' -size -64k -exec cp --backup=numbered -t $$seeds {} + ;; \
	    model) find data tests/data docs -name '*.yaml' -size -64k -exec cp --backup=numbered -t $$seeds {} + ;; \
	  esac; \
	  for f in tests/fuzz-regressions/$$h/* tests/fuzz/seeds/$$h/*; do \
	    case $$(basename $$f) in open-*) ;; *) [ -f $$f ] && cp $$f $$seeds/ ;; esac; done; \
	  dict=""; [ -f tests/fuzz/$$h.dict ] && dict="-dict=tests/fuzz/$$h.dict"; \
	  echo "fuzz $$h: $(FUZZ_SECONDS) s, seeds $$(ls $$seeds | wc -l)"; \
	  env ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/fuzz/lsan.supp:print_suppressions=0 \
	    $(FUZZ_BUILD)/bin/fuzz_$$h -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=2048 \
	    -max_len=16384 -print_final_stats=1 -artifact_prefix=$$art/ $$dict $$corpus $$seeds \
	    > $(FUZZ_BUILD)/$$h.log 2>&1; rc=$$?; \
	  runs=$$(grep -E '^stat::number_of_executed_units' $(FUZZ_BUILD)/$$h.log | awk '{print $$2}'); \
	  eps=$$(grep -E '^stat::average_exec_per_sec' $(FUZZ_BUILD)/$$h.log | awk '{print $$2}'); \
	  cov=$$(grep -oE 'cov: [0-9]+' $(FUZZ_BUILD)/$$h.log | tail -n1 | awk '{print $$2}'); \
	  ncr=$$(ls $$art | wc -l); [ $$rc -ne 0 ] && [ $$ncr -eq 0 ] && ncr=1; \
	  echo "$$h: runs=$${runs:-0} exec/s=$${eps:-0} cov=$${cov:-0} corpus=$$(ls $$corpus | wc -l) crashes=$$ncr rc=$$rc" | tee -a $$summary; \
	  [ $$ncr -eq 0 ] || { crashed=1; tail -n 30 $(FUZZ_BUILD)/$$h.log; }; \
	done; \
	rm -rf $(FUZZ_BUILD)/artifacts/can; mkdir -p $(FUZZ_BUILD)/artifacts/can; \
	$(PY) tests/fuzz/fuzz_can.py --seconds $(FUZZ_SECONDS) --artifacts $(FUZZ_BUILD)/artifacts/can \
	  | tee -a $$summary || crashed=1; \
	echo "fuzz summary ($(FUZZ_BUILD)/summary.txt):"; cat $$summary; [ $$crashed -eq 0 ]

# ---- valgrind ----------------------------------------------------------------------
VALGRIND := valgrind --leak-check=full --error-exitcode=1 --errors-for-leak-kinds=definite,indirect,possible \
            --show-leak-kinds=definite,indirect,possible --track-origins=yes --num-callers=30 \
            --suppressions=$(CURDIR)/tests/fuzz/valgrind.supp

test-valgrind: build
	@pass=0; fail=0; failed=""; \
	for r in $(HARDEN_RUNS_QUOTED); do \
	  model=$${r%%|*}; rest=$${r#*|}; cyc=$${rest%%|*}; opts=$${rest#*|}; opts=$${opts//+/ }; \
	  [ -f $$model ] && [ -f $$cyc ] || { echo "SKIP valgrind $$model (missing)"; continue; }; \
	  name=$$(basename $$model .yaml); out=$(BUILD)/valgrind-$$name.csv; log=$(BUILD)/valgrind-$$name.log; \
	  if $(VALGRIND) --log-file=$$log $(BUILD)/bin/edl-run $$model --cycle $$cyc --out $$out $$opts --quiet \
	       > /dev/null 2>&1 && [ $$(wc -l < $$out) -gt 2 ]; then \
	    pass=$$((pass+1)); echo "PASS valgrind edl-run $$model: $$(grep -E 'ERROR SUMMARY|definitely lost' $$log | sed 's/==[0-9]*== //' | tr '\n' ' ')"; \
	  else fail=$$((fail+1)); failed="$$failed $$name"; echo "FAIL valgrind edl-run $$model (log $$log)"; \
	    grep -E 'Invalid|uninitialised|definitely|indirectly|possibly|ERROR SUMMARY' $$log | head -n 20 | sed 's/^/    /'; fi; \
	done; \
	echo "valgrind: $$pass passed, $$fail failed"; [ $$fail -eq 0 ]

# The regression replay includes the fuzz entries: rebuild it when they change.
$(BUILD)/tests/test_fuzz_regressions: tests/fuzz/entries.h

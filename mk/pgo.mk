# mk/pgo.mk — issue 8: profile-guided optimisation of the core and the plugins.
#
# PGO=1 (the default): libedl's objects and the plugins are compiled twice.
# First with -fprofile-generate into $(BUILD)/pgo-gen, whose bench_run runs
# the training set below; the counts it leaves (one .gcda per object, at the
# same place under pgo-gen as the object under $(BUILD)) are copied beside
# the real objects, which are then compiled with -fprofile-use.  The C is the
# same and so is every rounding (no -ffast-math, and ISO C contracts no FMA):
# the outputs are byte for byte those of PGO=0.  Only inlining, unrolling and
# code layout follow the calls and branches measured: the plugins' calls
# through the host table, the components' through their descriptors, the
# vector kernels at the system's length.  truck13l EECU over the first 600 s
# of the WHTC at the bench's fast setting: 3.775 -> 3.580 G instructions;
# CPU -4 % (median of seven alternating pairs; docs/performance.md, session 11).
# A change to a core or plugin source, or to the training set, makes the
# profile again, and so every object.  PGO=0: one plain build (quicker while
# editing; the ASan build uses it).
PGO ?= 1
PGO_GEN   := $(BUILD)/pgo-gen
PGO_STAMP := $(BUILD)/pgo.stamp
PGO_DEPS  := $(CORE_SRC) $(CORE_HDR) $(wildcard plugins/*/*.c plugins/*/*.h) bench/bench_run.c \
             tests/c/alloc_count.h mk/pgo.mk bench/fast_options
# The training set, what the product spends its time on: CVODE at the bench's
# fast setting (the truck's first 600 s of WHTC, we2011's steps), the truck's
# fixed step with the matrix on the worker thread (10 s), and CVODE at the
# default tolerance (50 s).  MODEL|CYCLE|options, '+' for a blank; the fast
# setting is bench/run.py's, from bench/fast_options.
PGO_TRUCK := data/engines/truck13l/truck13l_eecu.yaml|data/cycles/whtc_truck13l.csv
PGO_SPACE := $(subst ,, )
PGO_FAST  := $(subst $(PGO_SPACE),+,$(strip $(shell cat bench/fast_options)))
PGO_RUNS  := $(PGO_TRUCK)|$(PGO_FAST)+--t-end+600 \
             data/engines/we2011/we2011.yaml|data/cycles/we2011_steps.csv|$(PGO_FAST) \
             $(PGO_TRUCK)|--fixed-step+1e-3+--jac-async-steps+32+--t-end+10 \
             $(PGO_TRUCK)|--t-end+50
PGO_DATA  := $(foreach r,$(PGO_RUNS),$(word 1,$(subst |, ,$(r))) $(word 2,$(subst |, ,$(r))))

# (GCC's .gcda profiles; another compiler builds once)
PGO_GCC := $(shell $(CC) --version 2>/dev/null | grep -c 'Free Software Foundation')
ifeq ($(PGO)$(PGO_GCC),11)
PGO_FLAGS := -fprofile-use -fprofile-correction -Wno-missing-profile
$(CORE_OBJ) $(PLUGINS): $(PGO_STAMP)
endif

# (atomic counters: the fixed step's worker thread counts too; the counts of
# an earlier profile go first, so no object meets a profile of other code)
$(PGO_STAMP): $(PGO_DEPS) $(sort $(PGO_DATA)) | deps-apt
	@rm -rf $(PGO_GEN)
	@echo "pgo: instrumented build in $(PGO_GEN)"
	@$(MAKE) --no-print-directory BUILD=$(PGO_GEN) PGO=0 CC='$(CC) -fprofile-generate -fprofile-update=atomic' \
	  $(PGO_GEN)/lib/libedl.so $(patsubst $(BUILD)/%,$(PGO_GEN)/%,$(PLUGINS)) $(PGO_GEN)/bench/bench_run >/dev/null
	@for r in $(foreach r,$(PGO_RUNS),'$(r)'); do \
	  IFS='|' read -r model cyc opts <<< "$$r"; \
	  echo "pgo: training on $$model $${opts//+/ }"; \
	  EDL_DATA_DIR=$(CURDIR)/data $(PGO_GEN)/bench/bench_run $$model --cycle $$cyc $${opts//+/ } >/dev/null || exit 1; \
	done
	@find $(BUILD)/obj $(BUILD)/plugins -name '*.gcda' -delete 2>/dev/null || true
	@cd $(PGO_GEN) && for f in $$(find obj plugins -name '*.gcda'); do \
	  mkdir -p $(abspath $(BUILD))/$$(dirname $$f) && cp $$f $(abspath $(BUILD))/$$f; done
	@touch $@

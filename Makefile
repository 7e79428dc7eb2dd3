# EDL — top-level build.  `make demo` and `make test` install what is missing
# (make deps), build everything under build/ and run.
SHELL := /bin/bash
.DEFAULT_GOAL := all

CC      ?= cc
# -O3: the loop vectoriser (media's mixture sums, the vector kernels, the
# solve loops) with the rounding of -O2: ISO C mode (-std=c99) contracts no
# a*b+c into an FMA and no -march is given, so every operation rounds as
# written; the WHTC's and we2011's outputs are byte-identical to -O2's,
# and the truck's instructions fell 12 % (docs/performance.md, session 7)
CFLAGS  ?= -O3 -g
CFLAGS  += -std=c99 -D_POSIX_C_SOURCE=200809L -Wall -Wextra -Wno-unused-parameter -fPIC \
           -Ilibedl/include -I/usr/include/suitesparse
LDLIBS_CORE := -lsundials_cvode -lsundials_kinsol -lsundials_sunlinsolklu \
               -lsundials_sunmatrixsparse -lsundials_nvecserial -lklu -lbtf -lyaml -ldl -lm -pthread
BUILD   ?= build
VENV    := .venv
PY      := $(VENV)/bin/python

# Debian packages the project needs (checked by make deps).
APT_PKGS := build-essential pkg-config libsundials-dev libsuitesparse-dev libopenblas-dev libnlopt-dev \
            libyaml-dev libjansson-dev python3-venv python3-dev valgrind clang iproute2
PY_REQS  := bindings/python/requirements.txt

CORE_SRC := $(wildcard libedl/src/*.c)
CORE_OBJ := $(patsubst libedl/src/%.c,$(BUILD)/obj/libedl/%.o,$(CORE_SRC))
CORE_HDR := $(wildcard libedl/include/edl/*.h) $(wildcard libedl/src/*.h)
LIBEDL   := $(BUILD)/lib/libedl.so

PLUGIN_DIRS := $(patsubst %/,%,$(dir $(wildcard plugins/*/*.c)))
PLUGINS  := $(sort $(patsubst plugins/%,$(BUILD)/plugins/%.so,$(PLUGIN_DIRS)))

CLI_SRC  := $(wildcard cli/edl-*.c)
CLI_COMMON := $(filter-out cli/edl-%.c,$(wildcard cli/*.c))
CLIS     := $(patsubst cli/%.c,$(BUILD)/bin/%,$(CLI_SRC))
PY_TOOLS := $(patsubst cli/%.py,$(BUILD)/bin/%,$(wildcard cli/edl-*.py))

CTEST_SRC := $(wildcard tests/c/test_*.c)
CTESTS   := $(patsubst tests/c/%.c,$(BUILD)/tests/%,$(CTEST_SRC))
TEST_PLUGIN_SRC := $(wildcard tests/plugins/*.c)
TEST_PLUGINS := $(patsubst tests/plugins/%.c,$(BUILD)/test-plugins/%.so,$(TEST_PLUGIN_SRC))

RPATH := -Wl,-rpath,'$$ORIGIN/../lib'

.PHONY: all deps deps-apt deps-py build test test-c test-py demo bench clean
all: build

# ---- dependencies ------------------------------------------------------
deps: deps-apt deps-py
deps-apt:
	@missing=""; for p in $(APT_PKGS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "deps: installing$$missing"; \
	  if [ "$$(id -u)" != 0 ]; then echo "deps: need root to apt-get install$$missing" >&2; exit 1; fi; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi
$(VENV)/.stamp: $(PY_REQS)
	@test -x $(PY) || /usr/bin/python3 -m venv $(VENV)
	$(PY) -m pip install -q -r $(PY_REQS)
	@touch $@
deps-py: deps-apt $(VENV)/.stamp

# ---- build ---------------------------------------------------------------
build: $(LIBEDL) $(PLUGINS) $(CLIS) $(PY_TOOLS) $(TEST_PLUGINS) $(BUILD)/python.stamp

$(BUILD)/obj/libedl/%.o: libedl/src/%.c $(CORE_HDR) | deps-apt
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(PGO_FLAGS) -fvisibility=default -c $< -o $@

$(LIBEDL): $(CORE_OBJ)
	@mkdir -p $(@D)
	$(CC) -shared -o $@ $^ $(LDLIBS_CORE)

# One shared object per plugins/<name>/ directory; plugins never link libedl.
.SECONDEXPANSION:
$(BUILD)/plugins/%.so: $$(wildcard plugins/%/*.c) $$(wildcard plugins/%/*.h) $(wildcard libedl/include/edl/*.h) | deps-apt
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(PGO_FLAGS) -fvisibility=hidden -shared -o $@ $(filter %.c,$^) -lm

$(BUILD)/test-plugins/%.so: tests/plugins/%.c libedl/include/edl/plugin.h
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -fvisibility=hidden -shared -o $@ $< -lm

$(BUILD)/bin/%: cli/%.c $(CLI_COMMON) $(wildcard cli/*.h) $(LIBEDL)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -Icli -o $@ $< $(CLI_COMMON) -L$(BUILD)/lib -ledl $(RPATH) -lnlopt -ljansson $(TOOL_LIBS) -lm

# The Python tools' wrappers find the tree from where they are: the path
# from BUILD/bin to it, relative (BUILD may be anywhere, e.g. /tmp/b).
ROOT_FROM_BIN := $(shell realpath -m --relative-to=$(abspath $(BUILD))/bin $(CURDIR))
$(BUILD)/bin/%: cli/%.py
	@mkdir -p $(@D)
	@{ echo '#!/usr/bin/env bash'; \
	   echo 'here="$$(cd "$$(dirname "$${BASH_SOURCE[0]}")" && pwd)"'; \
	   echo 'exec "$$here/$(ROOT_FROM_BIN)/$(VENV)/bin/python" "$$here/$(ROOT_FROM_BIN)/cli/$*.py" "$$@"'; } > $@
	@chmod +x $@

# The Python package is importable from .venv without environment variables.
$(BUILD)/python.stamp: $(VENV)/.stamp $(wildcard bindings/python/edl/*.py)
	@mkdir -p $(@D)
	@site=$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])'); \
	  echo "$(CURDIR)/bindings/python" > $$site/edl.pth
	@touch $@

$(BUILD)/tests/%: tests/c/%.c $(wildcard tests/c/*.h) $(LIBEDL)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -Itests/c -o $@ $< -L$(BUILD)/lib -ledl -Wl,-rpath,'$$ORIGIN/../lib' \
	  $(LDLIBS_CORE)
# a unit test of the core's internals (its types in libedl/src/sim_impl.h)
$(BUILD)/tests/test_dense_solve: CFLAGS += -Ilibedl/src

# ---- test ------------------------------------------------------------------
test: deps build $(CTESTS)
	@bash tests/run_all.sh $(BUILD)

demo: deps build
	@bash tests/demo.sh $(BUILD)

bench: deps build
	@$(PY) bench/run.py --build $(BUILD)

clean:
	rm -rf $(BUILD)

# Further targets (hardening, benchmarks, ...) live in their own fragments;
# a fragment may add libraries to one tool: $(BUILD)/bin/edl-x: TOOL_LIBS := -lfoo
include $(wildcard mk/*.mk)

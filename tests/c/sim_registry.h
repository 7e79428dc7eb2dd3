/* tests/c/sim_registry.h — the simulator tests' set-up: a log that prints
 * warnings and errors to stderr (edl_log_stderr with no verbosity) and a
 * registry of the plugins built in build/plugins, and of the test plugins
 * in build/test-plugins if asked.  Include after check.h. */
#ifndef EDL_TEST_SIM_REGISTRY_H
#define EDL_TEST_SIM_REGISTRY_H
#include "edl/registry.h"

#define SIM_TEST_LOG {edl_log_stderr, NULL, 0}

static inline edl_registry *sim_test_registry(edl_log *log, int test_plugins) {
    edl_registry *reg = edl_registry_create(log);
    edl_registry_load_dir(reg, "build/plugins");
    if (test_plugins) edl_registry_load_dir(reg, "build/test-plugins");
    return reg;
}

#endif

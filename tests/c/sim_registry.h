/* tests/c/sim_registry.h — the simulator tests' set-up: a log that prints
 * warnings and errors to stderr (edl_log_stderr with no verbosity) and a
 * registry of the plugins built in build/plugins, and of the test plugins
 * in build/test-plugins if asked, a simulation with the default options,
 * and the counters test plugins export.
 * Include after check.h. */
#ifndef EDL_TEST_SIM_REGISTRY_H
#define EDL_TEST_SIM_REGISTRY_H
#include <dlfcn.h>
#include "edl/registry.h"
#include "edl/sim.h"

#define SIM_TEST_LOG {edl_log_stderr, NULL, 0}

static inline edl_registry *sim_test_registry(edl_log *log, int test_plugins) {
    edl_registry *reg = edl_registry_create(log);
    edl_registry_load_dir(reg, "build/plugins");
    if (test_plugins) edl_registry_load_dir(reg, "build/test-plugins");
    return reg;
}

/* A simulation of m with the default options (NULL: refused, logged). */
static inline edl_sim *sim_test_create(const edl_model *m, edl_log *log) {
    edl_sim_options o;
    edl_sim_options_default(&o);
    return edl_sim_create(m, &o, log);
}

/* A simulation of m with the options o, bound to the cycle c (may be NULL)
 * and initialised at t0; NULL when refused or not initialised (logged). */
static inline edl_sim *sim_test_start(const edl_model *m, const edl_sim_options *o, const edl_csv *c, double t0,
                                      edl_log *log) {
    edl_sim *s = edl_sim_create(m, o, log);
    if (s && ((c && edl_sim_bind_cycle(s, c)) || edl_sim_initialize(s, t0))) {
        edl_sim_free(s);
        s = NULL;
    }
    return s;
}

/* The counter a test plugin exports (a long named symbol in
 * build/test-plugins/<plugin>.so, loaded by the registry already); *so the
 * handle to dlclose (NULL when not loaded), NULL when not found. */
static inline long *sim_test_counter(const char *plugin, const char *symbol, void **so) {
    char path[256];
    snprintf(path, sizeof path, "build/test-plugins/%s.so", plugin);
    *so = dlopen(path, RTLD_NOW | RTLD_NOLOAD);
    return *so ? (long *)dlsym(*so, symbol) : NULL;
}

#endif

/* test_sim_steady_budget — a steady-state initialisation where there is
 * none fails, logged, within its bounded effort: a phase that never stops
 * turning (tests/plugins/rotor.c, theta' >= w (1 - e) > 0).  The settling runs
 * over growing spans may take 200 000 steps in all (sim_solve.c,
 * initialize_steady); the plugin counts its derivative evaluations, which
 * must stay within two per budgeted step. */
#include "check.h"
#include "sim_registry.h"
#include "edl/sim.h"

static const char text[] =
    "components:\n  rot: {plugin: test.rotor}\noutputs: {y: rot.y}\n";

static int errors_seen;
static void count_log(void *user, edl_log_level level, const char *msg) {
    if (level >= EDL_LOG_ERROR) errors_seen++;
}

int main(void) {
    edl_log quiet = {count_log, NULL, 0};
    edl_registry *reg = edl_registry_create(&quiet);
    edl_registry_load_dir(reg, "build/test-plugins");
    edl_model *m = edl_model_parse(text, strlen(text), "rotor.yaml", ".", reg, &quiet);
    CHECK(m != NULL, "model parses");
    void *so;
    long *calls = sim_test_counter("rotor", "rotor_derivative_calls", &so);
    CHECK(calls != NULL, "the rotor's counter is found");
    if (m && calls) {
        edl_sim *s = sim_test_create(m, &quiet);
        *calls = 0;
        CHECK(s && edl_sim_initialize(s, 0.0) == -1, "no steady state: initialisation fails");
        CHECK(errors_seen > 0, "the failure is logged (%d error lines)", errors_seen);
        printf("derivative evaluations spent: %ld\n", *calls);
        /* at least one evaluation a budgeted step, at most two (Newton
         * iterations, FD columns, the steady-state Newton between spans);
         * with the budget checked only between spans: 732 k */
        CHECK(*calls >= 200000 && *calls <= 400000, "bounded effort: %ld evaluations for a budget of 200000 steps",
              *calls);
        edl_sim_free(s);
    }
    if (so) dlclose(so);
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

/* test_sim_max_order — edl_sim_options.max_order bounds CVODE's BDF order.
 * A tank discharging through an orifice (smooth, 6 s) at rtol 1e-8: the
 * step count a tolerance needs falls with the order a method may use
 * (local error ~ h^(q+1)), so backward Euler (max_order 1) needs far more
 * steps than BDF2, BDF2 more than the default (up to 5), and every run ends
 * on the same pressure within its tolerance. */
#include "check.h"
#include "sim_registry.h"
#include "edl/sim.h"

static const char text[] =
    "components:\n"
    "  tank: {plugin: edl.volume, V: 0.01, p_init: 5.0e5, T_init: 300}\n"
    "  o: {plugin: edl.orifice, A: 2.0e-5, Cd: 0.8}\n"
    "  amb: {plugin: edl.ambient, p: 1.0e5, T: 300}\n"
    "connections:\n  - [tank.port, o.a]\n  - [o.b, amb.port]\noutputs: {p: tank.p}\n";

static double run(edl_model *m, edl_log *log, double rtol, int max_order, long *steps) {
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.init = EDL_INIT_GIVEN;
    o.rtol = o.atol = rtol;
    o.max_order = max_order;
    edl_sim *s = edl_sim_create(m, &o, log);
    double p = NAN;
    *steps = 0;
    if (s && edl_sim_initialize(s, 0.0) == 0 && edl_sim_advance(s, 6.0) == 0) {
        p = edl_sim_outputs(s)[0];
        edl_sim_stats st;
        edl_sim_get_stats(s, &st);
        *steps = st.steps;
    }
    edl_sim_free(s);
    return p;
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 0);
    edl_model *m = edl_model_parse(text, strlen(text), "tank.yaml", ".", reg, &log);
    CHECK(m != NULL, "model parses");
    if (m) {
        long n_ref, n1, n2, n5;
        double p_ref = run(m, &log, 1e-11, 0, &n_ref);
        double p1 = run(m, &log, 1e-8, 1, &n1), p2 = run(m, &log, 1e-8, 2, &n2), p5 = run(m, &log, 1e-8, 0, &n5);
        printf("steps at rtol 1e-8: order 1 %ld, <= 2 %ld, <= 5 %ld\n", n1, n2, n5);
        CHECK(n1 > 3 * n2 && n2 > 1.5 * n5, "fewer steps with higher orders (%ld, %ld, %ld)", n1, n2, n5);
        CHECK_REL(p1, p_ref, 1e-5, 1.0);
        CHECK_REL(p2, p_ref, 1e-6, 1.0);
        CHECK_REL(p5, p_ref, 1e-6, 1.0);
    }
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

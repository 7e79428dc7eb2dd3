/* Unit test of plugins/boundary: edl.ambient (node potential from parameters
 * or inputs, compositions equal to the media presets, bookkeeping of the
 * mass and enthalpy that leave it) and edl.massflow_source (delivered flow
 * at its own T and X, extraction at the node's state). */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

static edl_log tlog = {edl_log_stderr, NULL, 0};

static double out(edl_harness *h, const char *sym) {
    int i = edl_harness_output(h, sym);
    CHECK(i >= 0, "output %s missing", sym);
    return i >= 0 ? edl_harness_y(h)[i] : NAN;
}

static void test_ambient(const edl_component_desc *d, const edl_medium *m) {
    double Xa[EDL_NSPECIES], Xe[EDL_NSPECIES];
    edl_preset_air(Xa);
    edl_preset_exhaust(2.0, 1.9, Xe);
    edl_harness *h = edl_harness_create(d, m, &tlog);
    CHECK(edl_harness_setup(h) == EDL_OK, "ambient setup (defaults)");
    edl_gas_state *s = edl_harness_port_state(h, 0);
    edl_gas_flow *f = edl_harness_port_flow(h, 0);
    const double *x = edl_harness_x(h), *xd = edl_harness_xdot(h);
    CHECK(x[0] == 0.0 && x[1] == 0.0, "bookkeeping starts at 0");
    f->W = -0.05; /* 0.05 kg/s leaves the ambient */
    f->H = -0.05 * 3e5;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK(s->p == 101325.0 && s->T == 298.15, "defaults p, T");
    CHECK_REL(s->h, edl_medium_h(m, 298.15, Xa), 1e-12, 1e3);
    CHECK_REL(s->R, edl_medium_R(m, Xa), 1e-12, 0.0);
    CHECK_REL(s->cp, edl_medium_cp(m, 298.15, Xa), 1e-12, 0.0);
    CHECK_REL(s->rho, 101325.0 / (s->R * 298.15), 1e-14, 0.0);
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK_REL(s->X[i], Xa[i], 1e-12, 1e-300);
    CHECK(xd[0] == 0.05 && xd[1] == 0.05 * 3e5, "dm_out/dt = -W, dH_out/dt = -H");
    /* inputs override the parameters */
    edl_harness_u(h)[edl_harness_input(h, "p_set")] = 2e5;
    edl_harness_u(h)[edl_harness_input(h, "T_set")] = 350.0;
    edl_harness_eval(h, 0.0);
    CHECK(s->p == 2e5 && s->T == 350.0 && out(h, "p") == 2e5 && out(h, "T") == 350.0, "inputs in use");
    edl_log quiet = {NULL, NULL, 0};
    edl_harness_free(h);
    h = edl_harness_create(d, m, &quiet);
    edl_harness_setup(h);
    edl_harness_u(h)[edl_harness_input(h, "p_set")] = -1.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_ERROR && quiet.nerrors == 1, "negative p_set refused");
    edl_harness_free(h);

    h = edl_harness_create(d, m, &tlog);
    edl_harness_set_string(h, "composition", "exhaust", NULL);
    edl_harness_set_param(h, "lambda", 2.0);
    edl_harness_set_param(h, "y_HC", 1.9);
    edl_harness_set_param(h, "T", 500.0);
    CHECK(edl_harness_setup(h) == EDL_OK, "ambient exhaust");
    edl_harness_eval(h, 0.0);
    s = edl_harness_port_state(h, 0);
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK_REL(s->X[i], Xe[i], 1e-12, 1e-300);
    CHECK_REL(s->h, edl_medium_h(m, 500.0, Xe), 1e-12, 0.0);
    edl_harness_free(h);
}

static void test_source(const edl_component_desc *d, const edl_medium *m) {
    double Xa[EDL_NSPECIES], Xe[EDL_NSPECIES];
    edl_preset_air(Xa);
    edl_preset_exhaust(1.2, 1.8, Xe);
    edl_harness *h = edl_harness_create(d, m, &tlog);
    edl_harness_set_param(h, "W", 0.03);
    edl_harness_set_param(h, "T", 450.0);
    edl_harness_set_string(h, "composition", "exhaust", NULL);
    edl_harness_set_param(h, "lambda", 1.2);
    CHECK(edl_harness_setup(h) == EDL_OK, "source setup");
    edl_gas_state *s = edl_harness_port_state(h, 0);
    edl_gas_flow *f = edl_harness_port_flow(h, 0);
    edl_gas_state_set(m, s, 1e5, 300.0, Xa);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK(f->W == -0.03 && out(h, "W") == 0.03, "W = -W_set (delivered)");
    CHECK_REL(f->H, -0.03 * edl_medium_h(m, 450.0, Xe), 1e-12, 0.0);
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK_REL(f->WX[i], -0.03 * Xe[i], 1e-12, 1e-300);
    /* inputs */
    edl_harness_u(h)[edl_harness_input(h, "W_set")] = 0.1;
    edl_harness_u(h)[edl_harness_input(h, "T_set")] = 600.0;
    edl_harness_eval(h, 0.0);
    CHECK_REL(f->H, -0.1 * edl_medium_h(m, 600.0, Xe), 1e-12, 0.0);
    /* extraction carries the node's gas */
    edl_harness_u(h)[edl_harness_input(h, "W_set")] = -0.02;
    edl_harness_eval(h, 0.0);
    CHECK(f->W == 0.02, "extraction draws from the node");
    CHECK(f->H == 0.02 * s->h, "extraction at the node's enthalpy");
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK(f->WX[i] == 0.02 * s->X[i], "extraction at node X");
    edl_harness_free(h);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/boundary.so") == 0, "load boundary.so");
    const edl_component_desc *da = edl_registry_find(reg, "edl.ambient");
    const edl_component_desc *ds = edl_registry_find(reg, "edl.massflow_source");
    CHECK(da && ds, "components registered");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    CHECK(m != NULL, "medium");
    if (!da || !ds || !m) return check_done();
    test_ambient(da, m);
    test_source(ds, m);
    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

/* Unit test of plugins/heat: conductance (Q = G dT, antisymmetric),
 * fixed temperature (parameter or input, heat bookkeeping) and heat
 * capacity (C dT/dt = Q), and a network reservoir - conductance - capacity
 * integrated through the harness against the exponential solution, with
 * the heat delivered by the reservoir equal to the heat stored. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

static edl_log tlog = {edl_log_stderr, NULL, 0};

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/heat.so") == 0, "load heat.so");
    const edl_component_desc *dg = edl_registry_find(reg, "edl.heat.conductance");
    const edl_component_desc *df = edl_registry_find(reg, "edl.heat.fixed_temperature");
    const edl_component_desc *dc = edl_registry_find(reg, "edl.heat.capacity");
    CHECK(dg && df && dc, "components registered");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    if (!dg || !df || !dc || !m) return check_done();

    const double G = 4.0, C = 200.0, T_res = 400.0, T0 = 300.0;
    edl_harness *g = edl_harness_create(dg, m, &tlog), *f = edl_harness_create(df, m, &tlog),
                *c = edl_harness_create(dc, m, &tlog);
    edl_harness_set_param(g, "G", G);
    edl_harness_set_param(f, "T", T_res);
    edl_harness_set_param(c, "C", C);
    edl_harness_set_param(c, "T_init", T0);
    CHECK(edl_harness_setup(g) == EDL_OK && edl_harness_setup(f) == EDL_OK && edl_harness_setup(c) == EDL_OK,
          "setup");
    edl_heat_state *ga = edl_harness_port_state(g, 0), *gb = edl_harness_port_state(g, 1);
    edl_heat_flow *gfa = edl_harness_port_flow(g, 0), *gfb = edl_harness_port_flow(g, 1);
    edl_heat_state *fs = edl_harness_port_state(f, 0), *cs = edl_harness_port_state(c, 0);
    edl_heat_flow *ff = edl_harness_port_flow(f, 0), *cf = edl_harness_port_flow(c, 0);

    /* conductance */
    ga->T = 500.0;
    gb->T = 320.0;
    edl_harness_eval(g, 0.0);
    CHECK(gfa->Q == G * 180.0 && gfb->Q == -G * 180.0, "Q_a = G (T_a - T_b), Q_b = -Q_a");
    CHECK(edl_harness_y(g)[0] == G * 180.0, "output Q");

    /* fixed temperature: parameter, then input */
    ff->Q = 7.0;
    edl_harness_eval(f, 0.0);
    CHECK(fs->T == T_res && edl_harness_xdot(f)[0] == -7.0, "T held, dQ_int/dt = -Q(in)");
    edl_harness_u(f)[edl_harness_input(f, "T_set")] = 410.0;
    edl_harness_eval(f, 0.0);
    CHECK(fs->T == 410.0, "T_set overrides T");
    edl_harness_u(f)[edl_harness_input(f, "T_set")] = NAN;

    /* capacity */
    cf->Q = 50.0;
    edl_harness_eval(c, 0.0);
    CHECK(cs->T == T0 && edl_harness_xdot(c)[0] == 50.0 / C, "C dT/dt = Q");

    /* network: reservoir (a) - conductance - capacity (b);
     * T(t) = T_res + (T0 - T_res) exp(-G t / C);  Q_int(t) = C (T(t) - T0). */
    double *xf = edl_harness_x(f), *xc = edl_harness_x(c);
    const double dt = 1e-3, t_end = 50.0;
    const int n = (int)(t_end / dt + 0.5);
    for (int k = 0; k < n; k++) {
        edl_harness_eval(f, k * dt);
        edl_harness_eval(c, k * dt);
        ga->T = fs->T;
        gb->T = cs->T;
        edl_harness_eval(g, k * dt);
        ff->Q = -gfa->Q; /* host: node flow = -sum of FLOW-port flows */
        cf->Q = -gfb->Q;
        edl_harness_eval(f, k * dt);
        edl_harness_eval(c, k * dt);
        xf[0] += dt * edl_harness_xdot(f)[0];
        xc[0] += dt * edl_harness_xdot(c)[0];
    }
    double T_exact = T_res + (T0 - T_res) * exp(-G * t_end / C);
    CHECK_REL(xc[0], T_exact, 1e-4, 0.0);
    CHECK_REL(xf[0], C * (xc[0] - T0), 1e-12, 0.0);

    edl_harness_free(g);
    edl_harness_free(f);
    edl_harness_free(c);
    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

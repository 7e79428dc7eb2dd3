/* Unit test of plugins/coolant (edl.coolant.path) through the harness.
 * Checks: C dT/dt = Q_in - Q_cool with the eps-NTU closed form; the limits
 * no coolant flow (no heat removed, T_cool_out = T_block) and large flow
 * (Q_cool -> UA dT); the coolant's energy balance; and an integration
 * without heat input against the exponential approach to T_cool_in. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

static edl_log tlog = {edl_log_stderr, NULL, 0};

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(reg && edl_registry_load_file(reg, "build/plugins/coolant.so") == 0, "load");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    const edl_component_desc *d = reg ? edl_registry_find(reg, "edl.coolant.path") : NULL;
    CHECK(m && d, "medium and descriptor");
    if (!m || !d) return check_done();

    const double C = 1e5, UA = 4000.0, cp = 3600.0, T0 = 370.0;
    edl_harness *h = edl_harness_create(d, m, &tlog);
    edl_harness_set_param(h, "C_block", C);
    edl_harness_set_param(h, "UA", UA);
    edl_harness_set_param(h, "cp_cool", cp);
    edl_harness_set_param(h, "T_block_init", T0);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    int iT = edl_harness_state(h, "T_block");
    double *x = edl_harness_x(h), *u = edl_harness_u(h);
    const double *y = edl_harness_y(h), *xdot = edl_harness_xdot(h);
    int iTin = edl_harness_input(h, "T_cool_in"), iW = edl_harness_input(h, "W_cool");
    int iTout = edl_harness_output(h, "T_cool_out"), iQ = edl_harness_output(h, "Q_cool");
    edl_heat_state *node = edl_harness_port_state(h, 0);
    edl_heat_flow *flow = edl_harness_port_flow(h, 0);
    CHECK(x[iT] == T0, "initial T_block %g", x[iT]);

    /* 1. Hand point: W 0.8 kg/s, NTU = 4000/2880, 50 kW from the cylinder. */
    u[iTin] = 350.0;
    u[iW] = 0.8;
    flow->Q = 50e3;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    double Cc = 0.8 * cp, eps = 1.0 - exp(-UA / Cc), Q = eps * Cc * (T0 - 350.0);
    CHECK(node->T == T0, "node temperature");
    CHECK_REL(y[iQ], Q, 1e-14, 1.0);
    CHECK_REL(y[iTout], 350.0 + eps * 20.0, 1e-14, 1.0);
    CHECK_REL(Cc * (y[iTout] - 350.0), y[iQ], 1e-13, 1.0); /* coolant energy */
    CHECK_REL(xdot[iT], (50e3 - Q) / C, 1e-14, 1e-9);
    CHECK_REL(y[edl_harness_output(h, "Q_in")], 50e3, 1e-15, 1.0);
    printf("coolant: eps %.4f, Q_cool %.0f W, T_cool_out %.2f K\n", eps, y[iQ], y[iTout]);

    /* 2. No coolant flow: nothing removed, coolant "leaves" at T_block. */
    u[iW] = 0.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK(y[iQ] == 0.0, "no flow, no heat %g", y[iQ]);
    CHECK_REL(y[iTout], T0, 1e-15, 1.0);
    CHECK_REL(xdot[iT], 50e3 / C, 1e-15, 1e-9);
    /* Large flow: NTU -> 0, Q -> UA (T_block - T_in). */
    u[iW] = 1e4;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK_REL(y[iQ], UA * 20.0, 1e-4, 1.0);

    /* 3. Cooling down without heat input: T - T_in decays with
     * tau = C / (eps W cp); explicit Euler with small steps. */
    flow->Q = 0.0;
    u[iW] = 0.5;
    double Cc2 = 0.5 * cp, tau = C / ((1.0 - exp(-UA / Cc2)) * Cc2), dt = 0.01, t_end = 60.0;
    int bad = 0;
    for (double t = 0.0; t < t_end - 1e-9; t += dt) {
        bad += edl_harness_eval(h, t) != EDL_OK;
        x[iT] += dt * xdot[iT];
    }
    CHECK(bad == 0, "%d failed evaluations", bad);
    CHECK_REL(x[iT] - 350.0, 20.0 * exp(-t_end / tau), 2e-4, 1e-3);
    edl_harness_free(h);

    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

/* Unit test of plugins/mechanics: edl.mech.inertia, edl.mech.speed,
 * edl.mech.torque driven through the harness.  Checks Newton's law
 * J dw/dt = sum of torques, the gear kinematics and reflected inertia,
 * power bookkeeping, and the sources' sign conventions. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

#define PI 3.14159265358979323846

static edl_log tlog = {edl_log_stderr, NULL, 0};

static double *shaft_tau(edl_harness *h, const char *port) {
    return &((edl_shaft_flow *)edl_harness_port_flow(h, edl_harness_port(h, port)))->tau;
}
static double *shaft_w(edl_harness *h, const char *port) {
    return &((edl_shaft_state *)edl_harness_port_state(h, edl_harness_port(h, port)))->w;
}
static double out(edl_harness *h, const char *sym) {
    int i = edl_harness_output(h, sym);
    CHECK(i >= 0, "output %s missing", sym);
    return i >= 0 ? edl_harness_y(h)[i] : NAN;
}

static void test_inertia(const edl_component_desc *d, const edl_medium *m) {
    const double J = 0.01, ratio = 3.0, J_b = 0.002, w0 = 500.0;
    edl_harness *h = edl_harness_create(d, m, &tlog);
    CHECK(h != NULL, "harness");
    if (!h) return;
    CHECK(edl_harness_set_param(h, "J", J) == 0, "J");
    CHECK(edl_harness_set_param(h, "ratio", ratio) == 0, "ratio");
    CHECK(edl_harness_set_param(h, "J_b", J_b) == 0, "J_b");
    CHECK(edl_harness_set_param(h, "w_init", w0) == 0, "w_init");
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    int iw = edl_harness_state(h, "w");
    CHECK(iw == 0, "state w");
    CHECK(edl_harness_x(h)[iw] == w0, "initial speed %g", edl_harness_x(h)[iw]);

    /* Net torques on the two flanges (host-summed flows). */
    const double tau_a = 2.0, tau_b = -0.5;
    *shaft_tau(h, "flange") = tau_a;
    *shaft_tau(h, "flange_b") = tau_b;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK_REL(*shaft_w(h, "flange"), w0, 1e-15, 1.0);
    CHECK_REL(*shaft_w(h, "flange_b"), ratio * w0, 1e-15, 1.0);
    /* Ideal gear: (J + J_b ratio^2) dw/dt = tau_a + ratio tau_b. */
    double wdot = edl_harness_xdot(h)[iw];
    CHECK_REL(wdot, (tau_a + ratio * tau_b) / (J + J_b * ratio * ratio), 1e-14, 1e-12);
    /* Power: flange powers add to the kinetic-energy rate of both inertias. */
    double P_flanges = tau_a * w0 + tau_b * ratio * w0;
    CHECK_REL(out(h, "P_net"), P_flanges, 1e-14, 1e-9);
    double dEkin = J * w0 * wdot + J_b * (ratio * w0) * (ratio * wdot);
    CHECK_REL(dEkin, P_flanges, 1e-13, 1e-9);
    CHECK_REL(out(h, "n_rpm"), w0 * 30.0 / PI, 1e-15, 1.0);

    /* flange_b open: the plain J dw/dt = tau. */
    edl_harness_port_connect(h, edl_harness_port(h, "flange_b"), 0);
    *shaft_tau(h, "flange_b") = 0.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval open");
    CHECK_REL(edl_harness_xdot(h)[iw], tau_a / J, 1e-14, 1e-12);

    /* A few explicit Euler steps: w follows w0 + tau/J t (constant torque). */
    double *x = edl_harness_x(h);
    const double dt = 1e-3;
    for (int k = 0; k < 100; k++) {
        CHECK(edl_harness_eval(h, k * dt) == EDL_OK, "eval step");
        x[iw] += dt * edl_harness_xdot(h)[iw];
    }
    CHECK_REL(x[iw], w0 + tau_a / J * 0.1, 1e-12, 1.0);
    edl_harness_free(h);
}

static void test_speed(const edl_component_desc *d, const edl_medium *m) {
    edl_harness *h = edl_harness_create(d, m, &tlog);
    CHECK(h != NULL, "harness");
    if (!h) return;
    CHECK(edl_harness_set_param(h, "n", 3000.0) == 0, "n");
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    int iE = edl_harness_state(h, "E");
    CHECK(iE >= 0 && edl_harness_x(h)[iE] == 0.0, "E starts at 0");
    /* A load drawing 120 N m: the node sees flow.tau = -120. */
    *shaft_tau(h, "flange") = -120.0;
    edl_harness_u(h)[edl_harness_input(h, "n_set")] = NAN;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    double w = 3000.0 * PI / 30.0;
    CHECK_REL(*shaft_w(h, "flange"), w, 1e-15, 1.0);
    CHECK_REL(out(h, "tau_load"), 120.0, 1e-15, 1.0);
    CHECK_REL(edl_harness_xdot(h)[iE], 120.0 * w, 1e-15, 1.0);
    CHECK_REL(out(h, "P"), 120.0 * w, 1e-15, 1.0);
    /* The input overrides the parameter. */
    edl_harness_u(h)[edl_harness_input(h, "n_set")] = 1000.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK_REL(*shaft_w(h, "flange"), 1000.0 * PI / 30.0, 1e-15, 1.0);
    CHECK_REL(out(h, "w"), 1000.0 * PI / 30.0, 1e-15, 1.0);
    edl_harness_free(h);
}

static void test_torque(const edl_component_desc *d, const edl_medium *m) {
    edl_harness *h = edl_harness_create(d, m, &tlog);
    CHECK(h != NULL, "harness");
    if (!h) return;
    CHECK(edl_harness_set_param(h, "tau", 50.0) == 0, "tau");
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    *shaft_w(h, "flange") = 100.0;
    edl_harness_u(h)[edl_harness_input(h, "tau_set")] = NAN;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    /* Drives the shaft: the torque acting on the component is -50. */
    CHECK(*shaft_tau(h, "flange") == -50.0, "flow tau %g", *shaft_tau(h, "flange"));
    CHECK_REL(out(h, "P"), 5000.0, 1e-15, 1.0);
    CHECK_REL(out(h, "tau_applied"), 50.0, 1e-15, 1.0);
    edl_harness_u(h)[edl_harness_input(h, "tau_set")] = -20.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK(*shaft_tau(h, "flange") == 20.0, "flow tau %g", *shaft_tau(h, "flange"));
    CHECK_REL(out(h, "P"), -2000.0, 1e-15, 1.0);
    edl_harness_free(h);
}

/* A torque source and a speed source closing the loop through an inertia
 * would need the model; here: torque source -> inertia by hand. */
static void test_chain(const edl_component_desc *di, const edl_component_desc *dt,
                       const edl_medium *m) {
    edl_harness *hi = edl_harness_create(di, m, &tlog);
    edl_harness *ht = edl_harness_create(dt, m, &tlog);
    CHECK(hi && ht, "harness");
    if (!hi || !ht) return;
    edl_harness_set_param(hi, "J", 0.5);
    edl_harness_set_param(hi, "w_init", 10.0);
    edl_harness_set_param(ht, "tau", 7.0);
    edl_harness_port_connect(hi, edl_harness_port(hi, "flange_b"), 0);
    CHECK(edl_harness_setup(hi) == EDL_OK && edl_harness_setup(ht) == EDL_OK, "setup");
    edl_harness_u(ht)[0] = NAN;
    CHECK(edl_harness_eval(hi, 0.0) == EDL_OK, "eval");          /* writes w */
    *shaft_w(ht, "flange") = *shaft_w(hi, "flange");
    CHECK(edl_harness_eval(ht, 0.0) == EDL_OK, "eval");          /* draws tau */
    *shaft_tau(hi, "flange") = -*shaft_tau(ht, "flange");        /* host sum */
    CHECK(edl_harness_eval(hi, 0.0) == EDL_OK, "eval");
    CHECK_REL(edl_harness_xdot(hi)[0], 7.0 / 0.5, 1e-15, 1.0);
    edl_harness_free(hi);
    edl_harness_free(ht);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(reg && edl_registry_load_file(reg, "build/plugins/mechanics.so") == 0, "load plugin");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    CHECK(m != NULL, "medium");
    const edl_component_desc *di = reg ? edl_registry_find(reg, "edl.mech.inertia") : NULL;
    const edl_component_desc *ds = reg ? edl_registry_find(reg, "edl.mech.speed") : NULL;
    const edl_component_desc *dt = reg ? edl_registry_find(reg, "edl.mech.torque") : NULL;
    CHECK(di && ds && dt, "descriptors found");
    if (di && ds && dt && m) {
        test_inertia(di, m);
        test_speed(ds, m);
        test_torque(dt, m);
        test_chain(di, dt, m);
    }
    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

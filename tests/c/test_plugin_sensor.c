/* Unit test of plugins/sensor: pressure and temperature sensors (no flow
 * drawn, first-order lag against the analytic step response) and the
 * venturi meter (ISO 5167 incompressible form at a hand-computed point,
 * reverse flow, linear band, conservation, lagged reading). */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

#define PI 3.14159265358979323846

static edl_log tlog = {edl_log_stderr, NULL, 0};

static double out(edl_harness *h, const char *sym) {
    int i = edl_harness_output(h, sym);
    CHECK(i >= 0, "output %s missing", sym);
    return i >= 0 ? edl_harness_y(h)[i] : NAN;
}

/* Step response of a lagged node sensor: explicit Euler over one tau. */
static void test_lag(const edl_component_desc *d, const edl_medium *m, const char *init, double y0,
                     double p, double T, double target, const char *ysym) {
    double X[EDL_NSPECIES];
    edl_preset_air(X);
    const double tau = 0.05;
    edl_harness *h = edl_harness_create(d, m, &tlog);
    edl_harness_set_param(h, "tau", tau);
    edl_harness_set_param(h, init, y0);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup %s", d->id);
    edl_gas_state *s = edl_harness_port_state(h, 0);
    edl_gas_flow *f = edl_harness_port_flow(h, 0);
    edl_gas_state_set(m, s, p, T, X);
    f->W = f->H = f->WX[0] = 1.0; /* must be overwritten with zeros */
    double *x = edl_harness_x(h);
    CHECK(x[0] == y0, "initial reading");
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK(f->W == 0.0 && f->H == 0.0 && f->WX[0] == 0.0, "no flow drawn");
    CHECK_REL(edl_harness_xdot(h)[0], (target - y0) / tau, 1e-14, 0.0);
    const int n = 100000;
    const double dt = tau / n;
    for (int k = 0; k < n; k++) {
        edl_harness_eval(h, k * dt);
        x[0] += dt * edl_harness_xdot(h)[0];
    }
    CHECK_REL(x[0], target + (y0 - target) * exp(-1.0), 1e-5, 0.0);
    edl_harness_eval(h, 0.0);
    CHECK(out(h, ysym) == x[0], "output is the lagged state");
    edl_harness_free(h);
}

static void test_venturi(const edl_component_desc *d, const edl_medium *m) {
    double X[EDL_NSPECIES];
    edl_preset_air(X);
    /* d1 = 0.1, d2 = 0.05 (beta = 0.5), Cd = 0.985, rho = 1.2, dp = 1000 Pa:
     * W = 0.985 pi 0.05^2/4 sqrt(2 1.2 1000 / (1 - 0.0625)) = 0.0978557 kg/s */
    edl_harness *h = edl_harness_create(d, m, &tlog);
    edl_harness_set_param(h, "d1", 0.1);
    edl_harness_set_param(h, "d2", 0.05);
    edl_harness_set_param(h, "tau", 0.1);
    CHECK(edl_harness_setup(h) == EDL_OK, "venturi setup");
    edl_gas_state *a = edl_harness_port_state(h, 0), *b = edl_harness_port_state(h, 1);
    edl_gas_flow *fa = edl_harness_port_flow(h, 0), *fb = edl_harness_port_flow(h, 1);
    edl_gas_state_set(m, a, 1.01e5, 300.0, X);
    edl_gas_state_set(m, b, 1.0e5, 300.0, X);
    a->rho = 1.2;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    double W = 0.985 * PI * 0.05 * 0.05 / 4.0 * sqrt(2.0 * 1.2 * 1000.0 / 0.9375);
    CHECK_REL(W, 0.0978557, 1e-6, 0.0);
    CHECK_REL(out(h, "W"), W, 1e-12, 0.0);
    CHECK(fa->W + fb->W == 0.0 && fa->H + fb->H == 0.0, "W, H sums zero");
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK(fa->WX[i] + fb->WX[i] == 0.0, "WX sums zero");
    CHECK_REL(fa->H, W * a->h, 1e-12, 0.0);
    CHECK_REL(edl_harness_xdot(h)[0], W / 0.1, 1e-12, 0.0);
    CHECK(out(h, "W_meas") == 0.0, "reading starts at W_init");
    /* reverse */
    edl_gas_state_set(m, a, 1.0e5, 300.0, X);
    edl_gas_state_set(m, b, 1.01e5, 300.0, X);
    b->rho = 1.2;
    edl_harness_eval(h, 0.0);
    CHECK_REL(out(h, "W"), -W, 1e-12, 0.0);
    CHECK(fb->H == -out(h, "W") * b->h, "reverse: H at b upstream");
    /* linear band (dp_lin = 10 Pa) */
    b->p = 1.0e5 + 4.0;
    edl_harness_eval(h, 0.0);
    double W4 = out(h, "W");
    b->p = 1.0e5 + 8.0;
    edl_harness_eval(h, 0.0);
    CHECK_REL(out(h, "W"), 2.0 * W4, 1e-9, 0.0);
    edl_harness_free(h);
    edl_log quiet = {NULL, NULL, 0};
    h = edl_harness_create(d, m, &quiet);
    edl_harness_set_param(h, "d1", 0.05);
    edl_harness_set_param(h, "d2", 0.06);
    CHECK(edl_harness_setup(h) == EDL_ERROR && quiet.nerrors > 0, "throat wider than pipe refused");
    edl_harness_free(h);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/sensor.so") == 0, "load sensor.so");
    const edl_component_desc *dp = edl_registry_find(reg, "edl.sensor.pressure");
    const edl_component_desc *dT = edl_registry_find(reg, "edl.sensor.temperature");
    const edl_component_desc *dv = edl_registry_find(reg, "edl.sensor.venturi");
    CHECK(dp && dT && dv, "sensors registered");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    CHECK(m != NULL, "medium");
    if (!dp || !dT || !dv || !m) return check_done();
    test_lag(dp, m, "p_init", 1e5, 2.5e5, 300.0, 2.5e5, "p_meas");
    test_lag(dT, m, "T_init", 300.0, 1e5, 800.0, 800.0, "T_meas");
    test_venturi(dv, m);
    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

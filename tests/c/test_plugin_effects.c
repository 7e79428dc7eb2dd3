/* Unit test of plugins/effects: the lag integrated through the harness
 * against the closed-form step response of a first-order lag, with and
 * without a dead time (nothing moves before tau_d, then 1 - exp(-(t -
 * tau_d)/tau)); the dead time interpolates a ramp exactly; steady state
 * y = u; offset/gain and the friction polynomial at hand-computed points;
 * an unconnected input is an error. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

static edl_log tlog = {edl_log_stderr, NULL, 0};
static edl_log quiet = {NULL, NULL, 0};

/* Heun (RK2) with step h from t0 to t1 of the lag harness with input u(t);
 * step_completed after every step, as the solver would. */
static double integrate(edl_harness *h, double (*u)(double), double t0, double t1, double dt) {
    double *x = edl_harness_x(h), *in = edl_harness_u(h);
    for (double t = t0; t < t1 - 1e-12; t += dt) {
        double x0 = x[0];
        in[0] = u(t);
        edl_harness_eval(h, t);
        double k1 = edl_harness_xdot(h)[0];
        x[0] = x0 + dt * k1;
        in[0] = u(t + dt);
        edl_harness_eval(h, t + dt);
        double k2 = edl_harness_xdot(h)[0];
        x[0] = x0 + 0.5 * dt * (k1 + k2);
        edl_harness_step_completed(h, t + dt);
    }
    return x[0];
}

static double step_at_0(double t) { return t >= 0.0 ? 1.0 : 0.0; }
static double ramp(double t) { return 2.0 * t; }

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/effects.so") == 0, "load effects.so");
    const edl_component_desc *dl = edl_registry_find(reg, "edl.effects.lag");
    const edl_component_desc *dg = edl_registry_find(reg, "edl.effects.gain");
    const edl_component_desc *df = edl_registry_find(reg, "edl.effects.friction");
    CHECK(dl && dg && df, "components registered");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    if (!dl || !dg || !df || !m) return check_done();

    /* lag without dead time: y(t) = 1 - exp(-t/tau) for a unit step from y = 0 */
    const double tau = 2.0, dt = 1e-3;
    edl_harness *h = edl_harness_create(dl, m, &tlog);
    edl_harness_set_param(h, "tau", tau);
    edl_harness_set_param(h, "y_nominal", 5.0);
    CHECK(edl_harness_setup(h) == EDL_OK, "lag setup");
    CHECK(edl_harness_nominal(h)[0] == 5.0, "nominal from y_nominal");
    edl_harness_x(h)[0] = 0.0;
    double y1 = integrate(h, step_at_0, 0.0, 1.0, dt);
    CHECK_REL(y1, 1.0 - exp(-1.0 / tau), 1e-6, 1e-3);
    double y3 = integrate(h, step_at_0, 1.0, 3.0, dt);
    CHECK_REL(y3, 1.0 - exp(-3.0 / tau), 1e-6, 1e-3);
    edl_harness_eval(h, 3.0);
    CHECK(edl_harness_y(h)[0] == edl_harness_x(h)[0], "output is the state");
    /* steady state: u = y gives dy/dt = 0 */
    edl_harness_x(h)[0] = 7.5;
    edl_harness_u(h)[0] = 7.5;
    edl_harness_eval(h, 3.0);
    CHECK(edl_harness_xdot(h)[0] == 0.0, "dy/dt = 0 at y = u");
    edl_harness_free(h);

    /* lag with a dead time: nothing before tau_d, then the delayed step response */
    const double tau_d = 0.75;
    h = edl_harness_create(dl, m, &tlog);
    edl_harness_set_param(h, "tau", tau);
    edl_harness_set_param(h, "tau_d", tau_d);
    CHECK(edl_harness_setup(h) == EDL_OK, "lag + dead time setup");
    edl_harness_x(h)[0] = 0.0;
    edl_harness_u(h)[0] = 0.0;
    edl_harness_step_completed(h, -1.0); /* the input was 0 before the step */
    edl_harness_step_completed(h, -1e-9);
    double ya = integrate(h, step_at_0, 0.0, 0.7, dt);
    CHECK(fabs(ya) < 1e-9, "no response before the dead time (y = %g)", ya);
    double yb = integrate(h, step_at_0, 0.7, 2.75, dt);
    CHECK_REL(yb, 1.0 - exp(-(2.75 - tau_d) / tau), 2e-3, 1e-3);
    edl_harness_free(h);

    /* the delayed value of a ramp is the ramp at t - tau_d: with y on the
     * ramp's steady lag trajectory, dy/dt = (2 (t - tau_d) - y)/tau */
    h = edl_harness_create(dl, m, &tlog);
    edl_harness_set_param(h, "tau", tau);
    edl_harness_set_param(h, "tau_d", tau_d);
    edl_harness_set_param(h, "dt_hist", 0.01);
    CHECK(edl_harness_setup(h) == EDL_OK, "ramp setup");
    for (double t = 0.0; t <= 5.0 + 1e-12; t += 0.05) {
        edl_harness_u(h)[0] = ramp(t);
        edl_harness_step_completed(h, t);
    }
    edl_harness_x(h)[0] = 3.0;
    edl_harness_u(h)[0] = ramp(5.02);
    edl_harness_eval(h, 5.02);
    CHECK_REL(edl_harness_xdot(h)[0], (2.0 * (5.02 - tau_d) - 3.0) / tau, 1e-12, 1e-9);
    edl_harness_free(h);

    /* gain: y = gain u + offset */
    edl_harness *g = edl_harness_create(dg, m, &tlog);
    edl_harness_set_param(g, "gain", 1.08);
    edl_harness_set_param(g, "offset", -0.004);
    CHECK(edl_harness_setup(g) == EDL_OK, "gain setup");
    edl_harness_u(g)[0] = 0.25;
    CHECK(edl_harness_eval(g, 0.0) == EDL_OK, "gain eval");
    CHECK_REL(edl_harness_y(g)[0], 1.08 * 0.25 - 0.004, 1e-14, 1e-9);
    edl_harness_free(g);
    g = edl_harness_create(dg, m, &quiet);
    edl_harness_setup(g);
    edl_harness_u(g)[0] = NAN;
    CHECK(edl_harness_eval(g, 0.0) == EDL_ERROR, "unconnected input refused");
    edl_harness_free(g);

    /* friction: M_f = c0 + c1 N + c2 N^2 at N = 1.5 (1500 rpm): 20 + 15 + 11.25 = 46.25 */
    edl_harness *f = edl_harness_create(df, m, &tlog);
    edl_harness_set_param(f, "c_0", 20.0);
    edl_harness_set_param(f, "c_1", 10.0);
    edl_harness_set_param(f, "c_2", 5.0);
    CHECK(edl_harness_setup(f) == EDL_OK, "friction setup");
    edl_harness_u(f)[edl_harness_input(f, "M_in")] = 1000.0;
    edl_harness_u(f)[edl_harness_input(f, "n")] = 1500.0;
    CHECK(edl_harness_eval(f, 0.0) == EDL_OK, "friction eval");
    CHECK_REL(edl_harness_y(f)[edl_harness_output(f, "M_f")], 46.25, 1e-14, 1e-9);
    CHECK_REL(edl_harness_y(f)[edl_harness_output(f, "M_out")], 1000.0 - 46.25, 1e-14, 1e-9);
    edl_harness_free(f);

    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

/* rotor — test plugin: a phase that never stops turning, theta' = w (1 +
 * e sin theta) with 0 <= e < 1, and a lag r' = (cos theta - r)/tau that
 * follows it: no steady state at all (theta' >= w (1 - e) > 0), a periodic
 * motion a solver must resolve.  It counts its derivative evaluations in an
 * exported global so that a test can bound the effort a failing
 * steady-state search spends. */
#include <math.h>
#include "edl/plugin.h"

EDL_EXPORT long rotor_derivative_calls;

typedef struct { double w, e, tau; } rotor_self;
static const edl_param_desc params[] = {
    {"w", "rad/s", EDL_PARAM_REAL, 6.283185307179586, 1e-3, 1e3, NULL, 0, "mean angular speed"},
    {"e", "-", EDL_PARAM_REAL, 0.5, 0.0, 0.99, NULL, 0, "speed modulation"},
    {"tau", "s", EDL_PARAM_REAL, 0.1, 1e-6, 1e3, NULL, 0, "lag time constant"}};
static const edl_state_desc states[] = {{"theta", "rad", 1.0, 0, "phase"}, {"r", "-", 1.0, 0, "lagged cos(theta)"}};
static const edl_signal_desc outputs[] = {{"y", "-", "r", 0}};

static edl_status setup(void *self, const edl_host_t *h, void *ctx, const double *p, const char *const *s) {
    rotor_self *r = self;
    r->w = p[0];
    r->e = p[1];
    r->tau = p[2];
    return EDL_OK;
}
static edl_status init(void *self, double *x0, double *nom) { x0[0] = 0.0; x0[1] = 1.0; return EDL_OK; }
static edl_status out(void *self, const edl_eval *ev) { ev->y[0] = ev->x[1]; return EDL_OK; }
static edl_status der(void *self, const edl_eval *ev) {
    const rotor_self *r = self;
    rotor_derivative_calls++;
    ev->xdot[0] = r->w * (1.0 + r->e * sin(ev->x[0]));
    ev->xdot[1] = (cos(ev->x[0]) - ev->x[1]) / r->tau;
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.rotor", "1.0", "a phase that never stops turning (no steady state)", 0,
    sizeof(rotor_self), 0, NULL, 3, params, 2, states, 0, NULL, 1, outputs, setup, init, out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("rotor", all);

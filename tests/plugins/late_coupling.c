/* late_coupling — test plugin: x1' = -a x1 + c(t) x2, x2' = -b x2 with
 * c(t) = 0 before t_on and c from t_on on.  The component's own block is
 * in the structural pattern whole, but the entry (x1, x2) of the Jacobian
 * is exactly zero until t_on: a test of the Newton matrix that leaves out
 * entries zero so far and takes them back in when they are not. */
#include "edl/plugin.h"

typedef struct { double a, b, c, t_on; } late_self;
static const edl_param_desc params[] = {
    {"a", "1/s", EDL_PARAM_REAL, 1.0, 0.0, 1e9, NULL, 0, "decay rate of x1"},
    {"b", "1/s", EDL_PARAM_REAL, 3.0, 0.0, 1e9, NULL, 0, "decay rate of x2"},
    {"c", "1/s", EDL_PARAM_REAL, 5.0, -1e9, 1e9, NULL, 0, "coupling of x2 into x1 from t_on"},
    {"t_on", "s", EDL_PARAM_REAL, 0.5, -1e9, 1e9, NULL, 0, "time the coupling starts"}};
static const edl_state_desc states[] = {{"x1", "-", 1.0, 0, "driven decay"}, {"x2", "-", 1.0, 0, "free decay"}};
static const edl_signal_desc outputs[] = {{"x1", "-", "x1", 0}, {"x2", "-", "x2", 0}};

static edl_status setup(void *self, const edl_host_t *h, void *ctx, const double *p, const char *const *s) {
    late_self *w = self;
    w->a = p[0];
    w->b = p[1];
    w->c = p[2];
    w->t_on = p[3];
    return EDL_OK;
}
static edl_status init(void *self, double *x0, double *nom) {
    x0[0] = 1.0;
    x0[1] = 1.0;
    return EDL_OK;
}
static edl_status out(void *self, const edl_eval *ev) {
    ev->y[0] = ev->x[0];
    ev->y[1] = ev->x[1];
    return EDL_OK;
}
static edl_status der(void *self, const edl_eval *ev) {
    const late_self *w = self;
    ev->xdot[0] = -w->a * ev->x[0] + (ev->t >= w->t_on ? w->c : 0.0) * ev->x[1];
    ev->xdot[1] = -w->b * ev->x[1];
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.late_coupling", "1.0", "two decays, one driven by the other from t_on", 0,
    sizeof(late_self), 0, NULL, 4, params, 2, states, 0, NULL, 2, outputs, setup, init, out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("late_coupling", all);

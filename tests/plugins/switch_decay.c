/* switch_decay — test plugin: a decay x' = k (x_inf - x) whose rate k
 * changes from k1 to k2 at the first accepted step at or after t_sw, a mode
 * kept in the instance's memory by step_completed (the only place it may
 * change, plugin.h).  With k2 h >> 1 a fixed step whose matrix was made in
 * the old mode is explicit along the new stiff mode: a test of what the
 * worker of jac_async_steps replays. */
#include "edl/plugin.h"

typedef struct { double k1, k2, t_sw, x_inf; int switched; } switch_self;
static const edl_param_desc params[] = {
    {"k1", "1/s", EDL_PARAM_REAL, 1.0, 0.0, 1e9, NULL, 0, "rate before the switch"},
    {"k2", "1/s", EDL_PARAM_REAL, 2e4, 0.0, 1e9, NULL, 0, "rate after the switch"},
    {"t_sw", "s", EDL_PARAM_REAL, 0.5, -1e9, 1e9, NULL, 0, "time of the switch"},
    {"x_inf", "-", EDL_PARAM_REAL, 0.0, -1e9, 1e9, NULL, 0, "value decayed to"}};
static const edl_state_desc states[] = {{"x", "-", 1.0, 0, "decaying value"}};
static const edl_signal_desc outputs[] = {{"y", "-", "x", 0}};

static edl_status setup(void *self, const edl_host_t *h, void *ctx, const double *p, const char *const *s) {
    switch_self *w = self;
    w->k1 = p[0];
    w->k2 = p[1];
    w->t_sw = p[2];
    w->x_inf = p[3];
    return EDL_OK;
}
static edl_status init(void *self, double *x0, double *nom) { x0[0] = 1.0; return EDL_OK; }
static edl_status out(void *self, const edl_eval *ev) { ev->y[0] = ev->x[0]; return EDL_OK; }
static edl_status der(void *self, const edl_eval *ev) {
    const switch_self *w = self;
    ev->xdot[0] = (w->switched ? w->k2 : w->k1) * (w->x_inf - ev->x[0]);
    return EDL_OK;
}
static edl_status step(void *self, double t, const double *x, const double *u) {
    switch_self *w = self;
    if (t >= w->t_sw) w->switched = 1;
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.switch_decay", "1.0", "a decay whose rate switches in step_completed", 0,
    sizeof(switch_self), 0, NULL, 4, params, 1, states, 0, NULL, 1, outputs, setup, init, out, der, step, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("switch_decay", all);

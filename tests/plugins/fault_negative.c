/* fault_negative — test plugin: a positive state (a mass m, flagged
 * EDL_STATE_POSITIVE) that decays as dm/dt = -m/tau until t_fault, then is
 * drained at a constant rate that takes it below zero: dm/dt = -rate, also
 * at m <= 0 (a component that keeps drawing from an empty volume). */
#include <math.h>
#include "edl/plugin.h"
typedef struct { double tau, t_fault, rate; } neg_self;
static const edl_param_desc params[] = {
    {"tau", "s", EDL_PARAM_REAL, 1.0, 1e-6, 1e6, NULL, 0, "time constant"},
    {"t_fault", "s", EDL_PARAM_REAL, 0.5, 0, 1e9, NULL, 0, "time the drain starts"},
    {"rate", "kg/s", EDL_PARAM_REAL, 2.0, 0, 1e9, NULL, 0, "drain after t_fault"},
};
static const edl_state_desc states[] = {{"m", "kg", 1.0, EDL_STATE_POSITIVE, "mass held"}};
static const edl_signal_desc outputs[] = {{"y", "kg", "the mass", 0}};
static edl_status setup(void *self, const edl_host_t *h, void *ctx, const double *r,
                        const char *const *s) {
    neg_self *f = self;
    f->tau = r[0];
    f->t_fault = r[1];
    f->rate = r[2];
    return EDL_OK;
}
static edl_status init(void *self, double *x0, double *nom) { x0[0] = 1.0; return EDL_OK; }
static edl_status out(void *self, const edl_eval *ev) { ev->y[0] = ev->x[0]; return EDL_OK; }
static edl_status der(void *self, const edl_eval *ev) {
    const neg_self *f = self;
    ev->xdot[0] = ev->t < f->t_fault ? -ev->x[0] / f->tau : -f->rate;
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.fault_negative", "1.0",
    "positive state m drained below zero after t_fault", 0, sizeof(neg_self),
    0, NULL, 3, params, 1, states, 0, NULL, 1, outputs,
    setup, init, out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("fault_negative", all);

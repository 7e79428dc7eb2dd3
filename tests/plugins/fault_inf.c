/* fault_inf — test plugin: dx/dt = -x/tau until t_fault, then +Inf in the
 * derivative (mode 0) or in the output y (mode 1, the state stays finite). */
#include "fault_common.h"
typedef struct { fault_self f; double mode; } inf_self;
static const edl_param_desc params[] = {
    {"tau", "s", EDL_PARAM_REAL, 1.0, 1e-6, 1e6, NULL, 0, "time constant"},
    {"t_fault", "s", EDL_PARAM_REAL, 0.5, 0, 1e9, NULL, 0, "time of the fault"},
    {"mode", "-", EDL_PARAM_REAL, 0, 0, 1, NULL, 0, "0: derivative Inf, 1: output Inf"},
};
static edl_status setup(void *self, const edl_host_t *h, void *ctx, const double *r,
                        const char *const *s) {
    inf_self *f = self;
    fault_setup(&f->f, h, ctx, r, s);
    f->mode = r[2];
    return EDL_OK;
}
static edl_status out(void *self, const edl_eval *ev) {
    const inf_self *f = self;
    if (!(f->mode > 0.5 && ev->t >= f->f.t_fault)) return fault_out(self, ev);
    ev->y[0] = INFINITY;
    return EDL_OK;
}
static edl_status der(void *self, const edl_eval *ev) {
    const inf_self *f = self;
    ev->xdot[0] = f->mode < 0.5 && ev->t >= f->f.t_fault ? INFINITY : -ev->x[0] / f->f.tau;
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.fault_inf", "1.0", "derivative or output +Inf after t_fault", 0,
    sizeof(inf_self), 0, NULL, 3, params, 1, fault_states, 0, NULL, 1, fault_outputs,
    setup, fault_init, out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("fault_inf", all);

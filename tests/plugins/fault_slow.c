/* fault_slow — test plugin: dx/dt = -x/tau, sleeping `sleep` seconds in
 * every step_completed, so a run takes long enough to be interrupted. */
#include <time.h>
#include "fault_common.h"
typedef struct { fault_self f; double sleep; } slow_self;
static const edl_param_desc params[] = {
    {"tau", "s", EDL_PARAM_REAL, 1.0, 1e-6, 1e6, NULL, 0, "time constant"},
    {"t_fault", "s", EDL_PARAM_REAL, 0.5, 0, 1e9, NULL, 0, "unused"},
    {"sleep", "s", EDL_PARAM_REAL, 1e-3, 0, 1, NULL, 0, "wall time slept per accepted step"},
};
static edl_status setup(void *self, const edl_host_t *h, void *ctx, const double *r,
                        const char *const *s) {
    slow_self *f = self;
    fault_setup(&f->f, h, ctx, r, s);
    f->sleep = r[2];
    return EDL_OK;
}
static edl_status der(void *self, const edl_eval *ev) {
    ev->xdot[0] = -ev->x[0] / ((slow_self *)self)->f.tau;
    return EDL_OK;
}
static edl_status step(void *self, double t, const double *x, const double *u) {
    double s = ((slow_self *)self)->sleep;
    struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    nanosleep(&ts, NULL);
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.fault_slow", "1.0", "sleeps in every step_completed", 0,
    sizeof(slow_self), 0, NULL, 3, params, 1, fault_states, 0, NULL, 1, fault_outputs,
    setup, fault_init, fault_out, der, step, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("fault_slow", all);

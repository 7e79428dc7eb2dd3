/* fault_stiff_fail — test plugin the solver cannot integrate past t_fault:
 * dx/dt = -x/tau until an accepted step reaches t_fault (noted in
 * step_completed, the one place an instance may change its memory: the
 * component "breaks" there), then a derivative of amplitude `gain` that
 * is discontinuous everywhere, a hash of the bits of
 *   mode 0: t  — no step is small enough for the error test: CVODE fails
 *               with repeated error-test failures (CV_ERR_FAILURE);
 *   mode 1: x, constant on cells of width `cell` — the Newton iteration
 *               never settles: repeated convergence failures (CV_CONV_FAILURE).
 * Deterministic; fails within a few hundred evaluations.  (A chaos that
 * starts at a fixed time instead, in the pure derivative, lets CVODE creep
 * up to that time with ever smaller successful steps for ever.) */
#include <string.h>
#include "fault_common.h"
typedef struct { fault_self f; double gain, mode, cell; int broken; } stiff_self;
static const edl_param_desc params[] = {
    {"tau", "s", EDL_PARAM_REAL, 1.0, 1e-6, 1e6, NULL, 0, "time constant"},
    {"t_fault", "s", EDL_PARAM_REAL, 0.5, 0, 1e9, NULL, 0, "time the chaos starts (first step at or past it)"},
    {"gain", "1/s", EDL_PARAM_REAL, 1e100, 0, 1e200, NULL, 0, "amplitude of the chaotic derivative"},
    {"mode", "-", EDL_PARAM_REAL, 0, 0, 1, NULL, 0, "0: chaotic in t, 1: chaotic in x"},
    {"cell", "-", EDL_PARAM_REAL, 1e-2, 1e-12, 1, NULL, 0, "mode 1: width of the cells in x"},
};
static edl_status setup(void *self, const edl_host_t *h, void *ctx, const double *r,
                        const char *const *s) {
    stiff_self *f = self;
    fault_setup(&f->f, h, ctx, r, s);
    f->gain = r[2];
    f->mode = r[3];
    f->cell = r[4];
    f->broken = 0;
    return EDL_OK;
}
/* splitmix64 of the bits of v: in [-1, 1), a new value for any change */
static double noise(double v) {
    uint64_t z;
    memcpy(&z, &v, sizeof z);
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double)(z >> 11) / 4503599627370496.0 - 1.0;
}
static edl_status der(void *self, const edl_eval *ev) {
    const stiff_self *f = self;
    if (!f->broken) ev->xdot[0] = -ev->x[0] / f->f.tau;
    else if (f->mode < 0.5) ev->xdot[0] = f->gain * noise(ev->t);
    else ev->xdot[0] = f->gain * noise(floor(ev->x[0] / f->cell));
    return EDL_OK;
}
static edl_status step(void *self, double t, const double *x, const double *u) {
    stiff_self *f = self;
    if (t >= f->f.t_fault) f->broken = 1;
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.fault_stiff_fail", "1.0",
    "derivative discontinuous everywhere after t_fault: the solver cannot converge", 0,
    sizeof(stiff_self), 0, NULL, 5, params, 1, fault_states, 0, NULL, 1, fault_outputs,
    setup, fault_init, fault_out, der, step, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("fault_stiff_fail", all);

/* loop_pair — test plugin: an integral controller and the plant it drives,
 * wired in a loop that is closed only through the controller's derivative.
 *   test.integral_ctl: cmd = z (outputs), z' = k (ref - meas) (derivatives);
 *                      FEEDTHROUGH (cmd also reads the input `bias`), and it
 *                      declares (org.edl.dependencies/1) that cmd does not
 *                      read `meas`;
 *   test.gain:         y = g u;
 *   test.liar:         y = u, but declares that y reads no input (a wrong
 *                      declaration the host must catch: it orders by it);
 *   test.split:        c = v, y = u, declaring nothing (so each output reads
 *                      both inputs): wired as plant.u = c, u = plant.y it
 *                      makes a component cycle that one more pass settles.
 * They count their outputs() calls in an exported global, so that a test can
 * see how often the host evaluates them per right-hand side. */
#include "edl/plugin.h"

EDL_EXPORT long loop_pair_output_calls;

enum { U_BIAS, U_MEAS };
typedef struct { double k, ref; } ctl_self;
static const edl_param_desc ctl_params[] = {
    {"k", "1/s", EDL_PARAM_REAL, 2.0, 0.0, 1e3, NULL, 0, "integral gain"},
    {"ref", "-", EDL_PARAM_REAL, 1.0, -1e3, 1e3, NULL, 0, "setpoint"}};
static const edl_state_desc ctl_states[] = {{"z", "-", 1.0, 0, "integral"}};
static const edl_signal_desc ctl_inputs[] = {{"bias", "-", "added to the command", 0.0},
                                              {"meas", "-", "measured plant output", 0.0}};
static const edl_signal_desc ctl_outputs[] = {{"cmd", "-", "z + bias", 0}};

static edl_status ctl_setup(void *self, const edl_host_t *h, void *ctx, const double *p, const char *const *s) {
    ctl_self *c = self;
    c->k = p[0];
    c->ref = p[1];
    return EDL_OK;
}
static edl_status ctl_init(void *self, double *x0, double *nom) { x0[0] = 0.25; return EDL_OK; }
static edl_status ctl_out(void *self, const edl_eval *ev) {
    loop_pair_output_calls++;
    ev->y[0] = ev->x[0] + ev->u[U_BIAS];
    return EDL_OK;
}
static edl_status ctl_der(void *self, const edl_eval *ev) {
    const ctl_self *c = self;
    ev->xdot[0] = c->k * (c->ref - ev->u[U_MEAS]);
    return EDL_OK;
}
static const edl_dependency ctl_deps[] = {{EDL_RESULT_OUTPUT, 0, 0, EDL_BIT(U_BIAS), EDL_BIT(0)}};
EDL_DECLARE_DEPENDENCIES(ctl_extension, ctl_deps)

typedef struct { double g; } gain_self;
static const edl_param_desc gain_params[] = {{"g", "-", EDL_PARAM_REAL, 3.0, -1e3, 1e3, NULL, 0, "gain"}};
static const edl_signal_desc gain_inputs[] = {{"u", "-", "input", 0.0}};
static const edl_signal_desc gain_outputs[] = {{"y", "-", "g u", 0}};
static edl_status gain_setup(void *self, const edl_host_t *h, void *ctx, const double *p, const char *const *s) {
    ((gain_self *)self)->g = p[0];
    return EDL_OK;
}
static edl_status gain_out(void *self, const edl_eval *ev) {
    loop_pair_output_calls++;
    ev->y[0] = ((const gain_self *)self)->g * ev->u[0];
    return EDL_OK;
}

static edl_status liar_setup(void *self, const edl_host_t *h, void *ctx, const double *p, const char *const *s) {
    return EDL_OK;
}
static edl_status liar_out(void *self, const edl_eval *ev) {
    loop_pair_output_calls++;
    ev->y[0] = ev->u[0];
    return EDL_OK;
}
static const edl_dependency liar_deps[] = {{EDL_RESULT_OUTPUT, 0, 0, 0, 0}};
EDL_DECLARE_DEPENDENCIES(liar_extension, liar_deps)

static edl_status split_out(void *self, const edl_eval *ev) {
    loop_pair_output_calls++;
    ev->y[0] = ev->u[0];
    ev->y[1] = ev->u[1];
    return EDL_OK;
}
static const edl_signal_desc split_inputs[] = {{"v", "-", "copied to c", 0.0}, {"u", "-", "copied to y", 0.0}};
static const edl_signal_desc split_outputs[] = {{"c", "-", "v", 0}, {"y", "-", "u", 0}};

static const edl_component_desc ctl_desc = {
    sizeof(edl_component_desc), "test.integral_ctl", "1.0", "integral controller, loop closed in derivatives()",
    EDL_FEEDTHROUGH, sizeof(ctl_self), 0, NULL, 2, ctl_params, 1, ctl_states, 2, ctl_inputs, 1, ctl_outputs,
    ctl_setup, ctl_init, ctl_out, ctl_der, NULL, NULL, ctl_extension};
static const edl_component_desc gain_desc = {
    sizeof(edl_component_desc), "test.gain", "1.0", "y = g u", EDL_FEEDTHROUGH, sizeof(gain_self),
    0, NULL, 1, gain_params, 0, NULL, 1, gain_inputs, 1, gain_outputs, gain_setup, NULL, gain_out, NULL, NULL, NULL,
    NULL};
static const edl_component_desc liar_desc = {
    sizeof(edl_component_desc), "test.liar", "1.0", "y = u, declared as reading no input", EDL_FEEDTHROUGH, sizeof(int),
    0, NULL, 0, NULL, 0, NULL, 1, gain_inputs, 1, gain_outputs, liar_setup, NULL, liar_out, NULL, NULL, NULL,
    liar_extension};
static const edl_component_desc split_desc = {
    sizeof(edl_component_desc), "test.split", "1.0", "c = v, y = u, dependencies undeclared", EDL_FEEDTHROUGH,
    sizeof(int), 0, NULL, 0, NULL, 0, NULL, 2, split_inputs, 2, split_outputs, liar_setup, NULL, split_out, NULL,
    NULL, NULL, NULL};
static const edl_component_desc *all[] = {&ctl_desc, &gain_desc, &liar_desc, &split_desc};
EDL_DECLARE_PLUGIN("loop_pair", all);

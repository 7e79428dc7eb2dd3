/* first_order_lag.c — a minimal out-of-tree EDL component plugin:
 * a first-order lag  T dy/dt = u - y  with input u, output y.
 * Build (one command, no libedl needed):
 *   cc -std=c99 -shared -fPIC -I EDL/libedl/include first_order_lag.c -o lag.so
 * Use: put lag.so in a directory listed in EDL_PLUGIN_PATH and name
 * "example.lag" as a component's plugin in a model file. */
#include "edl/plugin.h"

typedef struct { double T, y0; } lag; /* the instance: the host allocates sizeof(lag) */

static const edl_param_desc params[] = {
    {"T", "s", EDL_PARAM_REAL, 1.0, 1e-6, 1e6, NULL, 0, "time constant"},
    {"y0", "-", EDL_PARAM_REAL, 0.0, -1e12, 1e12, NULL, 0, "initial output"},
};
static const edl_state_desc states[] = {{"y", "-", 1.0, 0, "lagged signal"}};
static const edl_signal_desc inputs[] = {{"u", "-", "signal to lag", 0.0}};
static const edl_signal_desc outputs[] = {{"y_out", "-", "lagged signal", 0.0}};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *r,
                        const char *const *s) {
    lag *l = self;
    l->T = r[0]; /* parameters arrive in descriptor order, range-checked */
    l->y0 = r[1];
    return EDL_OK;
}
static edl_status init(void *self, double *x0, double *nominal) {
    x0[0] = ((lag *)self)->y0;
    return EDL_OK;
}
static edl_status outputs_fn(void *self, const edl_eval *ev) {
    ev->y[0] = ev->x[0];
    return EDL_OK;
}
static edl_status derivatives_fn(void *self, const edl_eval *ev) {
    ev->xdot[0] = (ev->u[0] - ev->x[0]) / ((lag *)self)->T;
    return EDL_OK;
}

static const edl_component_desc lag_desc = {
    sizeof(edl_component_desc), "example.lag", "1.0.0", "first-order lag T dy/dt = u - y",
    0, sizeof(lag),
    0, NULL, 2, params, 1, states, 1, inputs, 1, outputs,
    setup, init, outputs_fn, derivatives_fn, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&lag_desc};
EDL_DECLARE_PLUGIN("example_lag", all);

/* edl.signal.integrator — y = y0 + integral of k u dt: a bookkeeping
 * integral (fuel mass injected, heat rejected) for balances over a run. */
#include "edl/plugin.h"

typedef struct { double k, y0, nominal; } integrator;

enum { P_K, P_Y0, P_NOMINAL };
static const edl_param_desc params[] = {
    {"k", "-", EDL_PARAM_REAL, 1.0, -1e30, 1e30, NULL, 0, "gain on the input (output unit per input unit and second)"},
    {"y0", "-", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0, "initial value"},
    {"nominal", "-", EDL_PARAM_REAL, 1.0, 1e-30, 1e30, NULL, 0,
     "scale of the integral over a run (its absolute error tolerance is atol times this)"},
};
static const edl_state_desc states[] = {
    {"y", "-", 1.0, EDL_STATE_ACCUMULATOR, "the integral (bookkeeping: no derivative depends on it)"}};
static const edl_signal_desc inputs[] = {{"u", "-", "signal to integrate", 0.0}};
static const edl_signal_desc outputs[] = {{"y_out", "-", "the integral", 0.0}};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *r,
                        const char *const *s) {
    integrator *g = self;
    g->k = r[P_K];
    g->y0 = r[P_Y0];
    g->nominal = r[P_NOMINAL];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    x0[0] = ((integrator *)self)->y0;
    nominal[0] = ((integrator *)self)->nominal;
    return EDL_OK;
}

static edl_status compute_outputs(void *self, const edl_eval *ev) {
    ev->y[0] = ev->x[0];
    return EDL_OK;
}

static edl_status compute_derivatives(void *self, const edl_eval *ev) {
    ev->xdot[0] = ((const integrator *)self)->k * ev->u[0];
    return EDL_OK;
}

const edl_component_desc edl_signal_integrator_desc = {
    sizeof(edl_component_desc), "edl.signal.integrator", "1.0.0",
    "Bookkeeping integral y = y0 + int k u dt of a signal (an accumulator state: the steady-state solve holds it).",
    0, sizeof(integrator), 0, NULL, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs), outputs, setup, initial_state, compute_outputs,
    compute_derivatives, NULL, NULL, NULL};

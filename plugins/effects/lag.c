/*
 * edl.effects.lag — dead time then a first-order lag on a signal:
 *     dy/dt = (u(t - tau_d) - y) / tau
 * (a sensor's time constant and transport delay when it sits between a
 * component output and a model output; an actuator's when it sits between a
 * model input and the component it drives).  The output is the state (no
 * feedthrough); at a steady state y = u.  The dead time keeps a history of
 * the input (edl/deadtime.h) recorded in step_completed().
 */
#include "effects.h"
#include "edl/deadtime.h"

enum { P_TAU, P_TAU_D, P_DT_HIST, P_Y_INIT, P_Y_NOM, NPAR };

typedef struct {
    fx_host h;
    double tau, y_init, y_nom;
    edl_deadtime d;
} lag;

static const edl_param_desc params[] = {
    {"tau", "s", EDL_PARAM_REAL, 1.0, 1e-6, 1e4, NULL, 0, "time constant of the first-order lag"},
    {"tau_d", "s", EDL_PARAM_REAL, 0.0, 0.0, 600.0, NULL, 0, "dead time (transport delay) before the lag; 0: none"},
    {"dt_hist", "s", EDL_PARAM_REAL, 1e-3, 1e-6, 10.0, NULL, 0,
     "resolution of the stored input history for the dead time (points at least this far apart; "
     "ceil(tau_d/dt_hist) + 3 points are kept)"},
    {"y_init", "(signal)", EDL_PARAM_REAL, 0.0, -1e15, 1e15, NULL, 0,
     "initial output when the simulation starts from the given states (a steady start sets y = u)"},
    {"y_nominal", "(signal)", EDL_PARAM_REAL, 1.0, 1e-15, 1e15, NULL, 0,
     "typical magnitude of the signal: the state's nominal for the solver's error weights"},
};

static const edl_state_desc states[] = {
    {"y", "(signal)", 1.0, 0, "lagged signal, in the unit of the input"},
};

static const edl_signal_desc inputs[] = {
    {"u", "(signal)", "signal to delay and lag (any unit; the output has the same)", NAN},
};

static const edl_signal_desc outputs_[] = {
    {"y", "(signal)", "delayed and lagged signal", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp, const char *const *sp) {
    lag *a = self;
    a->h.host = host;
    a->h.ctx = ctx;
    a->tau = rp[P_TAU];
    a->y_init = rp[P_Y_INIT];
    a->y_nom = rp[P_Y_NOM];
    return edl_deadtime_init(&a->d, host, ctx, rp[P_TAU_D], rp[P_DT_HIST], "tau_d") ? EDL_ERROR : EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    lag *a = self;
    x0[0] = a->y_init;
    nominal[0] = a->y_nom;
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    ev->y[0] = ev->x[0];
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    lag *a = self;
    if (fx_input_missing(&a->h, ev->u[0], "u")) return EDL_ERROR;
    ev->xdot[0] = (edl_deadtime_value(&a->d, ev->t, ev->u[0]) - ev->x[0]) / a->tau;
    return EDL_OK;
}

static edl_status step_completed(void *self, double t, const double *x, const double *u) {
    lag *a = self;
    edl_deadtime_record(&a->d, t, u[0]);
    return EDL_OK;
}

static void teardown(void *self) {
    lag *a = self;
    if (a->h.host) edl_deadtime_free(&a->d, a->h.host);
}

const edl_component_desc edl_effects_lag_desc = {
    sizeof(edl_component_desc), "edl.effects.lag", "1.0.0",
    "Dead time tau_d then a first-order lag tau on a signal, dy/dt = (u(t - tau_d) - y)/tau: "
    "a sensor's dynamics between a component output and a model output, or an actuator's between "
    "a model input and the component it drives (signal component, no ports).",
    0, sizeof(lag),
    0, NULL, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, initial_state, outputs, derivatives, step_completed, teardown, NULL};

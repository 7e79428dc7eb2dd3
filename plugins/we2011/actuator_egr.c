/*
 * we2011.actuator_egr — the EGR-valve actuator of the WE2011 model: the
 * command delayed by tau_degr drives two first-order lags,
 *     d u_1/dt = (u_egr(t - tau_degr) - u_1) / tau_egr1
 *     d u_2/dt = (u_egr(t - tau_degr) - u_2) / tau_egr2
 *     u_act    = K_egr u_1 - (K_egr - 1) u_2
 * whose difference gives the valve its overshoot.  The dead time keeps a
 * history of the command (edl/deadtime.h) recorded in step_completed(); outputs
 * depend on the states only (no feedthrough).
 */
#include <math.h>
#include "we2011.h"
#include "edl/deadtime.h"

enum { P_TAU_DEGR, P_TAU_EGR1, P_TAU_EGR2, P_K_EGR, P_U_INIT, P_DT_HIST, NPAR };

typedef struct {
    we_host h;
    double tau1, tau2, K, u_init;
    edl_deadtime dt;
} actuator_egr;

static const edl_param_desc params[] = {
    {"tau_degr", "s", EDL_PARAM_REAL, 0.065, 0.0, 10.0, NULL, 0, "dead time of the actuator"},
    {"tau_egr1", "s", EDL_PARAM_REAL, 0.05, 1e-6, 100.0, NULL, 0, "time constant of the first lag (u_1)"},
    {"tau_egr2", "s", EDL_PARAM_REAL, 0.13, 1e-6, 100.0, NULL, 0, "time constant of the second lag (u_2)"},
    {"K_egr", "-", EDL_PARAM_REAL, 1.8, 0.0, 100.0, NULL, 0,
     "weight of u_1 in u_act = K_egr u_1 - (K_egr - 1) u_2 (1: a single lag)"},
    {"u_init", "%", EDL_PARAM_REAL, 0.0, 0.0, 100.0, NULL, 0, "initial position of both lags (uInit_egr)"},
    {"dt_hist", "s", EDL_PARAM_REAL, 1e-4, 1e-7, 1.0, NULL, 0,
     "resolution of the stored command history (points at least this far apart; "
     "the buffer holds ceil(tau_degr/dt_hist) + 3 points)"},
};

static const edl_state_desc states[] = {
    {"u_1", "%", 50.0, 0, "output of the fast lag (tau_egr1)"},
    {"u_2", "%", 50.0, 0, "output of the slow lag (tau_egr2)"},
};

static const edl_signal_desc inputs[] = {
    {"u_egr", "%", "EGR valve position command", NAN},
};

static const edl_signal_desc outputs_[] = {
    {"u_act", "%", "actuator position", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    actuator_egr *a = self;
    a->h.host = host;
    a->h.ctx = ctx;
    a->tau1 = rp[P_TAU_EGR1];
    a->tau2 = rp[P_TAU_EGR2];
    a->K = rp[P_K_EGR];
    a->u_init = rp[P_U_INIT];
    return edl_deadtime_init(&a->dt, host, ctx, rp[P_TAU_DEGR], rp[P_DT_HIST], "tau_degr")
               ? EDL_ERROR : EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    actuator_egr *a = self;
    x0[0] = x0[1] = a->u_init;
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    actuator_egr *a = self;
    ev->y[0] = a->K * ev->x[0] - (a->K - 1.0) * ev->x[1];
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    actuator_egr *a = self;
    if (we_input_missing(&a->h, ev->u[0], "u_egr")) return EDL_ERROR;
    double u_d = edl_deadtime_value(&a->dt, ev->t, ev->u[0]);
    ev->xdot[0] = (u_d - ev->x[0]) / a->tau1;
    ev->xdot[1] = (u_d - ev->x[1]) / a->tau2;
    return EDL_OK;
}

static edl_status step_completed(void *self, double t, const double *x, const double *u) {
    actuator_egr *a = self;
    edl_deadtime_record(&a->dt, t, u[0]);
    return EDL_OK;
}

static void teardown(void *self) {
    actuator_egr *a = self;
    if (a->h.host) edl_deadtime_free(&a->dt, a->h.host);
}

const edl_component_desc we2011_actuator_egr_desc = {
    sizeof(edl_component_desc), "we2011.actuator_egr", "1.0.0",
    "WE2011 EGR actuator: dead time tau_degr, then the weighted difference of two "
    "first-order lags (overshoot for K_egr > 1); output u_act feeds we2011.egr_valve.u_egr.",
    0, sizeof(actuator_egr),
    0, NULL, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, initial_state, outputs, derivatives, step_completed, teardown, NULL};

/*
 * we2011.actuator_vgt — the VGT actuator of the WE2011 model: the command
 * delayed by tau_dvgt, then a first-order lag,
 *     d u_vgt_lag / dt = (u_vgt(t - tau_dvgt) - u_vgt_lag) / tau_vgt,   u_act = u_vgt_lag.
 * The dead time keeps a history of the command (edl/deadtime.h) recorded in
 * step_completed(); outputs depend on the state only (no feedthrough).
 */
#include <math.h>
#include "we2011.h"
#include "edl/deadtime.h"

enum { P_TAU_DVGT, P_TAU_VGT, P_U_INIT, P_DT_HIST, NPAR };

typedef struct {
    we_host h;
    double tau, u_init;
    edl_deadtime dt;
} actuator_vgt;

static const edl_param_desc params[] = {
    {"tau_dvgt", "s", EDL_PARAM_REAL, 0.04, 0.0, 10.0, NULL, 0, "dead time of the actuator"},
    {"tau_vgt", "s", EDL_PARAM_REAL, 0.025, 1e-6, 100.0, NULL, 0, "time constant of the first-order lag"},
    {"u_init", "%", EDL_PARAM_REAL, 0.0, 0.0, 100.0, NULL, 0, "initial position (uInit_vgt)"},
    {"dt_hist", "s", EDL_PARAM_REAL, 1e-4, 1e-7, 1.0, NULL, 0,
     "resolution of the stored command history (points at least this far apart; "
     "the buffer holds ceil(tau_dvgt/dt_hist) + 3 points)"},
};

static const edl_state_desc states[] = {
    {"u_vgt_lag", "%", 50.0, 0, "actuator position (output of the lag)"},
};

static const edl_signal_desc inputs[] = {
    {"u_vgt", "%", "VGT position command", NAN},
};

static const edl_signal_desc outputs_[] = {
    {"u_act", "%", "actuator position", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    actuator_vgt *a = self;
    a->h.host = host;
    a->h.ctx = ctx;
    a->tau = rp[P_TAU_VGT];
    a->u_init = rp[P_U_INIT];
    return edl_deadtime_init(&a->dt, host, ctx, rp[P_TAU_DVGT], rp[P_DT_HIST], "tau_dvgt")
               ? EDL_ERROR : EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    actuator_vgt *a = self;
    x0[0] = a->u_init;
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    ev->y[0] = ev->x[0];
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    actuator_vgt *a = self;
    if (we_input_missing(&a->h, ev->u[0], "u_vgt")) return EDL_ERROR;
    double u_d = edl_deadtime_value(&a->dt, ev->t, ev->u[0]);
    ev->xdot[0] = (u_d - ev->x[0]) / a->tau;
    return EDL_OK;
}

static edl_status step_completed(void *self, double t, const double *x, const double *u) {
    actuator_vgt *a = self;
    edl_deadtime_record(&a->dt, t, u[0]);
    return EDL_OK;
}

static void teardown(void *self) {
    actuator_vgt *a = self;
    if (a->h.host) edl_deadtime_free(&a->dt, a->h.host);
}

const edl_component_desc we2011_actuator_vgt_desc = {
    sizeof(edl_component_desc), "we2011.actuator_vgt", "1.0.0",
    "WE2011 VGT actuator: dead time tau_dvgt then a first-order lag tau_vgt; "
    "output u_act feeds we2011.turbine.u_vgt.",
    0, sizeof(actuator_vgt),
    0, NULL, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, initial_state, outputs, derivatives, step_completed, teardown, NULL};

/*
 * edl.effects.friction — a torque loss growing with speed, taken off a
 * torque signal:
 *     M_f = c_0 + c_1 (n / 1000 rpm) + c_2 (n / 1000 rpm)^2,   M_out = M_in - M_f
 * (the quadratic friction mean effective pressure of mean-value engine
 * models, e.g. Heywood ch. 13 / Wahlstrom & Eriksson 2011 eq. for p_mf,
 * written as a torque over speed; placed between a cylinder's brake torque
 * and the model output or the components that read it).
 */
#include "effects.h"

enum { P_C0, P_C1, P_C2, NPAR };

typedef struct {
    fx_host h;
    double c[3];
} friction;

static const edl_param_desc params[] = {
    {"c_0", "N m", EDL_PARAM_REAL, 0.0, -1e5, 1e5, NULL, 0, "friction torque at zero speed"},
    {"c_1", "N m", EDL_PARAM_REAL, 0.0, -1e5, 1e5, NULL, 0, "friction torque per 1000 rpm"},
    {"c_2", "N m", EDL_PARAM_REAL, 0.0, -1e5, 1e5, NULL, 0, "friction torque per (1000 rpm)^2"},
};

static const edl_signal_desc inputs[] = {
    {"M_in", "N m", "torque before the loss (e.g. a cylinder block's M_e)", NAN},
    {"n", "rpm", "engine speed", NAN},
};

static const edl_signal_desc outputs_[] = {
    {"M_out", "N m", "torque after the loss, M_in - M_f", 0},
    {"M_f", "N m", "friction torque taken off", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp, const char *const *sp) {
    friction *f = self;
    f->h.host = host;
    f->h.ctx = ctx;
    for (int i = 0; i < 3; i++) f->c[i] = rp[P_C0 + i];
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    friction *f = self;
    if (fx_input_missing(&f->h, ev->u[0], "M_in") || fx_input_missing(&f->h, ev->u[1], "n")) return EDL_ERROR;
    double N = ev->u[1] / 1000.0;
    double M_f = f->c[0] + f->c[1] * N + f->c[2] * N * N;
    ev->y[0] = ev->u[0] - M_f;
    ev->y[1] = M_f;
    return EDL_OK;
}

const edl_component_desc edl_effects_friction_desc = {
    sizeof(edl_component_desc), "edl.effects.friction", "1.0.0",
    "Speed-dependent friction torque taken off a torque signal: M_f = c_0 + c_1 (n/1000 rpm) + "
    "c_2 (n/1000 rpm)^2, M_out = M_in - M_f (signal component, no ports).",
    EDL_FEEDTHROUGH, sizeof(friction),
    0, NULL, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

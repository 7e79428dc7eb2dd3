/*
 * edl.effects.gain — offset and gain on a signal:  y = gain u + offset
 * (a sensor's calibration error between a component output and a model
 * output; a scale on a command between a model input and its target).
 */
#include "effects.h"

enum { P_GAIN, P_OFFSET, NPAR };

typedef struct {
    fx_host h;
    double gain, offset;
} gain;

static const edl_param_desc params[] = {
    {"gain", "-", EDL_PARAM_REAL, 1.0, -1e6, 1e6, NULL, 0, "gain on the signal"},
    {"offset", "(signal)", EDL_PARAM_REAL, 0.0, -1e15, 1e15, NULL, 0, "offset, in the unit of the signal"},
};

static const edl_signal_desc inputs[] = {
    {"u", "(signal)", "signal (any unit; the output has the same)", NAN},
};

static const edl_signal_desc outputs_[] = {
    {"y", "(signal)", "gain u + offset", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp, const char *const *sp) {
    gain *g = self;
    g->h.host = host;
    g->h.ctx = ctx;
    g->gain = rp[P_GAIN];
    g->offset = rp[P_OFFSET];
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    gain *g = self;
    if (fx_input_missing(&g->h, ev->u[0], "u")) return EDL_ERROR;
    ev->y[0] = g->gain * ev->u[0] + g->offset;
    return EDL_OK;
}

const edl_component_desc edl_effects_gain_desc = {
    sizeof(edl_component_desc), "edl.effects.gain", "1.0.0",
    "Offset and gain on a signal, y = gain u + offset: a sensor's calibration error between a "
    "component output and a model output, or a scale on a command (signal component, no ports).",
    EDL_FEEDTHROUGH, sizeof(gain),
    0, NULL, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

/* edl.signal.gain — y = k u + b: unit changes and scalings between signal
 * outputs and inputs (e.g. a controller's % to a valve's 0..1). */
#include "edl/plugin.h"

typedef struct { double k, b; } gain;

enum { P_K, P_B };
static const edl_param_desc params[] = {
    {"k", "-", EDL_PARAM_REAL, 1.0, -1e30, 1e30, NULL, 0, "gain (unit: output unit per input unit)"},
    {"b", "-", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0, "offset (output unit)"},
};
static const edl_signal_desc inputs[] = {{"u", "-", "input signal", 0.0}};
static const edl_signal_desc outputs[] = {{"y", "-", "k u + b", 0.0}};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *r,
                        const char *const *s) {
    gain *g = self;
    g->k = r[P_K];
    g->b = r[P_B];
    return EDL_OK;
}

static edl_status compute_outputs(void *self, const edl_eval *ev) {
    const gain *g = self;
    ev->y[0] = g->k * ev->u[0] + g->b;
    return EDL_OK;
}

static const edl_component_desc gain_desc = {
    sizeof(edl_component_desc), "edl.signal.gain", "1.0.0",
    "Static gain and offset y = k u + b between two signals (no states).", EDL_FEEDTHROUGH,
    sizeof(gain), 0, NULL, EDL_COUNT(params), params, 0, NULL, EDL_COUNT(inputs), inputs,
    EDL_COUNT(outputs), outputs, setup, NULL, compute_outputs, NULL, NULL, NULL, NULL};

extern const edl_component_desc edl_signal_integrator_desc;
static const edl_component_desc *all[] = {&gain_desc, &edl_signal_integrator_desc};
EDL_DECLARE_PLUGIN("signal", all);

/*
 * we2011.egr_fraction — the EGR fraction of the charge, a signal component:
 *     x_egr = W_egr / (W_c + W_egr)   (0 when no flow)
 * Neither the cylinder nor the intake manifold sees W_c and W_egr apart
 * (the manifold only gets their sum), so this takes both as inputs.
 */
#include <math.h>
#include "we2011.h"

static const edl_signal_desc inputs[] = {
    {"W_c", "kg/s", "fresh-air flow (we2011.compressor.W_c)", NAN},
    {"W_egr", "kg/s", "EGR flow (we2011.egr_valve.W_egr)", NAN},
};

static const edl_signal_desc outputs_[] = {
    {"x_egr", "-", "EGR fraction W_egr / (W_c + W_egr)", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    we_host *h = self;
    h->host = host;
    h->ctx = ctx;
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    we_host *h = self;
    if (we_input_missing(h, ev->u[0], "W_c") || we_input_missing(h, ev->u[1], "W_egr"))
        return EDL_ERROR;
    double sum = ev->u[0] + ev->u[1];
    ev->y[0] = sum > 0.0 ? ev->u[1] / sum : 0.0;
    return EDL_OK;
}

const edl_component_desc we2011_egr_fraction_desc = {
    sizeof(edl_component_desc), "we2011.egr_fraction", "1.0.0",
    "EGR fraction of the charge x_egr = W_egr / (W_c + W_egr) from the compressor and "
    "EGR-valve flows (signal component, no ports).",
    EDL_FEEDTHROUGH, sizeof(we_host),
    0, NULL, 0, NULL, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

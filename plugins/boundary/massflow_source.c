/* edl.massflow_source — a prescribed mass flow W_set into a node.
 * W_set >= 0 delivers gas of the source's temperature and composition:
 *   W = -W_set, H = -W_set h(T, X_src), WX = -W_set X_src   (FLOW port sign:
 *   positive out of the node, so a delivery is negative);
 * W_set < 0 extracts gas at the node's own state (h, X of the node), so a
 * sink never injects enthalpy it does not hold.  Continuous through 0. */
#include <math.h>
#include "edl/gasmix.h"

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double W, T;
    double X[EDL_NSPECIES];
} source_t;

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "node the flow is delivered into"},
};

static const edl_param_desc params[] = {
    {"W", "kg/s", EDL_PARAM_REAL, 0.01, -1e3, 1e3, NULL, 0, "mass flow into the node (used while input W_set is unconnected); negative extracts"},
    {"T", "K", EDL_PARAM_REAL, 298.15, 100.0, 5000.0, NULL, 0, "temperature of the delivered gas (used while input T_set is unconnected)"},
    {"composition", "-", EDL_PARAM_STRING, 0, 0, 0, "air", 0, "gas delivered: air | exhaust (complete combustion products of CH_y at lambda)"},
    {"lambda", "-", EDL_PARAM_REAL, 1.5, 1.0, 1000.0, NULL, 0, "air-fuel equivalence ratio of composition 'exhaust'"},
    {"y_HC", "-", EDL_PARAM_REAL, 1.8, 0.0, 4.0, NULL, 0, "H/C atom ratio of the fuel CH_y for composition 'exhaust'"},
};

static const edl_signal_desc inputs[] = {
    {"W_set", "kg/s", "mass flow into the node; overrides parameter W when connected", NAN},
    {"T_set", "K", "temperature of the delivered gas; overrides parameter T when connected", NAN},
};

static const edl_signal_desc outputs[] = {
    {"W", "kg/s", "mass flow delivered into the node", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    source_t *s = self;
    s->host = host;
    s->ctx = ctx;
    s->W = rp[0];
    s->T = rp[1];
    return gm_composition(host, ctx, sp[2], rp[3], rp[4], s->X) ? EDL_ERROR : EDL_OK;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    source_t *s = self;
    double W = isnan(ev->u[0]) ? s->W : ev->u[0];
    double T = isnan(ev->u[1]) ? s->T : ev->u[1];
    edl_gas_flow *f = ev->ports[0].flow;
    if (!isfinite(W) || !(T > 0.0) || isinf(T)) {
        s->host->log(s->ctx, EDL_LOG_ERROR, "input %s = %g: not usable",
                     isfinite(W) ? "T_set" : "W_set", isfinite(W) ? T : W);
        return EDL_ERROR;
    }
    const double *X;
    double h;
    if (W >= 0.0) {
        edl_gas_props pr;
        s->host->gas_props(s->ctx, T, s->X, &pr);
        X = s->X;
        h = pr.h;
    } else {
        const edl_gas_state *n = ev->ports[0].state;
        X = n->X;
        h = n->h;
    }
    f->W = -W;
    f->H = -W * h;
    for (int i = 0; i < EDL_NSPECIES; i++) f->WX[i] = -W * X[i];
    ev->y[0] = W;
    return EDL_OK;
}

const edl_component_desc edl_massflow_source_desc = {
    sizeof(edl_component_desc), "edl.massflow_source", "1.0.0",
    "Prescribed mass flow into a gas node at the source's temperature and composition "
    "(a negative flow extracts gas at the node's state).",
    EDL_FEEDTHROUGH, sizeof(source_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs), outputs,
    setup, NULL, eval_outputs, NULL, NULL, NULL, NULL};

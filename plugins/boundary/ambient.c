/* edl.ambient — an infinite reservoir of gas at prescribed p, T and
 * composition (a gas NODE).  Two bookkeeping states integrate the net mass
 * and enthalpy that left the reservoir, so that a network with open
 * boundaries can be checked for conservation:
 *   dm_out/dt = -flow.W,  dH_out/dt = -flow.H
 * (flow = net flow into the node, as summed by the host). */
#include <math.h>
#include "edl/gasmix.h"

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double p, T;
    double X[EDL_NSPECIES];
} ambient_t;

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_GAS, EDL_ROLE_NODE, 0, "the ambient node (p, T, composition held)"},
};

static const edl_param_desc params[] = {
    {"p", "Pa", EDL_PARAM_REAL, 101325.0, 1.0, 1e8, NULL, 0, "ambient pressure (used while input p_set is unconnected)"},
    {"T", "K", EDL_PARAM_REAL, 298.15, 100.0, 5000.0, NULL, 0, "ambient temperature (used while input T_set is unconnected)"},
    {"composition", "-", EDL_PARAM_STRING, 0, 0, 0, "air", 0, "gas held: air (dry air) | exhaust (complete combustion products of CH_y at lambda)"},
    {"lambda", "-", EDL_PARAM_REAL, 1.5, 1.0, 1000.0, NULL, 0, "air-fuel equivalence ratio of composition 'exhaust'"},
    {"y_HC", "-", EDL_PARAM_REAL, 1.8, 0.0, 4.0, NULL, 0, "H/C atom ratio of the fuel CH_y for composition 'exhaust'"},
};

static const edl_state_desc states[] = {
    {"m_out", "kg", 10.0, EDL_STATE_ACCUMULATOR, "net mass that left the ambient since the start (bookkeeping)"},
    {"H_out", "J", 1.0e7, EDL_STATE_ACCUMULATOR, "net enthalpy that left the ambient since the start (bookkeeping)"},
};

static const edl_signal_desc inputs[] = {
    {"p_set", "Pa", "ambient pressure; overrides parameter p when connected", NAN},
    {"T_set", "K", "ambient temperature; overrides parameter T when connected", NAN},
};

static const edl_signal_desc outputs[] = {
    {"p", "Pa", "ambient pressure in use", 0},
    {"T", "K", "ambient temperature in use", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    ambient_t *a = self;
    a->host = host;
    a->ctx = ctx;
    a->p = rp[0];
    a->T = rp[1];
    return gm_composition(host, ctx, sp[2], rp[3], rp[4], a->X) ? EDL_ERROR : EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    (void)self;
    x0[0] = x0[1] = 0.0;
    nominal[0] = nominal[1] = 1.0;
    return EDL_OK;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    ambient_t *a = self;
    double p = isnan(ev->u[0]) ? a->p : ev->u[0];
    double T = isnan(ev->u[1]) ? a->T : ev->u[1];
    if (!(p > 0.0) || !(T > 0.0) || isinf(p) || isinf(T)) {
        a->host->log(a->ctx, EDL_LOG_ERROR, "input %s = %g: must be finite and > 0",
                     !(p > 0.0) || isinf(p) ? "p_set" : "T_set", !(p > 0.0) || isinf(p) ? p : T);
        return EDL_ERROR;
    }
    gm_fill_state(a->host, a->ctx, ev->ports[0].state, p, T, a->X);
    ev->y[0] = p;
    ev->y[1] = T;
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    (void)self;
    const edl_gas_flow *f = ev->ports[0].flow;
    ev->xdot[0] = -f->W;
    ev->xdot[1] = -f->H;
    return EDL_OK;
}

const edl_component_desc edl_ambient_desc = {
    sizeof(edl_component_desc), "edl.ambient", "1.0.0",
    "Ambient reservoir: a gas node at fixed (or input-driven) pressure, temperature and composition. "
    "States m_out and H_out integrate the net mass and enthalpy leaving it (bookkeeping for conservation checks).",
    EDL_FEEDTHROUGH, sizeof(ambient_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, NULL};

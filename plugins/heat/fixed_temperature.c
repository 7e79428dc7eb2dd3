/* edl.heat.fixed_temperature — a heat node held at a temperature (parameter
 * T, or input T_set when connected).  Bookkeeping state Q_int integrates the
 * heat the reservoir delivered to the network:
 *   dQ_int/dt = -Q(in)   (Q(in) = net heat into the node, host-summed). */
#include <math.h>
#include "edl/plugin.h"

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double T;
} fixed_t;

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_HEAT, EDL_ROLE_NODE, 0, "the heat node held at T"},
};
static const edl_param_desc params[] = {
    {"T", "K", EDL_PARAM_REAL, 298.15, 1.0, 5000.0, NULL, 0, "temperature (used while input T_set is unconnected)"},
};
static const edl_state_desc states[] = {
    {"Q_int", "J", 1.0e6, EDL_STATE_ACCUMULATOR, "heat delivered by the reservoir since the start (bookkeeping)"},
};
static const edl_signal_desc inputs[] = {
    {"T_set", "K", "temperature; overrides parameter T when connected", NAN},
};
static const edl_signal_desc outputs[] = {
    {"T", "K", "temperature in use", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    fixed_t *f = self;
    (void)sp;
    f->host = host;
    f->ctx = ctx;
    f->T = rp[0];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    (void)self; (void)nominal;
    x0[0] = 0.0;
    return EDL_OK;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    fixed_t *f = self;
    double T = isnan(ev->u[0]) ? f->T : ev->u[0];
    if (!(T > 0.0) || isinf(T)) {
        f->host->log(f->ctx, EDL_LOG_ERROR, "input T_set = %g: must be finite and > 0", T);
        return EDL_ERROR;
    }
    ((edl_heat_state *)ev->ports[0].state)->T = T;
    ev->y[0] = T;
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    (void)self;
    ev->xdot[0] = -((const edl_heat_flow *)ev->ports[0].flow)->Q;
    return EDL_OK;
}

const edl_component_desc edl_heat_fixed_temperature_desc = {
    sizeof(edl_component_desc), "edl.heat.fixed_temperature", "1.0.0",
    "Heat reservoir at a fixed (or input-driven) temperature; state Q_int integrates the heat it delivered.",
    EDL_FEEDTHROUGH, sizeof(fixed_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, NULL};

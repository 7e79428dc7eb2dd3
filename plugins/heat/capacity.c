/* edl.heat.capacity — a lumped heat capacity: C dT/dt = Q(in), the net heat
 * into its node. */
#include "edl/plugin.h"

typedef struct {
    double C, T_init;
} capacity_t;

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_HEAT, EDL_ROLE_NODE, 0, "the heat node at the capacity's temperature"},
};
static const edl_param_desc params[] = {
    {"C", "J/K", EDL_PARAM_REAL, 1000.0, 1e-9, 1e12, NULL, 0, "heat capacity (m c)"},
    {"T_init", "K", EDL_PARAM_REAL, 298.15, 1.0, 5000.0, NULL, 0, "initial temperature"},
};
static const edl_state_desc states[] = {
    {"T", "K", 300.0, EDL_STATE_POSITIVE, "temperature"},
};
static const edl_signal_desc outputs[] = {
    {"T", "K", "temperature", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    capacity_t *c = self;
    (void)host; (void)ctx; (void)sp;
    c->C = rp[0];
    c->T_init = rp[1];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    const capacity_t *c = self;
    x0[0] = c->T_init;
    nominal[0] = c->T_init;
    return EDL_OK;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    (void)self;
    ((edl_heat_state *)ev->ports[0].state)->T = ev->x[0];
    ev->y[0] = ev->x[0];
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    ev->xdot[0] = ((const edl_heat_flow *)ev->ports[0].flow)->Q / ((capacity_t *)self)->C;
    return EDL_OK;
}

const edl_component_desc edl_heat_capacity_desc = {
    sizeof(edl_component_desc), "edl.heat.capacity", "1.0.0",
    "Lumped heat capacity C at temperature T: C dT/dt = net heat into its node.",
    0, sizeof(capacity_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, NULL};

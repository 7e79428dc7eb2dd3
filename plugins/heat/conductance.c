/* edl.heat.conductance — a thermal conductance G between two heat nodes:
 *   Q_a = G (T_a - T_b)  (heat drawn from node a),  Q_b = -Q_a. */
#include "edl/plugin.h"

typedef struct {
    double G;
} conductance_t;

static const edl_port_desc ports[] = {
    {"a", EDL_PORT_HEAT, EDL_ROLE_FLOW, 0, "side a (positive heat flow goes from a to b)"},
    {"b", EDL_PORT_HEAT, EDL_ROLE_FLOW, 0, "side b"},
};
static const edl_param_desc params[] = {
    {"G", "W/K", EDL_PARAM_REAL, 10.0, 0.0, 1e9, NULL, 0, "thermal conductance (hA, k A / L, ...)"},
};
static const edl_signal_desc outputs[] = {
    {"Q", "W", "heat flow from a to b", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    (void)host; (void)ctx; (void)sp;
    ((conductance_t *)self)->G = rp[0];
    return EDL_OK;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    const edl_heat_state *a = ev->ports[0].state, *b = ev->ports[1].state;
    double Q = ((conductance_t *)self)->G * (a->T - b->T);
    ((edl_heat_flow *)ev->ports[0].flow)->Q = Q;
    ((edl_heat_flow *)ev->ports[1].flow)->Q = -Q;
    ev->y[0] = Q;
    return EDL_OK;
}

const edl_component_desc edl_heat_conductance_desc = {
    sizeof(edl_component_desc), "edl.heat.conductance", "1.0.0",
    "Thermal conductance between two heat nodes: Q = G (T_a - T_b).",
    EDL_FEEDTHROUGH, sizeof(conductance_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    0, NULL, EDL_COUNT(outputs), outputs,
    setup, NULL, eval_outputs, NULL, NULL, NULL, NULL};

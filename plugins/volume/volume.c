/* edl.volume — adiabatic well-mixed gas volume (mass, energy and species
 * balances, see volume_core.h), with an optional heat FLOW port "heat" for
 * gas-to-wall heat transfer through a conductance hA:
 *   Q (into the gas) = hA (T_heatnode - T_gas)   when "heat" is connected. */
#include "volume_core.h"

typedef struct {
    vol_core c;
    double hA;
} volume_t;

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_GAS, EDL_ROLE_NODE, 0, "the gas node held by the volume"},
    {"heat", EDL_PORT_HEAT, EDL_ROLE_FLOW, EDL_PORT_OPTIONAL,
     "wall node exchanging heat with the gas through hA (adiabatic when left open)"},
};

static const edl_param_desc params[] = {
    VOL_PARAMS,
    {"hA", "W/K", EDL_PARAM_REAL, 0.0, 0.0, 1e7, NULL, 0, "gas-wall heat conductance used when port 'heat' is connected"},
};

static const edl_state_desc states[] = {VOL_STATES};
static const edl_signal_desc outputs[] = {
    VOL_OUTPUTS,
    {"Q", "W", "heat flow from port 'heat' into the gas", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    volume_t *v = self;
    v->hA = rp[VOL_NPARAMS];
    return vol_core_setup(&v->c, host, ctx, rp, sp);
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    volume_t *v = self;
    for (int i = 0; i < VOL_NX; i++) {
        x0[i] = v->c.x0[i];
        nominal[i] = v->c.nominal[i];
    }
    return EDL_OK;
}

static double heat_in(const volume_t *v, const edl_eval *ev, double T_gas) {
    if (!ev->ports[1].connected) return 0.0;
    const edl_heat_state *w = ev->ports[1].state;
    return v->hA * (w->T - T_gas);
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    volume_t *v = self;
    vol_thermo th;
    edl_status st = vol_core_thermo(&v->c, ev->x, &th);
    if (st != EDL_OK) return st;
    vol_core_node(&th, ev->ports[0].state);
    double Q = heat_in(v, ev, th.T);
    if (ev->ports[1].connected) ((edl_heat_flow *)ev->ports[1].flow)->Q = Q;
    vol_core_outputs(&th, ev->y);
    ev->y[VOL_NOUTPUTS] = Q;
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    volume_t *v = self;
    double Q = 0.0;
    if (ev->ports[1].connected && v->hA > 0.0)
        Q = heat_in(v, ev, ((const edl_gas_state *)ev->ports[0].state)->T); /* as outputs() wrote it */
    vol_core_balance(ev->ports[0].flow, Q, ev->xdot);
    return EDL_OK;
}

const edl_component_desc edl_volume_desc = {
    sizeof(edl_component_desc), "edl.volume", "1.0.0",
    "Well-mixed gas volume: species masses and internal energy as states (ideal mixture, "
    "formation enthalpy included); adiabatic unless the optional heat port is connected.",
    EDL_FEEDTHROUGH /* the heat flow depends on the heat port's temperature */, sizeof(volume_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, NULL};

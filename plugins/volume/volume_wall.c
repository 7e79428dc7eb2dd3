/* edl.volume.wall — the gas volume of volume_core.h with a lumped wall of
 * heat capacity C_w:
 *   Q_gw = hA_gw (T_w - T_gas)               heat from wall into the gas
 *   dU/dt = H(in) + Q_gw
 *   C_w dT_w/dt = -Q_gw + Q(in at "wall")
 * Wall-surroundings transfer connects at the heat NODE port "wall", which
 * exposes T_w; left open, the wall's outer side is insulated (Q = 0). */
#include "volume_core.h"

typedef struct {
    vol_core c;
    double C_w, hA_gw, T_w_init;
} volume_wall_t;

#define IX_TW VOL_NX

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_GAS, EDL_ROLE_NODE, 0, "the gas node held by the volume"},
    {"wall", EDL_PORT_HEAT, EDL_ROLE_NODE, EDL_PORT_OPTIONAL,
     "the wall (temperature T_w); connect wall-surroundings heat transfer here (outer side insulated when open)"},
};

static const edl_param_desc params[] = {
    VOL_PARAMS,
    {"C_w", "J/K", EDL_PARAM_REAL, 1000.0, 1e-6, 1e9, NULL, 0, "heat capacity of the wall"},
    {"hA_gw", "W/K", EDL_PARAM_REAL, 10.0, 0.0, 1e7, NULL, 0, "gas-wall heat conductance"},
    {"T_w_init", "K", EDL_PARAM_REAL, 0.0, 0.0, 3000.0, NULL, 0, "initial wall temperature (0: T_init)"},
};

static const edl_state_desc states[] = {
    VOL_STATES,
    {"T_w", "K", 300.0, EDL_STATE_POSITIVE, "wall temperature"},
};

static const edl_signal_desc outputs[] = {
    VOL_OUTPUTS,
    {"T_w", "K", "wall temperature", 0},
    {"Q_gw", "W", "heat flow from the wall into the gas", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    volume_wall_t *v = self;
    v->C_w = rp[VOL_NPARAMS];
    v->hA_gw = rp[VOL_NPARAMS + 1];
    v->T_w_init = rp[VOL_NPARAMS + 2] > 0.0 ? rp[VOL_NPARAMS + 2] : rp[2];
    if (rp[VOL_NPARAMS + 2] > 0.0 && rp[VOL_NPARAMS + 2] < 100.0) {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'T_w_init': %g K is below 100 K (use 0 for T_init)",
                  rp[VOL_NPARAMS + 2]);
        return EDL_ERROR;
    }
    return vol_core_setup(&v->c, host, ctx, rp, sp);
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    volume_wall_t *v = self;
    for (int i = 0; i < VOL_NX; i++) {
        x0[i] = v->c.x0[i];
        nominal[i] = v->c.nominal[i];
    }
    x0[IX_TW] = v->T_w_init;
    nominal[IX_TW] = v->T_w_init;
    return EDL_OK;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    volume_wall_t *v = self;
    vol_thermo th;
    edl_status st = vol_core_thermo(&v->c, ev->x, &th);
    if (st != EDL_OK) return st;
    vol_core_node(&th, ev->ports[0].state);
    if (ev->ports[1].connected) ((edl_heat_state *)ev->ports[1].state)->T = ev->x[IX_TW];
    vol_core_outputs(&th, ev->y);
    ev->y[VOL_NOUTPUTS] = ev->x[IX_TW];
    ev->y[VOL_NOUTPUTS + 1] = v->hA_gw * (ev->x[IX_TW] - th.T);
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    volume_wall_t *v = self;
    double T = ((const edl_gas_state *)ev->ports[0].state)->T; /* as outputs() wrote it */
    double Q_gw = v->hA_gw * (ev->x[IX_TW] - T);
    vol_core_balance(ev->ports[0].flow, Q_gw, ev->xdot);
    double Q_wall = ev->ports[1].connected ? ((const edl_heat_flow *)ev->ports[1].flow)->Q : 0.0;
    ev->xdot[IX_TW] = (Q_wall - Q_gw) / v->C_w;
    return EDL_OK;
}

const edl_component_desc edl_volume_wall_desc = {
    sizeof(edl_component_desc), "edl.volume.wall", "1.0.0",
    "Well-mixed gas volume (as edl.volume) with a lumped wall: wall temperature state T_w, heat "
    "capacity C_w, gas-wall conductance hA_gw; the wall is a heat node for transfer to the surroundings.",
    0, sizeof(volume_wall_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, NULL};

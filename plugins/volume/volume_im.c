/* edl.volume.im — intake-manifold volume (balances of volume_core.h) with a
 * second gas NODE port, "in_air_burned", for components that describe the
 * gas only by its oxygen mass fraction (the WE2011 manifolds, cylinder and
 * EGR valve: X[O2] = X_O, everything else counted as N2).
 *
 * Potential written at in_air_burned: the volume's p and T, the composition
 * in that representation (X[O2] = X_O2 of the gas, traces as in the gas,
 * X[N2] = the rest) and the h, cp, R, rho of that representation mixture,
 * so the node is a consistent gas state for the components working in it.
 *
 * Species map of the net flow into the volume through in_air_burned
 * (W, H^r, WX^r in the O2/N2 representation):
 *   inflow (W > 0) is read as fresh air mixed with stoichiometric products
 *   of CH_y (y = y_HC) burned in air — exact for any lean exhaust diluted by
 *   air, since lean exhaust = stoichiometric products + excess air:
 *     W_main = W - sum_k WX^r_k                   (k: trace species, kept)
 *     x_b    = clamp(1 - (WX^r_O2 / W_main) / X_O2,air, 0, 1)  burned fraction
 *     WX_i   = W_main ((1 - x_b) X_air,i + x_b X_st,i)     main species i
 *   so O2 mass and total mass are preserved exactly (while X_O <= X_O2,air),
 *   and C, H, O, N, Ar balance as for combustion of CH_y in air.  The
 *   enthalpy flow keeps the stream's temperature T_in, where
 *   h(T_in, X^r) = H^r / W (T_in clamped to [200, 3000] K):
 *     H = H^r + W (h(T_in, X_map) - h(T_in, X^r)),  X_map = WX / W
 *   (the representation change redistributes formation enthalpy; energy
 *   in the O2/N2 sense is not conserved across the map, by construction).
 *   outflow (W < 0) leaves with the volume's own gas: WX_i = W X_i, H = W h.
 * The main port "port" carries the full species vector as usual. */
#include <math.h>
#include "edl/gasmix.h"
#include "volume_core.h"

typedef struct {
    vol_core c;
    double X_air[EDL_NSPECIES], X_st[EDL_NSPECIES];
} volume_im_t;

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_GAS, EDL_ROLE_NODE, 0, "the gas node held by the volume (full species vector)"},
    {"in_air_burned", EDL_PORT_GAS, EDL_ROLE_NODE, EDL_PORT_OPTIONAL,
     "the same gas in the oxygen-fraction representation (X[O2], rest N2) for WE2011-type components; "
     "inflow is mapped to air + stoichiometric CH_y products"},
};

static const edl_param_desc params[] = {VOL_PARAMS};
static const edl_state_desc states[] = {VOL_STATES};
static const edl_signal_desc outputs[] = {VOL_OUTPUTS};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    volume_im_t *v = self;
    gm_air(v->X_air);
    gm_exhaust(1.0, rp[5], v->X_st);
    return vol_core_setup(&v->c, host, ctx, rp, sp);
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    volume_im_t *v = self;
    for (int i = 0; i < VOL_NX; i++) {
        x0[i] = v->c.x0[i];
        nominal[i] = v->c.nominal[i];
    }
    return EDL_OK;
}

/* The O2/N2 representation of the composition X. */
static void to_representation(const double *X, double *Xr) {
    double rest = 1.0;
    for (int i = 0; i < EDL_NSPECIES; i++) {
        Xr[i] = (i == EDL_SP_O2 || i >= EDL_NMAIN) ? X[i] : 0.0;
        rest -= Xr[i];
    }
    Xr[EDL_SP_N2] = rest;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    volume_im_t *v = self;
    vol_thermo th;
    edl_status st = vol_core_thermo(&v->c, ev->x, &th);
    if (st != EDL_OK) return st;
    vol_core_node(&th, ev->ports[0].state);
    if (ev->ports[1].connected) {
        edl_gas_state *s = ev->ports[1].state;
        double Xr[EDL_NSPECIES];
        to_representation(th.X, Xr);
        gm_fill_state(v->c.host, v->c.ctx, s, th.p, th.T, Xr);
    }
    vol_core_outputs(&th, ev->y);
    return EDL_OK;
}

/* The net flow through in_air_burned in the full species vector (see top). */
static void map_flow(const volume_im_t *v, const edl_gas_flow *r, const vol_thermo *th,
                     edl_gas_flow *out) {
    double W = r->W;
    out->W = W;
    if (W < 0.0) {
        for (int i = 0; i < EDL_NSPECIES; i++) out->WX[i] = W * th->X[i];
        out->H = W * th->pr.h;
        return;
    }
    if (W == 0.0) {
        for (int i = 0; i < EDL_NSPECIES; i++) out->WX[i] = 0.0;
        out->H = r->H;
        return;
    }
    double W_main = W, Xr[EDL_NSPECIES], Xm[EDL_NSPECIES];
    for (int k = EDL_NMAIN; k < EDL_NSPECIES; k++) W_main -= r->WX[k];
    double x_b = W_main > 0.0 ? 1.0 - r->WX[EDL_SP_O2] / W_main / v->X_air[EDL_SP_O2] : 0.0;
    x_b = x_b < 0.0 ? 0.0 : (x_b > 1.0 ? 1.0 : x_b);
    for (int i = 0; i < EDL_NSPECIES; i++) {
        out->WX[i] = i < EDL_NMAIN ? W_main * ((1.0 - x_b) * v->X_air[i] + x_b * v->X_st[i]) : r->WX[i];
        Xr[i] = r->WX[i] / W;
        Xm[i] = out->WX[i] / W;
    }
    double T_in = v->c.host->gas_T_from_h(v->c.ctx, r->H / W, Xr, th->T);
    T_in = !(T_in >= 200.0) ? 200.0 : (T_in > 3000.0 ? 3000.0 : T_in);
    edl_gas_props pr, pm;
    v->c.host->gas_props(v->c.ctx, T_in, Xr, &pr);
    v->c.host->gas_props(v->c.ctx, T_in, Xm, &pm);
    out->H = r->H + W * (pm.h - pr.h);
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    volume_im_t *v = self;
    const edl_gas_flow *f = ev->ports[0].flow;
    if (!ev->ports[1].connected) {
        vol_core_balance(f, 0.0, ev->xdot);
        return EDL_OK;
    }
    vol_thermo th;
    vol_core_thermo_of_node(ev->x, ev->ports[0].state, &th);
    edl_gas_flow m, sum;
    map_flow(v, ev->ports[1].flow, &th, &m);
    sum.W = f->W + m.W;
    sum.H = f->H + m.H;
    for (int i = 0; i < EDL_NSPECIES; i++) sum.WX[i] = f->WX[i] + m.WX[i];
    vol_core_balance(&sum, 0.0, ev->xdot);
    return EDL_OK;
}

const edl_component_desc edl_volume_im_desc = {
    sizeof(edl_component_desc), "edl.volume.im", "1.0.0",
    "Intake-manifold gas volume (as edl.volume, adiabatic) with a second port in the oxygen-fraction "
    "representation of the WE2011 components; inflow there is re-expressed as air plus stoichiometric "
    "CH_y combustion products, preserving O2 and total mass.",
    0, sizeof(volume_im_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, NULL};

/* edl.hx.eps_map — gas/gas heat exchanger (intercooler with an air-cooled
 * cold side, EGR cooler against air), quasi-static: two gas channels, each
 * with its own friction law, exchanging Q = eps Q_max (hx.h).
 *   hot gas leaves with h_up,h - Q/|W_h|, cold gas with h_up,c + Q/|W_c|;
 *   the inlets are the upstream ports (either end, by the sign of dp). */
#include <math.h>
#include "hx.h"

enum { P_EPS0 = 0, P_HOT0 = EPS_NPARAMS, P_COLD0 = P_HOT0 + CH_NPARAMS,
       NPARAM = P_COLD0 + CH_NPARAMS };
enum { PORT_HOT_IN, PORT_HOT_OUT, PORT_COLD_IN, PORT_COLD_OUT };
enum { Y_Q, Y_EPS, Y_T_HOT_OUT, Y_T_COLD_OUT, Y_W_HOT, Y_W_COLD };

typedef struct {
    const edl_host_t *host;
    void *ctx;
    hx_eps eps;
    hx_channel hot, cold;
} hx_gas;

static const edl_port_desc ports[] = {
    {"hot_in", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "hot channel inlet (e.g. from the compressor)"},
    {"hot_out", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "hot channel outlet (e.g. to the intake manifold)"},
    {"cold_in", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "cold channel inlet (cooling air)"},
    {"cold_out", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "cold channel outlet"},
};

static const edl_param_desc params[] = {
    HX_EPS_PARAMS("|W_cold| [kg/s]"),
    HX_CHANNEL_PARAMS("hot"),
    HX_CHANNEL_PARAMS("cold"),
};

static const edl_signal_desc outputs_desc[] = {
    {"Q", "W", "heat from the hot to the cold channel", 0},
    {"eps", "-", "effectiveness used", 0},
    {"T_hot_out", "K", "temperature of the hot gas leaving", 0},
    {"T_cold_out", "K", "temperature of the cold gas leaving", 0},
    {"W_hot", "kg/s", "hot channel mass flow, hot_in -> hot_out", 0},
    {"W_cold", "kg/s", "cold channel mass flow, cold_in -> cold_out", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    hx_gas *s = self;
    s->host = host;
    s->ctx = host_ctx;
    if (hx_eps_setup(&s->eps, host, host_ctx, rp, sp, P_EPS0) != 0 ||
        hx_channel_setup(&s->hot, host, host_ctx, "hot", rp, sp, P_HOT0) != 0 ||
        hx_channel_setup(&s->cold, host, host_ctx, "cold", rp, sp, P_COLD0) != 0)
        return EDL_ERROR;
    return EDL_OK;
}

static double h_at(const hx_gas *s, double T, const double *X) {
    edl_gas_props g;
    s->host->gas_props(s->ctx, T, X, &g);
    return g.h;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    hx_gas *s = self;
    edl_port_io *P = ev->ports;
    const edl_gas_state *hi = P[PORT_HOT_IN].state, *ho = P[PORT_HOT_OUT].state;
    const edl_gas_state *ci = P[PORT_COLD_IN].state, *co = P[PORT_COLD_OUT].state;
    double dp_h = hi->p - ho->p, dp_c = ci->p - co->p;
    const edl_gas_state *uh = dp_h >= 0.0 ? hi : ho, *uc = dp_c >= 0.0 ? ci : co;
    double W_h = hx_channel_flow(&s->hot, dp_h, uh->rho);
    double W_c = hx_channel_flow(&s->cold, dp_c, uc->rho);
    double aW_h = fabs(W_h), aW_c = fabs(W_c);
    double eps = hx_eps_eval(&s->eps, s->host, aW_h, aW_c);

    /* Enthalpy spans of each gas between the two inlet temperatures. */
    double dh_h = uh->h - h_at(s, uc->T, uh->X);
    double dh_c = h_at(s, uh->T, uc->X) - uc->h;
    /* q_h, q_c: specific enthalpy changes (Q/|W|) without dividing by a
     * vanishing flow: the side of smaller capacity flow changes by eps dh. */
    double q_h, q_c, Q;
    if (aW_h * fabs(dh_h) <= aW_c * fabs(dh_c)) {
        Q = eps * aW_h * dh_h;
        q_h = eps * dh_h;
        q_c = aW_c > 0.0 ? Q / aW_c : 0.0;
    } else {
        Q = eps * aW_c * dh_c;
        q_c = eps * dh_c;
        q_h = Q / aW_h;
    }
    hx_channel_write(uh, dp_h >= 0.0 ? P[PORT_HOT_IN].flow : P[PORT_HOT_OUT].flow,
                     dp_h >= 0.0 ? P[PORT_HOT_OUT].flow : P[PORT_HOT_IN].flow, W_h, q_h);
    hx_channel_write(uc, dp_c >= 0.0 ? P[PORT_COLD_IN].flow : P[PORT_COLD_OUT].flow,
                     dp_c >= 0.0 ? P[PORT_COLD_OUT].flow : P[PORT_COLD_IN].flow, W_c, -q_c);

    ev->y[Y_Q] = Q;
    ev->y[Y_EPS] = eps;
    /* T(h) inversions: only when read */
    if (s->host->output_wanted(s->ctx, Y_T_HOT_OUT))
        ev->y[Y_T_HOT_OUT] = s->host->gas_T_from_h(s->ctx, uh->h - q_h, uh->X, uh->T - q_h / uh->cp);
    if (s->host->output_wanted(s->ctx, Y_T_COLD_OUT))
        ev->y[Y_T_COLD_OUT] = s->host->gas_T_from_h(s->ctx, uc->h + q_c, uc->X, uc->T + q_c / uc->cp);
    ev->y[Y_W_HOT] = W_h;
    ev->y[Y_W_COLD] = W_c;
    return EDL_OK;
}

const edl_component_desc hx_gas_desc = {
    sizeof(edl_component_desc), "edl.hx.eps_map", "1.0.0",
    "Gas/gas heat exchanger (intercooler, EGR cooler) by effectiveness: Q = eps Q_max with "
    "eps constant or mapped over the two mass flows; each channel's flow from its pressure "
    "drop with its own friction law (power law or linear).",
    EDL_FEEDTHROUGH, sizeof(hx_gas),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL, 0, NULL,
    EDL_COUNT(outputs_desc), outputs_desc,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

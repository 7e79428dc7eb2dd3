/* edl.hx.eps_map.coolant — gas/liquid heat exchanger (water-cooled
 * intercooler or EGR cooler): a hot gas channel with its friction law and a
 * liquid coolant side given by its inlet temperature and mass flow (inputs;
 * the coolant circuit itself is outside the gas network).
 *   C_cool = W_cool cp_cool,  Q_max = min(|W_h| (h_h(T_h) - h_h(T_cool)), C_cool (T_h - T_cool))
 *   Q = eps Q_max,  T_cool_out = T_cool + Q/C_cool */
#include <math.h>
#include "hx.h"

enum { P_EPS0 = 0, P_HOT0 = EPS_NPARAMS, P_CP_COOL = P_HOT0 + CH_NPARAMS, NPARAM };
enum { PORT_HOT_IN, PORT_HOT_OUT };
enum { U_T_COOL, U_W_COOL };
enum { Y_Q, Y_EPS, Y_T_HOT_OUT, Y_T_COOL_OUT, Y_W_HOT };

typedef struct {
    const edl_host_t *host;
    void *ctx;
    hx_eps eps;
    hx_channel hot;
    double cp_cool;
} hx_cool;

static const edl_port_desc ports[] = {
    {"hot_in", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "gas channel inlet"},
    {"hot_out", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "gas channel outlet"},
};

static const edl_param_desc params[] = {
    HX_EPS_PARAMS("W_cool [kg/s]"),
    HX_CHANNEL_PARAMS("hot"),
    {"cp_cool", "J/(kg K)", EDL_PARAM_REAL, 3600.0, 100.0, 1e5, NULL, 0,
     "specific heat of the coolant (water/glycol 50 %: ~3600)"},
};

static const edl_signal_desc inputs[] = {
    {"T_cool", "K", "coolant inlet temperature", 353.15},
    {"W_cool", "kg/s", "coolant mass flow (negative: 0)", 0.5},
};

static const edl_signal_desc outputs_desc[] = {
    {"Q", "W", "heat from the gas to the coolant", 0},
    {"eps", "-", "effectiveness used", 0},
    {"T_hot_out", "K", "temperature of the gas leaving", 0},
    {"T_cool_out", "K", "coolant outlet temperature", 0},
    {"W_hot", "kg/s", "gas mass flow, hot_in -> hot_out", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    hx_cool *s = self;
    s->host = host;
    s->ctx = host_ctx;
    s->cp_cool = rp[P_CP_COOL];
    if (hx_eps_setup(&s->eps, host, host_ctx, rp, sp, P_EPS0) != 0 ||
        hx_channel_setup(&s->hot, host, host_ctx, "hot", rp, sp, P_HOT0) != 0)
        return EDL_ERROR;
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    hx_cool *s = self;
    edl_port_io *P = ev->ports;
    const edl_gas_state *hi = P[PORT_HOT_IN].state, *ho = P[PORT_HOT_OUT].state;
    double dp_h = hi->p - ho->p;
    const edl_gas_state *uh = dp_h >= 0.0 ? hi : ho;
    double W_h = hx_channel_flow(&s->hot, dp_h, uh->rho), aW_h = fabs(W_h);
    double T_c = ev->u[U_T_COOL];
    double W_c = ev->u[U_W_COOL] > 0.0 ? ev->u[U_W_COOL] : 0.0;
    if (!(T_c > 0.0)) {
        s->host->log(s->ctx, EDL_LOG_ERROR, "input 'T_cool': %g K is not a temperature", T_c);
        return EDL_ERROR;
    }
    double eps = hx_eps_eval(&s->eps, s->host, aW_h, W_c);

    edl_gas_props g;
    s->host->gas_props(s->ctx, T_c, uh->X, &g);
    double dh_h = uh->h - g.h;                /* gas span to the coolant temperature */
    double C_c = W_c * s->cp_cool, dT = uh->T - T_c;
    double q_h, Q, dT_cool;                   /* dT_cool = Q/C_cool */
    if (aW_h * fabs(dh_h) <= C_c * fabs(dT)) {
        Q = eps * aW_h * dh_h;
        q_h = eps * dh_h;
        dT_cool = C_c > 0.0 ? Q / C_c : 0.0;
    } else {
        Q = eps * C_c * dT;
        dT_cool = eps * dT;
        q_h = Q / aW_h;
    }
    hx_channel_write(uh, dp_h >= 0.0 ? P[PORT_HOT_IN].flow : P[PORT_HOT_OUT].flow,
                     dp_h >= 0.0 ? P[PORT_HOT_OUT].flow : P[PORT_HOT_IN].flow, W_h, q_h);

    ev->y[Y_Q] = Q;
    ev->y[Y_EPS] = eps;
    if (s->host->output_wanted(s->ctx, Y_T_HOT_OUT)) /* a T(h) inversion: only when read */
        ev->y[Y_T_HOT_OUT] = s->host->gas_T_from_h(s->ctx, uh->h - q_h, uh->X, uh->T - q_h / uh->cp);
    ev->y[Y_T_COOL_OUT] = T_c + dT_cool;
    ev->y[Y_W_HOT] = W_h;
    return EDL_OK;
}

const edl_component_desc hx_coolant_desc = {
    sizeof(edl_component_desc), "edl.hx.eps_map.coolant", "1.0.0",
    "Gas/coolant heat exchanger (water-cooled intercooler or EGR cooler) by effectiveness: "
    "the gas channel with its friction law, the coolant side from its inlet temperature and "
    "mass flow (inputs); Q = eps Q_max, eps constant or mapped over (|W_hot|, W_cool).",
    EDL_FEEDTHROUGH, sizeof(hx_cool),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_desc), outputs_desc,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

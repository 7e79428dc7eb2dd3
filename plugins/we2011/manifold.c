/*
 * we2011.manifold — isothermal manifold of the WE2011 model (intake or exhaust).
 *
 * States p [Pa] and X_O [-] (oxygen mass fraction).  With W = net inflow and
 * W_O = net oxygen inflow (both summed by the host at the node):
 *     dp/dt   = R T W / V
 *     dX_O/dt = R T (W_O - X_O W) / (p V)
 * which are the page's dp_im/dt, dp_em/dt, dX_Oim/dt and dX_Oem/dt (outflows
 * leave at X_O, so they cancel in the X_O equation).  The temperature is the
 * input T_in when connected (exhaust manifold: T_em from the cylinder), else
 * the parameter T (intake manifold: T_im).  Node state: p, T, R, cp,
 * rho = p/(R T), X = {O2: X_O, N2: 1 - X_O}, h = cp T (constant cp).
 */
#include <math.h>
#include "we2011.h"

enum { P_V, P_R, P_CP, P_T, P_P_INIT, P_XO_INIT, NPAR };

typedef struct {
    we_host h;
    double V, R, cp, T, p_init, X_O_init;
} manifold;

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_GAS, EDL_ROLE_NODE, 0,
     "the manifold volume: connect the flows entering and leaving it"},
};

static const edl_param_desc params[] = {
    {"V", "m3", EDL_PARAM_REAL, 0.022, 1e-6, 10.0, NULL, 0, "manifold volume (V_im or V_em)"},
    {"R", "J/(kg K)", EDL_PARAM_REAL, 287.0, 100.0, 1000.0, NULL, 0,
     "gas constant of the manifold gas (R_a intake, R_e exhaust)"},
    {"cp", "J/(kg K)", EDL_PARAM_REAL, 1011.0, 500.0, 5000.0, NULL, 0,
     "constant specific heat written to the node, h = cp T (c_pa intake, c_pe exhaust)"},
    {"T", "K", EDL_PARAM_REAL, 300.6185731707316, 150.0, 2500.0, NULL, 0,
     "manifold temperature when input T_in is not connected (T_im)"},
    {"p_init", "Pa", EDL_PARAM_REAL, 101111.34146341463, 100.0, 1e8, NULL, 0,
     "initial pressure (p_im_Init, p_em_Init)"},
    {"X_O_init", "-", EDL_PARAM_REAL, 0.2314, 0.0, 1.0, NULL, 0,
     "initial oxygen mass fraction"},
};

static const edl_state_desc states[] = {
    {"p", "Pa", 1e5, EDL_STATE_POSITIVE, "manifold pressure"},
    {"X_O", "-", 0.2, 0, "oxygen mass fraction of the manifold gas"},
};

static const edl_signal_desc inputs[] = {
    {"T_in", "K",
     "manifold temperature (e.g. T_em of we2011.cylinder); unconnected, NaN or <= 0: parameter T",
     NAN},
};

static const edl_signal_desc outputs_[] = {
    {"p", "Pa", "manifold pressure", 0},
    {"X_O", "-", "oxygen mass fraction", 0},
    {"T", "K", "manifold temperature in use", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    manifold *m = self;
    m->h.host = host;
    m->h.ctx = ctx;
    m->V = rp[P_V];
    m->R = rp[P_R];
    m->cp = rp[P_CP];
    m->T = rp[P_T];
    m->p_init = rp[P_P_INIT];
    m->X_O_init = rp[P_XO_INIT];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    manifold *m = self;
    x0[0] = m->p_init;
    x0[1] = m->X_O_init;
    nominal[0] = m->p_init;
    return EDL_OK;
}

/* The temperature in use: the input when it carries a value.  A value that
 * is no temperature (NaN, <= 0) counts as none: in the host's first pass
 * through the cylinder <-> manifold cycle the input may not be computed yet. */
static double temperature(const manifold *m, const double *u) {
    return u[0] > 0.0 && isfinite(u[0]) ? u[0] : m->T;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    manifold *m = self;
    double p = ev->x[0], X_O = ev->x[1], T = temperature(m, ev->u);
    if (!(p > 0.0)) return EDL_DISCARD;
    edl_gas_state *s = ev->ports[0].state;
    s->p = p;
    s->T = T;
    s->R = m->R;
    s->cp = m->cp;
    s->h = m->cp * T;
    s->rho = p / (m->R * T);
    /* an overshooting step may leave X_O marginally outside [0, 1]; the
     * node shows the physical value, the state pulls itself back */
    we_X_oxygen(we_clamp(X_O, 0.0, 1.0), s->X);
    ev->y[0] = p;
    ev->y[1] = X_O;
    ev->y[2] = T;
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    manifold *m = self;
    double p = ev->x[0], X_O = ev->x[1], T = temperature(m, ev->u);
    if (!(p > 0.0)) return EDL_DISCARD;
    const edl_gas_flow *f = ev->ports[0].flow;
    ev->xdot[0] = m->R * T * f->W / m->V;
    ev->xdot[1] = m->R * T * (f->WX[EDL_SP_O2] - X_O * f->W) / (p * m->V);
    return EDL_OK;
}

const edl_component_desc we2011_manifold_desc = {
    sizeof(edl_component_desc), "we2011.manifold", "1.0.0",
    "WE2011 isothermal manifold: pressure and oxygen mass fraction of an intake or exhaust "
    "manifold at a given temperature (parameter T, or input T_in when connected); "
    "the node's enthalpy is h = cp T (constant-cp WE2011 world).",
    EDL_FEEDTHROUGH, sizeof(manifold),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, initial_state, outputs, derivatives, NULL, NULL, NULL};

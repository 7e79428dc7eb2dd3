/*
 * we2011.egr_valve — the EGR valve of the WE2011 model (exhaust to intake manifold).
 *     u~      = min(u_egr, -c_egr2 / (2 c_egr1))   (cap at the parabola's top, c_egr1 < 0)
 *     f_egr   = max(0, c_egr1 u~^2 + c_egr2 u~ + c_egr3)
 *     PI_egr  = clamp(p_im / p_em, PI_egropt, 1)
 *     PSI_egr = 1 - ((1 - PI_egr) / (1 - PI_egropt) - 1)^2
 *     W_egr   = A_egrmax f_egr p_em PSI_egr / sqrt(T_em R_e)
 * u_egr saturated to [0, 100] %.  PSI_egr = 0 for p_im >= p_em: no reverse
 * flow, and the flow is continuous through p_im = p_em.  Carries the species
 * of the exhaust node with h = c_pe T_em.
 */
#include <math.h>
#include "we2011.h"

enum { P_A_EGRMAX, P_R_E, P_C_PE, P_C_EGR1, P_C_EGR2, P_C_EGR3, P_PI_EGROPT, NPAR };

typedef struct {
    we_host h;
    double A_egrmax, R_e, c_pe, c_egr1, c_egr2, c_egr3, PI_egropt;
    double u_top; /* position of the largest area, +inf when c_egr1 >= 0 */
} egr_valve;

enum { PORT_EM, PORT_IM };
static const edl_port_desc ports[] = {
    {"em", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "upstream: exhaust manifold"},
    {"im", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "downstream: intake manifold"},
};

static const edl_param_desc params[] = {
    {"A_egrmax", "m2", EDL_PARAM_REAL, 0.0004, 0.0, 1.0, NULL, 0, "largest effective area of the valve"},
    {"R_e", "J/(kg K)", EDL_PARAM_REAL, 286.0, 100.0, 1000.0, NULL, 0, "gas constant of the exhaust"},
    {"c_pe", "J/(kg K)", EDL_PARAM_REAL, 1332.0, 500.0, 5000.0, NULL, 0,
     "cp of the exhaust (enthalpy flow h = c_pe T_em)"},
    {"c_egr1", "%^-2", EDL_PARAM_REAL, -0.00011104237992346043, -1.0, 1.0, NULL, 0,
     "area fraction polynomial f_egr(u): quadratic coefficient"},
    {"c_egr2", "%^-1", EDL_PARAM_REAL, 0.01778061228607777, -1.0, 1.0, NULL, 0,
     "area fraction polynomial f_egr(u): linear coefficient"},
    {"c_egr3", "-", EDL_PARAM_REAL, 0.0, -1.0, 1.0, NULL, 0,
     "area fraction polynomial f_egr(u): constant"},
    {"PI_egropt", "-", EDL_PARAM_REAL, 0.6500040483261396, 0.0, 0.99, NULL, 0,
     "pressure ratio p_im/p_em at which PSI_egr reaches 1"},
};

static const edl_signal_desc inputs[] = {
    {"u_egr", "%", "valve position, 0 closed .. 100 open (saturated)", NAN},
};

enum { Y_W_EGR, Y_PSI_EGR, Y_F_EGR };
static const edl_signal_desc outputs_[] = {
    {"W_egr", "kg/s", "EGR flow from the exhaust to the intake manifold", 0},
    {"PSI_egr", "-", "pressure-ratio function of the flow", 0},
    {"f_egr", "-", "effective area fraction", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    egr_valve *v = self;
    v->h.host = host;
    v->h.ctx = ctx;
    v->A_egrmax = rp[P_A_EGRMAX];
    v->R_e = rp[P_R_E];
    v->c_pe = rp[P_C_PE];
    v->c_egr1 = rp[P_C_EGR1];
    v->c_egr2 = rp[P_C_EGR2];
    v->c_egr3 = rp[P_C_EGR3];
    v->PI_egropt = rp[P_PI_EGROPT];
    v->u_top = v->c_egr1 < 0.0 ? -v->c_egr2 / (2.0 * v->c_egr1) : INFINITY;
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    egr_valve *v = self;
    if (we_input_missing(&v->h, ev->u[0], "u_egr")) return EDL_ERROR;
    const edl_gas_state *em = ev->ports[PORT_EM].state, *im = ev->ports[PORT_IM].state;
    if (!(em->p > 0.0) || !(em->T > 0.0)) return EDL_DISCARD;
    double u = we_min(we_clamp(ev->u[0], 0.0, 100.0), v->u_top);
    double f_egr = we_max(0.0, (v->c_egr1 * u + v->c_egr2) * u + v->c_egr3);
    double PI_egr = we_clamp(im->p / em->p, v->PI_egropt, 1.0);
    double s = (1.0 - PI_egr) / (1.0 - v->PI_egropt) - 1.0;
    double PSI_egr = 1.0 - s * s;
    double W_egr = v->A_egrmax * f_egr * em->p * PSI_egr / sqrt(em->T * v->R_e);
    double h = v->c_pe * em->T;
    we_flow_set(ev->ports[PORT_EM].flow, W_egr, h, em->X);
    we_flow_set(ev->ports[PORT_IM].flow, -W_egr, h, em->X);
    ev->y[Y_W_EGR] = W_egr;
    ev->y[Y_PSI_EGR] = PSI_egr;
    ev->y[Y_F_EGR] = f_egr;
    return EDL_OK;
}

const edl_component_desc we2011_egr_valve_desc = {
    sizeof(edl_component_desc), "we2011.egr_valve", "1.0.0",
    "WE2011 EGR valve: flow from the exhaust to the intake manifold through a quadratic "
    "effective-area law and a parabolic pressure-ratio function; no reverse flow. "
    "Defaults: the Scania 13 L of the paper.",
    EDL_FEEDTHROUGH, sizeof(egr_valve),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

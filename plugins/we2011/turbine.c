/*
 * we2011.turbine — the variable-geometry turbine of the WE2011 model.
 *     PI_t   = min(p_amb / p_em, 0.9999)
 *     BSR    = clamp(R_t w_t / sqrt(2 c_pe T_em (1 - PI_t^(1-1/gamma_e))), 0, 2 BSR_opt)
 *     c_m    = c_m1 max(0, w_t - c_m2)^c_m3            (w_t >= w_tlin)
 *              c_mlin w_t / w_tlin                      (w_t <  w_tlin)
 * The low-speed branch is the reference implementation's linearisation,
 * given by w_tlin and c_mlin of the published parameter set (c_mlin is the
 * power law's value at w_tlin): without it c_m jumps from 0 to ~1.2 within
 * microradians per second above c_m2 (the exponent is 0.01), and the turbo
 * speed can oscillate about c_m2 for ever.  w_tlin = 0: the power law only.
 *     eta_tm = clamp(eta_tmmax - c_m (BSR - BSR_opt)^2, 0.2, 1)
 *     f_vgt  = max(0, c_f2 + c_f1 sqrt(max(0, 1 - ((u_vgt - c_vgt2) / c_vgt1)^2)))
 *     W_t    = A_vgtmax p_em sqrt(1 - PI_t^K_t) f_vgt / sqrt(T_em R_e)
 *     P_t eta_m = W_t c_pe eta_tm T_em (1 - PI_t^(1-1/gamma_e))
 * u_vgt saturated to [20, 100] %.  p_em, T_em from port "in", p_amb from
 * "out", w_t from "flange"; the shaft gets tau = -P_t eta_m / w_t.  The gas
 * leaves with h = c_pe T_em - P_t eta_m / W_t (energy kept in the constant-cp
 * world; the mechanical losses are lumped into eta_tm as in the paper).
 */
#include <math.h>
#include "we2011.h"

enum {
    P_A_VGTMAX, P_R_E, P_C_PE, P_GAMMA_E, P_K_T, P_C_F1, P_C_F2, P_C_VGT1, P_C_VGT2, P_R_T,
    P_BSR_OPT, P_ETA_TMMAX, P_C_M1, P_C_M2, P_C_M3, P_W_TLIN, P_C_MLIN, NPAR
};

typedef struct {
    we_host h;
    double p[NPAR];
} turbine;

enum { PORT_IN, PORT_OUT, PORT_FLANGE };
static const edl_port_desc ports[] = {
    {"in", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "turbine inlet: exhaust manifold"},
    {"out", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "turbine outlet: ambient (p_amb)"},
    {"flange", EDL_PORT_SHAFT, EDL_ROLE_FLOW, 0, "turbocharger shaft"},
};

#define REAL(sym, unit, def, lo, hi, text) {sym, unit, EDL_PARAM_REAL, def, lo, hi, NULL, 0, text}
static const edl_param_desc params[] = {
    REAL("A_vgtmax", "m2", 0.0008455767262643882, 0.0, 1.0, "largest effective area of the VGT"),
    REAL("R_e", "J/(kg K)", 286.0, 100.0, 1000.0, "gas constant of the exhaust"),
    REAL("c_pe", "J/(kg K)", 1332.0, 500.0, 5000.0, "cp of the exhaust"),
    REAL("gamma_e", "-", 1.2734225621414914, 1.01, 2.0, "ratio of specific heats of the exhaust"),
    REAL("K_t", "-", 2.89019266110711, 0.1, 10.0, "exponent of the flow function sqrt(1 - PI_t^K_t)"),
    REAL("c_f1", "-", 1.9479627004385558, -100.0, 100.0, "effective area ellipse: amplitude"),
    REAL("c_f2", "-", -0.7763118932867504, -100.0, 100.0, "effective area ellipse: offset"),
    REAL("c_vgt1", "%", 126.87193572285548, 1e-3, 1e4, "effective area ellipse: half width in u_vgt"),
    REAL("c_vgt2", "%", 117.14474688230767, -1e4, 1e4, "effective area ellipse: centre in u_vgt"),
    REAL("R_t", "m", 0.04, 1e-3, 1.0, "turbine blade radius"),
    REAL("BSR_opt", "-", 0.9755203161802092, 0.01, 10.0, "blade speed ratio of the best efficiency"),
    REAL("eta_tmmax", "-", 0.818002726891074, 0.0, 1.0, "best turbine-mechanical efficiency"),
    REAL("c_m1", "-", 1.3563440681098633, 0.0, 1e3, "efficiency curvature c_m = c_m1 max(0, w_t - c_m2)^c_m3: factor"),
    REAL("c_m2", "rad/s", 2769.2092015766916, 0.0, 1e5, "efficiency curvature: speed offset"),
    REAL("c_m3", "-", 0.010000098744565608, 0.0, 10.0, "efficiency curvature: exponent"),
    REAL("w_tlin", "rad/s", 2796.9012935924584, 0.0, 1e5, "below this speed c_m = c_mlin w_t / w_tlin (0: power law only)"),
    REAL("c_mlin", "-", 1.4021470818125312, 0.0, 1e3, "c_m at w_tlin, the end of the low-speed linear branch"),
};

static const edl_signal_desc inputs[] = {
    {"u_vgt", "%", "VGT position, 20 .. 100 open (saturated)", NAN},
};

enum { Y_W_T, Y_PI_T, Y_BSR, Y_ETA_TM, Y_P_T_ETA_M, Y_F_VGT };
static const edl_signal_desc outputs_[] = {
    {"W_t", "kg/s", "turbine mass flow", 0},
    {"PI_t", "-", "pressure ratio p_amb / p_em", 0},
    {"BSR", "-", "blade speed ratio", 0},
    {"eta_tm", "-", "turbine-mechanical efficiency", 0},
    {"P_t_eta_m", "W", "power delivered to the shaft, P_t eta_m", 0},
    {"f_vgt", "-", "effective area fraction", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    turbine *tb = self;
    tb->h.host = host;
    tb->h.ctx = ctx;
    for (int i = 0; i < NPAR; i++) tb->p[i] = rp[i];
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    turbine *tb = self;
    const double *P = tb->p;
    if (we_input_missing(&tb->h, ev->u[0], "u_vgt")) return EDL_ERROR;
    const edl_gas_state *em = ev->ports[PORT_IN].state, *amb = ev->ports[PORT_OUT].state;
    double w_t = ((const edl_shaft_state *)ev->ports[PORT_FLANGE].state)->w;
    double p_em = em->p, T_em = em->T;
    if (!(p_em > 0.0) || !(T_em > 0.0) || !(w_t > 0.0)) return EDL_DISCARD;
    double u_vgt = we_clamp(ev->u[0], 20.0, 100.0);
    double c_pe = P[P_C_PE];

    double PI_t = we_min(amb->p / p_em, 0.9999);
    double dh_is = 1.0 - pow(PI_t, 1.0 - 1.0 / P[P_GAMMA_E]); /* isentropic drop / (c_pe T_em) */
    double BSR = we_clamp(P[P_R_T] * w_t / sqrt(2.0 * c_pe * T_em * dh_is), 0.0, 2.0 * P[P_BSR_OPT]);
    double c_m = w_t < P[P_W_TLIN] ? P[P_C_MLIN] * w_t / P[P_W_TLIN]
                                   : P[P_C_M1] * pow(we_max(0.0, w_t - P[P_C_M2]), P[P_C_M3]);
    double dB = BSR - P[P_BSR_OPT];
    double eta_tm = we_clamp(P[P_ETA_TMMAX] - c_m * dB * dB, 0.2, 1.0);
    double a = (u_vgt - P[P_C_VGT2]) / P[P_C_VGT1];
    double f_vgt = we_max(0.0, P[P_C_F2] + P[P_C_F1] * sqrt(we_max(0.0, 1.0 - a * a)));
    double W_t = P[P_A_VGTMAX] * p_em * sqrt(1.0 - pow(PI_t, P[P_K_T])) * f_vgt / sqrt(T_em * P[P_R_E]);
    double P_t = W_t * c_pe * eta_tm * T_em * dh_is;

    double h_in = c_pe * T_em;
    edl_gas_flow *fin = ev->ports[PORT_IN].flow, *fout = ev->ports[PORT_OUT].flow;
    we_flow_set(fin, W_t, h_in, em->X);
    we_flow_set(fout, -W_t, h_in, em->X);
    fout->H += P_t;
    ((edl_shaft_flow *)ev->ports[PORT_FLANGE].flow)->tau = -P_t / w_t;

    ev->y[Y_W_T] = W_t;
    ev->y[Y_PI_T] = PI_t;
    ev->y[Y_BSR] = BSR;
    ev->y[Y_ETA_TM] = eta_tm;
    ev->y[Y_P_T_ETA_M] = P_t;
    ev->y[Y_F_VGT] = f_vgt;
    return EDL_OK;
}

const edl_component_desc we2011_turbine_desc = {
    sizeof(edl_component_desc), "we2011.turbine", "1.0.0",
    "WE2011 variable-geometry turbine: flow through an elliptic effective-area law in the "
    "VGT position, efficiency parabolic in the blade speed ratio; drives the shaft with "
    "P_t eta_m. Defaults: the Scania 13 L of the paper.",
    EDL_FEEDTHROUGH, sizeof(turbine),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

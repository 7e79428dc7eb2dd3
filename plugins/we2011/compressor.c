/*
 * we2011.compressor — the compressor of the WE2011 model.
 *     PI_c   = max(1, p_im / p_amb)
 *     PSI_c  = 2 c_pa T_amb (PI_c^(1-1/gamma_a) - 1) / (R_c^2 w_t^2)
 *     c_psi1 = max(0,   c_wpsi1 w_t^2 + c_wpsi2 w_t + c_wpsi3)
 *     c_phi1 = max(0.1, c_wphi1 w_t^2 + c_wphi2 w_t + c_wphi3)
 *     PHI_c  = max(0, c_phi2 + sqrt(max(0, 1 - c_psi1 (PSI_c - c_psi2)^2) / c_phi1))
 *     W_c    = max(1e-4, p_amb pi R_c^3 w_t PHI_c / (R_a T_amb))
 *     chi    = [W_c - w_copt, (PI_c - 1)^c_pi - pi_copt]
 *     eta_c  = max(0.2, eta_cmax - chi' Q_c chi)
 *     P_c    = W_c c_pa T_amb (PI_c^(1-1/gamma_a) - 1) / eta_c
 * p_amb, T_amb from port "in", p_im from "out", w_t from "flange"; the shaft
 * gets tau = P_c / w_t.  The gas enters with h = c_pa T_amb and leaves with
 * h + P_c / W_c (constant-cp world).
 */
#include <math.h>
#include "we2011.h"

enum {
    P_R_C, P_R_A, P_C_PA, P_GAMMA_A, P_C_PSI2, P_C_PHI2, P_C_WPSI1, P_C_WPSI2, P_C_WPSI3,
    P_C_WPHI1, P_C_WPHI2, P_C_WPHI3, P_Q_C11, P_Q_C12, P_Q_C21, P_Q_C22, P_ETA_CMAX, P_W_COPT,
    P_PI_COPT, P_C_PI, NPAR
};

typedef struct {
    we_host h;
    double p[NPAR];
} compressor;

enum { PORT_IN, PORT_OUT, PORT_FLANGE };
static const edl_port_desc ports[] = {
    {"in", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "compressor inlet: ambient (p_amb, T_amb)"},
    {"out", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "compressor outlet: intake manifold"},
    {"flange", EDL_PORT_SHAFT, EDL_ROLE_FLOW, 0, "turbocharger shaft"},
};

#define REAL(sym, unit, def, lo, hi, text) {sym, unit, EDL_PARAM_REAL, def, lo, hi, NULL, 0, text}
static const edl_param_desc params[] = {
    REAL("R_c", "m", 0.04, 1e-3, 1.0, "compressor blade radius"),
    REAL("R_a", "J/(kg K)", 287.0, 100.0, 1000.0, "gas constant of air"),
    REAL("c_pa", "J/(kg K)", 1011.0, 500.0, 5000.0, "cp of air"),
    REAL("gamma_a", "-", 1.3964088397790055, 1.01, 2.0, "ratio of specific heats of air"),
    REAL("c_psi2", "-", 0.0, -100.0, 100.0, "head parameter ellipse: centre in PSI_c"),
    REAL("c_phi2", "-", 0.0, -100.0, 100.0, "flow parameter ellipse: offset in PHI_c"),
    REAL("c_wpsi1", "s2/rad2", 1.0882051052898697e-08, -1.0, 1.0, "c_psi1(w_t): coefficient of w_t^2"),
    REAL("c_wpsi2", "s/rad", -0.00017319760359675625, -1.0, 1.0, "c_psi1(w_t): coefficient of w_t"),
    REAL("c_wpsi3", "-", 1.0286164756408622, -1e3, 1e3, "c_psi1(w_t): constant"),
    REAL("c_wphi1", "s2/rad2", -1.4297782685109732e-08, -1.0, 1.0, "c_phi1(w_t): coefficient of w_t^2"),
    REAL("c_wphi2", "s/rad", -0.0015498814145503597, -1.0, 1.0, "c_phi1(w_t): coefficient of w_t"),
    REAL("c_wphi3", "-", 29.646172151290827, -1e3, 1e3, "c_phi1(w_t): constant"),
    REAL("Q_c11", "-", 3.091897768531849, -1e3, 1e3, "efficiency ellipse matrix Q_c, row 1 column 1"),
    REAL("Q_c12", "-", -2.4823201383170015, -1e3, 1e3, "efficiency ellipse matrix Q_c, row 1 column 2"),
    REAL("Q_c21", "-", -2.4823201383170015, -1e3, 1e3, "efficiency ellipse matrix Q_c, row 2 column 1"),
    REAL("Q_c22", "-", 2.1478559620438133, -1e3, 1e3, "efficiency ellipse matrix Q_c, row 2 column 2"),
    REAL("eta_cmax", "-", 0.7363607879724583, 0.0, 1.0, "best compressor efficiency"),
    REAL("w_copt", "kg/s", 0.27533757461959213, 0.0, 100.0, "mass flow of the best efficiency"),
    REAL("pi_copt", "-", 1.045517746825637, 0.0, 100.0, "transformed pressure ratio (PI_c - 1)^c_pi of the best efficiency"),
    REAL("c_pi", "-", 0.2707594738764899, 0.01, 10.0, "exponent of the pressure ratio transform"),
};

enum { Y_W_C, Y_PI_C, Y_ETA_C, Y_P_C, Y_PHI_C, Y_PSI_C };
static const edl_signal_desc outputs_[] = {
    {"W_c", "kg/s", "compressor mass flow", 0},
    {"PI_c", "-", "pressure ratio p_im / p_amb (at least 1)", 0},
    {"eta_c", "-", "compressor efficiency", 0},
    {"P_c", "W", "compressor power taken from the shaft", 0},
    {"PHI_c", "-", "flow parameter", 0},
    {"PSI_c", "-", "head parameter", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    compressor *c = self;
    c->h.host = host;
    c->h.ctx = ctx;
    for (int i = 0; i < NPAR; i++) c->p[i] = rp[i];
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    compressor *c = self;
    const double *P = c->p;
    const edl_gas_state *amb = ev->ports[PORT_IN].state, *im = ev->ports[PORT_OUT].state;
    double w_t = ((const edl_shaft_state *)ev->ports[PORT_FLANGE].state)->w;
    double p_amb = amb->p, T_amb = amb->T;
    if (!(p_amb > 0.0) || !(T_amb > 0.0) || !(w_t > 0.0)) return EDL_DISCARD;
    double c_pa = P[P_C_PA], R_c = P[P_R_C];

    double PI_c = we_max(1.0, im->p / p_amb);
    double dT_is = pow(PI_c, 1.0 - 1.0 / P[P_GAMMA_A]) - 1.0; /* isentropic rise / T_amb */
    double PSI_c = 2.0 * c_pa * T_amb * dT_is / (R_c * R_c * w_t * w_t);
    double c_psi1 = we_max(0.0, (P[P_C_WPSI1] * w_t + P[P_C_WPSI2]) * w_t + P[P_C_WPSI3]);
    double c_phi1 = we_max(0.1, (P[P_C_WPHI1] * w_t + P[P_C_WPHI2]) * w_t + P[P_C_WPHI3]);
    double dpsi = PSI_c - P[P_C_PSI2];
    double PHI_c = we_max(0.0, P[P_C_PHI2] + sqrt(we_max(0.0, 1.0 - c_psi1 * dpsi * dpsi) / c_phi1));
    double W_c = we_max(1e-4, p_amb * WE_PI * R_c * R_c * R_c * w_t * PHI_c / (P[P_R_A] * T_amb));
    double chi1 = W_c - P[P_W_COPT];
    double chi2 = pow(PI_c - 1.0, P[P_C_PI]) - P[P_PI_COPT];
    double chiQchi = chi1 * (P[P_Q_C11] * chi1 + P[P_Q_C12] * chi2) +
                     chi2 * (P[P_Q_C21] * chi1 + P[P_Q_C22] * chi2);
    double eta_c = we_max(0.2, P[P_ETA_CMAX] - chiQchi);
    double P_c = W_c * c_pa * T_amb * dT_is / eta_c;

    double h_in = c_pa * T_amb;
    edl_gas_flow *fin = ev->ports[PORT_IN].flow, *fout = ev->ports[PORT_OUT].flow;
    we_flow_set(fin, W_c, h_in, amb->X);
    we_flow_set(fout, -W_c, h_in, amb->X);
    fout->H -= P_c;
    ((edl_shaft_flow *)ev->ports[PORT_FLANGE].flow)->tau = P_c / w_t;

    ev->y[Y_W_C] = W_c;
    ev->y[Y_PI_C] = PI_c;
    ev->y[Y_ETA_C] = eta_c;
    ev->y[Y_P_C] = P_c;
    ev->y[Y_PHI_C] = PHI_c;
    ev->y[Y_PSI_C] = PSI_c;
    return EDL_OK;
}

const edl_component_desc we2011_compressor_desc = {
    sizeof(edl_component_desc), "we2011.compressor", "1.0.0",
    "WE2011 compressor: mass flow from an elliptic head/flow-parameter law with "
    "speed-dependent coefficients, efficiency from a quadratic form in (W_c, PI_c); "
    "takes P_c from the shaft. Defaults: the Scania 13 L of the paper.",
    EDL_FEEDTHROUGH, sizeof(compressor),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    0, NULL, EDL_COUNT(outputs_), outputs_,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

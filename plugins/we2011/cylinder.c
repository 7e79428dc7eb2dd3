/*
 * we2011.cylinder — the cylinder block of the WE2011 model: air and fuel flows,
 * torque, the Seiliger cycle with residual gas for the cylinder-out
 * temperature, and the heat loss of the exhaust pipes.
 *
 * Inputs saturated: n_e in [500, 2000] rpm, u_delta in [1, 250] mg/cycle/cyl.
 *     eta_vol  = c_vol1 sqrt(p_im) + c_vol2 sqrt(n_e) + c_vol3
 *     W_ei     = eta_vol p_im n_e V_d / (120 R_a T_im)
 *     W_f      = 1e-6 u_delta n_e n_cyl / 120,   W_eo = W_f + W_ei
 *     lambda_O = W_ei X_Oim / (W_f AFs X_Oc)
 *     X_Oe     = max(0, (W_ei X_Oim - W_f AFs X_Oc) / W_eo)
 *     W_ig  = eta_igch min(1, lambda_O) (1 - r_c^(1-gamma_c)) u_delta 1e-6 q_HV n_cyl
 *     W_p   = V_d (p_em - p_im)
 *     W_fric = V_d 1e5 (c_fric1 (n_e/1000)^2 + c_fric2 n_e/1000 + c_fric3)
 *     M_e   = (W_ig - W_p - W_fric) / (4 pi)
 * Seiliger fixed point in (x_r, T_1), PI_e = p_em/p_im,
 * q_in = W_f q_HV (1 - x_r) / W_eo:
 *     x_p = 1 + q_in x_cv / (c_va T_1 r_c^(gamma_a-1))
 *     x_v = 1 + q_in (1 - x_cv) / (c_pa (q_in x_cv / c_va + T_1 r_c^(gamma_a-1)))
 *     x_r = clamp(PI_e^(1/gamma_a) x_p^(-1/gamma_a) / (r_c x_v), 0, 1)
 *     T_e = min(1500, eta_sc PI_e^(1-1/gamma_a) r_c^(1-gamma_a) x_p^(1/gamma_a-1)
 *                     (q_in ((1-x_cv)/c_pa + x_cv/c_va) + T_1 r_c^(gamma_a-1)))
 *     T_1 = max(273, x_r T_e + (1 - x_r) T_im)
 * iterated from (x_r_Init, T_1_Init) at every evaluation until |dT_1| < 1e-10 K
 * (at most FP_MAXIT iterations, else DISCARD).  Exhaust pipes:
 *     T_em = T_w + (T_e - T_w) exp(-h_tot pi d_pipe l_pipe n_pipe / (W_eo c_pe))
 * Ports: draws W_ei from "intake" (species of the intake node, h = c_pa T_im)
 * and delivers W_eo to "exhaust" (X = {O2: X_Oe, N2: 1 - X_Oe}, h = c_pe T_em).
 */
#include <math.h>
#include "we2011.h"

#define FP_MAXIT 100
#define FP_TOL 1e-10 /* K */

enum {
    P_V_D, P_R_C, P_N_CYL, P_Q_HV, P_AFS, P_X_OC, P_R_A, P_C_PA, P_C_VA, P_C_PE, P_GAMMA_A,
    P_GAMMA_C, P_C_VOL1, P_C_VOL2, P_C_VOL3, P_C_FRIC1, P_C_FRIC2, P_C_FRIC3, P_ETA_IGCH,
    P_ETA_SC, P_X_CV, P_T_W, P_H_TOT, P_D_PIPE, P_L_PIPE, P_N_PIPE, P_X_R_INIT, P_T_1_INIT, NPAR
};

typedef struct {
    we_host h;
    double p[NPAR];
    double rc_g;   /* r_c^(gamma_a - 1), from the parameters (setup) */
    double eta_rc; /* 1 - r_c^(1 - gamma_c) */
} cylinder;

enum { PORT_INTAKE, PORT_EXHAUST };
static const edl_port_desc ports[] = {
    {"intake", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "intake manifold (W_ei drawn from it)"},
    {"exhaust", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "exhaust manifold (W_eo delivered to it)"},
};

#define REAL(sym, unit, def, lo, hi, text) {sym, unit, EDL_PARAM_REAL, def, lo, hi, NULL, 0, text}
static const edl_param_desc params[] = {
    REAL("V_d", "m3", 0.01274, 1e-4, 1.0, "total displaced volume"),
    REAL("r_c", "-", 17.0, 2.0, 40.0, "compression ratio"),
    REAL("n_cyl", "-", 6.0, 1.0, 32.0, "number of cylinders"),
    REAL("q_HV", "J/kg", 42900000.0, 1e7, 1e8, "fuel lower heating value"),
    REAL("AFs", "-", 14.57, 1.0, 50.0, "stoichiometric air/fuel ratio"),
    REAL("X_Oc", "-", 0.2314, 0.01, 1.0, "oxygen mass fraction of air"),
    REAL("R_a", "J/(kg K)", 287.0, 100.0, 1000.0, "gas constant of the charge"),
    REAL("c_pa", "J/(kg K)", 1011.0, 500.0, 5000.0, "cp of the charge (h = c_pa T of the intake flow)"),
    REAL("c_va", "J/(kg K)", 724.0, 300.0, 5000.0, "cv of the charge"),
    REAL("c_pe", "J/(kg K)", 1332.0, 500.0, 5000.0, "cp of the exhaust (pipe heat loss, h = c_pe T_em)"),
    REAL("gamma_a", "-", 1.3964088397790055, 1.01, 2.0, "ratio of specific heats of the charge"),
    REAL("gamma_c", "-", 1.35, 1.01, 2.0, "ratio of specific heats in the indicated-work law"),
    REAL("c_vol1", "Pa^-0.5", -0.00020816619843224996, -1.0, 1.0, "eta_vol coefficient of sqrt(p_im)"),
    REAL("c_vol2", "rpm^-0.5", -0.0034465158052700592, -1.0, 1.0, "eta_vol coefficient of sqrt(n_e)"),
    REAL("c_vol3", "-", 1.1497021021059144, -10.0, 10.0, "eta_vol constant"),
    REAL("c_fric1", "bar", 0.9727227568984633, -100.0, 100.0, "friction mep coefficient of (n_e/1000)^2"),
    REAL("c_fric2", "bar", -0.6768830302567218, -100.0, 100.0, "friction mep coefficient of n_e/1000"),
    REAL("c_fric3", "bar", 0.5981891259721203, -100.0, 100.0, "friction mep constant"),
    REAL("eta_igch", "-", 0.6893563004149508, 0.0, 1.0, "combustion chamber efficiency of the indicated work"),
    REAL("eta_sc", "-", 1.1015294624801442, 0.1, 10.0, "compensation factor of the Seiliger cycle temperature"),
    REAL("x_cv", "-", 2.3370584441920436e-14, 0.0, 1.0, "fraction of the fuel burned at constant volume"),
    REAL("T_w", "K", 298.4636219512196, 150.0, 1500.0, "exhaust pipe wall (surrounding) temperature"),
    REAL("h_tot", "W/(m2 K)", 96.27545984019156, 0.0, 1e4, "total heat transfer coefficient of the exhaust pipes"),
    REAL("d_pipe", "m", 0.1, 1e-3, 10.0, "exhaust pipe diameter"),
    REAL("l_pipe", "m", 1.0, 0.0, 100.0, "exhaust pipe length"),
    REAL("n_pipe", "-", 2.0, 1.0, 32.0, "number of exhaust pipes"),
    REAL("x_r_Init", "-", 0.0, 0.0, 1.0, "start of the fixed-point iteration: residual gas fraction"),
    REAL("T_1_Init", "K", 300.64178823529403, 200.0, 2000.0, "start of the fixed-point iteration: temperature at intake valve closing"),
};

enum { U_N_E, U_U_DELTA };
static const edl_signal_desc inputs[] = {
    {"n_e", "rpm", "engine speed (saturated to [500, 2000])", NAN},
    {"u_delta", "mg/cycle/cyl", "injected fuel per cycle and cylinder (saturated to [1, 250])", NAN},
};

enum { Y_W_EI, Y_W_EO, Y_W_F, Y_M_E, Y_LAMBDA_O, Y_X_OE, Y_T_E, Y_T_EM, Y_X_R, Y_T_1, Y_ETA_VOL };
static const edl_signal_desc outputs_[] = {
    {"W_ei", "kg/s", "charge flow into the cylinders", 0},
    {"W_eo", "kg/s", "exhaust flow out of the cylinders, W_f + W_ei", 0},
    {"W_f", "kg/s", "fuel flow", 0},
    {"M_e", "N m", "engine torque (indicated minus pumping and friction)", 0},
    {"lambda_O", "-", "oxygen/fuel ratio relative to stoichiometric", 0},
    {"X_Oe", "-", "oxygen mass fraction of the exhaust leaving the cylinders", 0},
    {"T_e", "K", "cylinder-out temperature (Seiliger cycle)", 0},
    {"T_em", "K", "exhaust temperature after the pipe heat loss (exhaust manifold temperature)", 0},
    {"x_r", "-", "residual gas fraction (fixed point)", 0},
    {"T_1", "K", "temperature at intake valve closing (fixed point)", 0},
    {"eta_vol", "-", "volumetric efficiency", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    cylinder *c = self;
    c->h.host = host;
    c->h.ctx = ctx;
    for (int i = 0; i < NPAR; i++) c->p[i] = rp[i];
    c->rc_g = pow(rp[P_R_C], rp[P_GAMMA_A] - 1.0);
    c->eta_rc = 1.0 - pow(rp[P_R_C], 1.0 - rp[P_GAMMA_C]);
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    cylinder *c = self;
    const double *P = c->p;
    if (we_input_missing(&c->h, ev->u[U_N_E], "n_e") ||
        we_input_missing(&c->h, ev->u[U_U_DELTA], "u_delta"))
        return EDL_ERROR;
    const edl_gas_state *im = ev->ports[PORT_INTAKE].state;
    const edl_gas_state *em = ev->ports[PORT_EXHAUST].state;
    double n_e = we_clamp(ev->u[U_N_E], 500.0, 2000.0);
    double u_delta = we_clamp(ev->u[U_U_DELTA], 1.0, 250.0);
    double p_im = im->p, T_im = im->T, X_Oim = im->X[EDL_SP_O2], p_em = em->p;
    if (!(p_im > 0.0) || !(p_em > 0.0) || !(T_im > 0.0)) return EDL_DISCARD;

    double ga = P[P_GAMMA_A], r_c = P[P_R_C], n_cyl = P[P_N_CYL], q_HV = P[P_Q_HV];
    double eta_vol = P[P_C_VOL1] * sqrt(p_im) + P[P_C_VOL2] * sqrt(n_e) + P[P_C_VOL3];
    double W_ei = eta_vol * p_im * n_e * P[P_V_D] / (120.0 * P[P_R_A] * T_im);
    double W_f = 1e-6 * u_delta * n_e * n_cyl / 120.0;
    double W_eo = W_f + W_ei;
    if (!(W_eo > 0.0)) return EDL_DISCARD;
    double W_f_O = W_f * P[P_AFS] * P[P_X_OC]; /* oxygen a stoichiometric burn takes */
    double lambda_O = W_ei * X_Oim / W_f_O;
    double X_Oe = we_max(0.0, (W_ei * X_Oim - W_f_O) / W_eo);

    double W_ig = P[P_ETA_IGCH] * we_min(1.0, lambda_O) * c->eta_rc *
                  u_delta * 1e-6 * q_HV * n_cyl;
    double W_p = P[P_V_D] * (p_em - p_im);
    double nk = n_e / 1000.0;
    double W_fric = P[P_V_D] * 1e5 * (P[P_C_FRIC1] * nk * nk + P[P_C_FRIC2] * nk + P[P_C_FRIC3]);
    double M_e = (W_ig - W_p - W_fric) / (4.0 * WE_PI);

    /* Seiliger fixed point */
    double PI_e = p_em / p_im, x_cv = P[P_X_CV], c_va = P[P_C_VA], c_pa = P[P_C_PA];
    double rc_g = c->rc_g;
    double PI_x = pow(PI_e, 1.0 / ga), PI_T = PI_e / PI_x; /* PI_e^(1 - 1/ga) */
    const double neg_inv_ga = -1.0 / ga;
    double x_r = P[P_X_R_INIT], T_1 = P[P_T_1_INIT], T_e = 0.0;
    int converged = 0;
    for (int k = 0; k < FP_MAXIT && !converged; k++) {
        double q_in = W_f * q_HV * (1.0 - x_r) / W_eo;
        double x_p = 1.0 + q_in * x_cv / (c_va * T_1 * rc_g);
        double x_v = 1.0 + q_in * (1.0 - x_cv) / (c_pa * (q_in * x_cv / c_va + T_1 * rc_g));
        /* x_p^(-1/ga) as exp(-ln(x_p)/ga): glibc's exp and log take 14 ns
         * where its pow takes 20-25 (it carries the log in extended
         * precision); 2 ulp instead of 1.  x_p^(1/ga - 1) = 1 / (xp_g x_p) */
        double xp_g = exp(log(x_p) * neg_inv_ga);
        x_r = we_clamp(PI_x * xp_g / (r_c * x_v), 0.0, 1.0);
        T_e = we_min(1500.0, P[P_ETA_SC] * PI_T / rc_g / (xp_g * x_p) *
                                 (q_in * ((1.0 - x_cv) / c_pa + x_cv / c_va) + T_1 * rc_g));
        double T_1_new = we_max(273.0, x_r * T_e + (1.0 - x_r) * T_im);
        converged = fabs(T_1_new - T_1) < FP_TOL;
        T_1 = T_1_new;
    }
    if (!converged || !isfinite(T_1)) {
        c->h.host->log(c->h.ctx, EDL_LOG_DEBUG,
                       "Seiliger fixed point (x_r, T_1) not converged in %d iterations "
                       "(p_im %g Pa, p_em %g Pa)", FP_MAXIT, p_im, p_em);
        return EDL_DISCARD;
    }
    double T_w = P[P_T_W];
    double T_em = T_w + (T_e - T_w) * exp(-P[P_H_TOT] * WE_PI * P[P_D_PIPE] * P[P_L_PIPE] *
                                          P[P_N_PIPE] / (W_eo * P[P_C_PE]));

    we_flow_set(ev->ports[PORT_INTAKE].flow, W_ei, c_pa * T_im, im->X);
    double X_e[EDL_NSPECIES];
    we_X_oxygen(X_Oe, X_e);
    we_flow_set(ev->ports[PORT_EXHAUST].flow, -W_eo, P[P_C_PE] * T_em, X_e);

    double *y = ev->y;
    y[Y_W_EI] = W_ei;
    y[Y_W_EO] = W_eo;
    y[Y_W_F] = W_f;
    y[Y_M_E] = M_e;
    y[Y_LAMBDA_O] = lambda_O;
    y[Y_X_OE] = X_Oe;
    y[Y_T_E] = T_e;
    y[Y_T_EM] = T_em;
    y[Y_X_R] = x_r;
    y[Y_T_1] = T_1;
    y[Y_ETA_VOL] = eta_vol;
    return EDL_OK;
}

const edl_component_desc we2011_cylinder_desc = {
    sizeof(edl_component_desc), "we2011.cylinder", "1.0.0",
    "WE2011 cylinder block: volumetric efficiency, charge and fuel flows, oxygen balance, "
    "torque, Seiliger-cycle exhaust temperature with residual gas (fixed point solved at "
    "every evaluation) and exhaust pipe heat loss giving T_em. Defaults: the Scania 13 L "
    "of the paper.",
    EDL_FEEDTHROUGH, sizeof(cylinder),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

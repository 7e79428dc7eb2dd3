/*
 * eecu.h — the diesel engine control unit edl.eecu.diesel: its parameters
 * and the laws shared by its files (fuel.c: Willans inversion, friction,
 * pumping and smoke estimates; schedules.c: boost, EGR, throttle and
 * injection schedules; diesel.c: the component and its control loops).
 */
#ifndef EECU_H
#define EECU_H

#include "edl/plugin.h"

#define EECU_PI 3.14159265358979323846

extern const edl_component_desc eecu_diesel_desc;

/* Parameters in descriptor order (diesel.c). */
enum {
    P_V_D, P_N_CYL, P_Q_HV, P_E, P_C_FR0, P_C_FR1, P_C_FR2, P_P_ME0G0, P_K_PUMP,
    P_K_I, P_X_I_MIN, P_X_I_MAX, P_TAU_BLEED, P_U_DELTA_MAX, P_M_CUT,
    P_LAMBDA_MIN, P_AFS, P_ETA_V_EST, P_T_IM, P_R_A,
    P_MAP_P_IM_SET, P_LAMBDA_SET, P_DP_IM_SET_MIN, P_P_IM_SET_MAX,
    P_K_P_VGT, P_K_I_VGT, P_U_VGT_MIN, P_U_VGT_MAX, P_U_VGT_MOT, P_X_VGT_INIT,
    P_MAP_U_EGR, P_U_EGR_PL, P_L_EGR_FULL, P_L_EGR_OFF, P_N_EGR_LO, P_N_EGR_HI, P_DP_EGR_OFF,
    P_MAP_X_EGR_SET, P_K_I_EGR, P_U_EGR_MOT,
    P_U_THR_CLOSE, P_L_THR,
    P_PHI_INJ_0, P_DPHI_INJ_N, P_DPHI_INJ_L, P_W_INJ,
    NPARAM
};

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double p[NPARAM];            /* REAL parameters (STRING slots unused) */
    const edl_table *p_im_set;   /* NULL: analytic boost schedule */
    const edl_table *u_egr;      /* NULL: analytic EGR schedule */
    const edl_table *x_egr_set;  /* NULL: no EGR-fraction feedback */
} eecu;

/* ---- fuel.c: the Willans torque model of a mean-value cylinder block ----
 *   M_e = (e p_mphi - p_me0f(n_e) - p_me0g) V_d / (4 pi),  p_mphi = q_HV m_phi / V_d,
 *   m_phi = 1e-6 u_delta n_cyl  (fuel per cycle of all cylinders, kg). */
double eecu_p_me0f(const eecu *s, double n_e);                /* Pa */
double eecu_p_me0g(const eecu *s, double p_im, double p_amb); /* Pa */
/* u_delta [mg/cycle/cyl] that gives the torque M [N m], and the inverse. */
double eecu_fuel_for_torque(const eecu *s, double M, double p_me0f, double p_me0g);
double eecu_torque_for_fuel(const eecu *s, double u_delta, double p_me0f, double p_me0g);
/* d u_delta / d M of the inversion [mg/cycle/cyl per N m]. */
double eecu_fuel_gain(const eecu *s);
/* Charge flow estimate W_air_est [kg/s] from the boost pressure. */
double eecu_air_flow(const eecu *s, double p_im, double n_e);
/* Largest u_delta [mg/cycle/cyl] keeping lambda >= lambda_min on W_air_est. */
double eecu_smoke_fuel(const eecu *s, double p_im);

/* ---- schedules.c (u_req: requested fuel before the smoke limiter,
 * l = u_req / u_delta_max the load fraction, dp_deficit = p_im_set - p_im) -- */
double eecu_p_im_set(const eecu *s, double n_e, double u_req, double p_amb); /* Pa */
double eecu_u_egr_sched(const eecu *s, double n_e, double u_req, double dp_deficit); /* % */
double eecu_u_thr(const eecu *s, double u_egr, double l);                  /* % */
double eecu_phi_inj(const eecu *s, double n_e, double l);                  /* deg BTDC */
double eecu_theta_needle(const eecu *s, double n_e, double u_delta);       /* deg */

static inline double eecu_clamp(double x, double lo, double hi) {
    return x < lo ? lo : (x > hi ? hi : x);
}

#endif

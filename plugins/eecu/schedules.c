/*
 * schedules.c — the open-loop schedules of edl.eecu.diesel.  All take the
 * requested fuel u_req (feed-forward plus torque integrator, before the
 * smoke limiter: a boost setpoint from the limited fuel would never let the
 * boost, and with it the limit, rise) or the load fraction
 * l = u_req / u_delta_max.
 *
 * Boost setpoint (map_p_im_set over n_e [rpm] rows and u_req [mg] columns,
 * else): the pressure at which the speed-density charge estimate gives the
 * charge-to-fuel ratio lambda_set AFs,
 *     p_im_set = lambda_set AFs R_a T_im m_phi / (eta_v_est V_d),  m_phi = 1e-6 u_req n_cyl
 * bounded to [p_amb + dp_im_set_min, p_im_set_max].  A charge per cycle, so
 * it holds at every speed; where the turbocharger cannot deliver it (low
 * speed) the VGT saturates closed and its integrator stops.
 * EGR position (map_u_egr over n_e rows and u_req columns, else):
 *     u_egr = u_egr_pl f_l f_n,  f_l = clamp((l_egr_off - l) / (l_egr_off - l_egr_full), 0, 1),
 *     f_n = clamp((n_e - n_egr_lo) / (n_egr_hi - n_egr_lo), 0, 1)
 * (open u_egr_pl at part load, closing linearly to 0 at l_egr_off and
 * above; no EGR near idle).  Either position (map or analytic) is scaled by
 * the air priority f_p = clamp(1 - (p_im_set - p_im) / dp_egr_off, 0, 1):
 * while the boost lags its setpoint (a load step, a turbocharger that cannot
 * deliver) the valve closes, since recirculated gas would displace the fresh
 * air the smoke limiter counts on.
 * Throttle: open (100 %) except at low load with EGR demanded, where closing
 * it lowers p_im and raises the EGR driving pressure p_em - p_im:
 *     u_thr = 100 - u_thr_close (u_egr / 100) clamp(1 - l / l_thr, 0, 1)
 * Start of injection [deg crank angle before TDC], advanced with speed (a
 * constant ignition delay in ms spans more crank angle) and changed with
 * load (negative dphi_inj_l: retarded at full load for NOx and peak pressure):
 *     phi_inj = phi_inj_0 + dphi_inj_n (n_e / 1000 - 1) + dphi_inj_l l
 * Needle-open duration in crank angle at a mean injection rate W_inj of
 * one injector:  theta_needle = 6 n_e t_inj,  t_inj = 1e-6 u_delta / W_inj.
 */
#include "eecu.h"

double eecu_p_im_set(const eecu *s, double n_e, double u_req, double p_amb) {
    const double *P = s->p;
    if (s->p_im_set) return s->host->table_eval2(s->p_im_set, n_e, u_req);
    double m_phi = 1e-6 * u_req * P[P_N_CYL];
    double p = P[P_LAMBDA_SET] * P[P_AFS] * P[P_R_A] * P[P_T_IM] * m_phi / (P[P_ETA_V_EST] * P[P_V_D]);
    double lo = p_amb + P[P_DP_IM_SET_MIN];
    return p < lo ? lo : (p > P[P_P_IM_SET_MAX] ? P[P_P_IM_SET_MAX] : p);
}

double eecu_u_egr_sched(const eecu *s, double n_e, double u_req, double dp_deficit) {
    const double *P = s->p;
    double f_p = eecu_clamp(1.0 - dp_deficit / P[P_DP_EGR_OFF], 0.0, 1.0);
    if (s->u_egr) return f_p * s->host->table_eval2(s->u_egr, n_e, u_req);
    double l = u_req / P[P_U_DELTA_MAX];
    double f_l = eecu_clamp((P[P_L_EGR_OFF] - l) / (P[P_L_EGR_OFF] - P[P_L_EGR_FULL]), 0.0, 1.0);
    double f_n = eecu_clamp((n_e - P[P_N_EGR_LO]) / (P[P_N_EGR_HI] - P[P_N_EGR_LO]), 0.0, 1.0);
    return f_p * P[P_U_EGR_PL] * f_l * f_n;
}

double eecu_u_thr(const eecu *s, double u_egr, double l) {
    const double *P = s->p;
    return 100.0 - P[P_U_THR_CLOSE] * (u_egr / 100.0) * eecu_clamp(1.0 - l / P[P_L_THR], 0.0, 1.0);
}

double eecu_phi_inj(const eecu *s, double n_e, double l) {
    const double *P = s->p;
    return P[P_PHI_INJ_0] + P[P_DPHI_INJ_N] * (n_e / 1000.0 - 1.0) + P[P_DPHI_INJ_L] * l;
}

double eecu_theta_needle(const eecu *s, double n_e, double u_delta) {
    return 6.0 * n_e * 1e-6 * u_delta / s->p[P_W_INJ];
}

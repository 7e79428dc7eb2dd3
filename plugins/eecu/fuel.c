/*
 * fuel.c — the ECU's model of the engine: the Willans torque law of a
 * mean-value cylinder block (Guzzella & Onder, Introduction to Modeling and
 * Control of Internal Combustion Engine Systems, 2nd ed., sec. 2.4):
 *     M_e    = (e p_mphi - p_me0f(n_e) - p_me0g) V_d / (4 pi)
 *     p_mphi = q_HV m_phi / V_d,   m_phi = 1e-6 u_delta n_cyl [kg/cycle]
 * inverted for the fuel:
 *     m_phi  = V_d (4 pi M / V_d + p_me0f + p_me0g) / (e q_HV)
 * friction  p_me0f = 1e5 (c_fr0 + c_fr1 (n_e/1000) + c_fr2 (n_e/1000)^2) [Pa],
 * pumping   p_me0g = p_me0g0 + k_pump (p_im - p_amb) [Pa]  (an estimate: the
 *           true p_em - p_im is not measured; the torque integrator takes up
 *           the rest),
 * and the smoke limit on the charge estimated from the boost pressure
 * (speed-density):
 *     W_air_est = rho_im eta_v_est V_d n_e / 120,  rho_im = p_im / (R_a T_im)
 *     lambda    = W_air_est / (AFs W_f)  >= lambda_min
 *  => u_delta  <= 1e6 rho_im eta_v_est V_d / (lambda_min AFs n_cyl).
 */
#include "eecu.h"

double eecu_p_me0f(const eecu *s, double n_e) {
    const double *P = s->p;
    double k = n_e / 1000.0;
    return 1e5 * (P[P_C_FR0] + P[P_C_FR1] * k + P[P_C_FR2] * k * k);
}

double eecu_p_me0g(const eecu *s, double p_im, double p_amb) {
    return s->p[P_P_ME0G0] + s->p[P_K_PUMP] * (p_im - p_amb);
}

double eecu_fuel_for_torque(const eecu *s, double M, double p_me0f, double p_me0g) {
    const double *P = s->p;
    double m_phi = P[P_V_D] * (4.0 * EECU_PI * M / P[P_V_D] + p_me0f + p_me0g) / (P[P_E] * P[P_Q_HV]);
    return 1e6 * m_phi / P[P_N_CYL];
}

double eecu_torque_for_fuel(const eecu *s, double u_delta, double p_me0f, double p_me0g) {
    const double *P = s->p;
    double p_mphi = P[P_Q_HV] * 1e-6 * u_delta * P[P_N_CYL] / P[P_V_D];
    return (P[P_E] * p_mphi - p_me0f - p_me0g) * P[P_V_D] / (4.0 * EECU_PI);
}

double eecu_fuel_gain(const eecu *s) {
    const double *P = s->p;
    return 1e6 * 4.0 * EECU_PI / (P[P_E] * P[P_Q_HV] * P[P_N_CYL]);
}

double eecu_air_flow(const eecu *s, double p_im, double n_e) {
    const double *P = s->p;
    return p_im / (P[P_R_A] * P[P_T_IM]) * P[P_ETA_V_EST] * P[P_V_D] * n_e / 120.0;
}

double eecu_smoke_fuel(const eecu *s, double p_im) {
    const double *P = s->p;
    double rho_im = p_im / (P[P_R_A] * P[P_T_IM]);
    return 1e6 * rho_im * P[P_ETA_V_EST] * P[P_V_D] / (P[P_LAMBDA_MIN] * P[P_AFS] * P[P_N_CYL]);
}

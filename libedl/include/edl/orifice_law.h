/* edl/orifice_law.h — for plugins (header only: static inline functions, so a
 * plugin still links nothing): compressible isentropic flow through an effective area and
 * the flow writing of a two-port restriction.
 *
 * Isentropic nozzle (e.g. Heywood, Internal Combustion Engine Fundamentals,
 * App. C), upstream stagnation state (p_up, T_up), pressure ratio
 * PI = p_dn / p_up, gamma = cp / (cp - R) of the upstream gas:
 *   W   = CdA p_up / sqrt(R T_up) Psi(PI)
 *   Psi = sqrt(2 gamma/(gamma-1) (PI^(2/gamma) - PI^((gamma+1)/gamma)))   PI > PI_crit
 *   Psi = sqrt(gamma (2/(gamma+1))^((gamma+1)/(gamma-1)))                 PI <= PI_crit (choked)
 *   PI_crit = (2/(gamma+1))^(gamma/(gamma-1)).
 * Regularisation: dPsi/dPI is infinite at PI -> 1 (W ~ sqrt(dp)); for
 * PI > PI_lin, Psi is the chord to 0 at PI = 1:
 *   Psi = Psi(PI_lin) (1 - PI) / (1 - PI_lin),
 * continuous at PI_lin and linear in dp, so W is continuous through dp = 0
 * with a finite slope; the flow direction follows the sign of p_a - p_b. */
#ifndef EDL_ORIFICE_LAW_H
#define EDL_ORIFICE_LAW_H

#include <math.h>
#include "edl/plugin.h"

static inline double orifice_psi_sub(double PI, double g) {
    double v = 2.0 * g / (g - 1.0) * (pow(PI, 2.0 / g) - pow(PI, (g + 1.0) / g));
    return v > 0.0 ? sqrt(v) : 0.0;
}

static inline double orifice_psi(double PI, double g, double PI_lin, int *choked) {
    double PI_crit = pow(2.0 / (g + 1.0), g / (g - 1.0));
    *choked = PI <= PI_crit;
    if (*choked) return sqrt(g * pow(2.0 / (g + 1.0), (g + 1.0) / (g - 1.0)));
    if (PI > PI_lin) return orifice_psi_sub(PI_lin, g) * (1.0 - PI) / (1.0 - PI_lin);
    return orifice_psi_sub(PI, g);
}

/* x^(1/n), the flow of a loss law dp ~ W^n: sqrt for the quadratic law, x
 * for the linear one, pow otherwise (pow costs about 120 instructions, sqrt
 * 20: the restrictions of truck13l ran 0.4 M pows a simulated minute). */
static inline double edl_flow_root(double x, double n) {
    return n == 2.0 ? sqrt(x) : n == 1.0 ? x : pow(x, 1.0 / n);
}

/* Signed mass flow from a to b [kg/s] through the effective area CdA [m2]. */
static inline double orifice_W(const edl_gas_state *a, const edl_gas_state *b, double CdA,
                               double PI_lin, int *choked) {
    int fwd = a->p >= b->p;
    const edl_gas_state *up = fwd ? a : b, *dn = fwd ? b : a;
    double g = up->cp / (up->cp - up->R);
    double W = CdA * up->p / sqrt(up->R * up->T) * orifice_psi(dn->p / up->p, g, PI_lin, choked);
    return fwd ? W : -W;
}

/* A restriction carrying m from a to b, adiabatic: at a W = +m, H = +m h_up,
 * WX = +m X_up; at b the negatives (up = a for m >= 0, else b), so the two
 * ports' flows sum to exactly zero. */
static inline void restriction_write(const edl_port_io *pa, const edl_port_io *pb, double m) {
    const edl_gas_state *up = m >= 0.0 ? pa->state : pb->state;
    edl_gas_flow *fa = pa->flow, *fb = pb->flow;
    fa->W = m;
    fb->W = -m;
    fa->H = m * up->h;
    fb->H = -fa->H;
    for (int i = 0; i < EDL_NSPECIES; i++) {
        fa->WX[i] = m * up->X[i];
        fb->WX[i] = -fa->WX[i];
    }
}

#endif

/* pipe_law.h — friction and heat-transfer laws shared by edl.pipe and
 * edl.pipe.dynamic.
 *
 * Friction (Darcy-Weisbach for n = 2; for n != 2 an empirical power law of
 * the same form with v in m/s), upstream density rho:
 *   dp = f (L/d) (rho/2) |v|^n sign(v),   v = W / (rho A)
 * inverted for the mass flow:
 *   W = sign(dp) rho A (2 |dp| d / (f L rho))^(1/n).
 * Regularisation: dW/ddp is infinite at dp = 0 for n > 1, so below |dp| <
 * dp_lin (equivalently |W| < W_lin = W(dp_lin)) both directions of the law
 * use the straight line through 0 and (dp_lin, W_lin); they stay exact
 * inverses of each other everywhere.
 *
 * Heat transfer to the optional heat port "wall" (temperature T_w), inlet
 * gas (T_in, cp) and |W|:
 *   constant:        hA given
 *   dittus_boelter:  Nu = C Re^a Pr^b, b = b_heat when the gas is heated
 *                    (T_w > T_in), b_cool otherwise (Dittus & Boelter 1930;
 *                    Incropera eq. 8.60; meant for turbulent flow, Re > 1e4),
 *                    Re = |W| d / (A mu), Pr = mu cp / k, hA = (Nu k / d) pi d L
 *   mu(T) = 1.716e-5 (T/273.15)^1.5 (273.15 + 110.4)/(T + 110.4)  Pa s
 *   k(T)  = 0.0241   (T/273.15)^1.5 (273.15 + 194)/(T + 194)      W/(m K)
 *   (Sutherland's laws for air, White, Viscous Fluid Flow, Tables 1-2, 1-3;
 *   used for every gas of the medium).
 * Outlet temperature from the effectiveness of a pipe at uniform wall
 * temperature:  eps = 1 - exp(-hA / (|W| cp)),
 *   Q (from the wall into the gas) = eps |W| cp (T_w - T_in),
 *   T_out = T_in + Q / (|W| cp). */
#ifndef EDL_PIPE_LAW_H
#define EDL_PIPE_LAW_H

#include <math.h>
#include "edl/orifice_law.h"
#include "edl/plugin.h"

typedef enum { PIPE_HEAT_NONE = 0, PIPE_HEAT_CONSTANT, PIPE_HEAT_DITTUS_BOELTER } pipe_heat_model;

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double f, n, d, A, L, dp_lin;
    pipe_heat_model heat;
    double hA, C, a, b_heat, b_cool;
} pipe_cfg;

typedef struct {
    double Re, Nu, hA, Q, T_out;
} pipe_heat;

/* The parameters every pipe starts with, in this order. */
#define PIPE_PARAMS                                                                                   \
    {"f", "-", EDL_PARAM_REAL, 0.02, 1e-6, 100.0, NULL, 0, "Darcy friction factor"},                  \
    {"n", "-", EDL_PARAM_REAL, 2.0, 1.0, 3.0, NULL, 0, "velocity exponent of the friction law (2: Darcy-Weisbach)"}, \
    {"d", "m", EDL_PARAM_REAL, 0.05, 1e-4, 10.0, NULL, 0, "(hydraulic) diameter"},                   \
    {"A", "m2", EDL_PARAM_REAL, 0.0, 0.0, 100.0, NULL, 0, "flow area (0: pi d^2 / 4)"},               \
    {"L", "m", EDL_PARAM_REAL, 1.0, 1e-4, 1e4, NULL, 0, "length"},                                    \
    {"dp_lin", "Pa", EDL_PARAM_REAL, 10.0, 1e-6, 1e5, NULL, 0,                                        \
     "pressure drop below which the flow law is linear (keeps the Jacobian finite at dp = 0)"},       \
    {"heat_model", "-", EDL_PARAM_STRING, 0, 0, 0, "none", 0,                                         \
     "heat transfer to port 'wall': none | constant (hA) | dittus_boelter (Nu = C Re^a Pr^b)"},       \
    {"hA", "W/K", EDL_PARAM_REAL, 10.0, 0.0, 1e7, NULL, 0, "gas-wall conductance of heat_model 'constant'"}, \
    {"C", "-", EDL_PARAM_REAL, 0.023, 0.0, 10.0, NULL, 0, "Dittus-Boelter coefficient"},              \
    {"a", "-", EDL_PARAM_REAL, 0.8, 0.0, 2.0, NULL, 0, "Dittus-Boelter Reynolds exponent"},           \
    {"b_heat", "-", EDL_PARAM_REAL, 0.4, 0.0, 2.0, NULL, 0, "Dittus-Boelter Prandtl exponent, gas heated by the wall"}, \
    {"b_cool", "-", EDL_PARAM_REAL, 0.3, 0.0, 2.0, NULL, 0, "Dittus-Boelter Prandtl exponent, gas cooled by the wall"}
#define PIPE_NPARAMS 12

#define PIPE_PORTS                                                                               \
    {"a", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side a (positive flow goes from a to b)"},            \
    {"b", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side b"},                                             \
    {"wall", EDL_PORT_HEAT, EDL_ROLE_FLOW, EDL_PORT_OPTIONAL, "pipe wall (heat transfer per heat_model; adiabatic when open)"}

/* Outputs after the first (W), Re at index PIPE_Y_RE: */
#define PIPE_Y_RE 1
#define PIPE_HEAT_OUTPUTS                                                             \
    {"Re", "-", "Reynolds number", 0}, {"Nu", "-", "Nusselt number (dittus_boelter)", 0}, \
    {"hA", "W/K", "gas-wall conductance in use", 0},                                   \
    {"Q", "W", "heat flow from the wall into the gas", 0},                             \
    {"T_out", "K", "gas temperature at the outlet", 0}

edl_status pipe_cfg_setup(pipe_cfg *c, const edl_host_t *host, void *ctx, const double *rp,
                          const char *const *sp);

static inline double pipe_W_mag(const pipe_cfg *c, double adp, double rho) {
    return rho * c->A * edl_flow_root(2.0 * adp * c->d / (c->f * c->L * rho), c->n);
}

/* Mass flow [kg/s] for a pressure drop dp in the flow direction. */
static inline double pipe_W_of_dp(const pipe_cfg *c, double dp, double rho) {
    double adp = fabs(dp);
    if (adp < c->dp_lin) return pipe_W_mag(c, c->dp_lin, rho) * dp / c->dp_lin;
    return copysign(pipe_W_mag(c, adp, rho), dp);
}

/* Friction pressure drop [Pa] for a mass flow W (the exact inverse). */
static inline double pipe_dp_of_W(const pipe_cfg *c, double W, double rho) {
    double W_lin = pipe_W_mag(c, c->dp_lin, rho);
    if (fabs(W) < W_lin) return c->dp_lin * W / W_lin;
    double v = fabs(W) / (rho * c->A);
    return copysign(c->f * c->L / c->d * 0.5 * rho * pow(v, c->n), W);
}

/* Heat transfer for the inlet gas in and |W|; wall NULL when no heat port.
 * Re is NaN (not computed) when neither Dittus-Boelter nor a reader of the
 * output Re needs it. */
void pipe_heat_eval(const pipe_cfg *c, const edl_gas_state *in, double W_abs,
                    const edl_heat_state *wall, pipe_heat *out);

/* Write the flows of a pipe carrying m from a to b with heat Q from the
 * wall: upstream W = |m|, H = |m| h_in; downstream the negatives minus Q, so
 * H_a + H_b + Q = 0, and W and each WX sum to exactly zero. */
void pipe_write_flows(const edl_eval *ev, double m, double Q);

/* The outputs W, Re, Nu, hA, Q, T_out at y (Q also to the wall port; Re
 * left as it was when not computed). */
void pipe_write_outputs(const edl_eval *ev, double W, const pipe_heat *ht, double *y);

#endif

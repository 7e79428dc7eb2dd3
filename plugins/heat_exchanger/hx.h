/* plugins/heat_exchanger — quasi-static effectiveness heat exchangers
 * (intercooler, EGR cooler): shared pieces.
 *
 * Channel (one gas path): flow from its pressure drop with an
 * interchangeable friction law, upstream density rho (flips with the sign
 * of dp):
 *   power_law: dp = f rho/2 v^n, v = W/(rho A)  ->  W = rho A (2 dp/(f rho))^(1/n)
 *   linear:    dp = k W
 * below |dp| = dp_lin the power law is replaced by its secant through 0
 * (continuous, finite slope at dp = 0).
 *
 * Heat: Q = eps Q_max, with Q_max the heat that brings the side of smaller
 * capacity flow to the other side's inlet temperature, from enthalpies so
 * that eps = 1 means exactly that with temperature-dependent cp:
 *   Q_max = min(|W_h| (h_h(T_h,in) - h_h(T_c,in)), C_c (T_h,in - T_c,in))
 * (C_c = |W_c| mean cp of the cold gas, or W_cool cp_cool for a coolant).
 * eps: a constant or a 2-D map over (|W_hot|, |W_cold|) [kg/s]. */
#ifndef EDL_PLUGIN_HX_H
#define EDL_PLUGIN_HX_H
#include "edl/plugin.h"

typedef struct {
    int linear;                  /* 0: power law, 1: linear */
    double f, n, A, k, dp_lin;
} hx_channel;

/* The six descriptor entries of a channel's friction law, in this order. */
enum { CH_FRICTION, CH_F, CH_N, CH_A, CH_K, CH_DP_LIN, CH_NPARAMS };
#define HX_CHANNEL_PARAMS(side)                                                              \
    {"friction_" side, "-", EDL_PARAM_STRING, 0, 0, 0, "power_law", 0,                        \
     side " channel friction law: 'power_law' (dp = f rho/2 v^n) or 'linear' (dp = k W)"},   \
    {"f_" side, "-", EDL_PARAM_REAL, 2.0, 1e-9, 1e9, NULL, 0,                                 \
     side " channel power law: friction coefficient f (dimensionless for n = 2; SI "         \
     "otherwise)"},                                                                           \
    {"n_" side, "-", EDL_PARAM_REAL, 2.0, 1.0, 3.0, NULL, 0,                                  \
     side " channel power law: velocity exponent n (2 turbulent, 1 laminar)"},               \
    {"A_" side, "m2", EDL_PARAM_REAL, 0.01, 1e-8, 10.0, NULL, 0,                              \
     side " channel power law: flow cross-section for the velocity v = W/(rho A)"},          \
    {"k_" side, "Pa s/kg", EDL_PARAM_REAL, 2e4, 1e-6, 1e12, NULL, 0,                          \
     side " channel linear law: dp = k W"},                                                  \
    {"dp_lin_" side, "Pa", EDL_PARAM_REAL, 10.0, 1e-6, 1e5, NULL, 0,                          \
     side " channel power law: below this |dp| the flow is linear in dp (regularisation)"}

/* Read the six entries starting at descriptor index i0; -1 (logged) on a bad law. */
int hx_channel_setup(hx_channel *c, const edl_host_t *host, void *ctx, const char *side,
                     const double *rp, const char *const *sp, int i0);
/* Mass flow from a to b for dp = p_a - p_b, upstream density rho_up. */
double hx_channel_flow(const hx_channel *c, double dp, double rho_up);
/* Write the flows of a channel carrying |W| from the upstream port up to
 * the downstream port dn, the gas changing its specific enthalpy by -q. */
void hx_channel_write(const edl_gas_state *up, edl_gas_flow *f_up, edl_gas_flow *f_dn, double W,
                      double q);

/* eps source: constant or map. */
typedef struct {
    const edl_table *map; /* NULL: constant */
    double eps;
} hx_eps;
enum { EPS_MODEL, EPS_CONST, EPS_MAP, EPS_NPARAMS };
#define HX_EPS_PARAMS(cold_axis)                                                             \
    {"eps_model", "-", EDL_PARAM_STRING, 0, 0, 0, "constant", 0,                              \
     "effectiveness: 'constant' (parameter eps) or 'map' (map_eps)"},                        \
    {"eps", "-", EDL_PARAM_REAL, 0.8, 0.0, 1.0, NULL, 0, "constant effectiveness"},           \
    {"map_eps", "-", EDL_PARAM_STRING, 0, 0, 0, "", EDL_PARAM_FILE,                           \
     "2-D map of the effectiveness [-] over |W_hot| [kg/s] (rows) and " cold_axis            \
     " (columns), values in [0, 1]; used when eps_model = map"}
int hx_eps_setup(hx_eps *e, const edl_host_t *host, void *ctx, const double *rp,
                 const char *const *sp, int i0);
double hx_eps_eval(const hx_eps *e, const edl_host_t *host, double W_hot, double W_cold);

extern const edl_component_desc hx_gas_desc;
extern const edl_component_desc hx_coolant_desc;
#endif

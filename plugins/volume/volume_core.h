/* volume_core.h — what the three volume components share: a well-mixed
 * ideal-gas mixture of volume V whose states are the species masses m_i
 * (EDL species order) and the internal energy U = sum m_i u_i(T),
 * u = h - R T with h including the enthalpy of formation (NASA reference).
 *   dm_i/dt = WX_i(in),  dU/dt = H(in) + Q(in)
 * T follows from u = U/m, h(T, X) - R T = u, by the host (gas_T_from_u); then
 * p = m R T / V, rho = m / V. */
#ifndef EDL_VOLUME_CORE_H
#define EDL_VOLUME_CORE_H

#include "edl/plugin.h"

#define VOL_NX (EDL_NSPECIES + 1) /* m_N2 .. m_CO, then U */
#define VOL_U EDL_NSPECIES

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double V;
    double x0[VOL_NX];
    double nominal[VOL_NX];
    double T_init;
} vol_core;

typedef struct {
    double m, T, p, rho;
    double X[EDL_NSPECIES];
    edl_gas_props pr; /* h, cp, R at (T, X) */
} vol_thermo;

/* Descriptor pieces, in this order at the start of every volume's arrays. */
#define VOL_PARAMS                                                                              \
    {"V", "m3", EDL_PARAM_REAL, 0.01, 1e-9, 1e3, NULL, 0, "gas volume"},                       \
    {"p_init", "Pa", EDL_PARAM_REAL, 101325.0, 1.0, 1e8, NULL, 0, "initial pressure"},          \
    {"T_init", "K", EDL_PARAM_REAL, 298.15, 100.0, 3000.0, NULL, 0, "initial gas temperature"}, \
    {"composition", "-", EDL_PARAM_STRING, 0, 0, 0, "air", 0,                                   \
     "initial gas: air | exhaust (complete combustion products of CH_y at lambda)"},            \
    {"lambda", "-", EDL_PARAM_REAL, 1.5, 1.0, 1000.0, NULL, 0,                                  \
     "air-fuel equivalence ratio of the initial composition 'exhaust'"},                        \
    {"y_HC", "-", EDL_PARAM_REAL, 1.8, 0.0, 4.0, NULL, 0, "H/C atom ratio of the fuel CH_y"}
#define VOL_NPARAMS 6

/* Species masses are not flagged EDL_STATE_POSITIVE: the host makes that a
 * strict (> 0) solver constraint, and trace species (and H2O of dry air)
 * start at 0.  A non-physical total mass or temperature is refused with
 * EDL_DISCARD instead (vol_core_thermo). */
#define VOL_MSTATE(sp) {"m_" sp, "kg", 1.0, 0, "mass of " sp " in the volume"}
#define VOL_TSTATE(sp) {"m_" sp, "kg", 1.0, EDL_STATE_TRACE, "mass of " sp " in the volume (trace species)"}
#define VOL_STATES                                                                            \
    VOL_MSTATE("N2"), VOL_MSTATE("O2"), VOL_MSTATE("CO2"), VOL_MSTATE("H2O"), VOL_MSTATE("Ar"), \
    VOL_TSTATE("NOx"), VOL_TSTATE("soot"), VOL_TSTATE("HC"), VOL_TSTATE("CO"),                 \
    {"U", "J", 1.0, 0, "internal energy of the gas incl. enthalpy of formation (u = h - R T)"}

#define VOL_OUTPUTS                                                \
    {"p", "Pa", "pressure", 0}, {"T", "K", "gas temperature", 0},  \
    {"m", "kg", "total gas mass", 0}, {"rho", "kg/m3", "density", 0}, \
    {"X_O2", "-", "oxygen mass fraction", 0}, {"X_CO2", "-", "carbon dioxide mass fraction", 0}
#define VOL_NOUTPUTS 6

/* Read the VOL_PARAMS (rp, sp indexed as in VOL_PARAMS) and set x0 and
 * the nominal scales (masses: the initial total mass; U: m cv T). */
edl_status vol_core_setup(vol_core *c, const edl_host_t *host, void *ctx, const double *rp,
                          const char *const *sp);
/* Thermodynamic state from the states x; EDL_DISCARD when the total mass
 * or the temperature is not physical (a smaller step will avoid it). */
edl_status vol_core_thermo(const vol_core *c, const double *x, vol_thermo *th);
/* Write the gas NODE potential. */
void vol_core_node(const vol_thermo *th, edl_gas_state *s);
/* The thermodynamic state back from the node state outputs() wrote at this x
 * (the host keeps it for derivatives(): no second T(u) Newton there). */
void vol_core_thermo_of_node(const double *x, const edl_gas_state *s, vol_thermo *th);
/* Write the VOL_OUTPUTS. */
void vol_core_outputs(const vol_thermo *th, double *y);
/* m_i and U derivatives from the summed flow into the node and a heat
 * flow Q into the gas. */
void vol_core_balance(const edl_gas_flow *in, double Q, double *xdot);

#endif

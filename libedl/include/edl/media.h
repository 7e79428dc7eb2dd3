/*
 * edl/media.h — ideal-gas mixtures of N2, O2, CO2, H2O, Ar.
 *
 * Two property models over the same species data:
 *  - EDL_MEDIUM_NASA7: NASA 7-coefficient polynomials (data/thermo/nasa7.csv);
 *    cp/R = a1 + a2 T + ... + a5 T^4, h/(RT) = a1 + a2 T/2 + ... + a6/T,
 *    s/R = a1 ln T + ... + a7; T_mid uses the low set (as Cantera does).
 *  - EDL_MEDIUM_LINEAR_CP: cp of each species linear in T on the segments of
 *    a fixed temperature grid (interpolating the NASA cp at the grid nodes),
 *    h integrated exactly from the NASA h at 298.15 K; T(h) is explicit
 *    (a quadratic on the bracketing segment), no iteration.
 * Trace species (EDL_NMAIN..EDL_NSPECIES-1) carry no properties of their own:
 * properties are those of the main species renormalised to sum 1.
 *
 * A medium is immutable after creation: every function below is thread-safe
 * and allocation-free except create/free.  Units SI; h per unit mass with
 * the enthalpy of formation included (NASA/Cantera reference).
 */
#ifndef EDL_MEDIA_H
#define EDL_MEDIA_H

#include "edl/log.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EDL_R_UNIVERSAL 8314.46261815324 /* J/(kmol K), as Cantera */
#define EDL_P0 101325.0                  /* Pa, reference pressure for s */

typedef enum { EDL_MEDIUM_NASA7 = 0, EDL_MEDIUM_LINEAR_CP = 1 } edl_medium_kind;

typedef struct edl_species_data edl_species_data; /* NASA7 table, opaque */
typedef struct edl_medium edl_medium;             /* opaque */

/* Load every species of a nasa7.csv file.  NULL on error (logged with
 * file:line).  Free with edl_species_data_free. */
edl_species_data *edl_species_data_load(const char *path, edl_log *log);
void edl_species_data_free(edl_species_data *d);
/* Index of a species by name ("N2", "nC12H26", ...), -1 if absent. */
int edl_species_index(const edl_species_data *d, const char *name);
int edl_species_count(const edl_species_data *d);
const char *edl_species_name(const edl_species_data *d, int i);
double edl_species_molar_mass(const edl_species_data *d, int i); /* kg/kmol */
/* Pure-species standard-state properties per unit mass at T. */
double edl_species_cp(const edl_species_data *d, int i, double T); /* J/(kg K) */
double edl_species_h(const edl_species_data *d, int i, double T);  /* J/kg */
double edl_species_s(const edl_species_data *d, int i, double T);  /* J/(kg K) at p0 */

/* A mixture medium over the EDL species vector.  The species data must hold
 * N2, O2, CO2, H2O and Ar; it is copied, so d may be freed afterwards.
 * NULL on error (logged). */
edl_medium *edl_medium_create(const edl_species_data *d, edl_medium_kind kind, edl_log *log);
void edl_medium_free(edl_medium *m);
edl_medium_kind edl_medium_kind_of(const edl_medium *m);

/* Mixture properties at T for mass fractions X[EDL_NSPECIES]. */
double edl_medium_R(const edl_medium *m, const double *X);          /* J/(kg K) */
double edl_medium_cp(const edl_medium *m, double T, const double *X);
double edl_medium_h(const edl_medium *m, double T, const double *X);
/* s(T, p, X) per unit mass, including the ideal mixing term -R sum y ln y. */
double edl_medium_s(const edl_medium *m, double T, double p, const double *X);
/* One call for h, cp and R (the hot path). */
void edl_medium_props(const edl_medium *m, double T, const double *X, edl_gas_props *out);
/* Temperature with h(T, X) = h.  LINEAR_CP: explicit.  NASA7: Halley's
 * iteration from T_guess (<= 0: 600 K), converged to 1e-12 relative. */
double edl_medium_T_from_h(const edl_medium *m, double h, const double *X, double T_guess);
/* Temperature with u(T, X) = h(T, X) - R T = u (specific internal energy, the
 * state of a gas volume); as T_from_h (LINEAR_CP explicit, NASA7 iterated). */
double edl_medium_T_from_u(const edl_medium *m, double u, const double *X, double T_guess);
/* End temperature of an isentropic change of state at fixed X from T_1 by
 * the pressure ratio pi = p_2/p_1: s(T, p_2, X) = s(T_1, p_1, X), converged
 * to 1e-12 relative (NASA7: where s jumps over s(T_1, p_1, X) at a T_mid,
 * the NASA sets not joining there, that T_mid); the properties there into
 * *props (may be NULL).  NaN when it does not converge or T_1, pi are not
 * positive. */
double edl_medium_T_isentropic(const edl_medium *m, double T_1, double pi, const double *X, edl_gas_props *props);

/* Presets.  Air: dry air by mole N2 .7808, O2 .2095, Ar .0093, CO2 .0004.
 * Exhaust: complete combustion of a CH_y fuel (y = H/C) in that air at
 * air-fuel equivalence ratio lambda >= 1.  X written as mass fractions. */
void edl_preset_air(double *X);
void edl_preset_exhaust(double lambda, double y_HC, double *X);
/* Mole fractions -> mass fractions over the main species (traces zero). */
void edl_mole_to_mass(const double *y, double *X);
/* Molar mass [kg/kmol] of each main species as used by the presets. */
extern const double edl_main_molar_mass[EDL_NMAIN];
extern const char *const edl_species_symbol[EDL_NSPECIES];

#ifdef __cplusplus
}
#endif
#endif

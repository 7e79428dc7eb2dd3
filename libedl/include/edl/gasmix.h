/* edl/gasmix.h — gas compositions and node states for plugins (header only:
 * static inline functions, so a plugin still links nothing).
 *
 * Presets as edl/media.h defines them (a plugin cannot link libedl):
 *  air:     dry air by mole N2 .7808, O2 .2095, Ar .0093, CO2 .0004;
 *  exhaust: complete combustion of a CH_y fuel in that air at air-fuel
 *           equivalence ratio lambda >= 1, per mol C:
 *           CH_y + lambda (1 + y/4) (O2 + inert of air)
 *             -> CO2 + y/2 H2O + (lambda - 1)(1 + y/4) O2 + inert of air.
 * Molar masses of data/thermo/nasa7.csv.  Mass fractions over EDL_NSPECIES,
 * trace species zero. */
#ifndef EDL_GASMIX_H
#define EDL_GASMIX_H

#include <string.h>
#include "edl/plugin.h"

static const double gm_molar_mass[EDL_NMAIN] = {28.014, 31.998, 44.009, 18.015, 39.95};

/* Moles n[EDL_NMAIN] (any scale) -> mass fractions X[EDL_NSPECIES]. */
static inline void gm_moles_to_mass(const double *n, double *X) {
    double mtot = 0.0;
    for (int i = 0; i < EDL_NMAIN; i++) mtot += n[i] * gm_molar_mass[i];
    for (int i = 0; i < EDL_NSPECIES; i++) X[i] = i < EDL_NMAIN ? n[i] * gm_molar_mass[i] / mtot : 0.0;
}

static inline void gm_air(double *X) {
    double n[EDL_NMAIN] = {0};
    n[EDL_SP_N2] = 0.7808; n[EDL_SP_O2] = 0.2095; n[EDL_SP_AR] = 0.0093; n[EDL_SP_CO2] = 0.0004;
    gm_moles_to_mass(n, X);
}

static inline void gm_exhaust(double lambda, double y_HC, double *X) {
    double o2_st = 1.0 + y_HC / 4.0;          /* mol O2 per mol C, stoichiometric */
    double air = lambda * o2_st / 0.2095;     /* mol air per mol C */
    double n[EDL_NMAIN] = {0};
    n[EDL_SP_N2] = 0.7808 * air;
    n[EDL_SP_AR] = 0.0093 * air;
    n[EDL_SP_CO2] = 0.0004 * air + 1.0;
    n[EDL_SP_H2O] = y_HC / 2.0;
    n[EDL_SP_O2] = (lambda - 1.0) * o2_st;
    gm_moles_to_mass(n, X);
}

/* The STRING choice "air" | "exhaust"; 0 ok, -1 refused (logged). */
static inline int gm_composition(const edl_host_t *host, void *ctx, const char *choice,
                                 double lambda, double y_HC, double *X) {
    if (choice && strcmp(choice, "air") == 0) gm_air(X);
    else if (choice && strcmp(choice, "exhaust") == 0) gm_exhaust(lambda, y_HC, X);
    else {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'composition': '%s' is not one of air, exhaust",
                  choice ? choice : "(null)");
        return -1;
    }
    return 0;
}

/* Complete gas potential at (p, T, X) with the model medium. */
static inline void gm_fill_state(const edl_host_t *host, void *ctx, edl_gas_state *s, double p,
                                 double T, const double *X) {
    edl_gas_props pr;
    host->gas_props(ctx, T, X, &pr);
    s->p = p;
    s->T = T;
    s->h = pr.h;
    s->R = pr.R;
    s->cp = pr.cp;
    s->rho = p / (pr.R * T);
    memcpy(s->X, X, sizeof s->X);
}

#endif

/*
 * we2011.h — helpers shared by the components of the WE2011 reference engine
 * (Wahlstrom & Eriksson, Proc. IMechE Part D 225(7), 2011, doi
 * 10.1177/0954407011398177; each component's equations head its source).
 *
 * The WE2011 components form a constant-cp world: every enthalpy flow they
 * write is W cp T with the component's own cp parameter (c_pa for fresh
 * charge, c_pe for exhaust), and the WE2011 manifold writes h = cp T into
 * its node, so enthalpy flows and node states agree with each other (not
 * with the NASA reference of the media; the WE2011 manifolds are isothermal
 * and do not integrate energy).  Oxygen is the only species the model
 * tracks: gas leaving the cylinder is written as O2 (X_Oe) and N2 (rest).
 */
#ifndef WE2011_H
#define WE2011_H

#include <math.h>
#include "edl/plugin.h"

extern const edl_component_desc we2011_manifold_desc;
extern const edl_component_desc we2011_cylinder_desc;
extern const edl_component_desc we2011_egr_valve_desc;
extern const edl_component_desc we2011_turbine_desc;
extern const edl_component_desc we2011_compressor_desc;
extern const edl_component_desc we2011_actuator_vgt_desc;
extern const edl_component_desc we2011_actuator_egr_desc;
extern const edl_component_desc we2011_egr_fraction_desc;

#define WE_PI 3.14159265358979323846

/* What every instance keeps of its host. */
typedef struct {
    const edl_host_t *host;
    void *ctx;
} we_host;

static inline double we_min(double a, double b) { return a < b ? a : b; }
static inline double we_max(double a, double b) { return a > b ? a : b; }
static inline double we_clamp(double x, double lo, double hi) { return we_min(hi, we_max(lo, x)); }

/* A flow of W [kg/s] at specific enthalpy h [J/kg] carrying the mass
 * fractions X (FLOW-port sign: W > 0 leaves the node). */
static inline void we_flow_set(edl_gas_flow *f, double W, double h, const double *X) {
    f->W = W;
    f->H = W * h;
    for (int i = 0; i < EDL_NSPECIES; i++) f->WX[i] = W * X[i];
}

/* Mass fractions of the WE2011 world: oxygen X_O, nitrogen the rest. */
static inline void we_X_oxygen(double X_O, double *X) {
    for (int i = 0; i < EDL_NSPECIES; i++) X[i] = 0.0;
    X[EDL_SP_O2] = X_O;
    X[EDL_SP_N2] = 1.0 - X_O;
}

/* An input that must be connected: NaN is a wiring error. */
static inline int we_input_missing(const we_host *h, double u, const char *name) {
    if (!isnan(u)) return 0;
    h->host->log(h->ctx, EDL_LOG_ERROR, "input '%s' is NaN (not connected?)", name);
    return 1;
}

#endif

/* combustion — complete combustion of a CH_y fuel:
 *   CH_y + (1 + y/4) O2 -> CO2 + (y/2) H2O
 * as mass ratios per kg of fuel, and the fuel's specific enthalpy on the
 * medium's absolute (formation-inclusive) scale. */
#ifndef EDL_COMBUSTION_H
#define EDL_COMBUSTION_H
#include "edl/plugin.h"

/* Molar masses [kg/kmol], those of data/thermo/nasa7.csv (so that the
 * species mass balance closes exactly: co2 + h2o - o2 = 1). */
#define M_C 12.011
#define M_H 1.008
#define M_O 15.999
#define M_N 14.007
extern const double comb_molar_mass[EDL_NMAIN]; /* N2, O2, CO2, H2O, Ar */

typedef struct {
    double M_fuel;        /* kg/kmol of CH_y */
    double o2, co2, h2o;  /* kg O2 consumed, kg CO2 and H2O formed per kg fuel */
    double h_fuel;        /* J/kg at 298.15 K, so that the lower heating value is q_HV */
} fuel_data;

/* h_fuel = q_HV + co2 h_CO2(T0) + h2o h_H2O(T0) - o2 h_O2(T0), T0 = 298.15 K,
 * with the medium's pure-species enthalpies (water as vapour: q_HV is the
 * lower heating value).  The fuel enters at T0 (its sensible enthalpy and
 * evaporation are neglected). */
void fuel_data_init(fuel_data *f, double y_HC, double q_HV, const edl_host_t *host,
                    void *host_ctx);

/* Mole fraction of main species sp in X (mass fractions; traces ignored). */
double comb_mole_fraction(const double *X, int sp);

/* O2 mass fraction of the dry air of the media presets (edl_preset_air). */
double comb_air_O2_mass_fraction(void);
#endif

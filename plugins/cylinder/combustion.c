/* combustion — stoichiometry and fuel enthalpy (see combustion.h). */
#include "combustion.h"

const double comb_molar_mass[EDL_NMAIN] = {2 * M_N, 2 * M_O, M_C + 2 * M_O, 2 * M_H + M_O, 39.95};

static double pure_h(const edl_host_t *host, void *ctx, int sp, double T) {
    double X[EDL_NSPECIES] = {0};
    edl_gas_props g;
    X[sp] = 1.0;
    host->gas_props(ctx, T, X, &g);
    return g.h;
}

void fuel_data_init(fuel_data *f, double y, double q_HV, const edl_host_t *host, void *ctx) {
    const double T0 = 298.15;
    f->M_fuel = M_C + y * M_H;
    f->o2 = (1.0 + 0.25 * y) * comb_molar_mass[EDL_SP_O2] / f->M_fuel;
    f->co2 = comb_molar_mass[EDL_SP_CO2] / f->M_fuel;
    f->h2o = 0.5 * y * comb_molar_mass[EDL_SP_H2O] / f->M_fuel;
    f->h_fuel = q_HV + f->co2 * pure_h(host, ctx, EDL_SP_CO2, T0) +
                f->h2o * pure_h(host, ctx, EDL_SP_H2O, T0) -
                f->o2 * pure_h(host, ctx, EDL_SP_O2, T0);
}

double comb_mole_fraction(const double *X, int sp) {
    double n = 0.0;
    for (int i = 0; i < EDL_NMAIN; i++) n += X[i] / comb_molar_mass[i];
    return n > 0.0 ? X[sp] / comb_molar_mass[sp] / n : 0.0;
}

double comb_air_O2_mass_fraction(void) {
    /* dry air by mole, as edl_preset_air: N2 .7808, O2 .2095, Ar .0093, CO2 .0004 */
    double m = 0.7808 * comb_molar_mass[EDL_SP_N2] + 0.2095 * comb_molar_mass[EDL_SP_O2] +
               0.0093 * comb_molar_mass[EDL_SP_AR] + 0.0004 * comb_molar_mass[EDL_SP_CO2];
    return 0.2095 * comb_molar_mass[EDL_SP_O2] / m;
}

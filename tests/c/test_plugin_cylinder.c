/* Unit test of plugins/cylinder (edl.cylinder.mean_value) through the
 * harness.  Checks at hand-computed points (map grid points): the charge
 * flow from the volumetric efficiency, the fuel flow, the Willans torque
 * with friction and pumping, P_e; the element balance (C, H, O, N, Ar)
 * between charge + fuel and exhaust, lean and rich (lambda < 1: no O2 left,
 * unburnt fuel as HC); the energy balance closing with Q_block, with the
 * fuel enthalpy derived here from q_HV and NASA formation enthalpies; the
 * map and energy-balance exhaust temperature modes; crank and block ports;
 * standstill; refusal of a Willans map above 1. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

#define PI 3.14159265358979323846
static edl_log tlog = {edl_log_stderr, NULL, 0};
static const char *dir = "tests/data/cylinder";
static const double V_d = 0.01274, n_cyl = 6.0, q_HV = 42.9e6, y_HC = 1.8;

typedef struct {
    edl_harness *h;
    edl_gas_state *im, *em;
    edl_gas_flow *fi, *fe;
    double *w, *tau, *Q;
    int crank, block;
} rig;

static double Y(const rig *r, const char *s) {
    int i = edl_harness_output(r->h, s);
    CHECK(i >= 0, "output %s", s);
    return i >= 0 ? edl_harness_y(r->h)[i] : NAN;
}
static void U(rig *r, const char *s, double v) { edl_harness_u(r->h)[edl_harness_input(r->h, s)] = v; }

static int rig_make(rig *r, const edl_component_desc *d, const edl_medium *m, const char *T_mode,
                    const char *e_map) {
    r->h = edl_harness_create(d, m, &tlog);
    if (!r->h) return -1;
    edl_harness_set_param(r->h, "V_d", V_d);
    edl_harness_set_param(r->h, "n_cyl", n_cyl);
    edl_harness_set_param(r->h, "q_HV", q_HV);
    edl_harness_set_param(r->h, "y_HC", y_HC);
    edl_harness_set_param(r->h, "x_heat", 0.25);
    edl_harness_set_string(r->h, "map_lambda_v", "lambda_v.csv", dir);
    edl_harness_set_string(r->h, "map_e", e_map, dir);
    edl_harness_set_string(r->h, "map_p_me0f", "p_me0f.csv", dir);
    edl_harness_set_string(r->h, "map_T_exh", "T_exh.csv", dir);
    edl_harness_set_string(r->h, "T_exh_model", T_mode, NULL);
    if (edl_harness_setup(r->h) != EDL_OK) return -1;
    r->im = edl_harness_port_state(r->h, edl_harness_port(r->h, "intake"));
    r->em = edl_harness_port_state(r->h, edl_harness_port(r->h, "exhaust"));
    r->fi = edl_harness_port_flow(r->h, edl_harness_port(r->h, "intake"));
    r->fe = edl_harness_port_flow(r->h, edl_harness_port(r->h, "exhaust"));
    r->crank = edl_harness_port(r->h, "crank");
    r->block = edl_harness_port(r->h, "block");
    r->w = &((edl_shaft_state *)edl_harness_port_state(r->h, r->crank))->w;
    r->tau = &((edl_shaft_flow *)edl_harness_port_flow(r->h, r->crank))->tau;
    r->Q = &((edl_heat_flow *)edl_harness_port_flow(r->h, r->block))->Q;
    return 0;
}

/* Element moles [kmol/s] in species mass flows WX (HC counted as CH_y, NOx
 * as NO2, soot as C) plus a fuel flow W_fuel of CH_y. */
enum { EL_C, EL_H, EL_O, EL_N, EL_AR, NEL };
static void elements(const edl_species_data *sd, const double *WX, double W_fuel, double *el) {
    static const char *names[EDL_NMAIN] = {"N2", "O2", "CO2", "H2O", "Ar"};
    static const double comp[EDL_NMAIN][NEL] = {
        {0, 0, 0, 2, 0}, {0, 0, 2, 0, 0}, {1, 0, 2, 0, 0}, {0, 2, 1, 0, 0}, {0, 0, 0, 0, 1}};
    const double M_CHy = 12.011 + y_HC * 1.008;
    for (int e = 0; e < NEL; e++) el[e] = 0.0;
    for (int i = 0; i < EDL_NMAIN; i++) {
        double n = WX[i] / edl_species_molar_mass(sd, edl_species_index(sd, names[i]));
        for (int e = 0; e < NEL; e++) el[e] += comp[i][e] * n;
    }
    double n_no2 = WX[EDL_SP_NOX] / edl_species_molar_mass(sd, edl_species_index(sd, "NO2"));
    el[EL_N] += n_no2;
    el[EL_O] += 2 * n_no2;
    el[EL_C] += WX[EDL_SP_SOOT] / 12.011;
    double n_co = WX[EDL_SP_CO] / edl_species_molar_mass(sd, edl_species_index(sd, "CO"));
    el[EL_C] += n_co;
    el[EL_O] += n_co;
    double n_f = (WX[EDL_SP_HC] + W_fuel) / M_CHy;
    el[EL_C] += n_f;
    el[EL_H] += y_HC * n_f;
}

static void check_elements(const rig *r, const edl_species_data *sd) {
    double in[NEL], out[NEL], WXo[EDL_NSPECIES], sum = 0.0;
    for (int i = 0; i < EDL_NSPECIES; i++) {
        WXo[i] = -r->fe->WX[i];
        sum += WXo[i];
    }
    elements(sd, r->fi->WX, Y(r, "W_f"), in);
    elements(sd, WXo, 0.0, out);
    for (int e = 0; e < NEL; e++) CHECK_REL(out[e], in[e], 1e-12, 1e-12);
    CHECK_REL(sum, -r->fe->W, 1e-14, 1e-9);
    CHECK_REL(-r->fe->W, r->fi->W + Y(r, "W_f"), 1e-14, 1e-9);
}

/* h_fuel with LHV q_HV: q_HV = h_f + o2 h_O2 - co2 h_CO2 - h2o h_H2O at 298.15 K. */
static double fuel_enthalpy(const edl_species_data *sd) {
    const double M_CHy = 12.011 + y_HC * 1.008, T0 = 298.15;
    int iO2 = edl_species_index(sd, "O2"), iCO2 = edl_species_index(sd, "CO2"),
        iH2O = edl_species_index(sd, "H2O");
    double o2 = (1 + y_HC / 4) * edl_species_molar_mass(sd, iO2) / M_CHy;
    double co2 = edl_species_molar_mass(sd, iCO2) / M_CHy;
    double h2o = y_HC / 2 * edl_species_molar_mass(sd, iH2O) / M_CHy;
    return q_HV + co2 * edl_species_h(sd, iCO2, T0) + h2o * edl_species_h(sd, iH2O, T0) -
           o2 * edl_species_h(sd, iO2, T0);
}

/* Energy: H_in + W_b h_fuel + W_unburnt h_exh = H_exh + P_e + Q_block. */
static void check_energy(const rig *r, double h_fuel) {
    double W_f = Y(r, "W_f"), W_unb = Y(r, "W_unburnt"), W_eo = -r->fe->W;
    double h_exh = r->fe->H / r->fe->W;
    double in = r->fi->H + (W_f - W_unb) * h_fuel + W_unb * h_exh;
    double out = W_eo * h_exh + Y(r, "P_e") + Y(r, "Q_block");
    CHECK_REL(out, in, 1e-12, fabs(W_f * q_HV) + 1.0);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(reg && edl_registry_load_file(reg, "build/plugins/cylinder.so") == 0, "load");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    const edl_component_desc *d = reg ? edl_registry_find(reg, "edl.cylinder.mean_value") : NULL;
    CHECK(m && d, "medium and descriptor");
    if (!m || !d) return check_done();
    const double h_fuel = fuel_enthalpy(sd);
    printf("fuel CH_%.1f: h_fuel = %.4g J/kg for q_HV = %.4g J/kg\n", y_HC, h_fuel, q_HV);

    double X_air[EDL_NSPECIES];
    edl_preset_air(X_air);

    rig r;
    CHECK(rig_make(&r, d, m, "map", "e.csv") == 0, "setup");

    /* 1. Hand point (grid of every map): p_im 2e5 Pa, n_e 1500 rpm, fuel
     * such that p_mphi = 2e6 Pa; speed from the input, crank open. */
    const double p_im = 2.0e5, T_im = 320.0, p_em = 2.3e5, n = 1500.0;
    const double u_delta = 2.0e6 * V_d / (q_HV * 1e-6 * n_cyl); /* 98.99 mg */
    edl_harness_port_connect(r.h, r.crank, 0);
    edl_gas_state_set(m, r.im, p_im, T_im, X_air);
    edl_gas_state_set(m, r.em, p_em, 800.0, X_air);
    U(&r, "u_delta", u_delta);
    U(&r, "n_e", n);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
    {
        double rho = p_im / (edl_medium_R(m, X_air) * T_im);
        double W_ei = rho * 0.93 * V_d * n / 120.0;
        double W_f = 1e-6 * u_delta * n * n_cyl / 120.0;
        double p_me = 0.48 * 2.0e6 - 130000.0 - (p_em - p_im);
        double M_e = p_me * V_d / (4 * PI);
        CHECK_REL(Y(&r, "W_ei"), W_ei, 1e-13, 1e-6);
        CHECK_REL(r.fi->W, W_ei, 1e-13, 1e-6);
        CHECK_REL(Y(&r, "W_f"), W_f, 1e-13, 1e-9);
        CHECK_REL(Y(&r, "p_mphi"), 2.0e6, 1e-13, 1.0);
        CHECK_REL(Y(&r, "p_me"), p_me, 1e-12, 1.0);
        CHECK_REL(Y(&r, "M_e"), M_e, 1e-12, 1.0);
        CHECK_REL(Y(&r, "P_e"), M_e * n * PI / 30.0, 1e-12, 1.0);
        /* M_e = (0.96e6 - 1.3e5 - 3e4) 0.01274 / 4 pi = 811.1 N m */
        CHECK(fabs(M_e - 811.1) < 0.1, "M_e %g", M_e);
        double o2 = (1 + y_HC / 4) * 31.998 / (12.011 + y_HC * 1.008);
        CHECK_REL(Y(&r, "lambda"), W_ei * X_air[EDL_SP_O2] / (W_f * o2), 1e-12, 1.0);
        CHECK_REL(Y(&r, "lambda_inv") * Y(&r, "lambda"), 1.0, 1e-14, 1.0);
        /* T_exh map row n 1500: 600 K at 50 mg, 770 K at 100 mg */
        double T_e = 600.0 + 170.0 * (u_delta - 50.0) / 50.0;
        CHECK_REL(Y(&r, "T_e"), T_e, 1e-13, 1.0);
        double X_exh[EDL_NSPECIES];
        for (int i = 0; i < EDL_NSPECIES; i++) X_exh[i] = r.fe->WX[i] / r.fe->W;
        CHECK_REL(r.fe->H / r.fe->W, edl_medium_h(m, T_e, X_exh), 1e-12, 1e5);
        CHECK_REL(Y(&r, "x_CO2_im"), 0.0004, 1e-9, 1.0);
        CHECK(Y(&r, "W_unburnt") == 0.0, "lean: all fuel burns");
        check_elements(&r, sd);
        check_energy(&r, h_fuel);
        printf("hand point: W_ei %.4f kg/s, W_f %.5f kg/s, M_e %.2f N m, lambda %.3f, "
               "Q_block %.0f W (%.1f %% of fuel heat)\n", W_ei, W_f, M_e, Y(&r, "lambda"),
               Y(&r, "Q_block"), 100 * Y(&r, "Q_block") / (W_f * q_HV));
    }

    /* 2. Crank and block connected: speed from the shaft, M_e on it, heat. */
    edl_harness_port_connect(r.h, r.crank, 1);
    *r.w = 1000.0 * PI / 30.0;
    U(&r, "n_e", NAN);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
    CHECK_REL(Y(&r, "n_e_used"), 1000.0, 1e-14, 1.0);
    CHECK(*r.tau == -Y(&r, "M_e"), "crank torque %g", *r.tau);
    CHECK(*r.Q == -Y(&r, "Q_block"), "block heat %g", *r.Q);
    CHECK_REL(*r.tau * *r.w, -Y(&r, "P_e"), 1e-14, 1.0);
    /* energy of the written flows: H_i + H_e + tau w + Q + W_f h_fuel = 0 */
    CHECK_REL(r.fi->H + r.fe->H + *r.tau * *r.w + *r.Q + Y(&r, "W_f") * h_fuel, 0.0, 1e-12,
              Y(&r, "W_f") * q_HV);
    check_elements(&r, sd);

    /* 3. Rich: heavy EGR in the charge (exhaust of lambda 1.2), full fuel.
     * No O2 leaves, the rest of the fuel leaves as HC; elements and energy hold. */
    {
        double X_egr[EDL_NSPECIES];
        edl_preset_exhaust(1.2, y_HC, X_egr);
        X_egr[EDL_SP_NOX] = 1e-4;
        X_egr[EDL_SP_N2] -= 1e-4;
        edl_gas_state_set(m, r.im, 1.2e5, 330.0, X_egr);
        U(&r, "u_delta", 250.0);
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(Y(&r, "lambda") < 1.0, "rich: lambda %g", Y(&r, "lambda"));
        CHECK(r.fe->WX[EDL_SP_O2] == 0.0, "no O2 left %g", r.fe->WX[EDL_SP_O2]);
        CHECK_REL(Y(&r, "W_unburnt"), Y(&r, "W_f") * (1.0 - Y(&r, "lambda")), 1e-12, 1e-9);
        CHECK_REL(-r.fe->WX[EDL_SP_HC], Y(&r, "W_unburnt"), 1e-14, 1e-12);
        CHECK(Y(&r, "x_CO2_im") > 0.01, "EGR CO2 %g", Y(&r, "x_CO2_im"));
        check_elements(&r, sd);
        check_energy(&r, h_fuel);
    }
    edl_harness_free(r.h);

    /* 4. Energy-balance mode: Q_block = x_heat W_f q_HV (lean), T_e from the
     * balance; a plausible diesel exhaust temperature at the hand point. */
    CHECK(rig_make(&r, d, m, "energy_balance", "e.csv") == 0, "setup energy_balance");
    edl_harness_port_connect(r.h, r.crank, 0);
    edl_gas_state_set(m, r.im, p_im, T_im, X_air);
    edl_gas_state_set(m, r.em, p_em, 800.0, X_air);
    U(&r, "u_delta", u_delta);
    U(&r, "n_e", n);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
    CHECK_REL(Y(&r, "Q_block"), 0.25 * Y(&r, "W_f") * q_HV, 1e-9, 1.0);
    check_energy(&r, h_fuel);
    check_elements(&r, sd);
    {
        double X_exh[EDL_NSPECIES];
        for (int i = 0; i < EDL_NSPECIES; i++) X_exh[i] = r.fe->WX[i] / r.fe->W;
        CHECK_REL(edl_medium_h(m, Y(&r, "T_e"), X_exh), r.fe->H / r.fe->W, 1e-10, 1e5);
        /* Hand estimate: T_e ~ T_im + (W_f q_HV - P_e - Q_block) / (W_eo cp),
         * cp of the exhaust at ~480 K: within 15 K of the enthalpy result. */
        double cp = edl_medium_cp(m, 480.0, X_exh);
        double T_hand = T_im + (Y(&r, "W_f") * q_HV * 0.75 - Y(&r, "P_e")) / (Y(&r, "W_eo") * cp);
        CHECK(fabs(Y(&r, "T_e") - T_hand) < 15.0, "T_e %g, hand %g", Y(&r, "T_e"), T_hand);
        printf("energy-balance mode: T_e %.1f K (hand estimate %.1f K)\n", Y(&r, "T_e"), T_hand);
    }
    /* Standstill: no flows, no heat, finite exhaust temperature. */
    U(&r, "n_e", 0.0);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval n=0");
    CHECK(r.fi->W == 0.0 && r.fe->W == 0.0 && Y(&r, "Q_block") == 0.0, "standstill");
    CHECK(isfinite(Y(&r, "T_e")) && Y(&r, "T_e") > 600.0, "T_e at standstill %g", Y(&r, "T_e"));
    /* Motoring: no fuel, no combustion products added, the charge passes. */
    U(&r, "n_e", n);
    U(&r, "u_delta", 0.0);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval motoring");
    CHECK(Y(&r, "lambda_inv") == 0.0 && Y(&r, "W_f") == 0.0, "motoring");
    CHECK_REL(-r.fe->WX[EDL_SP_O2], r.fi->WX[EDL_SP_O2], 1e-15, 1e-12);
    CHECK(Y(&r, "M_e") < 0.0, "motoring torque negative %g", Y(&r, "M_e"));
    check_energy(&r, h_fuel);
    edl_harness_free(r.h);

    /* 5. A Willans map above 1 is refused. */
    tlog.fn = NULL;
    CHECK(rig_make(&r, d, m, "map", "e_bad.csv") != 0, "e > 1 refused");
    edl_harness_free(r.h);
    CHECK(rig_make(&r, d, m, "polytropic", "e.csv") != 0, "unknown T_exh_model refused");
    edl_harness_free(r.h);
    tlog.fn = edl_log_stderr;

    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

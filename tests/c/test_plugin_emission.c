/* Unit test of plugins/emission: edl.emission.regression computes phi' theta
 * exactly at hand points (regressor built here with pow()), converts ppm and
 * mg/m3 to mass flows with the exhaust's molar mass and density, and injects
 * them at zero net mass and enthalpy; edl.emission.constant_ei gives
 * W = EI W_f and the matching concentrations; the two share their interface
 * (ports, inputs, outputs) so a model file can swap them. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

static edl_log tlog = {edl_log_stderr, NULL, 0};
static const char *sig[6] = {"u_delta", "phi_inj", "theta_needle", "x_CO2_im", "lambda_inv", "n_e"};

static double Y(edl_harness *h, const char *s) {
    int i = edl_harness_output(h, s);
    CHECK(i >= 0, "output %s", s);
    return i >= 0 ? edl_harness_y(h)[i] : NAN;
}
static void U(edl_harness *h, const char *s, double v) {
    int i = edl_harness_input(h, s);
    CHECK(i >= 0, "input %s", s);
    if (i >= 0) edl_harness_u(h)[i] = v;
}

/* Molar mass of the exhaust mixture (main species) from the species data. */
static double M_mix(const edl_species_data *sd, const double *X) {
    static const char *names[EDL_NMAIN] = {"N2", "O2", "CO2", "H2O", "Ar"};
    double n = 0.0, m = 0.0;
    for (int i = 0; i < EDL_NMAIN; i++) {
        n += X[i] / edl_species_molar_mass(sd, edl_species_index(sd, names[i]));
        m += X[i];
    }
    return m / n;
}

static void check_injection(const edl_gas_flow *f, double W_NOx, double W_soot) {
    double sum = 0.0;
    for (int i = 0; i < EDL_NSPECIES; i++) sum += f->WX[i];
    CHECK(f->W == 0.0 && f->H == 0.0, "W %g H %g", f->W, f->H);
    CHECK(fabs(sum) <= 1e-15 * (W_NOx + W_soot + 1e-30), "species sum %g", sum);
    CHECK_REL(-f->WX[EDL_SP_NOX], W_NOx, 1e-15, 1e-30);
    CHECK_REL(-f->WX[EDL_SP_SOOT], W_soot, 1e-15, 1e-30);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(reg && edl_registry_load_file(reg, "build/plugins/emission.so") == 0, "load");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    const edl_component_desc *dr = reg ? edl_registry_find(reg, "edl.emission.regression") : NULL;
    const edl_component_desc *dc = reg ? edl_registry_find(reg, "edl.emission.constant_ei") : NULL;
    CHECK(m && dr && dc, "medium and descriptors");
    if (!m || !dr || !dc) return check_done();

    const double M_NO2 = edl_species_molar_mass(sd, edl_species_index(sd, "NO2"));
    double X[EDL_NSPECIES];
    edl_preset_exhaust(1.8, 1.8, X);
    const double p = 1.6e5, T = 850.0, W_exh = 0.3;
    const double M_exh = M_mix(sd, X), rho = p * M_exh / (EDL_R_UNIVERSAL * T);

    /* 1. Regression at hand points with known theta. */
    /* Coefficients scaled by typical signal magnitudes so that every term
     * contributes (NOx some 100 ppm, soot a few mg/m3), of both signs. */
    const double ref[6] = {100.0, 5.0, 10.0, 0.05, 0.5, 1500.0};
    double thN[19] = {300.0}, thS[19] = {5.0};
    for (int i = 0; i < 6; i++)
        for (int pw = 1; pw <= 3; pw++) {
            int k = 1 + 3 * i + pw - 1;
            thN[k] = ((k % 2) ? 40.0 : -25.0) * (1.0 + 0.1 * k) / pow(ref[i], pw);
            thS[k] = ((k % 3) ? 0.6 : -0.4) * (1.0 + 0.05 * k) / pow(ref[i], pw);
        }
    edl_harness *h = edl_harness_create(dr, m, &tlog);
    char name[32];
    for (int k = 0; k < 19; k++) {
        snprintf(name, sizeof name, "theta_NOx_%d", k);
        CHECK(edl_harness_set_param(h, name, thN[k]) == 0, "%s", name);
        snprintf(name, sizeof name, "theta_soot_%d", k);
        CHECK(edl_harness_set_param(h, name, thS[k]) == 0, "%s", name);
    }
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    edl_gas_state *g = edl_harness_port_state(h, edl_harness_port(h, "exhaust"));
    edl_gas_flow *f = edl_harness_port_flow(h, edl_harness_port(h, "exhaust"));
    edl_gas_state_set(m, g, p, T, X);
    const double pts[3][6] = {{110.0, -2.0, 12.0, 0.03, 0.55, 1500.0},
                              {40.0, 3.5, 8.0, 0.0, 0.25, 900.0},
                              {200.0, 0.0, 20.0, 0.06, 0.8, 1900.0}};
    for (int q = 0; q < 3; q++) {
        double yN = thN[0], yS = thS[0], scale = fabs(thN[0]);
        for (int i = 0; i < 6; i++) {
            U(h, sig[i], pts[q][i]);
            for (int pw = 1; pw <= 3; pw++) {
                yN += thN[1 + 3 * i + pw - 1] * pow(pts[q][i], pw);
                yS += thS[1 + 3 * i + pw - 1] * pow(pts[q][i], pw);
                scale += fabs(thN[1 + 3 * i + pw - 1] * pow(pts[q][i], pw));
            }
        }
        U(h, "W_exh", W_exh);
        CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(h, "NOx_ppm"), yN, 1e-14, scale);
        CHECK_REL(Y(h, "soot_mg_m3"), yS, 1e-13, 1e-9);
        double W_NOx = yN > 0 ? 1e-6 * yN * W_exh / M_exh * M_NO2 : 0.0;
        double W_soot = yS > 0 ? 1e-6 * yS * W_exh / rho : 0.0;
        CHECK_REL(Y(h, "W_NOx"), W_NOx, 1e-12, 1e-30);
        CHECK_REL(Y(h, "W_soot"), W_soot, 1e-12, 1e-30);
        check_injection(f, Y(h, "W_NOx"), Y(h, "W_soot"));
        printf("point %d: NOx %.6g ppm, soot %.6g mg/m3\n", q, yN, yS);
    }
    /* A single coefficient: theta_NOx_17 n_e^2 alone. */
    edl_harness_free(h);
    h = edl_harness_create(dr, m, &tlog);
    edl_harness_set_param(h, "theta_NOx_17", 2e-4);
    edl_harness_set_param(h, "theta_soot_5", 0.5); /* phi_inj^2 */
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    g = edl_harness_port_state(h, edl_harness_port(h, "exhaust"));
    f = edl_harness_port_flow(h, edl_harness_port(h, "exhaust"));
    edl_gas_state_set(m, g, p, T, X);
    U(h, "n_e", 1500.0);
    U(h, "phi_inj", -3.0);
    U(h, "W_exh", W_exh);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK_REL(Y(h, "NOx_ppm"), 450.0, 1e-14, 1.0);
    CHECK_REL(Y(h, "soot_mg_m3"), 4.5, 1e-14, 1.0);
    /* 450 ppm of NO2 in 0.3 kg/s of exhaust (M ~ 28.9): ~2.15e-4 kg/s */
    CHECK_REL(Y(h, "W_NOx"), 450e-6 * W_exh / M_exh * M_NO2, 1e-12, 1e-30);
    CHECK(fabs(Y(h, "W_NOx") - 2.15e-4) < 0.05e-4, "W_NOx %g", Y(h, "W_NOx"));
    check_injection(f, Y(h, "W_NOx"), Y(h, "W_soot"));
    edl_harness_free(h);
    /* A negative regression value is reported, but injects nothing. */
    h = edl_harness_create(dr, m, &tlog);
    edl_harness_set_param(h, "theta_NOx_0", -100.0);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    edl_gas_state_set(m, edl_harness_port_state(h, 0), p, T, X);
    U(h, "W_exh", W_exh);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK(Y(h, "NOx_ppm") == -100.0 && Y(h, "W_NOx") == 0.0, "negative NOx %g %g",
          Y(h, "NOx_ppm"), Y(h, "W_NOx"));
    check_injection(edl_harness_port_flow(h, 0), 0.0, 0.0);
    edl_harness_free(h);

    /* 2. Constant emission indices. */
    h = edl_harness_create(dc, m, &tlog);
    edl_harness_set_param(h, "EI_NOx", 25.0);
    edl_harness_set_param(h, "EI_soot", 0.8);
    edl_harness_set_param(h, "n_cyl", 6.0);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    g = edl_harness_port_state(h, edl_harness_port(h, "exhaust"));
    f = edl_harness_port_flow(h, edl_harness_port(h, "exhaust"));
    edl_gas_state_set(m, g, p, T, X);
    U(h, "u_delta", 110.0);
    U(h, "n_e", 1500.0);
    U(h, "W_exh", W_exh);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    {
        double W_f = 1e-6 * 110.0 * 1500.0 * 6.0 / 120.0;
        CHECK_REL(Y(h, "W_NOx"), 25e-3 * W_f, 1e-14, 1e-30);
        CHECK_REL(Y(h, "W_soot"), 0.8e-3 * W_f, 1e-14, 1e-30);
        CHECK_REL(Y(h, "NOx_ppm"), 1e6 * (25e-3 * W_f / M_NO2) / (W_exh / M_exh), 1e-12, 1.0);
        CHECK_REL(Y(h, "soot_mg_m3"), 1e6 * 0.8e-3 * W_f / (W_exh / rho), 1e-12, 1.0);
        check_injection(f, Y(h, "W_NOx"), Y(h, "W_soot"));
    }
    U(h, "W_exh", 0.0); /* no exhaust flow: no concentration, but finite */
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK(Y(h, "NOx_ppm") == 0.0 && Y(h, "soot_mg_m3") == 0.0, "no exhaust flow");
    edl_harness_free(h);

    /* 3. Swappable: same ports, inputs and outputs. */
    CHECK(dr->nports == dc->nports && dr->ninputs == dc->ninputs && dr->noutputs == dc->noutputs,
          "interface sizes");
    for (uint32_t i = 0; i < dr->nports && i < dc->nports; i++)
        CHECK(strcmp(dr->ports[i].symbol, dc->ports[i].symbol) == 0, "port %u", i);
    for (uint32_t i = 0; i < dr->ninputs && i < dc->ninputs; i++)
        CHECK(strcmp(dr->inputs[i].symbol, dc->inputs[i].symbol) == 0 &&
              strcmp(dr->inputs[i].unit, dc->inputs[i].unit) == 0, "input %u", i);
    for (uint32_t i = 0; i < dr->noutputs && i < dc->noutputs; i++)
        CHECK(strcmp(dr->outputs[i].symbol, dc->outputs[i].symbol) == 0, "output %u", i);

    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

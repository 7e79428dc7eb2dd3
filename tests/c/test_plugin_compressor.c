/* Unit test of plugins/compressor (edl.compressor.map) through the harness.
 * Checks: maps read exactly at grid points (flow with its pressure/temperature
 * correction, efficiency), bilinear between them; the efficiency definition
 * against an isentropic end state solved here independently (bisection on
 * the medium's entropy); energy, mass and species balance of the written
 * flows with the shaft power; reverse flow from the map's linear
 * extrapolation; map_status; refusal of an efficiency map above 1. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

#define PI 3.14159265358979323846
static edl_log tlog = {edl_log_stderr, NULL, 0};

/* Test maps (tests/data/compressor/W_corr.csv, eta_is.csv). */
static const double n_ax[4] = {0, 50000, 100000, 150000};
static const double pi_ax[5] = {1.0, 1.5, 2.0, 2.5, 3.0};
static const double a_W[4] = {0.05, 0.15, 0.30, 0.45}, b_W[4] = {0.10, 0.08, 0.10, 0.10};
static const double eta_tab[4][5] = {{0.50, 0.50, 0.50, 0.50, 0.50},
                                     {0.70, 0.74, 0.72, 0.68, 0.62},
                                     {0.66, 0.72, 0.78, 0.76, 0.70},
                                     {0.60, 0.68, 0.74, 0.79, 0.77}};
static double W_tab(int i, double PI_c) { return a_W[i] - b_W[i] * (PI_c - 1.0); }

/* T with s(T, p2) = s(T1, p1), by bisection (independent of the plugin). */
static double T_isentropic(const edl_medium *m, double T1, double p1, double p2, const double *X) {
    double s1 = edl_medium_s(m, T1, p1, X), lo = 0.3 * T1, hi = 3.0 * T1;
    for (int k = 0; k < 200; k++) {
        double mid = 0.5 * (lo + hi);
        if (edl_medium_s(m, mid, p2, X) > s1) hi = mid; else lo = mid;
    }
    return 0.5 * (lo + hi);
}

typedef struct {
    edl_harness *h;
    edl_gas_state *in, *out;
    edl_gas_flow *fin, *fout;
    double *w, *tau;
} rig;

static double Y(const rig *r, const char *s) {
    int i = edl_harness_output(r->h, s);
    CHECK(i >= 0, "output %s", s);
    return i >= 0 ? edl_harness_y(r->h)[i] : NAN;
}

static int rig_make(rig *r, const edl_component_desc *d, const edl_medium *m, const char *eta) {
    r->h = edl_harness_create(d, m, &tlog);
    if (!r->h) return -1;
    edl_harness_set_string(r->h, "map_W", "W_corr.csv", "tests/data/compressor");
    edl_harness_set_string(r->h, "map_eta", eta, "tests/data/compressor");
    edl_harness_set_param(r->h, "T_ref", 298.15);
    edl_harness_set_param(r->h, "p_ref", 101325.0);
    if (edl_harness_setup(r->h) != EDL_OK) return -1;
    r->in = edl_harness_port_state(r->h, edl_harness_port(r->h, "in"));
    r->out = edl_harness_port_state(r->h, edl_harness_port(r->h, "out"));
    r->fin = edl_harness_port_flow(r->h, edl_harness_port(r->h, "in"));
    r->fout = edl_harness_port_flow(r->h, edl_harness_port(r->h, "out"));
    r->w = &((edl_shaft_state *)edl_harness_port_state(r->h, edl_harness_port(r->h, "flange")))->w;
    r->tau = &((edl_shaft_flow *)edl_harness_port_flow(r->h, edl_harness_port(r->h, "flange")))->tau;
    return 0;
}

/* Conservation of the written flows: mass, species, energy with the shaft. */
static void check_balances(const rig *r) {
    CHECK(r->fin->W + r->fout->W == 0.0, "mass %g %g", r->fin->W, r->fout->W);
    for (int i = 0; i < EDL_NSPECIES; i++)
        CHECK_REL(r->fin->WX[i] + r->fout->WX[i], 0.0, 1e-15, 1e-12);
    double P_shaft = *r->tau * *r->w; /* power into the component */
    CHECK_REL(r->fin->H + r->fout->H + P_shaft, 0.0, 1e-12, fabs(P_shaft));
    CHECK_REL(P_shaft, Y(r, "P_c"), 1e-13, 1.0);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(reg && edl_registry_load_file(reg, "build/plugins/compressor.so") == 0, "load");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    const edl_component_desc *d = reg ? edl_registry_find(reg, "edl.compressor.map") : NULL;
    CHECK(m && d, "medium and descriptor");
    if (!m || !d) return check_done();

    double X[EDL_NSPECIES];
    edl_preset_air(X);
    X[EDL_SP_NOX] = 2e-4; /* a trace, carried through */
    X[EDL_SP_N2] -= 2e-4;

    rig r;
    CHECK(rig_make(&r, d, m, "eta_is.csv") == 0, "setup");

    /* 1. Grid points at T_in = T_ref (n_corr = n). */
    const double T_ref = 298.15, p_ref = 101325.0;
    for (int i = 1; i < 4; i++)
        for (int j = 0; j < 5; j++) {
            double p_in = 0.95e5, T_in = T_ref;
            edl_gas_state_set(m, r.in, p_in, T_in, X);
            edl_gas_state_set(m, r.out, p_in * pi_ax[j], 330.0, X);
            *r.w = n_ax[i] * PI / 30.0;
            CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
            CHECK_REL(Y(&r, "n_corr"), n_ax[i], 1e-14, 1.0);
            CHECK_REL(Y(&r, "W_corr"), W_tab(i, pi_ax[j]), 1e-12, 1e-3);
            CHECK_REL(Y(&r, "W_c"), W_tab(i, pi_ax[j]) * p_in / p_ref, 1e-12, 1e-3);
            CHECK_REL(Y(&r, "eta_c"), eta_tab[i][j], 1e-14, 1.0);
            /* inside the axes; a negative map flow counts as the surge side */
            CHECK(Y(&r, "map_status") == (W_tab(i, pi_ax[j]) < 0.0 ? 1.0 : 0.0), "status %g",
                  Y(&r, "map_status"));
            check_balances(&r);
        }

    /* 2. Efficiency definition, correction at T_in != T_ref, grid point
     * n_corr = 100000 rpm, PI_c = 2.5. */
    {
        double T_in = 320.0, p_in = 1.0e5, p_out = 2.5e5;
        edl_gas_state_set(m, r.in, p_in, T_in, X);
        edl_gas_state_set(m, r.out, p_out, 300.0, X);
        *r.w = 100000.0 * PI / 30.0 / sqrt(T_ref / T_in);
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "n_corr"), 100000.0, 1e-13, 1.0);
        double W = W_tab(2, 2.5) * (p_in / p_ref) * sqrt(T_ref / T_in);
        CHECK_REL(r.fin->W, W, 1e-12, 1e-3);
        double h_in = edl_medium_h(m, T_in, X);
        double h_is = edl_medium_h(m, T_isentropic(m, T_in, p_in, p_out, X), X);
        double h_out = r.fout->H / r.fout->W; /* both negative */
        CHECK_REL(r.fin->H / r.fin->W, h_in, 1e-13, 1e5);
        CHECK_REL((h_is - h_in) / (h_out - h_in), 0.76, 1e-9, 1.0);
        CHECK_REL(edl_medium_h(m, Y(&r, "T_out"), X), h_out, 1e-10, 1e5);
        /* Hand figure: air, PI 2.5 from 320 K: T_is ~ 320*2.5^0.2857 = 415.6 K;
         * T_out ~ 320 + 95.6/0.76 = 445.8 K (cp varies: within 1 K). */
        CHECK(fabs(Y(&r, "T_out") - 445.8) < 1.5, "T_out %g", Y(&r, "T_out"));
        CHECK_REL(r.fout->WX[EDL_SP_NOX], -W * X[EDL_SP_NOX], 1e-12, 1e-12);
        check_balances(&r);
        printf("compressor point: W %.5f kg/s, T_out %.2f K, P_c %.1f W, tau %.4f N m\n",
               r.fin->W, Y(&r, "T_out"), Y(&r, "P_c"), *r.tau);
    }

    /* 3. Bilinear between grid points: the centre of a cell is the mean of
     * its corners (flow linear in PI: exact line value). */
    {
        edl_gas_state_set(m, r.in, 1.0e5, T_ref, X);
        edl_gas_state_set(m, r.out, 1.75e5, 300.0, X);
        *r.w = 75000.0 * PI / 30.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        double eta_mid = 0.25 * (eta_tab[1][1] + eta_tab[1][2] + eta_tab[2][1] + eta_tab[2][2]);
        CHECK_REL(Y(&r, "eta_c"), eta_mid, 1e-13, 1.0);
        CHECK_REL(Y(&r, "W_corr"), 0.5 * (W_tab(1, 1.75) + W_tab(2, 1.75)), 1e-12, 1e-3);
    }

    /* 4. Reverse flow beyond the map (linear extrapolation): n 50000 rpm,
     * PI 3.2 -> W_corr = .15 - .08*2.2 = -0.026 kg/s: surge side. */
    {
        double p_in = 1.0e5, p_out = 3.2e5;
        edl_gas_state_set(m, r.in, p_in, T_ref, X);
        edl_gas_state_set(m, r.out, p_out, 420.0, X);
        *r.w = 50000.0 * PI / 30.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        double W = (0.15 - 0.08 * 2.2) * p_in / p_ref;
        CHECK_REL(r.fin->W, W, 1e-12, 1e-3);
        CHECK(r.fout->W > 0.0, "reverse: drawn from out");
        CHECK_REL(r.fout->H, r.fout->W * r.out->h, 1e-13, 1.0);
        CHECK(Y(&r, "map_status") == 1.0, "surge side %g", Y(&r, "map_status"));
        check_balances(&r);
        /* Continuity through W = 0: PI = 1 + .15/.08 = 2.875 gives zero flow. */
        edl_gas_state_set(m, r.out, p_in * (1.0 + 0.15 / 0.08), 420.0, X);
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(fabs(r.fin->W) < 1e-14 && fabs(r.fin->H) < 1e-6 && fabs(r.fout->H) < 1e-6,
              "zero flow %g %g %g", r.fin->W, r.fin->H, r.fout->H);
    }

    /* 5. map_status on the choke side and off the speed range. */
    {
        edl_gas_state_set(m, r.in, 1.0e5, T_ref, X);
        edl_gas_state_set(m, r.out, 0.9e5, 300.0, X);
        *r.w = 100000.0 * PI / 30.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(Y(&r, "map_status") == 2.0, "choke side %g", Y(&r, "map_status"));
        edl_gas_state_set(m, r.out, 2.0e5, 300.0, X);
        *r.w = 160000.0 * PI / 30.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(Y(&r, "map_status") == 3.0, "speed outside %g", Y(&r, "map_status"));
        /* At standstill the torque stays bounded: P_c / w_min. */
        *r.w = 0.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(*r.tau, Y(&r, "P_c") / 10.0, 1e-13, 1e-9);
    }
    edl_harness_free(r.h);

    /* 6. An efficiency map above 1 is refused at setup. */
    {
        rig bad;
        tlog.fn = NULL; /* the expected error line */
        CHECK(rig_make(&bad, d, m, "eta_bad.csv") != 0, "eta > 1 refused");
        tlog.fn = edl_log_stderr;
        edl_harness_free(bad.h);
    }

    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

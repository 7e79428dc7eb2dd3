/* Unit test of plugins/turbine (edl.turbine.vgt_map) through the harness.
 * Checks: map values exactly at grid points at each vane position (raw grid
 * values read from the test maps), the vane interpolation (halfway between
 * two positions = the mean, clamping outside), the pressure/temperature
 * correction, the efficiency definition against an isentropic end state
 * solved here by bisection on the medium's entropy, the energy balance with
 * the shaft power and the loss eta_m, BSR, reverse flow, and refusals. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"
#include "edl/table.h"

#define PI 3.14159265358979323846
static edl_log tlog = {edl_log_stderr, NULL, 0};
static const char *dir = "tests/data/turbine";
static const double u_pos[3] = {20.0, 50.0, 100.0};
static const char *flow_file[3] = {"flow_u20.csv", "flow_u50.csv", "flow_u100.csv"};
static const char *eta_file[3] = {"eta_u20.csv", "eta_u50.csv", "eta_u100.csv"};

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
    double *w, *tau, *u;
} rig;

static double Y(const rig *r, const char *s) {
    int i = edl_harness_output(r->h, s);
    CHECK(i >= 0, "output %s", s);
    return i >= 0 ? edl_harness_y(r->h)[i] : NAN;
}

/* npos positions from u_pos (first_u overrides u_1 when >= -1). */
static int rig_make(rig *r, const edl_component_desc *d, const edl_medium *m, int npos,
                    double u1, const char *eta1) {
    char name[32];
    r->h = edl_harness_create(d, m, &tlog);
    if (!r->h) return -1;
    for (int k = 0; k < npos; k++) {
        snprintf(name, sizeof name, "u_%d", k + 1);
        edl_harness_set_param(r->h, name, k == 0 ? u1 : u_pos[k]);
        snprintf(name, sizeof name, "map_flow_%d", k + 1);
        edl_harness_set_string(r->h, name, flow_file[k], dir);
        snprintf(name, sizeof name, "map_eta_%d", k + 1);
        edl_harness_set_string(r->h, name, k == 0 ? eta1 : eta_file[k], dir);
    }
    for (int k = npos; k < 2; k++) { /* required strings of absent pairs */
        snprintf(name, sizeof name, "u_%d", k + 1);
        edl_harness_set_param(r->h, name, -1.0);
        snprintf(name, sizeof name, "map_flow_%d", k + 1);
        edl_harness_set_string(r->h, name, "", NULL);
        snprintf(name, sizeof name, "map_eta_%d", k + 1);
        edl_harness_set_string(r->h, name, "", NULL);
    }
    edl_harness_set_param(r->h, "T_ref", 873.15);
    edl_harness_set_param(r->h, "eta_m", 0.9);
    edl_harness_set_param(r->h, "R_t", 0.04);
    if (edl_harness_setup(r->h) != EDL_OK) return -1;
    r->in = edl_harness_port_state(r->h, edl_harness_port(r->h, "in"));
    r->out = edl_harness_port_state(r->h, edl_harness_port(r->h, "out"));
    r->fin = edl_harness_port_flow(r->h, edl_harness_port(r->h, "in"));
    r->fout = edl_harness_port_flow(r->h, edl_harness_port(r->h, "out"));
    r->w = &((edl_shaft_state *)edl_harness_port_state(r->h, edl_harness_port(r->h, "flange")))->w;
    r->tau = &((edl_shaft_flow *)edl_harness_port_flow(r->h, edl_harness_port(r->h, "flange")))->tau;
    r->u = &edl_harness_u(r->h)[edl_harness_input(r->h, "u_vgt")];
    return 0;
}

static void check_balances(const rig *r) {
    CHECK(r->fin->W + r->fout->W == 0.0, "mass");
    for (int i = 0; i < EDL_NSPECIES; i++)
        CHECK_REL(r->fin->WX[i] + r->fout->WX[i], 0.0, 1e-15, 1e-12);
    /* gas enthalpy in = shaft power + loss heat */
    double P_shaft_out = -*r->tau * *r->w;
    CHECK_REL(r->fin->H + r->fout->H, P_shaft_out + Y(r, "Q_loss"), 1e-12,
              fabs(P_shaft_out) + 1.0);
    CHECK_REL(P_shaft_out, Y(r, "P_t"), 1e-13, 1.0);
    CHECK_REL(Y(r, "Q_loss"), Y(r, "P_t") * (1.0 / 0.9 - 1.0), 1e-12, 1e-6);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(reg && edl_registry_load_file(reg, "build/plugins/turbine.so") == 0, "load");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    const edl_component_desc *d = reg ? edl_registry_find(reg, "edl.turbine.vgt_map") : NULL;
    CHECK(m && d, "medium and descriptor");
    if (!m || !d) return check_done();

    /* Raw grid values of the test maps. */
    edl_table *tf[3], *te[3];
    char path[256];
    for (int k = 0; k < 3; k++) {
        snprintf(path, sizeof path, "%s/%s", dir, flow_file[k]);
        tf[k] = edl_table_load(path, &tlog);
        snprintf(path, sizeof path, "%s/%s", dir, eta_file[k]);
        te[k] = edl_table_load(path, &tlog);
        CHECK(tf[k] && te[k], "test maps");
        if (!tf[k] || !te[k]) return check_done();
    }
    const double *PI_ax = edl_table_x(tf[0]), *n_ax = edl_table_y(tf[0]);
    int ny = edl_table_ny(tf[0]);
#define ZF(k, i, j) (edl_table_z(tf[k])[(i) * ny + (j)])
#define ZE(k, i, j) (edl_table_z(te[k])[(i) * ny + (j)])

    double X[EDL_NSPECIES];
    edl_preset_exhaust(1.6, 1.8, X);
    X[EDL_SP_SOOT] = 1e-5;
    X[EDL_SP_N2] -= 1e-5;

    rig r;
    CHECK(rig_make(&r, d, m, 3, u_pos[0], eta_file[0]) == 0, "setup");
    const double T_ref = 873.15, p_ref = 101325.0, p_out = 1.05e5;

    /* 1. Grid points at each vane position, T_in = T_ref. */
    for (int k = 0; k < 3; k++)
        for (int i = 1; i < 4; i++)
            for (int j = 1; j < ny; j++) {
                edl_gas_state_set(m, r.in, p_out * PI_ax[i], T_ref, X);
                edl_gas_state_set(m, r.out, p_out, 700.0, X);
                *r.w = n_ax[j] * PI / 30.0;
                *r.u = u_pos[k];
                CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
                CHECK_REL(Y(&r, "PI_t"), PI_ax[i], 1e-14, 1.0);
                CHECK_REL(Y(&r, "W_corr"), ZF(k, i, j), 1e-13, 1e-3);
                CHECK_REL(Y(&r, "W_t"), ZF(k, i, j) * PI_ax[i] * p_out / p_ref, 1e-13, 1e-3);
                CHECK_REL(Y(&r, "eta_t"), ZE(k, i, j), 1e-14, 1.0);
                check_balances(&r);
            }

    /* 2. Halfway between positions 1 and 2 (35 %): the mean; clamping. */
    {
        int i = 2, j = 2;
        edl_gas_state_set(m, r.in, p_out * PI_ax[i], T_ref, X);
        edl_gas_state_set(m, r.out, p_out, 700.0, X);
        *r.w = n_ax[j] * PI / 30.0;
        *r.u = 0.5 * (u_pos[0] + u_pos[1]);
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "W_corr"), 0.5 * (ZF(0, i, j) + ZF(1, i, j)), 1e-13, 1e-3);
        CHECK_REL(Y(&r, "eta_t"), 0.5 * (ZE(0, i, j) + ZE(1, i, j)), 1e-14, 1.0);
        *r.u = 75.0; /* halfway between 50 and 100 */
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "W_corr"), 0.5 * (ZF(1, i, j) + ZF(2, i, j)), 1e-13, 1e-3);
        CHECK_REL(Y(&r, "eta_t"), 0.5 * (ZE(1, i, j) + ZE(2, i, j)), 1e-14, 1.0);
        *r.u = 5.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "W_corr"), ZF(0, i, j), 1e-13, 1e-3);
        *r.u = 120.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "W_corr"), ZF(2, i, j), 1e-13, 1e-3);
        /* Unconnected input: the parameter u_vgt_fixed (100 %). */
        *r.u = NAN;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "W_corr"), ZF(2, i, j), 1e-13, 1e-3);
    }

    /* 3. Correction, efficiency definition, BSR at T_in = 950 K, grid point
     * PI_t = 2, n_corr = 60000 rpm, u = 50 %. */
    {
        int i = 2, j = 2;
        double T_in = 950.0, p_in = p_out * PI_ax[i];
        edl_gas_state_set(m, r.in, p_in, T_in, X);
        edl_gas_state_set(m, r.out, p_out, 700.0, X);
        *r.w = n_ax[j] * PI / 30.0 / sqrt(T_ref / T_in);
        *r.u = 50.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "n_corr"), n_ax[j], 1e-13, 1.0);
        double W = ZF(1, i, j) * (p_in / p_ref) * sqrt(T_ref / T_in);
        CHECK_REL(r.fin->W, W, 1e-13, 1e-3);
        double h_in = edl_medium_h(m, T_in, X);
        double h_is = edl_medium_h(m, T_isentropic(m, T_in, p_in, p_out, X), X);
        double h_out = r.fout->H / r.fout->W;
        CHECK_REL((h_in - h_out) / (h_in - h_is), ZE(1, i, j), 1e-9, 1.0);
        CHECK_REL(edl_medium_h(m, Y(&r, "T_out"), X), h_out, 1e-10, 1e5);
        CHECK_REL(Y(&r, "P_t"), 0.9 * W * (h_in - h_out), 1e-12, 1.0);
        CHECK_REL(Y(&r, "BSR"), 0.04 * *r.w / sqrt(2.0 * (h_in - h_is)), 1e-9, 1.0);
        CHECK_REL(r.fout->WX[EDL_SP_SOOT], -W * X[EDL_SP_SOOT], 1e-12, 1e-15);
        check_balances(&r);
        printf("turbine point: W %.5f kg/s, T_out %.2f K, P_t %.1f W, BSR %.3f\n", W,
               Y(&r, "T_out"), Y(&r, "P_t"), Y(&r, "BSR"));
    }

    /* 4. Reverse flow (PI_t < 1 through the linear extrapolation): the gas
     * comes from "out"; balances still close; continuous at PI_t = 1. */
    {
        edl_gas_state_set(m, r.in, 1.0e5, 800.0, X);
        edl_gas_state_set(m, r.out, 1.1e5, 750.0, X);
        *r.w = 3000.0;
        *r.u = 50.0;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(r.fin->W < 0.0 && r.fout->W > 0.0, "reverse %g", r.fin->W);
        CHECK_REL(r.fout->H, r.fout->W * r.out->h, 1e-13, 1.0);
        check_balances(&r);
        edl_gas_state_set(m, r.out, 1.0e5, 750.0, X);
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(fabs(r.fin->W) < 1e-15 && fabs(r.fin->H) < 1e-9, "zero flow at PI_t = 1");
    }
    edl_harness_free(r.h);

    /* 5. Refusals: one position only; positions not increasing; eta > 1. */
    tlog.fn = NULL;
    rig bad;
    CHECK(rig_make(&bad, d, m, 1, u_pos[0], eta_file[0]) != 0, "one position refused");
    edl_harness_free(bad.h);
    CHECK(rig_make(&bad, d, m, 3, 60.0, eta_file[0]) != 0, "u_1 > u_2 refused");
    edl_harness_free(bad.h);
    CHECK(rig_make(&bad, d, m, 3, 20.0, "eta_bad.csv") != 0, "eta > 1 refused");
    edl_harness_free(bad.h);
    tlog.fn = edl_log_stderr;

    for (int k = 0; k < 3; k++) {
        edl_table_free(tf[k]);
        edl_table_free(te[k]);
    }
    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

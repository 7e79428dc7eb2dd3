/* test_sim_blowdown — two volumes joined by an orifice, run by the core
 * simulator (CVODE + KLU).  Checks:
 *  - mass and energy conserved to 1e-9 relative over the run;
 *  - adiabatic limit: the discharging tank's gas expands isentropically
 *    (d(mu) = h dm  =>  du = -p dv), so s(T_a, p_a) stays at its initial
 *    value whatever the flow law;
 *  - isothermal limit: with walls of large heat capacity and strong gas-wall
 *    heat transfer both tanks stay at T_w and end at the closed form
 *    p_f = (p_a0 V_a + p_b0 V_b) / (V_a + V_b) (to 1e-4: the walls of
 *    C_w = 1e6 J/K drift by some mK); energy including the walls is
 *    conserved (to 1e-6 here: the walls' large C_w amplifies their
 *    temperatures' solver tolerance; 1e-9 is checked in the adiabatic case);
 *  - the initial flow is choked and equals Cd A p0 sqrt(gamma/(R T0))
 *    (2/(gamma+1))^((gamma+1)/(2(gamma-1))) with the medium's gamma. */
#include "check.h"
#include "sim_registry.h"
#include "edl/sim.h"

static const char *adiabatic =
    "components:\n"
    "  a: {plugin: edl.volume, V: 0.01, p_init: 5.0e5, T_init: 300}\n"
    "  b: {plugin: edl.volume, V: 0.02, p_init: 1.0e5, T_init: 300}\n"
    "  o: {plugin: edl.orifice, A: 1.0e-5, Cd: 0.8}\n"
    "connections:\n  - [a.port, o.a]\n  - [o.b, b.port]\n"
    "outputs: {p_a: a.p, p_b: b.p, T_a: a.T, T_b: b.T, m_a: a.m, m_b: b.m, U_a: a.U, U_b: b.U, W: o.W}\n";

static const char *isothermal =
    "components:\n"
    "  a: {plugin: edl.volume.wall, V: 0.01, p_init: 5.0e5, T_init: 300, C_w: 1.0e6, hA_gw: 1.0e4, T_w_init: 300}\n"
    "  b: {plugin: edl.volume.wall, V: 0.02, p_init: 1.0e5, T_init: 300, C_w: 1.0e6, hA_gw: 1.0e4, T_w_init: 300}\n"
    "  o: {plugin: edl.orifice, A: 1.0e-5, Cd: 0.8}\n"
    "connections:\n  - [a.port, o.a]\n  - [o.b, b.port]\n"
    "outputs: {p_a: a.p, p_b: b.p, T_a: a.T, T_b: b.T, m_a: a.m, m_b: b.m, U_a: a.U, U_b: b.U, Tw_a: a.T_w, Tw_b: b.T_w}\n";

typedef struct { double t[4000]; double y[4000][10]; int n; } rows;
static int keep(void *u, double t, const double *y, int ny) {
    rows *r = u;
    if (r->n < 4000) { r->t[r->n] = t; memcpy(r->y[r->n], y, ny * sizeof(double)); r->n++; }
    return 0;
}

static edl_sim *make(const char *text, edl_registry *reg, edl_log *log, edl_model **m) {
    *m = edl_model_parse(text, strlen(text), "blowdown.yaml", ".", reg, log);
    if (!*m) return NULL;
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.rtol = 1e-10;
    o.atol = 1e-10;
    o.init = EDL_INIT_GIVEN;
    edl_sim *s = edl_sim_create(*m, &o, log);
    if (s) edl_sim_initialize(s, 0.0);
    return s;
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 0);
    edl_model *m;
    static rows r;

    /* ---- adiabatic ---- */
    edl_sim *s = make(adiabatic, reg, &log, &m);
    CHECK(s != NULL, "adiabatic model builds");
    if (!s) return check_done();
    CHECK(edl_sim_run(s, 0.01, 8.0, keep, &r, NULL) == 0, "adiabatic run");
    const edl_medium *med = edl_model_medium(m);
    double X[EDL_NSPECIES] = {0};
    edl_preset_air(X);
    double m0 = r.y[0][4] + r.y[0][5], U0 = r.y[0][6] + r.y[0][7];
    double s0 = edl_medium_s(med, r.y[0][2], r.y[0][0], X);
    double dm = 0, dU = 0, ds = 0;
    for (int i = 0; i < r.n; i++) {
        dm = fmax(dm, fabs(r.y[i][4] + r.y[i][5] - m0) / m0);
        dU = fmax(dU, fabs(r.y[i][6] + r.y[i][7] - U0) / fabs(U0));
        ds = fmax(ds, fabs(edl_medium_s(med, r.y[i][2], r.y[i][0], X) - s0) / s0);
    }
    CHECK(dm < 1e-9, "mass conserved: max rel. error %.3g", dm);
    CHECK(dU < 1e-9, "energy conserved: max rel. error %.3g", dU);
    CHECK(ds < 1e-7, "source tank isentropic: max rel. change of s %.3g", ds);
    CHECK(r.y[r.n - 1][0] / r.y[0][0] < 0.5, "tank a discharged (p_a = %g)", r.y[r.n - 1][0]);
    /* choked initial flow */
    double cp = edl_medium_cp(med, 300, X), R = edl_medium_R(med, X), g = cp / (cp - R);
    double W_choked = 0.8 * 1e-5 * 5e5 * sqrt(g / (R * 300)) * pow(2 / (g + 1), (g + 1) / (2 * (g - 1)));
    CHECK_REL(r.y[0][8], W_choked, 1e-9, 1e-12);
    edl_sim_free(s);
    edl_model_free(m);

    /* ---- isothermal ---- */
    r.n = 0;
    s = make(isothermal, reg, &log, &m);
    CHECK(s != NULL, "isothermal model builds");
    if (!s) return check_done();
    CHECK(edl_sim_run(s, 0.05, 60.0, keep, &r, NULL) == 0, "isothermal run");
    const double *e = r.y[r.n - 1];
    double p_f = (5e5 * 0.01 + 1e5 * 0.02) / 0.03;
    CHECK_REL(e[0], p_f, 1e-4, 1);
    CHECK_REL(e[1], e[0], 1e-7, 1);
    CHECK(fabs(e[2] - 300) < 1e-2 && fabs(e[3] - 300) < 1e-2, "both tanks at the wall temperature: %g %g", e[2], e[3]);
    /* energy including the walls: U_a + U_b + C_w (T_wa + T_wb - 600) */
    double E0 = r.y[0][6] + r.y[0][7], Eend = e[6] + e[7] + 1e6 * (e[8] + e[9] - 600);
    CHECK_REL(Eend, E0, 1e-6, 1);
    edl_sim_free(s);
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

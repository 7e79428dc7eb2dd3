/* test_blowdown — the shipped example data/examples/blowdown.yaml with its
 * cycle, run by the core simulator from the given initial states.  Checks
 * the initial choked flow against the closed form at u_area = 0.2, exact
 * conservation of every species mass and of the internal energy over the
 * run, and the end state against the constant-gamma closed forms of an
 * adiabatic blow-down: p_f = (p_a0 V_a + p_b0 V_b) / (V_a + V_b), tank a
 * isentropic T_a = T_0 (p_f / p_a0)^((gamma-1)/gamma), tank b from the
 * remaining mass. */
#include "check.h"
#include "edl/sim.h"

typedef struct {
    double first[5], last[5];
    int n;
} rows;

static int keep(void *u, double t, const double *y, int ny) {
    rows *r = u;
    (void)t;
    if (ny != 5) return -1;
    if (r->n++ == 0) memcpy(r->first, y, sizeof r->first);
    memcpy(r->last, y, sizeof r->last);
    return 0;
}

/* Sum of the states "tank.sym" over both tanks. */
static double tank_sum(edl_sim *s, const char *sym) {
    char name[64];
    double sum = 0.0;
    const char *tanks[] = {"tank_a", "tank_b"};
    for (int k = 0; k < 2; k++) {
        snprintf(name, sizeof name, "%s.%s", tanks[k], sym);
        int i = edl_sim_find_state(s, name);
        CHECK(i >= 0, "state %s", name);
        if (i >= 0) sum += edl_sim_states(s)[i];
    }
    return sum;
}

int main(void) {
    edl_log log = {edl_log_stderr, NULL, 0};
    edl_registry *reg = edl_registry_create(&log);
    CHECK(edl_registry_load_file(reg, "build/plugins/volume.so") == 0, "volume.so");
    CHECK(edl_registry_load_file(reg, "build/plugins/orifice.so") == 0, "orifice.so");
    edl_model *m = edl_model_load("data/examples/blowdown.yaml", reg, &log);
    CHECK(m != NULL, "example model loads");
    edl_csv *cyc = edl_csv_load("data/examples/blowdown_cycle.csv", &log);
    CHECK(cyc != NULL, "example cycle loads");
    if (!m || !cyc) return check_done();
    CHECK(edl_model_noutputs(m) == 5 && strcmp(edl_model_output_name(m, 4), "W") == 0, "outputs p_a p_b T_a T_b W");
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.init = EDL_INIT_GIVEN;
    o.rtol = 1e-8;
    o.atol = 1e-8;
    edl_sim *s = edl_sim_create(m, &o, &log);
    CHECK(s != NULL, "simulation");
    if (!s) return check_done();
    CHECK(edl_sim_bind_cycle(s, cyc) == 0, "cycle binds");
    CHECK(edl_sim_initialize(s, 0.0) == 0, "initialise");
    static const char *const sp[] = {"m_N2", "m_O2", "m_CO2", "m_H2O", "m_Ar", "m_NOx", "m_soot", "m_HC", "m_CO"};
    double m0[9], U0 = tank_sum(s, "U"), mtot0 = 0.0;
    for (int i = 0; i < 9; i++) mtot0 += m0[i] = tank_sum(s, sp[i]);
    rows r = {{0}, {0}, 0};
    CHECK(edl_sim_run(s, 0.05, 0.0, keep, &r, NULL) == 0, "run to the end of the cycle");
    CHECK(r.n == 41, "rows every 0.05 s over 2 s: %d", r.n);

    const edl_medium *med = edl_model_medium(m);
    double X[EDL_NSPECIES];
    edl_preset_air(X);
    double cp = edl_medium_cp(med, 300.0, X), R = edl_medium_R(med, X), g = cp / (cp - R);
    double W0 = 0.2 * 0.8 * 5e-5 * 5e5 * sqrt(g / (R * 300.0)) * pow(2.0 / (g + 1.0), (g + 1.0) / (2.0 * (g - 1.0)));
    CHECK_REL(r.first[4], W0, 1e-9, 0.0);

    for (int i = 0; i < 9; i++) CHECK_REL(tank_sum(s, sp[i]), m0[i], 1e-9, mtot0);
    CHECK_REL(tank_sum(s, "U"), U0, 1e-9, fabs(U0));

    const double p_f = (5e5 * 0.01 + 1e5 * 0.02) / 0.03;
    double T_a = 300.0 * pow(p_f / 5e5, (g - 1.0) / g);
    double m_b = mtot0 - p_f * 0.01 / (R * T_a), T_b = p_f * 0.02 / (R * m_b);
    CHECK(fabs(r.last[0] - r.last[1]) < 1e-4 * p_f, "pressures equal at the end: %g %g", r.last[0], r.last[1]);
    CHECK_REL(r.last[0], p_f, 2e-3, 0.0);  /* cv varies ~1 % over 240-340 K */
    CHECK_REL(r.last[2], T_a, 5e-3, 0.0);
    CHECK_REL(r.last[3], T_b, 5e-3, 0.0);
    CHECK(fabs(r.last[4]) < 1e-4 * W0, "flow has stopped: %g", r.last[4]);

    edl_sim_free(s);
    edl_csv_free(cyc);
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

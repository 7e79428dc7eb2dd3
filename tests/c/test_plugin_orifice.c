/* Unit test of plugins/orifice: edl.orifice against the closed forms of
 * isentropic nozzle flow (choked and subsonic, both directions), the
 * linear band near dp = 0, and exact conservation of the written flows. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

static edl_log tlog = {edl_log_stderr, NULL, 0};

typedef struct {
    edl_harness *h;
    edl_gas_state *a, *b;
    edl_gas_flow *fa, *fb;
} rig;

static int rig_make(rig *r, const edl_component_desc *d, const edl_medium *m, double Cd, double A) {
    r->h = edl_harness_create(d, m, &tlog);
    if (!r->h) return -1;
    edl_harness_set_param(r->h, "Cd", Cd);
    edl_harness_set_param(r->h, "A", A);
    if (edl_harness_setup(r->h) != EDL_OK) return -1;
    int pa = edl_harness_port(r->h, "a"), pb = edl_harness_port(r->h, "b");
    r->a = edl_harness_port_state(r->h, pa);
    r->b = edl_harness_port_state(r->h, pb);
    r->fa = edl_harness_port_flow(r->h, pa);
    r->fb = edl_harness_port_flow(r->h, pb);
    return 0;
}

static double out(edl_harness *h, const char *sym) {
    int i = edl_harness_output(h, sym);
    CHECK(i >= 0, "output %s missing", sym);
    return i >= 0 ? edl_harness_y(h)[i] : NAN;
}

/* Flows of a and b sum to exactly zero; species flows follow the upstream X. */
static void check_conservation(const rig *r, const edl_gas_state *up) {
    CHECK(r->fa->W + r->fb->W == 0.0, "W sum %g", r->fa->W + r->fb->W);
    CHECK(r->fa->H + r->fb->H == 0.0, "H sum %g", r->fa->H + r->fb->H);
    for (int i = 0; i < EDL_NSPECIES; i++) {
        CHECK(r->fa->WX[i] + r->fb->WX[i] == 0.0, "WX[%d] sum %g", i, r->fa->WX[i] + r->fb->WX[i]);
        CHECK_REL(r->fa->WX[i], r->fa->W * up->X[i], 1e-15, 1e-300);
    }
    CHECK_REL(r->fa->H, r->fa->W * up->h, 1e-15, 1e-300);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/orifice.so") == 0, "load orifice.so");
    const edl_component_desc *d = edl_registry_find(reg, "edl.orifice");
    CHECK(d != NULL, "edl.orifice registered");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    CHECK(m != NULL, "medium");
    if (!d || !m) return check_done();

    double Xair[EDL_NSPECIES], Xexh[EDL_NSPECIES];
    edl_preset_air(Xair);
    edl_preset_exhaust(1.6, 1.8, Xexh);
    const double Cd = 0.8, A = 2e-4;
    rig r;
    CHECK(rig_make(&r, d, m, Cd, A) == 0, "rig");

    /* Choked: W = Cd A p0 sqrt(gamma/(R T0)) (2/(gamma+1))^((gamma+1)/(2(gamma-1))). */
    double p0 = 5e5, T0 = 400.0;
    edl_gas_state_set(m, r.a, p0, T0, Xair);
    edl_gas_state_set(m, r.b, 1e5, 300.0, Xexh);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval choked");
    double g = r.a->cp / (r.a->cp - r.a->R);
    CHECK(g > 1.38 && g < 1.40, "gamma of air at 400 K %g", g);
    double W_ch = Cd * A * p0 * sqrt(g / (r.a->R * T0)) * pow(2.0 / (g + 1.0), (g + 1.0) / (2.0 * (g - 1.0)));
    CHECK_REL(out(r.h, "W"), W_ch, 1e-12, 0.0);
    CHECK(out(r.h, "choked") == 1.0, "choked flag");
    check_conservation(&r, r.a);
    /* choked: independent of the downstream pressure */
    r.b->p = 2e5;
    edl_harness_eval(r.h, 0.0);
    CHECK_REL(out(r.h, "W"), W_ch, 1e-12, 0.0);

    /* Subsonic hand point: gamma = 1.4 exactly (cp = 3.5 R), PI = 0.8:
     * Psi = sqrt(7 (0.8^(10/7) - 0.8^(12/7))) = 0.560661. */
    edl_gas_state_set(m, r.a, 2e5, 300.0, Xair);
    r.a->cp = 3.5 * r.a->R;
    edl_gas_state_set(m, r.b, 1.6e5, 300.0, Xair);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval subsonic");
    double W_sub = Cd * A * 2e5 / sqrt(r.a->R * 300.0) * 0.560661;
    CHECK_REL(out(r.h, "W"), W_sub, 2e-6, 0.0);
    CHECK(out(r.h, "choked") == 0.0, "not choked");

    /* Reverse flow: b upstream, same magnitude, X and h of b. */
    edl_gas_state_set(m, r.a, 1.6e5, 300.0, Xair);
    edl_gas_state_set(m, r.b, 2e5, 300.0, Xexh);
    r.b->cp = 3.5 * r.b->R;
    edl_harness_eval(r.h, 0.0);
    double W_rev = -Cd * A * 2e5 / sqrt(r.b->R * 300.0) * 0.560661;
    CHECK_REL(out(r.h, "W"), W_rev, 2e-6, 0.0);
    check_conservation(&r, r.b);

    /* Relative area input scales the flow. */
    edl_harness_u(r.h)[edl_harness_input(r.h, "u")] = 0.25;
    edl_harness_eval(r.h, 0.0);
    CHECK_REL(out(r.h, "W"), 0.25 * W_rev, 2e-6, 0.0);
    edl_harness_u(r.h)[edl_harness_input(r.h, "u")] = 1.0;

    /* Near dp = 0 (PI > PI_lin = 0.999): linear in dp, zero at dp = 0, and
     * continuous at the band edge with the isentropic law. */
    edl_gas_state_set(m, r.a, 1e5, 300.0, Xair);
    edl_gas_state_set(m, r.b, 1e5, 300.0, Xair);
    edl_harness_eval(r.h, 0.0);
    CHECK(out(r.h, "W") == 0.0, "W at dp = 0: %g", out(r.h, "W"));
    r.a->p = 1e5 + 20.0;
    edl_harness_eval(r.h, 0.0);
    double W20 = out(r.h, "W");
    r.a->p = 1e5 + 40.0;
    edl_harness_eval(r.h, 0.0);
    /* linear band: W = CdA Psi(PI_lin) (p_up - p_dn) / ((1 - PI_lin) sqrt(R T_up)) */
    CHECK_REL(out(r.h, "W"), 2.0 * W20, 1e-12, 0.0);
    CHECK(W20 > 0.0, "forward small flow");
    r.b->p = 1e5;
    r.a->p = 1e5 / 0.999;
    edl_harness_eval(r.h, 0.0);
    double W_edge = out(r.h, "W");
    double ga = r.a->cp / (r.a->cp - r.a->R), PIe = 0.999;
    double W_isen = Cd * A * r.a->p / sqrt(r.a->R * 300.0) *
                    sqrt(2 * ga / (ga - 1) * (pow(PIe, 2 / ga) - pow(PIe, (ga + 1) / ga)));
    CHECK_REL(W_edge, W_isen, 1e-9, 0.0);
    r.a->p = 1e5 - 20.0;
    edl_harness_eval(r.h, 0.0);
    CHECK_REL(out(r.h, "W"), -W20, 1e-12, 0.0); /* antisymmetric for equal upstream states */

    edl_harness_free(r.h);
    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

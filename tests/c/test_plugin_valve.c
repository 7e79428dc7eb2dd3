/* Unit test of plugins/valve: edl.valve.measured (loss law at full opening,
 * linear / quadratic / table characteristics, leakage), edl.valve.iec60534 (choked
 * and subsonic flow against the IEC 60534-2-1 formula, equal-percentage
 * trim) and edl.throttle.butterfly (open area, orifice flow, and the flap
 * settling where motor, flow torque and spring balance).  Every restriction
 * is checked for exactly zero summed flows. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

#define PI 3.14159265358979323846

static edl_log tlog = {edl_log_stderr, NULL, 0};

typedef struct {
    edl_harness *h;
    edl_gas_state *a, *b;
    edl_gas_flow *fa, *fb;
} rig;

static int rig_make(rig *r, const edl_component_desc *d, const edl_medium *m, const char *sname,
                    const char *sval, const char *const *names, const double *vals, int n) {
    r->h = edl_harness_create(d, m, &tlog);
    if (!r->h) return -1;
    for (int i = 0; i < n; i++)
        if (edl_harness_set_param(r->h, names[i], vals[i])) return -1;
    if (sname && edl_harness_set_string(r->h, sname, sval, NULL)) return -1;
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

static void set_u(edl_harness *h, double u) { edl_harness_u(h)[edl_harness_input(h, "u")] = u; }

static void check_conservation(const rig *r, const edl_gas_state *up) {
    CHECK(r->fa->W + r->fb->W == 0.0 && r->fa->H + r->fb->H == 0.0, "W, H sums");
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK(r->fa->WX[i] + r->fb->WX[i] == 0.0, "WX[%d] sum", i);
    CHECK_REL(r->fa->H, r->fa->W * up->h, 1e-15, 1e-300);
}

static void test_measured(const edl_component_desc *d, const edl_medium *m, const double *X) {
    /* zeta = 2, rho = 1.2, dp = 1200 Pa: v = sqrt(2 dp/(zeta rho)) = sqrt(1000) m/s. */
    const char *nm[] = {"zeta", "d"};
    const double v[] = {2.0, 0.04};
    const double W_full = 1.2 * PI * 0.04 * 0.04 / 4.0 * sqrt(1000.0);
    const char *chars[] = {"linear", "quadratic", "table"};
    const double phi_at_04[] = {0.4, 0.16, 0.24}; /* table: 0.3 * 0.4/0.5 */
    for (int c = 0; c < 3; c++) {
        rig r;
        edl_harness *h = edl_harness_create(d, m, &tlog);
        for (int i = 0; i < 2; i++) edl_harness_set_param(h, nm[i], v[i]);
        edl_harness_set_string(h, "characteristic", chars[c], NULL);
        if (c == 2) edl_harness_set_string(h, "map", "opening.csv", "tests/data/valve");
        CHECK(edl_harness_setup(h) == EDL_OK, "setup %s", chars[c]);
        r.h = h;
        r.a = edl_harness_port_state(h, 0);
        r.b = edl_harness_port_state(h, 1);
        r.fa = edl_harness_port_flow(h, 0);
        r.fb = edl_harness_port_flow(h, 1);
        edl_gas_state_set(m, r.a, 1e5 + 1200.0, 300.0, X);
        edl_gas_state_set(m, r.b, 1e5, 300.0, X);
        r.a->rho = 1.2;
        edl_harness_eval(h, 0.0);
        CHECK_REL(out(h, "W"), W_full, 1e-12, 0.0);
        set_u(h, 0.4);
        edl_harness_eval(h, 0.0);
        CHECK_REL(out(h, "phi"), phi_at_04[c], 1e-12, 0.0);
        CHECK_REL(out(h, "W"), phi_at_04[c] * W_full, 1e-12, 0.0);
        check_conservation(&r, r.a);
        /* reverse */
        edl_gas_state_set(m, r.a, 1e5, 300.0, X);
        edl_gas_state_set(m, r.b, 1e5 + 1200.0, 300.0, X);
        r.b->rho = 1.2;
        edl_harness_eval(h, 0.0);
        CHECK_REL(out(h, "W"), -phi_at_04[c] * W_full, 1e-12, 0.0);
        check_conservation(&r, r.b);
        /* linear band below dp_lin = 10 Pa: W(5 Pa) = W(10 Pa) / 2 */
        set_u(h, 1.0);
        r.b->p = 1e5 + 10.0;
        edl_harness_eval(h, 0.0);
        double W10 = out(h, "W");
        r.b->p = 1e5 + 5.0;
        edl_harness_eval(h, 0.0);
        CHECK_REL(out(h, "W"), 0.5 * W10, 1e-12, 0.0);
        CHECK_REL(W10, -PI * 0.04 * 0.04 / 4.0 * sqrt(2.0 * 1.2 * 10.0 / 2.0), 1e-12, 0.0); /* A sqrt(2 rho dp/zeta) */
        edl_harness_free(h);
    }
    { /* leakage: closed, phi_eff = phi_leak; at u = 0.4 (linear) phi_leak + (1 - phi_leak) 0.4 */
        rig r;
        const char *ln[] = {"zeta", "d", "phi_leak"};
        const double lv[] = {2.0, 0.04, 0.003};
        CHECK(rig_make(&r, d, m, NULL, NULL, ln, lv, 3) == 0, "rig leak");
        edl_gas_state_set(m, r.a, 1e5 + 1200.0, 300.0, X);
        edl_gas_state_set(m, r.b, 1e5, 300.0, X);
        r.a->rho = 1.2;
        set_u(r.h, 0.0);
        edl_harness_eval(r.h, 0.0);
        CHECK_REL(out(r.h, "W"), 0.003 * W_full, 1e-12, 0.0);
        check_conservation(&r, r.a);
        set_u(r.h, 0.4);
        edl_harness_eval(r.h, 0.0);
        CHECK_REL(out(r.h, "phi"), 0.003 + 0.997 * 0.4, 1e-12, 0.0);
        edl_harness_free(r.h);
    }
    edl_log quiet = {NULL, NULL, 0};
    edl_harness *h = edl_harness_create(d, m, &quiet);
    edl_harness_set_string(h, "characteristic", "table", NULL);
    CHECK(edl_harness_setup(h) == EDL_ERROR && quiet.nerrors > 0, "table without map refused");
    edl_harness_free(h);
}

static void test_iec(const edl_component_desc *d, const edl_medium *m, const double *X) {
    const double Kv = 25.0, x_T = 0.7;
    const char *nm[] = {"Kv", "x_T"};
    const double v[] = {Kv, x_T};
    rig r;
    CHECK(rig_make(&r, d, m, NULL, NULL, nm, v, 2) == 0, "rig iec");
    /* Choked: x = 2/3 >= F_gamma x_T ~ 0.7: Y = 2/3,
     * W = N6 Kv Y sqrt(F_gamma x_T p1 rho1), N6 = 3.16 kg/h per (m3/h sqrt(kPa kg/m3)). */
    edl_gas_state_set(m, r.a, 6e5, 320.0, X);
    edl_gas_state_set(m, r.b, 1e5, 300.0, X);
    edl_harness_eval(r.h, 0.0);
    double Fg = r.a->cp / (r.a->cp - r.a->R) / 1.4;
    CHECK(6e5 > 0 && 5.0 / 6.0 >= Fg * x_T, "test point is choked");
    double W_kgh = 3.16 * Kv * (2.0 / 3.0) * sqrt(Fg * x_T * 600.0 * r.a->rho);
    CHECK_REL(out(r.h, "W"), W_kgh / 3600.0, 1e-3, 0.0); /* 3.16 is sqrt(10) rounded */
    CHECK_REL(out(r.h, "W"), Kv / 36000.0 * (2.0 / 3.0) * sqrt(Fg * x_T * 6e5 * r.a->rho), 1e-12, 0.0);
    CHECK(out(r.h, "choked") == 1.0 && out(r.h, "Y") == 2.0 / 3.0, "choked, Y = 2/3");
    check_conservation(&r, r.a);
    /* choked: independent of the downstream pressure */
    r.b->p = 1.5e5;
    edl_harness_eval(r.h, 0.0);
    CHECK_REL(out(r.h, "W"), Kv / 36000.0 * (2.0 / 3.0) * sqrt(Fg * x_T * 6e5 * r.a->rho), 1e-12, 0.0);
    /* Subsonic, reverse: x = 0.2, Y = 1 - x/(3 F_gamma x_T). */
    edl_gas_state_set(m, r.a, 2.4e5, 300.0, X);
    edl_gas_state_set(m, r.b, 3e5, 450.0, X);
    edl_harness_eval(r.h, 0.0);
    Fg = r.b->cp / (r.b->cp - r.b->R) / 1.4;
    double Y = 1.0 - 0.2 / (3.0 * Fg * x_T);
    CHECK_REL(out(r.h, "Y"), Y, 1e-12, 0.0);
    CHECK_REL(out(r.h, "x"), 0.2, 1e-12, 0.0);
    CHECK_REL(out(r.h, "W"), -Kv / 36000.0 * Y * sqrt(0.2 * 3e5 * r.b->rho), 1e-12, 0.0);
    check_conservation(&r, r.b);
    edl_harness_free(r.h);

    /* Equal percentage, Cv given: Kv_eff = 0.865 Cv R^(u - 1). */
    const char *nm2[] = {"Cv", "R"};
    const double v2[] = {30.0, 40.0};
    CHECK(rig_make(&r, d, m, "characteristic", "equal_percentage", nm2, v2, 2) == 0, "rig eq%%");
    set_u(r.h, 0.5);
    edl_gas_state_set(m, r.a, 2e5, 300.0, X);
    edl_gas_state_set(m, r.b, 1.8e5, 300.0, X);
    edl_harness_eval(r.h, 0.0);
    Fg = r.a->cp / (r.a->cp - r.a->R) / 1.4;
    Y = 1.0 - 0.1 / (3.0 * Fg * 0.7);
    CHECK_REL(out(r.h, "W"), 0.865 * 30.0 / sqrt(40.0) / 36000.0 * Y * sqrt(0.1 * 2e5 * r.a->rho), 1e-12, 0.0);
    edl_harness_free(r.h);
}

/* Flap balance f(phi) = tau_m u - c_tq dp D^3 sin(2 phi) - k (phi - phi_rest). */
static double flap_balance(double phi, double tau_u, double c_dp_D3, double k, double phi_rest) {
    return tau_u - c_dp_D3 * sin(2.0 * phi) - k * (phi - phi_rest);
}

static void test_throttle(const edl_component_desc *d, const edl_medium *m, const double *X) {
    const double D = 0.06, phi_0 = 0.1, Cd = 0.85, k = 0.3, phi_rest = 0.15, c_tq = 0.05, J = 2e-5;
    const char *nm[] = {"D", "phi_0", "Cd", "k_spring", "phi_rest", "c_tq", "J", "phi_init"};
    const double v[] = {D, phi_0, Cd, k, phi_rest, c_tq, J, phi_rest};
    rig r;
    CHECK(rig_make(&r, d, m, NULL, NULL, nm, v, 8) == 0, "rig throttle");
    double *x = edl_harness_x(r.h);
    const double *xd = edl_harness_xdot(r.h);
    int iphi = edl_harness_state(r.h, "phi"), iom = edl_harness_state(r.h, "omega");
    CHECK(iphi >= 0 && iom >= 0 && x[iphi] == phi_rest && x[iom] == 0.0, "initial flap");

    /* closed: no flow; fully open: the orifice law through pi D^2/4 */
    edl_gas_state_set(m, r.a, 1.2e5, 300.0, X);
    edl_gas_state_set(m, r.b, 1.0e5, 300.0, X);
    x[iphi] = phi_0;
    edl_harness_eval(r.h, 0.0);
    CHECK(out(r.h, "W") == 0.0 && out(r.h, "A") == 0.0, "closed flap: no flow");
    x[iphi] = PI / 2.0;
    edl_harness_eval(r.h, 0.0);
    double A_full = PI * D * D / 4.0, g = r.a->cp / (r.a->cp - r.a->R), PIr = 1.0 / 1.2;
    double W_open = Cd * A_full * 1.2e5 / sqrt(r.a->R * 300.0) *
                    sqrt(2 * g / (g - 1) * (pow(PIr, 2 / g) - pow(PIr, (g + 1) / g)));
    CHECK_REL(out(r.h, "A"), A_full, 1e-12, 0.0);
    CHECK_REL(out(r.h, "W"), W_open, 1e-12, 0.0);
    check_conservation(&r, r.a);
    x[iphi] = 0.6;
    edl_harness_eval(r.h, 0.0);
    CHECK_REL(out(r.h, "A"), A_full * (1.0 - cos(0.6) / cos(phi_0)), 1e-12, 0.0);
    CHECK_REL(out(r.h, "tau_gas"), c_tq * 2e4 * D * D * D * sin(1.2), 1e-12, 0.0);

    /* Settling: u = 0.3 (0.3 N m); integrate phi, omega (symplectic Euler)
     * for 6 s and compare with the root of the static balance (bisection). */
    const double u = 0.3, tau_u = 1.0 * u, c3 = c_tq * 2e4 * D * D * D;
    set_u(r.h, u);
    x[iphi] = phi_rest;
    x[iom] = 0.0;
    const double dt = 2e-5;
    for (long n = 0; n < 300000; n++) {
        if (edl_harness_eval(r.h, n * dt) != EDL_OK) {
            CHECK(0, "eval step %ld", n);
            break;
        }
        x[iom] += dt * xd[iom];
        x[iphi] += dt * x[iom];
    }
    double lo = phi_0, hi = PI / 2.0;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (flap_balance(mid, tau_u, c3, k, phi_rest) > 0.0) lo = mid; else hi = mid;
    }
    double phi_eq = 0.5 * (lo + hi);
    CHECK(phi_eq > 0.3 && phi_eq < 1.2, "interior balance point %g", phi_eq);
    CHECK_REL(x[iphi], phi_eq, 1e-6, 0.0);
    CHECK(fabs(x[iom]) < 1e-5, "flap at rest: omega = %g", x[iom]);
    edl_harness_eval(r.h, 0.0);
    CHECK_REL(out(r.h, "phi"), x[iphi], 0.0, 1.0);
    CHECK_REL(out(r.h, "W"), Cd * A_full * (1.0 - cos(x[iphi]) / cos(phi_0)) * 1.2e5 / sqrt(r.a->R * 300.0) *
                                 sqrt(2 * g / (g - 1) * (pow(PIr, 2 / g) - pow(PIr, (g + 1) / g))), 1e-12, 0.0);
    /* end stop: with the motor pulling closed the flap rests against phi_0 */
    set_u(r.h, -1.0);
    x[iphi] = phi_0;
    x[iom] = 0.0;
    edl_harness_eval(r.h, 0.0);
    CHECK(xd[iom] < 0.0, "motor closes against the stop");
    x[iphi] = phi_0 - 0.02;
    edl_harness_eval(r.h, 0.0);
    CHECK_REL(xd[iom] * J, -1.0 - k * (phi_0 - 0.02 - phi_rest) + 100.0 * 0.02 - c3 * sin(2 * phi_0), 1e-12, 0.0);
    edl_harness_free(r.h);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/valve.so") == 0, "load valve.so");
    const edl_component_desc *dm = edl_registry_find(reg, "edl.valve.measured");
    const edl_component_desc *di = edl_registry_find(reg, "edl.valve.iec60534");
    const edl_component_desc *dt = edl_registry_find(reg, "edl.throttle.butterfly");
    CHECK(dm && di && dt, "valves registered");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    CHECK(m != NULL, "medium");
    if (!dm || !di || !dt || !m) return check_done();
    double X[EDL_NSPECIES];
    edl_preset_air(X);
    test_measured(dm, m, X);
    test_iec(di, m, X);
    test_throttle(dt, m, X);
    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

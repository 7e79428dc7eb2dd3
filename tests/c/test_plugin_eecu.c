/* Unit test of plugins/eecu (edl.eecu.diesel) through the harness.  Every
 * expected value is computed here from the equations the component
 * documents, with parameters set to non-default values:
 *  - the feed-forward fuel inverts the Willans torque law exactly (torque
 *    recomputed from the fuel here, round trip), M_ff = M_demand;
 *  - the torque integrator has the sign and size that remove a torque error;
 *  - the outputs do not depend on M_e (bit-identical for two M_e), only the
 *    derivative does (no algebraic loop through the cylinder);
 *  - anti-windup: no integration at the smoke limit, at u_delta_max, at the
 *    x_I bound, and integration out of a limit still works;
 *  - M_cut below 0: idle (M_demand = 0) gets the zero-torque fuel;
 *  - the smoke limiter holds lambda = lambda_min on the speed-density air
 *    estimate; motoring (flag or M_demand <= 0) gives no fuel and bleeds x_I;
 *  - VGT: boost below the setpoint closes the vanes (u_vgt < x_vgt and
 *    dx_vgt/dt < 0), the analytic and the mapped setpoints, anti-windup;
 *  - EGR schedule over load and speed with air priority, EGR-fraction
 *    feedback, throttle and injection schedules;
 *  - refusals: a boost map in bar, min > max, an unconnected torque demand. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

#define PI 3.14159265358979323846
static edl_log tlog = {edl_log_stderr, NULL, 0};
static const char *dir = "tests/data/eecu";

/* Parameters set by make() (non-default values, so the test sees them used). */
static const double V_d = 0.012, n_cyl = 6.0, q_HV = 43.0e6, e_w = 0.42;
static const double c_fr0 = 0.6, c_fr1 = -0.5, c_fr2 = 0.9, p_me0g0 = 1.0e4, k_pump = 0.2;
static const double K_i = 4.0, lambda_min = 1.4, AFs = 14.6, eta_v = 0.9, T_im = 310.0,
                    R_a = 287.0;
static const double lambda_set = 2.2, K_p_vgt = 1e-4, K_i_vgt = 3e-5, u_vgt_min = 25.0,
                    u_vgt_max = 95.0, u_vgt_mot = 90.0;
static const double u_egr_pl = 70.0, l_egr_full = 0.3, l_egr_off = 0.8, n_egr_lo = 500.0,
                    n_egr_hi = 800.0, dp_egr_off = 4e4, u_egr_mot = 5.0, K_i_egr = 150.0;
static const double u_thr_close = 20.0, l_thr = 0.4, phi0 = 5.0, dphi_n = 2.5, dphi_l = -3.0,
                    W_inj = 0.08, tau_bleed = 2.0, x_I_max = 40.0, u_delta_max = 250.0;

typedef struct {
    edl_harness *h;
    double *u, *x;
} rig;

static double Y(const rig *r, const char *s) {
    int i = edl_harness_output(r->h, s);
    CHECK(i >= 0, "output %s", s);
    return i >= 0 ? edl_harness_y(r->h)[i] : NAN;
}
static double XD(const rig *r, const char *s) {
    int i = edl_harness_state(r->h, s);
    CHECK(i >= 0, "state %s", s);
    return i >= 0 ? edl_harness_xdot(r->h)[i] : NAN;
}
static void U(rig *r, const char *s, double v) {
    int i = edl_harness_input(r->h, s);
    CHECK(i >= 0, "input %s", s);
    if (i >= 0) r->u[i] = v;
}
static void X(rig *r, const char *s, double v) {
    int i = edl_harness_state(r->h, s);
    CHECK(i >= 0, "state %s", s);
    if (i >= 0) r->x[i] = v;
}
static void P(rig *r, const char *s, double v) { CHECK(edl_harness_set_param(r->h, s, v) == 0, "param %s", s); }

static edl_status make(rig *r, const edl_component_desc *d, const edl_medium *m,
                       const char *p_map, const char *x_egr_map) {
    r->h = edl_harness_create(d, m, &tlog);
    if (!r->h) return EDL_ERROR;
    P(r, "V_d", V_d); P(r, "n_cyl", n_cyl); P(r, "q_HV", q_HV); P(r, "e", e_w);
    P(r, "c_fr0", c_fr0); P(r, "c_fr1", c_fr1); P(r, "c_fr2", c_fr2);
    P(r, "p_me0g0", p_me0g0); P(r, "k_pump", k_pump); P(r, "K_i", K_i);
    P(r, "x_I_max", x_I_max); P(r, "tau_bleed", tau_bleed); P(r, "u_delta_max", u_delta_max);
    P(r, "lambda_min", lambda_min); P(r, "AFs", AFs); P(r, "eta_v_est", eta_v);
    P(r, "T_im", T_im); P(r, "R_a", R_a); P(r, "lambda_set", lambda_set);
    P(r, "K_p_vgt", K_p_vgt); P(r, "K_i_vgt", K_i_vgt); P(r, "u_vgt_min", u_vgt_min);
    P(r, "u_vgt_max", u_vgt_max); P(r, "u_vgt_mot", u_vgt_mot); P(r, "u_egr_pl", u_egr_pl);
    P(r, "l_egr_full", l_egr_full); P(r, "l_egr_off", l_egr_off); P(r, "n_egr_lo", n_egr_lo);
    P(r, "n_egr_hi", n_egr_hi); P(r, "dp_egr_off", dp_egr_off); P(r, "u_egr_mot", u_egr_mot);
    P(r, "K_i_egr", K_i_egr); P(r, "u_thr_close", u_thr_close); P(r, "l_thr", l_thr);
    P(r, "phi_inj_0", phi0); P(r, "dphi_inj_n", dphi_n); P(r, "dphi_inj_l", dphi_l);
    P(r, "W_inj", W_inj);
    if (p_map) edl_harness_set_string(r->h, "map_p_im_set", p_map, dir);
    if (x_egr_map) edl_harness_set_string(r->h, "map_x_egr_set", x_egr_map, dir);
    edl_status st = edl_harness_setup(r->h);
    r->u = edl_harness_u(r->h);
    r->x = edl_harness_x(r->h);
    return st;
}

/* The Willans law and the estimates, written out here from the documentation. */
static double p_me0f(double n) {
    double k = n / 1000.0;
    return 1e5 * (c_fr0 + c_fr1 * k + c_fr2 * k * k);
}
static double p_me0g(double p_im, double p_amb) { return p_me0g0 + k_pump * (p_im - p_amb); }
static double torque(double u_delta, double n, double p_im, double p_amb) {
    double m_phi = 1e-6 * u_delta * n_cyl;
    return (e_w * q_HV * m_phi / V_d - p_me0f(n) - p_me0g(p_im, p_amb)) * V_d / (4 * PI);
}
static double W_air(double p_im, double n) { return p_im / (R_a * T_im) * eta_v * V_d * n / 120.0; }
static double W_fuel(double u_delta, double n) { return 1e-6 * u_delta * n_cyl * n / 120.0; }

/* Operating point: n, M_demand, p_im, M_e, with p_amb = 1e5 and no motoring. */
static edl_status at(rig *r, double n, double M_dem, double p_im, double M_e) {
    U(r, "n_e", n);
    U(r, "M_demand", M_dem);
    U(r, "p_im", p_im);
    U(r, "M_e", M_e);
    U(r, "p_amb", 1.0e5);
    U(r, "motoring", 0.0);
    return edl_harness_eval(r->h, 0.0);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(reg && edl_registry_load_file(reg, "build/plugins/eecu.so") == 0, "load");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    const edl_component_desc *d = reg ? edl_registry_find(reg, "edl.eecu.diesel") : NULL;
    CHECK(m && d, "medium and descriptor");
    if (!m || !d) return check_done();
    CHECK(d->flags & EDL_FEEDTHROUGH, "feedthrough");
    CHECK(d->nports == 0, "signal component");

    rig r;
    CHECK(make(&r, d, m, NULL, NULL) == EDL_OK, "setup");
    const double g_ff = 4 * PI * 1e6 / (e_w * q_HV * n_cyl); /* mg/cycle/cyl per N m */

    /* 1. Feed-forward: Willans inversion round trip, x_I = 0. */
    {
        const double n = 1500, p_im = 2.0e5, M = 1000.0;
        X(&r, "x_I", 0.0);
        CHECK(at(&r, n, M, p_im, M) == EDL_OK, "eval");
        double u = Y(&r, "u_delta");
        CHECK_REL(Y(&r, "u_delta_ff"), u, 1e-14, 1.0);
        CHECK_REL(torque(u, n, p_im, 1e5), M, 1e-12, 1.0);
        CHECK_REL(Y(&r, "M_ff"), M, 1e-12, 1.0);
        CHECK(Y(&r, "fuel_limit") == 0, "free fuel");
        printf("feed-forward: %.1f N m at %.0f rpm, p_im %.2f bar -> u_delta %.3f mg\n", M, n,
               p_im / 1e5, u);
        /* a second point: low speed, boost at ambient (no pumping slope) */
        CHECK(at(&r, 900, 300.0, 1.0e5, 300.0) == EDL_OK, "eval");
        CHECK_REL(torque(Y(&r, "u_delta"), 900, 1.0e5, 1e5), 300.0, 1e-12, 1.0);
    }

    /* 2. Torque integrator: sign, size, and no algebraic dependence on M_e. */
    {
        const double n = 1500, p_im = 2.0e5, M = 1000.0;
        X(&r, "x_I", 3.0);
        X(&r, "x_vgt", 60.0);
        CHECK(at(&r, n, M, p_im, 900.0) == EDL_OK, "eval");
        int ny = (int)d->noutputs;
        double y1[64], xd1 = XD(&r, "x_I");
        memcpy(y1, edl_harness_y(r.h), ny * sizeof(double));
        CHECK_REL(xd1, K_i * g_ff * (M - 900.0), 1e-12, 1e-9);
        CHECK(xd1 > 0, "torque short: more fuel (%g)", xd1);
        CHECK_REL(Y(&r, "u_delta"), Y(&r, "u_delta_ff") + 3.0, 1e-14, 1.0);
        CHECK(at(&r, n, M, p_im, 1100.0) == EDL_OK, "eval");
        double xd2 = XD(&r, "x_I");
        CHECK(xd2 < 0, "torque high: less fuel (%g)", xd2);
        CHECK(memcmp(y1, edl_harness_y(r.h), ny * sizeof(double)) == 0,
              "outputs identical for M_e 900 and 1100 N m");
        CHECK(xd1 != xd2, "derivative depends on M_e");
        /* no torque measurement: feed-forward only */
        CHECK(at(&r, n, M, p_im, NAN) == EDL_OK, "eval");
        CHECK(XD(&r, "x_I") == 0.0, "M_e NaN: integrator still");
        CHECK(memcmp(y1, edl_harness_y(r.h), ny * sizeof(double)) == 0, "M_e NaN: same outputs");
    }

    /* 3. Smoke limiter at low boost, and anti-windup there. */
    {
        const double n = 1200, p_im = 1.1e5, M = 2000.0;
        X(&r, "x_I", 0.0);
        CHECK(at(&r, n, M, p_im, 1500.0) == EDL_OK, "eval");
        double u = Y(&r, "u_delta");
        double u_smoke = 1e6 * p_im / (R_a * T_im) * eta_v * V_d / (lambda_min * AFs * n_cyl);
        CHECK(Y(&r, "u_delta_ff") > u_smoke, "demand beyond the smoke limit");
        CHECK_REL(Y(&r, "u_delta_smoke"), u_smoke, 1e-12, 1.0);
        CHECK_REL(u, u_smoke, 1e-12, 1.0);
        CHECK_REL(W_air(p_im, n) / (AFs * W_fuel(u, n)), lambda_min, 1e-12, 1.0);
        CHECK_REL(Y(&r, "W_air_est"), W_air(p_im, n), 1e-12, 1e-9);
        CHECK_REL(Y(&r, "lambda_est"), lambda_min, 1e-12, 1.0);
        CHECK(Y(&r, "fuel_limit") == 1, "smoke limit flagged (%g)", Y(&r, "fuel_limit"));
        CHECK(XD(&r, "x_I") == 0.0, "anti-windup: no integration into the smoke limit (%g)",
              XD(&r, "x_I"));
        CHECK(at(&r, n, M, p_im, 2100.0) == EDL_OK, "eval");
        CHECK_REL(XD(&r, "x_I"), K_i * g_ff * (M - 2100.0), 1e-12, 1e-9);
        /* boost high enough for lambda: the smoke limit does not act */
        CHECK(at(&r, n, 1500.0, 3.5e5, 1500.0) == EDL_OK, "eval");
        CHECK(Y(&r, "fuel_limit") == 0, "no limit at high boost");
        CHECK(Y(&r, "lambda_est") > lambda_min, "lambda above the limit");
    }

    /* 4. Full-load limit u_delta_max and the x_I bound. */
    {
        X(&r, "x_I", 0.0);
        CHECK(at(&r, 1500, 3000.0, 4.5e5, 2500.0) == EDL_OK, "eval");
        CHECK(Y(&r, "u_delta") == u_delta_max, "u_delta_max (%g)", Y(&r, "u_delta"));
        CHECK(Y(&r, "fuel_limit") == 2, "u_delta_max flagged");
        CHECK(XD(&r, "x_I") == 0.0, "anti-windup at u_delta_max");
        X(&r, "x_I", x_I_max + 5.0); /* an overshooting state is clamped */
        CHECK(at(&r, 1500, 800.0, 2.0e5, 700.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "u_delta"), Y(&r, "u_delta_ff") + x_I_max, 1e-14, 1.0);
        CHECK(XD(&r, "x_I") == 0.0, "anti-windup at x_I_max");
        CHECK(at(&r, 1500, 800.0, 2.0e5, 900.0) == EDL_OK, "eval");
        CHECK(XD(&r, "x_I") < 0.0, "x_I leaves its bound");
    }

    /* 5. Motoring: by the flag and by M_demand <= 0. */
    {
        X(&r, "x_I", 6.0);
        X(&r, "x_vgt", 50.0);
        CHECK(at(&r, 1500, 600.0, 1.5e5, 200.0) == EDL_OK, "eval");
        U(&r, "motoring", 1.0);
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(Y(&r, "u_delta") == 0.0, "motoring: no fuel");
        CHECK(Y(&r, "theta_needle") == 0.0, "motoring: no injection");
        CHECK(Y(&r, "u_vgt") == u_vgt_mot, "motoring VGT position");
        CHECK(Y(&r, "u_egr") == u_egr_mot, "motoring EGR position");
        CHECK(Y(&r, "fuel_limit") == 3, "no fuel flagged");
        CHECK_REL(XD(&r, "x_I"), -6.0 / tau_bleed, 1e-14, 1e-9);
        CHECK(XD(&r, "x_vgt") == 0.0, "motoring: VGT integrator frozen");
        CHECK_REL(Y(&r, "M_ff"), -(p_me0f(1500) + p_me0g(1.5e5, 1e5)) * V_d / (4 * PI), 1e-12, 1.0);
        CHECK(at(&r, 1500, 0.0, 1.5e5, 200.0) == EDL_OK, "eval");
        CHECK(Y(&r, "u_delta") == 0.0, "M_demand 0: no fuel");
        CHECK(at(&r, 1500, -300.0, 1.5e5, 200.0) == EDL_OK, "eval");
        CHECK(Y(&r, "u_delta") == 0.0, "M_demand < 0: no fuel");
    }

    /* 6. VGT: analytic setpoint, sign, anti-windup. */
    {
        const double n = 1500, M = 1000.0, x_vgt = 60.0;
        X(&r, "x_I", 0.0);
        X(&r, "x_vgt", x_vgt);
        CHECK(at(&r, n, M, 1.6e5, M) == EDL_OK, "eval");
        double u = Y(&r, "u_delta");
        double p_set = lambda_set * AFs * R_a * T_im * 1e-6 * u * n_cyl / (eta_v * V_d);
        CHECK_REL(Y(&r, "p_im_set"), p_set, 1e-12, 1.0);
        CHECK(p_set > 1.6e5, "boost below its setpoint here (%g)", p_set);
        double ep = p_set - 1.6e5;
        CHECK_REL(Y(&r, "u_vgt"), x_vgt - K_p_vgt * ep, 1e-12, 1.0);
        CHECK(Y(&r, "u_vgt") < x_vgt, "boost low: vanes close");
        CHECK_REL(XD(&r, "x_vgt"), -K_i_vgt * ep, 1e-12, 1e-12);
        CHECK(XD(&r, "x_vgt") < 0, "boost low: integrator closes");
        CHECK(at(&r, n, M, p_set + 3e4, M) == EDL_OK, "eval");
        CHECK(XD(&r, "x_vgt") > 0 && Y(&r, "u_vgt") > x_vgt, "boost high: vanes open");
        /* at the closed end: clamped, no further integration; opening still integrates */
        X(&r, "x_vgt", u_vgt_min);
        CHECK(at(&r, n, M, 1.2e5, M) == EDL_OK, "eval");
        CHECK(Y(&r, "u_vgt") == u_vgt_min, "u_vgt clamped at u_vgt_min (%g)", Y(&r, "u_vgt"));
        CHECK(XD(&r, "x_vgt") == 0.0, "anti-windup at u_vgt_min");
        X(&r, "x_vgt", u_vgt_max);
        CHECK(at(&r, n, 100.0, 3.0e5, 100.0) == EDL_OK, "eval");
        CHECK(Y(&r, "u_vgt") == u_vgt_max, "u_vgt clamped at u_vgt_max");
        CHECK(XD(&r, "x_vgt") == 0.0, "anti-windup at u_vgt_max");
        /* setpoint floor p_amb + dp_im_set_min (default 0) at tiny fuel */
        CHECK_REL(Y(&r, "p_im_set"), fmax(1e5, lambda_set * AFs * R_a * T_im * 1e-6 *
                                                   Y(&r, "u_delta") * n_cyl / (eta_v * V_d)),
                  1e-12, 1.0);
    }

    /* 7. EGR schedule, air priority, throttle, injection. */
    {
        const double n = 1500;
        X(&r, "x_I", 0.0);
        /* part load (l < l_egr_full) with the boost at its setpoint: u_egr_pl */
        CHECK(at(&r, n, 300.0, 1.0e5, 300.0) == EDL_OK, "eval");
        double l = Y(&r, "u_delta") / u_delta_max, p_set = Y(&r, "p_im_set");
        CHECK(l < l_egr_full, "part load (%g)", l);
        CHECK(at(&r, n, 300.0, p_set, 300.0) == EDL_OK, "eval");
        l = Y(&r, "u_delta") / u_delta_max;
        CHECK_REL(Y(&r, "u_egr"), u_egr_pl, 1e-12, 1.0);
        CHECK_REL(Y(&r, "u_thr"), 100.0 - u_thr_close * (u_egr_pl / 100.0) * (1.0 - l / l_thr), 1e-12, 1.0);
        CHECK_REL(Y(&r, "phi_inj"), phi0 + dphi_n * (n / 1000.0 - 1.0) + dphi_l * l, 1e-12, 1.0);
        CHECK_REL(Y(&r, "theta_needle"), 6.0 * n * 1e-6 * Y(&r, "u_delta") / W_inj, 1e-12, 1.0);
        /* boost lagging by 1e4 Pa: the position scales by 1 - 1e4 / dp_egr_off */
        CHECK(at(&r, n, 300.0, Y(&r, "p_im_set") - 1e4, 300.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "u_egr"), u_egr_pl * (1.0 - 1e4 / dp_egr_off), 1e-6, 1.0);
        /* near full load (l >= l_egr_off): closed, throttle open */
        CHECK(at(&r, n, 2100.0, 4.0e5, 2100.0) == EDL_OK, "eval");
        CHECK(Y(&r, "u_delta") / u_delta_max >= l_egr_off, "high load (%g)", Y(&r, "u_delta"));
        CHECK(Y(&r, "u_egr") == 0.0, "EGR closed at full load (%g)", Y(&r, "u_egr"));
        CHECK(Y(&r, "u_thr") == 100.0, "throttle open at full load");
        /* between l_egr_full and l_egr_off: linear, times the air priority */
        CHECK(at(&r, n, 1000.0, 2.0e5, 1000.0) == EDL_OK, "eval");
        l = Y(&r, "u_delta") / u_delta_max;
        double f_p = 1.0 - (Y(&r, "p_im_set") - 2.0e5) / dp_egr_off;
        CHECK(l > l_egr_full && l < l_egr_off, "mid load (%g)", l);
        CHECK(f_p > 0.0 && f_p < 1.0, "boost lagging a little (%g)", f_p);
        CHECK_REL(Y(&r, "u_egr"), f_p * u_egr_pl * (l_egr_off - l) / (l_egr_off - l_egr_full), 1e-12, 1.0);
        /* near idle speed: linear in n between n_egr_lo and n_egr_hi */
        CHECK(at(&r, 650.0, 200.0, 1.0e5, 200.0) == EDL_OK, "eval");
        CHECK(Y(&r, "p_im_set") == 1.0e5, "setpoint at its floor p_amb");
        CHECK_REL(Y(&r, "u_egr"), u_egr_pl * (650.0 - n_egr_lo) / (n_egr_hi - n_egr_lo), 1e-12, 1.0);
        CHECK(XD(&r, "x_egr_I") == 0.0, "no EGR-fraction feedback without its map");
    }
    edl_harness_free(r.h);

    /* 8. Mapped boost setpoint and EGR-fraction feedback. */
    CHECK(make(&r, d, m, "p_im_set.csv", "x_egr_set.csv") == EDL_OK, "setup with maps");
    {
        const double n = 1500;
        X(&r, "x_I", 0.0);
        X(&r, "x_egr_I", 4.0);
        U(&r, "x_egr", 0.15);
        CHECK(at(&r, n, 700.0, 1.5e5, 700.0) == EDL_OK, "eval");
        double u = Y(&r, "u_delta");
        CHECK(u > 0 && u < 200, "inside the map (%g)", u);
        /* bilinear in the map: rows 1000/2000 rpm, columns 0/100/200 mg */
        int j = u < 100 ? 0 : 1;
        double c[3] = {0, 100, 200}, a = (u - c[j]) / 100.0;
        double z1[3] = {110000, 160000, 220000}, z2[3] = {120000, 190000, 280000};
        double lo = z1[j] + a * (z1[j + 1] - z1[j]), hi = z2[j] + a * (z2[j + 1] - z2[j]);
        CHECK_REL(Y(&r, "p_im_set"), lo + (n - 1000) / 1000 * (hi - lo), 1e-12, 1.0);
        CHECK_REL(XD(&r, "x_egr_I"), K_i_egr * (0.2 - 0.15), 1e-12, 1e-9);
        U(&r, "x_egr", 0.25);
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(XD(&r, "x_egr_I") < 0, "EGR fraction above its setpoint: valve closes");
        double u_egr_fb = Y(&r, "u_egr");
        U(&r, "x_egr", NAN);
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK(XD(&r, "x_egr_I") == 0.0, "x_egr unavailable: no feedback");
        CHECK_REL(u_egr_fb - Y(&r, "u_egr"), 4.0, 1e-12, 1.0);
    }
    edl_harness_free(r.h);

    /* 9. M_cut < 0: a zero torque demand (idle) gets the zero-torque fuel. */
    r.h = edl_harness_create(d, m, &tlog);
    P(&r, "M_cut", -50.0);
    CHECK(edl_harness_setup(r.h) == EDL_OK, "setup");
    r.u = edl_harness_u(r.h);
    r.x = edl_harness_x(r.h);
    X(&r, "x_I", 0.0);
    CHECK(at(&r, 600.0, 0.0, 1.0e5, 0.0) == EDL_OK, "eval");
    CHECK(Y(&r, "u_delta") > 0.0 && Y(&r, "fuel_limit") == 0, "idle fuel (%g)", Y(&r, "u_delta"));
    CHECK(fabs(Y(&r, "M_ff")) < 1e-9, "zero brake torque predicted (%g)", Y(&r, "M_ff"));
    CHECK(at(&r, 600.0, -60.0, 1.0e5, 0.0) == EDL_OK, "eval");
    CHECK(Y(&r, "u_delta") == 0.0, "below M_cut: fuel cut");
    edl_harness_free(r.h);

    /* 10. Refusals. */
    CHECK(make(&r, d, m, "p_im_set_bar.csv", NULL) == EDL_ERROR, "boost map in bar refused");
    edl_harness_free(r.h);
    r.h = edl_harness_create(d, m, &tlog);
    edl_harness_set_param(r.h, "u_vgt_min", 80.0);
    edl_harness_set_param(r.h, "u_vgt_max", 60.0);
    CHECK(edl_harness_setup(r.h) == EDL_ERROR, "u_vgt_min > u_vgt_max refused");
    edl_harness_free(r.h);
    CHECK(make(&r, d, m, NULL, NULL) == EDL_OK, "setup");
    U(&r, "n_e", 1500.0);
    U(&r, "p_im", 1.5e5);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_ERROR, "unconnected M_demand is an error");
    U(&r, "M_demand", 500.0);
    U(&r, "p_im", -10.0);
    CHECK(edl_harness_eval(r.h, 0.0) == EDL_DISCARD, "negative p_im: discard");
    edl_harness_free(r.h);

    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

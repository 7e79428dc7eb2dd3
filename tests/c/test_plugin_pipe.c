/* Unit test of plugins/pipe: edl.pipe and edl.pipe.dynamic.  Darcy-Weisbach
 * at a textbook point, the inverted law against the forward law (round trip,
 * also for n != 2 and inside the linear band), Dittus-Boelter at Re = 1e5,
 * the effectiveness law of the wall heat flow, energy and mass conservation
 * of the written flows, and the plug momentum balance of the dynamic pipe. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

#define PI 3.14159265358979323846

static edl_log tlog = {edl_log_stderr, NULL, 0};

typedef struct {
    edl_harness *h;
    edl_gas_state *a, *b;
    edl_gas_flow *fa, *fb;
    edl_heat_state *w;
    edl_heat_flow *fw;
    int pw;
} rig;

static int rig_make(rig *r, const edl_component_desc *d, const edl_medium *m, const char *heat,
                    const char *const *names, const double *vals, int n) {
    r->h = edl_harness_create(d, m, &tlog);
    if (!r->h) return -1;
    for (int i = 0; i < n; i++)
        if (edl_harness_set_param(r->h, names[i], vals[i])) return -1;
    if (heat && edl_harness_set_string(r->h, "heat_model", heat, NULL)) return -1;
    if (edl_harness_setup(r->h) != EDL_OK) return -1;
    int pa = edl_harness_port(r->h, "a"), pb = edl_harness_port(r->h, "b");
    r->pw = edl_harness_port(r->h, "wall");
    r->a = edl_harness_port_state(r->h, pa);
    r->b = edl_harness_port_state(r->h, pb);
    r->fa = edl_harness_port_flow(r->h, pa);
    r->fb = edl_harness_port_flow(r->h, pb);
    r->w = edl_harness_port_state(r->h, r->pw);
    r->fw = edl_harness_port_flow(r->h, r->pw);
    return 0;
}

static double out(edl_harness *h, const char *sym) {
    int i = edl_harness_output(h, sym);
    CHECK(i >= 0, "output %s missing", sym);
    return i >= 0 ? edl_harness_y(h)[i] : NAN;
}

static double mu_air(double T) { return 1.716e-5 * pow(T / 273.15, 1.5) * 383.55 / (T + 110.4); }
static double k_air(double T) { return 0.0241 * pow(T / 273.15, 1.5) * 467.15 / (T + 194.0); }

/* Exact zero sums of W and WX; H_a + H_b + Q = 0 (to rounding). */
static void check_balance(const rig *r, double Q) {
    CHECK(r->fa->W + r->fb->W == 0.0, "W sum %g", r->fa->W + r->fb->W);
    for (int i = 0; i < EDL_NSPECIES; i++)
        CHECK(r->fa->WX[i] + r->fb->WX[i] == 0.0, "WX[%d] sum", i);
    double Hs = fabs(r->fa->H) + fabs(Q) + 1e-300;
    CHECK(fabs(r->fa->H + r->fb->H + Q) <= 1e-12 * Hs, "energy: H_a + H_b + Q = %g", r->fa->H + r->fb->H + Q);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/pipe.so") == 0, "load pipe.so");
    const edl_component_desc *dp = edl_registry_find(reg, "edl.pipe");
    const edl_component_desc *dd = edl_registry_find(reg, "edl.pipe.dynamic");
    CHECK(dp && dd, "pipes registered");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    CHECK(m != NULL, "medium");
    if (!dp || !dd || !m) return check_done();
    double X[EDL_NSPECIES], Xe[EDL_NSPECIES];
    edl_preset_air(X);
    edl_preset_exhaust(1.4, 1.8, Xe);

    /* Darcy-Weisbach textbook point: f = 0.02, L = 10 m, d = 0.1 m, air
     * rho = 1.2 kg/m3, v = 10 m/s: dp = f L/d rho v^2/2 = 120 Pa,
     * W = rho v pi d^2/4 = 0.0942478 kg/s. */
    {
        const char *nm[] = {"f", "L", "d"};
        const double v[] = {0.02, 10.0, 0.1};
        rig r;
        CHECK(rig_make(&r, dp, m, NULL, nm, v, 3) == 0, "rig DW");
        edl_gas_state_set(m, r.a, 101325.0 + 120.0, 293.0, X);
        edl_gas_state_set(m, r.b, 101325.0, 293.0, X);
        r.a->rho = 1.2;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval DW");
        CHECK_REL(out(r.h, "W"), 0.0942478, 1e-6, 0.0);
        CHECK_REL(out(r.h, "dp"), 120.0, 1e-12, 0.0);
        check_balance(&r, 0.0);
        CHECK(r.fa->H == r.fa->W * r.a->h, "adiabatic: H = W h_up");
        /* reverse: b upstream */
        edl_gas_state_set(m, r.a, 101325.0, 293.0, X);
        edl_gas_state_set(m, r.b, 101325.0 + 120.0, 500.0, Xe);
        r.b->rho = 1.2;
        edl_harness_eval(r.h, 0.0);
        CHECK_REL(out(r.h, "W"), -0.0942478, 1e-6, 0.0);
        CHECK_REL(r.fa->WX[EDL_SP_CO2], r.fa->W * Xe[EDL_SP_CO2], 1e-15, 0.0);
        check_balance(&r, 0.0);
        edl_harness_free(r.h);
    }

    /* Round trip: the dynamic pipe's dp_fric(W) fed to the static pipe gives
     * W back; the dynamic pipe is at rest (dW/dt = 0) at that dp; and
     * dW/dt = (A/L)(dp - dp_fric) off it.  n = 2, n = 1.75, and a flow in the
     * linear band. */
    const double nvals[] = {2.0, 1.75};
    const double Wvals[] = {0.15, -0.04, 1e-4};
    for (int in = 0; in < 2; in++)
        for (int iw = 0; iw < 3; iw++) {
            const char *nm[] = {"f", "L", "d", "n", "W_init"};
            const double v[] = {0.03, 2.0, 0.04, nvals[in], Wvals[iw]};
            rig s, y;
            CHECK(rig_make(&y, dd, m, NULL, nm, v, 5) == 0, "rig dynamic");
            CHECK(rig_make(&s, dp, m, NULL, nm, v, 4) == 0, "rig static");
            CHECK(edl_harness_x(y.h)[0] == Wvals[iw], "W_init");
            double A = PI * 0.04 * 0.04 / 4.0;
            edl_gas_state_set(m, y.a, 1.5e5, 350.0, X);
            edl_gas_state_set(m, y.b, 1.5e5, 350.0, X);
            y.a->rho = y.b->rho = 1.7;
            edl_harness_eval(y.h, 0.0);
            double dpf = out(y.h, "dp_fric");
            CHECK(dpf * Wvals[iw] > 0.0, "friction opposes the flow");
            CHECK_REL(edl_harness_xdot(y.h)[0], -A / 2.0 * dpf, 1e-12, 0.0);
            /* static pipe at p_a - p_b = dp_fric */
            edl_gas_state_set(m, s.a, 1.5e5 + dpf, 350.0, X);
            edl_gas_state_set(m, s.b, 1.5e5, 350.0, X);
            s.a->rho = s.b->rho = 1.7;
            edl_harness_eval(s.h, 0.0);
            /* (1.5e5 + dpf) - 1.5e5 carries the rounding of 1.5e5 */
            CHECK_REL(out(s.h, "W"), Wvals[iw], 1e-12 + 4e-16 * 1.5e5 / fabs(dpf), 0.0);
            /* the dynamic pipe is at rest there */
            y.a->p = s.a->p;
            edl_harness_eval(y.h, 0.0);
            CHECK(fabs(edl_harness_xdot(y.h)[0]) <= 1e-9 * A / 2.0 * fabs(dpf), "at rest: dW/dt = %g",
                  edl_harness_xdot(y.h)[0]);
            /* forward law at the textbook form for |W| above the band */
            if (fabs(Wvals[iw]) > 1e-3) {
                double vel = fabs(Wvals[iw]) / (1.7 * A);
                CHECK_REL(fabs(dpf), 0.03 * 2.0 / 0.04 * 0.5 * 1.7 * pow(vel, nvals[in]), 1e-12, 0.0);
            }
            y.a->p += 100.0;
            edl_harness_eval(y.h, 0.0);
            CHECK_REL(edl_harness_xdot(y.h)[0], A / 2.0 * (y.a->p - y.b->p - dpf), 1e-9, 1e-9);
            check_balance(&y, 0.0);
            edl_harness_free(s.h);
            edl_harness_free(y.h);
        }

    /* Dittus-Boelter at Re = 1e5: Nu = 0.023 Re^0.8 Pr^b; the textbook value
     * at Pr = 0.7, b = 0.4 is 199.42 (0.023 * 1e5^0.8 * 0.7^0.4).  Air at
     * 300 K, d = 0.05 m: W from Re, dp from the Darcy-Weisbach law. */
    {
        const double d = 0.05, L = 3.0, f = 0.02, T_in = 300.0, Re = 1e5;
        const char *nm[] = {"f", "L", "d"};
        const double v[] = {f, L, d};
        rig r;
        CHECK(rig_make(&r, dp, m, "dittus_boelter", nm, v, 3) == 0, "rig DB");
        double A = PI * d * d / 4.0, mu = mu_air(T_in), k = k_air(T_in);
        double W = Re * A * mu / d;
        edl_gas_state_set(m, r.b, 1e5, 600.0, X);
        edl_gas_state_set(m, r.a, 1e5, T_in, X);
        double vel = W / (r.a->rho * A); /* rho of the node at 1e5 Pa kept */
        r.a->p = 1e5 + f * L / d * 0.5 * r.a->rho * vel * vel;
        r.w->T = 400.0; /* gas heated: b = 0.4 */
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval DB");
        double Wout = out(r.h, "W");
        CHECK_REL(Wout, W, 1e-6, 0.0);
        double Re_o = out(r.h, "Re"), Pr = mu * r.a->cp / k;
        CHECK_REL(Re_o, Re * Wout / W, 1e-12, 0.0);
        CHECK(Pr > 0.69 && Pr < 0.72, "Pr of air at 300 K %g", Pr);
        CHECK_REL(out(r.h, "Nu") * pow(0.7 / Pr, 0.4) * pow(Re / Re_o, 0.8), 199.42, 1e-4, 0.0);
        double hA = out(r.h, "Nu") * k / d * PI * d * L;
        CHECK_REL(out(r.h, "hA"), hA, 1e-12, 0.0);
        double Wcp = Wout * r.a->cp, Q = Wcp * (1.0 - exp(-hA / Wcp)) * (400.0 - T_in);
        CHECK_REL(out(r.h, "Q"), Q, 1e-12, 0.0);
        CHECK_REL(r.fw->Q, Q, 1e-12, 0.0);
        CHECK_REL(out(r.h, "T_out"), T_in + Q / Wcp, 1e-12, 0.0);
        check_balance(&r, Q);
        /* gas cooled: b = 0.3 */
        r.w->T = 250.0;
        edl_harness_eval(r.h, 0.0);
        CHECK_REL(out(r.h, "Nu"), 0.023 * pow(Re_o, 0.8) * pow(Pr, 0.3), 1e-12, 0.0);
        CHECK(out(r.h, "Q") < 0.0 && out(r.h, "T_out") > 250.0 && out(r.h, "T_out") < T_in, "cooling");
        check_balance(&r, out(r.h, "Q"));
        /* wall port open: adiabatic */
        edl_harness_port_connect(r.h, r.pw, 0);
        edl_harness_eval(r.h, 0.0);
        CHECK(out(r.h, "Q") == 0.0, "open wall port: no heat");
        check_balance(&r, 0.0);
        edl_harness_free(r.h);
    }

    /* Constant hA, reverse flow: the heat enters the stream leaving at a. */
    {
        const char *nm[] = {"hA"};
        const double v[] = {25.0};
        rig r;
        CHECK(rig_make(&r, dp, m, "constant", nm, v, 1) == 0, "rig const");
        edl_gas_state_set(m, r.a, 1.0e5, 300.0, X);
        edl_gas_state_set(m, r.b, 1.02e5, 700.0, Xe);
        r.w->T = 350.0;
        edl_harness_eval(r.h, 0.0);
        double W = out(r.h, "W"), Wcp = -W * r.b->cp;
        CHECK(W < 0.0, "reverse flow");
        double Q = Wcp * (1.0 - exp(-25.0 / Wcp)) * (350.0 - 700.0);
        CHECK_REL(out(r.h, "Q"), Q, 1e-12, 0.0);
        CHECK_REL(r.fb->H, -W * r.b->h, 1e-15, 0.0);
        CHECK_REL(r.fa->H, W * r.b->h - Q, 1e-12, 0.0);
        check_balance(&r, Q);
        edl_harness_free(r.h);
    }

    /* A heat model that does not exist is refused. */
    {
        edl_harness *h = edl_harness_create(dp, m, &tlog);
        edl_log quiet = {NULL, NULL, 0};
        edl_harness_free(h);
        h = edl_harness_create(dp, m, &quiet);
        edl_harness_set_string(h, "heat_model", "gnielinski", NULL);
        CHECK(edl_harness_setup(h) == EDL_ERROR, "unknown heat_model refused");
        CHECK(quiet.nerrors > 0, "refusal logged");
        edl_harness_free(h);
    }

    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

/* Unit test of plugins/volume: edl.volume, edl.volume.wall, edl.volume.im.
 * Initial state against the ideal-gas law and the medium's u = h - R T; T
 * recovered from U (NASA7 and linear-cp media); derivatives equal to the
 * prescribed inflow exactly; heat ports; refusal of non-physical states;
 * the species map of the intake-manifold port (O2 and total mass kept, lean
 * exhaust recovered exactly); and a closed network of two volumes and an
 * orifice integrated through the harness, conserving mass, species and
 * energy. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

static edl_log tlog = {edl_log_stderr, NULL, 0};
static const char *const species[EDL_NSPECIES] = {"N2", "O2", "CO2", "H2O", "Ar", "NOx", "soot", "HC", "CO"};

static double out(edl_harness *h, const char *sym) {
    int i = edl_harness_output(h, sym);
    CHECK(i >= 0, "output %s missing", sym);
    return i >= 0 ? edl_harness_y(h)[i] : NAN;
}

static edl_harness *make(const edl_component_desc *d, const edl_medium *m, const char *comp,
                         const char *const *names, const double *vals, int n) {
    edl_harness *h = edl_harness_create(d, m, &tlog);
    if (!h) return NULL;
    for (int i = 0; i < n; i++) CHECK(edl_harness_set_param(h, names[i], vals[i]) == 0, "param %s", names[i]);
    if (comp) edl_harness_set_string(h, "composition", comp, NULL);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup %s", d->id);
    return h;
}

/* The species-mass and U state indices by symbol. */
static void state_index(edl_harness *h, int *im, int *iU) {
    char name[16];
    for (int i = 0; i < EDL_NSPECIES; i++) {
        snprintf(name, sizeof name, "m_%s", species[i]);
        im[i] = edl_harness_state(h, name);
        CHECK(im[i] >= 0, "state %s", name);
    }
    *iU = edl_harness_state(h, "U");
    CHECK(*iU >= 0, "state U");
}

/* Set the states to mass m of composition X at temperature T. */
static void set_gas(edl_harness *h, const edl_medium *med, double mass, double T, const double *X) {
    int im[EDL_NSPECIES], iU;
    state_index(h, im, &iU);
    double *x = edl_harness_x(h);
    for (int i = 0; i < EDL_NSPECIES; i++) x[im[i]] = mass * X[i];
    x[iU] = mass * (edl_medium_h(med, T, X) - edl_medium_R(med, X) * T);
}

static void test_volume(const edl_component_desc *d, const edl_medium *m, const edl_medium *mlin) {
    double Xa[EDL_NSPECIES], Xe[EDL_NSPECIES];
    edl_preset_air(Xa);
    edl_preset_exhaust(1.3, 1.8, Xe);
    const double V = 0.01, p0 = 5e5, T0 = 300.0;
    const char *nm[] = {"V", "p_init", "T_init", "hA"};
    const double v[] = {V, p0, T0, 5.0};
    edl_harness *h = make(d, m, "air", nm, v, 4);
    if (!h) return;
    int im[EDL_NSPECIES], iU;
    state_index(h, im, &iU);
    const double *x = edl_harness_x(h), *xd = edl_harness_xdot(h), *nom = edl_harness_nominal(h);
    double R = edl_medium_R(m, Xa), mass = p0 * V / (R * T0);
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK_REL(x[im[i]], mass * Xa[i], 1e-14, 1e-300);
    CHECK_REL(x[iU], mass * (edl_medium_h(m, T0, Xa) - R * T0), 1e-14, 0.0);
    CHECK_REL(nom[im[EDL_SP_NOX]], mass, 1e-14, 0.0);
    CHECK(nom[iU] > 0.5 * mass * 700 * T0 && nom[iU] < mass * 750 * T0, "U nominal m cv T: %g", nom[iU]);

    int pg = edl_harness_port(h, "port"), ph = edl_harness_port(h, "heat");
    edl_gas_state *s = edl_harness_port_state(h, pg);
    edl_gas_flow *f = edl_harness_port_flow(h, pg);
    edl_heat_state *hs = edl_harness_port_state(h, ph);
    edl_heat_flow *hf = edl_harness_port_flow(h, ph);
    hs->T = T0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK_REL(out(h, "T"), T0, 1e-9, 0.0);
    CHECK_REL(out(h, "p"), p0, 1e-9, 0.0);
    CHECK_REL(out(h, "m"), mass, 1e-14, 0.0);
    CHECK_REL(out(h, "rho"), mass / V, 1e-14, 0.0);
    CHECK_REL(out(h, "X_O2"), Xa[EDL_SP_O2], 1e-14, 0.0);
    CHECK_REL(out(h, "X_CO2"), Xa[EDL_SP_CO2], 1e-14, 0.0);
    CHECK_REL(s->p, p0, 1e-9, 0.0);
    CHECK_REL(s->T, T0, 1e-9, 0.0);
    CHECK_REL(s->h, edl_medium_h(m, T0, Xa), 1e-9, 1e3);
    CHECK_REL(s->cp, edl_medium_cp(m, T0, Xa), 1e-9, 0.0);
    CHECK_REL(s->R, R, 1e-14, 0.0);
    CHECK_REL(s->rho, mass / V, 1e-14, 0.0);
    CHECK_REL(s->h - s->R * s->T, x[iU] / mass, 1e-12, 1e4); /* h - R T = u */
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK_REL(s->X[i], Xa[i], 1e-14, 1e-300);

    /* Prescribed inflow (host-summed flow into the node): exhaust at 600 K. */
    const double W = 0.02;
    f->W = W;
    f->H = W * edl_medium_h(m, 600.0, Xe);
    for (int i = 0; i < EDL_NSPECIES; i++) f->WX[i] = W * Xe[i];
    f->WX[EDL_SP_NOX] = 1e-5; /* traces are carried */
    edl_harness_port_connect(h, ph, 0);
    edl_harness_eval(h, 0.0);
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK(xd[im[i]] == f->WX[i], "dm_%s/dt = inflow", species[i]);
    CHECK(xd[iU] == f->H, "dU/dt = H exactly: %g vs %g", xd[iU], f->H);
    CHECK(out(h, "Q") == 0.0, "heat port open: no heat");
    /* heat port: Q = hA (T_wall - T) */
    edl_harness_port_connect(h, ph, 1);
    hs->T = 400.0;
    edl_harness_eval(h, 0.0);
    CHECK_REL(hf->Q, 5.0 * (400.0 - T0), 1e-9, 0.0);
    CHECK_REL(xd[iU], f->H + 5.0 * (400.0 - T0), 1e-12, 0.0);

    /* T from U for other states and media. */
    const double Ts[] = {250.0, 850.0, 1900.0};
    for (int k = 0; k < 3; k++) {
        set_gas(h, m, 0.07, Ts[k], Xe);
        CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval T %g", Ts[k]);
        CHECK_REL(out(h, "T"), Ts[k], 1e-9, 0.0);
        CHECK_REL(out(h, "p"), 0.07 * edl_medium_R(m, Xe) * Ts[k] / V, 1e-9, 0.0);
    }
    edl_harness *hl = make(d, mlin, "exhaust", nm, v, 3);
    for (int k = 0; k < 3 && hl; k++) {
        set_gas(hl, mlin, 0.05, Ts[k], Xa);
        CHECK(edl_harness_eval(hl, 0.0) == EDL_OK, "eval linear_cp T %g", Ts[k]);
        CHECK_REL(out(hl, "T"), Ts[k], 1e-9, 0.0);
    }
    edl_harness_free(hl);

    /* Not physical: no mass, or an energy far below any gas temperature. */
    double *xw = edl_harness_x(h);
    for (int i = 0; i < EDL_NSPECIES; i++) xw[im[i]] = 0.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_DISCARD, "zero mass: DISCARD");
    set_gas(h, m, 0.05, 300.0, Xa);
    xw[iU] -= 0.05 * 1000.0 * 400.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_DISCARD, "T < 0: DISCARD");
    edl_harness_free(h);

    /* Initial exhaust composition = the media preset. */
    const char *nm2[] = {"lambda", "y_HC"};
    const double v2[] = {1.3, 1.8};
    h = make(d, m, "exhaust", nm2, v2, 2);
    edl_harness_eval(h, 0.0);
    CHECK_REL(out(h, "X_CO2"), Xe[EDL_SP_CO2], 1e-12, 0.0);
    CHECK_REL(out(h, "X_O2"), Xe[EDL_SP_O2], 1e-12, 0.0);
    CHECK_REL(out(h, "T"), 298.15, 1e-9, 0.0);
    edl_harness_free(h);
    edl_log quiet = {NULL, NULL, 0};
    h = edl_harness_create(d, m, &quiet);
    edl_harness_set_string(h, "composition", "steam", NULL);
    CHECK(edl_harness_setup(h) == EDL_ERROR && quiet.nerrors > 0, "unknown composition refused");
    edl_harness_free(h);
}

static void test_wall(const edl_component_desc *d, const edl_medium *m) {
    double Xa[EDL_NSPECIES];
    edl_preset_air(Xa);
    const char *nm[] = {"V", "p_init", "T_init", "C_w", "hA_gw", "T_w_init"};
    const double v[] = {0.005, 2e5, 300.0, 500.0, 20.0, 350.0};
    edl_harness *h = make(d, m, "air", nm, v, 6);
    if (!h) return;
    int im[EDL_NSPECIES], iU, iT = edl_harness_state(h, "T_w");
    state_index(h, im, &iU);
    const double *x = edl_harness_x(h), *xd = edl_harness_xdot(h);
    CHECK(iT >= 0 && x[iT] == 350.0, "T_w initial");
    int pw = edl_harness_port(h, "wall"), pg = edl_harness_port(h, "port");
    edl_gas_flow *f = edl_harness_port_flow(h, pg);
    memset(f, 0, sizeof *f);
    f->H = 123.0;
    ((edl_heat_flow *)edl_harness_port_flow(h, pw))->Q = 30.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval wall");
    CHECK(((edl_heat_state *)edl_harness_port_state(h, pw))->T == 350.0, "wall node T = T_w");
    double T = out(h, "T"), Qgw = 20.0 * (350.0 - T);
    CHECK_REL(T, 300.0, 1e-9, 0.0);
    CHECK_REL(out(h, "Q_gw"), Qgw, 1e-12, 0.0);
    CHECK_REL(xd[iU], 123.0 + Qgw, 1e-12, 0.0);
    CHECK_REL(xd[iT], (30.0 - Qgw) / 500.0, 1e-12, 0.0);
    /* energy: gas + wall gain exactly H + Q_wall */
    CHECK_REL(xd[iU] + 500.0 * xd[iT], 123.0 + 30.0, 1e-12, 0.0);
    edl_harness_free(h);
}

static void test_im(const edl_component_desc *d, const edl_medium *m) {
    double Xa[EDL_NSPECIES], Xst[EDL_NSPECIES], Xe[EDL_NSPECIES];
    edl_preset_air(Xa);
    edl_preset_exhaust(1.0, 1.8, Xst);
    edl_preset_exhaust(1.6, 1.8, Xe);
    const char *nm[] = {"V", "p_init", "T_init"};
    const double v[] = {0.02, 1.5e5, 300.0};
    edl_harness *h = make(d, m, "air", nm, v, 3);
    if (!h) return;
    int im[EDL_NSPECIES], iU;
    state_index(h, im, &iU);
    const double *xd = edl_harness_xdot(h);
    int pm = edl_harness_port(h, "port"), pr = edl_harness_port(h, "in_air_burned");
    edl_gas_flow *fm = edl_harness_port_flow(h, pm), *fr = edl_harness_port_flow(h, pr);
    edl_gas_state *sr = edl_harness_port_state(h, pr);
    memset(fm, 0, sizeof *fm);
    memset(fr, 0, sizeof *fr);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval im");
    /* the representation port: X[O2] of the gas, the rest as N2 */
    double Xr[EDL_NSPECIES] = {0};
    Xr[EDL_SP_O2] = Xa[EDL_SP_O2];
    Xr[EDL_SP_N2] = 1.0 - Xa[EDL_SP_O2];
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK_REL(sr->X[i], Xr[i], 1e-14, 1e-300);
    CHECK_REL(sr->p, 1.5e5, 1e-9, 0.0);
    CHECK_REL(sr->T, 300.0, 1e-9, 0.0);
    CHECK_REL(sr->h, edl_medium_h(m, 300.0, Xr), 1e-9, 1e3);
    CHECK_REL(sr->rho * sr->R * sr->T, sr->p, 1e-14, 0.0);

    /* Inflow of X_O = 0.15 at 500 K in the representation. */
    const double W = 0.01, XO = 0.15;
    double Xin[EDL_NSPECIES] = {0};
    Xin[EDL_SP_O2] = XO;
    Xin[EDL_SP_N2] = 1.0 - XO;
    fr->W = W;
    fr->H = W * edl_medium_h(m, 500.0, Xin);
    for (int i = 0; i < EDL_NSPECIES; i++) fr->WX[i] = W * Xin[i];
    edl_harness_eval(h, 0.0);
    double xb = 1.0 - XO / Xa[EDL_SP_O2], Xmap[EDL_NSPECIES], sum = 0.0;
    for (int i = 0; i < EDL_NSPECIES; i++) {
        Xmap[i] = (1.0 - xb) * Xa[i] + xb * Xst[i];
        CHECK_REL(xd[im[i]], W * Xmap[i], 1e-12, 1e-20);
        sum += xd[im[i]];
    }
    CHECK_REL(xd[im[EDL_SP_O2]], W * XO, 1e-12, 0.0);
    CHECK_REL(sum, W, 1e-14, 0.0);
    CHECK_REL(xd[iU], W * edl_medium_h(m, 500.0, Xmap), 1e-9, 0.0);
    /* plus a flow at the main port: the two add */
    fm->W = 0.003;
    fm->H = 0.003 * edl_medium_h(m, 320.0, Xa);
    for (int i = 0; i < EDL_NSPECIES; i++) fm->WX[i] = 0.003 * Xa[i];
    edl_harness_eval(h, 0.0);
    CHECK_REL(xd[im[EDL_SP_O2]], W * XO + 0.003 * Xa[EDL_SP_O2], 1e-12, 0.0);
    CHECK_REL(xd[iU], W * edl_medium_h(m, 500.0, Xmap) + fm->H, 1e-9, 0.0);
    memset(fm, 0, sizeof *fm);

    /* Lean exhaust in the representation maps back to itself (element balance). */
    Xin[EDL_SP_O2] = Xe[EDL_SP_O2];
    Xin[EDL_SP_N2] = 1.0 - Xe[EDL_SP_O2];
    fr->H = W * edl_medium_h(m, 700.0, Xin);
    for (int i = 0; i < EDL_NSPECIES; i++) fr->WX[i] = W * Xin[i];
    edl_harness_eval(h, 0.0);
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK_REL(xd[im[i]], W * Xe[i], 1e-12, 1e-20);
    CHECK_REL(xd[iU], W * edl_medium_h(m, 700.0, Xe), 1e-9, 0.0);

    /* Outflow through the representation port leaves with the volume's gas. */
    fr->W = -W;
    fr->H = -W * sr->h;
    for (int i = 0; i < EDL_NSPECIES; i++) fr->WX[i] = -W * sr->X[i];
    edl_harness_eval(h, 0.0);
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK_REL(xd[im[i]], -W * Xa[i], 1e-12, 1e-20);
    CHECK_REL(xd[iU], -W * edl_medium_h(m, 300.0, Xa), 1e-9, 1e-3);
    /* port left open: only the main port counts */
    edl_harness_port_connect(h, pr, 0);
    edl_harness_eval(h, 0.0);
    for (int i = 0; i < EDL_NSPECIES; i++) CHECK(xd[im[i]] == 0.0, "open port: no flow");
    edl_harness_free(h);
}

/* Two volumes and an orifice wired by hand (what the host does):
 * volumes' outputs -> orifice port states -> orifice flows, negated ->
 * volume node flows -> derivatives; explicit Euler. */
static void test_network(const edl_component_desc *dv, const edl_component_desc *dor, const edl_medium *m) {
    const char *nm[] = {"V", "p_init", "T_init"};
    const double va[] = {0.01, 5e5, 300.0}, vb[] = {0.02, 1e5, 300.0};
    edl_harness *a = make(dv, m, "air", nm, va, 3), *b = make(dv, m, "exhaust", nm, vb, 3);
    edl_harness *o = edl_harness_create(dor, m, &tlog);
    if (!a || !b || !o) return;
    edl_harness_set_param(o, "A", 2e-5);
    edl_harness_set_param(o, "Cd", 0.8);
    CHECK(edl_harness_setup(o) == EDL_OK, "orifice setup");
    edl_harness_port_connect(a, 1, 0);
    edl_harness_port_connect(b, 1, 0);
    int n = 10; /* 9 masses + U */
    double *xa = edl_harness_x(a), *xb = edl_harness_x(b);
    double tot0[10];
    for (int i = 0; i < n; i++) tot0[i] = xa[i] + xb[i];
    edl_gas_flow *fa = edl_harness_port_flow(a, 0), *fb = edl_harness_port_flow(b, 0);
    memset(fa, 0, sizeof *fa);
    memset(fb, 0, sizeof *fb);
    const double dt = 2e-4;
    double dp_first = 0.0, dp_last = 0.0, Tb_max = 0.0;
    int ip = edl_harness_output(a, "p"), iT = edl_harness_output(a, "T");
    for (int k = 0; k < 15000; k++) {
        if (edl_harness_eval(a, k * dt) != EDL_OK || edl_harness_eval(b, k * dt) != EDL_OK) {
            CHECK(0, "volume eval at step %d", k);
            break;
        }
        *(edl_gas_state *)edl_harness_port_state(o, 0) = *(edl_gas_state *)edl_harness_port_state(a, 0);
        *(edl_gas_state *)edl_harness_port_state(o, 1) = *(edl_gas_state *)edl_harness_port_state(b, 0);
        edl_harness_eval(o, k * dt);
        const edl_gas_flow *oa = edl_harness_port_flow(o, 0), *ob = edl_harness_port_flow(o, 1);
        fa->W = -oa->W; fa->H = -oa->H;
        fb->W = -ob->W; fb->H = -ob->H;
        for (int i = 0; i < EDL_NSPECIES; i++) { fa->WX[i] = -oa->WX[i]; fb->WX[i] = -ob->WX[i]; }
        edl_harness_eval(a, k * dt);
        edl_harness_eval(b, k * dt);
        double dp = edl_harness_y(a)[ip] - edl_harness_y(b)[ip];
        if (k == 0) dp_first = dp;
        dp_last = dp;
        if (edl_harness_y(b)[iT] > Tb_max) Tb_max = edl_harness_y(b)[iT];
        const double *da = edl_harness_xdot(a), *db = edl_harness_xdot(b);
        for (int i = 0; i < n; i++) { xa[i] += dt * da[i]; xb[i] += dt * db[i]; }
    }
    for (int i = 0; i < n; i++)
        CHECK_REL(xa[i] + xb[i], tot0[i], 1e-12, i == 9 ? fabs(tot0[9]) : 1e-9);
    CHECK_REL(dp_first, 4e5, 1e-9, 0.0);
    CHECK(fabs(dp_last) < 1e-3 * dp_first, "pressures equalise: dp %g", dp_last);
    CHECK(out(a, "T") < 290.0 && Tb_max > 310.0, "expansion cools a, compression heats b: %g, %g",
          out(a, "T"), Tb_max);
    CHECK(out(b, "X_O2") > 0.0 && out(b, "X_O2") < edl_harness_y(a)[edl_harness_output(a, "X_O2")],
          "air mixes into the exhaust");
    edl_harness_free(a);
    edl_harness_free(b);
    edl_harness_free(o);
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/volume.so") == 0, "load volume.so");
    CHECK(edl_registry_load_file(reg, "build/plugins/orifice.so") == 0, "load orifice.so");
    const edl_component_desc *dv = edl_registry_find(reg, "edl.volume");
    const edl_component_desc *dw = edl_registry_find(reg, "edl.volume.wall");
    const edl_component_desc *di = edl_registry_find(reg, "edl.volume.im");
    const edl_component_desc *dor = edl_registry_find(reg, "edl.orifice");
    CHECK(dv && dw && di && dor, "components registered");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    edl_medium *ml = sd ? edl_medium_create(sd, EDL_MEDIUM_LINEAR_CP, &tlog) : NULL;
    CHECK(m && ml, "media");
    if (!dv || !dw || !di || !dor || !m || !ml) return check_done();
    test_volume(dv, m, ml);
    test_wall(dw, m);
    test_im(di, m);
    test_network(dv, dor, m);
    edl_medium_free(m);
    edl_medium_free(ml);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

/* Unit test of plugins/we2011: the components of the Wahlstrom & Eriksson
 * (2011) reference engine driven through the harness with the published
 * parameters (data/engines/we2011/we2011_scania13l_parameters.csv).
 *
 * Every expected value is computed here from the model's equations
 * (Wahlstrom & Eriksson 2011, as in the sources' header comments),
 * transcribed a second time independently of the plugin, and at the
 * published steady states the components are also checked against the
 * published table: W_c, W_egr, M_e,
 * W_ei = W_c + W_egr, W_t = W_c + W_f, P_t eta_m = P_c, and every state
 * derivative of the assembled balances close to zero.  The actuators are
 * checked against the closed-form step responses. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

#define PI 3.14159265358979323846
#define PARAMS "data/engines/we2011/we2011_scania13l_parameters.csv"

static edl_log tlog = {edl_log_stderr, NULL, 0};

/* ---- the parameter file: name,value[ value...],unit,description ---------- */
#define MAXPAR 128
static struct { char name[32]; double v[4]; int n; } par[MAXPAR];
static int npar;

static int load_params(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    char line[1024];
    int header = 1;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || line[0] == '\n') continue;
        if (header) { header = 0; continue; }
        char *c1 = strchr(line, ',');
        if (!c1 || npar == MAXPAR) continue;
        *c1 = 0;
        snprintf(par[npar].name, sizeof par[npar].name, "%.31s", line);
        char *s = c1 + 1, *end;
        par[npar].n = 0;
        while (par[npar].n < 4) {
            double v = strtod(s, &end);
            if (end == s) break;
            par[npar].v[par[npar].n++] = v;
            s = end;
        }
        npar++;
    }
    fclose(f);
    return 0;
}

/* Element i of parameter name (vectors are space-separated in the file). */
static double PV(const char *name, int i) {
    for (int k = 0; k < npar; k++)
        if (!strcmp(par[k].name, name)) {
            CHECK(i < par[k].n, "parameter %s has no element %d", name, i);
            return i < par[k].n ? par[k].v[i] : NAN;
        }
    CHECK(0, "parameter %s missing from %s", name, PARAMS);
    return NAN;
}
static double P(const char *name) { return PV(name, 0); }

/* Component parameter symbol <- file parameter (element). */
typedef struct { const char *sym, *file; int i; } pmap;

static edl_harness *make(const edl_component_desc *d, const edl_medium *m, const pmap *map,
                         int n) {
    edl_harness *h = edl_harness_create(d, m, &tlog);
    CHECK(h != NULL, "harness for %s", d->id);
    if (!h) return NULL;
    for (int k = 0; k < n; k++)
        CHECK(edl_harness_set_param(h, map[k].sym, PV(map[k].file, map[k].i)) == 0,
              "%s.%s", d->id, map[k].sym);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup %s", d->id);
    return h;
}

static double out(edl_harness *h, const char *sym) {
    int i = edl_harness_output(h, sym);
    if (i < 0) CHECK(0, "output %s missing", sym);
    return i >= 0 ? edl_harness_y(h)[i] : NAN;
}
static void set_in(edl_harness *h, const char *sym, double v) {
    int i = edl_harness_input(h, sym);
    if (i < 0) CHECK(0, "input %s missing", sym);
    if (i >= 0) edl_harness_u(h)[i] = v;
}
static edl_gas_state *gas_state(edl_harness *h, const char *port) {
    return edl_harness_port_state(h, edl_harness_port(h, port));
}
static edl_gas_flow *gas_flow(edl_harness *h, const char *port) {
    return edl_harness_port_flow(h, edl_harness_port(h, port));
}
/* A node of the WE2011 world seen by a FLOW port: oxygen and nitrogen. */
static void set_gas(edl_harness *h, const char *port, double p, double T, double X_O,
                    double R, double cp) {
    edl_gas_state *s = gas_state(h, port);
    memset(s, 0, sizeof *s);
    s->p = p;
    s->T = T;
    s->R = R;
    s->cp = cp;
    s->h = cp * T;
    s->rho = p / (R * T);
    s->X[EDL_SP_O2] = X_O;
    s->X[EDL_SP_N2] = 1.0 - X_O;
}
static void set_w(edl_harness *h, const char *port, double w) {
    ((edl_shaft_state *)edl_harness_port_state(h, edl_harness_port(h, port)))->w = w;
}
static double tau_of(edl_harness *h, const char *port) {
    return ((edl_shaft_flow *)edl_harness_port_flow(h, edl_harness_port(h, port)))->tau;
}

/* ---- the model's equations, transcribed for the test ----------------------- */
typedef struct {
    double eta_vol, W_ei, W_f, W_eo, lambda_O, X_Oe, M_e, x_r, T_1, T_e, T_em;
} cyl_ref;

/* One pass of the Seiliger map (x_r, T_1) -> (x_r', T_1'), with T_e. */
static void seiliger(double PI_e, double W_f, double W_eo, double T_im, double x_r, double T_1,
                     double *x_r_new, double *T_1_new, double *T_e) {
    double ga = P("gamma_a"), r_c = P("r_c"), x_cv = P("x_cv"), c_va = P("c_va"),
           c_pa = P("c_pa");
    double q_in = W_f * P("q_HV") * (1 - x_r) / W_eo;
    double x_p = 1 + q_in * x_cv / (c_va * T_1 * pow(r_c, ga - 1));
    double x_v = 1 + q_in * (1 - x_cv) / (c_pa * (q_in * x_cv / c_va + T_1 * pow(r_c, ga - 1)));
    double xr = pow(PI_e, 1 / ga) * pow(x_p, -1 / ga) / (r_c * x_v);
    xr = xr < 0 ? 0 : xr > 1 ? 1 : xr;
    double Te = P("eta_sc") * pow(PI_e, 1 - 1 / ga) * pow(r_c, 1 - ga) * pow(x_p, 1 / ga - 1) *
                (q_in * ((1 - x_cv) / c_pa + x_cv / c_va) + T_1 * pow(r_c, ga - 1));
    if (Te > 1500) Te = 1500;
    double T1 = xr * Te + (1 - xr) * T_im;
    *x_r_new = xr;
    *T_1_new = T1 < 273 ? 273 : T1;
    *T_e = Te;
}

static double pipe_T_em(double T_e, double W_eo) {
    double T_w = P("T_w");
    return T_w + (T_e - T_w) * exp(-P("h_tot") * PI * P("d_pipe") * P("l_pipe") * P("n_pipe") /
                                   (W_eo * P("c_pe")));
}

static cyl_ref cylinder_ref(double p_im, double p_em, double X_Oim, double n_e, double u_d) {
    cyl_ref r;
    double T_im = P("T_im"), n_cyl = P("n_cyl");
    r.eta_vol = PV("c_volVec", 0) * sqrt(p_im) + PV("c_volVec", 1) * sqrt(n_e) + PV("c_volVec", 2);
    r.W_ei = r.eta_vol * p_im * n_e * P("V_d") / (120 * P("R_a") * T_im);
    r.W_f = 1e-6 * u_d * n_e * n_cyl / 120;
    r.W_eo = r.W_f + r.W_ei;
    r.lambda_O = r.W_ei * X_Oim / (r.W_f * P("AFs") * P("X_Oc"));
    r.X_Oe = (r.W_ei * X_Oim - r.W_f * P("AFs") * P("X_Oc")) / r.W_eo;
    if (r.X_Oe < 0) r.X_Oe = 0;
    double W_ig = P("eta_igch") * (r.lambda_O < 1 ? r.lambda_O : 1) *
                  (1 - pow(P("r_c"), 1 - P("gamma_c"))) * u_d * 1e-6 * P("q_HV") * n_cyl;
    double W_p = P("V_d") * (p_em - p_im);
    double nk = n_e / 1000;
    double W_fric = P("V_d") * 1e5 *
                    (PV("c_fricVec", 0) * nk * nk + PV("c_fricVec", 1) * nk + PV("c_fricVec", 2));
    r.M_e = (W_ig - W_p - W_fric) / (4 * PI);
    double xr = P("x_r_Init"), T1 = P("T_1_Init"), xr1, T11;
    for (int k = 0; k < 200; k++) {
        seiliger(p_em / p_im, r.W_f, r.W_eo, T_im, xr, T1, &xr1, &T11, &r.T_e);
        double d = T11 - T1;
        xr = xr1;
        T1 = T11;
        if (fabs(d) < 1e-12) break;
    }
    r.x_r = xr;
    r.T_1 = T1;
    r.T_em = pipe_T_em(r.T_e, r.W_eo);
    return r;
}

static double egr_ref(double p_im, double p_em, double T_em, double u) {
    double c1 = PV("c_egr", 0), c2 = PV("c_egr", 1), c3 = PV("c_egr", 2), PIo = P("PI_egropt");
    double ut = u < -c2 / (2 * c1) ? u : -c2 / (2 * c1);
    double f = c1 * ut * ut + c2 * ut + c3;
    if (f < 0) f = 0;
    double PIe = p_im / p_em;
    PIe = PIe < PIo ? PIo : PIe > 1 ? 1 : PIe;
    double PSI = 1 - pow((1 - PIe) / (1 - PIo) - 1, 2);
    return P("A_egrmax") * f * p_em * PSI / sqrt(T_em * P("R_e"));
}

typedef struct { double W_t, PI_t, BSR, eta_tm, f_vgt, P_t; } turb_ref;
static turb_ref turbine_ref(double p_em, double T_em, double w_t, double u) {
    turb_ref r;
    double ge = P("gamma_e"), c_pe = P("c_pe");
    r.PI_t = P("p_amb") / p_em;
    if (r.PI_t > 0.9999) r.PI_t = 0.9999;
    double z = 1 - pow(r.PI_t, 1 - 1 / ge);
    r.BSR = P("R_t") * w_t / sqrt(2 * c_pe * T_em * z);
    if (r.BSR > 2 * P("BSR_opt")) r.BSR = 2 * P("BSR_opt");
    double cm = w_t > PV("c_mVec", 1) ? PV("c_mVec", 0) * pow(w_t - PV("c_mVec", 1), PV("c_mVec", 2)) : 0;
    r.eta_tm = P("eta_tmmax") - cm * pow(r.BSR - P("BSR_opt"), 2);
    r.eta_tm = r.eta_tm < 0.2 ? 0.2 : r.eta_tm > 1 ? 1 : r.eta_tm;
    double a = 1 - pow((u - P("c_vgt2")) / P("c_vgt1"), 2);
    r.f_vgt = P("c_f2") + P("c_f1") * sqrt(a > 0 ? a : 0);
    if (r.f_vgt < 0) r.f_vgt = 0;
    r.W_t = P("A_vgtmax") * p_em * sqrt(1 - pow(r.PI_t, P("K_t"))) * r.f_vgt / sqrt(T_em * P("R_e"));
    r.P_t = r.W_t * c_pe * r.eta_tm * T_em * z;
    return r;
}

typedef struct { double W_c, PI_c, PSI_c, PHI_c, eta_c, P_c; } comp_ref;
static comp_ref compressor_ref(double p_im, double w_t) {
    comp_ref r;
    double ga = P("gamma_a"), T_amb = P("T_amb"), p_amb = P("p_amb"), R_c = P("R_c");
    r.PI_c = p_im / p_amb > 1 ? p_im / p_amb : 1;
    r.PSI_c = 2 * P("c_pa") * T_amb * (pow(r.PI_c, 1 - 1 / ga) - 1) / (R_c * R_c * w_t * w_t);
    double cpsi1 = PV("c_wpsiVec", 0) * w_t * w_t + PV("c_wpsiVec", 1) * w_t + PV("c_wpsiVec", 2);
    double cphi1 = PV("c_wphiVec", 0) * w_t * w_t + PV("c_wphiVec", 1) * w_t + PV("c_wphiVec", 2);
    if (cpsi1 < 0) cpsi1 = 0;
    if (cphi1 < 0.1) cphi1 = 0.1;
    double a = 1 - cpsi1 * pow(r.PSI_c - P("c_psi2"), 2);
    r.PHI_c = P("c_phi2") + sqrt((a > 0 ? a : 0) / cphi1);
    if (r.PHI_c < 0) r.PHI_c = 0;
    r.W_c = p_amb * PI * pow(R_c, 3) * w_t * r.PHI_c / (P("R_a") * T_amb);
    if (r.W_c < 1e-4) r.W_c = 1e-4;
    double chi[2] = {r.W_c - P("w_copt"), pow(r.PI_c - 1, P("c_pi")) - P("pi_copt")};
    double q = 0;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) q += chi[i] * PV("Q_c", 2 * i + j) * chi[j];
    r.eta_c = P("eta_cmax") - q;
    if (r.eta_c < 0.2) r.eta_c = 0.2;
    r.P_c = r.W_c * P("c_pa") * T_amb * (pow(r.PI_c, 1 - 1 / ga) - 1) / r.eta_c;
    return r;
}

/* ---- parameter maps: component symbol <- parameter file ----------------- */
static const pmap map_im[] = {{"V", "V_im", 0}, {"R", "R_a", 0}, {"cp", "c_pa", 0},
                              {"T", "T_im", 0}, {"p_init", "p_im_Init", 0}, {"X_O_init", "X_Oc", 0}};
/* (the model file leaves em.T at its default: T_in is connected; here T is
 * set to tell it apart) */
static const pmap map_em[] = {{"V", "V_em", 0}, {"R", "R_e", 0}, {"cp", "c_pe", 0},
                              {"p_init", "p_em_Init", 0}, {"X_O_init", "X_Oc", 0},
                              {"T", "T_w", 0}};
static const pmap map_cyl[] = {
    {"V_d", "V_d", 0}, {"r_c", "r_c", 0}, {"n_cyl", "n_cyl", 0}, {"q_HV", "q_HV", 0},
    {"AFs", "AFs", 0}, {"X_Oc", "X_Oc", 0}, {"R_a", "R_a", 0}, {"c_pa", "c_pa", 0},
    {"c_va", "c_va", 0}, {"c_pe", "c_pe", 0}, {"gamma_a", "gamma_a", 0}, {"gamma_c", "gamma_c", 0},
    {"c_vol1", "c_volVec", 0}, {"c_vol2", "c_volVec", 1}, {"c_vol3", "c_volVec", 2},
    {"c_fric1", "c_fricVec", 0}, {"c_fric2", "c_fricVec", 1}, {"c_fric3", "c_fricVec", 2},
    {"eta_igch", "eta_igch", 0}, {"eta_sc", "eta_sc", 0}, {"x_cv", "x_cv", 0}, {"T_w", "T_w", 0},
    {"h_tot", "h_tot", 0}, {"d_pipe", "d_pipe", 0}, {"l_pipe", "l_pipe", 0},
    {"n_pipe", "n_pipe", 0}, {"x_r_Init", "x_r_Init", 0}, {"T_1_Init", "T_1_Init", 0}};
static const pmap map_egr[] = {{"A_egrmax", "A_egrmax", 0}, {"R_e", "R_e", 0}, {"c_pe", "c_pe", 0},
                               {"c_egr1", "c_egr", 0}, {"c_egr2", "c_egr", 1}, {"c_egr3", "c_egr", 2},
                               {"PI_egropt", "PI_egropt", 0}};
static const pmap map_turb[] = {
    {"A_vgtmax", "A_vgtmax", 0}, {"R_e", "R_e", 0}, {"c_pe", "c_pe", 0}, {"gamma_e", "gamma_e", 0},
    {"K_t", "K_t", 0}, {"c_f1", "c_f1", 0}, {"c_f2", "c_f2", 0}, {"c_vgt1", "c_vgt1", 0},
    {"c_vgt2", "c_vgt2", 0}, {"R_t", "R_t", 0}, {"BSR_opt", "BSR_opt", 0},
    {"eta_tmmax", "eta_tmmax", 0}, {"c_m1", "c_mVec", 0}, {"c_m2", "c_mVec", 1},
    {"c_m3", "c_mVec", 2}};
static const pmap map_comp[] = {
    {"R_c", "R_c", 0}, {"R_a", "R_a", 0}, {"c_pa", "c_pa", 0}, {"gamma_a", "gamma_a", 0},
    {"c_psi2", "c_psi2", 0}, {"c_phi2", "c_phi2", 0}, {"c_wpsi1", "c_wpsiVec", 0},
    {"c_wpsi2", "c_wpsiVec", 1}, {"c_wpsi3", "c_wpsiVec", 2}, {"c_wphi1", "c_wphiVec", 0},
    {"c_wphi2", "c_wphiVec", 1}, {"c_wphi3", "c_wphiVec", 2}, {"Q_c11", "Q_c", 0},
    {"Q_c12", "Q_c", 1}, {"Q_c21", "Q_c", 2}, {"Q_c22", "Q_c", 3}, {"eta_cmax", "eta_cmax", 0},
    {"w_copt", "w_copt", 0}, {"pi_copt", "pi_copt", 0}, {"c_pi", "c_pi", 0}};
#define N(a) ((int)(sizeof(a) / sizeof((a)[0])))

/* The two published steady states. */
typedef struct {
    double n_e, u_delta, u_egr, u_vgt, p_im, p_em, X_Oim, X_Oem, w_t, W_c, W_egr, M_e;
} table_row;
static const table_row rows[2] = {
    {1500, 110, 80, 75, 149592, 153648, 0.225074, 0.113782, 6260.05, 0.244467, 0.0138962, 793.313},
    {1500, 110, 80, 30, 184986, 212412, 0.199724, 0.108976, 7151.55, 0.234544, 0.0818693, 769.620},
};

static const edl_component_desc *D(const edl_registry *reg, const char *id) {
    const edl_component_desc *d = edl_registry_find(reg, id);
    CHECK(d != NULL, "component %s not found", id);
    return d;
}

/* ---- manifold ----------------------------------------------------------- */
static void test_manifold(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *d = D(reg, "we2011.manifold");
    if (!d) return;
    CHECK(d->flags & EDL_FEEDTHROUGH, "manifold output T depends on input T_in");
    const double R_a = P("R_a"), T_im = P("T_im"), V_im = P("V_im"), X_Oc = P("X_Oc");

    /* Intake manifold: T_in open, T = T_im. */
    edl_harness *h = make(d, m, map_im, N(map_im));
    if (!h) return;
    double *x = edl_harness_x(h);
    CHECK(x[0] == P("p_im_Init") && x[1] == X_Oc, "initial state %g %g", x[0], x[1]);
    const double p_im = 149592, X_Oim = 0.225074, X_Oem = 0.113782;
    const double W_c = 0.25, W_egr = 0.02, W_ei = 0.26;
    x[0] = p_im;
    x[1] = X_Oim;
    edl_gas_flow *f = gas_flow(h, "port");
    memset(f, 0, sizeof *f);
    f->W = W_c + W_egr - W_ei; /* net inflow, as the host sums it */
    f->WX[EDL_SP_O2] = W_c * X_Oc + W_egr * X_Oem - W_ei * X_Oim;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval im");
    const edl_gas_state *s = gas_state(h, "port");
    CHECK(s->p == p_im && s->T == T_im && s->R == R_a && s->cp == P("c_pa"), "im node state");
    CHECK_REL(s->h, P("c_pa") * T_im, 1e-15, 1.0);
    CHECK_REL(s->rho, p_im / (R_a * T_im), 1e-15, 1.0);
    CHECK(s->X[EDL_SP_O2] == X_Oim && fabs(s->X[EDL_SP_N2] - (1 - X_Oim)) < 1e-16, "im node X");
    const double *xd = edl_harness_xdot(h);
    CHECK_REL(xd[0], R_a * T_im * (W_c + W_egr - W_ei) / V_im, 1e-13, 1e-9);
    CHECK_REL(xd[1], R_a * T_im * ((X_Oem - X_Oim) * W_egr + (X_Oc - X_Oim) * W_c) / (p_im * V_im),
              1e-12, 1e-15);
    CHECK(out(h, "T") == T_im && out(h, "p") == p_im && out(h, "X_O") == X_Oim, "im outputs");
    edl_harness_free(h);

    /* Exhaust manifold: temperature from input T_in. */
    h = make(d, m, map_em, N(map_em));
    if (!h) return;
    const double R_e = P("R_e"), V_em = P("V_em"), p_em = 153648, T_em = 729.93, X_Oe = 0.1138;
    const double W_eo = 0.2666, W_t = 0.2527, W_egr2 = 0.0139;
    x = edl_harness_x(h);
    x[0] = p_em;
    x[1] = X_Oem;
    set_in(h, "T_in", T_em);
    f = gas_flow(h, "port");
    memset(f, 0, sizeof *f);
    f->W = W_eo - W_t - W_egr2;
    f->WX[EDL_SP_O2] = W_eo * X_Oe - (W_t + W_egr2) * X_Oem;
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval em");
    s = gas_state(h, "port");
    CHECK(s->T == T_em && out(h, "T") == T_em, "em temperature from T_in: %g", s->T);
    CHECK_REL(s->h, P("c_pe") * T_em, 1e-15, 1.0);
    xd = edl_harness_xdot(h);
    CHECK_REL(xd[0], R_e * T_em * (W_eo - W_t - W_egr2) / V_em, 1e-13, 1e-9);
    CHECK_REL(xd[1], R_e * T_em * (X_Oe - X_Oem) * W_eo / (p_em * V_em), 1e-12, 1e-15);
    /* a T_in that is no temperature (a cycle's first pass) falls back to T */
    set_in(h, "T_in", 0.0);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK && out(h, "T") == P("T_w"),
          "T_in = 0: parameter T in use, %g", out(h, "T"));
    /* a non-positive pressure from an overshooting step is refused recoverably */
    x[0] = -1.0;
    CHECK(edl_harness_eval(h, 0.0) == EDL_DISCARD, "p < 0 discarded");
    edl_harness_free(h);
}

/* ---- cylinder ----------------------------------------------------------- */
static edl_harness *make_cylinder(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *d = D(reg, "we2011.cylinder");
    return d ? make(d, m, map_cyl, N(map_cyl)) : NULL;
}

static void cylinder_at(edl_harness *h, double p_im, double p_em, double X_Oim, double n_e,
                        double u_d) {
    set_gas(h, "intake", p_im, P("T_im"), X_Oim, P("R_a"), P("c_pa"));
    set_gas(h, "exhaust", p_em, 700.0, 0.1, P("R_e"), P("c_pe"));
    set_in(h, "n_e", n_e);
    set_in(h, "u_delta", u_d);
}

static void test_cylinder(const edl_registry *reg, const edl_medium *m) {
    edl_harness *h = make_cylinder(reg, m);
    if (!h) return;
    for (int k = 0; k < 2; k++) {
        const table_row *t = &rows[k];
        cylinder_at(h, t->p_im, t->p_em, t->X_Oim, t->n_e, t->u_delta);
        CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval cylinder");
        cyl_ref r = cylinder_ref(t->p_im, t->p_em, t->X_Oim, t->n_e, t->u_delta);
        CHECK_REL(out(h, "eta_vol"), r.eta_vol, 1e-13, 1e-9);
        CHECK_REL(out(h, "W_ei"), r.W_ei, 1e-13, 1e-9);
        CHECK_REL(out(h, "W_f"), r.W_f, 1e-13, 1e-9);
        CHECK_REL(out(h, "W_eo"), r.W_eo, 1e-13, 1e-9);
        CHECK_REL(out(h, "lambda_O"), r.lambda_O, 1e-13, 1e-9);
        CHECK_REL(out(h, "X_Oe"), r.X_Oe, 1e-12, 1e-9);
        CHECK_REL(out(h, "M_e"), r.M_e, 1e-12, 1e-9);
        /* the outputs x_r, T_1 are a fixed point of the Seiliger map */
        double x_r = out(h, "x_r"), T_1 = out(h, "T_1"), x_r2, T_12, T_e;
        seiliger(t->p_em / t->p_im, r.W_f, r.W_eo, P("T_im"), x_r, T_1, &x_r2, &T_12, &T_e);
        CHECK(fabs(x_r2 - x_r) < 1e-9, "x_r fixed point: %.15g -> %.15g", x_r, x_r2);
        CHECK(fabs(T_12 - T_1) < 1e-9, "T_1 fixed point: %.15g -> %.15g", T_1, T_12);
        CHECK(x_r > 0.01 && x_r < 0.05 && T_1 > P("T_im") && T_1 < 400, "x_r %g T_1 %g", x_r, T_1);
        CHECK_REL(out(h, "x_r"), r.x_r, 1e-9, 1e-9);
        CHECK_REL(out(h, "T_e"), T_e, 1e-11, 1.0);
        CHECK_REL(out(h, "T_em"), pipe_T_em(T_e, r.W_eo), 1e-11, 1.0);
        /* the published steady state: W_ei = W_c + W_egr, X_Oe = X_Oem, M_e */
        CHECK_REL(out(h, "W_ei"), t->W_c + t->W_egr, 2e-5, 1e-9);
        CHECK_REL(out(h, "X_Oe"), t->X_Oem, 2e-5, 1e-9);
        CHECK_REL(out(h, "M_e"), t->M_e, 2e-6, 1e-9);
        /* flows at the ports: drawn from the intake, delivered to the exhaust */
        const edl_gas_flow *fi = gas_flow(h, "intake"), *fe = gas_flow(h, "exhaust");
        CHECK_REL(fi->W, r.W_ei, 1e-13, 1e-9);
        CHECK_REL(fi->WX[EDL_SP_O2], r.W_ei * t->X_Oim, 1e-13, 1e-12);
        CHECK_REL(fi->H, r.W_ei * P("c_pa") * P("T_im"), 1e-13, 1e-9);
        CHECK_REL(fe->W, -r.W_eo, 1e-13, 1e-9);
        CHECK_REL(fe->WX[EDL_SP_O2], -r.W_eo * r.X_Oe, 1e-12, 1e-12);
        CHECK_REL(fe->H, -r.W_eo * P("c_pe") * out(h, "T_em"), 1e-13, 1e-9);
        double sum_i = 0, sum_e = 0;
        for (int i = 0; i < EDL_NSPECIES; i++) sum_i += fi->WX[i], sum_e += fe->WX[i];
        CHECK_REL(sum_i, fi->W, 1e-14, 1e-9);
        CHECK_REL(sum_e, fe->W, 1e-14, 1e-9);
        /* oxygen: what enters minus what a stoichiometric burn takes leaves */
        CHECK_REL(-fe->WX[EDL_SP_O2], fi->WX[EDL_SP_O2] - r.W_f * P("AFs") * P("X_Oc"), 1e-12, 1e-12);
    }
    /* input saturation: n_e in [500, 2000], u_delta in [1, 250] */
    cylinder_at(h, 150000, 160000, 0.2, 3000, 0);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval saturated");
    cyl_ref r = cylinder_ref(150000, 160000, 0.2, 2000, 1);
    CHECK_REL(out(h, "W_ei"), r.W_ei, 1e-13, 1e-9);
    CHECK_REL(out(h, "W_f"), r.W_f, 1e-13, 1e-9);
    CHECK_REL(out(h, "M_e"), r.M_e, 1e-12, 1e-9);
    /* rich: lambda_O < 1 caps the indicated work and leaves no oxygen */
    cylinder_at(h, 101000, 110000, 0.2, 600, 250);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval rich");
    r = cylinder_ref(101000, 110000, 0.2, 600, 250);
    CHECK(out(h, "lambda_O") < 1 && out(h, "X_Oe") == 0.0, "rich: lambda %g X_Oe %g",
          out(h, "lambda_O"), out(h, "X_Oe"));
    CHECK_REL(out(h, "M_e"), r.M_e, 1e-12, 1e-9);
    CHECK_REL(out(h, "T_em"), r.T_em, 1e-9, 1.0);
    edl_harness_free(h);
}

/* T_em of a published steady state, from the test's own cylinder equations. */
static double T_em_of(const table_row *t) {
    return cylinder_ref(t->p_im, t->p_em, t->X_Oim, t->n_e, t->u_delta).T_em;
}

/* ---- EGR valve ---------------------------------------------------------- */
static void test_egr_valve(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *d = D(reg, "we2011.egr_valve");
    if (!d) return;
    edl_harness *h = make(d, m, map_egr, N(map_egr));
    if (!h) return;
    for (int k = 0; k < 2; k++) {
        const table_row *t = &rows[k];
        double T_em = T_em_of(t);
        set_gas(h, "em", t->p_em, T_em, t->X_Oem, P("R_e"), P("c_pe"));
        set_gas(h, "im", t->p_im, P("T_im"), t->X_Oim, P("R_a"), P("c_pa"));
        set_in(h, "u_egr", t->u_egr);
        CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval egr");
        double W = egr_ref(t->p_im, t->p_em, T_em, t->u_egr);
        CHECK_REL(out(h, "W_egr"), W, 1e-13, 1e-12);
        /* published: the table's rounded pressures leave PSI_egr uncertain
         * to ~1e-4 at the first point (p_im/p_em = 0.974, near PSI = 0) */
        CHECK_REL(out(h, "W_egr"), t->W_egr, k == 0 ? 5e-4 : 2e-5, 1e-9);
        const edl_gas_flow *fe = gas_flow(h, "em"), *fi = gas_flow(h, "im");
        CHECK_REL(fe->W, W, 1e-13, 1e-12);
        CHECK_REL(fi->W, -W, 1e-13, 1e-12);
        CHECK_REL(fe->WX[EDL_SP_O2], W * t->X_Oem, 1e-13, 1e-14);
        CHECK_REL(fi->WX[EDL_SP_O2], -W * t->X_Oem, 1e-13, 1e-14);
        CHECK_REL(fe->H, W * P("c_pe") * T_em, 1e-13, 1e-9);
        CHECK(fe->H + fi->H == 0.0, "adiabatic valve");
    }
    /* beyond the top of the area parabola the area stays at its maximum */
    const table_row *t = &rows[1];
    double T_em = T_em_of(t);
    set_in(h, "u_egr", 100.0);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval egr 100");
    double u_top = -PV("c_egr", 1) / (2 * PV("c_egr", 0));
    CHECK_REL(out(h, "W_egr"), egr_ref(t->p_im, t->p_em, T_em, u_top), 1e-13, 1e-12);
    /* closed valve and no reverse flow: p_im >= p_em gives W_egr = 0 */
    set_in(h, "u_egr", -5.0);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK && out(h, "W_egr") == 0.0, "closed valve");
    set_in(h, "u_egr", 80.0);
    set_gas(h, "im", 2.2e5, P("T_im"), 0.2, P("R_a"), P("c_pa"));
    set_gas(h, "em", 2.0e5, 700.0, 0.1, P("R_e"), P("c_pe"));
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK && out(h, "W_egr") == 0.0, "no reverse flow: %g",
          out(h, "W_egr"));
    /* continuous through p_im = p_em */
    set_gas(h, "im", 2.0e5 * (1 - 1e-7), P("T_im"), 0.2, P("R_a"), P("c_pa"));
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK && out(h, "W_egr") >= 0 && out(h, "W_egr") < 1e-6,
          "continuous at dp = 0: %g", out(h, "W_egr"));
    edl_harness_free(h);
}

/* ---- turbine ------------------------------------------------------------ */
static void test_turbine(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *d = D(reg, "we2011.turbine");
    if (!d) return;
    edl_harness *h = make(d, m, map_turb, N(map_turb));
    if (!h) return;
    for (int k = 0; k < 2; k++) {
        const table_row *t = &rows[k];
        double T_em = T_em_of(t);
        set_gas(h, "in", t->p_em, T_em, t->X_Oem, P("R_e"), P("c_pe"));
        set_gas(h, "out", P("p_amb"), P("T_amb"), 0.2314, P("R_a"), P("c_pa"));
        set_w(h, "flange", t->w_t);
        set_in(h, "u_vgt", t->u_vgt);
        CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval turbine");
        turb_ref r = turbine_ref(t->p_em, T_em, t->w_t, t->u_vgt);
        CHECK_REL(out(h, "W_t"), r.W_t, 1e-13, 1e-12);
        CHECK_REL(out(h, "PI_t"), r.PI_t, 1e-14, 1e-12);
        CHECK_REL(out(h, "BSR"), r.BSR, 1e-13, 1e-12);
        CHECK_REL(out(h, "eta_tm"), r.eta_tm, 1e-13, 1e-12);
        CHECK_REL(out(h, "f_vgt"), r.f_vgt, 1e-13, 1e-12);
        CHECK_REL(out(h, "P_t_eta_m"), r.P_t, 1e-13, 1e-9);
        CHECK_REL(tau_of(h, "flange"), -r.P_t / t->w_t, 1e-13, 1e-12);
        /* published steady state: W_t = W_eo - W_egr = W_c + W_f */
        double W_f = 1e-6 * t->u_delta * t->n_e * P("n_cyl") / 120;
        CHECK_REL(out(h, "W_t"), t->W_c + W_f, 2e-5, 1e-9);
        /* energy: gas enthalpy drop = shaft power */
        const edl_gas_flow *fi = gas_flow(h, "in"), *fo = gas_flow(h, "out");
        CHECK_REL(fi->W, r.W_t, 1e-13, 1e-12);
        CHECK_REL(fo->W, -r.W_t, 1e-13, 1e-12);
        CHECK_REL(fi->H, r.W_t * P("c_pe") * T_em, 1e-13, 1e-9);
        CHECK_REL(fi->H + fo->H + tau_of(h, "flange") * t->w_t, 0.0, 1e-12, fi->H);
        CHECK_REL(fi->WX[EDL_SP_O2], r.W_t * t->X_Oem, 1e-13, 1e-14);
    }
    /* u_vgt saturates at 20 % */
    const table_row *t = &rows[0];
    double T_em = T_em_of(t);
    set_gas(h, "in", t->p_em, T_em, t->X_Oem, P("R_e"), P("c_pe"));
    set_w(h, "flange", t->w_t);
    set_in(h, "u_vgt", 5.0);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval turbine 5 %%");
    CHECK_REL(out(h, "W_t"), turbine_ref(t->p_em, T_em, t->w_t, 20.0).W_t, 1e-13, 1e-12);
    /* p_em below p_amb: PI_t capped at 0.9999, still a (tiny) forward flow */
    set_gas(h, "in", 0.9 * P("p_amb"), T_em, t->X_Oem, P("R_e"), P("c_pe"));
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval turbine p_em < p_amb");
    CHECK(out(h, "PI_t") == 0.9999 && out(h, "W_t") > 0, "PI_t %g W_t %g", out(h, "PI_t"), out(h, "W_t"));
    set_w(h, "flange", 0.0);
    CHECK(edl_harness_eval(h, 0.0) == EDL_DISCARD, "w_t = 0 discarded");
    edl_harness_free(h);
}

/* ---- compressor ---------------------------------------------------------- */
static void test_compressor(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *d = D(reg, "we2011.compressor");
    if (!d) return;
    edl_harness *h = make(d, m, map_comp, N(map_comp));
    if (!h) return;
    for (int k = 0; k < 2; k++) {
        const table_row *t = &rows[k];
        set_gas(h, "in", P("p_amb"), P("T_amb"), P("X_Oc"), P("R_a"), P("c_pa"));
        set_gas(h, "out", t->p_im, P("T_im"), t->X_Oim, P("R_a"), P("c_pa"));
        set_w(h, "flange", t->w_t);
        CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval compressor");
        comp_ref r = compressor_ref(t->p_im, t->w_t);
        CHECK_REL(out(h, "W_c"), r.W_c, 1e-13, 1e-12);
        CHECK_REL(out(h, "PI_c"), r.PI_c, 1e-14, 1e-12);
        CHECK_REL(out(h, "PSI_c"), r.PSI_c, 1e-13, 1e-12);
        CHECK_REL(out(h, "PHI_c"), r.PHI_c, 1e-13, 1e-12);
        CHECK_REL(out(h, "eta_c"), r.eta_c, 1e-13, 1e-12);
        CHECK_REL(out(h, "P_c"), r.P_c, 1e-13, 1e-9);
        CHECK_REL(tau_of(h, "flange"), r.P_c / t->w_t, 1e-13, 1e-12);
        CHECK_REL(out(h, "W_c"), t->W_c, 1e-5, 1e-9); /* published */
        /* published steady state: the turbine drives the compressor, P_t eta_m = P_c */
        CHECK_REL(out(h, "P_c"), turbine_ref(t->p_em, T_em_of(t), t->w_t, t->u_vgt).P_t, 2e-5, 1.0);
        const edl_gas_flow *fi = gas_flow(h, "in"), *fo = gas_flow(h, "out");
        CHECK_REL(fi->W, r.W_c, 1e-13, 1e-12);
        CHECK_REL(fo->W, -r.W_c, 1e-13, 1e-12);
        CHECK_REL(fo->WX[EDL_SP_O2], -r.W_c * P("X_Oc"), 1e-13, 1e-14);
        CHECK_REL(fi->H, r.W_c * P("c_pa") * P("T_amb"), 1e-13, 1e-9);
        CHECK_REL(fi->H + fo->H + tau_of(h, "flange") * t->w_t, 0.0, 1e-12, fi->H);
    }
    /* below ambient pressure PI_c = 1: no head, flow on the ellipse's axis */
    set_gas(h, "out", 0.95 * P("p_amb"), P("T_im"), 0.2, P("R_a"), P("c_pa"));
    set_w(h, "flange", 5000.0);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval compressor choke side");
    comp_ref r = compressor_ref(0.95 * P("p_amb"), 5000.0);
    CHECK(out(h, "PI_c") == 1.0 && out(h, "PSI_c") == 0.0, "PI_c %g", out(h, "PI_c"));
    CHECK_REL(out(h, "W_c"), r.W_c, 1e-13, 1e-12);
    edl_harness_free(h);
}

/* ---- all components at the published steady states ----------------------- */
/* The plugins' own flows summed into the plugins' manifolds: every state
 * derivative of the model must vanish to the table's rounding. */
static void test_steady_states(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *dm = D(reg, "we2011.manifold");
    edl_harness *cyl = make_cylinder(reg, m);
    edl_harness *egr = make(D(reg, "we2011.egr_valve"), m, map_egr, N(map_egr));
    edl_harness *tur = make(D(reg, "we2011.turbine"), m, map_turb, N(map_turb));
    edl_harness *cmp = make(D(reg, "we2011.compressor"), m, map_comp, N(map_comp));
    edl_harness *im = make(dm, m, map_im, N(map_im)), *em = make(dm, m, map_em, N(map_em));
    if (!cyl || !egr || !tur || !cmp || !im || !em) return;
    for (int k = 0; k < 2; k++) {
        const table_row *t = &rows[k];
        /* manifolds first: their node states feed the flow components */
        edl_harness_x(im)[0] = t->p_im, edl_harness_x(im)[1] = t->X_Oim;
        edl_harness_x(em)[0] = t->p_em, edl_harness_x(em)[1] = t->X_Oem;
        memset(gas_flow(im, "port"), 0, sizeof(edl_gas_flow));
        memset(gas_flow(em, "port"), 0, sizeof(edl_gas_flow));
        CHECK(edl_harness_eval(im, 0.0) == EDL_OK, "im");
        edl_gas_state s_im = *gas_state(im, "port");
        edl_gas_state s_amb = s_im;
        s_amb.p = P("p_amb"), s_amb.T = P("T_amb");
        memset(s_amb.X, 0, sizeof s_amb.X);
        s_amb.X[EDL_SP_O2] = P("X_Oc"), s_amb.X[EDL_SP_N2] = 1 - P("X_Oc");
        *gas_state(cyl, "intake") = s_im;
        set_in(cyl, "n_e", t->n_e);
        set_in(cyl, "u_delta", t->u_delta);
        /* the exhaust node needs T_em from the cylinder, which reads only p_em:
         * two passes resolve the cycle as the host does */
        for (int pass = 0; pass < 2; pass++) {
            CHECK(edl_harness_eval(em, 0.0) == EDL_OK, "em");
            *gas_state(cyl, "exhaust") = *gas_state(em, "port");
            CHECK(edl_harness_eval(cyl, 0.0) == EDL_OK, "cyl");
            set_in(em, "T_in", out(cyl, "T_em"));
        }
        CHECK(edl_harness_eval(em, 0.0) == EDL_OK, "em");
        edl_gas_state s_em = *gas_state(em, "port");
        CHECK(s_em.T == out(cyl, "T_em"), "T_em reaches the exhaust node");
        *gas_state(egr, "em") = s_em, *gas_state(egr, "im") = s_im;
        set_in(egr, "u_egr", t->u_egr);
        *gas_state(tur, "in") = s_em, *gas_state(tur, "out") = s_amb;
        set_w(tur, "flange", t->w_t);
        set_in(tur, "u_vgt", t->u_vgt);
        *gas_state(cmp, "in") = s_amb, *gas_state(cmp, "out") = s_im;
        set_w(cmp, "flange", t->w_t);
        CHECK(edl_harness_eval(egr, 0.0) == EDL_OK && edl_harness_eval(tur, 0.0) == EDL_OK &&
              edl_harness_eval(cmp, 0.0) == EDL_OK, "flows");
        /* host's summation: node flow = -sum of the FLOW ports' flows */
        edl_gas_flow *fim = gas_flow(im, "port"), *fem = gas_flow(em, "port");
        const edl_gas_flow *sim[3] = {gas_flow(cmp, "out"), gas_flow(egr, "im"), gas_flow(cyl, "intake")};
        const edl_gas_flow *sem[3] = {gas_flow(cyl, "exhaust"), gas_flow(tur, "in"), gas_flow(egr, "em")};
        memset(fim, 0, sizeof *fim);
        memset(fem, 0, sizeof *fem);
        for (int j = 0; j < 3; j++) {
            fim->W -= sim[j]->W, fem->W -= sem[j]->W;
            for (int i = 0; i < EDL_NSPECIES; i++) fim->WX[i] -= sim[j]->WX[i], fem->WX[i] -= sem[j]->WX[i];
        }
        CHECK(edl_harness_eval(im, 0.0) == EDL_OK && edl_harness_eval(em, 0.0) == EDL_OK, "xdot");
        /* residuals scaled by the through-flow terms of each balance */
        double W = out(cyl, "W_ei");
        double s_pim = P("R_a") * P("T_im") * W / P("V_im");
        double s_pem = P("R_e") * s_em.T * W / P("V_em");
        CHECK(fabs(edl_harness_xdot(im)[0]) < 2e-5 * s_pim, "dp_im/dt %g (scale %g)", edl_harness_xdot(im)[0], s_pim);
        CHECK(fabs(edl_harness_xdot(em)[0]) < 2e-5 * s_pem, "dp_em/dt %g (scale %g)", edl_harness_xdot(em)[0], s_pem);
        CHECK(fabs(edl_harness_xdot(im)[1]) < 2e-5 * s_pim / t->p_im, "dX_Oim/dt %g", edl_harness_xdot(im)[1]);
        CHECK(fabs(edl_harness_xdot(em)[1]) < 2e-5 * s_pem / t->p_em, "dX_Oem/dt %g", edl_harness_xdot(em)[1]);
        /* turbo shaft: J_t w_t dw_t/dt = P_t eta_m - P_c = w_t (sum of flange torques) */
        double tau = tau_of(tur, "flange") + tau_of(cmp, "flange");
        CHECK(fabs(tau * t->w_t) < 2e-5 * out(cmp, "P_c"), "shaft power balance %g W of %g W",
              -tau * t->w_t, out(cmp, "P_c"));
        CHECK_REL(-tau * t->w_t, out(tur, "P_t_eta_m") - out(cmp, "P_c"), 1e-12, 1.0);
    }
    edl_harness_free(cyl), edl_harness_free(egr), edl_harness_free(tur);
    edl_harness_free(cmp), edl_harness_free(im), edl_harness_free(em);
}

/* ---- actuators ----------------------------------------------------------- */
/* Step the harness with the exact discretisation of each lag over [t, t+h]
 * (the delayed command sampled at the step's midpoint, read back from
 * xdot = (u_d - x)/tau), calling step_completed after every step. */
static int lag_fail;
static void lag_step(edl_harness *hh, double t, double h, const double *tau, int n) {
    lag_fail |= edl_harness_eval(hh, t + 0.5 * h) != EDL_OK;
    double *x = edl_harness_x(hh);
    const double *xd = edl_harness_xdot(hh);
    for (int i = 0; i < n; i++) {
        double u_d = x[i] + tau[i] * xd[i];
        x[i] = u_d + (x[i] - u_d) * exp(-h / tau[i]);
    }
    lag_fail |= edl_harness_step_completed(hh, t + h) != EDL_OK;
}

/* Unit step response of a lag tau delayed by tau_d, step at ts (0 before). */
static double lag_resp(double t, double ts, double tau) { return t > ts ? 1 - exp(-(t - ts) / tau) : 0; }

static void test_actuator_vgt(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *d = D(reg, "we2011.actuator_vgt");
    if (!d) return;
    CHECK(!(d->flags & EDL_FEEDTHROUGH), "actuator output depends on its state only");
    const double tau_d = P("tau_dvgt"), tau = P("tau_vgt"), h = 1e-5;
    const pmap map[] = {{"tau_dvgt", "tau_dvgt", 0}, {"tau_vgt", "tau_vgt", 0}};
    edl_harness *hh = edl_harness_create(d, m, &tlog);
    CHECK(edl_harness_set_param(hh, "dt_hist", h) == 0, "dt_hist");
    for (int k = 0; k < 2; k++)
        CHECK(edl_harness_set_param(hh, map[k].sym, P(map[k].file)) == 0, "%s", map[k].sym);
    CHECK(edl_harness_setup(hh) == EDL_OK, "setup actuator_vgt");
    CHECK(edl_harness_x(hh)[0] == 0.0, "u_init");
    /* command 0 before t = 0, 50 % from t = 0 to t_off, then 0 again (the
     * second step comes after the ring buffer has wrapped several times) */
    const double A = 50.0, t_off = 0.15;
    const int k_off = 15000, nsteps = 30000; /* t_off = k_off h */
    set_in(hh, "u_vgt", 0.0);
    CHECK(edl_harness_step_completed(hh, -h) == EDL_OK, "history start");
    set_in(hh, "u_vgt", A);
    CHECK(edl_harness_step_completed(hh, 0.0) == EDL_OK, "step");
    /* each stored step of the command ramps over one time step, so the
     * delayed steps sit at the middle of that step */
    double ts1 = tau_d - 0.5 * h, ts2 = t_off + tau_d + 0.5 * h, err = 0, early = 0;
    double tau1[1] = {tau};
    int bad = 0;
    for (int k = 0; k < nsteps; k++) {
        double tn = (k + 1) * h;
        if (k == k_off) set_in(hh, "u_vgt", 0.0); /* command 0 from t_off on */
        lag_step(hh, k * h, h, tau1, 1);
        bad |= edl_harness_eval(hh, tn) != EDL_OK;
        double y = out(hh, "u_act");
        double yr = A * (lag_resp(tn, ts1, tau) - lag_resp(tn, ts2, tau));
        if (tn < tau_d - h) early = fmax(early, fabs(y));
        err = fmax(err, fabs(y - yr));
    }
    CHECK(!bad, "evaluations");
    CHECK(early == 0.0, "no response within the dead time: %g", early);
    CHECK(err < 1e-5 * A, "step response vs closed form: max error %g %%", err);
    edl_harness_free(hh);

    /* a smooth command over many wraps of the ring buffer: the delayed
     * command the lag sees, u_d = x + tau xdot, is u(t - tau_dvgt) to the
     * linear-interpolation error of the stored history */
    hh = edl_harness_create(d, m, &tlog);
    CHECK(edl_harness_set_param(hh, "dt_hist", h) == 0 &&
              edl_harness_set_param(hh, "tau_dvgt", tau_d) == 0 && edl_harness_setup(hh) == EDL_OK,
          "setup");
    double derr = 0;
    for (int k = 0; k <= 100000; k++) {
        double t = k * h;
        set_in(hh, "u_vgt", 50 + 30 * sin(2 * PI * 5 * t));
        if (t > tau_d) {
            double tm = t + 0.37 * h; /* between stored points */
            set_in(hh, "u_vgt", 50 + 30 * sin(2 * PI * 5 * tm));
            lag_fail |= edl_harness_eval(hh, tm) != EDL_OK;
            double u_d = edl_harness_x(hh)[0] + tau * edl_harness_xdot(hh)[0];
            derr = fmax(derr, fabs(u_d - (50 + 30 * sin(2 * PI * 5 * (tm - tau_d)))));
            set_in(hh, "u_vgt", 50 + 30 * sin(2 * PI * 5 * t));
        }
        edl_harness_x(hh)[0] = 50 + 10 * cos(t); /* any state: u_d does not depend on it */
        lag_fail |= edl_harness_step_completed(hh, t) != EDL_OK;
    }
    /* interpolation error bound h^2/8 max|u''| = h^2/8 30 (10 pi)^2 */
    CHECK(derr < 1e-5, "delayed command over 1 s (25 buffer wraps): max error %g %%", derr);
    edl_harness_free(hh);

    /* the delayed command between the last stored point and the present */
    hh = edl_harness_create(d, m, &tlog);
    CHECK(edl_harness_set_param(hh, "tau_dvgt", 0.04) == 0 && edl_harness_setup(hh) == EDL_OK, "setup");
    set_in(hh, "u_vgt", 40.0);
    CHECK(edl_harness_eval(hh, 0.0) == EDL_OK, "eval");
    CHECK_REL(edl_harness_xdot(hh)[0], 40.0 / P("tau_vgt"), 1e-14, 1e-9); /* no history: u(t) */
    set_in(hh, "u_vgt", 30.0);
    CHECK(edl_harness_step_completed(hh, 0.0) == EDL_OK, "store");
    set_in(hh, "u_vgt", 80.0);
    CHECK(edl_harness_eval(hh, 0.02) == EDL_OK, "eval");
    CHECK_REL(edl_harness_xdot(hh)[0], 30.0 / P("tau_vgt"), 1e-14, 1e-9); /* before history: held */
    CHECK(edl_harness_eval(hh, 0.1) == EDL_OK, "eval");
    double u_d = 30.0 + (80.0 - 30.0) * (0.1 - 0.04) / 0.1;
    CHECK_REL(edl_harness_xdot(hh)[0], u_d / P("tau_vgt"), 1e-13, 1e-9);
    edl_harness_free(hh);
}

static void test_actuator_egr(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *d = D(reg, "we2011.actuator_egr");
    if (!d) return;
    CHECK(!(d->flags & EDL_FEEDTHROUGH), "actuator output depends on its states only");
    const double tau_d = P("tau_degr"), t1 = P("tau_egr1"), t2 = P("tau_egr2"), K = P("K_egr");
    const double h = 1e-5, A = 80.0;
    edl_harness *hh = edl_harness_create(d, m, &tlog);
    CHECK(edl_harness_set_param(hh, "dt_hist", h) == 0 &&
              edl_harness_set_param(hh, "tau_degr", tau_d) == 0 &&
              edl_harness_set_param(hh, "tau_egr1", t1) == 0 &&
              edl_harness_set_param(hh, "tau_egr2", t2) == 0 &&
              edl_harness_set_param(hh, "K_egr", K) == 0 && edl_harness_setup(hh) == EDL_OK,
          "setup actuator_egr");
    set_in(hh, "u_egr", 0.0);
    CHECK(edl_harness_step_completed(hh, -h) == EDL_OK, "history start");
    set_in(hh, "u_egr", A);
    CHECK(edl_harness_step_completed(hh, 0.0) == EDL_OK, "step");
    double ts = tau_d - 0.5 * h, taus[2] = {t1, t2}, err = 0, early = 0, peak = 0;
    for (int k = 0; k < 100000; k++) {
        double t = k * h, tn = t + h;
        lag_step(hh, t, h, taus, 2);
        lag_fail |= edl_harness_eval(hh, tn) != EDL_OK;
        double y = out(hh, "u_act");
        double yr = A * (K * lag_resp(tn, ts, t1) - (K - 1) * lag_resp(tn, ts, t2));
        if (tn < tau_d - h) early = fmax(early, fabs(y));
        err = fmax(err, fabs(y - yr));
        peak = fmax(peak, y);
    }
    CHECK(early == 0.0, "no response within the dead time: %g", early);
    CHECK(err < 1e-5 * A, "step response vs closed form: max error %g %%", err);
    CHECK(peak > 1.1 * A && fabs(out(hh, "u_act") - A) < 1e-3 * A, "overshoot %g, final %g", peak,
          out(hh, "u_act"));
    edl_harness_free(hh);
}

/* ---- EGR fraction --------------------------------------------------------- */
static void test_egr_fraction(const edl_registry *reg, const edl_medium *m) {
    const edl_component_desc *d = D(reg, "we2011.egr_fraction");
    if (!d) return;
    edl_harness *h = edl_harness_create(d, m, &tlog);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    set_in(h, "W_c", rows[1].W_c);
    set_in(h, "W_egr", rows[1].W_egr);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK, "eval");
    CHECK_REL(out(h, "x_egr"), rows[1].W_egr / (rows[1].W_c + rows[1].W_egr), 1e-15, 1e-9);
    set_in(h, "W_c", 0.0);
    set_in(h, "W_egr", 0.0);
    CHECK(edl_harness_eval(h, 0.0) == EDL_OK && out(h, "x_egr") == 0.0, "no flow");
    edl_harness_free(h);
}

int main(void) {
    CHECK(load_params(PARAMS) == 0 && npar > 60, "parameter file %s (%d)", PARAMS, npar);
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(edl_registry_load_file(reg, "build/plugins/we2011.so") == 0, "load we2011.so");
    edl_species_data *sd = edl_species_data_load(TEST_DATA("thermo/nasa7.csv"), &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    CHECK(m != NULL, "medium");
    if (!m) return check_done();
    test_manifold(reg, m);
    test_cylinder(reg, m);
    test_egr_valve(reg, m);
    test_turbine(reg, m);
    test_compressor(reg, m);
    test_steady_states(reg, m);
    test_actuator_vgt(reg, m);
    test_actuator_egr(reg, m);
    test_egr_fraction(reg, m);
    CHECK(!lag_fail, "actuator evaluations and step_completed");
    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

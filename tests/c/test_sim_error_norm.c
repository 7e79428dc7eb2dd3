/* test_sim_error_norm — what the error norm means.  A tank discharging
 * through an orifice, alone and beside 60 quiet states (integrators of a
 * zero input: their local errors are exactly zero).  CVODE's weighted RMS
 * norm divides the tank's errors by sqrt(n): beside the quiet states it
 * accepts larger local errors and takes fewer steps.  The weighted max norm
 * (EDL_NORM_MAX) holds every state to its own tolerance: the quiet states
 * change nothing (same steps, same trajectory bit for bit), and it is the
 * stricter of the two at the same rtol. */
#include "check.h"
#include "sim_registry.h"
#include "edl/sim.h"

#define NQUIET 60

static void model_text(char *buf, size_t cap, int nquiet) {
    size_t k = (size_t)snprintf(buf, cap,
                                "components:\n"
                                "  tank: {plugin: edl.volume, V: 0.01, p_init: 5.0e5, T_init: 300}\n"
                                "  o: {plugin: edl.orifice, A: 2.0e-5, Cd: 0.8}\n"
                                "  amb: {plugin: edl.ambient, p: 1.0e5, T: 300}\n");
    for (int i = 0; i < nquiet; i++) k += (size_t)snprintf(buf + k, cap - k, "  q%d: {plugin: edl.signal.integrator}\n", i);
    snprintf(buf + k, cap - k, "connections:\n  - [tank.port, o.a]\n  - [o.b, amb.port]\noutputs: {p: tank.p, T: tank.T}\n");
}

typedef struct { double p[400]; int n; } rows;
static int keep(void *u, double t, const double *y, int ny) {
    rows *r = u;
    (void)t; (void)ny;
    if (r->n < 400) r->p[r->n++] = y[0];
    return 0;
}

static rows run(edl_registry *reg, edl_log *log, int nquiet, double rtol, edl_error_norm norm, long *steps) {
    static char text[16384];
    rows r = {{0}, 0};
    model_text(text, sizeof text, nquiet);
    edl_model *m = edl_model_parse(text, strlen(text), "tank.yaml", ".", reg, log);
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.rtol = o.atol = rtol;
    o.init = EDL_INIT_GIVEN;
    o.error_norm = norm;
    edl_sim *s = m ? edl_sim_create(m, &o, log) : NULL;
    CHECK(s && edl_sim_initialize(s, 0.0) == 0 && edl_sim_run(s, 0.05, 6.0, keep, &r, NULL) == 0,
          "tank with %d quiet states runs (rtol %g, norm %d)", nquiet, rtol, (int)norm);
    edl_sim_stats st;
    if (s) { edl_sim_get_stats(s, &st); *steps = st.steps; }
    edl_sim_free(s);
    edl_model_free(m);
    return r;
}

static double err(const rows *a, const rows *ref) {
    double e = 0;
    for (int i = 0; i < ref->n && i < a->n; i++) e = fmax(e, fabs(a->p[i] - ref->p[i]) / ref->p[0]);
    return e;
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 0);
    long n_ref, n_rms1, n_rmsq, n_max1, n_maxq;
    rows ref = run(reg, &log, 0, 1e-11, EDL_NORM_RMS, &n_ref);
    rows rms1 = run(reg, &log, 0, 1e-5, EDL_NORM_RMS, &n_rms1);
    rows rmsq = run(reg, &log, NQUIET, 1e-5, EDL_NORM_RMS, &n_rmsq);
    rows max1 = run(reg, &log, 0, 1e-5, EDL_NORM_MAX, &n_max1);
    rows maxq = run(reg, &log, NQUIET, 1e-5, EDL_NORM_MAX, &n_maxq);
    CHECK(ref.n == 121 && rmsq.n == 121 && maxq.n == 121, "121 rows each (%d)", ref.n);
    double e_rms1 = err(&rms1, &ref), e_rmsq = err(&rmsq, &ref), e_max1 = err(&max1, &ref), e_maxq = err(&maxq, &ref);
    printf("max |p - p_ref| / p0 at rtol 1e-5: rms %.3g (alone, %ld steps) %.3g (beside %d quiet, %ld steps); "
           "max %.3g (%ld steps) %.3g (%ld steps)\n", e_rms1, n_rms1, e_rmsq, NQUIET, n_rmsq, e_max1, n_max1, e_maxq, n_maxq);
    CHECK(n_rmsq < n_rms1, "RMS: the quiet states dilute the norm: fewer steps beside them (%ld -> %ld)", n_rms1, n_rmsq);
    CHECK(n_maxq == n_max1 && e_maxq == e_max1,
          "max norm: the quiet states change nothing (%ld / %ld steps, error %.3g / %.3g)", n_max1, n_maxq, e_max1, e_maxq);
    CHECK(n_max1 > n_rms1, "the max norm is the stricter: more steps than RMS at the same rtol (%ld vs %ld)", n_max1, n_rms1);
    CHECK(e_max1 < 1e-4 && e_rms1 < 1e-3, "both within their tolerance's reach of the tight run (%.3g, %.3g)", e_max1, e_rms1);
    edl_registry_free(reg);
    return check_done();
}

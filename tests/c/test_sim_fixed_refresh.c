/* test_sim_fixed_refresh — the fixed-step mode with the Jacobian refreshed
 * over R steps (edl_sim_options.jac_refresh_steps).  Three volumes in a
 * chain, the middle one small (a stiff pressure mode, h lambda ~ -30 at
 * h = 1 ms), blowing down through orifices to the ambient.  Checks, against
 * a CVODE run at rtol = atol = 1e-10:
 *  - R = 1 and R = 4, 8 (H = 1 ms) stay within 2e-3 of p_a0 of the
 *    reference, and R > 1 within 1.5 times the error of R = 1 plus 1e-4;
 *  - R > 1 refreshes less than the whole Jacobian a step (fewer RHS
 *    evaluations than R = 1) and R = 1 counts no retries;
 *  - two R = 8 runs are identical bit for bit;
 *  - no allocation within a step after the first (malloc and friends are
 *    counted over glibc's entries as in bench/bench_run.c; not under ASan,
 *    which supplies its own). */
#include "check.h"
#include "edl/sim.h"

#include "alloc_count.h"

static const char *chain =
    "components:\n"
    "  a: {plugin: edl.volume, V: 0.01, p_init: 5.0e5, T_init: 400}\n"
    "  b: {plugin: edl.volume, V: 2.0e-5, p_init: 2.0e5, T_init: 300}\n"
    "  c: {plugin: edl.volume, V: 0.005, p_init: 1.5e5, T_init: 300}\n"
    "  o1: {plugin: edl.orifice, A: 2.0e-5, Cd: 0.8}\n"
    "  o2: {plugin: edl.orifice, A: 3.0e-5, Cd: 0.8}\n"
    "  o3: {plugin: edl.orifice, A: 1.5e-5, Cd: 0.8}\n"
    "  amb: {plugin: edl.ambient, p: 1.0e5, T: 300}\n"
    "connections:\n  - [a.port, o1.a]\n  - [o1.b, b.port, o2.a]\n  - [o2.b, c.port, o3.a]\n  - [o3.b, amb.port]\n"
    "outputs: {p_a: a.p, p_b: b.p, p_c: c.p, T_b: b.T}\n";

#define NROW 101 /* every 10 ms over 1 s */
#define NY 4
typedef struct { double y[NROW][NY]; int n; } rows;

static int keep(void *u, double t, const double *y, int ny) {
    rows *r = u;
    (void)t;
    if (r->n < NROW && ny == NY) memcpy(r->y[r->n++], y, sizeof r->y[0]);
    return 0;
}

/* fixed step 1 ms, R as given, step by step; rows every 10 ms */
static rows run_fixed(const edl_model *m, edl_log *log, int R, edl_sim_stats *st, long *allocs) {
    rows r = {{{0}}, 0};
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.init = EDL_INIT_GIVEN;
    o.fixed_step = 1e-3;
    o.jac_refresh_steps = R;
    edl_sim *s = edl_sim_create(m, &o, log);
    int ok = s && edl_sim_initialize(s, 0.0) == 0;
    if (ok) keep(&r, 0.0, edl_sim_outputs(s), NY);
    *allocs = 0;
    for (int k = 1; ok && k <= 1000; k++) {
#if ALLOC_COUNTING
        alloc_armed = k > 1; /* the first step sets the solver up */
#endif
        ok = edl_sim_advance(s, k * 1e-3) == 0;
#if ALLOC_COUNTING
        alloc_armed = 0;
#endif
        if (ok && k % 10 == 0) keep(&r, k * 1e-3, edl_sim_outputs(s), NY);
    }
#if ALLOC_COUNTING
    *allocs = alloc_count;
    alloc_count = 0;
#endif
    CHECK(ok && r.n == NROW, "fixed step with jac_refresh_steps %d runs (%d rows)", R, r.n);
    if (s) edl_sim_get_stats(s, st);
    edl_sim_free(s);
    return r;
}

static double err(const rows *a, const rows *ref) {
    double e = 0;
    for (int i = 0; i < ref->n && i < a->n; i++)
        for (int j = 0; j < 3; j++) e = fmax(e, fabs(a->y[i][j] - ref->y[i][j]) / 5.0e5);
    return e;
}

int main(void) {
    int verbose = 0;
    edl_log log = {edl_log_stderr, &verbose, 0};
    edl_registry *reg = edl_registry_create(&log);
    edl_registry_load_dir(reg, "build/plugins");
    edl_model *m = edl_model_parse(chain, strlen(chain), "chain.yaml", ".", reg, &log);
    CHECK(m != NULL, "model parses");
    if (!m) return check_done();

    static rows ref;
    edl_sim_options o;
    edl_sim_options_default(&o);
    CHECK(o.jac_refresh_steps == 1, "default: the whole Jacobian every step (%d)", o.jac_refresh_steps);
    o.init = EDL_INIT_GIVEN;
    o.rtol = o.atol = 1e-10;
    edl_sim *s = edl_sim_create(m, &o, &log);
    CHECK(s && edl_sim_initialize(s, 0.0) == 0 && edl_sim_run(s, 0.01, 1.0, keep, &ref, NULL) == 0 && ref.n == NROW,
          "reference runs (%d rows)", ref.n);
    int ncol = s ? edl_sim_ncolors(s) : 0;
    edl_sim_free(s);

    edl_sim_stats st1, st4, st8, st8b;
    long al1, al4, al8, al8b;
    static rows r1, r4, r8, r8b;
    r1 = run_fixed(m, &log, 1, &st1, &al1);
    r4 = run_fixed(m, &log, 4, &st4, &al4);
    r8 = run_fixed(m, &log, 8, &st8, &al8);
    r8b = run_fixed(m, &log, 8, &st8b, &al8b);
    double e1 = err(&r1, &ref), e4 = err(&r4, &ref), e8 = err(&r8, &ref);
    printf("%d colours; max |p - p_ref| / p_a0: R=1 %.3g (%ld RHS), R=4 %.3g (%ld RHS, %ld retries), "
           "R=8 %.3g (%ld RHS, %ld retries); allocations in steps %ld %ld %ld\n",
           ncol, e1, st1.rhs_evals, e4, st4.rhs_evals, st4.fixed_retries, e8, st8.rhs_evals, st8.fixed_retries, al1,
           al4, al8);
    CHECK(ncol >= 8, "enough colours for R = 8 to spread (%d)", ncol);
    CHECK(e1 < 2e-3 && e4 < 2e-3 && e8 < 2e-3, "within 2e-3 of the reference (%.3g %.3g %.3g)", e1, e4, e8);
    CHECK(e4 <= 1.5 * e1 + 1e-4 && e8 <= 1.5 * e1 + 1e-4, "R > 1 about as accurate as R = 1 (%.3g %.3g vs %.3g)", e4,
          e8, e1);
    CHECK(st4.rhs_evals < st1.rhs_evals && st8.rhs_evals < st4.rhs_evals,
          "fewer RHS evaluations with larger R (%ld %ld %ld)", st1.rhs_evals, st4.rhs_evals, st8.rhs_evals);
    CHECK(st1.fixed_retries == 0, "R = 1 takes no step twice (%ld)", st1.fixed_retries);
    CHECK(st8.fixed_retries <= 10, "R = 8: few steps taken again (%ld of 1000)", st8.fixed_retries);
    CHECK(!memcmp(&r8, &r8b, sizeof r8) && st8.rhs_evals == st8b.rhs_evals, "two R = 8 runs identical bit for bit");
#if ALLOC_COUNTING
    CHECK(al1 == 0 && al4 == 0 && al8 == 0, "no allocation within a step (%ld %ld %ld)", al1, al4, al8);
#endif
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

/* test_sim_fixed_refresh — the fixed-step mode with the Jacobian refreshed
 * over R steps (edl_sim_options.jac_refresh_steps), on the stiff chain of
 * fixed_chain.h.  Checks, against a CVODE run at rtol = atol = 1e-10:
 *  - R = 1 and R = 4, 8 (H = 1 ms) stay within 2e-3 of p_a0 of the
 *    reference, and R > 1 within 1.5 times the error of R = 1 plus 1e-4;
 *  - R > 1 refreshes less than the whole Jacobian a step (fewer RHS
 *    evaluations than R = 1) and R = 1 counts no retries;
 *  - two R = 8 runs are identical bit for bit;
 *  - no allocation within a step after the first (malloc and friends are
 *    counted over glibc's entries as in bench/bench_run.c; not under ASan,
 *    which supplies its own). */
#include "check.h"
#include "sim_registry.h"
#include "fixed_chain.h"

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 0);
    edl_model *m = edl_model_parse(chain_yaml, strlen(chain_yaml), "chain.yaml", ".", reg, &log);
    CHECK(m != NULL, "model parses");
    if (!m) return check_done();

    static chain_rows ref;
    edl_sim_options o;
    edl_sim_options_default(&o);
    CHECK(o.jac_refresh_steps == 1, "default: the whole Jacobian every step (%d)", o.jac_refresh_steps);
    CHECK(chain_reference(m, &log, &ref), "reference runs (%d rows)", ref.n);
    edl_sim *s = edl_sim_create(m, &o, &log);
    int ncol = s ? edl_sim_ncolors(s) : 0;
    edl_sim_free(s);

    edl_sim_stats st1, st4, st8, st8b;
    long al1, al4, al8, al8b;
    static chain_rows r1, r4, r8, r8b;
    edl_sim_options o1 = o, o4 = o, o8 = o;
    o4.jac_refresh_steps = 4;
    o8.jac_refresh_steps = 8;
    r1 = chain_run_fixed(m, &log, o1, 0, &st1, &al1);
    r4 = chain_run_fixed(m, &log, o4, 0, &st4, &al4);
    r8 = chain_run_fixed(m, &log, o8, 0, &st8, &al8);
    r8b = chain_run_fixed(m, &log, o8, 0, &st8b, &al8b);
    CHECK(r1.n == CHAIN_NROW && r4.n == CHAIN_NROW && r8.n == CHAIN_NROW && r8b.n == CHAIN_NROW,
          "R = 1, 4, 8 run (%d %d %d %d rows)", r1.n, r4.n, r8.n, r8b.n);
    double e1 = chain_err(&r1, &ref), e4 = chain_err(&r4, &ref), e8 = chain_err(&r8, &ref);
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

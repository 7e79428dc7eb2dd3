/* test_sim_fixed_async — the fixed step with its matrix made on a worker
 * thread (edl_sim_options.jac_async_steps).  Checks:
 *  - the stiff chain of fixed_chain.h (h lambda ~ -30 at 1 ms) with
 *    L = 1, 4, 16 stays within 2e-3 of p_a0 of a CVODE run at
 *    rtol 1e-10, L = 4 within 1.5 times the error of the matrix made every
 *    step plus 1e-4;
 *  - one job every L steps (lin_setups: the first step's and one a job,
 *    between steps / L - 2 and steps / L + 2), dense mode (LAPACK's
 *    inverse) for this small system, and no step retaken but at the
 *    start's transient;
 *  - results identical bit for bit whether the worker is always late (no
 *    pause between steps: the stepping thread waits at every hand-over) or
 *    never (a pause of 1 ms between steps): what a step computes does not
 *    depend on the threads' timing;
 *  - no allocation within a step after the first, on either thread (counted
 *    over glibc's entries; not under ASan);
 *  - a model whose Jacobian changes with instance memory (test.switch_decay:
 *    k 1 -> 2e4 1/s in step_completed at t = 0.5 s, k h = 20): the worker
 *    replays the accepted steps, so at most one step is retaken (the one
 *    at the switch, made with the old mode's matrix) and the run ends
 *    within 1e-6 of x_inf; a worker that did not replay would hand over the
 *    old mode's matrix at every job;
 *  - the options: L < 0 and L with jac_refresh_steps > 1 are refused. */
#include "check.h"
#include "sim_registry.h"
#include "fixed_chain.h"

static const char *decay =
    "components:\n"
    "  d: {plugin: test.switch_decay, k1: 1.0, k2: 2.0e4, t_sw: 0.5, x_inf: 0.25}\n"
    "outputs: {y: d.y}\n";

static void check_switch(edl_registry *reg, edl_log *log) {
    edl_model *m = edl_model_parse(decay, strlen(decay), "decay.yaml", ".", reg, log);
    CHECK(m != NULL, "the switching decay parses");
    if (!m) return;
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.init = EDL_INIT_GIVEN;
    o.fixed_step = 1e-3;
    o.jac_async_steps = 4;
    edl_sim *s = edl_sim_create(m, &o, log);
    int ok = s && edl_sim_initialize(s, 0.0) == 0;
    double y_before = 0;
    for (int k = 1; ok && k <= 1000; k++) {
        ok = edl_sim_advance(s, k * 1e-3) == 0;
        if (k == 499) y_before = edl_sim_outputs(s)[0];
    }
    edl_sim_stats st;
    if (s) edl_sim_get_stats(s, &st);
    double y = ok ? edl_sim_outputs(s)[0] : NAN;
    /* before the switch x = x_inf + 0.75 exp(-t) (k1 = 1/s) */
    double y_exact = 0.25 + 0.75 * exp(-0.499);
    printf("switch_decay, L = 4: x(0.499) = %.9f (exact %.9f), x(1) = %.3g, %ld steps retaken, %ld jobs waited for\n",
           y_before, y_exact, y, ok ? st.fixed_retries : -1, ok ? st.async_waits : -1);
    CHECK(ok, "the switching decay runs");
    CHECK(fabs(y_before - y_exact) < 1e-6, "before the switch: the exact decay (%.9f vs %.9f)", y_before, y_exact);
    CHECK(fabs(y - 0.25) < 1e-6, "after the switch: decayed to x_inf (%.9f)", y);
    CHECK(ok && st.fixed_retries >= 1 && st.fixed_retries <= 1,
          "one step retaken, at the switch: the worker replays the mode (%ld)", ok ? st.fixed_retries : -1);
    edl_sim_free(s);
    edl_model_free(m);
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 1);
    edl_model *m = edl_model_parse(chain_yaml, strlen(chain_yaml), "chain.yaml", ".", reg, &log);
    CHECK(m != NULL, "model parses");
    if (!m) return check_done();

    static chain_rows ref;
    edl_sim_options o;
    edl_sim_options_default(&o);
    CHECK(o.jac_async_steps == 0, "default: no worker (%d)", o.jac_async_steps);
    CHECK(chain_reference(m, &log, &ref), "reference runs (%d rows)", ref.n);

    edl_sim_stats st0, st1, st4, st16, st4p;
    long al0, al1, al4, al16, al4p;
    static chain_rows r0, r1, r4, r16, r4p;
    edl_sim_options o1 = o, o4 = o, o16 = o;
    o1.jac_async_steps = 1;
    o4.jac_async_steps = 4;
    o16.jac_async_steps = 16;
    r0 = chain_run_fixed(m, &log, o, 0, &st0, &al0);
    r1 = chain_run_fixed(m, &log, o1, 0, &st1, &al1);
    r4 = chain_run_fixed(m, &log, o4, 0, &st4, &al4);
    r16 = chain_run_fixed(m, &log, o16, 0, &st16, &al16);
    r4p = chain_run_fixed(m, &log, o4, 1, &st4p, &al4p);
    CHECK(r0.n == CHAIN_NROW && r1.n == CHAIN_NROW && r4.n == CHAIN_NROW && r16.n == CHAIN_NROW &&
              r4p.n == CHAIN_NROW,
          "every step, L = 1, 4, 16 and paced L = 4 run (%d %d %d %d %d rows)", r0.n, r1.n, r4.n, r16.n, r4p.n);
    double e0 = chain_err(&r0, &ref), e1 = chain_err(&r1, &ref), e4 = chain_err(&r4, &ref),
           e16 = chain_err(&r16, &ref);
    printf("max |p - p_ref| / p_a0: every step %.3g, L=1 %.3g, L=4 %.3g, L=16 %.3g; setups %ld %ld %ld %ld; "
           "retaken %ld %ld %ld; waited for %ld %ld (unpaced L=1, 4), %ld (paced L=4); allocations in steps %ld %ld %ld "
           "%ld\n",
           e0, e1, e4, e16, st0.lin_setups, st1.lin_setups, st4.lin_setups, st16.lin_setups, st1.fixed_retries, st4.fixed_retries, st16.fixed_retries, st1.async_waits,
           st4.async_waits, st4p.async_waits, al1, al4, al16, al4p);
    CHECK(e1 < 2e-3 && e4 < 2e-3 && e16 < 2e-3, "within 2e-3 of the reference (%.3g %.3g %.3g)", e1, e4, e16);
    CHECK(e4 <= 1.5 * e0 + 1e-4, "L = 4 about as accurate as the matrix made every step (%.3g vs %.3g)", e4, e0);
    long steps = st4.steps;
    CHECK(steps == 1000 && st0.lin_setups == 1000 && st0.klu_factorizations == 1000,
          "1000 steps, a factorisation each without the worker");
    /* the first step's matrix and the worker's first, then one a job */
    CHECK(labs(st4.lin_setups - steps / 4) <= 2 && labs(st16.lin_setups - steps / 16) <= 2,
          "one matrix every L steps (%ld for L = 4, %ld for L = 16)", st4.lin_setups, st16.lin_setups);
    /* 10 states, a dense matrix: inverted by LAPACK (installed by make deps) */
    CHECK(st4.dense_inversions == st4.lin_setups && st4.klu_factorizations == 0,
          "the small system in dense mode (%ld inversions, %ld KLU factorisations)", st4.dense_inversions,
          st4.klu_factorizations);
    /* b's pressure settles within 3 ms of the start: a matrix one step old
     * there exceeds the stage-difference bound (steps 2 and 3) */
    CHECK(st1.fixed_retries <= 3 && st4.fixed_retries <= 3 && st16.fixed_retries <= 3,
          "at most the start's steps retaken (%ld %ld %ld)", st1.fixed_retries, st4.fixed_retries, st16.fixed_retries);
    CHECK(r4.n == r4p.n && memcmp(r4.y, r4p.y, sizeof r4.y) == 0,
          "identical bit for bit with and without pauses between steps");
#if ALLOC_COUNTING
    CHECK(al1 == 0 && al4 == 0 && al16 == 0 && al4p == 0, "no allocation within a step (%ld %ld %ld %ld)", al1, al4,
          al16, al4p);
#endif

    edl_sim_options_default(&o);
    o.fixed_step = 1e-3;
    o.jac_async_steps = -1;
    edl_log quiet = {NULL, NULL, 0};
    CHECK(edl_sim_create(m, &o, &quiet) == NULL && quiet.nerrors == 1, "jac_async_steps < 0 refused");
    o.jac_async_steps = 4;
    o.jac_refresh_steps = 8;
    CHECK(edl_sim_create(m, &o, &quiet) == NULL && quiet.nerrors == 2, "jac_async_steps with jac_refresh_steps refused");

    check_switch(reg, &log);
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

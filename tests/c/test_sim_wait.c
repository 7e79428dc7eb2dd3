/* test_sim_wait — edl_sim_wait_until, a real-time loop's wait for its tick
 * with the model kept warm.  Checks:
 *  - it returns at or after the deadline, at once (no evaluation) for a
 *    deadline that has passed, and polling alone (warm = 0) evaluates
 *    nothing;
 *  - warm waits evaluate the model (a count > 0 over waits of 300 us) and
 *    change nothing: the states after every advance and the statistics
 *    (but the worker's late hand-overs, which depend on timing) are those
 *    of the same run without waits, bit for bit, for the stiff chain of
 *    fixed_chain.h in fixed steps of 1 ms with the async matrix (L = 4), the
 *    same chain under CVODE advanced 10 ms at a time, and test.switch_decay,
 *    whose instance memory changes at a step (step_completed at 0.5 s);
 *  - no allocation in a wait (counted over glibc's entries; not under ASan). */
#include "check.h"
#include "sim_registry.h"
#include "fixed_chain.h"

static double mono_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
    int n;          /* states */
    double *x;      /* the states after every advance, nadv x n */
    edl_sim_stats st;
    long warm;      /* warm evaluations in all waits */
    int late;       /* waits that returned before their deadline */
    long allocs;    /* allocations within the waits */
    int ok;
} run_rec;

/* nadv advances of dt from t = 0 with the options o; wait: 0 none, 1 warm,
 * 2 polling; each wait 300 us from its start. */
static run_rec run(const edl_model *m, edl_log *log, edl_sim_options o, int nadv, double dt, int wait) {
    run_rec r = {0};
    o.init = EDL_INIT_GIVEN;
    edl_sim *s = edl_sim_create(m, &o, log);
    r.ok = s && edl_sim_initialize(s, 0.0) == 0;
    int n = r.n = r.ok ? edl_sim_nstates(s) : 0;
    r.x = calloc((size_t)nadv * (n ? n : 1), sizeof(double));
    for (int k = 1; r.ok && k <= nadv; k++) {
        r.ok = edl_sim_advance(s, k * dt) == 0;
        memcpy(r.x + (size_t)(k - 1) * n, edl_sim_states(s), (size_t)n * sizeof(double));
        if (wait) {
            double due = mono_s() + 300e-6;
#if ALLOC_COUNTING
            alloc_armed = 1;
#endif
            r.warm += edl_sim_wait_until(s, due, wait == 1);
#if ALLOC_COUNTING
            alloc_armed = 0;
#endif
            if (mono_s() < due) r.late++;
        }
    }
#if ALLOC_COUNTING
    r.allocs = alloc_count;
    alloc_count = 0;
#endif
    if (s) edl_sim_get_stats(s, &r.st);
    edl_sim_free(s);
    return r;
}

/* the counters that do not depend on the threads' timing */
static int same_stats(const edl_sim_stats *a, const edl_sim_stats *b) {
    return a->steps == b->steps && a->rhs_evals == b->rhs_evals && a->jac_evals == b->jac_evals &&
           a->lin_setups == b->lin_setups && a->klu_factorizations == b->klu_factorizations &&
           a->err_test_fails == b->err_test_fails && a->nonlin_conv_fails == b->nonlin_conv_fails &&
           a->discards == b->discards && a->fixed_retries == b->fixed_retries &&
           a->dense_inversions == b->dense_inversions;
}

static void check_case(const char *what, const edl_model *m, edl_log *log, edl_sim_options o, int nadv, double dt) {
    run_rec plain = run(m, log, o, nadv, dt, 0), warm = run(m, log, o, nadv, dt, 1), poll = run(m, log, o, nadv, dt, 2);
    int n = plain.n;
    size_t bytes = (size_t)nadv * n * sizeof(double);
    printf("%s: %d advances, %ld RHS; warm evaluations %ld (polling %ld); allocations in the waits %ld\n", what, nadv,
           plain.st.rhs_evals, warm.warm, poll.warm, warm.allocs);
    CHECK(plain.ok && warm.ok && poll.ok, "%s: runs with and without waits", what);
    CHECK(warm.warm > 0, "%s: warm waits evaluate the model (%ld evaluations)", what, warm.warm);
    CHECK(poll.warm == 0, "%s: polling alone evaluates nothing (%ld)", what, poll.warm);
    CHECK(warm.late == 0 && poll.late == 0, "%s: no wait returns before its deadline (%d, %d)", what, warm.late,
          poll.late);
    CHECK(n > 0 && memcmp(plain.x, warm.x, bytes) == 0 && memcmp(plain.x, poll.x, bytes) == 0,
          "%s: the states after every advance identical bit for bit with and without waits", what);
    CHECK(same_stats(&plain.st, &warm.st) && same_stats(&plain.st, &poll.st),
          "%s: the statistics do not count the warm evaluations (RHS %ld, %ld)", what, plain.st.rhs_evals,
          warm.st.rhs_evals);
#if ALLOC_COUNTING
    CHECK(warm.allocs == 0, "%s: no allocation in a wait (%ld)", what, warm.allocs);
#endif
    free(plain.x); free(warm.x); free(poll.x);
}

static const char *decay =
    "components:\n"
    "  d: {plugin: test.switch_decay, k1: 1.0, k2: 2.0e4, t_sw: 0.5, x_inf: 0.25}\n"
    "outputs: {y: d.y}\n";

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 1);
    edl_model *m = edl_model_parse(chain_yaml, strlen(chain_yaml), "chain.yaml", ".", reg, &log);
    edl_model *md = edl_model_parse(decay, strlen(decay), "decay.yaml", ".", reg, &log);
    CHECK(m != NULL && md != NULL, "models parse");
    if (!m || !md) return check_done();

    edl_sim_options o;
    edl_sim_options_default(&o);
    o.init = EDL_INIT_GIVEN;
    edl_sim *s = edl_sim_create(m, &o, &log);
    CHECK(s && edl_sim_initialize(s, 0.0) == 0, "a simulation starts");
    if (s) {
        double past = mono_s() - 1e-3;
        int c = edl_sim_wait_until(s, past, 1);
        CHECK(c == 0, "a deadline passed: back at once, nothing evaluated (%d)", c);
        double due = mono_s() + 2e-3;
        c = edl_sim_wait_until(s, due, 1);
        double back = mono_s();
        CHECK(back >= due, "returns at or after the deadline (%.1f us after)", 1e6 * (back - due));
        CHECK(c > 0, "2 ms of waiting, warm: the model evaluated (%d times)", c);
    }
    edl_sim_free(s);

    edl_sim_options fx = o;
    fx.fixed_step = 1e-3;
    fx.jac_async_steps = 4;
    check_case("chain, fixed step 1 ms, async L = 4", m, &log, fx, 300, 1e-3);
    check_case("chain, CVODE", m, &log, o, 30, 1e-2);
    edl_sim_options fd = o;
    fd.fixed_step = 1e-3;
    fd.jac_async_steps = 4;
    check_case("switch_decay, fixed step 1 ms, async L = 4", md, &log, fd, 800, 1e-3);

    edl_model_free(m);
    edl_model_free(md);
    edl_registry_free(reg);
    return check_done();
}

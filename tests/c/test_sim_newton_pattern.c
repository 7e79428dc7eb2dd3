/* test_sim_newton_pattern — CVODE's Newton matrix leaves out the entries
 * that have been zero in every Jacobian so far and takes them back in when a
 * Jacobian has them nonzero (sim_solve.c, newton_live_init / newton_recouple).
 * test.late_coupling: x1' = -a x1 + c(t) x2, x2' = -b x2, c = 0 before
 * t_on = 0.5 s; its pattern is the whole 2 x 2 block.  Checks:
 *  - before t_on the Newton pattern is the diagonal (x1 does not see x2 yet,
 *    x2 never sees x1);
 *  - after t_on (x1, x2) is back in and (x2, x1) still out;
 *  - x1 and x2 at 2 s equal the closed form to 1e-7 (a matrix that missed
 *    the coupling after t_on would still converge, so the pattern checks
 *    above are what fail if the entry were not taken back);
 *  - trace_coupling full and the fixed step keep the whole block;
 *  - 40 such components whose couplings start 0.1 s apart: the first
 *    growths are taken one by one, and after 32 of them (a restart each)
 *    the whole pattern is kept, (x2, x1) of every component included. */
#include <math.h>
#include "check.h"
#include "sim_registry.h"
#include "edl/sim.h"

static const char *text =
    "components:\n"
    "  l: {plugin: test.late_coupling, a: 1.0, b: 3.0, c: 5.0, t_on: 0.5}\n"
    "outputs: {x1: l.x1, x2: l.x2}\n";

static int has(edl_sim *s, int i, int j) {
    const int *cp, *ri;
    if (edl_sim_newton_pattern(s, &cp, &ri) < 0) return -1;
    for (int k = cp[j]; k < cp[j + 1]; k++)
        if (ri[k] == i) return 1;
    return 0;
}

static edl_sim *start(const edl_model *m, edl_log *log, edl_trace_coupling tc, double h) {
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.rtol = o.atol = 1e-10;
    o.init = EDL_INIT_GIVEN;
    o.trace_coupling = tc;
    o.fixed_step = h;
    return sim_test_start(m, &o, NULL, 0.0, log);
}

/* NLATE components l<k> with t_on = 0.1 k s */
#define NLATE 40
static edl_model *late_model(edl_registry *reg, edl_log *log) {
    static char text_n[NLATE * 96 + 64];
    size_t len = (size_t)snprintf(text_n, sizeof text_n, "components:\n");
    for (int k = 1; k <= NLATE; k++)
        len += (size_t)snprintf(text_n + len, sizeof text_n - len,
                                "  l%d: {plugin: test.late_coupling, a: 1.0, b: 3.0, c: 5.0, t_on: %.1f}\n", k, 0.1 * k);
    return edl_model_parse(text_n, len, "late_n.yaml", ".", reg, log);
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 1);
    edl_model *m = edl_model_parse(text, strlen(text), "late.yaml", ".", reg, &log);
    CHECK(m != NULL, "the model loads");
    if (m) {
        const double a = 1.0, b = 3.0, c = 5.0, t_on = 0.5, t1 = 2.0;
        edl_sim *s = start(m, &log, EDL_TRACE_AUTO, 0.0), *f = start(m, &log, EDL_TRACE_FULL, 0.0),
                *x = start(m, &log, EDL_TRACE_AUTO, 1e-3);
        CHECK(s && f && x, "the simulations start");
        if (s && f && x) {
            const int *cp, *ri;
            CHECK(edl_sim_advance(s, 0.25) == 0 && edl_sim_advance(f, 0.25) == 0 && edl_sim_advance(x, 0.25) == 0,
                  "to 0.25 s");
            CHECK(edl_sim_newton_pattern(s, &cp, &ri) == 2 && has(s, 0, 0) == 1 && has(s, 1, 1) == 1,
                  "before t_on: the diagonal only (%d entries)", edl_sim_newton_pattern(s, &cp, &ri));
            CHECK(edl_sim_advance(s, t1) == 0 && edl_sim_advance(f, t1) == 0, "to 2 s");
            CHECK(has(s, 0, 1) == 1 && has(s, 1, 0) == 0 && edl_sim_newton_pattern(s, &cp, &ri) == 3,
                  "after t_on: (x1, x2) back in, (x2, x1) still out (%d entries)", edl_sim_newton_pattern(s, &cp, &ri));
            CHECK(edl_sim_newton_pattern(f, &cp, &ri) == 4 && edl_sim_newton_pattern(x, &cp, &ri) == 4,
                  "trace_coupling full and the fixed step: the whole block");
            /* x1 = x1(t_on) e^{-a (t - t_on)} + c x2(0) (e^{-b t} - e^{-a (t - t_on) - b t_on}) / (a - b) */
            double x1_on = exp(-a * t_on);
            double x1 = x1_on * exp(-a * (t1 - t_on)) + c * (exp(-b * t1) - exp(-a * (t1 - t_on) - b * t_on)) / (a - b);
            const double *y = edl_sim_outputs(s), *yf = edl_sim_outputs(f);
            printf("x1(2 s) = %.12g (auto), %.12g (full), closed form %.12g\n", y[0], yf[0], x1);
            CHECK(fabs(y[0] - x1) < 1e-7 && fabs(y[1] - exp(-b * t1)) < 1e-7, "auto: the closed form at 2 s");
            CHECK(fabs(yf[0] - x1) < 1e-7, "full: the closed form at 2 s");
        }
        edl_sim_free(s);
        edl_sim_free(f);
        edl_sim_free(x);
    }
    edl_model_free(m);
    edl_model *mn = late_model(reg, &log);
    CHECK(mn != NULL, "the model of %d components loads", NLATE);
    edl_sim *sn = mn ? start(mn, &log, EDL_TRACE_AUTO, 0.0) : NULL;
    CHECK(sn != NULL, "it starts");
    if (sn) {
        const int *cp, *ri;
        CHECK(edl_sim_advance(sn, 1.05) == 0, "to 1.05 s");
        int n1 = edl_sim_newton_pattern(sn, &cp, &ri);
        /* the diagonals and the couplings started so far (each found at a
         * Jacobian after its t_on, one growth each) */
        CHECK(n1 > 2 * NLATE && n1 <= 2 * NLATE + 10, "at 1.05 s: %d entries (diagonals %d, 10 couplings started)",
              n1, 2 * NLATE);
        CHECK(edl_sim_advance(sn, 4.5) == 0, "to 4.5 s");
        int n2 = edl_sim_newton_pattern(sn, &cp, &ri), back = 1;
        for (int k = 0; k < NLATE; k++) back &= has(sn, 2 * k + 1, 2 * k) == 1;
        CHECK(n2 == 4 * NLATE && back, "at 4.5 s the whole pattern, (x2, x1) included: %d of %d entries", n2,
              4 * NLATE);
    }
    edl_sim_free(sn);
    edl_model_free(mn);
    edl_registry_free(reg);
    return check_done();
}

/* test_sim_inputs — how cycle columns reach the components between rows:
 * `interpolation: linear` (default) and `interpolation: hold` (the row's
 * value until the next row, as a 0/1 flag per second of a test cycle).
 * Two integrators fed by the same column u = 1, 3, 3, 0, 2 at 5 rows 1 s apart:
 * held, the integral at 4 s is the sum 7 (rectangles); linear, 7.5
 * (trapezoids).  Exact for both solvers: CVODE at tight tolerance, and the
 * fixed-step ROS2, whose last stage of a step ending on a row must still see
 * the held value of the step's own segment (it integrates a constant
 * exactly, so a step that saw the next row's value would be off by h/2 times
 * the jump), also with 1 ms steps, whose sum reaches a row only to rounding.
 * Rows at a cycle row show that row's held value.
 * CVODE stops only at the rows where a held input changes: 20 s of a lag
 * (x' = -x / (5 s)) and of a straight-line input, with one held jump, take
 * no more than a few steps more with rows 1 s apart than with rows at 0,
 * 10 and 20 s only (a stop at every row takes 40 more),
 * and every integral stays exact.
 * No step passes a row unseen: a single triangle of u_lin (0, 1, 0 at 100,
 * 101, 102 s) in 200 s of u = 0, where CVODE's steps grow without bound
 * and the end looks like the start, integrates to its area 1 (a step from
 * 0 to 200 s saw u = 0 at both ends and kept 0).
 * Inputs set directly, by index (edl_sim_set_input_at) or by name, leave
 * the cycle for good and are held: 1 s at u_lin = 4 adds exactly 4 to its
 * integral (the cycle's ramp from 1 to 3 would add 2), while u_hold still
 * follows the cycle; indices out of range and unknown names are refused,
 * logged, and change nothing. */
#include "check.h"
#include "sim_registry.h"
#include "edl/csv.h"
#include "edl/model.h"
#include "edl/registry.h"
#include "edl/sim.h"

/* the two integrators, and a lag x' = -0.2 x / s whose dynamics set CVODE's steps */
static const char *model_text =
    "components:\n"
    "  held: {plugin: edl.signal.integrator}\n"
    "  lin: {plugin: edl.signal.integrator}\n"
    "  lag: {plugin: edl.signal.integrator, k: -0.2, y0: 1}\n"
    "connections:\n"
    "  - [lag.y_out, lag.u]\n"
    "inputs:\n"
    "  u_hold: {to: held.u, interpolation: hold}\n"
    "  u_lin: {to: lin.u, interpolation: linear}\n"
    "outputs:\n"
    "  y_hold: held.y_out\n"
    "  y_lin: lin.y_out\n"
    "  u_seen: held.u\n"
    "  y_lag: lag.y_out\n";
/* rows at T0 + 0..4 s: late in a cycle, where a sum of 1 ms steps is off a row by more than at 0 */
#define T0 31.0
static const char *cycle_text = "time,u_hold,u_lin\n31,1,1\n32,3,3\n33,3,3\n34,0,0\n35,2,2\n";

typedef struct { double t[64], y_hold[64], y_lin[64], u[64]; int n; } rows;
static int take(void *user, double t, const double *y, int ny) {
    rows *r = user;
    if (r->n < 64 && ny == 4) {
        r->t[r->n] = t; r->y_hold[r->n] = y[0]; r->y_lin[r->n] = y[1]; r->u[r->n] = y[2];
        r->n++;
    }
    return 0;
}

static double at(const rows *r, const double *v, double t) {
    for (int i = 0; i < r->n; i++)
        if (fabs(r->t[i] - t) < 1e-6) return v[i];
    return NAN;
}

/* A simulation of m on cycle c from t0 at the given states, tolerance and
 * fixed step (0: CVODE); NULL if it does not start. */
static edl_sim *start(const edl_model *m, const edl_csv *c, double t0, double tol, double fixed_step, edl_log *log) {
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.init = EDL_INIT_GIVEN;
    o.rtol = o.atol = tol;
    o.fixed_step = fixed_step;
    return c ? sim_test_start(m, &o, c, t0, log) : NULL;
}

static void run(edl_model *m, edl_csv *c, edl_log *log, double fixed_step, const char *what) {
    edl_sim *s = start(m, c, T0, 1e-10, fixed_step, log);
    CHECK(s != NULL, "%s: starts", what);
    if (!s) return;
    rows r = {0};
    CHECK(edl_sim_run(s, 0.1, T0 + 4.0, take, &r, NULL) == 0, "%s: runs", what);
    CHECK(r.n == 41, "%s: 41 rows (%d)", what, r.n);
    CHECK_REL(at(&r, r.y_hold, T0 + 4.0), 7.0, 1e-9, 1.0);
    CHECK_REL(at(&r, r.y_lin, T0 + 4.0), 7.5, 1e-9, 1.0);
    CHECK_REL(at(&r, r.y_hold, T0 + 1.0), 1.0, 1e-9, 1.0);
    CHECK_REL(at(&r, r.y_hold, T0 + 3.5), 7.0, 1e-9, 1.0);   /* u = 0 from row 3 */
    CHECK(at(&r, r.u, T0 + 0.9) == 1.0 && at(&r, r.u, T0 + 1.0) == 3.0 && at(&r, r.u, T0 + 3.0) == 0.0,
          "%s: the held value 0.9 / 1.0 / 3.0 s after the first row is %g / %g / %g (expected 1 / 3 / 0)", what,
          at(&r, r.u, T0 + 0.9), at(&r, r.u, T0 + 1.0), at(&r, r.u, T0 + 3.0));
    edl_sim_free(s);
}

/* CVODE's steps over 20 s of the model, the inputs on one straight line
 * given at the rows 0, dt, 2 dt, ... 20 s, u_hold 1 and then 2 from 10 s;
 * the integrals are checked. */
static long steps_over_rows(edl_model *m, edl_log *log, double dt) {
    char text[16384];
    int k = snprintf(text, sizeof text, "time,u_hold,u_lin\n"), nr = (int)lround(20.0 / dt);
    for (int i = 0; i <= nr; i++) /* u_lin = 2 + t */
        k += snprintf(text + k, sizeof text - (size_t)k, "%.17g,%d,%.17g\n", dt * i, dt * i < 10.0 ? 1 : 2,
                      2.0 + dt * i);
    edl_csv *c = edl_csv_parse(text, (size_t)k, "rows.csv", log);
    edl_sim *s = start(m, c, 0.0, 1e-10, 0.0, log);
    long steps = -1;
    CHECK(s != NULL, "rows %g s apart: starts", dt);
    if (s && edl_sim_advance(s, 20.0) == 0) {
        const double *y = edl_sim_outputs(s);
        edl_sim_stats st;
        edl_sim_get_stats(s, &st);
        CHECK_REL(y[0], 30.0, 1e-9, 1.0);  /* 10 s at 1, 10 s at 2 */
        CHECK_REL(y[1], 240.0, 1e-9, 1.0); /* the integral of 2 + t over 20 s */
        CHECK_REL(y[3], exp(-4.0), 1e-6, 1.0);
        steps = st.steps;
    } else CHECK(0, "rows %g s apart: runs", dt);
    edl_sim_free(s);
    edl_csv_free(c);
    return steps;
}

/* Rows are not stops: 20 rows more on the same line cost CVODE no more
 * than a few steps (a stop at each would cut a step there). */
static void rows_are_not_stops(edl_model *m, edl_log *log) {
    long few = steps_over_rows(m, log, 10.0), many = steps_over_rows(m, log, 1.0);
    CHECK(few > 0 && many > 0 && many < few + 10,
          "3 rows: %ld CVODE steps, 21 rows on the same line: %ld (a stop at each row adds about 40)", few, many);
}

static void no_row_passed_unseen(edl_model *m, edl_log *log) {
    static const char text[] = "time,u_hold,u_lin\n0,1,0\n100,1,0\n101,1,1\n102,1,0\n200,1,0\n";
    edl_csv *c = edl_csv_parse(text, strlen(text), "pulse.csv", log);
    edl_sim *s = start(m, c, 0.0, 1e-6, 0.0, log);
    CHECK(s != NULL, "pulse: starts");
    if (s && edl_sim_advance(s, 200.0) == 0) {
        const double *y = edl_sim_outputs(s);
        CHECK_REL(y[0], 200.0, 1e-9, 1.0); /* u_hold = 1 throughout */
        CHECK_REL(y[1], 1.0, 1e-5, 1.0);   /* the triangle's area */
    } else CHECK(0, "pulse: runs");
    edl_sim_free(s);
    edl_csv_free(c);
}

static void set_directly(edl_model *m, edl_csv *c, edl_log *log) {
    int i_lin = edl_model_find_input(m, "u_lin"), i_hold = edl_model_find_input(m, "u_hold");
    CHECK(i_lin >= 0 && i_hold >= 0 && i_lin != i_hold && edl_model_find_input(m, "u") == -1,
          "find_input: u_lin %d, u_hold %d, u (none) %d", i_lin, i_hold, edl_model_find_input(m, "u"));
    edl_sim *s = start(m, c, T0, 1e-10, 0.0, log);
    CHECK(s != NULL, "set directly: starts");
    if (!s || i_lin < 0 || i_hold < 0) { edl_sim_free(s); return; }
    CHECK(edl_sim_set_input_at(s, i_lin, 4.0) == 0, "set_input_at(u_lin, 4)");
    CHECK(edl_sim_advance(s, T0 + 1.0) == 0, "set directly: first second");
    const double *y = edl_sim_outputs(s);
    CHECK_REL(y[1], 4.0, 1e-9, 1.0); /* held at 4, not the cycle's 1 -> 3 (2) */
    CHECK_REL(y[0], 1.0, 1e-9, 1.0); /* u_hold from the cycle */
    int errors = log->nerrors;
    CHECK(edl_sim_set_input_at(s, -1, 9.0) == -1 && edl_sim_set_input_at(s, edl_model_ninputs(m), 9.0) == -1 &&
              edl_sim_set_input(s, "u", 9.0) == -1 && log->nerrors == errors + 3,
          "index -1, index %d and name 'u' refused, each logged", edl_model_ninputs(m));
    CHECK(edl_sim_set_input(s, "u_hold", 0.5) == 0, "set_input(u_hold, 0.5)");
    CHECK(edl_sim_get_input(s, i_lin) == 4.0 && edl_sim_get_input(s, i_hold) == 0.5,
          "get_input: %g, %g (expected 4, 0.5: the refused calls changed nothing)", edl_sim_get_input(s, i_lin),
          edl_sim_get_input(s, i_hold));
    CHECK(edl_sim_advance(s, T0 + 2.0) == 0, "set directly: second second");
    y = edl_sim_outputs(s);
    CHECK_REL(y[1], 8.0, 1e-9, 1.0);
    CHECK_REL(y[0], 1.5, 1e-9, 1.0); /* 0.5 from the set, not the cycle's 3 */
    edl_sim_free(s);
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 0);
    edl_model *m = edl_model_parse(model_text, strlen(model_text), "inputs.yaml", ".", reg, &log);
    edl_csv *c = edl_csv_parse(cycle_text, strlen(cycle_text), "cycle.csv", &log);
    CHECK(m && c, "model and cycle parse");
    if (m && c) {
        run(m, c, &log, 0.0, "CVODE");
        run(m, c, &log, 0.1, "fixed step 0.1 s");
        /* 1 ms steps: 3000 of them sum to 3 s only to rounding; the step that
         * reaches a row must end on it, or the held value changes a step late */
        run(m, c, &log, 1e-3, "fixed step 1 ms");
        no_row_passed_unseen(m, &log);
        rows_are_not_stops(m, &log);
        set_directly(m, c, &log);
    }
    edl_csv_free(c);
    edl_model_free(m);

    /* a bad choice is refused with its line */
    static const char bad[] = "components:\n  a: {plugin: edl.signal.integrator}\ninputs:\n  u: {to: a.u, interpolation: cubic}\n";
    int errors = log.nerrors;
    edl_model *mb = edl_model_parse(bad, strlen(bad), "bad.yaml", ".", reg, &log);
    CHECK(mb == NULL && log.nerrors > errors, "interpolation: cubic is refused");
    edl_model_free(mb);
    edl_registry_free(reg);
    return check_done();
}

/* test_sim_output_wanted — the host's output_wanted (plugin ABI 1.4): the
 * solvers' evaluations want only the outputs a component input reads, the
 * reporting evaluations (output rows, edl_sim_outputs) every output.
 * test.wanted_probe: x' = -k x, y_wired = x, y_extra = 2 x computed only
 * when wanted (it counts its calls).  Checks:
 *  - y_wired feeds a gain, y_extra only the model's outputs: a solver
 *    evaluation (edl_sim_rhs) does not compute y_extra, edl_sim_outputs
 *    does, with the closed-form value;
 *  - over a run with rows every 0.1 s, y_extra is computed once a row (not
 *    at the solver's many evaluations) and every row has 2 x0 e^(-k t);
 *  - with y_extra wired to a gain as well, every evaluation computes it and
 *    the gain's output follows it;
 *  - the test harness (plugin unit tests) wants every output. */
#include <math.h>
#include "check.h"
#include "sim_registry.h"
#include "edl/harness.h"
#include "edl/sim.h"

static const char *text_extra_free =
    "components:\n"
    "  p: {plugin: test.wanted_probe, k: 2.0}\n"
    "  g: {plugin: edl.signal.gain, k: 3.0}\n"
    "connections:\n"
    "  - [p.y_wired, g.u]\n"
    "outputs: {extra: p.y_extra, wired3: g.y}\n";
static const char *text_extra_wired =
    "components:\n"
    "  p: {plugin: test.wanted_probe, k: 2.0}\n"
    "  g: {plugin: edl.signal.gain, k: 3.0}\n"
    "connections:\n"
    "  - [p.y_extra, g.u]\n"
    "outputs: {extra: p.y_extra, extra3: g.y}\n";

typedef struct {
    int n, bad;
    double f1; /* the second output over y_extra: the gain's 3 x over 2 x, or 3 */
} rows_seen;

static long *calls, *extra_calls;

static int on_row(void *user, double t, const double *y, int ny) {
    rows_seen *r = user;
    double want = 2.0 * exp(-2.0 * t);
    if (ny != 2 || fabs(y[0] - want) > 1e-6 || fabs(y[1] - r->f1 * want) > 1e-6) r->bad++;
    r->n++;
    return 0;
}

static edl_sim *start(edl_model *m, edl_log *log) {
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.rtol = o.atol = 1e-9;
    o.init = EDL_INIT_GIVEN;
    return sim_test_start(m, &o, NULL, 0.0, log);
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 1);
    void *so = NULL, *so2 = NULL;
    edl_model *m = edl_model_parse(text_extra_free, strlen(text_extra_free), "free.yaml", ".", reg, &log);
    calls = sim_test_counter("wanted_probe", "wanted_probe_calls", &so);
    extra_calls = sim_test_counter("wanted_probe", "wanted_probe_extra_calls", &so2);
    CHECK(m && calls && extra_calls, "the model loads and the probe's counters are found");
    edl_sim *s = m && calls && extra_calls ? start(m, &log) : NULL;
    CHECK(s != NULL, "the simulation starts");
    if (s) {
        double x[1] = {0.5}, xdot[1];
        long c0 = *calls, e0 = *extra_calls;
        CHECK(edl_sim_rhs(s, 0.0, x, xdot) == 0 && fabs(xdot[0] + 1.0) < 1e-15, "a solver evaluation: xdot = -k x");
        CHECK(*calls == c0 + 1 && *extra_calls == e0, "it computed y_wired but not y_extra (%ld, %ld calls)",
              *calls - c0, *extra_calls - e0);
        edl_sim_states(s)[0] = 0.25;
        const double *y = edl_sim_outputs(s);
        CHECK(*extra_calls == e0 + 1 && y[0] == 0.5 && y[1] == 0.75, "edl_sim_outputs computes it: extra %g, 3 x %g",
              y[0], y[1]);
        edl_sim_states(s)[0] = 1.0;
        rows_seen r = {0, 0, 1.5};
        c0 = *calls;
        e0 = *extra_calls;
        CHECK(edl_sim_run(s, 0.1, 1.0, on_row, &r, NULL) == 0, "a run to 1 s");
        long rows_extra = *extra_calls - e0, all = *calls - c0;
        printf("run: %d rows, %ld outputs() calls, %ld with y_extra\n", r.n, all, rows_extra);
        CHECK(r.n == 11 && r.bad == 0, "every row has y_extra = 2 e^(-k t) (%d rows, %d off)", r.n, r.bad);
        CHECK(rows_extra == r.n && all > 3 * r.n, "y_extra once a row, the solver's %ld evaluations without it",
              all - rows_extra);
    }
    edl_sim_free(s);
    edl_model_free(m);

    m = edl_model_parse(text_extra_wired, strlen(text_extra_wired), "wired.yaml", ".", reg, &log);
    s = m ? start(m, &log) : NULL;
    CHECK(s != NULL, "y_extra wired to the gain: the simulation starts");
    if (s) {
        double x[1] = {0.5}, xdot[1];
        long c0 = *calls, e0 = *extra_calls;
        CHECK(edl_sim_rhs(s, 0.0, x, xdot) == 0 && *calls - c0 == *extra_calls - e0 && *calls > c0,
              "a solver evaluation computes the wired y_extra");
        rows_seen r = {0, 0, 3.0};
        CHECK(edl_sim_run(s, 0.1, 1.0, on_row, &r, NULL) == 0 && r.n == 11 && r.bad == 0,
              "every row: y_extra = 2 e^(-k t) and the gain 3 y_extra (%d rows, %d off)", r.n, r.bad);
    }
    edl_sim_free(s);
    edl_model_free(m);

    /* the harness runs one instance alone: every output wanted */
    const edl_component_desc *d = edl_registry_find(reg, "test.wanted_probe");
    edl_harness *h = d ? edl_harness_create(d, NULL, &log) : NULL;
    CHECK(h && edl_harness_setup(h) == EDL_OK, "the harness sets the probe up");
    if (h) {
        long e0 = *extra_calls;
        edl_harness_x(h)[0] = 0.4;
        CHECK(edl_harness_eval(h, 0.0) == EDL_OK && *extra_calls == e0 + 1 && edl_harness_y(h)[1] == 0.8,
              "the harness wants y_extra: %g", edl_harness_y(h)[1]);
        edl_harness_free(h);
    }
    if (so) dlclose(so);
    if (so2) dlclose(so2);
    edl_registry_free(reg);
    return check_done();
}

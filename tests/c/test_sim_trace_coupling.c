/* test_sim_trace_coupling — the time integrators' Newton matrix without the
 * rare trace species' effect on the other states (edl_sim_options
 * trace_coupling, sim_solve.c newton_pattern).
 * truck13l with its EECU from the WHTC's first row (idle: NOx 2e-5 of the
 * exhaust mass, soot 2e-6, no HC or CO) into its first load:
 *   - the Newton pattern is the structural pattern less entries of
 *     EDL_STATE_TRACE columns, each in a row that is not of the same species,
 *     and less entries zero in the Jacobian (test_sim_newton_pattern);
 *   - at the start every trace species is left out (all below 1e-4);
 *   - by 30 s NOx has risen above 1e-4 and is back in whole; soot, HC and CO
 *     are still out;
 *   - the outputs are within the tolerance's global error (against rtol
 *     1e-8) as with the whole Jacobian (trace_coupling full): the iteration
 *     solves the same equations;
 *   - fixed step keeps the whole matrix (a W-method's error grows with W - J). */
#include <math.h>
#include "check.h"
#include "sim_registry.h"
#include "edl/sim.h"

/* Index of entry (i, j) in a CSC pattern, -1 if absent. */
static int entry(const int *cp, const int *ri, int i, int j) {
    for (int k = cp[j]; k < cp[j + 1]; k++)
        if (ri[k] == i) return k;
    return -1;
}

static int is_species(const char *name, const char *sp) {
    const char *dot = strrchr(name, '.');
    return dot && !strcmp(dot + 1, sp);
}

static int is_trace(const char *name) {
    return is_species(name, "m_NOx") || is_species(name, "m_soot") || is_species(name, "m_HC") ||
           is_species(name, "m_CO");
}

/* Every Newton entry is a pattern entry; every entry left out is of a trace
 * column in a row not of its species, or zero in the Jacobian here (CVODE
 * leaves out the entries zero in every Jacobian so far, sim_solve.c
 * newton_live_init).  A trace column is counted whole (whole[4], per
 * species) when each entry of it left out is zero here: the trace rule
 * leaves out nothing of it; all[4] counts the species' columns. */
static int check_subset(edl_sim *s, int whole[4], int all[4]) {
    const int *cp, *ri, *ncp, *nri;
    int nnz = edl_sim_pattern(s, &cp, &ri), nt = edl_sim_newton_pattern(s, &ncp, &nri), n = edl_sim_nstates(s);
    double *J = malloc((size_t)n * n * sizeof(double));
    const char *sp[4] = {"m_NOx", "m_soot", "m_HC", "m_CO"};
    int ok = J && nt > 0 && nt <= nnz && edl_sim_jacobian_dense(s, edl_sim_time(s), edl_sim_states(s), 1, J) == 0;
    for (int q = 0; q < 4; q++) whole[q] = all[q] = 0;
    for (int j = 0; j < n && ok; j++) {
        const char *cj = edl_sim_state_name(s, j);
        int cut = 0;
        for (int k = ncp[j]; k < ncp[j + 1]; k++) ok &= entry(cp, ri, nri[k], j) >= 0;
        for (int k = cp[j]; k < cp[j + 1]; k++) {
            int i = ri[k];
            if (entry(ncp, nri, i, j) >= 0 || J[(size_t)j * n + i] == 0.0) continue;
            const char *dot = strrchr(cj, '.');
            ok &= is_trace(cj) && !(dot && is_species(edl_sim_state_name(s, i), dot + 1));
            cut++;
        }
        for (int q = 0; q < 4; q++)
            if (is_species(cj, sp[q])) { all[q]++; whole[q] += cut == 0; }
    }
    free(J);
    return ok;
}

static edl_sim *start(edl_model *m, const edl_csv *c, edl_log *log, edl_trace_coupling tc, double h, double tol) {
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.rtol = o.atol = tol;
    o.trace_coupling = tc;
    o.fixed_step = h;
    return sim_test_start(m, &o, c, edl_csv_col(c, 0)[0], log);
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 0);
    edl_model *m = edl_model_load(TEST_DATA("engines/truck13l/truck13l_eecu.yaml"), reg, &log);
    edl_csv *c = m ? edl_csv_load(TEST_DATA("cycles/whtc_truck13l.csv"), &log) : NULL;
    CHECK(c != NULL, "truck13l_eecu and the WHTC load");
    if (c) {
        double t0 = edl_csv_col(c, 0)[0];
        edl_sim *a = start(m, c, &log, EDL_TRACE_AUTO, 0, 1e-6), *f = start(m, c, &log, EDL_TRACE_FULL, 0, 1e-6),
                *r = start(m, c, &log, EDL_TRACE_FULL, 0, 1e-8);
        CHECK(a && f && r, "the simulations start");
        const int *cp, *ri;
        if (a && f && r) {
            int whole[4], all[4];
            CHECK(edl_sim_advance(a, t0 + 1.0) == 0 && edl_sim_advance(f, t0 + 1.0) == 0, "first second");
            CHECK(check_subset(a, whole, all), "Newton pattern: the pattern less trace columns' entries in other rows");
            CHECK(all[0] == 8 && whole[0] == 0 && whole[1] == 0 && whole[2] == 0 && whole[3] == 0,
                  "at idle every trace species is left out (NOx columns whole: %d of %d)", whole[0], all[0]);
            CHECK(edl_sim_newton_pattern(f, &cp, &ri) == edl_sim_pattern(f, &cp, &ri), "full: the whole pattern");
            /* outputs every second to 30 s against those at rtol 1e-8: the
             * largest error of each over its largest magnitude */
            int ny = edl_model_noutputs(m), ok = 1;
            double da[128] = {0}, df[128] = {0}, ymax[128] = {0};
            for (double t = t0 + 1.0; t <= t0 + 30.0 + 1e-9 && ok; t += 1.0) {
                ok = edl_sim_advance(a, t) == 0 && edl_sim_advance(f, t) == 0 && edl_sim_advance(r, t) == 0;
                const double *ya = edl_sim_outputs(a), *yf = edl_sim_outputs(f), *yr = edl_sim_outputs(r);
                for (int i = 0; i < ny && i < 128; i++) {
                    da[i] = fmax(da[i], fabs(ya[i] - yr[i]));
                    df[i] = fmax(df[i], fabs(yf[i] - yr[i]));
                    ymax[i] = fmax(ymax[i], fabs(yr[i]));
                }
            }
            CHECK(ok, "30 s of the WHTC");
            CHECK(check_subset(a, whole, all), "Newton pattern after the first load");
            CHECK(whole[0] == all[0] && whole[1] == 0 && whole[2] == 0 && whole[3] == 0,
                  "NOx back in whole (%d of %d columns), soot, HC, CO still out", whole[0], all[0]);
            double worst = 0, worst_f = 0;
            int wi = 0;
            for (int i = 0; i < ny && i < 128; i++) {
                double e = da[i] / (ymax[i] + 1e-300);
                worst_f = fmax(worst_f, df[i] / (ymax[i] + 1e-300));
                if (e > worst) { worst = e; wi = i; }
            }
            printf("largest error of the outputs to 30 s (of its magnitude): auto %.2e (%s), full %.2e\n", worst,
                   edl_model_output_name(m, wi), worst_f);
            /* the global error of a 1e-6 run, either matrix: a few 1e-4 at most in the
             * sensitive outputs (x_egr over the motoring rows' valve leakage);
             * a wrong Newton matrix that still converged would not be here */
            edl_sim_stats sa, sf;
            edl_sim_get_stats(a, &sa);
            edl_sim_get_stats(f, &sf);
            printf("steps %ld / %ld, Newton convergence failures %ld / %ld, Jacobians %ld / %ld (auto / full)\n",
                   sa.steps, sf.steps, sa.nonlin_conv_fails, sf.nonlin_conv_fails, sa.jac_evals, sf.jac_evals);
            CHECK(ok && worst < 1e-3 && worst_f < 1e-3, "auto within its tolerance (%.2e at %s; full %.2e)",
                  worst, edl_model_output_name(m, wi), worst_f);
        }
        edl_sim_free(a);
        edl_sim_free(f);
        edl_sim_free(r);
        edl_sim *x = start(m, c, &log, EDL_TRACE_AUTO, 1e-3, 1e-6);
        CHECK(x && edl_sim_advance(x, t0 + 5.0) == 0, "fixed step runs");
        if (x) {
            const int *fcp, *fri;
            CHECK(edl_sim_newton_pattern(x, &cp, &ri) == edl_sim_pattern(x, &fcp, &fri), "fixed step: the whole matrix");
        }
        edl_sim_free(x);
    }
    edl_csv_free(c);
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

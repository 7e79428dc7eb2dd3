/* test_sim_dependencies — the Jacobian pattern the host builds from the
 * components' declared dependencies (org.edl.dependencies/1) covers every
 * entry a dense one-column-at-a-time finite difference finds, for every
 * shipped engine, at states along its cycle and at states scattered around
 * them (flows reversed, limiters crossed); and the declarations are used:
 * the cylinder's intake flow keeps the exhaust manifold out of the intake
 * manifold's rows, the ECU's commands keep the torque feedback out of the
 * throttle's and valves' neighbours. */
#include "check.h"
#include "sim_registry.h"
#include "edl/csv.h"
#include "edl/model.h"
#include "edl/registry.h"
#include "edl/sim.h"

static int in_pattern(const int *cp, const int *ri, int i, int j) {
    for (int k = cp[j]; k < cp[j + 1]; k++)
        if (ri[k] == i) return 1;
    return 0;
}

/* Largest |J_ij| nominal-scaled outside the pattern at x; -1 when the RHS
 * refuses x (a scattered state may be infeasible). */
static double outside(edl_sim *s, const double *x, double *J, char *where, size_t cap) {
    int n = edl_sim_nstates(s);
    const int *cp, *ri;
    const double *nom = edl_sim_nominal(s);
    edl_sim_pattern(s, &cp, &ri);
    if (edl_sim_jacobian_dense(s, edl_sim_time(s), x, 0, J)) return -1;
    double worst = 0;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            double v = fabs(J[(size_t)j * n + i]) * nom[j] / nom[i];
            if (v > worst && !in_pattern(cp, ri, i, j)) {
                worst = v;
                snprintf(where, cap, "d %s / d %s", edl_sim_state_name(s, i), edl_sim_state_name(s, j));
            }
        }
    return worst;
}

static void check_engine(edl_registry *reg, edl_log *log, const char *model, const char *cycle,
                         const double *times, int ntimes) {
    edl_model *m = edl_model_load(model, reg, log);
    edl_csv *c = edl_csv_load(cycle, log);
    CHECK(m && c, "%s and %s load", model, cycle);
    if (!m || !c) { edl_model_free(m); edl_csv_free(c); return; }
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.init = EDL_INIT_GIVEN;
    edl_sim *s = edl_sim_create(m, &o, log);
    CHECK(s && edl_sim_bind_cycle(s, c) == 0 && edl_sim_initialize(s, times[0]) == 0, "%s starts", model);
    int n = s ? edl_sim_nstates(s) : 0, checked = 0;
    double *J = malloc(sizeof(double) * (size_t)n * n + 1), *x = malloc(sizeof(double) * n + 1);
    char where[256] = "";
    unsigned seed = 12345;
    for (int k = 0; s && k < ntimes; k++) {
        if (k && edl_sim_advance(s, times[k])) { CHECK(0, "%s advances to %g s", model, times[k]); break; }
        for (int rep = 0; rep < 6; rep++) {
            memcpy(x, edl_sim_states(s), sizeof(double) * n);
            /* rep 0: the state on the trajectory; then every state moved by up
             * to +-3 % (volume pressures enough to reverse the small flows) */
            for (int i = 0; rep && i < n; i++) {
                seed = seed * 1103515245u + 12345u;
                x[i] *= 1.0 + 0.03 * (((seed >> 8) & 0xffff) / 32767.5 - 1.0);
            }
            double w = outside(s, x, J, where, sizeof where);
            if (w < 0) continue;
            checked++;
            CHECK(w == 0, "%s at t = %g s (sample %d): the pattern misses %s (%.3g /s scaled)", model,
                  times[k], rep, where, w);
        }
    }
    CHECK(checked >= ntimes * 3, "%s: %d states checked", model, checked);
    if (s) {
        const int *cp, *ri;
        edl_sim_pattern(s, &cp, &ri);
        printf("%s: %d states, %d entries (%.0f %% of dense), %d colours, %d states checked\n", model, n,
               cp[n], 100.0 * cp[n] / ((double)n * n), edl_sim_ncolors(s), checked);
    }
    free(J); free(x);
    edl_sim_free(s);
    edl_csv_free(c);
    edl_model_free(m);
}

static int idx(edl_sim *s, const char *name) {
    int i = edl_sim_find_state(s, name);
    CHECK(i >= 0, "state %s exists", name);
    return i;
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 0);

    const double t_steps[] = {0.0, 30.0, 95.0, 160.0};
    const double t_whtc[] = {1.0, 40.0, 120.0, 260.0};
    check_engine(reg, &log, TEST_DATA("engines/we2011/we2011.yaml"), TEST_DATA("cycles/we2011_steps.csv"), t_steps, 4);
    check_engine(reg, &log, TEST_DATA("engines/we2011/we2011_actuators.yaml"), TEST_DATA("cycles/we2011_steps.csv"), t_steps, 4);
    check_engine(reg, &log, TEST_DATA("engines/we2011/we2011_eecu.yaml"), TEST_DATA("cycles/whtc_we2011.csv"), t_whtc, 4);
    check_engine(reg, &log, TEST_DATA("engines/truck13l/truck13l.yaml"), TEST_DATA("cycles/we2011_steps.csv"), t_steps, 4);
    check_engine(reg, &log, TEST_DATA("engines/truck13l/truck13l_eecu.yaml"), TEST_DATA("cycles/whtc_truck13l.csv"), t_whtc, 4);

    /* the declarations are used, not only tolerated */
    edl_model *m = edl_model_load(TEST_DATA("engines/truck13l/truck13l_eecu.yaml"), reg, &log);
    edl_sim *s = m ? edl_sim_create(m, NULL, &log) : NULL;
    CHECK(s != NULL, "truck13l_eecu assembles");
    if (s) {
        const int *cp, *ri;
        edl_sim_pattern(s, &cp, &ri);
        CHECK(!in_pattern(cp, ri, idx(s, "im.U"), idx(s, "em.U")),
              "the intake manifold's energy does not read the exhaust manifold (cylinder intake flow)");
        CHECK(!in_pattern(cp, ri, idx(s, "v_ic.U"), idx(s, "em.U")),
              "the charge-air cooler volume does not read the exhaust manifold (ECU throttle command)");
        CHECK(in_pattern(cp, ri, idx(s, "em.U"), idx(s, "im.U")),
              "the exhaust manifold reads the intake manifold (cylinder exhaust flow)");
        CHECK(in_pattern(cp, ri, idx(s, "ecu.x_I"), idx(s, "em.U")),
              "the ECU's torque integrator reads the exhaust manifold (through M_e)");
    }
    edl_sim_free(s);
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

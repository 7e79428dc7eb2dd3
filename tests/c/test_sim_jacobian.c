/* test_sim_jacobian — the coloured finite-difference Jacobian (one RHS
 * evaluation per colour, Curtis-Powell-Reid) equals the dense one-column-
 * at-a-time FD Jacobian to 1e-6 relative on a 64-state network, the
 * structural pattern covers every non-zero, and colouring saves
 * evaluations.  Network: six volumes in series between two ambients. */
#include "check.h"
#include "sim_registry.h"
#include "edl/sim.h"

/* ambient -> orifice -> v1 -> orifice -> ... -> v6 -> orifice -> ambient */
static void chain(char *buf, size_t cap, int nv) {
    size_t k = (size_t)snprintf(buf, cap, "components:\n  amb_in: {plugin: edl.ambient, p: 3.0e5, T: 320}\n"
                                          "  amb_out: {plugin: edl.ambient, p: 1.0e5, T: 300}\n");
    for (int i = 0; i <= nv; i++)
        k += (size_t)snprintf(buf + k, cap - k, "  o%d: {plugin: edl.orifice, A: %g}\n", i, (2.0 - 0.1 * i) * 1e-5);
    for (int i = 1; i <= nv; i++)
        k += (size_t)snprintf(buf + k, cap - k, "  v%d: {plugin: edl.volume, V: %g, p_init: %g, T_init: %g%s}\n", i,
                              0.004 + 0.001 * i, 3.0e5 - 3.0e4 * i, 330.0 - 5 * i,
                              i % 2 ? "" : ", composition: exhaust, lambda: 1.4");
    k += (size_t)snprintf(buf + k, cap - k, "connections:\n  - [amb_in.port, o0.a]\n");
    for (int i = 1; i <= nv; i++) k += (size_t)snprintf(buf + k, cap - k, "  - [o%d.b, v%d.port, o%d.a]\n", i - 1, i, i);
    snprintf(buf + k, cap - k, "  - [o%d.b, amb_out.port]\n", nv);
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 0);
    static char text[8192];
    chain(text, sizeof text, 6);
    edl_model *m = edl_model_parse(text, strlen(text), "chain.yaml", ".", reg, &log);
    CHECK(m != NULL, "model parses");
    if (!m) return check_done();
    edl_sim *s = edl_sim_create(m, NULL, &log);
    CHECK(s != NULL, "model assembles");
    if (!s) return check_done();
    int n = edl_sim_nstates(s);
    CHECK(n >= 20, "at least 20 states (%d)", n);
    /* perturb the state away from the symmetric start so all flows differ */
    double *x = edl_sim_states(s);
    for (int i = 0; i < n; i++) x[i] *= 1.0 + 0.01 * sin(1.0 + i);
    double *Jc = malloc(sizeof(double) * n * n), *Jd = malloc(sizeof(double) * n * n);
    CHECK(edl_sim_jacobian_dense(s, 0.0, x, 1, Jc) == 0, "coloured Jacobian");
    CHECK(edl_sim_jacobian_dense(s, 0.0, x, 0, Jd) == 0, "dense Jacobian");
    const int *cp, *ri;
    edl_sim_pattern(s, &cp, &ri);
    double worst = 0, outside = 0, jmax = 0;
    for (int k = 0; k < n * n; k++) jmax = fmax(jmax, fabs(Jd[k]));
    int nonzero = 0;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            double d = Jd[(size_t)j * n + i], c = Jc[(size_t)j * n + i];
            int in = 0;
            for (int k = cp[j]; k < cp[j + 1]; k++) in |= ri[k] == i;
            if (!in) outside = fmax(outside, fabs(d));
            if (d != 0) nonzero++;
            double scale = fmax(fabs(d), 1e-9 * jmax);
            worst = fmax(worst, fabs(c - d) / scale);
        }
    CHECK(nonzero > 3 * n, "the Jacobian is not trivial (%d non-zeros)", nonzero);
    CHECK(outside == 0, "pattern covers every non-zero entry (largest outside %.3g)", outside);
    CHECK(worst <= 1e-6, "coloured = dense FD to 1e-6 relative (worst %.3g)", worst);
    CHECK(edl_sim_ncolors(s) < n, "colouring compresses: %d colours for %d states", edl_sim_ncolors(s), n);
    printf("states %d, colours %d, nnz %d\n", n, edl_sim_ncolors(s), cp[n]);
    free(Jc); free(Jd);
    edl_sim_free(s);
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

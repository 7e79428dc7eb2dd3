/* test_dense_solve — the async fixed step's dense inverse (libedl/src/dense_solve.c):
 * the inverse of D^-1 M D in the block upper triangular order of M's nonzero
 * values, stored in single precision, and the solve x = M^-1 b with it.
 * Checks, on matrices whose block triangular form is hidden by random row
 * and column permutations and by entries of the pattern that are zero:
 *  - the residual |M x - b| against |M| |x| within single precision (1e-6),
 *    for several right-hand sides, for a matrix of one dense block, one with
 *    a large block among singletons and small blocks (the truck's shape), and
 *    one lower triangular (all singletons);
 *  - the solve in place (x = b) gives the same bits as into another vector;
 *  - a structurally singular matrix (an empty column) and one whose inverse
 *    leaves the float range are refused, and a matrix after them is inverted
 *    again (the workspace is not left in a state that matters). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "check.h"
#include "sim_impl.h"

enum { N = 61 };

static unsigned seed = 12345u;
static double urand(void) { /* [0, 1) */
    seed = seed * 1103515245u + 12345u;
    return (double)(seed >> 8) / (double)(1u << 24);
}

/* A matrix with blocks of the given sizes on the diagonal (dense), entries
 * above them (block upper triangular), scattered by the permutations pr,
 * pc; every pattern position is kept, some with a value of zero. */
typedef struct { int n, nnz; sunindextype *cp, *ri; double *v; double *dense; } mat;

static void make(mat *m, const int *sizes, int nb, double diag, int zero_col) {
    int n = N, pr[N], pc[N], blk[N];
    for (int b = 0, k = 0; b < nb; b++)
        for (int q = 0; q < sizes[b]; q++, k++) blk[k] = b;
    for (int i = 0; i < n; i++) pr[i] = pc[i] = i;
    for (int i = n - 1; i > 0; i--) {
        int j = (int)(urand() * (i + 1)), t = pr[i]; pr[i] = pr[j]; pr[j] = t;
        j = (int)(urand() * (i + 1)); t = pc[i]; pc[i] = pc[j]; pc[j] = t;
    }
    m->n = n;
    m->dense = calloc((size_t)n * n, sizeof(double));
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double a = 0.0;
            if (blk[i] == blk[j]) a = i == j ? diag + urand() : urand() - 0.5;
            else if (blk[i] < blk[j] && urand() < 0.3) a = urand() - 0.5;
            m->dense[(size_t)pc[j] * n + pr[i]] = a; /* column-major, permuted */
        }
    if (zero_col >= 0)
        for (int i = 0; i < n; i++) m->dense[(size_t)zero_col * n + i] = 0.0;
    /* the pattern: every nonzero, and a tenth of the zeros as explicit entries */
    m->cp = calloc((size_t)n + 1, sizeof(sunindextype));
    m->ri = malloc((size_t)n * n * sizeof(sunindextype));
    m->v = malloc((size_t)n * n * sizeof(double));
    int q = 0;
    for (int j = 0; j < n; j++) {
        for (int i = 0; i < n; i++) {
            double a = m->dense[(size_t)j * n + i];
            if (a != 0.0 || urand() < 0.1) {
                m->ri[q] = i;
                m->v[q++] = a;
            }
        }
        m->cp[j + 1] = q;
    }
    m->nnz = q;
}

static void drop(mat *m) { free(m->cp); free(m->ri); free(m->v); free(m->dense); }

/* max_i |M x - b|_i / (|M| |x|)_i */
static double residual(const mat *m, const double *x, const double *b) {
    double worst = 0.0;
    for (int i = 0; i < m->n; i++) {
        double r = -b[i], s = 0.0;
        for (int j = 0; j < m->n; j++) {
            r += m->dense[(size_t)j * m->n + i] * x[j];
            s += fabs(m->dense[(size_t)j * m->n + i] * x[j]);
        }
        if (fabs(r) / s > worst) worst = fabs(r) / s;
    }
    return worst;
}

/* 0 ok, -1 refused; *res the worst residual over three right-hand sides */
static int invert_and_solve(const mat *m, edl__dense_ws *w, edl__dense_inv *inv, const double *nominal,
                            SUNContext ctx, double *res, int *inplace_same) {
    SUNMatrix M = SUNSparseMatrix(m->n, m->n, m->nnz, CSC_MAT, ctx);
    memcpy(SUNSparseMatrix_IndexPointers(M), m->cp, ((size_t)m->n + 1) * sizeof(sunindextype));
    memcpy(SUNSparseMatrix_IndexValues(M), m->ri, (size_t)m->nnz * sizeof(sunindextype));
    memcpy(SUNSparseMatrix_Data(M), m->v, (size_t)m->nnz * sizeof(double));
    /* the wrapper's scale: nominal[col] / nominal[row] per entry */
    double *scale = malloc((size_t)m->nnz * sizeof(double));
    for (int j = 0; j < m->n; j++)
        for (sunindextype k = m->cp[j]; k < m->cp[j + 1]; k++) scale[k] = nominal[j] / nominal[m->ri[k]];
    int rc = edl__dense_invert(w, M, scale, inv);
    *res = 0.0;
    *inplace_same = 1;
    if (!rc)
        for (int t = 0; t < 3; t++) {
            double b[N], x[N], y[N];
            for (int i = 0; i < m->n; i++) b[i] = (urand() - 0.5) * nominal[i] * (t == 2 ? 1e3 : 1.0);
            edl__dense_solve(w, inv, nominal, b, x);
            memcpy(y, b, sizeof y);
            edl__dense_solve(w, inv, nominal, y, y);
            if (memcmp(x, y, sizeof x)) *inplace_same = 0;
            double r = residual(m, x, b);
            if (r > *res) *res = r;
        }
    free(scale);
    SUNMatDestroy(M);
    return rc;
}

int main(void) {
    /* LAPACK (OpenBLAS) is installed by make deps */
    CHECK(edl__dense_available(), "LAPACK loaded (liblapack.so.3)");
    if (!edl__dense_available()) return check_done();
    SUNContext ctx;
    SUNContext_Create(NULL, &ctx);
    double nominal[N];
    for (int i = 0; i < N; i++) nominal[i] = pow(10.0, (double)(i % 7) - 3.0); /* 1e-3 .. 1e3 */
    edl__dense_ws w;
    edl__dense_inv inv;
    CHECK(edl__dense_ws_init(&w, N, N * N) == 0 && edl__dense_inv_init(&inv, N) == 0, "workspace made");

    const int one[] = {N};
    const int truck[] = {3, 1, 1, 40, 2, 1, 4, 1, 1, 1, 1, 1, 1, 1, 1, 1}; /* 61 */
    int singles[N];
    for (int i = 0; i < N; i++) singles[i] = 1;
    struct { const char *what; const int *sizes; int nb; } cases[] = {
        {"one dense block", one, 1}, {"a large block among small ones", truck, 16}, {"all singletons", singles, N}};
    for (int c = 0; c < 3; c++) {
        mat m;
        make(&m, cases[c].sizes, cases[c].nb, 4.0, -1);
        double res;
        int same;
        int rc = invert_and_solve(&m, &w, &inv, nominal, ctx, &res, &same);
        printf("%s: %d pattern entries, residual %.3g\n", cases[c].what, m.nnz, res);
        CHECK(rc == 0 && res < 1e-6, "%s: |M x - b| <= 1e-6 |M| |x| (%.3g)", cases[c].what, res);
        CHECK(same, "%s: the solve in place gives the same bits", cases[c].what);
        drop(&m);
    }
    {
        mat m;
        make(&m, truck, 16, 4.0, 7);
        double res;
        int same;
        CHECK(invert_and_solve(&m, &w, &inv, nominal, ctx, &res, &same) == -1, "an empty column is refused");
        drop(&m);
        /* a diagonal of 1e-40: an inverse of 1e40, beyond the float range */
        const int tiny[] = {N};
        make(&m, tiny, 1, 0.0, -1);
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) m.dense[(size_t)j * N + i] = i == j ? 1e-40 : 0.0;
        for (int j = 0; j < N; j++)
            for (sunindextype k = m.cp[j]; k < m.cp[j + 1]; k++) m.v[k] = m.dense[(size_t)j * N + m.ri[k]];
        CHECK(invert_and_solve(&m, &w, &inv, nominal, ctx, &res, &same) == -1,
              "an inverse beyond the float range is refused");
        drop(&m);
        make(&m, truck, 16, 4.0, -1);
        int rc = invert_and_solve(&m, &w, &inv, nominal, ctx, &res, &same);
        CHECK(rc == 0 && res < 1e-6, "a matrix after the refused ones is inverted (%.3g)", res);
        drop(&m);
    }
    edl__dense_inv_free(&inv);
    edl__dense_ws_free(&w);
    SUNContext_Free(&ctx);
    return check_done();
}

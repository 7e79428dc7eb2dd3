/* dense_solve.c — the async fixed step's dense mode: the inverse of the
 * step's matrix by LAPACK in the matrix's block triangular form, kept in
 * single precision, and the step's solves as products with it.
 *
 * Why: at a hundred states the factors of I - g h J are 40 % full
 * (truck13l EECU: 3 912 entries of 10 201) and KLU's solve spends about 11
 * instructions an entry (44 k a solve, 5 us); the product with the inverse
 * is the same n^2 multiply-adds in unit-stride blocks a vector unit takes
 * eight at a time.
 *
 * Block triangular form: the pattern is one strongly connected block of 95
 * states, but at a given matrix many of its entries are zero (a shut valve,
 * a trace species too small to move a pressure in the FD difference): the
 * truck's M has 2 224 nonzero values of its 3 527 entries, and their block
 * triangular form (SuiteSparse's btf_order, at every inversion) a block of
 * 65-68 states among singletons and blocks of 4.  The diagonal groups are
 * factorised alone (dgetrf) and the inverse made group by group from the
 * last (dgemm, dgetrs): 1.61 M instructions a job against 2.26 M for the
 * whole matrix by dgetrf + dgetrs on the identity (2.33 M with dgetri); the
 * worker's whole job 2.99 -> 2.27 M instructions, its median 520 -> 412 us
 * on a Zen 1 core, below the 32 steps of 16 us it is given.  The inverse is
 * block upper triangular too: a row block's product starts at its group's
 * first column.
 *
 * Single precision: the step is a Rosenbrock-W method, of order 2 with any
 * matrix W (it is already up to L steps old), so the inverse needs no more
 * than W's own accuracy; a float inverse and float sums perturb a stage by
 * about 1e-6 of its size, far below the step's truncation error.  It halves
 * the product's instructions (eight lanes a 256-bit register) and the
 * memory a step streams through (41 kB at n = 101 instead of 82 kB, also
 * at the hand-over, when the inverse arrives from the worker's core):
 * truck13l EECU, 10.1 k -> 6.0 k instructions a solve, per-step minimum p50
 * 19.1 -> 16.3 us; the error against the rtol 1e-8 reference unchanged
 * (0.5035 -> 0.5036 % on W_egr).  The inverse is made in double and only
 * stored in single; an entry beyond the float range refuses the matrix.
 *
 * The product is not BLAS sgemv: OpenBLAS splits one of this size over its
 * threads, which would compete with the worker for the second core of a
 * real-time set-up; OpenBLAS is set to one thread for the same reason.
 * LAPACK is loaded (dlopen) when a dense mode first starts, not linked: a
 * linked OpenBLAS starts its threads in every process of the library (and
 * made glibc's printf of edl-run's CSV 1.3 % slower).  Without LAPACK the
 * async step solves with KLU.  The columns are padded to a multiple of
 * DENSE_BLOCK rows, so that the product runs in whole blocks of rows held
 * in vector registers; target_clones picks AVX-512 / AVX2 at load time
 * where GCC offers it. */
#define _GNU_SOURCE
#include <btf.h>
#include <dlfcn.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include "sim_impl.h"

/* LAPACK's and BLAS's Fortran interface (Debian's liblapack3 and OpenBLAS:
 * 32-bit integers, a hidden length after each character argument), looked
 * up once per process */
typedef void (*getrf_fn)(const int *m, const int *n, double *a, const int *lda, int *ipiv, int *info);
typedef void (*getrs_fn)(const char *trans, const int *n, const int *nrhs, const double *a, const int *lda,
                         const int *ipiv, double *b, const int *ldb, int *info, size_t trans_len);
typedef void (*gemm_fn)(const char *ta, const char *tb, const int *m, const int *n, const int *k,
                        const double *alpha, const double *a, const int *lda, const double *b, const int *ldb,
                        const double *beta, double *c, const int *ldc, size_t ta_len, size_t tb_len);
static pthread_once_t lapack_once = PTHREAD_ONCE_INIT;
static getrf_fn dgetrf_p;
static getrs_fn dgetrs_p;
static gemm_fn dgemm_p;

static void lapack_load(void) {
    void *h = dlopen("liblapack.so.3", RTLD_NOW | RTLD_LOCAL);
    if (!h) return;
    getrf_fn f = (getrf_fn)dlsym(h, "dgetrf_");
    getrs_fn g = (getrs_fn)dlsym(h, "dgetrs_");
    gemm_fn mm = (gemm_fn)dlsym(h, "dgemm_"); /* BLAS: LAPACK's dependency, searched through its handle */
    void (*threads)(int) = (void (*)(int))dlsym(h, "openblas_set_num_threads");
    if (threads) threads(1);
    if (f && g && mm) {
        dgetrf_p = f;
        dgetrs_p = g;
        dgemm_p = mm;
    }
}

int edl__dense_available(void) {
    pthread_once(&lapack_once, lapack_load);
    return dgetrf_p != NULL;
}

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define DENSE_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define DENSE_CLONES
#endif

/* Consecutive BTF blocks smaller than this are factorised as one dense
 * group (a LAPACK call per singleton would cost more than its flops). */
#define DENSE_GROUP 16

int edl__dense_ld(int n) { return (n + DENSE_BLOCK - 1) / DENSE_BLOCK * DENSE_BLOCK; }

int edl__dense_ws_init(edl__dense_ws *w, int n, int nnz) {
    memset(w, 0, sizeof *w);
    w->n = n;
    w->ld = edl__dense_ld(n);
    size_t nd = (size_t)w->ld * n + 1;
    w->ipiv = malloc(((size_t)n + 1) * sizeof(int));
    w->a = malloc(nd * sizeof(double));
    w->b = malloc(nd * sizeof(double));
    w->y = malloc(((size_t)w->ld + 1) * sizeof(float));
    w->ap = malloc(((size_t)n + 1) * sizeof(int));
    w->ai = malloc(((size_t)nnz + 1) * sizeof(int));
    w->pinv = malloc(((size_t)n + 1) * sizeof(int));
    w->qinv = malloc(((size_t)n + 1) * sizeof(int));
    w->r = malloc(((size_t)n + 1) * sizeof(int));
    w->g = malloc(((size_t)n + 1) * sizeof(int));
    w->work = malloc((5 * (size_t)n + 1) * sizeof(int));
    return w->ipiv && w->a && w->b && w->y && w->ap && w->ai && w->pinv && w->qinv && w->r && w->g && w->work
               ? 0
               : -1;
}

void edl__dense_ws_free(edl__dense_ws *w) {
    if (!w) return;
    free(w->ipiv); free(w->a); free(w->b); free(w->y);
    free(w->ap); free(w->ai); free(w->pinv); free(w->qinv); free(w->r); free(w->g); free(w->work);
}

int edl__dense_inv_init(edl__dense_inv *v, int n) {
    int ld = edl__dense_ld(n);
    v->x = calloc((size_t)ld * n + 1, sizeof(float));
    v->p = malloc(((size_t)n + 1) * sizeof(int));
    v->q = malloc(((size_t)n + 1) * sizeof(int));
    v->jlo = malloc(((size_t)ld / DENSE_BLOCK + 1) * sizeof(int));
    return v->x && v->p && v->q && v->jlo ? 0 : -1;
}

void edl__dense_inv_free(edl__dense_inv *v) {
    if (!v) return;
    free(v->x); free(v->p); free(v->q); free(v->jlo);
}

/* T = (D^-1 M D)(p, q) in block upper triangular form (BTF of M's nonzero
 * values, SuiteSparse's btf_order), its diagonal groups factorised by
 * dgetrf, and X = T^-1 by block back substitution, group by group from the
 * last: X[g, g:] = T_gg^-1 (I - T[g, g+1:] X[g+1:, g:]).  X is block upper
 * triangular too, so only its upper groups are computed and stored. */
int edl__dense_invert(edl__dense_ws *w, SUNMatrix M, const double *scale, edl__dense_inv *inv) {
    const sunindextype *cp = SUNSparseMatrix_IndexPointers(M), *ri = SUNSparseMatrix_IndexValues(M);
    const double *v = SUNSparseMatrix_Data(M);
    int n = w->n, ld = w->ld, info = 0, nmatch = 0;
    /* the pattern of the entries that are not zero at this matrix */
    int q = 0;
    w->ap[0] = 0;
    for (int j = 0; j < n; j++) {
        for (sunindextype k = cp[j]; k < cp[j + 1]; k++)
            if (v[k] != 0.0) w->ai[q++] = (int)ri[k];
        w->ap[j + 1] = q;
    }
    double work = 0;
    int nb = btf_order(n, w->ap, w->ai, 0.0, &work, inv->p, inv->q, w->r, &nmatch, w->work);
    if (nmatch < n) return -1; /* structurally singular */
    for (int k = 0; k < n; k++) {
        w->pinv[inv->p[k]] = k;
        w->qinv[inv->q[k]] = k;
    }
    /* groups: a block of DENSE_GROUP or more alone, smaller neighbours together */
    int ng = 0;
    w->g[0] = 0;
    for (int b = 0; b < nb; b++) {
        int size = w->r[b + 1] - w->r[b];
        if (ng > 0 && size < DENSE_GROUP && w->g[ng] - w->g[ng - 1] < DENSE_GROUP) w->g[ng] = w->r[b + 1];
        else w->g[++ng] = w->r[b + 1];
    }
    double *a = w->a, *x = w->b;
    memset(a, 0, (size_t)ld * n * sizeof(double));
    for (int j = 0; j < n; j++) { /* D^-1 M D, as KLU is handed it, permuted */
        double *col = a + (size_t)w->qinv[j] * ld;
        for (sunindextype k = cp[j]; k < cp[j + 1]; k++) col[w->pinv[ri[k]]] = v[k] * scale[k];
    }
    memset(x, 0, (size_t)ld * n * sizeof(double));
    const double one = 1.0, minus_one = -1.0;
    for (int gi = ng - 1; gi >= 0; gi--) {
        int b0 = w->g[gi], e0 = w->g[gi + 1], s = e0 - b0, rest = n - e0, ncol = n - b0;
        double *tgg = a + (size_t)b0 * ld + b0, *xg = x + (size_t)b0 * ld + b0;
        dgetrf_p(&s, &s, tgg, &ld, w->ipiv + b0, &info);
        if (info) return -1;
        for (int k = 0; k < s; k++) xg[(size_t)k * ld + k] = 1.0;
        if (rest > 0) /* X[g, g+1:] = -T[g, g+1:] X[g+1:, g+1:] */
            dgemm_p("N", "N", &s, &rest, &rest, &minus_one, a + (size_t)e0 * ld + b0, &ld, x + (size_t)e0 * ld + e0,
                    &ld, &one, x + (size_t)e0 * ld + b0, &ld, 1, 1);
        dgetrs_p("N", &s, &ncol, tgg, &ld, w->ipiv + b0, xg, &ld, &info, 1);
        if (info) return -1;
    }
    /* single precision (see the top of this file); an entry beyond its range
     * becomes infinite, and the matrix counts as singular */
    int finite = 1;
    for (size_t k = 0; k < (size_t)ld * n; k++) {
        float f = (float)x[k];
        inv->x[k] = f;
        finite &= f - f == 0.0f; /* NaN for an infinite f */
    }
    /* row block r (DENSE_BLOCK rows) starts at its first row's group */
    for (int r = 0, gi = 0; r < ld / DENSE_BLOCK; r++) {
        int row = r * DENSE_BLOCK;
        while (gi < ng && w->g[gi + 1] <= row) gi++;
        inv->jlo[r] = row < n ? w->g[gi] : n;
    }
    return finite ? 0 : -1;
}

/* x = D Q X P^T D^-1 b in single precision, 32 rows at a time (8 for the
 * last blocks): a block's sums stay in registers over its columns (from
 * the first of its group on: X is block upper triangular).  Each sum adds
 * the columns in order, so the results are the column form's, bit for
 * bit.  GCC's vector type spells out the registers (its vectoriser kept
 * such sums in memory); other compilers take the loop. */
#if defined(__GNUC__)
typedef float dense_v8 __attribute__((vector_size(8 * sizeof(float))));
#define DENSE_V 8
#endif
DENSE_CLONES
void edl__dense_solve(const edl__dense_ws *w, const edl__dense_inv *inv, const double *restrict nominal,
                      const double *b, double *x) {
    int n = w->n, ld = w->ld;
    const float *restrict minv = inv->x;
    float *restrict bs = w->y;
    for (int i = 0; i < n; i++) { /* b is read here only: x may be b */
        int r = inv->p[i];
        bs[i] = (float)(b[r] / nominal[r]);
    }
    for (int r0 = 0; r0 < ld;) {
        int nr = ld - r0 >= 4 * DENSE_BLOCK ? 4 * DENSE_BLOCK : DENSE_BLOCK, j0 = inv->jlo[r0 / DENSE_BLOCK];
        float acc[4 * DENSE_BLOCK];
#if defined(__GNUC__)
        dense_v8 s[4] = {{0}, {0}, {0}, {0}};
        if (nr == 4 * DENSE_BLOCK) {
            for (int j = j0; j < n; j++) {
                const float *c = minv + (size_t)j * ld + r0;
                float f = bs[j];
                dense_v8 bj = {f, f, f, f, f, f, f, f}, c0, c1, c2, c3;
                memcpy(&c0, c, sizeof c0);
                memcpy(&c1, c + DENSE_V, sizeof c1);
                memcpy(&c2, c + 2 * DENSE_V, sizeof c2);
                memcpy(&c3, c + 3 * DENSE_V, sizeof c3);
                s[0] += c0 * bj;
                s[1] += c1 * bj;
                s[2] += c2 * bj;
                s[3] += c3 * bj;
            }
        } else {
            for (int j = j0; j < n; j++) {
                const float *c = minv + (size_t)j * ld + r0;
                float f = bs[j];
                dense_v8 bj = {f, f, f, f, f, f, f, f}, c0;
                memcpy(&c0, c, sizeof c0);
                s[0] += c0 * bj;
            }
        }
        memcpy(acc, s, (size_t)nr * sizeof(float));
#else
        for (int k = 0; k < nr; k++) acc[k] = 0.0f;
        for (int j = j0; j < n; j++)
            for (int k = 0; k < nr; k++) acc[k] += minv[(size_t)j * ld + r0 + k] * bs[j];
#endif
        for (int k = 0; k < nr && r0 + k < n; k++) {
            int c = inv->q[r0 + k];
            x[c] = (double)acc[k] * nominal[c];
        }
        r0 += nr;
    }
}

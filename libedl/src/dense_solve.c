/* dense_solve.c — the async fixed step's dense mode: the inverse of the
 * step's matrix by LAPACK (dgetrf + dgetri), kept in single precision, and
 * the step's solves as products with it.
 *
 * Why: at a hundred states the factors of I - g h J are 40 % full
 * (truck13l EECU: 3 912 entries of 10 201) and KLU's solve spends about 11
 * instructions an entry (44 k a solve, 5 us); the product with the inverse
 * is the same n^2 multiply-adds in unit-stride blocks a vector unit takes
 * eight at a time.  The inverse costs the worker dgetrf + dgetri (OpenBLAS,
 * one thread: 53 + 125 us at n = 101; KLU solves with the identity took
 * 450 us).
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
#include <dlfcn.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include "sim_impl.h"

/* LAPACK's Fortran interface (Debian's liblapack3 and OpenBLAS: 32-bit
 * integers), looked up once per process */
typedef void (*getrf_fn)(const int *m, const int *n, double *a, const int *lda, int *ipiv, int *info);
typedef void (*getri_fn)(const int *n, double *a, const int *lda, const int *ipiv, double *work, const int *lwork,
                         int *info);
static pthread_once_t lapack_once = PTHREAD_ONCE_INIT;
static getrf_fn dgetrf_p;
static getri_fn dgetri_p;

static void lapack_load(void) {
    void *h = dlopen("liblapack.so.3", RTLD_NOW | RTLD_LOCAL);
    if (!h) return;
    getrf_fn f = (getrf_fn)dlsym(h, "dgetrf_");
    getri_fn g = (getri_fn)dlsym(h, "dgetri_");
    void (*threads)(int) = (void (*)(int))dlsym(h, "openblas_set_num_threads");
    if (threads) threads(1);
    if (f && g) {
        dgetrf_p = f;
        dgetri_p = g;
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

int edl__dense_ld(int n) { return (n + DENSE_BLOCK - 1) / DENSE_BLOCK * DENSE_BLOCK; }

int edl__dense_ws_init(edl__dense_ws *w, int n) {
    memset(w, 0, sizeof *w);
    w->n = n;
    w->ld = edl__dense_ld(n);
    int query = -1, info = 0, ipiv0 = 0;
    double a0 = 0, opt = 0;
    dgetri_p(&w->n, &a0, &w->ld, &ipiv0, &opt, &query, &info); /* workspace query */
    w->nwork = opt > n ? (int)opt : n;
    w->ipiv = malloc(((size_t)n + 1) * sizeof(int));
    w->work = malloc(((size_t)w->nwork + 1) * sizeof(double));
    w->a = malloc(((size_t)w->ld * n + 1) * sizeof(double));
    w->y = malloc(((size_t)w->ld + 1) * sizeof(float));
    return w->ipiv && w->work && w->a && w->y ? 0 : -1;
}

void edl__dense_ws_free(edl__dense_ws *w) {
    if (!w) return;
    free(w->ipiv);
    free(w->work);
    free(w->a);
    free(w->y);
}

int edl__dense_invert(edl__dense_ws *w, SUNMatrix M, const double *scale, float *minv) {
    const sunindextype *cp = SUNSparseMatrix_IndexPointers(M), *ri = SUNSparseMatrix_IndexValues(M);
    const double *v = SUNSparseMatrix_Data(M);
    int n = w->n, ld = w->ld, info = 0;
    double *a = w->a;
    memset(a, 0, (size_t)ld * n * sizeof(double));
    for (int j = 0; j < n; j++) /* D^-1 M D, as KLU is handed it */
        for (sunindextype k = cp[j]; k < cp[j + 1]; k++) a[(size_t)j * ld + ri[k]] = v[k] * scale[k];
    dgetrf_p(&n, &n, a, &ld, w->ipiv, &info);
    if (info) return -1;
    dgetri_p(&n, a, &ld, w->ipiv, w->work, &w->nwork, &info);
    if (info) return -1;
    /* single precision (see the top of this file); an entry beyond its range
     * becomes infinite, and the matrix counts as singular */
    float probe = 0.0f;
    for (size_t k = 0; k < (size_t)ld * n; k++) {
        minv[k] = (float)a[k];
        probe += minv[k] * 0.0f;
    }
    return probe == 0.0f ? 0 : -1;
}

/* x = D minv D^-1 b in single precision, 32 rows at a time (8 for the
 * last blocks): a block's sums stay in registers over all the columns.
 * Each sum adds the columns in order, so the results are the column
 * form's, bit for bit.  GCC's vector type spells out the registers (its
 * vectoriser kept such sums in memory); other compilers take the loop. */
#if defined(__GNUC__)
typedef float dense_v8 __attribute__((vector_size(8 * sizeof(float))));
#define DENSE_V 8
#endif
DENSE_CLONES
void edl__dense_solve(const edl__dense_ws *w, const float *restrict minv, const double *restrict nominal,
                      const double *b, double *x) {
    int n = w->n, ld = w->ld;
    float *restrict bs = w->y;
    for (int j = 0; j < n; j++) bs[j] = (float)(b[j] / nominal[j]); /* b is read here only: x may be b */
    for (int r0 = 0; r0 < ld;) {
        int nr = ld - r0 >= 4 * DENSE_BLOCK ? 4 * DENSE_BLOCK : DENSE_BLOCK;
        float acc[4 * DENSE_BLOCK];
#if defined(__GNUC__)
        dense_v8 a[4] = {{0}, {0}, {0}, {0}};
        if (nr == 4 * DENSE_BLOCK) {
            for (int j = 0; j < n; j++) {
                const float *c = minv + (size_t)j * ld + r0;
                float f = bs[j];
                dense_v8 bj = {f, f, f, f, f, f, f, f}, c0, c1, c2, c3;
                memcpy(&c0, c, sizeof c0);
                memcpy(&c1, c + DENSE_V, sizeof c1);
                memcpy(&c2, c + 2 * DENSE_V, sizeof c2);
                memcpy(&c3, c + 3 * DENSE_V, sizeof c3);
                a[0] += c0 * bj;
                a[1] += c1 * bj;
                a[2] += c2 * bj;
                a[3] += c3 * bj;
            }
        } else {
            for (int j = 0; j < n; j++) {
                const float *c = minv + (size_t)j * ld + r0;
                float f = bs[j];
                dense_v8 bj = {f, f, f, f, f, f, f, f}, c0;
                memcpy(&c0, c, sizeof c0);
                a[0] += c0 * bj;
            }
        }
        memcpy(acc, a, (size_t)nr * sizeof(float));
#else
        for (int k = 0; k < nr; k++) acc[k] = 0.0f;
        for (int j = 0; j < n; j++)
            for (int k = 0; k < nr; k++) acc[k] += minv[(size_t)j * ld + r0 + k] * bs[j];
#endif
        for (int k = 0; k < nr && r0 + k < n; k++) x[r0 + k] = (double)acc[k] * nominal[r0 + k];
        r0 += nr;
    }
}

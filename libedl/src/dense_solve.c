/* dense_solve.c — x = D Minv D^-1 b with a dense inverse, the fixed step's
 * solve when its matrix is made on the worker (sim_solve.c, async).
 *
 * Why not KLU's triangular solves there: at a hundred states the factors of
 * I - g h J are 40 % full (truck13l: 3 912 entries of 10 201) and KLU's
 * solve spends about 11 instructions an entry (44 k a solve, 5 us); the
 * product with the inverse is the same n^2 multiply-adds in unit-stride
 * blocks a vector unit takes eight at a time (0.9 us with AVX-512, 3.8 us
 * with SSE2 on the project's machines).  Why not BLAS dgemv: OpenBLAS
 * (Debian's) splits a product of this size over its own thread pool, which
 * would compete with the worker for the second core of a real-time set-up.
 * The columns are padded to a multiple of DENSE_BLOCK rows so that the
 * inner loop has a fixed trip count every compiler vectorises at -O2;
 * target_clones picks AVX-512 / AVX2 at load time where GCC offers it. */
#include "sim_impl.h"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define DENSE_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define DENSE_CLONES
#endif

int edl__dense_ld(int n) { return (n + DENSE_BLOCK - 1) / DENSE_BLOCK * DENSE_BLOCK; }

DENSE_CLONES
void edl__dense_solve(int n, const double *restrict minv, const double *restrict nominal, const double *b, double *x,
                      double *restrict work) {
    int ld = edl__dense_ld(n), nb = ld / DENSE_BLOCK;
    for (int i = 0; i < ld; i++) work[i] = 0.0;
    for (int j = 0; j < n; j++) {
        const double *restrict c = minv + (size_t)j * ld;
        double bj = b[j] / nominal[j];
        for (int q = 0; q < nb; q++)
            for (int k = 0; k < DENSE_BLOCK; k++) work[DENSE_BLOCK * q + k] += c[DENSE_BLOCK * q + k] * bj;
    }
    for (int i = 0; i < n; i++) x[i] = work[i] * nominal[i];
}

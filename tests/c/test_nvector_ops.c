/* test_nvector_ops — the project's serial vector kernels (libedl/src/nvector_ops.c)
 * against SUNDIALS' own (N_VNew_Serial): every operation they replace, with each
 * special case nvector_serial.c takes (coefficients +-1, a = +-b, a result in
 * place of an operand), must give the same bits, since the simulator's results
 * are compared bit for bit between runs and builds. */
#include <string.h>
#include <nvector/nvector_serial.h>
#include "check.h"

N_Vector edl__nv_new(sunindextype n, SUNContext ctx); /* libedl internal */

enum { N = 37 };

static void fill(N_Vector v, unsigned seed, int zeros) {
    double *d = N_VGetArrayPointer(v);
    for (int i = 0; i < N; i++) {
        seed = seed * 1103515245u + 12345u;
        d[i] = ((double)(seed >> 8) / (double)(1u << 24) - 0.5) * 3.0;
        if (zeros && i % 5 == 0) d[i] = 0.0;
    }
}

static int same(N_Vector a, N_Vector b) {
    return memcmp(N_VGetArrayPointer(a), N_VGetArrayPointer(b), N * sizeof(double)) == 0;
}

static int same_d(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* x, y, z of each kind filled alike */
typedef struct { N_Vector x, y, z; } trio;

static void set(trio *t, unsigned seed) {
    fill(t->x, seed, 0);
    fill(t->y, seed + 7, 1);
    fill(t->z, seed + 13, 0);
}

int main(void) {
    SUNContext ctx;
    SUNContext_Create(NULL, &ctx);
    trio r = {N_VNew_Serial(N, ctx), N_VNew_Serial(N, ctx), N_VNew_Serial(N, ctx)};
    trio e = {edl__nv_new(N, ctx), NULL, NULL};
    e.y = N_VClone(e.x); /* clones take the table: CVODE's own vectors are clones */
    e.z = N_VClone(e.x);
    CHECK(e.y->ops->nvlinearsum == e.x->ops->nvlinearsum && e.x->ops->nvlinearsum != r.x->ops->nvlinearsum,
          "a clone uses the project's kernels");

    /* N_VLinearSum: every branch, out of place and in place on x and on y */
    const double ab[][2] = {{1, 1}, {1, -1}, {-1, 1}, {1, 0.3}, {0.3, 1}, {-1, 0.3}, {0.3, -1},
                            {0.7, 0.7}, {0.7, -0.7}, {0.3, 2.5}, {-1, -1}, {0, 1}};
    for (size_t k = 0; k < sizeof ab / sizeof ab[0]; k++)
        for (int where = 0; where < 3; where++) { /* z, x, y */
            set(&r, (unsigned)k); set(&e, (unsigned)k);
            N_Vector rz = where == 0 ? r.z : where == 1 ? r.x : r.y, ez = where == 0 ? e.z : where == 1 ? e.x : e.y;
            N_VLinearSum(ab[k][0], r.x, ab[k][1], r.y, rz);
            N_VLinearSum(ab[k][0], e.x, ab[k][1], e.y, ez);
            CHECK(same(rz, ez), "linear sum a = %g, b = %g, result in %s", ab[k][0], ab[k][1], where == 0 ? "z" : where == 1 ? "x" : "y");
        }
    /* N_VScale: in place, copy, negation, general */
    const double cs[] = {1, -1, 0.37};
    for (int k = 0; k < 3; k++)
        for (int inplace = 0; inplace < 2; inplace++) {
            set(&r, 20u + k); set(&e, 20u + k);
            N_VScale(cs[k], r.x, inplace ? r.x : r.z);
            N_VScale(cs[k], e.x, inplace ? e.x : e.z);
            CHECK(same(inplace ? r.x : r.z, inplace ? e.x : e.z), "scale c = %g in place %d", cs[k], inplace);
        }
    set(&r, 30); set(&e, 30);
    N_VConst(0.25, r.z); N_VConst(0.25, e.z);
    CHECK(same(r.z, e.z), "const");
    N_VProd(r.x, r.y, r.z); N_VProd(e.x, e.y, e.z);
    CHECK(same(r.z, e.z), "prod");
    N_VDiv(r.y, r.x, r.z); N_VDiv(e.y, e.x, e.z);
    CHECK(same(r.z, e.z), "div");
    N_VAbs(r.x, r.z); N_VAbs(e.x, e.z);
    CHECK(same(r.z, e.z), "abs");
    N_VInv(r.x, r.z); N_VInv(e.x, e.z);
    CHECK(same(r.z, e.z), "inv");
    N_VAddConst(r.x, -0.4, r.z); N_VAddConst(e.x, -0.4, e.z);
    CHECK(same(r.z, e.z), "add const");
    N_VCompare(0.5, r.x, r.z); N_VCompare(0.5, e.x, e.z);
    CHECK(same(r.z, e.z), "compare");
    CHECK(same_d(N_VMaxNorm(r.x), N_VMaxNorm(e.x)), "max norm");
    CHECK(same_d(N_VWrmsNorm(r.x, r.y), N_VWrmsNorm(e.x, e.y)), "wrms norm");
    CHECK(same_d(N_VMinQuotient(r.x, r.y), N_VMinQuotient(e.x, e.y)), "min quotient");
    N_VConst(0.0, r.y); N_VConst(0.0, e.y);
    CHECK(same_d(N_VMinQuotient(r.x, r.y), N_VMinQuotient(e.x, e.y)) && N_VMinQuotient(e.x, e.y) == SUN_BIG_REAL,
          "min quotient without a nonzero denominator: BIG_REAL");
    /* constraints 0, +-1, +-2 against values of both signs and zero */
    const double cv[] = {0, 1, -1, 2, -2};
    for (int i = 0; i < N; i++) NV_Ith_S(r.y, i) = NV_Ith_S(e.y, i) = cv[i % 5];
    for (int i = 0; i < N; i++) NV_Ith_S(r.x, i) = NV_Ith_S(e.x, i) = (i % 3) - 1.0;
    sunbooleantype okr = N_VConstrMask(r.y, r.x, r.z), oke = N_VConstrMask(e.y, e.x, e.z);
    CHECK(okr == oke && !oke && same(r.z, e.z), "constraint mask, violated");
    for (int i = 0; i < N; i++) NV_Ith_S(r.x, i) = NV_Ith_S(e.x, i) = cv[i % 5] * 3.0;
    okr = N_VConstrMask(r.y, r.x, r.z), oke = N_VConstrMask(e.y, e.x, e.z);
    CHECK(okr == oke && oke && same(r.z, e.z), "constraint mask, all met");

    N_VDestroy(r.x); N_VDestroy(r.y); N_VDestroy(r.z);
    N_VDestroy(e.x); N_VDestroy(e.y); N_VDestroy(e.z);
    SUNContext_Free(&ctx);
    return check_done();
}

/* nvector_ops.c — the serial N_Vector's arithmetic, compiled with the project.
 *
 * Why: Debian 12's SUNDIALS (6.4.1+dfsg1-3) is built without optimisation:
 * its serial vector kernels keep every variable on the stack (objdump of
 * N_VScale_Serial in libsundials_cvode.so.6 and libsundials_nvecserial.so.6)
 * and cost 15-21 instructions an element.  CVODE calls about 18 of them a
 * step on the whole state vector: 15 % of the truck13l WHTC run (callgrind).
 * An N_Vector's operations are a table SUNDIALS lets its user fill
 * (sundials_nvector.h, "N_Vector_Ops"); here the ones CVODE and KINSOL call
 * on the state vector, element for element the same expressions and the same
 * special cases as SUNDIALS' nvector_serial.c, so results are identical bit
 * for bit (ISO C mode: no contraction to FMA; sums in the same order).  The
 * vector's content, allocation and cloning stay SUNDIALS' own: a clone copies
 * the table, so CVODE's internal vectors use these too. */
#include <math.h>
#include <nvector/nvector_serial.h>
#include "sim_impl.h"

#define X_(v) NV_DATA_S(v)
#define N_(v) NV_LENGTH_S(v)

/* z = a x + b y, with nvector_serial.c's cases (axpy in place, sums and
 * differences without the multiplications by +-1, a common factor taken out) */
static void lin_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *yd = X_(y), *zd = X_(z);
    if ((b == 1.0 && z == y) || (a == 1.0 && z == x)) { /* y += a x, or x += b y */
        sunrealtype c = z == y && b == 1.0 ? a : b, *v = z == y && b == 1.0 ? xd : yd, *w = zd;
        if (c == 1.0) for (i = 0; i < n; i++) w[i] += v[i];
        else if (c == -1.0) for (i = 0; i < n; i++) w[i] -= v[i];
        else for (i = 0; i < n; i++) w[i] += c * v[i];
        return;
    }
    if (a == 1.0 && b == 1.0) { for (i = 0; i < n; i++) zd[i] = xd[i] + yd[i]; return; }
    if ((a == 1.0 && b == -1.0) || (a == -1.0 && b == 1.0)) {
        sunrealtype *p = a == 1.0 ? xd : yd, *m = a == 1.0 ? yd : xd;
        for (i = 0; i < n; i++) zd[i] = p[i] - m[i];
        return;
    }
    if (a == 1.0 || b == 1.0) { /* z = c v1 + v2 */
        sunrealtype c = a == 1.0 ? b : a, *v1 = a == 1.0 ? yd : xd, *v2 = a == 1.0 ? xd : yd;
        for (i = 0; i < n; i++) zd[i] = (c * v1[i]) + v2[i];
        return;
    }
    if (a == -1.0 || b == -1.0) { /* z = c v1 - v2 */
        sunrealtype c = a == -1.0 ? b : a, *v1 = a == -1.0 ? yd : xd, *v2 = a == -1.0 ? xd : yd;
        for (i = 0; i < n; i++) zd[i] = (c * v1[i]) - v2[i];
        return;
    }
    if (a == b) { for (i = 0; i < n; i++) zd[i] = a * (xd[i] + yd[i]); return; }
    if (a == -b) { for (i = 0; i < n; i++) zd[i] = a * (xd[i] - yd[i]); return; }
    for (i = 0; i < n; i++) zd[i] = (a * xd[i]) + (b * yd[i]);
}

static void scale(sunrealtype c, N_Vector x, N_Vector z) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *zd = X_(z);
    if (z == x) for (i = 0; i < n; i++) xd[i] *= c;
    else if (c == 1.0) for (i = 0; i < n; i++) zd[i] = xd[i];
    else if (c == -1.0) for (i = 0; i < n; i++) zd[i] = -xd[i];
    else for (i = 0; i < n; i++) zd[i] = c * xd[i];
}

static void const_(sunrealtype c, N_Vector z) {
    sunindextype n = N_(z), i;
    sunrealtype *zd = X_(z);
    for (i = 0; i < n; i++) zd[i] = c;
}

static void prod(N_Vector x, N_Vector y, N_Vector z) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *yd = X_(y), *zd = X_(z);
    for (i = 0; i < n; i++) zd[i] = xd[i] * yd[i];
}

static void div_(N_Vector x, N_Vector y, N_Vector z) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *yd = X_(y), *zd = X_(z);
    for (i = 0; i < n; i++) zd[i] = xd[i] / yd[i];
}

static void abs_(N_Vector x, N_Vector z) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *zd = X_(z);
    for (i = 0; i < n; i++) zd[i] = fabs(xd[i]);
}

static void inv(N_Vector x, N_Vector z) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *zd = X_(z);
    for (i = 0; i < n; i++) zd[i] = 1.0 / xd[i];
}

static void add_const(N_Vector x, sunrealtype b, N_Vector z) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *zd = X_(z);
    for (i = 0; i < n; i++) zd[i] = xd[i] + b;
}

static void compare(sunrealtype c, N_Vector x, N_Vector z) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *zd = X_(z);
    for (i = 0; i < n; i++) zd[i] = fabs(xd[i]) >= c ? 1.0 : 0.0;
}

static sunrealtype max_norm(N_Vector x) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), m = 0.0;
    for (i = 0; i < n; i++)
        if (fabs(xd[i]) > m) m = fabs(xd[i]);
    return m;
}

static sunrealtype wrms_norm(N_Vector x, N_Vector w) {
    sunindextype n = N_(x), i;
    sunrealtype *xd = X_(x), *wd = X_(w), sum = 0.0;
    for (i = 0; i < n; i++) {
        sunrealtype p = xd[i] * wd[i];
        sum += p * p;
    }
    return sqrt(sum / (sunrealtype)n);
}

/* m = 1 where x violates its constraint c (c = +-2: x > 0 or x < 0, c =
 * +-1: x >= 0 or x <= 0, 0: none), else 0; false when any is violated */
static sunbooleantype constr_mask(N_Vector c, N_Vector x, N_Vector m) {
    sunindextype n = N_(x), i;
    sunrealtype *cd = X_(c), *xd = X_(x), *md = X_(m), any = 0.0;
    for (i = 0; i < n; i++) {
        md[i] = 0.0;
        if (cd[i] == 0.0) continue;
        if ((fabs(cd[i]) > 1.5 && xd[i] * cd[i] <= 0.0) || (fabs(cd[i]) > 0.5 && xd[i] * cd[i] < 0.0))
            any = md[i] = 1.0;
    }
    return any == 1.0 ? SUNFALSE : SUNTRUE;
}

/* min over denom[i] != 0 of num[i] / denom[i] (BIG_REAL when there is none) */
static sunrealtype min_quotient(N_Vector num, N_Vector denom) {
    sunindextype n = N_(num), i;
    sunrealtype *nd = X_(num), *dd = X_(denom), m = SUN_BIG_REAL;
    int first = 1;
    for (i = 0; i < n; i++) {
        if (dd[i] == 0.0) continue;
        sunrealtype q = nd[i] / dd[i];
        if (first) { m = q; first = 0; }
        else if (!(m < q)) m = q;
    }
    return m;
}

N_Vector edl__nv_new(sunindextype n, SUNContext ctx) {
    N_Vector v = N_VNew_Serial(n, ctx);
    if (!v) return NULL;
    N_Vector_Ops o = v->ops;
    o->nvlinearsum = lin_sum;
    o->nvscale = scale;
    o->nvconst = const_;
    o->nvprod = prod;
    o->nvdiv = div_;
    o->nvabs = abs_;
    o->nvinv = inv;
    o->nvaddconst = add_const;
    o->nvcompare = compare;
    o->nvmaxnorm = max_norm;
    o->nvwrmsnorm = wrms_norm;
    o->nvconstrmask = constr_mask;
    o->nvminquotient = min_quotient;
    return v;
}

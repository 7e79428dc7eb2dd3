/* tests/c/test_table.c — 1-D and 2-D tables (edl/table.h): grid values,
 * linear and bilinear interpolation, clamp and linear extrapolation,
 * refusals with file:line.  Fixtures are written to /tmp with mkstemp. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "edl/table.h"

static char last_msg[4096];

static void capture(void *user, edl_log_level level, const char *msg) {
    (void)user;
    (void)level;
    snprintf(last_msg, sizeof last_msg, "%s", msg);
}

static edl_log new_log(void) {
    edl_log l;
    l.fn = capture;
    l.user = NULL;
    l.nerrors = 0;
    last_msg[0] = '\0';
    return l;
}

#define MAX_FIXTURES 64
static char fixtures[MAX_FIXTURES][64];
static int nfixtures;

static const char *fixture(const char *content) {
    char *path = fixtures[nfixtures++];
    int fd;
    size_t n = strlen(content);
    snprintf(path, 64, "/tmp/edl_test_table_XXXXXX");
    fd = mkstemp(path);
    if (fd < 0 || write(fd, content, n) != (ssize_t)n) {
        perror("fixture");
        exit(2);
    }
    close(fd);
    return path;
}

static void expect_refused(const char *tag, const char *content, int line, const char *what) {
    edl_log log = new_log();
    const char *path = fixture(content);
    edl_table *t = edl_table_load(path, &log);
    char where[128];
    if (line > 0)
        snprintf(where, sizeof where, "%s:%d: ", path, line);
    else
        snprintf(where, sizeof where, "%s: ", path);
    CHECK(t == NULL, "%s: accepted", tag);
    CHECK(log.nerrors == 1, "%s: %d errors", tag, log.nerrors);
    CHECK(strstr(last_msg, where) == last_msg, "%s: message '%s' does not start with '%s'", tag,
          last_msg, where);
    if (what) CHECK(strstr(last_msg, what) != NULL, "%s: message '%s' lacks '%s'", tag, last_msg, what);
    edl_table_free(t);
}

/* ---- 1-D ------------------------------------------------------------------------ */
static void test_1d_arrays(void) {
    const double x[] = {0.0, 1.0, 3.0, 3.5};
    const double z[] = {0.0, 2.0, -2.0, 5.0};
    edl_log log = new_log();
    edl_table *c = edl_table_create(4, x, 0, NULL, z, EDL_EXTRAP_CLAMP, &log);
    edl_table *l = edl_table_create(4, x, 0, NULL, z, EDL_EXTRAP_LINEAR, &log);
    int i;
    CHECK(c && l, "create: %s", last_msg);
    if (!c || !l) return;
    CHECK(edl_table_dims(c) == 1 && edl_table_nx(c) == 4 && edl_table_ny(c) == 0, "shape");
    CHECK(edl_table_rule(c) == EDL_EXTRAP_CLAMP && edl_table_rule(l) == EDL_EXTRAP_LINEAR, "rule");
    CHECK(edl_table_x(c)[2] == 3.0 && edl_table_z(c)[3] == 5.0 && edl_table_y(c) == NULL, "access");
    for (i = 0; i < 4; i++) {
        CHECK(edl_table_eval1(c, x[i]) == z[i], "grid %d: %.17g", i, edl_table_eval1(c, x[i]));
        CHECK(edl_table_eval1(l, x[i]) == z[i], "grid %d (linear)", i);
        CHECK(edl_table_eval2(c, x[i], 123.0) == z[i], "eval2 on 1-D ignores y");
    }
    /* midpoints, by hand */
    CHECK_REL(edl_table_eval1(c, 0.5), 1.0, 1e-15, 1e-15);
    CHECK_REL(edl_table_eval1(c, 2.0), 0.0, 1e-15, 1e-15);
    CHECK_REL(edl_table_eval1(c, 3.25), 1.5, 1e-15, 1e-15);
    CHECK_REL(edl_table_eval1(c, 1.5), 1.0, 1e-15, 1e-15); /* 2 + (-4)*(0.5/2) */
    /* outside: clamp holds the end value, linear extends the end slope */
    CHECK(edl_table_eval1(c, -1.0) == 0.0, "clamp low %g", edl_table_eval1(c, -1.0));
    CHECK(edl_table_eval1(c, 10.0) == 5.0, "clamp high %g", edl_table_eval1(c, 10.0));
    CHECK_REL(edl_table_eval1(l, -1.0), -2.0, 1e-15, 1e-15);
    CHECK_REL(edl_table_eval1(l, 4.0), 12.0, 1e-15, 1e-15); /* slope 14 from 3.5 */
    /* outside flag */
    CHECK(edl_table_outside(c, 0.0, 0) == 0 && edl_table_outside(c, 3.5, 0) == 0, "on the ends");
    CHECK(edl_table_outside(c, 2.0, 1e9) == 0, "y ignored for 1-D");
    CHECK(edl_table_outside(c, -1e-12, 0) == 1 && edl_table_outside(c, 3.5000001, 0) == 1,
          "just outside");
    CHECK(edl_table_outside(c, NAN, 0) == 1, "NaN is outside");
    CHECK(isnan(edl_table_eval1(c, NAN)), "NaN in, NaN out");
    edl_table_free(c);
    edl_table_free(l);

    /* two points: the smallest table */
    {
        const double x2[] = {1.0, 2.0}, z2[] = {10.0, 20.0};
        edl_table *t = edl_table_create(2, x2, 0, NULL, z2, EDL_EXTRAP_LINEAR, &log);
        CHECK(t && edl_table_eval1(t, 1.5) == 15.0 && edl_table_eval1(t, 3.0) == 30.0, "2 points");
        edl_table_free(t);
    }
    /* a long axis exercises the binary search */
    {
        enum { N = 1000 };
        static double xs[N], zs[N];
        edl_table *t;
        for (i = 0; i < N; i++) {
            xs[i] = i * i * 0.001; /* non-uniform */
            zs[i] = 3.0 * xs[i] - 1.0;
        }
        t = edl_table_create(N, xs, 0, NULL, zs, EDL_EXTRAP_CLAMP, &log);
        CHECK(t != NULL, "create long");
        if (t) {
            for (i = 0; i < 997; i++) {
                double q = xs[i] + 0.3 * (xs[i + 1] - xs[i]);
                CHECK_REL(edl_table_eval1(t, q), 3.0 * q - 1.0, 1e-12, 1.0);
            }
        }
        edl_table_free(t);
    }
}

static void test_1d_file(void) {
    const char *path = fixture("# compressor efficiency line\r\n"
                               "# extrapolation: linear\r\n"
                               "\r\n"
                               "pi_c,eta\r\n"
                               "1.0,0.5\r\n"
                               "2.0,0.7\r\n"
                               "# a comment between rows\r\n"
                               "4.0,0.6\r\n");
    edl_log log = new_log();
    edl_table *t = edl_table_load(path, &log);
    CHECK(t != NULL, "load: %s", last_msg);
    if (!t) return;
    CHECK(edl_table_dims(t) == 1 && edl_table_nx(t) == 3, "shape");
    CHECK(edl_table_rule(t) == EDL_EXTRAP_LINEAR, "rule not read");
    CHECK(edl_table_eval1(t, 2.0) == 0.7, "grid");
    CHECK_REL(edl_table_eval1(t, 3.0), 0.65, 1e-14, 1e-14);
    CHECK_REL(edl_table_eval1(t, 0.0), 0.3, 1e-14, 1e-14);
    CHECK_REL(edl_table_eval1(t, 6.0), 0.5, 1e-14, 1e-14);
    edl_table_free(t);

    /* default rule is clamp; the rule word is case-insensitive */
    path = fixture("x,y\n0,1\n1,2\n");
    t = edl_table_load(path, &log);
    CHECK(t && edl_table_rule(t) == EDL_EXTRAP_CLAMP, "default rule");
    CHECK(t && edl_table_eval1(t, 5.0) == 2.0, "default clamp");
    edl_table_free(t);
    path = fixture("#some notes\n#  Extrapolation :  Clamp  \nx,y\n0,1\n1,2\n");
    t = edl_table_load(path, &log);
    CHECK(t && edl_table_rule(t) == EDL_EXTRAP_CLAMP, "clamp rule: %s", last_msg);
    edl_table_free(t);
    CHECK(log.nerrors == 0, "errors: %s", last_msg);
}

/* ---- 2-D ---------------------------------------------------------------------- */
static const double A = 1.5, B = -2.0, C = 0.25, D = 0.125;
static double bilin(double x, double y) { return A + B * x + C * y + D * x * y; }

static const double GX[] = {1.0, 2.0, 4.0, 7.0};
static const double GY[] = {10.0, 20.0, 25.0, 40.0, 41.5};
#define NX 4
#define NY 5

static const char *write_bilinear_map(const char *rule) {
    static char text[4096];
    size_t n = 0;
    int i, j;
    n += (size_t)snprintf(text + n, sizeof text - n, "# z = a + b x + c y + d x y\n");
    if (rule) n += (size_t)snprintf(text + n, sizeof text - n, "# extrapolation: %s\n", rule);
    n += (size_t)snprintf(text + n, sizeof text - n, "\"x\\y\"");
    for (j = 0; j < NY; j++) n += (size_t)snprintf(text + n, sizeof text - n, ",%.17g", GY[j]);
    n += (size_t)snprintf(text + n, sizeof text - n, "\r\n");
    for (i = 0; i < NX; i++) {
        n += (size_t)snprintf(text + n, sizeof text - n, "%.17g", GX[i]);
        for (j = 0; j < NY; j++)
            n += (size_t)snprintf(text + n, sizeof text - n, ",%.17g", bilin(GX[i], GY[j]));
        n += (size_t)snprintf(text + n, sizeof text - n, "\r\n");
    }
    return fixture(text);
}

static void test_2d(void) {
    edl_log log = new_log();
    edl_table *c = edl_table_load(write_bilinear_map(NULL), &log);
    edl_table *l = edl_table_load(write_bilinear_map("linear"), &log);
    int i, j;
    CHECK(c && l, "load: %s", last_msg);
    if (!c || !l) return;
    CHECK(edl_table_dims(c) == 2 && edl_table_nx(c) == NX && edl_table_ny(c) == NY, "shape");
    CHECK(edl_table_rule(c) == EDL_EXTRAP_CLAMP && edl_table_rule(l) == EDL_EXTRAP_LINEAR, "rule");
    for (j = 0; j < NY; j++) CHECK(edl_table_y(c)[j] == GY[j], "y axis %d", j);
    for (i = 0; i < NX; i++) CHECK(edl_table_x(c)[i] == GX[i], "x axis %d", i);
    CHECK(edl_table_z(c)[1 * NY + 2] == bilin(GX[1], GY[2]), "z row-major");
    /* exact at grid points */
    for (i = 0; i < NX; i++)
        for (j = 0; j < NY; j++)
            CHECK(edl_table_eval2(c, GX[i], GY[j]) == bilin(GX[i], GY[j]), "grid (%d,%d)", i, j);
    /* a bilinear function is reproduced inside every cell */
    for (i = 0; i <= 60; i++)
        for (j = 0; j <= 63; j++) {
            double x = GX[0] + (GX[NX - 1] - GX[0]) * i / 60.0;
            double y = GY[0] + (GY[NY - 1] - GY[0]) * j / 63.0;
            CHECK_REL(edl_table_eval2(c, x, y), bilin(x, y), 1e-13, 1.0);
            CHECK(edl_table_outside(c, x, y) == 0, "inside (%g,%g)", x, y);
        }
    /* cell midpoint by hand: x in [2,4], y in [20,25] at (3, 22.5) */
    CHECK_REL(edl_table_eval2(c, 3.0, 22.5),
              0.25 * (bilin(2, 20) + bilin(2, 25) + bilin(4, 20) + bilin(4, 25)), 1e-14, 1.0);
    /* clamp: outside points take the value at the nearest edge */
    CHECK_REL(edl_table_eval2(c, 0.0, 15.0), bilin(1.0, 15.0), 1e-14, 1.0);
    CHECK_REL(edl_table_eval2(c, 10.0, 50.0), bilin(7.0, 41.5), 1e-14, 1.0);
    CHECK_REL(edl_table_eval2(c, 3.0, 100.0), bilin(3.0, 41.5), 1e-14, 1.0);
    CHECK_REL(edl_table_eval2(c, -5.0, -5.0), bilin(1.0, 10.0), 1e-14, 1.0);
    /* linear: extending the end cells reproduces the same bilinear function */
    {
        const double pts[][2] = {{0.0, 15.0}, {10.0, 50.0}, {3.0, 100.0}, {-5.0, -5.0}, {9.0, 22.0}};
        for (i = 0; i < 5; i++) {
            CHECK_REL(edl_table_eval2(l, pts[i][0], pts[i][1]), bilin(pts[i][0], pts[i][1]), 1e-12,
                      1.0);
            CHECK(edl_table_outside(l, pts[i][0], pts[i][1]) == 1, "outside pt %d", i);
        }
    }
    CHECK(edl_table_outside(c, 1.0, 41.5) == 0 && edl_table_outside(c, 7.0, 10.0) == 0, "corners");
    CHECK(edl_table_outside(c, 2.0, 9.99) == 1 && edl_table_outside(c, 7.01, 20.0) == 1, "edges");
    CHECK(isnan(edl_table_eval1(c, 2.0)), "eval1 on a 2-D table");
    CHECK(isnan(edl_table_eval2(c, 2.0, NAN)), "NaN y");
    CHECK(log.nerrors == 0, "errors: %s", last_msg);
    edl_table_free(c);
    edl_table_free(l);

    /* from arrays, same function; z[i*ny + j] = z(x_i, y_j) */
    {
        double z[NX * NY];
        edl_table *t;
        for (i = 0; i < NX; i++)
            for (j = 0; j < NY; j++) z[i * NY + j] = bilin(GX[i], GY[j]);
        t = edl_table_create(NX, GX, NY, GY, z, EDL_EXTRAP_LINEAR, &log);
        CHECK(t != NULL, "create 2-D: %s", last_msg);
        if (t) {
            CHECK_REL(edl_table_eval2(t, 5.5, 33.0), bilin(5.5, 33.0), 1e-13, 1.0);
            CHECK_REL(edl_table_eval2(t, 8.0, 5.0), bilin(8.0, 5.0), 1e-13, 1.0);
        }
        edl_table_free(t);
    }
    /* a non-bilinear function: bilinear interpolation by hand in one cell */
    {
        const double x[] = {0, 1}, y[] = {0, 2};
        const double z[] = {1, 3, /* x=0: y=0, y=2 */ 5, 11 /* x=1 */};
        edl_table *t = edl_table_create(2, x, 2, y, z, EDL_EXTRAP_CLAMP, &log);
        CHECK(t != NULL, "create 2x2");
        /* at (0.25, 0.5): fx=0.25, fy=0.25 */
        if (t)
            CHECK_REL(edl_table_eval2(t, 0.25, 0.5),
                      0.75 * (0.75 * 1 + 0.25 * 3) + 0.25 * (0.75 * 5 + 0.25 * 11), 1e-15, 1.0);
        edl_table_free(t);
    }
}

/* ---- refusals ------------------------------------------------------------------ */
static void test_refusals(void) {
    expect_refused("1-D x not increasing", "# c\nx,y\n0,1\n2,3\n\n1,4\n", 6,
                   "axis 'x' not strictly increasing (1 after 2)");
    expect_refused("1-D x repeated", "x,y\n0,1\n0,3\n", 3,
                   "axis 'x' not strictly increasing (0 after 0)");
    expect_refused("2-D x not increasing", "#c\nx\\y,1,2,3\n0,1,2,3\n2,2,3,4\n1.5,5,6,7\n", 5,
                   "axis 'x' not strictly increasing (1.5 after 2)");
    expect_refused("2-D y not increasing", "#c\n\n x\\y , 1, 3, 2\n0,1,2,3\n1,2,3,4\n", 3,
                   "axis 'y' not strictly increasing (2 after 3)");
    expect_refused("2-D y not a number", "#c\nspeed\\pr,1,abc\n0,1,2\n1,2,3\n", 2,
                   "'abc' is not a number");
    expect_refused("2-D y nan", "speed\\pr,1,nan\n0,1,2\n1,2,3\n", 1, "'nan' is not finite");
    expect_refused("one row", "x,y\n0,1\n", 0, "at least 2 points");
    expect_refused("one column", "# c\nx\n0\n1\n", 2, "needs 2 columns");
    expect_refused("unknown rule", "# extrapolation: cubic\nx,y\n0,1\n1,2\n", 0,
                   "unknown extrapolation rule 'cubic'");
    expect_refused("csv error passes through", "x,y\n0,1\n1,oops\n", 3, "is not a number");
    {
        edl_log log = new_log();
        CHECK(edl_table_load("/tmp/edl_no_such_dir/map.csv", &log) == NULL, "missing file");
        CHECK(strstr(last_msg, "/tmp/edl_no_such_dir/map.csv") == last_msg, "message '%s'",
              last_msg);
    }
    /* arrays */
    {
        const double xb[] = {0, 1, 1, 2}, xg[] = {0, 1, 2, 3}, z[16] = {0};
        const double yb[] = {0, 2, 1};
        edl_log log = new_log();
        CHECK(edl_table_create(4, xb, 0, NULL, z, EDL_EXTRAP_CLAMP, &log) == NULL, "x repeated");
        CHECK(strstr(last_msg, "table: axis not strictly increasing") == last_msg, "message '%s'",
              last_msg);
        log = new_log();
        CHECK(edl_table_create(4, xg, 3, yb, z, EDL_EXTRAP_CLAMP, &log) == NULL, "y decreasing");
        CHECK(strstr(last_msg, "table: axis not strictly increasing") == last_msg, "message '%s'",
              last_msg);
        CHECK(edl_table_create(1, xg, 0, NULL, z, EDL_EXTRAP_CLAMP, &log) == NULL, "1 point");
        CHECK(edl_table_create(4, xg, 1, yb, z, EDL_EXTRAP_CLAMP, &log) == NULL, "1 y point");
        CHECK(edl_table_create(4, xg, 0, NULL, z, (edl_extrap)7, &log) == NULL, "bad rule");
        CHECK(log.nerrors == 4, "errors %d", log.nerrors);
    }
}

/* Axes on a uniform step (decimal linspace grids, where segment() guesses
 * from the step) and nearly so: the segment found is the one a search of
 * the axis gives, checked on a bilinear surface (reproduced exactly by the
 * interpolation) at every grid point, at points one ulp either side of it
 * and at random points, with both extrapolation rules. */
enum { UX = 61, UY = 23 }; /* the uniform tables' axis lengths */
static int seg_of(const double *a, int n, double q) { /* the largest i <= n-2 with a[i] <= q */
    int i = 0;
    while (i < n - 2 && a[i + 1] <= q) i++;
    return i;
}
static void test_uniform_axes(void) {
    double x[UX], y[UY], z[UX * UY], zp[UX * UY];
    for (int i = 0; i < UX; i++) x[i] = 1.0 + i * (4.0 - 1.0) / (UX - 1); /* 0.05 steps */
    for (int j = 0; j < UY; j++) y[j] = 2000.0 + j * 100.0 / 3.0;
    for (int i = 0; i < UX; i++)
        for (int j = 0; j < UY; j++) z[i * UY + j] = bilin(x[i], y[j]);
    /* a surface whose value tells the cell: 1000 i + j at grid point (i, j),
     * so a wrong segment shows as a wrong interpolation */
    for (int i = 0; i < UX; i++)
        for (int j = 0; j < UY; j++) zp[i * UY + j] = (i % 2 ? 7.0 : -3.0) * i * i + (j % 3 ? 1.0 : 5.0) * j;
    for (int r = 0; r < 2; r++) {
        edl_log log = new_log();
        edl_extrap rule = r ? EDL_EXTRAP_LINEAR : EDL_EXTRAP_CLAMP;
        edl_table *t = edl_table_create(UX, x, UY, y, z, rule, &log), *p = edl_table_create(UX, x, UY, y, zp, rule, &log);
        CHECK(t && p, "uniform %s tables", r ? "linear" : "clamp");
        if (!t || !p) continue;
        int bad = 0, badp = 0;
        unsigned seed = 12345u;
        for (int k = 0; k < 20000; k++) {
            double qx, qy;
            if (k < 3 * UX * 2) { /* grid points and their ulp neighbours */
                int i = (k / 3) % UX, side = k % 3 - 1;
                qx = side ? nextafter(x[i], side > 0 ? INFINITY : -INFINITY) : x[i];
                qy = y[(k / 3) % UY];
            } else {
                seed = seed * 1103515245u + 12345u;
                qx = x[0] + (x[UX - 1] - x[0]) * ((seed >> 8) / 16777216.0);
                seed = seed * 1103515245u + 12345u;
                qy = y[0] + (y[UY - 1] - y[0]) * ((seed >> 8) / 16777216.0);
            }
            double v = edl_table_eval2(t, qx, qy);
            if (fabs(v - bilin(qx, qy)) > 1e-11 * (1.0 + fabs(v))) bad++;
            if (!r) qx = qx < x[0] ? x[0] : qx > x[UX - 1] ? x[UX - 1] : qx; /* the clamp rule's point */
            int i = seg_of(x, UX, qx), j = seg_of(y, UY, qy);
            double fx = (qx - x[i]) / (x[i + 1] - x[i]), fy = (qy - y[j]) / (y[j + 1] - y[j]);
            const double *z0 = zp + i * UY + j, *z1 = z0 + UY;
            double w = (1.0 - fx) * ((1.0 - fy) * z0[0] + fy * z0[1]) + fx * ((1.0 - fy) * z1[0] + fy * z1[1]);
            if (edl_table_eval2(p, qx, qy) != w) badp++;
        }
        CHECK(bad == 0 && badp == 0, "uniform %s: the bilinear surface %d off, the cell surface %d off",
              r ? "linear" : "clamp", bad, badp);
        edl_table_free(t);
        edl_table_free(p);
    }
    /* a nearly uniform axis (one point a tenth of a step off) and a
     * non-uniform one (GX): the same segments */
    double xn[UX], zn[UX];
    for (int i = 0; i < UX; i++) xn[i] = x[i] + (i == 30 ? 0.005 : 0.0), zn[i] = (i % 2 ? 7.0 : -3.0) * i * i;
    edl_log log = new_log();
    edl_table *n = edl_table_create(UX, xn, 0, NULL, zn, EDL_EXTRAP_CLAMP, &log);
    CHECK(n != NULL, "nearly uniform table");
    if (n) {
        int bad = 0;
        for (int k = 0; k <= 6000; k++) {
            double q = xn[0] + (xn[UX - 1] - xn[0]) * k / 6000.0;
            int i = seg_of(xn, UX, q);
            double f = (q - xn[i]) / (xn[i + 1] - xn[i]), w = (1.0 - f) * zn[i] + f * zn[i + 1];
            if (edl_table_eval1(n, q) != w) bad++;
        }
        CHECK(bad == 0, "nearly uniform axis: %d of 6001 points off", bad);
        edl_table_free(n);
    }
}

int main(void) {
    int i;
    test_1d_arrays();
    test_1d_file();
    test_2d();
    test_refusals();
    test_uniform_axes();
    for (i = 0; i < nfixtures; i++) unlink(fixtures[i]);
    return check_done();
}

/* edl-fit — static calibration from steady (and, for emissions, transient)
 * measurements.  Every least-squares problem is assembled sparse and solved
 * by SuiteSparseQR (SPQR, QR of the stacked system, never the normal
 * equations, never dense).
 *
 *   edl-fit restriction DATA.csv --out PARAMS.csv|.yaml
 *       dp = f rho/2 v^n, v = W/(rho A): linear start from ln dp = ln f +
 *       ln(rho/2) + n ln v, then Levenberg-Marquardt on the relative
 *       residuals (f dp_model/dp - 1); parameters written in the names of the
 *       target component (edl.pipe, edl.valve.measured, edl.hx.eps_map).
 *   edl-fit surface DATA.csv --x C --y C --z C --xgrid G --ygrid G --out MAP.csv
 *       regularised least squares on a regular grid (D'Errico's gridfit):
 *       bilinear rows for the data plus lambda times second-difference rows
 *       (gradient or laplacian), smoothness by k-fold cross-validation unless
 *       given; written in the 2-D table format of edl/table.h.
 *   edl-fit table DATA.csv --x C --y C --grid G --out T.csv
 *       the same in 1-D.
 *   edl-fit emissions DATA.csv --out THETA.csv|.yaml
 *       least-squares theta of edl.emission.regression (19 regressors:
 *       1 and powers 1..3 of six signals) for NOx and soot, calibration on
 *       the first --calib seconds, validation on the rest.
 *
 * Data support of a grid (surface and table; refused with the region named):
 *   1. along each axis the outermost grid intervals must contain data (the
 *      grid may reach beyond the data by less than one interval);
 *   2. every grid cell (interval in 1-D) must lie within --max-gap cells
 *      (default 3, Chebyshev distance in cell indices) of a cell holding
 *      data; farther cells would be pure extrapolation of the regulariser.
 *   A point on a grid line counts for the cells on both sides.
 *
 * Exit: 0 ok; 1 bad input (data, values); 2 usage; 3 the fit failed
 * (no convergence, singular system, a figure that could not be drawn). */
#include <errno.h>
#include <math.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <SuiteSparseQR_C.h>

#include "edl/csv.h"
#include "edl/registry.h"
#include "edl/table.h"
#include "tool.h"

#define PROG "edl-fit"
enum { RC_OK = 0, RC_INPUT = 1, RC_USAGE = 2, RC_FIT = 3 };

extern char **environ;

/* ======================================================================
 * small helpers
 * ====================================================================== */

static int quiet;

static void say(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
static void say(const char *fmt, ...) {
    if (quiet) return;
    va_list ap;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
}

static void warn(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
static void warn(const char *fmt, ...) {
    va_list ap;
    fprintf(stderr, PROG ": warning: ");
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void *xmalloc(size_t n) {
    void *p = malloc(n ? n : 1);
    if (!p) {
        tool_fail(PROG, "out of memory");
        exit(RC_FIT);
    }
    return p;
}
static void *xcalloc(size_t n, size_t s) {
    void *p = calloc(n ? n : 1, s ? s : 1);
    if (!p) {
        tool_fail(PROG, "out of memory");
        exit(RC_FIT);
    }
    return p;
}

static int parse_num(const char *opt, const char *s, double *v) {
    char *e;
    errno = 0;
    double d = strtod(s, &e);
    if (e == s || *e || errno || !isfinite(d)) {
        tool_fail(PROG, "%s: expected a number, got '%s'", opt, s);
        return -1;
    }
    *v = d;
    return 0;
}

static int parse_int(const char *opt, const char *s, int *v) {
    char *e;
    errno = 0;
    long d = strtol(s, &e, 10);
    if (e == s || *e || errno || d < -1000000000L || d > 1000000000L) {
        tool_fail(PROG, "%s: expected an integer, got '%s'", opt, s);
        return -1;
    }
    *v = (int)d;
    return 0;
}

static int ends_with(const char *s, const char *suffix) {
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}
static int is_yaml(const char *path) { return ends_with(path, ".yaml") || ends_with(path, ".yml"); }

/* Grid: "a:b:n" (n points from a to b) or a comma list, strictly increasing,
 * at least 2 points. */
static int parse_grid(const char *opt, const char *s, double **out, int *nout) {
    double *g = NULL;
    int n = 0;
    if (strchr(s, ':')) {
        double a, b, c;
        char extra;
        if (sscanf(s, "%lf:%lf:%lf%c", &a, &b, &c, &extra) != 3 || !isfinite(a) || !isfinite(b)) {
            tool_fail(PROG, "%s: expected a:b:n or a comma list, got '%s'", opt, s);
            return -1;
        }
        if (c != floor(c) || c < 2 || c > 100000 || !(b > a)) {
            tool_fail(PROG, "%s '%s': need b > a and an integer count n >= 2", opt, s);
            return -1;
        }
        n = (int)c;
        g = xmalloc((size_t)n * sizeof *g);
        for (int i = 0; i < n; i++) g[i] = a + (b - a) * i / (n - 1);
        g[n - 1] = b;
    } else {
        int cap = 16;
        g = xmalloc((size_t)cap * sizeof *g);
        const char *p = s;
        while (*p) {
            char *e;
            errno = 0;
            double v = strtod(p, &e);
            if (e == p || errno || !isfinite(v) || (*e && *e != ',')) {
                tool_fail(PROG, "%s: expected a:b:n or a comma list of numbers, got '%s'", opt, s);
                free(g);
                return -1;
            }
            if (n == cap) {
                cap *= 2;
                double *ng = realloc(g, (size_t)cap * sizeof *g);
                if (!ng) { free(g); tool_fail(PROG, "out of memory"); return -1; }
                g = ng;
            }
            g[n++] = v;
            p = *e ? e + 1 : e;
        }
        if (n < 2) {
            tool_fail(PROG, "%s '%s': a grid needs at least 2 points", opt, s);
            free(g);
            return -1;
        }
        for (int i = 1; i < n; i++)
            if (!(g[i] > g[i - 1])) {
                tool_fail(PROG, "%s '%s': grid not strictly increasing (%g after %g)", opt, s, g[i],
                          g[i - 1]);
                free(g);
                return -1;
            }
    }
    *out = g;
    *nout = n;
    return 0;
}

/* Column by name, the missing-column message from the core. */
static const double *need_col(const edl_csv *c, const char *name, const char *what) {
    int k = edl_csv_require(c, name, what, &tool_log);
    return k < 0 ? NULL : edl_csv_col(c, k);
}

/* ======================================================================
 * sparse least squares with SPQR
 * ====================================================================== */

typedef struct {
    long m, n;          /* rows so far, columns */
    long nnz, cap;
    SuiteSparse_long *i, *j;
    double *x;
    double *b;          /* right-hand side, one per row */
    long bcap;
} lsq;

static void lsq_init(lsq *s, long n) {
    memset(s, 0, sizeof *s);
    s->n = n;
}
static void lsq_free(lsq *s) {
    free(s->i);
    free(s->j);
    free(s->x);
    free(s->b);
    memset(s, 0, sizeof *s);
}
static void lsq_clear(lsq *s) { s->m = s->nnz = 0; }
/* Start a row with right-hand side b; returns its index. */
static long lsq_row(lsq *s, double b) {
    if (s->m == s->bcap) {
        s->bcap = s->bcap ? 2 * s->bcap : 256;
        s->b = realloc(s->b, (size_t)s->bcap * sizeof *s->b);
        if (!s->b) { tool_fail(PROG, "out of memory"); exit(RC_FIT); }
    }
    s->b[s->m] = b;
    return s->m++;
}
static void lsq_add(lsq *s, long row, long col, double v) {
    if (v == 0.0) return;
    if (s->nnz == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 1024;
        s->i = realloc(s->i, (size_t)s->cap * sizeof *s->i);
        s->j = realloc(s->j, (size_t)s->cap * sizeof *s->j);
        s->x = realloc(s->x, (size_t)s->cap * sizeof *s->x);
        if (!s->i || !s->j || !s->x) { tool_fail(PROG, "out of memory"); exit(RC_FIT); }
    }
    s->i[s->nnz] = row;
    s->j[s->nnz] = col;
    s->x[s->nnz] = v;
    s->nnz++;
}

typedef struct {
    cholmod_common cc;
    double t_solve;   /* seconds spent in SPQR, summed */
    long nsolves;
} solver;

static void solver_start(solver *sv) {
    memset(sv, 0, sizeof *sv);
    cholmod_l_start(&sv->cc);
    sv->cc.print = 0;
}
static void solver_finish(solver *sv) { cholmod_l_finish(&sv->cc); }

/* min ||A x - b|| over x (n).  rank (may be NULL) gets SPQR's estimate.
 * 0 ok, -1 failure. */
static int lsq_solve(solver *sv, const lsq *s, double *x, long *rank) {
    cholmod_common *cc = &sv->cc;
    double t0 = now_s();
    int rc = -1;
    cholmod_triplet *T = cholmod_l_allocate_triplet((size_t)s->m, (size_t)s->n, (size_t)s->nnz, 0,
                                                    CHOLMOD_REAL, cc);
    cholmod_sparse *A = NULL;
    cholmod_dense *B = NULL, *X = NULL;
    if (!T) goto out;
    memcpy(T->i, s->i, (size_t)s->nnz * sizeof(SuiteSparse_long));
    memcpy(T->j, s->j, (size_t)s->nnz * sizeof(SuiteSparse_long));
    memcpy(T->x, s->x, (size_t)s->nnz * sizeof(double));
    T->nnz = (size_t)s->nnz;
    A = cholmod_l_triplet_to_sparse(T, (size_t)s->nnz, cc);
    B = cholmod_l_allocate_dense((size_t)s->m, 1, (size_t)s->m, CHOLMOD_REAL, cc);
    if (!A || !B) goto out;
    memcpy(B->x, s->b, (size_t)s->m * sizeof(double));
    X = SuiteSparseQR_C_backslash(SPQR_ORDERING_DEFAULT, SPQR_DEFAULT_TOL, A, B, cc);
    if (!X) goto out;
    const double *xv = X->x;
    for (long k = 0; k < s->n; k++) {
        if (!isfinite(xv[k])) goto out;
        x[k] = xv[k];
    }
    if (rank) *rank = (long)cc->SPQR_istat[4];
    rc = 0;
out:
    cholmod_l_free_dense(&X, cc);
    cholmod_l_free_dense(&B, cc);
    cholmod_l_free_sparse(&A, cc);
    cholmod_l_free_triplet(&T, cc);
    sv->t_solve += now_s() - t0;
    sv->nsolves++;
    return rc;
}

/* ======================================================================
 * output files, figure helper
 * ====================================================================== */

typedef struct {
    const char *name;
    double value;
    char unit[48];
    char note[160];
} param_out;

/* Unit of a parameter from the registry descriptor (NULL if not found). */
static const edl_param_desc *find_param(const edl_component_desc *d, const char *name) {
    if (!d) return NULL;
    for (uint32_t k = 0; k < d->nparams; k++)
        if (strcmp(d->params[k].symbol, name) == 0) return &d->params[k];
    return NULL;
}

/* Checks the names against the plugin's descriptor when the plugin is
 * installed: a name it lacks is an error, a value outside [min, max] a
 * warning (the model file would refuse it).  Fills missing units. */
static int check_params(const char *plugin, param_out *p, int np, const char *const *strings,
                        int nstrings) {
    edl_registry *reg = tool_registry();
    const edl_component_desc *d = reg ? edl_registry_find(reg, plugin) : NULL;
    int rc = 0;
    if (!d) {
        warn("plugin '%s' not installed: parameter names written without checking them", plugin);
    } else {
        for (int k = 0; k < np + nstrings; k++) {
            const char *name = k < np ? p[k].name : strings[k - np];
            const edl_param_desc *q = find_param(d, name);
            if (!q) {
                tool_fail(PROG, "component '%s' has no parameter '%s' (see edl-inspect %s)", plugin,
                          name, plugin);
                rc = -1;
                continue;
            }
            if (k >= np) continue;
            if (q->unit && !p[k].unit[0]) snprintf(p[k].unit, sizeof p[k].unit, "%s", q->unit);
            if (q->type == EDL_PARAM_REAL && (p[k].value < q->min || p[k].value > q->max))
                warn("%s = %.6g lies outside [%g, %g] of %s: the model file will refuse it", name,
                     p[k].value, q->min, q->max, plugin);
        }
    }
    edl_registry_free(reg);
    return rc;
}

/* Writes the parameters as a model-file snippet (YAML) or as a parameter
 * CSV "name,value,unit,description"; comments first. */
static int write_params(const char *path, const char *comments, const char *component,
                        const char *plugin, const param_out *p, int np, const char *const *skeys,
                        const char *const *svals, int ns) {
    FILE *f = fopen(path, "w");
    if (!f) {
        tool_fail(PROG, "cannot write %s: %s", path, strerror(errno));
        return -1;
    }
    const char *c = comments;
    while (c && *c) {
        const char *e = strchr(c, '\n');
        size_t len = e ? (size_t)(e - c) : strlen(c);
        fprintf(f, "# %.*s\n", (int)len, c);
        c = e ? e + 1 : c + len;
    }
    if (is_yaml(path)) {
        fprintf(f, "components:\n  %s:\n    plugin: %s\n", component, plugin);
        for (int k = 0; k < ns; k++) fprintf(f, "    %s: %s\n", skeys[k], svals[k]);
        for (int k = 0; k < np; k++) {
            char num[40];
            snprintf(num, sizeof num, "%.10g", p[k].value);
            fprintf(f, "    %s: %-18s # %s%s%s\n", p[k].name, num, p[k].unit[0] ? p[k].unit : "-",
                    p[k].note[0] ? "; " : "", p[k].note);
        }
    } else {
        fprintf(f, "# component %s: plugin %s\n", component, plugin);
        for (int k = 0; k < ns; k++) fprintf(f, "# %s: %s\n", skeys[k], svals[k]);
        fprintf(f, "name,value,unit,description\n");
        for (int k = 0; k < np; k++)
            fprintf(f, "%s,%.10g,%s,\"%s\"\n", p[k].name, p[k].value, p[k].unit[0] ? p[k].unit : "-",
                    p[k].note);
    }
    if (fclose(f) != 0) {
        tool_fail(PROG, "cannot write %s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

/* Path of a file beside this executable ("" on failure). */
static void beside_exe(const char *name, char *out, size_t n) {
    char self[4096];
    ssize_t k = readlink("/proc/self/exe", self, sizeof self - 1);
    out[0] = 0;
    if (k <= 0) return;
    self[k] = 0;
    char *slash = strrchr(self, '/');
    if (!slash) return;
    *slash = 0;
    snprintf(out, n, "%s/%s", self, name);
}

/* Runs edl-fit-plot KIND --points P [--map M] --out F [--title T].
 * 0 ok, -1 failure (message written). */
static int draw_figure(const char *kind, const char *points, const char *map, const char *fig,
                       const char *title) {
    char exe[4200];
    beside_exe("edl-fit-plot", exe, sizeof exe);
    if (!exe[0] || access(exe, X_OK) != 0) {
        tool_fail(PROG, "figure %s not drawn: edl-fit-plot not found beside edl-fit (%s)", fig,
                  exe[0] ? exe : "?");
        return -1;
    }
    const char *argv[12];
    int a = 0;
    argv[a++] = exe;
    argv[a++] = kind;
    argv[a++] = "--points";
    argv[a++] = points;
    if (map) {
        argv[a++] = "--map";
        argv[a++] = map;
    }
    argv[a++] = "--out";
    argv[a++] = fig;
    if (title) {
        argv[a++] = "--title";
        argv[a++] = title;
    }
    argv[a] = NULL;
    fflush(stdout);
    pid_t pid;
    int e = posix_spawn(&pid, exe, NULL, NULL, (char *const *)argv, environ);
    if (e != 0) {
        tool_fail(PROG, "figure %s not drawn: cannot run %s: %s", fig, exe, strerror(e));
        return -1;
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) break;
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        tool_fail(PROG, "figure %s not drawn: edl-fit-plot failed (see above)", fig);
        return -1;
    }
    say("figure: %s\n", fig);
    return 0;
}

/* The points file: the given path, or a temporary one when only a figure is
 * wanted (tmp set, to be removed). */
static const char *points_path(const char *given, const char *fig, char *tmp, size_t n) {
    tmp[0] = 0;
    if (given) return given;
    if (!fig) return NULL;
    const char *dir = getenv("TMPDIR");
    snprintf(tmp, n, "%s/edl-fit-points-XXXXXX", dir && *dir ? dir : "/tmp");
    int fd = mkstemp(tmp);
    if (fd < 0) {
        tmp[0] = 0;
        return NULL;
    }
    close(fd);
    return tmp;
}

/* ======================================================================
 * restriction: dp = f rho/2 v^n
 * ====================================================================== */

static void usage_restriction(void) {
    fprintf(stderr,
            "usage: edl-fit restriction DATA.csv --out PARAMS.csv|PARAMS.yaml\n"
            "         [--kind pipe|valve|hx_channel] [--component NAME] [--plugin ID] [--side hot|cold]\n"
            "         [--area A_m2|COLUMN] [--R R] [--L L --d d]  (pipe: f written as f_fit d/L)\n"
            "         [--dp COL] [--W COL] [--rho COL | --p COL --T COL]\n"
            "         [--points P.csv] [--figure F.png] [--quiet]\n"
            "  fits dp = f rho/2 v^n, v = W/(rho A), to columns dp [Pa], W [kg/s] and rho [kg/m3]\n"
            "  (or p [Pa] and T [K] with rho = p/(R T)); A from --area or a column 'A'.\n");
}

/* Solve the 2x2 system M x = r (symmetric); -1 if singular. */
static int solve2(const double M[3], const double r[2], double x[2]) {
    double det = M[0] * M[2] - M[1] * M[1];
    double scale = fabs(M[0] * M[2]) + M[1] * M[1];
    if (!(fabs(det) > 1e-14 * scale) || !isfinite(det)) return -1;
    x[0] = (M[2] * r[0] - M[1] * r[1]) / det;
    x[1] = (M[0] * r[1] - M[1] * r[0]) / det;
    return 0;
}

static double rel_ssr(int m, const double *q, const double *lv, const double *dp, double lnf,
                      double n) {
    double s = 0;
    for (int i = 0; i < m; i++) {
        double r = exp(lnf + n * lv[i]) * q[i] / dp[i] - 1.0;
        s += r * r;
    }
    return s;
}

static int cmd_restriction(int argc, char **argv) {
    const char *data = NULL, *out = NULL, *kind = "pipe", *component = NULL, *plugin = NULL,
               *side = "hot", *area_s = NULL, *c_dp = "dp", *c_W = "W", *c_rho = NULL, *c_p = NULL,
               *c_T = NULL, *points = NULL, *fig = NULL;
    double R = 287.0, L = 0, d = 0;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) { usage_restriction(); return RC_OK; }
        else if (!strcmp(a, "--quiet")) quiet = 1;
        else if (a[0] != '-' && !data) data = a;
        else if (!has) { tool_fail(PROG, "%s needs a value", a); usage_restriction(); return RC_USAGE; }
        else if (!strcmp(a, "--out")) out = argv[++i];
        else if (!strcmp(a, "--kind")) kind = argv[++i];
        else if (!strcmp(a, "--component")) component = argv[++i];
        else if (!strcmp(a, "--plugin")) plugin = argv[++i];
        else if (!strcmp(a, "--side")) side = argv[++i];
        else if (!strcmp(a, "--area")) area_s = argv[++i];
        else if (!strcmp(a, "--dp")) c_dp = argv[++i];
        else if (!strcmp(a, "--W")) c_W = argv[++i];
        else if (!strcmp(a, "--rho")) c_rho = argv[++i];
        else if (!strcmp(a, "--p")) c_p = argv[++i];
        else if (!strcmp(a, "--T")) c_T = argv[++i];
        else if (!strcmp(a, "--points")) points = argv[++i];
        else if (!strcmp(a, "--figure")) fig = argv[++i];
        else if (!strcmp(a, "--R")) { if (parse_num(a, argv[++i], &R)) return RC_USAGE; }
        else if (!strcmp(a, "--L")) { if (parse_num(a, argv[++i], &L)) return RC_USAGE; }
        else if (!strcmp(a, "--d")) { if (parse_num(a, argv[++i], &d)) return RC_USAGE; }
        else { tool_fail(PROG, "restriction: unknown argument '%s'", a); usage_restriction(); return RC_USAGE; }
    }
    if (!data || !out) { usage_restriction(); return RC_USAGE; }
    int k_pipe = !strcmp(kind, "pipe"), k_valve = !strcmp(kind, "valve"),
        k_hx = !strcmp(kind, "hx_channel");
    if (!k_pipe && !k_valve && !k_hx) {
        tool_fail(PROG, "--kind '%s': expected pipe, valve or hx_channel", kind);
        return RC_USAGE;
    }
    if (k_hx && strcmp(side, "hot") && strcmp(side, "cold")) {
        tool_fail(PROG, "--side '%s': expected hot or cold", side);
        return RC_USAGE;
    }
    if (!(R > 0) || L < 0 || d < 0) {
        tool_fail(PROG, "--R, --L and --d must be > 0");
        return RC_USAGE;
    }
    if (!component) component = k_pipe ? "pipe" : k_valve ? "valve" : "hx";
    if (!plugin) plugin = k_pipe ? "edl.pipe" : k_valve ? "edl.valve.measured" : "edl.hx.eps_map";

    edl_csv *c = edl_csv_load(data, &tool_log);
    if (!c) return RC_INPUT;
    int rc = RC_INPUT;
    int m = edl_csv_nrows(c);
    double *q = NULL, *lv = NULL, *dpa = NULL, *v = NULL, *rho = NULL, *Aa = NULL;
    const double *dp = need_col(c, c_dp, "the pressure drop dp [Pa]");
    const double *W = dp ? need_col(c, c_W, "the mass flow W [kg/s]") : NULL;
    const double *crho = NULL, *cp = NULL, *cT = NULL, *cA = NULL;
    double A_const = 0;
    if (!W) goto done;
    if (c_rho || (!c_p && !c_T && edl_csv_find(c, "rho") >= 0)) {
        crho = need_col(c, c_rho ? c_rho : "rho", "the density rho [kg/m3]");
        if (!crho) goto done;
    } else {
        cp = need_col(c, c_p ? c_p : "p", "the density rho = p/(R T) (or give a column 'rho')");
        cT = cp ? need_col(c, c_T ? c_T : "T", "the density rho = p/(R T) (or give a column 'rho')")
                : NULL;
        if (!cT) goto done;
    }
    if (area_s) {
        char *e;
        double a = strtod(area_s, &e);
        if (e != area_s && !*e) {
            if (!(a > 0) || !isfinite(a)) {
                tool_fail(PROG, "--area %s: the flow area must be > 0 [m2]", area_s);
                rc = RC_USAGE;
                goto done;
            }
            A_const = a;
        } else if (!(cA = need_col(c, area_s, "the flow area A [m2] (--area)"))) {
            goto done;
        }
    } else if (edl_csv_find(c, "A") >= 0) {
        cA = edl_csv_col(c, edl_csv_find(c, "A"));
    } else {
        tool_fail(PROG, "%s: no flow area: give --area A_m2 (or a column name) or a column 'A'", data);
        goto done;
    }
    if (m <= 2) {
        tool_fail(PROG, "%s: %d point%s for 2 parameters (f, n): need at least 3", data, m,
                  m == 1 ? "" : "s");
        goto done;
    }
    q = xmalloc((size_t)m * sizeof *q);
    lv = xmalloc((size_t)m * sizeof *lv);
    dpa = xmalloc((size_t)m * sizeof *dpa);
    v = xmalloc((size_t)m * sizeof *v);
    rho = xmalloc((size_t)m * sizeof *rho);
    Aa = xmalloc((size_t)m * sizeof *Aa);
    double Amin = INFINITY, Amax = -INFINITY, Asum = 0;
    for (int i = 0; i < m; i++) {
        int line = edl_csv_line(c, i);
        rho[i] = crho ? crho[i] : cp[i] / (R * cT[i]);
        if (!(rho[i] > 0)) {
            tool_fail(PROG, "%s:%d: density %g: must be > 0 (check rho, or p and T)", data, line, rho[i]);
            goto done;
        }
        Aa[i] = cA ? cA[i] : A_const;
        if (!(Aa[i] > 0)) {
            tool_fail(PROG, "%s:%d: flow area %g: must be > 0", data, line, Aa[i]);
            goto done;
        }
        if (!(dp[i] * W[i] > 0)) {
            tool_fail(PROG, "%s:%d: dp = %g, W = %g: both must be non-zero and of the same sign", data,
                      line, dp[i], W[i]);
            goto done;
        }
        dpa[i] = fabs(dp[i]);
        v[i] = fabs(W[i]) / (rho[i] * Aa[i]);
        lv[i] = log(v[i]);
        q[i] = rho[i] / 2.0;
        if (Aa[i] < Amin) Amin = Aa[i];
        if (Aa[i] > Amax) Amax = Aa[i];
        Asum += Aa[i];
    }
    double A_out = Amax - Amin <= 1e-9 * Amax ? Amax : Asum / m;
    if (A_out != Amax) warn("the flow area varies over the data (%g..%g m2): A = %g written (mean)", Amin, Amax, A_out);

    /* linear start: ln(dp/q) = ln f + n ln v */
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < m; i++) {
        double y = log(dpa[i] / q[i]);
        sx += lv[i];
        sy += y;
        sxx += lv[i] * lv[i];
        sxy += lv[i] * y;
    }
    double var = sxx - sx * sx / m;
    if (!(var > 1e-12 * (sxx > 0 ? sxx : 1))) {
        tool_fail(PROG, "%s: all points have the same velocity: f and n cannot be told apart "
                  "(measure at several flows)", data);
        goto done;
    }
    double n0 = (sxy - sx * sy / m) / var, lnf0 = (sy - n0 * sx) / m;
    /* Levenberg-Marquardt on r_i = f q v^n / dp - 1 in (ln f, n). */
    double lnf = lnf0, n = n0, ssr = rel_ssr(m, q, lv, dpa, lnf, n), mu = 1e-3;
    int it, converged = 0;
    double JtJ[3] = {0};
    for (it = 0; it < 200; it++) {
        double g[2] = {0, 0};
        JtJ[0] = JtJ[1] = JtJ[2] = 0;
        for (int i = 0; i < m; i++) {
            double mdl = exp(lnf + n * lv[i]) * q[i] / dpa[i];
            double r = mdl - 1.0, j0 = mdl, j1 = mdl * lv[i];
            JtJ[0] += j0 * j0;
            JtJ[1] += j0 * j1;
            JtJ[2] += j1 * j1;
            g[0] += j0 * r;
            g[1] += j1 * r;
        }
        int accepted = 0;
        double step[2] = {0, 0};
        for (int tries = 0; tries < 40 && !accepted; tries++) {
            double M[3] = {JtJ[0] * (1 + mu), JtJ[1], JtJ[2] * (1 + mu)};
            double rhs[2] = {-g[0], -g[1]};
            if (solve2(M, rhs, step)) { mu *= 10; continue; }
            double s2 = rel_ssr(m, q, lv, dpa, lnf + step[0], n + step[1]);
            if (isfinite(s2) && s2 <= ssr) {
                double dec = ssr - s2;
                lnf += step[0];
                n += step[1];
                ssr = s2;
                mu = mu * 0.3 > 1e-12 ? mu * 0.3 : 1e-12;
                accepted = 1;
                if (dec <= 1e-14 * (ssr + 1e-300) || (fabs(step[0]) < 1e-12 && fabs(step[1]) < 1e-12))
                    converged = 1;
            } else {
                mu *= 10;
            }
        }
        if (!accepted) converged = 1; /* no descent left: at the minimum to precision */
        if (converged) break;
    }
    if (!converged || !isfinite(lnf) || !isfinite(n)) {
        tool_fail(PROG, "%s: Levenberg-Marquardt did not converge in %d iterations (f = %g, n = %g)",
                  data, it, exp(lnf), n);
        rc = RC_FIT;
        goto done;
    }
    double f = exp(lnf);
    /* statistics */
    double s2 = ssr / (m - 2), inv[3];
    {
        double det = JtJ[0] * JtJ[2] - JtJ[1] * JtJ[1];
        inv[0] = JtJ[2] / det;
        inv[1] = -JtJ[1] / det;
        inv[2] = JtJ[0] / det;
    }
    double se_lnf = sqrt(s2 * inv[0]), se_n = sqrt(s2 * inv[2]),
           corr = inv[1] / sqrt(inv[0] * inv[2]);
    double se_f = f * se_lnf;
    double rms_pa = 0, max_pa = 0, rms_rel = 0, max_rel = 0, mean = 0, sst = 0;
    for (int i = 0; i < m; i++) mean += dpa[i];
    mean /= m;
    for (int i = 0; i < m; i++) {
        double mdl = f * q[i] * pow(v[i], n), r = mdl - dpa[i];
        rms_pa += r * r;
        if (fabs(r) > max_pa) max_pa = fabs(r);
        rms_rel += (r / dpa[i]) * (r / dpa[i]);
        if (fabs(r / dpa[i]) > max_rel) max_rel = fabs(r / dpa[i]);
        sst += (dpa[i] - mean) * (dpa[i] - mean);
    }
    double r2 = sst > 0 ? 1 - rms_pa / sst : 1.0;
    rms_pa = sqrt(rms_pa / m);
    rms_rel = sqrt(rms_rel / m);
    say("edl-fit restriction %s: dp = f rho/2 v^n, v = W/(rho A), %d points, A = %.6g m2\n", data, m,
        A_out);
    say("  linear start (log form): f = %.6g, n = %.6g\n", exp(lnf0), n0);
    say("  Levenberg-Marquardt (%d iterations, relative residuals):\n", it + 1);
    say("    f = %.6g +- %.3g (%.3g %%)\n", f, se_f, 100 * se_f / f);
    say("    n = %.6g +- %.3g\n", n, se_n);
    say("    correlation(ln f, n) = %.4f\n", corr);
    say("  residuals: RMS %.4g Pa (%.3g %%), max %.4g Pa (%.3g %%), R^2 = %.6f\n", rms_pa,
        100 * rms_rel, max_pa, 100 * max_rel, r2);

    /* parameters in the component's names */
    param_out P[5];
    int np = 0;
    const char *skeys[1], *svals[1];
    int ns = 0;
    char key[64];
    memset(P, 0, sizeof P);
    if (k_pipe) {
        double d_out = d > 0 ? d : sqrt(4 * A_out / 3.14159265358979323846);
        double L_out = L > 0 ? L : d_out;
        double fp = f * d_out / L_out, sep = se_f * d_out / L_out;
        P[np] = (param_out){"f", fp, "-", ""};
        snprintf(P[np++].note, sizeof P[0].note, "fitted +- %.3g; lumped f_fit = f L/d = %.6g", sep, f);
        P[np] = (param_out){"n", n, "-", ""};
        snprintf(P[np++].note, sizeof P[0].note, "fitted +- %.3g", se_n);
        P[np++] = (param_out){"A", A_out, "m2", "flow area of the fit"};
        P[np] = (param_out){"d", d_out, "m", ""};
        snprintf(P[np++].note, sizeof P[0].note, "%s", d > 0 ? "given (--d)" : "circular bore of area A");
        P[np] = (param_out){"L", L_out, "m", ""};
        snprintf(P[np++].note, sizeof P[0].note, "%s", L > 0 ? "given (--L)" : "L = d: f is the lumped coefficient");
    } else if (k_valve) {
        P[np] = (param_out){"zeta", f, "-", ""};
        snprintf(P[np++].note, sizeof P[0].note, "fitted +- %.3g (full opening)", se_f);
        P[np] = (param_out){"n", n, "-", ""};
        snprintf(P[np++].note, sizeof P[0].note, "fitted +- %.3g", se_n);
        P[np++] = (param_out){"A", A_out, "m2", "reference flow area of the fit"};
    } else {
        static char kf[32], kn[32], ka[32];
        snprintf(kf, sizeof kf, "f_%s", side);
        snprintf(kn, sizeof kn, "n_%s", side);
        snprintf(ka, sizeof ka, "A_%s", side);
        P[np] = (param_out){kf, f, "-", ""};
        snprintf(P[np++].note, sizeof P[0].note, "fitted +- %.3g", se_f);
        P[np] = (param_out){kn, n, "-", ""};
        snprintf(P[np++].note, sizeof P[0].note, "fitted +- %.3g", se_n);
        P[np++] = (param_out){ka, A_out, "m2", "flow area of the fit"};
        snprintf(key, sizeof key, "friction_%s", side);
        skeys[ns] = key;
        svals[ns++] = "power_law";
    }
    if (check_params(plugin, P, np, skeys, ns)) goto done;
    char comments[1024];
    snprintf(comments, sizeof comments,
             "edl-fit restriction %s: dp = f rho/2 v^n, v = W/(rho A), %d points\n"
             "f = %.6g +- %.3g, n = %.6g +- %.3g (correlation %.3f)\n"
             "residuals: RMS %.4g Pa (%.3g %%), max %.4g Pa (%.3g %%), R^2 = %.6f",
             data, m, f, se_f, n, se_n, corr, rms_pa, 100 * rms_rel, max_pa, 100 * max_rel, r2);
    if (write_params(out, comments, component, plugin, P, np, skeys, svals, ns)) goto done;
    say("parameters of %s (%s): %s\n", component, plugin, out);

    char tmp[4096];
    const char *pp = points_path(points, fig, tmp, sizeof tmp);
    rc = RC_OK;
    if (pp) {
        const char *names[] = {"W", "dp", "dp_fit", "rho", "v"};
        edl_csv_writer *w = edl_csv_writer_open(pp, 5, names, &tool_log);
        if (!w) { rc = RC_INPUT; goto done; }
        for (int i = 0; i < m; i++) {
            double row[5] = {fabs(W[i]), dpa[i], f * q[i] * pow(v[i], n), rho[i], v[i]};
            edl_csv_writer_row(w, row);
        }
        if (edl_csv_writer_close(w)) rc = RC_INPUT;
        if (fig && rc == RC_OK) {
            char title[256];
            snprintf(title, sizeof title, "%s: f = %.4g, n = %.4g, RMS %.2g %%", component, f, n,
                     100 * rms_rel);
            if (draw_figure("restriction", pp, NULL, fig, title)) rc = RC_FIT;
        }
        if (tmp[0]) unlink(tmp);
    }
done:
    free(q);
    free(lv);
    free(dpa);
    free(v);
    free(rho);
    free(Aa);
    edl_csv_free(c);
    return rc;
}

/* ======================================================================
 * regularised grid fit (surface 2-D, table 1-D)
 * ====================================================================== */

typedef struct {
    int nx, ny;           /* ny == 1: 1-D */
    const double *xg, *yg;
    int laplacian;        /* 0: gradient (second differences per direction) */
} grid;

static int grid_nodes(const grid *g) { return g->nx * g->ny; }

/* Cell index of v on axis a (n nodes): the interval [a[k], a[k+1]] holding
 * v (the last one for v == a[n-1]); -1 outside. */
static int cell_of(const double *a, int n, double v) {
    if (!(v >= a[0]) || !(v <= a[n - 1])) return -1;
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (a[mid] <= v) lo = mid;
        else hi = mid;
    }
    return lo;
}

/* Bilinear weights of (x, y) on the grid: up to 4 nodes. */
static int interp_weights(const grid *g, double x, double y, long node[4], double w[4]) {
    int ix = cell_of(g->xg, g->nx, x);
    if (ix < 0) return 0;
    double tx = (x - g->xg[ix]) / (g->xg[ix + 1] - g->xg[ix]);
    if (g->ny == 1) {
        node[0] = ix;
        w[0] = 1 - tx;
        node[1] = ix + 1;
        w[1] = tx;
        return 2;
    }
    int iy = cell_of(g->yg, g->ny, y);
    if (iy < 0) return 0;
    double ty = (y - g->yg[iy]) / (g->yg[iy + 1] - g->yg[iy]);
    int ny = g->ny;
    node[0] = (long)ix * ny + iy;
    w[0] = (1 - tx) * (1 - ty);
    node[1] = (long)(ix + 1) * ny + iy;
    w[1] = tx * (1 - ty);
    node[2] = (long)ix * ny + iy + 1;
    w[2] = (1 - tx) * ty;
    node[3] = (long)(ix + 1) * ny + iy + 1;
    w[3] = tx * ty;
    return 4;
}

static double grid_eval(const grid *g, const double *z, double x, double y) {
    long node[4];
    double w[4];
    int k = interp_weights(g, x, y, node, w);
    double s = 0;
    for (int i = 0; i < k; i++) s += w[i] * z[node[i]];
    return k ? s : NAN;
}

/* Second-difference coefficients at interior node i of axis a, spacing
 * normalised by the mean spacing (gridfit's scaling). */
static void d2_coef(const double *a, int n, int i, double c[3]) {
    double hs = (a[n - 1] - a[0]) / (n - 1);
    double h1 = (a[i] - a[i - 1]) / hs, h2 = (a[i + 1] - a[i]) / hs;
    c[0] = 2.0 / (h1 * (h1 + h2));
    c[1] = -2.0 / (h1 * h2);
    c[2] = 2.0 / (h2 * (h1 + h2));
}

/* The regulariser R as (row, col, value) triplets into a scratch lsq
 * (rows from 0); returns its 1-norm (max column sum of |R|). */
static double build_reg(const grid *g, lsq *R) {
    int nx = g->nx, ny = g->ny;
    lsq_clear(R);
    R->n = grid_nodes(g);
    double c[3];
    if (g->laplacian && ny > 1) {
        for (int i = 1; i < nx - 1; i++)
            for (int j = 1; j < ny - 1; j++) {
                long r = lsq_row(R, 0), k = (long)i * ny + j;
                double cx[3], cy[3];
                d2_coef(g->xg, nx, i, cx);
                d2_coef(g->yg, ny, j, cy);
                lsq_add(R, r, k - ny, cx[0]);
                lsq_add(R, r, k + ny, cx[2]);
                lsq_add(R, r, k - 1, cy[0]);
                lsq_add(R, r, k + 1, cy[2]);
                lsq_add(R, r, k, cx[1] + cy[1]);
            }
        /* boundary lines: second differences along them, so that edge and
         * corner nodes are regularised too (else a corner without data
         * would leave the system singular) */
        for (int i = 1; i < nx - 1; i++) {
            d2_coef(g->xg, nx, i, c);
            for (int j = 0; j < ny; j += ny - 1) {
                long r = lsq_row(R, 0), k = (long)i * ny + j;
                lsq_add(R, r, k - ny, c[0]);
                lsq_add(R, r, k, c[1]);
                lsq_add(R, r, k + ny, c[2]);
            }
        }
        for (int j = 1; j < ny - 1; j++) {
            d2_coef(g->yg, ny, j, c);
            for (int i = 0; i < nx; i += nx - 1) {
                long r = lsq_row(R, 0), k = (long)i * ny + j;
                lsq_add(R, r, k - 1, c[0]);
                lsq_add(R, r, k, c[1]);
                lsq_add(R, r, k + 1, c[2]);
            }
        }
    } else {
        for (int i = 1; i < nx - 1; i++) {
            d2_coef(g->xg, nx, i, c);
            for (int j = 0; j < ny; j++) {
                long r = lsq_row(R, 0), k = (long)i * ny + j;
                lsq_add(R, r, k - ny, c[0]);
                lsq_add(R, r, k, c[1]);
                lsq_add(R, r, k + ny, c[2]);
            }
        }
        for (int j = 1; j < ny - 1; j++) {
            d2_coef(g->yg, ny, j, c);
            for (int i = 0; i < nx; i++) {
                long r = lsq_row(R, 0), k = (long)i * ny + j;
                lsq_add(R, r, k - 1, c[0]);
                lsq_add(R, r, k, c[1]);
                lsq_add(R, r, k + 1, c[2]);
            }
        }
    }
    int n = grid_nodes(g);
    double *cs = xcalloc((size_t)n, sizeof *cs), mx = 0;
    for (long e = 0; e < R->nnz; e++) cs[R->j[e]] += fabs(R->x[e]);
    for (int k = 0; k < n; k++) if (cs[k] > mx) mx = cs[k];
    free(cs);
    return mx;
}

/* Fit z on the grid from the points with use[i] != 0 (all if use NULL)
 * with smoothness s (relative to norm1(A)/norm1(R) as in gridfit). */
static int grid_solve(solver *sv, const grid *g, const lsq *Rg, double Rnorm, int np,
                      const double *x, const double *y, const double *z, const unsigned char *use,
                      double s, double *zg, lsq *M) {
    int n = grid_nodes(g);
    lsq_clear(M);
    M->n = n;
    double *cs = xcalloc((size_t)n, sizeof *cs);
    for (int i = 0; i < np; i++) {
        if (use && !use[i]) continue;
        long node[4];
        double w[4];
        int k = interp_weights(g, x[i], y ? y[i] : 0, node, w);
        if (!k) continue;
        long r = lsq_row(M, z[i]);
        for (int q = 0; q < k; q++) {
            lsq_add(M, r, node[q], w[q]);
            cs[node[q]] += fabs(w[q]);
        }
    }
    double An = 0;
    for (int k = 0; k < n; k++) if (cs[k] > An) An = cs[k];
    free(cs);
    double lam = Rnorm > 0 ? s * An / Rnorm : 0;
    long r0 = M->m;
    for (long r = 0; r < Rg->m; r++) lsq_row(M, 0);
    for (long e = 0; e < Rg->nnz; e++) lsq_add(M, r0 + Rg->i[e], Rg->j[e], lam * Rg->x[e]);
    return lsq_solve(sv, M, zg, NULL);
}

/* Data support check (rules in the file header).  0 ok, -1 refused. */
static int check_support(const grid *g, int np, const double *x, const double *y,
                         const char *xname, const char *yname, int max_gap) {
    int cx = g->nx - 1, cy = g->ny > 1 ? g->ny - 1 : 1;
    unsigned char *has = xcalloc((size_t)cx * cy, 1);
    for (int i = 0; i < np; i++) {
        int ix = cell_of(g->xg, g->nx, x[i]);
        if (ix < 0) continue;
        int iy = 0;
        if (g->ny > 1 && (iy = cell_of(g->yg, g->ny, y[i])) < 0) continue;
        /* a point on a grid line supports the cells on both sides */
        int ix0 = ix, ix1 = ix, iy0 = iy, iy1 = iy;
        if (x[i] == g->xg[ix] && ix > 0) ix0 = ix - 1;
        if (x[i] == g->xg[ix + 1] && ix + 1 < cx) ix1 = ix + 1;
        if (g->ny > 1) {
            if (y[i] == g->yg[iy] && iy > 0) iy0 = iy - 1;
            if (y[i] == g->yg[iy + 1] && iy + 1 < cy) iy1 = iy + 1;
        }
        for (int a = ix0; a <= ix1; a++)
            for (int b = iy0; b <= iy1; b++) has[a * cy + b] = 1;
    }
    int rc = 0;
    /* rule 1: the outermost intervals of each axis hold data */
    for (int axis = 0; axis < (g->ny > 1 ? 2 : 1) && !rc; axis++) {
        int nc = axis ? cy : cx;
        const double *a = axis ? g->yg : g->xg;
        const char *name = axis ? yname : xname;
        unsigned char *strip = xcalloc((size_t)nc, 1);
        for (int p = 0; p < cx; p++)
            for (int q = 0; q < cy; q++)
                if (has[p * cy + q]) strip[axis ? q : p] = 1;
        int first = -1, last = -1;
        for (int k = 0; k < nc; k++)
            if (strip[k]) { if (first < 0) first = k; last = k; }
        if (first < 0) {
            tool_fail(PROG, "no data inside the grid (%s in [%g, %g])", name, a[0], a[nc]);
            rc = -1;
        } else if (first > 0) {
            tool_fail(PROG, "no data support for %s in [%g, %g]: the grid reaches beyond the data "
                      "(first data interval starts at %s = %g); shrink the grid",
                      name, a[0], a[first], name, a[first]);
            rc = -1;
        } else if (last < nc - 1) {
            tool_fail(PROG, "no data support for %s in [%g, %g]: the grid reaches beyond the data "
                      "(last data interval ends at %s = %g); shrink the grid",
                      name, a[last + 1], a[nc], name, a[last + 1]);
            rc = -1;
        }
        free(strip);
    }
    /* rule 2: every cell within max_gap cells of a cell with data */
    if (!rc) {
        int bx0 = cx, bx1 = -1, by0 = cy, by1 = -1, count = 0;
        for (int p = 0; p < cx; p++)
            for (int q = 0; q < cy; q++) {
                int near = 0;
                for (int a = p - max_gap; a <= p + max_gap && !near; a++) {
                    if (a < 0 || a >= cx) continue;
                    for (int b = q - max_gap; b <= q + max_gap; b++) {
                        if (b < 0 || b >= cy) continue;
                        if (has[a * cy + b]) { near = 1; break; }
                    }
                }
                if (near) continue;
                count++;
                if (p < bx0) bx0 = p;
                if (p > bx1) bx1 = p;
                if (q < by0) by0 = q;
                if (q > by1) by1 = q;
            }
        if (count) {
            if (g->ny > 1)
                tool_fail(PROG, "no data support for %s in [%g, %g], %s in [%g, %g]: %d grid cell%s "
                          "there lie more than %d cells from any data point (--max-gap)",
                          xname, g->xg[bx0], g->xg[bx1 + 1], yname, g->yg[by0], g->yg[by1 + 1],
                          count, count == 1 ? "" : "s", max_gap);
            else
                tool_fail(PROG, "no data support for %s in [%g, %g]: %d grid interval%s there lie "
                          "more than %d intervals from any data point (--max-gap)",
                          xname, g->xg[bx0], g->xg[bx1 + 1], count, count == 1 ? "" : "s", max_gap);
            rc = -1;
        }
    }
    free(has);
    return rc;
}

/* Deterministic shuffle (xorshift64*) for the folds. */
static uint64_t rng_next(uint64_t *s) {
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 2685821657736338717ULL;
}

typedef struct {
    const char *data, *out, *xcol, *ycol, *zcol, *xgrid_s, *ygrid_s, *points, *fig;
    double smooth; /* < 0: cross-validation */
    int laplacian, folds, max_gap, extrap_linear;
    unsigned long seed;
} gridfit_opts;

static void usage_surface(void) {
    fprintf(stderr,
            "usage: edl-fit surface DATA.csv --x COL --y COL --z COL --xgrid G --ygrid G --out MAP.csv\n"
            "         [--smoothness L] [--regularizer gradient|laplacian] [--folds K] [--seed S]\n"
            "         [--max-gap N] [--extrapolation clamp|linear] [--points P.csv] [--figure F.png] [--quiet]\n"
            "  G: a:b:n (n points from a to b) or a comma list.  Without --smoothness, L is chosen by\n"
            "  K-fold cross-validation (default 5) over 1e-3..1e3.  A grid region without data is\n"
            "  refused: the outermost intervals of each axis must hold data, and every cell must lie\n"
            "  within N cells (default 3) of a cell with data.\n");
}
static void usage_table(void) {
    fprintf(stderr,
            "usage: edl-fit table DATA.csv --x COL --y COL --grid G --out T.csv\n"
            "         [--smoothness L] [--folds K] [--seed S] [--max-gap N] [--extrapolation clamp|linear]\n"
            "         [--points P.csv] [--figure F.png] [--quiet]\n"
            "  fits y(x) on the grid G (a:b:n or a comma list) by regularised least squares; L by\n"
            "  K-fold cross-validation unless given.\n");
}

static int write_map(const char *path, const grid *g, const double *z, const char *xname,
                     const char *yname, const char *zname, const char *comments, int linear) {
    FILE *f = fopen(path, "w");
    if (!f) {
        tool_fail(PROG, "cannot write %s: %s", path, strerror(errno));
        return -1;
    }
    const char *c = comments;
    while (c && *c) {
        const char *e = strchr(c, '\n');
        size_t len = e ? (size_t)(e - c) : strlen(c);
        fprintf(f, "# %.*s\n", (int)len, c);
        c = e ? e + 1 : c + len;
    }
    fprintf(f, "# extrapolation: %s\n", linear ? "linear" : "clamp");
    if (g->ny == 1) {
        fprintf(f, "%s,%s\n", xname, zname);
        for (int i = 0; i < g->nx; i++) fprintf(f, "%.10g,%.10g\n", g->xg[i], z[i]);
    } else {
        fprintf(f, "%s\\%s", xname, yname);
        for (int j = 0; j < g->ny; j++) fprintf(f, ",%.10g", g->yg[j]);
        fputc('\n', f);
        for (int i = 0; i < g->nx; i++) {
            fprintf(f, "%.10g", g->xg[i]);
            for (int j = 0; j < g->ny; j++) fprintf(f, ",%.10g", z[(long)i * g->ny + j]);
            fputc('\n', f);
        }
    }
    if (fclose(f) != 0) {
        tool_fail(PROG, "cannot write %s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

static int run_gridfit(const gridfit_opts *o, int two_d) {
    edl_csv *c = edl_csv_load(o->data, &tool_log);
    if (!c) return RC_INPUT;
    int rc = RC_INPUT;
    double *xg = NULL, *yg = NULL, *zg = NULL, *px = NULL, *py = NULL, *pz = NULL;
    unsigned char *use = NULL;
    int *fold = NULL;
    lsq Rg, M;
    lsq_init(&Rg, 0);
    lsq_init(&M, 0);
    solver sv;
    solver_start(&sv);
    int nx = 0, ny = 1;
    const char *zname = two_d ? o->zcol : o->ycol;
    const double *X = need_col(c, o->xcol, two_d ? "the surface's x axis (--x)" : "the table's x axis (--x)");
    const double *Y = X && two_d ? need_col(c, o->ycol, "the surface's y axis (--y)") : NULL;
    const double *Z = X && (Y || !two_d) ? need_col(c, zname, two_d ? "the surface values (--z)" : "the table values (--y)") : NULL;
    if (!Z) goto done;
    if (parse_grid(two_d ? "--xgrid" : "--grid", o->xgrid_s, &xg, &nx)) { rc = RC_USAGE; goto done; }
    if (two_d && parse_grid("--ygrid", o->ygrid_s, &yg, &ny)) { rc = RC_USAGE; goto done; }
    grid g = {nx, ny, xg, yg, o->laplacian};
    int m = edl_csv_nrows(c), n = grid_nodes(&g);
    /* points inside the grid */
    px = xmalloc((size_t)m * sizeof *px);
    py = xmalloc((size_t)m * sizeof *py);
    pz = xmalloc((size_t)m * sizeof *pz);
    int np = 0, outside = 0, first_out = 0;
    for (int i = 0; i < m; i++) {
        int in = cell_of(xg, nx, X[i]) >= 0 && (!two_d || cell_of(yg, ny, Y[i]) >= 0);
        if (!in) {
            if (!outside++) first_out = edl_csv_line(c, i);
            continue;
        }
        px[np] = X[i];
        py[np] = two_d ? Y[i] : 0;
        pz[np] = Z[i];
        np++;
    }
    if (outside)
        warn("%d of %d points lie outside the grid and are not used (the first at %s:%d)", outside, m,
             o->data, first_out);
    if (np < 3) {
        tool_fail(PROG, "%s: %d point%s inside the grid: need at least 3", o->data, np, np == 1 ? "" : "s");
        goto done;
    }
    if (check_support(&g, np, px, py, o->xcol, two_d ? o->ycol : NULL, o->max_gap)) goto done;

    double Rnorm = build_reg(&g, &Rg);
    zg = xmalloc((size_t)n * sizeof *zg);
    double smooth = o->smooth, cv_rms = NAN, t_cv = 0;
    long cv_solves = 0;
    if (smooth < 0) {
        int K = o->folds;
        if (np < 2 * K) {
            tool_fail(PROG, "%s: %d points are too few for %d-fold cross-validation: give --smoothness "
                      "or --folds", o->data, np, K);
            goto done;
        }
        double t0 = now_s();
        fold = xmalloc((size_t)np * sizeof *fold);
        use = xmalloc((size_t)np);
        int *perm = xmalloc((size_t)np * sizeof *perm);
        for (int i = 0; i < np; i++) perm[i] = i;
        uint64_t st = 0x9E3779B97F4A7C15ULL ^ (uint64_t)o->seed;
        if (!st) st = 1;
        for (int i = np - 1; i > 0; i--) {
            int j = (int)(rng_next(&st) % (uint64_t)(i + 1));
            int t = perm[i]; perm[i] = perm[j]; perm[j] = t;
        }
        for (int i = 0; i < np; i++) fold[perm[i]] = i % K;
        free(perm);
        const int NC = 25; /* 1e-3 .. 1e3, 4 per decade */
        double best = INFINITY, best_s = 1;
        int best_k = -1;
        if (!quiet) say("cross-validation (%d-fold, %d points):\n  smoothness   CV RMS\n", K, np);
        for (int k = 0; k < NC; k++) {
            double s = pow(10.0, -3.0 + 6.0 * k / (NC - 1));
            double sse = 0;
            int cnt = 0, bad = 0;
            for (int f = 0; f < K && !bad; f++) {
                for (int i = 0; i < np; i++) use[i] = fold[i] != f;
                if (grid_solve(&sv, &g, &Rg, Rnorm, np, px, two_d ? py : NULL, pz, use, s, zg, &M)) {
                    bad = 1;
                    break;
                }
                for (int i = 0; i < np; i++) {
                    if (use[i]) continue;
                    double r = grid_eval(&g, zg, px[i], py[i]) - pz[i];
                    sse += r * r;
                    cnt++;
                }
            }
            if (bad) continue;
            double e = sqrt(sse / cnt);
            say("  %10.4g   %.6g\n", s, e);
            if (e < best) { best = e; best_s = s; best_k = k; }
        }
        if (best_k < 0) {
            tool_fail(PROG, "%s: the least-squares solve failed for every smoothness candidate", o->data);
            rc = RC_FIT;
            goto done;
        }
        if (best_k == 0 || best_k == NC - 1)
            warn("chosen smoothness %g lies at the end of the candidates (1e-3..1e3): consider giving "
                 "--smoothness", best_s);
        smooth = best_s;
        cv_rms = best;
        t_cv = now_s() - t0;
        cv_solves = sv.nsolves;
    }
    double t0 = now_s(), tsv0 = sv.t_solve;
    if (grid_solve(&sv, &g, &Rg, Rnorm, np, px, two_d ? py : NULL, pz, NULL, smooth, zg, &M)) {
        tool_fail(PROG, "%s: the sparse least-squares solve (SPQR) failed", o->data);
        rc = RC_FIT;
        goto done;
    }
    double t_fit = now_s() - t0, t_spqr = sv.t_solve - tsv0;
    long rows = M.m, nnz = M.nnz;
    double sse = 0, maxr = 0, mean = 0, sst = 0;
    for (int i = 0; i < np; i++) mean += pz[i];
    mean /= np;
    for (int i = 0; i < np; i++) {
        double r = grid_eval(&g, zg, px[i], py[i]) - pz[i];
        sse += r * r;
        if (fabs(r) > maxr) maxr = fabs(r);
        sst += (pz[i] - mean) * (pz[i] - mean);
    }
    double rms = sqrt(sse / np), r2 = sst > 0 ? 1 - sse / sst : 1.0;
    if (two_d)
        say("edl-fit surface %s: %s(%s, %s) on a %d x %d grid from %d points\n", o->data, o->zcol,
            o->xcol, o->ycol, nx, ny, np);
    else
        say("edl-fit table %s: %s(%s) on %d grid points from %d points\n", o->data, o->ycol, o->xcol,
            nx, np);
    say("  regulariser: %s; smoothness %.4g%s", two_d && o->laplacian ? "laplacian" : "second differences",
        smooth, o->smooth < 0 ? " (cross-validated)" : " (given)");
    if (o->smooth < 0) say(", CV RMS %.6g in %.3f s (%ld solves)", cv_rms, t_cv, cv_solves);
    say("\n");
    say("  sparse system %ld x %d, %ld non-zeros, SPQR solve %.2f ms (%.2f ms in all)\n", rows, n, nnz,
        1e3 * t_spqr, 1e3 * t_fit);
    say("  residuals: RMS %.6g, max %.6g, R^2 = %.6f\n", rms, maxr, r2);

    char comments[1024];
    snprintf(comments, sizeof comments,
             "edl-fit %s %s: %s(%s%s%s), %d points, regularised least squares (%s, smoothness %.4g%s)\n"
             "residuals: RMS %.6g, max %.6g, R^2 = %.6f",
             two_d ? "surface" : "table", o->data, zname, o->xcol, two_d ? ", " : "",
             two_d ? o->ycol : "", np, two_d && o->laplacian ? "laplacian" : "second differences",
             smooth, o->smooth < 0 ? ", cross-validated" : "", rms, maxr, r2);
    if (write_map(o->out, &g, zg, o->xcol, two_d ? o->ycol : NULL, zname, comments, o->extrap_linear))
        goto done;
    edl_table *t = edl_table_load(o->out, &tool_log); /* check it loads as the plugins load it */
    if (!t) {
        tool_fail(PROG, "%s: written map does not load back as a table", o->out);
        rc = RC_FIT;
        goto done;
    }
    edl_table_free(t);
    say("%s: %s\n", two_d ? "map" : "table", o->out);
    rc = RC_OK;

    char tmp[4096];
    const char *pp = points_path(o->points, o->fig, tmp, sizeof tmp);
    if (pp) {
        const char *n2[] = {o->xcol, o->ycol, o->zcol, "fit"};
        const char *n1[] = {o->xcol, o->ycol, "fit"};
        char fitname[256];
        snprintf(fitname, sizeof fitname, "%s_fit", zname);
        n2[3] = fitname;
        n1[2] = fitname;
        edl_csv_writer *w = edl_csv_writer_open(pp, two_d ? 4 : 3, two_d ? n2 : n1, &tool_log);
        if (!w) { rc = RC_INPUT; goto done; }
        for (int i = 0; i < np; i++) {
            double fit = grid_eval(&g, zg, px[i], py[i]);
            double r2d[4] = {px[i], py[i], pz[i], fit}, r1d[3] = {px[i], pz[i], fit};
            edl_csv_writer_row(w, two_d ? r2d : r1d);
        }
        if (edl_csv_writer_close(w)) rc = RC_INPUT;
        if (o->fig && rc == RC_OK) {
            char title[256];
            snprintf(title, sizeof title, "%s: smoothness %.3g, RMS %.3g", zname, smooth, rms);
            if (draw_figure(two_d ? "surface" : "table", pp, o->out, o->fig, title)) rc = RC_FIT;
        }
        if (tmp[0]) unlink(tmp);
    }
done:
    lsq_free(&Rg);
    lsq_free(&M);
    solver_finish(&sv);
    free(xg);
    free(yg);
    free(zg);
    free(px);
    free(py);
    free(pz);
    free(use);
    free(fold);
    edl_csv_free(c);
    return rc;
}

static int cmd_gridfit(int argc, char **argv, int two_d) {
    gridfit_opts o = {0};
    o.smooth = -1;
    o.folds = 5;
    o.max_gap = 3;
    o.seed = 1;
    void (*usage)(void) = two_d ? usage_surface : usage_table;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) { usage(); return RC_OK; }
        else if (!strcmp(a, "--quiet")) quiet = 1;
        else if (a[0] != '-' && !o.data) o.data = a;
        else if (!has) { tool_fail(PROG, "%s needs a value", a); usage(); return RC_USAGE; }
        else if (!strcmp(a, "--out")) o.out = argv[++i];
        else if (!strcmp(a, "--x")) o.xcol = argv[++i];
        else if (!strcmp(a, "--y")) o.ycol = argv[++i];
        else if (two_d && !strcmp(a, "--z")) o.zcol = argv[++i];
        else if (two_d && !strcmp(a, "--xgrid")) o.xgrid_s = argv[++i];
        else if (two_d && !strcmp(a, "--ygrid")) o.ygrid_s = argv[++i];
        else if (!two_d && !strcmp(a, "--grid")) o.xgrid_s = argv[++i];
        else if (!strcmp(a, "--points")) o.points = argv[++i];
        else if (!strcmp(a, "--figure")) o.fig = argv[++i];
        else if (!strcmp(a, "--smoothness")) {
            if (parse_num(a, argv[++i], &o.smooth)) return RC_USAGE;
            if (!(o.smooth > 0)) { tool_fail(PROG, "--smoothness must be > 0"); return RC_USAGE; }
        } else if (!strcmp(a, "--folds")) {
            if (parse_int(a, argv[++i], &o.folds)) return RC_USAGE;
            if (o.folds < 2) { tool_fail(PROG, "--folds must be >= 2"); return RC_USAGE; }
        } else if (!strcmp(a, "--seed")) {
            int s;
            if (parse_int(a, argv[++i], &s)) return RC_USAGE;
            o.seed = (unsigned long)s;
        } else if (!strcmp(a, "--max-gap")) {
            if (parse_int(a, argv[++i], &o.max_gap)) return RC_USAGE;
            if (o.max_gap < 0) { tool_fail(PROG, "--max-gap must be >= 0"); return RC_USAGE; }
        } else if (two_d && !strcmp(a, "--regularizer")) {
            const char *r = argv[++i];
            if (!strcmp(r, "laplacian")) o.laplacian = 1;
            else if (!strcmp(r, "gradient")) o.laplacian = 0;
            else { tool_fail(PROG, "--regularizer '%s': expected gradient or laplacian", r); return RC_USAGE; }
        } else if (!strcmp(a, "--extrapolation")) {
            const char *r = argv[++i];
            if (!strcmp(r, "linear")) o.extrap_linear = 1;
            else if (!strcmp(r, "clamp")) o.extrap_linear = 0;
            else { tool_fail(PROG, "--extrapolation '%s': expected clamp or linear", r); return RC_USAGE; }
        } else { tool_fail(PROG, "%s: unknown argument '%s'", two_d ? "surface" : "table", a); usage(); return RC_USAGE; }
    }
    if (!o.data || !o.out || !o.xcol || !o.ycol || !o.xgrid_s || (two_d && (!o.zcol || !o.ygrid_s))) {
        usage();
        return RC_USAGE;
    }
    return run_gridfit(&o, two_d);
}

/* ======================================================================
 * emissions: y = phi' theta, 19 regressors
 * ====================================================================== */

#define EM_NSIG 6
#define EM_NREG (1 + 3 * EM_NSIG)

static void usage_emissions(void) {
    fprintf(stderr,
            "usage: edl-fit emissions DATA.csv --out THETA.csv|THETA.yaml\n"
            "         [--time COL] [--u-delta COL] [--phi-inj COL] [--theta-needle COL] [--x-co2 COL]\n"
            "         [--lambda-inv COL | --lambda COL] [--n-e COL] [--nox COL] [--soot COL]\n"
            "         [--calib S] [--component NAME] [--plugin ID] [--points P.csv] [--figure F.png] [--quiet]\n"
            "  least squares of y = phi' theta, phi = [1, s, s^2, s^3 for s in u_delta, phi_inj,\n"
            "  theta_needle, x_CO2_im, lambda_inv, n_e] (19 terms) for NOx [ppm] (column NOx_ppm) and\n"
            "  soot [mg/m3] (soot_mg_m3); calibration on the first S seconds (600), validation on the\n"
            "  rest; writes theta_NOx_0..18 / theta_soot_0..18 of edl.emission.regression.\n");
}

typedef struct {
    double r2, nrmse, rmse;
    int n;
} fit_stats;

/* R^2 and NRMSE (RMSE / (max - min) of the measured values) on rows [a, b). */
static fit_stats window_stats(const double *y, const double *yh, int a, int b) {
    fit_stats s = {NAN, NAN, NAN, b - a};
    if (b <= a) return s;
    double mean = 0, lo = INFINITY, hi = -INFINITY, sse = 0, sst = 0;
    for (int i = a; i < b; i++) {
        mean += y[i];
        if (y[i] < lo) lo = y[i];
        if (y[i] > hi) hi = y[i];
    }
    mean /= (b - a);
    for (int i = a; i < b; i++) {
        sse += (y[i] - yh[i]) * (y[i] - yh[i]);
        sst += (y[i] - mean) * (y[i] - mean);
    }
    s.rmse = sqrt(sse / (b - a));
    s.r2 = sst > 0 ? 1 - sse / sst : NAN;
    s.nrmse = hi > lo ? s.rmse / (hi - lo) : NAN;
    return s;
}

static int cmd_emissions(int argc, char **argv) {
    const char *data = NULL, *out = NULL, *c_time = "time", *component = "emission",
               *plugin = "edl.emission.regression", *points = NULL, *fig = NULL, *c_lambda = NULL;
    const char *sig_col[EM_NSIG] = {"u_delta", "phi_inj", "theta_needle", "x_CO2_im", "lambda_inv", "n_e"};
    static const char *const sig_name[EM_NSIG] = {"u_delta", "phi_inj", "theta_needle", "x_CO2_im",
                                                  "lambda_inv", "n_e"};
    static const char *const sig_opt[EM_NSIG] = {"--u-delta", "--phi-inj", "--theta-needle", "--x-co2",
                                                 "--lambda-inv", "--n-e"};
    const char *y_col[2] = {NULL, NULL};
    static const char *const y_default[2] = {"NOx_ppm", "soot_mg_m3"};
    static const char *const y_tag[2] = {"NOx", "soot"};
    double calib = 600;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc, hit = 0;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) { usage_emissions(); return RC_OK; }
        else if (!strcmp(a, "--quiet")) { quiet = 1; continue; }
        else if (a[0] != '-' && !data) { data = a; continue; }
        else if (!has) { tool_fail(PROG, "%s needs a value", a); usage_emissions(); return RC_USAGE; }
        for (int k = 0; k < EM_NSIG; k++)
            if (!strcmp(a, sig_opt[k])) { sig_col[k] = argv[++i]; hit = 1; }
        if (hit) continue;
        if (!strcmp(a, "--out")) out = argv[++i];
        else if (!strcmp(a, "--time")) c_time = argv[++i];
        else if (!strcmp(a, "--lambda")) c_lambda = argv[++i];
        else if (!strcmp(a, "--nox")) y_col[0] = argv[++i];
        else if (!strcmp(a, "--soot")) y_col[1] = argv[++i];
        else if (!strcmp(a, "--component")) component = argv[++i];
        else if (!strcmp(a, "--plugin")) plugin = argv[++i];
        else if (!strcmp(a, "--points")) points = argv[++i];
        else if (!strcmp(a, "--figure")) fig = argv[++i];
        else if (!strcmp(a, "--calib")) {
            if (parse_num(a, argv[++i], &calib)) return RC_USAGE;
            if (!(calib > 0)) { tool_fail(PROG, "--calib must be > 0 [s]"); return RC_USAGE; }
        } else { tool_fail(PROG, "emissions: unknown argument '%s'", a); usage_emissions(); return RC_USAGE; }
    }
    if (!data || !out) { usage_emissions(); return RC_USAGE; }

    edl_csv *c = edl_csv_load(data, &tool_log);
    if (!c) return RC_INPUT;
    int rc = RC_INPUT, m = edl_csv_nrows(c);
    double *phi = NULL, *yh = NULL, *scale = NULL, theta[2][EM_NREG];
    const double *Y[2] = {NULL, NULL};
    lsq S;
    lsq_init(&S, EM_NREG);
    solver sv;
    solver_start(&sv);
    int ti = edl_csv_require(c, c_time, "the calibration and validation windows", &tool_log);
    if (ti < 0 || edl_csv_check_increasing(c, ti, &tool_log)) goto done;
    const double *tcol = edl_csv_col(c, ti);
    const double *sig[EM_NSIG];
    int lambda_recip = 0;
    for (int k = 0; k < EM_NSIG; k++) {
        char why[96];
        const char *col = sig_col[k];
        if (k == 4 && c_lambda) { col = c_lambda; lambda_recip = 1; }
        snprintf(why, sizeof why, "the regressor %s (%s)", sig_name[k], k == 4 && c_lambda ? "--lambda" : sig_opt[k]);
        if (!(sig[k] = need_col(c, col, why))) goto done;
        if (k == 4) sig_col[k] = col;
    }
    int nfit = 0;
    for (int o = 0; o < 2; o++) {
        if (y_col[o]) {
            if (!(Y[o] = need_col(c, y_col[o], o ? "the soot output (--soot)" : "the NOx output (--nox)")))
                goto done;
        } else if (edl_csv_find(c, y_default[o]) >= 0) {
            y_col[o] = y_default[o];
            Y[o] = edl_csv_col(c, edl_csv_find(c, y_default[o]));
        }
        if (Y[o]) nfit++;
    }
    if (!nfit) {
        tool_fail(PROG, "%s: missing column 'NOx_ppm' and 'soot_mg_m3' (the measured emissions; "
                  "--nox COL, --soot COL)", data);
        goto done;
    }
    double t_end_cal = tcol[0] + calib;
    int mc = 0;
    while (mc < m && tcol[mc] < t_end_cal) mc++;
    if (mc <= EM_NREG) {
        tool_fail(PROG, "%s: %d point%s in the calibration window (first %g s) for %d parameters: "
                  "need more", data, mc, mc == 1 ? "" : "s", calib, EM_NREG);
        goto done;
    }
    /* regressor matrix (all rows), column-scaled for the solve */
    phi = xmalloc((size_t)m * EM_NREG * sizeof *phi);
    for (int i = 0; i < m; i++) {
        double *p = phi + (size_t)i * EM_NREG;
        p[0] = 1;
        for (int k = 0; k < EM_NSIG; k++) {
            double s = sig[k][i];
            if (k == 4 && lambda_recip) {
                if (!(s > 0)) {
                    tool_fail(PROG, "%s:%d: lambda = %g: must be > 0", data, edl_csv_line(c, i), s);
                    goto done;
                }
                s = 1.0 / s;
            }
            p[1 + 3 * k] = s;
            p[2 + 3 * k] = s * s;
            p[3 + 3 * k] = s * s * s;
        }
    }
    scale = xmalloc(EM_NREG * sizeof *scale);
    for (int j = 0; j < EM_NREG; j++) {
        double mx = 0;
        for (int i = 0; i < mc; i++) if (fabs(phi[(size_t)i * EM_NREG + j]) > mx) mx = fabs(phi[(size_t)i * EM_NREG + j]);
        scale[j] = mx > 0 ? mx : 1;
    }
    yh = xmalloc((size_t)2 * m * sizeof *yh);
    fit_stats st[2][2];
    say("edl-fit emissions %s: y = phi' theta (19 regressors), calibration t in [%g, %g) s (%d points), "
        "validation after (%d points)\n", data, tcol[0], t_end_cal, mc, m - mc);
    for (int o = 0; o < 2; o++) {
        for (int j = 0; j < EM_NREG; j++) theta[o][j] = 0;
        if (!Y[o]) continue;
        lsq_clear(&S);
        for (int i = 0; i < mc; i++) {
            long r = lsq_row(&S, Y[o][i]);
            for (int j = 0; j < EM_NREG; j++) lsq_add(&S, r, j, phi[(size_t)i * EM_NREG + j] / scale[j]);
        }
        double th[EM_NREG];
        long rank = 0;
        double t0 = now_s();
        if (lsq_solve(&sv, &S, th, &rank)) {
            tool_fail(PROG, "%s: the least-squares solve (SPQR) for %s failed", data, y_col[o]);
            rc = RC_FIT;
            goto done;
        }
        double dt = now_s() - t0;
        if (rank < EM_NREG) {
            /* name the signals that do not vary on the calibration window */
            char which[256] = "";
            for (int k = 0; k < EM_NSIG; k++) {
                double lo = INFINITY, hi = -INFINITY;
                for (int i = 0; i < mc; i++) {
                    double s = phi[(size_t)i * EM_NREG + 1 + 3 * k];
                    if (s < lo) lo = s;
                    if (s > hi) hi = s;
                }
                if (!(hi - lo > 1e-9 * (fabs(hi) + fabs(lo) + 1e-300))) {
                    size_t l = strlen(which);
                    snprintf(which + l, sizeof which - l, "%s%s", l ? ", " : "", sig_col[k]);
                }
            }
            tool_fail(PROG, "%s: the 19 regressors are linearly dependent on the calibration window "
                      "(rank %ld)%s%s: theta is not determined", data, rank,
                      which[0] ? "; constant: " : "", which);
            rc = RC_INPUT;
            goto done;
        }
        for (int j = 0; j < EM_NREG; j++) theta[o][j] = th[j] / scale[j];
        double *yo = yh + (size_t)o * m;
        for (int i = 0; i < m; i++) {
            double s = 0;
            for (int j = 0; j < EM_NREG; j++) s += phi[(size_t)i * EM_NREG + j] * theta[o][j];
            yo[i] = s;
        }
        st[o][0] = window_stats(Y[o], yo, 0, mc);
        st[o][1] = window_stats(Y[o], yo, mc, m);
        say("  %s (%s): SPQR %.2f ms\n", y_tag[o], y_col[o], 1e3 * dt);
        say("    calibration: R^2 = %.5f, NRMSE = %.4f (RMSE %.5g), %d points\n", st[o][0].r2,
            st[o][0].nrmse, st[o][0].rmse, st[o][0].n);
        if (m > mc)
            say("    validation:  R^2 = %.5f, NRMSE = %.4f (RMSE %.5g), %d points\n", st[o][1].r2,
                st[o][1].nrmse, st[o][1].rmse, st[o][1].n);
    }
    if (m == mc) warn("no data after the calibration window (first %g s): nothing validated", calib);

    /* parameters */
    param_out P[2 * EM_NREG];
    int np = 0;
    static char names[2 * EM_NREG][32];
    memset(P, 0, sizeof P);
    for (int o = 0; o < 2; o++) {
        if (!Y[o]) continue;
        for (int j = 0; j < EM_NREG; j++) {
            snprintf(names[o * EM_NREG + j], sizeof names[0], "theta_%s_%d", y_tag[o], j);
            P[np].name = names[o * EM_NREG + j];
            P[np].value = theta[o][j];
            if (j == 0) snprintf(P[np].note, sizeof P[0].note, "constant");
            else snprintf(P[np].note, sizeof P[0].note, "%s^%d", sig_name[(j - 1) / 3], (j - 1) % 3 + 1);
            np++;
        }
    }
    if (check_params(plugin, P, np, NULL, 0)) goto done;
    char comments[2048];
    int len = snprintf(comments, sizeof comments,
                       "edl-fit emissions %s: y = phi' theta, phi = [1, s, s^2, s^3 for s in u_delta, "
                       "phi_inj, theta_needle, x_CO2_im, lambda_inv, n_e]\n"
                       "calibration t in [%g, %g) s (%d points), validation %d points; NRMSE = RMSE/(max-min)",
                       data, tcol[0], t_end_cal, mc, m - mc);
    for (int o = 0; o < 2 && len < (int)sizeof comments; o++) {
        if (!Y[o]) continue;
        len += snprintf(comments + len, sizeof comments - (size_t)len,
                        "\n%s (%s): calibration R^2 = %.5f, NRMSE = %.4f; validation R^2 = %.5f, NRMSE = %.4f",
                        y_tag[o], y_col[o], st[o][0].r2, st[o][0].nrmse, st[o][1].r2, st[o][1].nrmse);
    }
    if (write_params(out, comments, component, plugin, P, np, NULL, NULL, 0)) goto done;
    say("parameters of %s (%s): %s\n", component, plugin, out);
    rc = RC_OK;

    char tmp[4096];
    const char *pp = points_path(points, fig, tmp, sizeof tmp);
    if (pp) {
        const char *cn[6] = {"time", "calibration", "NOx", "NOx_fit", "soot", "soot_fit"};
        edl_csv_writer *w = edl_csv_writer_open(pp, 6, cn, &tool_log);
        if (!w) { rc = RC_INPUT; goto done; }
        for (int i = 0; i < m; i++) {
            double row[6] = {tcol[i], i < mc ? 1 : 0, Y[0] ? Y[0][i] : 0, Y[0] ? yh[i] : 0,
                             Y[1] ? Y[1][i] : 0, Y[1] ? yh[(size_t)m + i] : 0};
            edl_csv_writer_row(w, row);
        }
        if (edl_csv_writer_close(w)) rc = RC_INPUT;
        if (fig && rc == RC_OK && draw_figure("emissions", pp, NULL, fig, component)) rc = RC_FIT;
        if (tmp[0]) unlink(tmp);
    }
done:
    lsq_free(&S);
    solver_finish(&sv);
    free(phi);
    free(yh);
    free(scale);
    edl_csv_free(c);
    return rc;
}

/* ====================================================================== */

static void usage(void) {
    fprintf(stderr,
            "usage: edl-fit restriction DATA.csv --out PARAMS.csv|.yaml [options]  (dp = f rho/2 v^n)\n"
            "       edl-fit surface DATA.csv --x COL --y COL --z COL --xgrid G --ygrid G --out MAP.csv [options]\n"
            "       edl-fit table DATA.csv --x COL --y COL --grid G --out T.csv [options]\n"
            "       edl-fit emissions DATA.csv --out THETA.csv|.yaml [options]\n"
            "       edl-fit COMMAND --help   for the options of one command\n"
            "Exit: 0 ok, 1 bad input, 2 usage, 3 the fit failed.\n");
}

int main(int argc, char **argv) {
    if (argc < 2) { usage(); return RC_USAGE; }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "-h") || !strcmp(cmd, "--help")) { usage(); return RC_OK; }
    if (!strcmp(cmd, "restriction")) return cmd_restriction(argc, argv);
    if (!strcmp(cmd, "surface")) return cmd_gridfit(argc, argv, 1);
    if (!strcmp(cmd, "table")) return cmd_gridfit(argc, argv, 0);
    if (!strcmp(cmd, "emissions")) return cmd_emissions(argc, argv);
    tool_fail(PROG, "unknown command '%s' (restriction, surface, table, emissions)", cmd);
    usage();
    return RC_USAGE;
}

/*
 * table.c — 1-D and 2-D maps (edl/table.h): linear / bilinear
 * interpolation with a binary search on the axes, and a declared
 * extrapolation rule (clamp: hold the end value; linear: extend the end
 * segment's slope, in each axis for 2-D).
 *
 * A table is one allocation (struct followed by x, y, z) and is never
 * written after it is built, so evaluation is allocation-free and may run
 * on any number of threads at once.
 *
 * Use outside the declared dimensions: edl_table_eval1 on a 2-D table
 * returns NaN; edl_table_eval2 on a 1-D table evaluates z(x) (y ignored).
 */
#include "edl/table.h"

#include <locale.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "edl/csv.h"

struct edl_table {
    int dims;   /* 1 or 2 */
    int nx, ny; /* ny == 0 for 1-D */
    edl_extrap rule;
    double x_inv, y_inv;     /* uniform axes: (n - 1) / (a[n-1] - a[0]); 0 otherwise (segment) */
    const double *x, *y, *z; /* into data[] below; y NULL for 1-D */
    double data[];
};

/* ---- construction --------------------------------------------------------- */

static edl_table *table_new(int nx, int ny, edl_extrap rule) {
    size_t nz = (size_t)nx * (size_t)(ny ? ny : 1);
    size_t n = (size_t)nx + (size_t)ny + nz;
    edl_table *t = malloc(sizeof *t + n * sizeof(double));
    if (!t) return NULL;
    t->dims = ny ? 2 : 1;
    t->nx = nx;
    t->ny = ny;
    t->rule = rule;
    t->x = t->data;
    t->y = ny ? t->data + nx : NULL;
    t->z = t->data + nx + ny;
    t->x_inv = t->y_inv = 0.0;
    return t;
}

/* (n - 1) / (a[n-1] - a[0]) when every a[i] lies within a quarter step of
 * a[0] + i (a[n-1] - a[0]) / (n - 1) (a map on a linspace grid, printed in
 * decimal), else 0: segment() then guesses the segment from the step and
 * moves at most a step or two. */
static double uniform_inv(const double *a, int n) {
    if (n < 3) return 0.0;
    double d = (a[n - 1] - a[0]) / (n - 1);
    for (int i = 1; i < n - 1; i++)
        if (!(fabs(a[i] - (a[0] + i * d)) <= 0.25 * d)) return 0.0;
    return 1.0 / d;
}

static void find_steps(edl_table *t) {
    t->x_inv = uniform_inv(t->x, t->nx);
    t->y_inv = t->y ? uniform_inv(t->y, t->ny) : 0.0;
}

/* Index of the first element of a that does not strictly exceed its
 * predecessor, or 0 when the axis is strictly increasing. */
static int first_not_increasing(int n, const double *a) {
    int i;
    for (i = 1; i < n; i++)
        if (!(a[i] > a[i - 1]) || !isfinite(a[i] - a[i - 1])) return i; /* a step that overflows is no axis */
    return 0;
}

static int all_finite(size_t n, const double *a) {
    size_t i;
    for (i = 0; i < n; i++)
        if (!isfinite(a[i])) return 0;
    return 1;
}

edl_table *edl_table_create(int nx, const double *x, int ny, const double *y,
                            const double *z, edl_extrap rule, edl_log *log) {
    edl_table *t;
    size_t nz;
    int i;
    if (rule != EDL_EXTRAP_CLAMP && rule != EDL_EXTRAP_LINEAR) {
        edl_logf(log, EDL_LOG_ERROR, "table: unknown extrapolation rule %d", (int)rule);
        return NULL;
    }
    if (nx < 2 || !x) {
        edl_logf(log, EDL_LOG_ERROR, "table: axis x needs at least 2 points (has %d)", nx);
        return NULL;
    }
    if (ny < 0 || ny == 1 || (ny > 0 && !y)) {
        edl_logf(log, EDL_LOG_ERROR, "table: axis y needs at least 2 points (has %d)", ny);
        return NULL;
    }
    if (!z) {
        edl_logf(log, EDL_LOG_ERROR, "table: no values");
        return NULL;
    }
    if (!all_finite((size_t)nx, x) || (ny && !all_finite((size_t)ny, y))) {
        edl_logf(log, EDL_LOG_ERROR, "table: axis value not finite");
        return NULL;
    }
    if ((i = first_not_increasing(nx, x)) != 0) {
        edl_logf(log, EDL_LOG_ERROR,
                 "table: axis not strictly increasing: x[%d] = %.10g after %.10g", i, x[i],
                 x[i - 1]);
        return NULL;
    }
    if (ny && (i = first_not_increasing(ny, y)) != 0) {
        edl_logf(log, EDL_LOG_ERROR,
                 "table: axis not strictly increasing: y[%d] = %.10g after %.10g", i, y[i],
                 y[i - 1]);
        return NULL;
    }
    nz = (size_t)nx * (size_t)(ny ? ny : 1);
    if (!all_finite(nz, z)) {
        edl_logf(log, EDL_LOG_ERROR, "table: value not finite");
        return NULL;
    }
    t = table_new(nx, ny, rule);
    if (!t) {
        edl_logf(log, EDL_LOG_ERROR, "table: out of memory");
        return NULL;
    }
    memcpy((double *)t->x, x, (size_t)nx * sizeof(double));
    if (ny) memcpy((double *)t->y, y, (size_t)ny * sizeof(double));
    memcpy((double *)t->z, z, nz * sizeof(double));
    find_steps(t);
    return t;
}

void edl_table_free(edl_table *t) { free(t); }

/* ---- loading from CSV -------------------------------------------------------- */

static int lower(int ch) { return ch >= 'A' && ch <= 'Z' ? ch - 'A' + 'a' : ch; }

/* Case-insensitive match of word at [s, e); *rest gets what follows. */
static int starts_word(const char *s, const char *e, const char *word, const char **rest) {
    while (*word) {
        if (s >= e || lower((unsigned char)*s) != *word) return 0;
        s++;
        word++;
    }
    *rest = s;
    return 1;
}

static int is_blank(char ch) { return ch == ' ' || ch == '\t'; }

/* Find "extrapolation: RULE" among the comment lines.  0 ok (rule set or
 * default left), -1 refused (logged). */
static int read_rule(const edl_csv *c, edl_extrap *rule, edl_log *log) {
    const char *s = edl_csv_comments(c), *name = edl_csv_name(c);
    int found = 0;
    *rule = EDL_EXTRAP_CLAMP;
    while (s && *s) {
        const char *e = strchr(s, '\n'), *p, *q, *w;
        if (!e) e = s + strlen(s);
        p = s;
        while (p < e && is_blank(*p)) p++;
        if (starts_word(p, e, "extrapolation", &q)) {
            while (q < e && is_blank(*q)) q++;
            if (q < e && *q == ':') {
                edl_extrap r;
                const char *we;
                q++;
                while (q < e && is_blank(*q)) q++;
                we = e;
                while (we > q && is_blank(we[-1])) we--;
                if (starts_word(q, we, "clamp", &w) && w == we)
                    r = EDL_EXTRAP_CLAMP;
                else if (starts_word(q, we, "linear", &w) && w == we)
                    r = EDL_EXTRAP_LINEAR;
                else {
                    edl_logf(log, EDL_LOG_ERROR,
                             "%s: unknown extrapolation rule '%.*s' (expected clamp or linear)",
                             name, (int)(we - q), q);
                    return -1;
                }
                if (found && r != *rule) {
                    edl_logf(log, EDL_LOG_ERROR, "%s: conflicting extrapolation rules", name);
                    return -1;
                }
                *rule = r;
                found = 1;
            }
        }
        s = *e ? e + 1 : e;
    }
    return 0;
}

/* Check a strictly increasing axis read from a file; lines[i] (or line when
 * lines is NULL) locates element i. */
static int check_axis_file(const char *file, const char *axis, int n, const double *a,
                           const int *lines, int line, edl_log *log) {
    int i = first_not_increasing(n, a);
    if (i == 0) return 0;
    edl_logf(log, EDL_LOG_ERROR, "%s:%d: axis '%s' not strictly increasing (%.10g after %.10g)",
             file, lines ? lines[i] : line, axis, a[i], a[i - 1]);
    return -1;
}

edl_table *edl_table_load(const char *path, edl_log *log) {
    edl_csv *c = edl_csv_load(path, log);
    edl_table *t = NULL;
    const char *name;
    edl_extrap rule;
    int nrows, ncols, i, j, *lines = NULL;
    if (!c) return NULL;
    name = edl_csv_name(c);
    nrows = edl_csv_nrows(c);
    ncols = edl_csv_ncols(c);
    if (read_rule(c, &rule, log)) goto done;
    if (ncols < 2) {
        edl_logf(log, EDL_LOG_ERROR,
                 "%s:%d: a table needs 2 columns (x,y) or at least 3 (x\\y,y1,y2,...), found %d",
                 name, edl_csv_header_line(c), ncols);
        goto done;
    }
    if (nrows < 2) {
        edl_logf(log, EDL_LOG_ERROR, "%s: axis 'x' needs at least 2 points (found %d rows)",
                 name, nrows);
        goto done;
    }
    if (!(lines = malloc((size_t)nrows * sizeof *lines))) {
        edl_logf(log, EDL_LOG_ERROR, "%s: out of memory", name);
        goto done;
    }
    for (i = 0; i < nrows; i++) lines[i] = edl_csv_line(c, i);
    if (check_axis_file(name, "x", nrows, edl_csv_col(c, 0), lines, 0, log)) goto done;

    if (ncols == 2) {
        if (!(t = table_new(nrows, 0, rule))) goto oom;
        memcpy((double *)t->x, edl_csv_col(c, 0), (size_t)nrows * sizeof(double));
        memcpy((double *)t->z, edl_csv_col(c, 1), (size_t)nrows * sizeof(double));
    } else {
        int ny = ncols - 1, hl = edl_csv_header_line(c), bad = -1, nonfinite = 0;
        double *y, *z;
        locale_t cloc, saved = (locale_t)0;
        if (!(t = table_new(nrows, ny, rule))) goto oom;
        y = (double *)t->y;
        z = (double *)t->z;
        /* The y values are numbers written as header text: parse them in the
         * "C" locale, as the csv reader does for data cells. */
        cloc = newlocale(LC_ALL_MASK, "C", (locale_t)0);
        if (cloc) saved = uselocale(cloc);
        for (j = 0; j < ny && bad < 0; j++) {
            const char *h = edl_csv_header(c, j + 1);
            char *end;
            y[j] = strtod(h, &end);
            if (end == h || *end)
                bad = j;
            else if (!isfinite(y[j]))
                bad = j, nonfinite = 1;
        }
        if (saved) uselocale(saved);
        if (cloc) freelocale(cloc);
        if (bad >= 0) {
            edl_logf(log, EDL_LOG_ERROR, "%s:%d: axis 'y': header cell %d '%.64s' is not %s",
                     name, hl, bad + 2, edl_csv_header(c, bad + 1),
                     nonfinite ? "finite" : "a number");
            goto fail;
        }
        if (check_axis_file(name, "y", ny, y, NULL, hl, log)) goto fail;
        memcpy((double *)t->x, edl_csv_col(c, 0), (size_t)nrows * sizeof(double));
        for (j = 0; j < ny; j++) {
            const double *col = edl_csv_col(c, j + 1);
            for (i = 0; i < nrows; i++) z[(size_t)i * (size_t)ny + (size_t)j] = col[i];
        }
    }
    goto done;
oom:
    edl_logf(log, EDL_LOG_ERROR, "%s: out of memory", name);
fail:
    edl_table_free(t);
    t = NULL;
done:
    if (t) find_steps(t);
    free(lines);
    edl_csv_free(c);
    return t;
}

/* ---- evaluation ---------------------------------------------------------------- */

/* Segment i (0 <= i <= n-2) holding q: the largest i <= n-2 with a[i] <= q,
 * the end segments for points outside.  On a uniform axis (inv > 0, see
 * uniform_inv) the step's guess moved to that i, O(1); else binary search,
 * O(log n): the same i either way (truck13l's turbine and compressor maps:
 * 1.4 M look-ups a simulated minute, 84 -> ~20 instructions each). */
static int segment(const double *a, int n, double q, double inv) {
    int lo = 0, hi = n - 1;
    if (!(q > a[0])) return 0;
    if (q >= a[n - 1]) return n - 2;
    if (inv > 0.0) {
        int i = (int)((q - a[0]) * inv);
        if (i > n - 2) i = n - 2;
        while (i > 0 && a[i] > q) i--;
        while (i < n - 2 && a[i + 1] <= q) i++;
        return i;
    }
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if (a[mid] <= q)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* Position of q along an axis: segment *i and fraction (0..1 inside; beyond
 * [0, 1] only for the linear rule). */
static double locate(const double *a, int n, double inv, double q, edl_extrap rule, int *i) {
    if (rule == EDL_EXTRAP_CLAMP) {
        if (q < a[0]) q = a[0];
        if (q > a[n - 1]) q = a[n - 1];
    }
    *i = segment(a, n, q, inv);
    return (q - a[*i]) / (a[*i + 1] - a[*i]);
}

static double eval1(const edl_table *t, double x) {
    int i;
    double f;
    if (isnan(x)) return NAN;
    f = locate(t->x, t->nx, t->x_inv, x, t->rule, &i);
    /* this form is exact at both grid points (f = 0 and f = 1) */
    return (1.0 - f) * t->z[i] + f * t->z[i + 1];
}

double edl_table_eval1(const edl_table *t, double x) {
    if (!t || t->dims != 1) return NAN;
    return eval1(t, x);
}

double edl_table_eval2(const edl_table *t, double x, double y) {
    int i, j, ny;
    double fx, fy;
    const double *z0, *z1;
    if (!t) return NAN;
    if (t->dims == 1) return eval1(t, x);
    if (isnan(x) || isnan(y)) return NAN;
    ny = t->ny;
    fx = locate(t->x, t->nx, t->x_inv, x, t->rule, &i);
    fy = locate(t->y, ny, t->y_inv, y, t->rule, &j);
    z0 = t->z + (size_t)i * (size_t)ny + (size_t)j; /* row x_i at y_j */
    z1 = z0 + ny;                                   /* row x_i+1 at y_j */
    return (1.0 - fx) * ((1.0 - fy) * z0[0] + fy * z0[1]) +
           fx * ((1.0 - fy) * z1[0] + fy * z1[1]);
}

int edl_table_outside(const edl_table *t, double x, double y) {
    if (!t) return 1;
    if (!(x >= t->x[0] && x <= t->x[t->nx - 1])) return 1;
    if (t->dims == 2 && !(y >= t->y[0] && y <= t->y[t->ny - 1])) return 1;
    return 0;
}

int edl_table_dims(const edl_table *t) { return t ? t->dims : 0; }
int edl_table_nx(const edl_table *t) { return t ? t->nx : 0; }
int edl_table_ny(const edl_table *t) { return t ? t->ny : 0; }
const double *edl_table_x(const edl_table *t) { return t ? t->x : NULL; }
const double *edl_table_y(const edl_table *t) { return t ? t->y : NULL; }
const double *edl_table_z(const edl_table *t) { return t ? t->z : NULL; }
edl_extrap edl_table_rule(const edl_table *t) { return t ? t->rule : EDL_EXTRAP_CLAMP; }

/*
 * csv.c — the plain-C CSV reader and writer of the core (edl/csv.h).
 *
 * Reader: the whole text is scanned line by line (LF or CRLF).  Lines whose
 * first non-blank character is '#' are comments, lines of blanks are
 * skipped; both may appear before the header and between rows.  The
 * comments before the header are kept (text after the '#', joined by '\n').
 * Header cells may be double-quoted ("" is a quote); blanks around a cell
 * are trimmed.  Every data cell must be a whole, finite strtod number.
 * Values are stored column-major so a column is one contiguous array.
 * Numbers are parsed and printed in the "C" locale (per thread, with
 * uselocale) so an application's setlocale() cannot turn '.' into ','.
 *
 * Writer: every line (header and rows) is formatted completely into a
 * buffer, then written with one fwrite and flushed.  The stream is given
 * its own buffer at least one line long, so the line leaves the process in
 * a single write and a reader never sees half of it.
 *
 * Nothing here prints or exits: all errors go through edl_logf.
 */
#include "edl/csv.h"

#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

struct edl_csv {
    char *name;
    int ncols, nrows;
    int header_line;
    char **headers; /* ncols names */
    double *data;   /* column-major: data[col * nrows + row] */
    int *lines;     /* nrows source line numbers */
    char *comments; /* "" if none */
};

/* ---- small helpers ------------------------------------------------------ */

static int is_blank(char ch) { return ch == ' ' || ch == '\t'; }

static char *dup_range(const char *s, size_t n) {
    char *p = malloc(n + 1);
    if (!p) return NULL;
    if (n) memcpy(p, s, n);
    p[n] = '\0';
    return p;
}

typedef struct {
    char *p;
    size_t n, cap;
} strbuf;

static int sb_add(strbuf *b, const char *s, size_t n) {
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 64;
        char *p;
        while (cap < b->n + n + 1) cap *= 2;
        p = realloc(b->p, cap);
        if (!p) return -1;
        b->p = p;
        b->cap = cap;
    }
    if (n) memcpy(b->p + b->n, s, n);
    b->n += n;
    b->p[b->n] = '\0';
    return 0;
}

/* Switch the calling thread to the "C" locale for number conversions; the
 * previous locale is returned in *saved (0 when nothing was changed). */
static locale_t c_locale_enter(locale_t c, locale_t *saved) {
    *saved = (locale_t)0;
    if (c) *saved = uselocale(c);
    return c;
}

static void c_locale_leave(locale_t saved) {
    if (saved) uselocale(saved);
}

/* ---- reader --------------------------------------------------------------- */

typedef struct {
    const char *name;
    edl_log *log;
    int line;
} parse_ctx;

/* Parse the header line [s, e) into c->headers.  0 ok, -1 error (logged). */
static int parse_header(edl_csv *c, const char *s, const char *e, parse_ctx *px) {
    int cap = 8, n = 0;
    char **names = malloc((size_t)cap * sizeof *names);
    strbuf cell = {0};
    const char *p = s;
    if (!names) goto oom;
    for (;;) {
        const char *q;
        cell.n = 0;
        if (cell.p) cell.p[0] = '\0';
        while (p < e && is_blank(*p)) p++;
        if (p < e && *p == '"') {
            p++;
            for (;;) {
                q = p;
                while (q < e && *q != '"') q++;
                if (q >= e) {
                    edl_logf(px->log, EDL_LOG_ERROR,
                             "%s:%d: unterminated quote in header (column %d)", px->name,
                             px->line, n + 1);
                    goto fail;
                }
                if (sb_add(&cell, p, (size_t)(q - p))) goto oom;
                if (q + 1 < e && q[1] == '"') {
                    if (sb_add(&cell, "\"", 1)) goto oom;
                    p = q + 2;
                } else {
                    p = q + 1;
                    break;
                }
            }
            while (p < e && is_blank(*p)) p++;
            if (p < e && *p != ',') {
                edl_logf(px->log, EDL_LOG_ERROR,
                         "%s:%d: unexpected text after the quoted name of column %d",
                         px->name, px->line, n + 1);
                goto fail;
            }
        } else {
            q = p;
            while (q < e && *q != ',') q++;
            {
                const char *t = q;
                while (t > p && is_blank(t[-1])) t--;
                if (sb_add(&cell, p, (size_t)(t - p))) goto oom;
            }
            p = q;
        }
        if (cell.n == 0) {
            edl_logf(px->log, EDL_LOG_ERROR, "%s:%d: empty header: column %d has no name",
                     px->name, px->line, n + 1);
            goto fail;
        }
        {
            int k;
            for (k = 0; k < n; k++)
                if (strcmp(names[k], cell.p) == 0) {
                    edl_logf(px->log, EDL_LOG_ERROR,
                             "%s:%d: duplicate column name '%s' (columns %d and %d)", px->name,
                             px->line, cell.p, k + 1, n + 1);
                    goto fail;
                }
        }
        if (n == cap) {
            char **nn = realloc(names, (size_t)cap * 2 * sizeof *names);
            if (!nn) goto oom;
            names = nn;
            cap *= 2;
        }
        if (!(names[n] = dup_range(cell.p, cell.n))) goto oom;
        n++;
        if (p >= e) break;
        p++; /* the comma */
    }
    free(cell.p);
    c->headers = names;
    c->ncols = n;
    return 0;
oom:
    edl_logf(px->log, EDL_LOG_ERROR, "%s:%d: out of memory", px->name, px->line);
fail:
    free(cell.p);
    if (names)
        while (n > 0) free(names[--n]);
    free(names);
    return -1;
}

/* Parse one data line [s, e) into out[0..ncols).  scratch has room for the
 * line plus a terminator.  0 ok, -1 error (logged). */
static int parse_row(const edl_csv *c, const char *s, const char *e, double *out, char *scratch,
                     parse_ctx *px) {
    int ncells = 1, j;
    const char *p;
    for (p = s; p < e; p++)
        if (*p == ',') ncells++;
    if (ncells != c->ncols) {
        edl_logf(px->log, EDL_LOG_ERROR, "%s:%d: %d cells, expected %d (too %s cells)", px->name,
                 px->line, ncells, c->ncols, ncells < c->ncols ? "few" : "many");
        return -1;
    }
    p = s;
    for (j = 0; j < c->ncols; j++) {
        const char *q = p, *a, *b;
        char *end;
        size_t n;
        double v;
        while (q < e && *q != ',') q++;
        a = p;
        b = q;
        while (a < b && is_blank(*a)) a++;
        while (b > a && is_blank(b[-1])) b--;
        n = (size_t)(b - a);
        memcpy(scratch, a, n);
        scratch[n] = '\0';
        v = n ? strtod(scratch, &end) : 0.0;
        if (n == 0 || end != scratch + n) {
            edl_logf(px->log, EDL_LOG_ERROR, "%s:%d: column '%s': '%.64s' is not a number",
                     px->name, px->line, c->headers[j], scratch);
            return -1;
        }
        if (!isfinite(v)) {
            edl_logf(px->log, EDL_LOG_ERROR, "%s:%d: column '%s': '%.64s' is not finite",
                     px->name, px->line, c->headers[j], scratch);
            return -1;
        }
        out[j] = v;
        p = q + 1;
    }
    return 0;
}

static edl_csv *parse_text(const char *text, size_t len, const char *name, edl_log *log) {
    edl_csv *c = calloc(1, sizeof *c);
    parse_ctx px;
    strbuf comments = {0};
    double *rows = NULL; /* row-major while reading */
    int *lines = NULL;
    size_t rowcap = 0;
    char *scratch = NULL;
    size_t scratchcap = 0;
    size_t pos = 0;
    int lineno = 0, have_header = 0;
    locale_t cloc = newlocale(LC_ALL_MASK, "C", (locale_t)0), saved;

    px.name = name ? name : "<csv>";
    px.log = log;
    px.line = 0;
    c_locale_enter(cloc, &saved);
    if (!c) goto oom;
    if (!(c->name = dup_range(px.name, strlen(px.name)))) goto oom;
    if (!text) len = 0;

    while (pos < len) {
        const char *s = text + pos, *e, *nl, *f;
        nl = memchr(s, '\n', len - pos);
        e = nl ? nl : text + len;
        pos = nl ? (size_t)(nl - text) + 1 : len;
        if (e > s && e[-1] == '\r') e--;
        px.line = ++lineno;
        f = s;
        while (f < e && is_blank(*f)) f++;
        if (f == e) continue; /* blank line */
        if (*f == '#') {
            if (!have_header) {
                if (comments.n && sb_add(&comments, "\n", 1)) goto oom;
                if (sb_add(&comments, f + 1, (size_t)(e - f - 1))) goto oom;
            }
            continue;
        }
        if (!have_header) {
            if (parse_header(c, s, e, &px)) goto fail;
            have_header = 1;
            c->header_line = lineno;
            continue;
        }
        if ((size_t)(e - s) + 1 > scratchcap) {
            char *ns = realloc(scratch, (size_t)(e - s) + 1);
            if (!ns) goto oom;
            scratch = ns;
            scratchcap = (size_t)(e - s) + 1;
        }
        if ((size_t)c->nrows == rowcap) {
            size_t ncap = rowcap ? rowcap * 2 : 64;
            double *nr;
            int *nl2;
            if (ncap > (size_t)-1 / sizeof(double) / (size_t)c->ncols || ncap > 0x7fffffff)
                goto oom;
            nr = realloc(rows, ncap * (size_t)c->ncols * sizeof *rows);
            if (!nr) goto oom;
            rows = nr;
            nl2 = realloc(lines, ncap * sizeof *lines);
            if (!nl2) goto oom;
            lines = nl2;
            rowcap = ncap;
        }
        if (parse_row(c, s, e, rows + (size_t)c->nrows * (size_t)c->ncols, scratch, &px))
            goto fail;
        lines[c->nrows++] = lineno;
    }
    if (!have_header) {
        if (lineno > 0)
            edl_logf(log, EDL_LOG_ERROR,
                     "%s:%d: no header line (only comments and blank lines)", px.name, lineno);
        else
            edl_logf(log, EDL_LOG_ERROR, "%s: empty file, no header line", px.name);
        goto fail;
    }

    /* Transpose to column-major (at least one element so columns are never
     * NULL pointers, even without rows). */
    {
        size_t n = (size_t)c->nrows * (size_t)c->ncols;
        int i, j;
        c->data = malloc((n ? n : 1) * sizeof *c->data);
        c->lines = malloc((c->nrows ? (size_t)c->nrows : 1) * sizeof *c->lines);
        if (!c->data || !c->lines) goto oom;
        for (i = 0; i < c->nrows; i++) {
            c->lines[i] = lines[i];
            for (j = 0; j < c->ncols; j++)
                c->data[(size_t)j * (size_t)c->nrows + (size_t)i] =
                    rows[(size_t)i * (size_t)c->ncols + (size_t)j];
        }
    }
    if (!comments.p && sb_add(&comments, "", 0)) goto oom;
    c->comments = comments.p;
    free(rows);
    free(lines);
    free(scratch);
    c_locale_leave(saved);
    if (cloc) freelocale(cloc);
    return c;

oom:
    edl_logf(log, EDL_LOG_ERROR, "%s:%d: out of memory", px.name, px.line);
fail:
    free(comments.p);
    free(rows);
    free(lines);
    free(scratch);
    c_locale_leave(saved);
    if (cloc) freelocale(cloc);
    edl_csv_free(c);
    return NULL;
}

edl_csv *edl_csv_parse(const char *text, size_t len, const char *name, edl_log *log) {
    return parse_text(text, len, name, log);
}

edl_csv *edl_csv_load(const char *path, edl_log *log) {
    FILE *f;
    char *buf = NULL;
    size_t n = 0, cap = 0;
    edl_csv *c;
    const char *name = path ? path : "<csv>";
    if (!path) {
        edl_logf(log, EDL_LOG_ERROR, "csv: no file name given");
        return NULL;
    }
    f = fopen(path, "rb");
    if (!f) {
        edl_logf(log, EDL_LOG_ERROR, "%s: cannot open: %s", name, strerror(errno));
        return NULL;
    }
    for (;;) {
        size_t got;
        if (cap - n < 4096) {
            size_t ncap = cap ? cap * 2 : 65536;
            char *nb = realloc(buf, ncap);
            if (!nb) {
                edl_logf(log, EDL_LOG_ERROR, "%s: out of memory", name);
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = nb;
            cap = ncap;
        }
        got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        edl_logf(log, EDL_LOG_ERROR, "%s: read error: %s", name, strerror(errno));
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    c = parse_text(buf, n, name, log);
    free(buf);
    return c;
}

void edl_csv_free(edl_csv *c) {
    int j;
    if (!c) return;
    if (c->headers)
        for (j = 0; j < c->ncols; j++) free(c->headers[j]);
    free(c->headers);
    free(c->data);
    free(c->lines);
    free(c->comments);
    free(c->name);
    free(c);
}

int edl_csv_ncols(const edl_csv *c) { return c ? c->ncols : 0; }
int edl_csv_nrows(const edl_csv *c) { return c ? c->nrows : 0; }

const char *edl_csv_header(const edl_csv *c, int col) {
    if (!c || col < 0 || col >= c->ncols) return NULL;
    return c->headers[col];
}

int edl_csv_find(const edl_csv *c, const char *name) {
    int j;
    if (!c || !name) return -1;
    for (j = 0; j < c->ncols; j++)
        if (strcmp(c->headers[j], name) == 0) return j;
    return -1;
}

int edl_csv_require(const edl_csv *c, const char *name, const char *needed_for, edl_log *log) {
    int j = edl_csv_find(c, name);
    if (j >= 0) return j;
    if (needed_for && *needed_for)
        edl_logf(log, EDL_LOG_ERROR, "%s: missing column '%s' (needed for %s)",
                 c ? c->name : "<csv>", name ? name : "", needed_for);
    else
        edl_logf(log, EDL_LOG_ERROR, "%s: missing column '%s'", c ? c->name : "<csv>",
                 name ? name : "");
    return -1;
}

const double *edl_csv_col(const edl_csv *c, int col) {
    if (!c || col < 0 || col >= c->ncols) return NULL;
    return c->data + (size_t)col * (size_t)c->nrows;
}

double edl_csv_value(const edl_csv *c, int row, int col) {
    if (!c || col < 0 || col >= c->ncols || row < 0 || row >= c->nrows) return NAN;
    return c->data[(size_t)col * (size_t)c->nrows + (size_t)row];
}

int edl_csv_line(const edl_csv *c, int row) {
    if (!c || row < 0 || row >= c->nrows) return 0;
    return c->lines[row];
}

int edl_csv_header_line(const edl_csv *c) { return c ? c->header_line : 0; }

const char *edl_csv_name(const edl_csv *c) { return c ? c->name : NULL; }

const char *edl_csv_comments(const edl_csv *c) { return c ? c->comments : NULL; }

int edl_csv_check_increasing(const edl_csv *c, int col, edl_log *log) {
    const double *v;
    int i;
    if (!c || col < 0 || col >= c->ncols) {
        edl_logf(log, EDL_LOG_ERROR, "%s: no column %d", c ? c->name : "<csv>", col);
        return -1;
    }
    v = edl_csv_col(c, col);
    for (i = 1; i < c->nrows; i++)
        if (!(v[i] > v[i - 1])) {
            edl_logf(log, EDL_LOG_ERROR, "%s:%d: column '%s' not increasing (%.10g after %.10g)",
                     c->name, c->lines[i], c->headers[col], v[i], v[i - 1]);
            return -1;
        }
    return 0;
}

/* ---- writer --------------------------------------------------------------- */

struct edl_csv_writer {
    FILE *f;
    char *path;
    int ncols;
    char **names;
    edl_log *log;
    char *line; /* one formatted line */
    size_t linecap;
    char *iobuf; /* the stream's buffer: at least one line */
    locale_t cloc;
    long rows;
    int failed;
};

/* Quote a name when the reader would not give it back as is. */
static int needs_quotes(const char *s, int first) {
    size_t n = strlen(s);
    if (strpbrk(s, ",\"")) return 1;
    if (n && (is_blank(s[0]) || is_blank(s[n - 1]))) return 1;
    if (first && s[0] == '#') return 1; /* would read as a comment line */
    return 0;
}

static int writer_emit(edl_csv_writer *w, size_t n) {
    if (fwrite(w->line, 1, n, w->f) != n || fflush(w->f) != 0) {
        edl_logf(w->log, EDL_LOG_ERROR, "%s: write error: %s", w->path, strerror(errno));
        w->failed = 1;
        return -1;
    }
    return 0;
}

static void writer_free(edl_csv_writer *w) {
    int j;
    if (!w) return;
    if (w->names)
        for (j = 0; j < w->ncols; j++) free(w->names[j]);
    free(w->names);
    free(w->line);
    free(w->iobuf);
    free(w->path);
    if (w->cloc) freelocale(w->cloc);
    free(w);
}

edl_csv_writer *edl_csv_writer_open(const char *path, int ncols, const char *const *names,
                                    edl_log *log) {
    edl_csv_writer *w;
    size_t hdr = 2, rowlen, pos = 0;
    int j;
    const char *pname = path ? path : "<csv>";
    if (!path || ncols <= 0 || !names) {
        edl_logf(log, EDL_LOG_ERROR, "%s: cannot write a CSV without %s", pname,
                 !path ? "a file name" : "columns");
        return NULL;
    }
    for (j = 0; j < ncols; j++) {
        int k;
        if (!names[j] || !names[j][0]) {
            edl_logf(log, EDL_LOG_ERROR, "%s: column %d has an empty name", pname, j + 1);
            return NULL;
        }
        if (strpbrk(names[j], "\r\n")) {
            edl_logf(log, EDL_LOG_ERROR, "%s: column %d name contains a line break", pname,
                     j + 1);
            return NULL;
        }
        for (k = 0; k < j; k++)
            if (strcmp(names[k], names[j]) == 0) {
                edl_logf(log, EDL_LOG_ERROR, "%s: duplicate column name '%s' (columns %d and %d)",
                         pname, names[j], k + 1, j + 1);
                return NULL;
            }
        hdr += 2 * strlen(names[j]) + 3;
    }
    w = calloc(1, sizeof *w);
    if (!w) goto oom;
    w->ncols = ncols;
    w->log = log;
    rowlen = (size_t)ncols * 32 + 2; /* "%.10g" needs at most 17 chars */
    w->linecap = hdr > rowlen ? hdr : rowlen;
    if (!(w->path = dup_range(path, strlen(path)))) goto oom;
    if (!(w->names = calloc((size_t)ncols, sizeof *w->names))) goto oom;
    for (j = 0; j < ncols; j++)
        if (!(w->names[j] = dup_range(names[j], strlen(names[j])))) goto oom;
    if (!(w->line = malloc(w->linecap))) goto oom;
    if (!(w->iobuf = malloc(w->linecap + BUFSIZ))) goto oom;
    w->cloc = newlocale(LC_ALL_MASK, "C", (locale_t)0);

    w->f = fopen(path, "wb");
    if (!w->f) {
        edl_logf(log, EDL_LOG_ERROR, "%s: cannot create: %s", pname, strerror(errno));
        writer_free(w);
        return NULL;
    }
    /* Before any I/O: a buffer that holds a whole line, so each line is
     * handed to the system in one write by the fflush. */
    setvbuf(w->f, w->iobuf, _IOFBF, w->linecap + BUFSIZ);

    for (j = 0; j < ncols; j++) {
        const char *s = names[j];
        if (j) w->line[pos++] = ',';
        if (needs_quotes(s, j == 0)) {
            w->line[pos++] = '"';
            for (; *s; s++) {
                if (*s == '"') w->line[pos++] = '"';
                w->line[pos++] = *s;
            }
            w->line[pos++] = '"';
        } else {
            size_t n = strlen(s);
            memcpy(w->line + pos, s, n);
            pos += n;
        }
    }
    w->line[pos++] = '\n';
    if (writer_emit(w, pos)) {
        fclose(w->f);
        writer_free(w);
        return NULL;
    }
    return w;
oom:
    edl_logf(log, EDL_LOG_ERROR, "%s: out of memory", pname);
    writer_free(w);
    return NULL;
}

int edl_csv_writer_row(edl_csv_writer *w, const double *values) {
    size_t pos = 0;
    int j, rc;
    locale_t saved;
    if (!w) return -1;
    if (w->failed) return -1; /* already reported */
    if (!values) {
        edl_logf(w->log, EDL_LOG_ERROR, "%s: row %ld: no values", w->path, w->rows + 1);
        return -1;
    }
    for (j = 0; j < w->ncols; j++)
        if (!isfinite(values[j])) {
            edl_logf(w->log, EDL_LOG_ERROR, "%s: row %ld: column '%s' is not finite (%g)",
                     w->path, w->rows + 1, w->names[j], values[j]);
            return -1;
        }
    c_locale_enter(w->cloc, &saved);
    for (j = 0; j < w->ncols; j++) {
        int n;
        if (j) w->line[pos++] = ',';
        n = snprintf(w->line + pos, w->linecap - pos - 1, "%.10g", values[j]);
        if (n < 0 || (size_t)n >= w->linecap - pos - 1) {
            c_locale_leave(saved);
            edl_logf(w->log, EDL_LOG_ERROR, "%s: row %ld: cannot format column '%s'", w->path,
                     w->rows + 1, w->names[j]);
            return -1;
        }
        pos += (size_t)n;
    }
    c_locale_leave(saved);
    w->line[pos++] = '\n';
    rc = writer_emit(w, pos);
    if (rc == 0) w->rows++;
    return rc;
}

int edl_csv_writer_close(edl_csv_writer *w) {
    int rc;
    if (!w) return 0;
    rc = w->failed ? -1 : 0;
    if (fclose(w->f) != 0) {
        if (!w->failed)
            edl_logf(w->log, EDL_LOG_ERROR, "%s: close error: %s", w->path, strerror(errno));
        rc = -1;
    }
    writer_free(w);
    return rc;
}

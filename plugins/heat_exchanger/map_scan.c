/* map_scan — axis and value ranges of a map CSV (layout of edl/table.h). */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "map_scan.h"

/* Whole file into host memory, NUL-terminated. */
static char *read_file(const edl_host_t *host, const char *path, long *len) {
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) == 0 && (*len = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0) {
        buf = host->alloc((size_t)*len + 1);
        if (buf && fread(buf, 1, (size_t)*len, f) != (size_t)*len) {
            host->free(buf);
            buf = NULL;
        }
        if (buf) buf[*len] = '\0';
    }
    fclose(f);
    return buf;
}

static void widen(double v, double *lo, double *hi) {
    if (v < *lo) *lo = v;
    if (v > *hi) *hi = v;
}

/* Numeric value of a cell [s, e): surrounding blanks and quotes ignored. */
static int cell_value(const char *s, const char *e, double *v) {
    char tmp[64];
    char *end;
    while (s < e && (isspace((unsigned char)*s) || *s == '"')) s++;
    while (e > s && (isspace((unsigned char)e[-1]) || e[-1] == '"')) e--;
    if (e <= s || e - s >= (long)sizeof tmp) return -1;
    memcpy(tmp, s, (size_t)(e - s));
    tmp[e - s] = '\0';
    *v = strtod(tmp, &end);
    return *end == '\0' ? 0 : -1;
}

int map_scan(const edl_host_t *host, void *host_ctx, const char *param, const char *path,
             map_extent *out) {
    long len = 0;
    char *text = read_file(host, path, &len);
    int header_done = 0, rows = 0, bad = 0, ncols = 0;
    if (!text) {
        host->log(host_ctx, EDL_LOG_ERROR, "parameter '%s': cannot read map file '%s'", param,
                  path);
        return -1;
    }
    out->dims = 0;
    out->x_min = out->y_min = out->z_min = 1e300;
    out->x_max = out->y_max = out->z_max = -1e300;
    for (char *line = text; line < text + len && !bad;) {
        char *eol = strchr(line, '\n');
        if (!eol) eol = text + len;
        char *p = line;
        while (p < eol && isspace((unsigned char)*p)) p++;
        if (p < eol && *p != '#') {
            int col = 0;
            for (const char *c = line; c <= eol && !bad; col++) {
                const char *ce = c;
                while (ce < eol && *ce != ',') ce++;
                double v;
                if (!header_done) {
                    /* 2-D header: the y axis from cell 1 (1-D: names, ignored). */
                    if (col > 0 && cell_value(c, ce, &v) == 0) widen(v, &out->y_min, &out->y_max);
                    ncols = col + 1;
                } else if (cell_value(c, ce, &v) != 0) {
                    bad = 1;
                } else if (col == 0) {
                    widen(v, &out->x_min, &out->x_max);
                } else {
                    widen(v, &out->z_min, &out->z_max);
                }
                c = ce + 1;
            }
            if (!header_done) {
                header_done = 1;
                out->dims = ncols > 2 ? 2 : 1; /* as edl/table.h */
                if (out->dims == 1) out->y_min = out->y_max = 0.0;
            } else {
                rows++;
            }
        }
        line = eol + 1;
    }
    host->free(text);
    if (bad || rows < 2 || out->z_min > out->z_max) {
        host->log(host_ctx, EDL_LOG_ERROR, "parameter '%s': map file '%s' has no readable table",
                  param, path);
        return -1;
    }
    return 0;
}

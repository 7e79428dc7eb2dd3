/* tests/fuzz/entries.h — the fuzz entry functions, shared by the libFuzzer
 * harnesses (tests/fuzz/fuzz_*.c, built by `make fuzz`) and by the replay
 * of the regression inputs without libFuzzer (tests/c/test_fuzz_regressions.c,
 * run by `make test`).  Each entry takes arbitrary bytes, must never crash,
 * leak or hang, and returns 1 when the input was accepted, 0 when refused.
 *
 *   csv    edl_csv_parse on the bytes, then every accessor
 *   table  the bytes written to a temp file, edl_table_load, evaluations
 *   model  edl_model_parse with the plugins of $EDL_BUILD/plugins (default
 *          build/plugins), accessors and edl_model_write to /dev/null
 *
 * Paths are relative to the repository root (the tools' and tests' cwd). */
#ifndef EDL_FUZZ_ENTRIES_H
#define EDL_FUZZ_ENTRIES_H
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "edl/csv.h"
#include "edl/model.h"
#include "edl/table.h"

/* Messages are counted, not printed (set EDL_FUZZ_VERBOSE=1 to see them). */
static void fuzz_log_fn(void *user, edl_log_level level, const char *msg) {
    static int verbose = -1;
    if (verbose < 0) verbose = getenv("EDL_FUZZ_VERBOSE") != NULL;
    if (verbose) fprintf(stderr, "log %d: %s\n", (int)level, msg);
}

static volatile double fuzz_sink;

static int fuzz_csv_one(const uint8_t *data, size_t size) {
    edl_log log = {fuzz_log_fn, NULL, 0};
    edl_csv *c = edl_csv_parse((const char *)data, size, "fuzz.csv", &log);
    if (!c) return 0;
    int nc = edl_csv_ncols(c), nr = edl_csv_nrows(c);
    for (int j = 0; j < nc; j++) {
        const char *h = edl_csv_header(c, j);
        if (!h || edl_csv_find(c, h) != j) abort(); /* headers are unique */
        const double *col = edl_csv_col(c, j);
        for (int i = 0; i < nr; i++) {
            if (!isfinite(col[i]) || col[i] != edl_csv_value(c, i, j)) abort();
            fuzz_sink += col[i] + edl_csv_line(c, i);
        }
    }
    fuzz_sink += edl_csv_header_line(c) + (double)strlen(edl_csv_comments(c));
    edl_csv_check_increasing(c, 0, &log);
    edl_csv_require(c, "no such column", "fuzzing", &log);
    fuzz_sink += edl_csv_value(c, -1, 0) + edl_csv_value(c, nr, nc); /* out of range: NaN */
    edl_csv_free(c);
    return 1;
}

static int fuzz_table_one(const uint8_t *data, size_t size) {
    static char path[64];
    if (!path[0]) {
        snprintf(path, sizeof path, "/tmp/edl-fuzz-table-%ld.csv", (long)getpid());
    }
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    if (size) fwrite(data, 1, size, f);
    fclose(f);
    edl_log log = {fuzz_log_fn, NULL, 0};
    edl_table *t = edl_table_load(path, &log);
    unlink(path);
    if (!t) return 0;
    int nx = edl_table_nx(t), ny = edl_table_ny(t), dims = edl_table_dims(t);
    const double *x = edl_table_x(t), *y = edl_table_y(t), *z = edl_table_z(t);
    if (nx < 2 || (dims == 2) != (ny >= 2) || !x || !z) abort();
    double y0 = dims == 2 ? y[0] : 0, y1 = dims == 2 ? y[ny - 1] : 0;
    const double qx[] = {x[0], x[nx - 1], 0.5 * (x[0] + x[nx - 1]), x[0] - 1, x[nx - 1] + 1, NAN, -INFINITY};
    const double qy[] = {y0, y1, 0.5 * (y0 + y1), y0 - 1, y1 + 1, NAN, INFINITY};
    for (int i = 0; i < 7; i++)
        for (int j = 0; j < 7; j++) {
            double v = dims == 1 ? edl_table_eval1(t, qx[i]) : edl_table_eval2(t, qx[i], qy[j]);
            /* inside the axes a table of finite values interpolates finitely
             * (unless the interpolation itself overflows) */
            if (i < 3 && j < 3 && isnan(v)) abort();
            fuzz_sink += v + edl_table_outside(t, qx[i], qy[j]);
        }
    /* grid points come back exactly */
    if (dims == 1 && edl_table_eval1(t, x[nx - 1]) != z[nx - 1]) abort();
    if (dims == 2 && edl_table_eval2(t, x[nx - 1], y[ny - 1]) != z[(size_t)nx * (size_t)ny - 1]) abort();
    edl_table_free(t);
    return 1;
}

static edl_registry *fuzz_reg_;
static void fuzz_registry_free(void) { edl_registry_free(fuzz_reg_); }

static edl_registry *fuzz_registry(void) {
    static edl_log quiet = {NULL, NULL, 0};
    if (!fuzz_reg_) {
        const char *b = getenv("EDL_BUILD");
        char dir[512];
        snprintf(dir, sizeof dir, "%s/plugins", b && *b ? b : "build");
        fuzz_reg_ = edl_registry_create(&quiet);
        edl_registry_load_dir(fuzz_reg_, dir);
        if (edl_registry_count(fuzz_reg_) == 0) {
            fprintf(stderr, "fuzz: no plugins in %s (run make build)\n", dir);
            exit(2);
        }
        atexit(fuzz_registry_free); /* a leak check then sees only what parsing leaks */
    }
    return fuzz_reg_;
}

static int fuzz_model_one(const uint8_t *data, size_t size) {
    edl_log log = {fuzz_log_fn, NULL, 0};
    edl_model *m = edl_model_parse((const char *)data, size, "fuzz.yaml", "tests/fuzz",
                                   fuzz_registry(), &log);
    if (!m) return 0;
    fuzz_sink += edl_model_ncomponents(m) + edl_model_ninputs(m) + edl_model_noutputs(m);
    for (int i = 0; i < edl_model_ncomponents(m); i++) {
        const char *name = edl_model_component_name(m, i);
        const edl_component_desc *d = edl_model_component_desc(m, i);
        if (edl_model_find_component(m, name) != i || !d) abort();
        for (uint32_t k = 0; k < d->nparams; k++) {
            char path[600];
            double v;
            snprintf(path, sizeof path, "%s.%s", name, d->params[k].symbol);
            if (d->params[k].type == EDL_PARAM_REAL) {
                if (edl_model_get_param(m, path, &v)) abort();
                if (!(v >= d->params[k].min && v <= d->params[k].max)) abort();
            } else
                fuzz_sink += edl_model_get_string(m, path) != NULL;
        }
    }
    for (int i = 0; i < edl_model_ninputs(m); i++) {
        double v;
        fuzz_sink += (double)strlen(edl_model_input_name(m, i)) + edl_model_input_default(m, i, &v);
    }
    for (int i = 0; i < edl_model_noutputs(m); i++)
        if (edl_model_find_output(m, edl_model_output_name(m, i)) < 0) abort();
    edl_model_write(m, "/dev/null", &log);
    edl_model_free(m);
    return 1;
}
#endif

/* edl-calibrate — transient parameter calibration against measured data
 * (docs/calibration-file.md):
 *   edl-calibrate CALIB.yaml [--out-model NEW.yaml] [--report-json R.json]
 *                 [--report-md R.md] [--figures DIR] [--quiet]
 * The calibration file names the model, the measured data (time, the model
 * inputs, measured signals named like model outputs), the parameters to tune
 * with their start values and bounds, the signals and their weights, the
 * calibration and validation windows, the NLopt algorithm and its stopping
 * rules.  Objective: the weighted mean of the signals' NRMSE over the
 * calibration window, NRMSE = RMSE / standard deviation of the measured
 * signal over that window.  Every evaluation simulates the window from the
 * steady state of its first row; a failed simulation scores a large finite
 * penalty.  The optimiser works in scaled coordinates (bounds -> [0, 1],
 * logarithmic where asked).
 * Exit: 0 ok; 1 bad input (calibration file, model, data) or an output that
 * could not be written; 2 usage; 4 no evaluation succeeded; 130 interrupted
 * (SIGINT/SIGTERM: the best parameters so far are still written). */
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <nlopt.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <yaml.h>
#include "tool.h"

#define PROG "edl-calibrate"
#define PENALTY 1000.0          /* objective of a failed simulation (+ PENALTY x unsimulated fraction) */
#define SETTLE_TOL 1e-9         /* settling run: max |dx/dt| / nominal [1/s] of the dynamic states */
#define SETTLE_MAX 1.0e6        /* settling run: give up after this much simulated time [s] */
#define THIN_TOL 1e-8           /* input rows collinear within this fraction of the column's magnitude are dropped */

/* ---- small helpers ------------------------------------------------------ */
static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static char *xstrdup(const char *s) {
    char *d = malloc(strlen(s) + 1);
    if (!d) { fprintf(stderr, PROG ": out of memory\n"); exit(1); }
    return strcpy(d, s);
}

static void *xcalloc(size_t n, size_t sz) {
    void *p = calloc(n ? n : 1, sz ? sz : 1);
    if (!p) { fprintf(stderr, PROG ": out of memory\n"); exit(1); }
    return p;
}

static char *path_rel(const char *base_file, const char *p) {
    if (p[0] == '/') return xstrdup(p);
    const char *s = strrchr(base_file, '/');
    if (!s) return xstrdup(p);
    size_t n = (size_t)(s - base_file);
    char *r = xcalloc(n + strlen(p) + 2, 1);
    memcpy(r, base_file, n);
    r[n] = '/';
    strcpy(r + n + 1, p);
    return r;
}

/* A log sink that keeps the last error line (evaluations run quietly). */
typedef struct { char last[512]; int n; } quiet_sink;
static void quiet_fn(void *user, edl_log_level level, const char *msg) {
    quiet_sink *q = user;
    if (level >= EDL_LOG_ERROR && q->n++ == 0) snprintf(q->last, sizeof q->last, "%s", msg);
}

/* ---- the calibration file ------------------------------------------------ */
typedef struct {
    char *name;
    int line;
    double start, lower, upper, final;
    int log, has_start;
} cparam;

typedef struct {
    char *name;
    int line;
    double weight;
    int out;  /* model output index */
    int col;  /* data column */
} csignal;

typedef struct {
    double t0, t1;
    int given, line, i0, i1; /* data rows i0..i1 inside */
    int present;
} cwindow;

typedef enum { INIT_STEADY, INIT_GIVEN, INIT_FILE } init_kind;

typedef struct {
    const char *file;
    char *model_path, *data_path, *init_file;
    int model_line, data_line, init_line;
    cparam *p;
    int np;
    csignal *sg;
    int ns;
    cwindow cal, val;
    int windows_line;
    nlopt_algorithm alg;
    const char *alg_name;
    int max_evals;
    double xtol_rel, ftol_rel, max_time, initial_step;
    init_kind init;
    double rtol, atol, max_step;
    int errors;
} calib;

#define CERR(c, line, ...)                                                       \
    do {                                                                         \
        char m_[1200];                                                           \
        snprintf(m_, sizeof m_, __VA_ARGS__);                                    \
        fprintf(stderr, PROG ": %s:%d: %s\n", (c)->file, (line), m_);            \
        (c)->errors++;                                                           \
    } while (0)

typedef struct { yaml_document_t doc; calib *c; } ydoc;

static yaml_node_t *ynode(ydoc *y, int id) { return yaml_document_get_node(&y->doc, id); }
static int yline(const yaml_node_t *n) { return n ? (int)n->start_mark.line + 1 : 0; }
static const char *yscalar(const yaml_node_t *n) {
    return n && n->type == YAML_SCALAR_NODE ? (const char *)n->data.scalar.value : NULL;
}

static int parse_num(const char *s, double *v) {
    if (!s || !*s) return -1;
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    while (*end == ' ') end++;
    return (*end || errno == ERANGE || !isfinite(*v)) ? -1 : 0;
}

static int get_num(ydoc *y, yaml_node_t *n, const char *what, double *v) {
    if (parse_num(yscalar(n), v)) {
        CERR(y->c, yline(n), "%s: expected a number, got '%s'", what, yscalar(n) ? yscalar(n) : "(not a scalar)");
        return -1;
    }
    return 0;
}

static int get_bool(ydoc *y, yaml_node_t *n, const char *what, int *v) {
    const char *s = yscalar(n);
    if (s && (!strcmp(s, "true") || !strcmp(s, "yes") || !strcmp(s, "on") || !strcmp(s, "True"))) { *v = 1; return 0; }
    if (s && (!strcmp(s, "false") || !strcmp(s, "no") || !strcmp(s, "off") || !strcmp(s, "False"))) { *v = 0; return 0; }
    CERR(y->c, yline(n), "%s: expected true or false, got '%s'", what, s ? s : "(not a scalar)");
    return -1;
}

static void parse_parameters(ydoc *y, yaml_node_t *map) {
    calib *c = y->c;
    if (map->type != YAML_MAPPING_NODE) {
        CERR(c, yline(map), "parameters: expected a mapping 'component.parameter: {start, lower, upper, log}'");
        return;
    }
    size_t n = (size_t)(map->data.mapping.pairs.top - map->data.mapping.pairs.start);
    c->p = xcalloc(n, sizeof *c->p);
    for (yaml_node_pair_t *pr = map->data.mapping.pairs.start; pr < map->data.mapping.pairs.top; pr++) {
        yaml_node_t *kn = ynode(y, pr->key), *vn = ynode(y, pr->value);
        cparam *p = &c->p[c->np];
        p->name = xstrdup(yscalar(kn) ? yscalar(kn) : "?");
        p->line = yline(kn);
        for (int i = 0; i < c->np; i++)
            if (!strcmp(c->p[i].name, p->name)) CERR(c, p->line, "parameter '%s' is listed twice", p->name);
        c->np++;
        if (vn->type != YAML_MAPPING_NODE) {
            CERR(c, yline(vn), "parameter '%s': expected a mapping {start, lower, upper, log}", p->name);
            continue;
        }
        int has_lo = 0, has_hi = 0, unknown = 0;
        for (yaml_node_pair_t *q = vn->data.mapping.pairs.start; q < vn->data.mapping.pairs.top; q++) {
            const char *k = yscalar(ynode(y, q->key));
            yaml_node_t *v = ynode(y, q->value);
            char what[300];
            snprintf(what, sizeof what, "parameter '%s' %s", p->name, k ? k : "?");
            if (k && !strcmp(k, "start")) p->has_start = !get_num(y, v, what, &p->start);
            else if (k && !strcmp(k, "lower")) has_lo = !get_num(y, v, what, &p->lower);
            else if (k && !strcmp(k, "upper")) has_hi = !get_num(y, v, what, &p->upper);
            else if (k && !strcmp(k, "log")) get_bool(y, v, what, &p->log);
            else {
                CERR(c, yline(ynode(y, q->key)), "parameter '%s': unknown key '%s' (expected start, lower, upper, log)", p->name, k ? k : "?");
                unknown = 1;
            }
        }
        if (unknown) continue; /* a misspelt key: its message says what was expected */
        if (!has_lo) CERR(c, yline(vn), "parameter '%s': missing key 'lower'", p->name);
        if (!has_hi) CERR(c, yline(vn), "parameter '%s': missing key 'upper'", p->name);
        if (has_lo && has_hi && !(p->lower < p->upper))
            CERR(c, yline(vn), "parameter '%s': lower %g must be below upper %g", p->name, p->lower, p->upper);
        else if (has_lo && p->log && !(p->lower > 0))
            CERR(c, yline(vn), "parameter '%s': log scaling needs lower > 0 (got %g)", p->name, p->lower);
    }
    if (c->np == 0) CERR(c, yline(map), "parameters: nothing to tune");
}

static void parse_signals(ydoc *y, yaml_node_t *map) {
    calib *c = y->c;
    if (map->type != YAML_MAPPING_NODE) {
        CERR(c, yline(map), "signals: expected a mapping 'SIGNAL: weight' or 'SIGNAL: {weight: W}'");
        return;
    }
    size_t n = (size_t)(map->data.mapping.pairs.top - map->data.mapping.pairs.start);
    c->sg = xcalloc(n, sizeof *c->sg);
    for (yaml_node_pair_t *pr = map->data.mapping.pairs.start; pr < map->data.mapping.pairs.top; pr++) {
        yaml_node_t *kn = ynode(y, pr->key), *vn = ynode(y, pr->value);
        csignal *s = &c->sg[c->ns++];
        s->name = xstrdup(yscalar(kn) ? yscalar(kn) : "?");
        s->line = yline(kn);
        s->weight = 1.0;
        char what[300];
        snprintf(what, sizeof what, "signal '%s' weight", s->name);
        if (vn->type == YAML_SCALAR_NODE) {
            if (yscalar(vn)[0]) get_num(y, vn, what, &s->weight);
        } else if (vn->type == YAML_MAPPING_NODE) {
            for (yaml_node_pair_t *q = vn->data.mapping.pairs.start; q < vn->data.mapping.pairs.top; q++) {
                const char *k = yscalar(ynode(y, q->key));
                if (k && !strcmp(k, "weight")) get_num(y, ynode(y, q->value), what, &s->weight);
                else CERR(c, yline(ynode(y, q->key)), "signal '%s': unknown key '%s' (expected weight)", s->name, k ? k : "?");
            }
        } else CERR(c, yline(vn), "signal '%s': expected a weight or {weight: W}", s->name);
        if (!(s->weight > 0)) CERR(c, yline(vn), "signal '%s': the weight must be > 0 (got %g)", s->name, s->weight);
    }
    if (c->ns == 0) CERR(c, yline(map), "signals: no measured signal named");
    if (c->ns > 64) CERR(c, yline(map), "signals: at most 64 signals (got %d)", c->ns);
}

static void parse_window(ydoc *y, yaml_node_t *v, const char *name, cwindow *w) {
    w->line = yline(v);
    int n = v->type == YAML_SEQUENCE_NODE ? (int)(v->data.sequence.items.top - v->data.sequence.items.start) : 0;
    if (n != 2) {
        CERR(y->c, yline(v), "windows: %s: expected [t_start, t_end] in seconds", name);
        return;
    }
    char what[100];
    snprintf(what, sizeof what, "windows: %s", name);
    if (get_num(y, ynode(y, v->data.sequence.items.start[0]), what, &w->t0) ||
        get_num(y, ynode(y, v->data.sequence.items.start[1]), what, &w->t1)) return;
    if (!(w->t1 > w->t0)) { CERR(y->c, yline(v), "windows: %s: the end %g s must be after the start %g s", name, w->t1, w->t0); return; }
    w->given = 1;
}

static int parse_algorithm(calib *c, const char *s, int line) {
    static const struct { const char *name; nlopt_algorithm a; } algs[] = {
        {"LN_NELDERMEAD", NLOPT_LN_NELDERMEAD}, {"LN_SBPLX", NLOPT_LN_SBPLX}, {"LN_BOBYQA", NLOPT_LN_BOBYQA}};
    const char *t = s && !strncmp(s, "NLOPT_", 6) ? s + 6 : s;
    for (size_t i = 0; t && i < sizeof algs / sizeof algs[0]; i++)
        if (!strcmp(t, algs[i].name)) { c->alg = algs[i].a; c->alg_name = algs[i].name; return 0; }
    CERR(c, line, "algorithm: expected LN_NELDERMEAD, LN_SBPLX or LN_BOBYQA, got '%s'", s ? s : "(not a scalar)");
    return -1;
}

static void parse_stop(ydoc *y, yaml_node_t *map) {
    calib *c = y->c;
    if (map->type != YAML_MAPPING_NODE) { CERR(c, yline(map), "stop: expected a mapping {max_evals, xtol_rel, ftol_rel, max_time}"); return; }
    for (yaml_node_pair_t *q = map->data.mapping.pairs.start; q < map->data.mapping.pairs.top; q++) {
        const char *k = yscalar(ynode(y, q->key));
        yaml_node_t *v = ynode(y, q->value);
        double d;
        char what[100];
        snprintf(what, sizeof what, "stop: %s", k ? k : "?");
        if (!k || (strcmp(k, "max_evals") && strcmp(k, "xtol_rel") && strcmp(k, "ftol_rel") && strcmp(k, "max_time"))) {
            CERR(c, yline(ynode(y, q->key)), "stop: unknown key '%s' (expected max_evals, xtol_rel, ftol_rel, max_time)", k ? k : "?");
            continue;
        }
        if (get_num(y, v, what, &d)) continue;
        if (d < 0) { CERR(c, yline(v), "%s must be >= 0 (got %g)", what, d); continue; }
        if (!strcmp(k, "max_evals")) {
            if (d != floor(d) || d > 1e9) { CERR(c, yline(v), "stop: max_evals: expected a whole number, got %g", d); continue; }
            c->max_evals = (int)d;
        } else if (!strcmp(k, "xtol_rel")) c->xtol_rel = d;
        else if (!strcmp(k, "ftol_rel")) c->ftol_rel = d;
        else c->max_time = d;
    }
}

static void parse_simulation(ydoc *y, yaml_node_t *map) {
    calib *c = y->c;
    if (map->type != YAML_MAPPING_NODE) { CERR(c, yline(map), "simulation: expected a mapping {rtol, atol, max_step}"); return; }
    for (yaml_node_pair_t *q = map->data.mapping.pairs.start; q < map->data.mapping.pairs.top; q++) {
        const char *k = yscalar(ynode(y, q->key));
        yaml_node_t *v = ynode(y, q->value);
        char what[100];
        snprintf(what, sizeof what, "simulation: %s", k ? k : "?");
        double d;
        double *dst = !k ? NULL : !strcmp(k, "rtol") ? &c->rtol : !strcmp(k, "atol") ? &c->atol
                                : !strcmp(k, "max_step") ? &c->max_step : NULL;
        if (!dst) { CERR(c, yline(ynode(y, q->key)), "simulation: unknown key '%s' (expected rtol, atol, max_step)", k ? k : "?"); continue; }
        if (get_num(y, v, what, &d)) continue;
        if (d < 0 || (dst != &c->max_step && d == 0)) { CERR(c, yline(v), "%s must be > 0 (got %g)", what, d); continue; }
        *dst = d;
    }
}

/* Reads the calibration file (structure only; names are checked against the
 * model and the data in check_calib).  Returns 0, or -1 with errors printed. */
static int parse_calib(calib *c, const char *path) {
    memset(c, 0, sizeof *c);
    c->file = path;
    c->alg = NLOPT_LN_NELDERMEAD;
    c->alg_name = "LN_NELDERMEAD";
    c->max_evals = 500;
    c->xtol_rel = 1e-4;
    c->ftol_rel = 1e-7;
    c->max_time = 0;
    c->initial_step = 0.1;
    c->rtol = 1e-6;
    c->atol = 1e-6;
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, PROG ": %s: cannot open calibration file: %s\n", path, strerror(errno)); return -1; }
    ydoc y = {.c = c};
    yaml_parser_t p;
    yaml_parser_initialize(&p);
    yaml_parser_set_input_file(&p, f);
    if (!yaml_parser_load(&p, &y.doc)) {
        fprintf(stderr, PROG ": %s:%d: YAML: %s %s\n", path, (int)p.problem_mark.line + 1,
                p.problem ? p.problem : "syntax error", p.context ? p.context : "");
        yaml_parser_delete(&p);
        fclose(f);
        return -1;
    }
    yaml_parser_delete(&p);
    fclose(f);
    yaml_node_t *root = yaml_document_get_root_node(&y.doc);
    if (!root || root->type != YAML_MAPPING_NODE) {
        CERR(c, 1, "a calibration file is a mapping with 'model', 'data', 'parameters' and 'signals'");
        yaml_document_delete(&y.doc);
        return -1;
    }
    yaml_node_t *sec_par = NULL, *sec_sig = NULL;
    for (yaml_node_pair_t *pr = root->data.mapping.pairs.start; pr < root->data.mapping.pairs.top; pr++) {
        yaml_node_t *kn = ynode(&y, pr->key), *v = ynode(&y, pr->value);
        const char *k = yscalar(kn);
        int line = yline(kn);
        if (!k) { CERR(c, line, "expected a key"); continue; }
        if (!strcmp(k, "model") || !strcmp(k, "data")) {
            if (!yscalar(v) || !yscalar(v)[0]) { CERR(c, yline(v), "%s: expected a file name", k); continue; }
            if (k[0] == 'm') { c->model_path = path_rel(path, yscalar(v)); c->model_line = yline(v); }
            else { c->data_path = path_rel(path, yscalar(v)); c->data_line = yline(v); }
        } else if (!strcmp(k, "parameters")) sec_par = v;
        else if (!strcmp(k, "signals")) sec_sig = v;
        else if (!strcmp(k, "windows")) {
            c->windows_line = line;
            if (v->type != YAML_MAPPING_NODE) { CERR(c, yline(v), "windows: expected a mapping {calibration: [t0, t1], validation: [t0, t1]}"); continue; }
            for (yaml_node_pair_t *q = v->data.mapping.pairs.start; q < v->data.mapping.pairs.top; q++) {
                const char *wk = yscalar(ynode(&y, q->key));
                if (wk && !strcmp(wk, "calibration")) parse_window(&y, ynode(&y, q->value), "calibration", &c->cal);
                else if (wk && !strcmp(wk, "validation")) parse_window(&y, ynode(&y, q->value), "validation", &c->val);
                else CERR(c, yline(ynode(&y, q->key)), "windows: unknown key '%s' (expected calibration, validation)", wk ? wk : "?");
            }
        } else if (!strcmp(k, "initial")) {
            const char *s = yscalar(v);
            c->init_line = yline(v);
            if (s && !strcmp(s, "steady")) c->init = INIT_STEADY;
            else if (s && !strcmp(s, "given")) c->init = INIT_GIVEN;
            else if (s && s[0]) { c->init = INIT_FILE; c->init_file = path_rel(path, s); }
            else CERR(c, yline(v), "initial: expected steady, given or a states CSV file");
        } else if (!strcmp(k, "algorithm")) parse_algorithm(c, yscalar(v), yline(v));
        else if (!strcmp(k, "stop")) parse_stop(&y, v);
        else if (!strcmp(k, "initial_step")) {
            double d;
            if (!get_num(&y, v, "initial_step", &d)) {
                if (d > 0 && d <= 1) c->initial_step = d;
                else CERR(c, yline(v), "initial_step: expected a step in scaled coordinates in (0, 1], got %g", d);
            }
        } else if (!strcmp(k, "simulation")) parse_simulation(&y, v);
        else if (!strcmp(k, "description")) { /* free text */ }
        else CERR(c, line, "unknown key '%s' (expected model, data, parameters, signals, windows, initial, algorithm, stop, initial_step, simulation, description)", k);
    }
    if (!c->model_path) CERR(c, 1, "missing key 'model' (the model file)");
    if (!c->data_path) CERR(c, 1, "missing key 'data' (the measured data CSV)");
    if (!sec_par) CERR(c, 1, "missing key 'parameters' (what to tune)");
    else parse_parameters(&y, sec_par);
    if (!sec_sig) CERR(c, 1, "missing key 'signals' (the measured signals and their weights)");
    else parse_signals(&y, sec_sig);
    yaml_document_delete(&y.doc);
    return c->errors ? -1 : 0;
}

/* Names against the model and the data, bounds against the descriptors,
 * windows against the data's time span. */
static int check_calib(calib *c, edl_model *m, const edl_csv *data) {
    for (int i = 0; i < c->np; i++) {
        cparam *p = &c->p[i];
        const char *dot = strrchr(p->name, '.');
        int ci = -1;
        if (dot) {
            char comp[256];
            snprintf(comp, sizeof comp, "%.*s", (int)(dot - p->name), p->name);
            ci = edl_model_find_component(m, comp);
        }
        if (ci < 0) {
            CERR(c, p->line, "unknown parameter '%s': the model has no component '%.*s' (expected component.parameter)",
                 p->name, dot ? (int)(dot - p->name) : (int)strlen(p->name), p->name);
            continue;
        }
        const edl_component_desc *d = edl_model_component_desc(m, ci);
        const edl_param_desc *pd = NULL;
        for (uint32_t j = 0; j < d->nparams; j++)
            if (!strcmp(d->params[j].symbol, dot + 1)) pd = &d->params[j];
        if (!pd || pd->type != EDL_PARAM_REAL) {
            char list[800] = "";
            for (uint32_t j = 0; j < d->nparams; j++)
                if (d->params[j].type == EDL_PARAM_REAL && strlen(list) + strlen(d->params[j].symbol) + 3 < sizeof list) {
                    if (list[0]) strcat(list, ", ");
                    strcat(list, d->params[j].symbol);
                }
            CERR(c, p->line, "unknown parameter '%s': %s '%s' (%s) has %s '%s'; its real parameters are %s", p->name,
                 "component", edl_model_component_name(m, ci), d->id, pd ? "a text parameter" : "no parameter",
                 dot + 1, list);
            continue;
        }
        if (!p->has_start) edl_model_get_param(m, p->name, &p->start);
        if (p->lower < pd->min || p->upper > pd->max)
            CERR(c, p->line, "parameter '%s': bounds [%g, %g] exceed the component's range [%g, %g] %s", p->name,
                 p->lower, p->upper, pd->min, pd->max, pd->unit);
        if (!(p->start >= p->lower && p->start <= p->upper))
            CERR(c, p->line, "parameter '%s': start %g is outside the bounds [%g, %g]%s", p->name, p->start, p->lower,
                 p->upper, p->has_start ? "" : " (start taken from the model file)");
    }
    int nd = edl_csv_nrows(data);
    for (int i = 0; i < c->ns; i++) {
        csignal *s = &c->sg[i];
        s->out = edl_model_find_output(m, s->name);
        if (s->out < 0) {
            char list[800] = "";
            for (int j = 0; j < edl_model_noutputs(m); j++)
                if (strlen(list) + strlen(edl_model_output_name(m, j)) + 3 < sizeof list) {
                    if (list[0]) strcat(list, ", ");
                    strcat(list, edl_model_output_name(m, j));
                }
            CERR(c, s->line, "signal '%s' is not an output of the model %s (its outputs: %s)", s->name, c->model_path, list);
        }
        s->col = edl_csv_find(data, s->name);
        if (s->col < 0 && s->out >= 0) CERR(c, s->line, "signal '%s': the data %s has no column '%s'", s->name, c->data_path, s->name);
    }
    for (int i = 0; i < edl_model_ninputs(m); i++) {
        double v;
        if (edl_csv_find(data, edl_model_input_name(m, i)) < 0 && !edl_model_input_default(m, i, &v))
            CERR(c, c->data_line, "the data %s has no column for the model input '%s' (and the input has no default)",
                 c->data_path, edl_model_input_name(m, i));
    }
    if (nd < 2) { CERR(c, c->data_line, "the data %s has fewer than 2 rows", c->data_path); return -1; }
    const double *t = edl_csv_col(data, 0);
    double tf = t[0], tl = t[nd - 1], eps = 1e-9 * (fabs(tf) + fabs(tl) + 1);
    if (!c->cal.given) {
        c->cal.t0 = tf;
        c->cal.t1 = fmin(tf + 600.0, tl);
        c->cal.line = c->windows_line ? c->windows_line : 1;
    }
    if (!c->val.given) {
        c->val.t0 = c->cal.t1;
        c->val.t1 = tl;
        c->val.line = c->cal.line;
    }
    c->cal.present = 1;
    c->val.present = c->val.given || c->val.t1 > c->val.t0 + eps;
    cwindow *ws[2] = {&c->cal, &c->val};
    const char *wn[2] = {"calibration", "validation"};
    for (int k = 0; k < 2; k++) {
        cwindow *w = ws[k];
        if (!w->present) continue;
        if (w->t0 < tf - eps || w->t1 > tl + eps) {
            CERR(c, w->line, "%s window [%g, %g] s is outside the data (%g to %g s in %s)", wn[k], w->t0, w->t1, tf, tl, c->data_path);
            continue;
        }
        w->i0 = -1;
        for (int r = 0; r < nd; r++)
            if (t[r] >= w->t0 - eps && t[r] <= w->t1 + eps) { if (w->i0 < 0) w->i0 = r; w->i1 = r; }
        if (w->i0 < 0 || w->i1 - w->i0 < 1)
            CERR(c, w->line, "%s window [%g, %g] s holds fewer than 2 samples of %s", wn[k], w->t0, w->t1, c->data_path);
    }
    /* the normalisation must exist */
    for (int k = 0; k < 2 && !c->errors; k++) {
        cwindow *w = ws[k];
        if (!w->present) continue;
        for (int i = 0; i < c->ns; i++) {
            const double *y = edl_csv_col(data, c->sg[i].col);
            double mean = 0, var = 0;
            int n = w->i1 - w->i0 + 1;
            for (int r = w->i0; r <= w->i1; r++) mean += y[r];
            mean /= n;
            for (int r = w->i0; r <= w->i1; r++) var += (y[r] - mean) * (y[r] - mean);
            if (!(var > 0))
                CERR(c, c->sg[i].line, "signal '%s' is constant over the %s window: NRMSE (RMSE / standard deviation) is undefined",
                     c->sg[i].name, wn[k]);
        }
    }
    if (c->init == INIT_FILE && access(c->init_file, R_OK))
        CERR(c, c->init_line, "initial: cannot read the states file %s", c->init_file);
    return c->errors ? -1 : 0;
}

/* ---- the cycle: model inputs of the data, collinear rows dropped -------- */
static edl_csv *thin_cycle(const edl_model *m, const edl_csv *data, int *kept) {
    int nd = edl_csv_nrows(data), nin = 0;
    int *cols = xcalloc((size_t)edl_model_ninputs(m) + 1, sizeof(int));
    for (int i = 0; i < edl_model_ninputs(m); i++) {
        int col = edl_csv_find(data, edl_model_input_name(m, i));
        if (col >= 0) cols[nin++] = col;
    }
    const double *t = edl_csv_col(data, 0);
    double *tol = xcalloc((size_t)nin + 1, sizeof(double));
    for (int k = 0; k < nin; k++) {
        const double *u = edl_csv_col(data, cols[k]);
        double mx = 0;
        for (int r = 0; r < nd; r++) mx = fmax(mx, fabs(u[r]));
        tol[k] = THIN_TOL * mx;
    }
    char *keep = xcalloc((size_t)nd, 1);
    keep[0] = keep[nd - 1] = 1;
    int last = 0;
    for (int r = 1; r < nd - 1; r++) {
        /* drop r if every row from last+1 to r lies on the line last -> r+1 */
        int ok = 1;
        for (int k = 0; k < nin && ok; k++) {
            const double *u = edl_csv_col(data, cols[k]);
            for (int j = last + 1; j <= r && ok; j++) {
                double f = (t[j] - t[last]) / (t[r + 1] - t[last]);
                if (fabs(u[last] + f * (u[r + 1] - u[last]) - u[j]) > tol[k]) ok = 0;
            }
        }
        if (!ok) { keep[r] = 1; last = r; }
    }
    size_t cap = 64 + (size_t)nd * (size_t)(nin + 1) * 26, len = 0;
    char *txt = xcalloc(cap, 1);
    len += (size_t)snprintf(txt + len, cap - len, "time");
    for (int k = 0; k < nin; k++) len += (size_t)snprintf(txt + len, cap - len, ",%s", edl_csv_header(data, cols[k]));
    len += (size_t)snprintf(txt + len, cap - len, "\n");
    *kept = 0;
    for (int r = 0; r < nd; r++) {
        if (!keep[r]) continue;
        (*kept)++;
        len += (size_t)snprintf(txt + len, cap - len, "%.17g", t[r]);
        for (int k = 0; k < nin; k++) len += (size_t)snprintf(txt + len, cap - len, ",%.17g", edl_csv_value(data, r, cols[k]));
        len += (size_t)snprintf(txt + len, cap - len, "\n");
    }
    edl_csv *cyc = edl_csv_parse(txt, len, edl_csv_name(data), &tool_log);
    free(txt); free(keep); free(tol); free(cols);
    return cyc;
}

/* ---- simulation of a window ------------------------------------------------- */
typedef struct {
    calib *c;
    edl_model *m;
    const edl_csv *data, *cyc;
    int ns;
    /* settling fallback */
    int lib_steady_failed, settle_notice;
    double *x_ref;
    unsigned char *acc;
    /* row collector */
    double *rt, *ry;
    int nrows, caprows;
    quiet_sink qs;
    edl_log qlog;
    long sims, sim_fail;
} runner;

static int collect(void *user, double t, const double *y, int ny) {
    runner *r = user;
    if (r->nrows == r->caprows) {
        r->caprows = r->caprows ? 2 * r->caprows : 1024;
        r->rt = realloc(r->rt, (size_t)r->caprows * sizeof(double));
        r->ry = realloc(r->ry, (size_t)r->caprows * (size_t)r->ns * sizeof(double));
        if (!r->rt || !r->ry) return -1;
    }
    r->rt[r->nrows] = t;
    for (int i = 0; i < r->ns; i++) r->ry[(size_t)r->nrows * r->ns + i] = y[r->c->sg[i].out];
    r->nrows++;
    return 0;
}

static void sim_opts(const calib *c, edl_sim_options *o, edl_init_mode mode) {
    edl_sim_options_default(o);
    o->rtol = c->rtol;
    o->atol = c->atol;
    o->max_step = c->max_step;
    o->init = mode;
}

/* Accumulators: flagged by the descriptor, or states nothing depends on
 * (a structurally empty column apart from a zero diagonal). */
static void find_accumulators(runner *r, edl_sim *s) {
    int n = edl_sim_nstates(s);
    r->acc = xcalloc((size_t)n, 1);
    const int *cp, *ri;
    edl_sim_pattern(s, &cp, &ri);
    double *J = xcalloc((size_t)n * (size_t)n, sizeof(double));
    int have_j = edl_sim_jacobian_dense(s, edl_sim_time(s), edl_sim_states(s), 1, J) == 0;
    for (int j = 0; j < n; j++) {
        const char *nm = edl_sim_state_name(s, j), *dot = strrchr(nm, '.');
        char comp[256];
        snprintf(comp, sizeof comp, "%.*s", (int)(dot - nm), nm);
        int ci = edl_model_find_component(r->m, comp);
        if (ci >= 0) {
            const edl_component_desc *d = edl_model_component_desc(r->m, ci);
            for (uint32_t k = 0; k < d->nstates; k++)
                if (!strcmp(d->states[k].symbol, dot + 1) && (d->states[k].flags & EDL_STATE_ACCUMULATOR)) r->acc[j] = 1;
        }
        if (r->acc[j] || !have_j) continue;
        int off = 0;
        for (int k = cp[j]; k < cp[j + 1]; k++) if (ri[k] != j) off = 1;
        if (!off && J[(size_t)j * n + j] == 0.0) r->acc[j] = 1;
    }
    free(J);
}

static double residual(runner *r, edl_sim *s, double *xd) {
    int n = edl_sim_nstates(s);
    if (edl_sim_rhs(s, edl_sim_time(s), edl_sim_states(s), xd)) return INFINITY;
    double res = 0;
    const double *nom = edl_sim_nominal(s);
    for (int i = 0; i < n; i++)
        if (!r->acc[i] && !(fabs(xd[i]) / nom[i] <= res)) res = fabs(xd[i]) / nom[i];
    return res;
}

/* Steady state by a settling run with the inputs held at their values at
 * t0 (from x_ref, the first settled state, when there is one).  0 and x. */
static int settle(runner *r, double t0, double *x) {
    edl_sim_options o;
    sim_opts(r->c, &o, EDL_INIT_GIVEN);
    edl_sim *s = edl_sim_create(r->m, &o, &r->qlog);
    if (!s) return -1;
    const double *t = edl_csv_col(r->cyc, 0);
    int nr = edl_csv_nrows(r->cyc), k = 0;
    while (k < nr - 2 && t[k + 1] <= t0) k++;
    double f = t[k + 1] > t[k] ? (t0 - t[k]) / (t[k + 1] - t[k]) : 0;
    f = f < 0 ? 0 : f > 1 ? 1 : f;
    for (int j = 1; j < edl_csv_ncols(r->cyc); j++) {
        double u0 = edl_csv_value(r->cyc, k, j), u1 = edl_csv_value(r->cyc, k + 1, j);
        edl_sim_set_input(s, edl_csv_header(r->cyc, j), u0 + f * (u1 - u0));
    }
    int n = edl_sim_nstates(s), rc = -1;
    if (r->x_ref) memcpy(edl_sim_states(s), r->x_ref, (size_t)n * sizeof(double));
    if (edl_sim_initialize(s, 0.0)) goto out;
    if (!r->acc) find_accumulators(r, s);
    double *xd = xcalloc((size_t)n, sizeof(double));
    double T = 0, chunk = 10;
    while (T < SETTLE_MAX && !tool_stop) {
        if (residual(r, s, xd) < SETTLE_TOL) { rc = 0; break; }
        T += chunk;
        if (edl_sim_advance(s, T)) break;
        chunk *= 2;
    }
    free(xd);
    if (!rc) {
        memcpy(x, edl_sim_states(s), (size_t)n * sizeof(double));
        if (!r->x_ref) {
            r->x_ref = xcalloc((size_t)n, sizeof(double));
            memcpy(r->x_ref, x, (size_t)n * sizeof(double));
        }
    }
out:
    edl_sim_free(s);
    return rc;
}

/* A simulation bound to the cycle and initialised at t0 per the calibration
 * file: the steady state (libedl's Newton; a settling run where that fails),
 * the given states or a states file.  NULL on failure. */
static edl_sim *start_sim(runner *r, double t0) {
    calib *c = r->c;
    edl_sim_options o;
    edl_sim *s = NULL;
    if (c->init == INIT_STEADY && !r->lib_steady_failed) {
        sim_opts(c, &o, EDL_INIT_STEADY);
        s = edl_sim_create(r->m, &o, &r->qlog);
        if (s && !edl_sim_bind_cycle(s, r->cyc) && !edl_sim_initialize(s, t0)) return s;
        edl_sim_free(s);
        s = NULL;
    }
    sim_opts(c, &o, EDL_INIT_GIVEN);
    if (c->init == INIT_STEADY) {
        double *x = NULL;
        s = edl_sim_create(r->m, &o, &r->qlog);
        if (!s) return NULL;
        x = xcalloc((size_t)edl_sim_nstates(s), sizeof(double));
        int ok = settle(r, t0, x) == 0;
        if (ok && !r->lib_steady_failed) {
            r->lib_steady_failed = 1;
            if (!r->settle_notice++)
                fprintf(stderr, PROG ": note: libedl's steady-state solver found no steady state at t = %g s; "
                        "initialising by a settling run at the inputs of that time instead (until |dx/dt|/nominal < %g 1/s)\n",
                        t0, SETTLE_TOL);
        }
        if (ok) memcpy(edl_sim_states(s), x, (size_t)edl_sim_nstates(s) * sizeof(double));
        free(x);
        if (!ok || edl_sim_bind_cycle(s, r->cyc) || edl_sim_initialize(s, t0)) { edl_sim_free(s); return NULL; }
        return s;
    }
    s = edl_sim_create(r->m, &o, &r->qlog);
    if (!s || edl_sim_bind_cycle(s, r->cyc) || (c->init == INIT_FILE && edl_sim_load_states(s, c->init_file)) ||
        edl_sim_initialize(s, t0)) {
        edl_sim_free(s);
        return NULL;
    }
    return s;
}

/* Simulate with the parameter values v over [t0, t1] and write the model's
 * signals at the data rows i0..i1 into y (ns x (i1-i0+1), signal-major).
 * Returns 0, -1 (failed; *done = simulated fraction) or 1 (interrupted). */
static int simulate(runner *r, const double *v, double t0, double t1, int i0, int i1, double *y, double *done,
                    volatile int *stop) {
    calib *c = r->c;
    *done = 0;
    for (int i = 0; i < c->np; i++)
        if (edl_model_set_param(r->m, c->p[i].name, v[i])) return -1;
    r->qs.n = 0;
    r->qs.last[0] = 0;
    r->sims++;
    edl_sim *s = start_sim(r, t0);
    if (!s) {
        if (stop && *stop) return 1;
        r->sim_fail++;
        return -1;
    }
    const double *td = edl_csv_col(r->data, 0);
    double dt = INFINITY;
    for (int k = i0; k < i1; k++) if (td[k + 1] - td[k] > 0) dt = fmin(dt, td[k + 1] - td[k]);
    dt = fmax(dt, (t1 - t0) / 2e6);
    r->nrows = 0;
    int rc = edl_sim_run(s, dt, t1, collect, r, stop);
    if (rc == 0 && r->nrows && edl_sim_time(s) > r->rt[r->nrows - 1])
        collect(r, edl_sim_time(s), edl_sim_outputs(s), edl_model_noutputs(r->m));
    double t_reached = edl_sim_time(s);
    edl_sim_free(s);
    if (rc == 1) return 1;
    if (rc != 0 || r->nrows == 0) {
        r->sim_fail++;
        *done = (t1 > t0) ? fmin(1, fmax(0, (t_reached - t0) / (t1 - t0))) : 0;
        return -1;
    }
    int n = i1 - i0 + 1, j = 0;
    for (int k = 0; k < n; k++) {
        double tk = td[i0 + k];
        while (j < r->nrows - 2 && r->rt[j + 1] < tk) j++;
        for (int i = 0; i < r->ns; i++) {
            double a = r->ry[(size_t)j * r->ns + i], val = a;
            if (r->nrows > 1) {
                double b = r->ry[(size_t)(j + 1) * r->ns + i], ta = r->rt[j], tb = r->rt[j + 1];
                double f = tb > ta ? (tk - ta) / (tb - ta) : 0;
                f = f < 0 ? 0 : f > 1 ? 1 : f;
                val = a + f * (b - a);
            }
            if (!isfinite(val)) { r->sim_fail++; return -1; }
            y[(size_t)i * n + k] = val;
        }
    }
    *done = 1;
    return 0;
}

/* RMSE and NRMSE of signal i over data rows i0..i1, y from row y0. */
static void errors_of(const runner *r, int i, int i0, int i1, const double *ysig, int y0, double *rmse, double *nrmse) {
    const double *ym = edl_csv_col(r->data, r->c->sg[i].col);
    int n = i1 - i0 + 1;
    double mean = 0, var = 0, se = 0;
    for (int k = i0; k <= i1; k++) mean += ym[k];
    mean /= n;
    for (int k = i0; k <= i1; k++) {
        var += (ym[k] - mean) * (ym[k] - mean);
        double e = ysig[k - y0] - ym[k];
        se += e * e;
    }
    *rmse = sqrt(se / n);
    *nrmse = *rmse / sqrt(var / n);
}

/* ---- the optimisation ------------------------------------------------------------ */
typedef struct {
    runner *r;
    calib *c;
    nlopt_opt opt;
    double *y;         /* ns x window samples */
    double *best_v, best_J;
    int have_best, nevals, quiet;
    /* history */
    double *hJ, *hbest, *hv;
    int hcap;
    const char *out_model;
    double last_write;
    int write_failed;
} optim;

static void to_param(const calib *c, const double *z, double *v) {
    for (int i = 0; i < c->np; i++) {
        const cparam *p = &c->p[i];
        double zz = z[i] < 0 ? 0 : z[i] > 1 ? 1 : z[i];
        v[i] = p->log ? exp(log(p->lower) + zz * (log(p->upper) - log(p->lower)))
                      : p->lower + zz * (p->upper - p->lower);
        if (v[i] < p->lower) v[i] = p->lower;
        if (v[i] > p->upper) v[i] = p->upper;
    }
}

static double to_scaled(const cparam *p, double v) {
    return p->log ? (log(v) - log(p->lower)) / (log(p->upper) - log(p->lower)) : (v - p->lower) / (p->upper - p->lower);
}

/* The objective of parameter values v on the calibration window; *ok = 0
 * when the simulation failed (penalty), -1 when interrupted. */
static double objective(optim *o, const double *v, int *ok) {
    calib *c = o->c;
    double done;
    int n = c->cal.i1 - c->cal.i0 + 1;
    int rc = simulate(o->r, v, c->cal.t0, c->cal.t1, c->cal.i0, c->cal.i1, o->y, &done, &tool_stop);
    if (rc == 1) { *ok = -1; return HUGE_VAL; }
    if (rc) { *ok = 0; return PENALTY * (2.0 - done); }
    double J = 0, W = 0;
    for (int i = 0; i < c->ns; i++) {
        double rmse, nrmse;
        errors_of(o->r, i, c->cal.i0, c->cal.i1, o->y + (size_t)i * n, c->cal.i0, &rmse, &nrmse);
        J += c->sg[i].weight * nrmse;
        W += c->sg[i].weight;
    }
    *ok = 1;
    return J / W;
}

static int write_model_atomic(edl_model *m, const calib *c, const double *v, const char *path) {
    for (int i = 0; i < c->np; i++) edl_model_set_param(m, c->p[i].name, v[i]);
    size_t n = strlen(path) + 8;
    char *tmp = xcalloc(n, 1);
    snprintf(tmp, n, "%s.tmp", path);
    int rc = edl_model_write(m, tmp, &tool_log);
    if (!rc && rename(tmp, path)) {
        fprintf(stderr, PROG ": %s: cannot write: %s\n", path, strerror(errno));
        rc = -1;
    }
    if (rc) remove(tmp);
    free(tmp);
    return rc;
}

static double nlopt_fn(unsigned nz, const double *z, double *grad, void *data) {
    optim *o = data;
    calib *c = o->c;
    double *v = xcalloc(nz, sizeof(double));
    to_param(c, z, v);
    int ok;
    double J = objective(o, v, &ok);
    if (ok < 0) {
        nlopt_force_stop(o->opt);
        free(v);
        return PENALTY * 10;
    }
    o->nevals++;
    if (o->nevals > o->hcap) {
        o->hcap = o->hcap ? 2 * o->hcap : 256;
        o->hJ = realloc(o->hJ, (size_t)o->hcap * sizeof(double));
        o->hbest = realloc(o->hbest, (size_t)o->hcap * sizeof(double));
        o->hv = realloc(o->hv, (size_t)o->hcap * (size_t)c->np * sizeof(double));
    }
    int improved = ok && (!o->have_best || J < o->best_J);
    if (improved) {
        o->best_J = J;
        o->have_best = 1;
        memcpy(o->best_v, v, nz * sizeof(double));
    }
    int k = o->nevals - 1;
    o->hJ[k] = J;
    o->hbest[k] = o->have_best ? o->best_J : J;
    memcpy(o->hv + (size_t)k * c->np, v, nz * sizeof(double));
    if (!o->quiet) {
        char line[2048];
        int len = snprintf(line, sizeof line, PROG ": eval %4d  J = %-12.6g best = %-12.6g", o->nevals, J, o->hbest[k]);
        for (int i = 0; i < c->np && len < (int)sizeof line - 80; i++)
            len += snprintf(line + len, sizeof line - (size_t)len, "  %s = %.6g", c->p[i].name, v[i]);
        if (!ok)
            snprintf(line + len, sizeof line - (size_t)len, "  (simulation failed%s%s)", o->r->qs.last[0] ? ": " : "",
                     o->r->qs.last);
        fprintf(stderr, "%s\n", line);
    }
    /* keep the model file at the best parameters so far (at most once a second) */
    if (improved && o->out_model && now_s() - o->last_write > 1.0) {
        if (write_model_atomic(o->r->m, c, o->best_v, o->out_model)) o->write_failed = 1;
        o->last_write = now_s();
    }
    if (tool_stop) nlopt_force_stop(o->opt);
    free(v);
    return J;
}

static const char *nlopt_result_text(nlopt_result r, int interrupted) {
    if (interrupted) return "interrupted";
    switch (r) {
    case NLOPT_SUCCESS: return "converged";
    case NLOPT_STOPVAL_REACHED: return "stopval reached";
    case NLOPT_FTOL_REACHED: return "converged (ftol_rel)";
    case NLOPT_XTOL_REACHED: return "converged (xtol_rel)";
    case NLOPT_MAXEVAL_REACHED: return "max_evals reached";
    case NLOPT_MAXTIME_REACHED: return "max_time reached";
    case NLOPT_FORCED_STOP: return "stopped";
    case NLOPT_ROUNDOFF_LIMITED: return "roundoff limited";
    case NLOPT_OUT_OF_MEMORY: return "out of memory";
    case NLOPT_INVALID_ARGS: return "invalid arguments";
    default: return "failed";
    }
}

/* ---- the report ------------------------------------------------------------------- */
typedef struct {
    int ok;               /* simulated */
    double *y;            /* ns x span samples */
    double rmse[2][64], nrmse[2][64], J[2];
} assess;

static void assess_run(runner *r, const calib *c, const double *v, int i0, int i1, double t0, double t1, assess *a,
                       volatile int *stop) {
    int n = i1 - i0 + 1;
    a->y = xcalloc((size_t)c->ns * (size_t)n, sizeof(double));
    double done;
    a->ok = simulate(r, v, t0, t1, i0, i1, a->y, &done, stop) == 0;
    if (!a->ok) return;
    const cwindow *ws[2] = {&c->cal, &c->val};
    for (int k = 0; k < 2; k++) {
        if (!ws[k]->present) continue;
        double J = 0, W = 0;
        for (int i = 0; i < c->ns && i < 64; i++) {
            /* the windows' rows inside the span's y: offset by i0 */
            double rm, nr;
            double *ys = a->y + (size_t)i * n;
            errors_of(r, i, ws[k]->i0, ws[k]->i1, ys, i0, &rm, &nr);
            a->rmse[k][i] = rm;
            a->nrmse[k][i] = nr;
            J += c->sg[i].weight * nr;
            W += c->sg[i].weight;
        }
        a->J[k] = J / W;
    }
}

static json_t *jnum(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static json_t *window_json(const cwindow *w) {
    return w->present ? json_pack("[f, f]", w->t0, w->t1) : json_null();
}

static json_t *errors_json(const calib *c, const assess *a, int k, int i) {
    const cwindow *w = k ? &c->val : &c->cal;
    if (!a->ok || !w->present) return json_null();
    return json_pack("{s:o, s:o}", "rmse", jnum(a->rmse[k][i]), "nrmse", jnum(a->nrmse[k][i]));
}

typedef struct {
    const char *calib_path, *out_model, *fig_dir;
    const char *status;
    int nlopt_rc, interrupted, evals, failed_evals;
    double wall_s, J_start, J_best;
    int have_best;
    const double *best_v;
} run_info;

static json_t *report_json(const calib *c, const optim *o, const run_info *ri, const assess *before,
                           const assess *after) {
    json_t *root = json_object();
    json_object_set_new(root, "tool", json_string(PROG));
    json_object_set_new(root, "calibration_file", json_string(ri->calib_path));
    json_object_set_new(root, "model", json_string(c->model_path));
    json_object_set_new(root, "data", json_string(c->data_path));
    json_object_set_new(root, "out_model", ri->out_model ? json_string(ri->out_model) : json_null());
    json_object_set_new(root, "algorithm", json_string(c->alg_name));
    json_object_set_new(root, "objective_definition",
                        json_string("weighted mean over the signals of NRMSE = RMSE / std(measured) over the calibration window"));
    json_object_set_new(root, "normalisation", json_string("std"));
    json_object_set_new(root, "stop", json_pack("{s:i, s:f, s:f, s:f}", "max_evals", c->max_evals, "xtol_rel",
                                                c->xtol_rel, "ftol_rel", c->ftol_rel, "max_time", c->max_time));
    json_object_set_new(root, "initial", json_string(c->init == INIT_STEADY ? "steady" : c->init == INIT_GIVEN ? "given" : c->init_file));
    json_object_set_new(root, "windows", json_pack("{s:o, s:o}", "calibration", window_json(&c->cal), "validation",
                                                   window_json(&c->val)));
    json_object_set_new(root, "status", json_string(ri->status));
    json_object_set_new(root, "nlopt_result", json_integer(ri->nlopt_rc));
    json_object_set_new(root, "interrupted", json_boolean(ri->interrupted));
    json_object_set_new(root, "evaluations", json_integer(ri->evals));
    json_object_set_new(root, "failed_evaluations", json_integer(ri->failed_evals));
    json_object_set_new(root, "wall_time_s", json_real(ri->wall_s));
    json_object_set_new(root, "objective", json_pack("{s:o, s:o}", "start", jnum(ri->J_start), "final",
                                                     ri->have_best ? jnum(ri->J_best) : json_null()));
    json_t *ps = json_array();
    for (int i = 0; i < c->np; i++) {
        const cparam *p = &c->p[i];
        double fin = ri->have_best ? ri->best_v[i] : p->start;
        json_array_append_new(ps, json_pack("{s:s, s:f, s:f, s:f, s:f, s:b, s:f}", "name", p->name, "start", p->start,
                                            "final", fin, "lower", p->lower, "upper", p->upper, "log", p->log,
                                            "change_rel", p->start != 0 ? fin / p->start - 1 : 0.0));
    }
    json_object_set_new(root, "parameters", ps);
    json_t *sg = json_array();
    for (int i = 0; i < c->ns; i++)
        json_array_append_new(sg, json_pack("{s:s, s:f, s:{s:o, s:o}, s:{s:o, s:o}}", "name", c->sg[i].name, "weight",
                                            c->sg[i].weight, "before", "calibration", errors_json(c, before, 0, i),
                                            "validation", errors_json(c, before, 1, i), "after", "calibration",
                                            errors_json(c, after, 0, i), "validation", errors_json(c, after, 1, i)));
    json_object_set_new(root, "signals", sg);
    json_object_set_new(root, "objective_windows",
                        json_pack("{s:{s:o, s:o}, s:{s:o, s:o}}", "before", "calibration",
                                  before->ok ? jnum(before->J[0]) : json_null(), "validation",
                                  before->ok && c->val.present ? jnum(before->J[1]) : json_null(), "after",
                                  "calibration", after->ok ? jnum(after->J[0]) : json_null(), "validation",
                                  after->ok && c->val.present ? jnum(after->J[1]) : json_null()));
    json_t *h = json_object(), *he = json_array(), *hj = json_array(), *hb = json_array(), *hp = json_array();
    for (int k = 0; k < o->nevals; k++) {
        json_array_append_new(he, json_integer(k + 1));
        json_array_append_new(hj, jnum(o->hJ[k]));
        json_array_append_new(hb, jnum(o->hbest[k]));
        json_t *row = json_array();
        for (int i = 0; i < c->np; i++) json_array_append_new(row, json_real(o->hv[(size_t)k * c->np + i]));
        json_array_append_new(hp, row);
    }
    json_object_set_new(h, "eval", he);
    json_object_set_new(h, "objective", hj);
    json_object_set_new(h, "best", hb);
    json_object_set_new(h, "parameters", hp);
    json_object_set_new(root, "history", h);
    return root;
}

static void md_err(FILE *f, const calib *c, const assess *a, int k, int i) {
    const cwindow *w = k ? &c->val : &c->cal;
    if (!a->ok || !w->present) fprintf(f, " - | - |");
    else fprintf(f, " %.4g | %.4g |", a->rmse[k][i], a->nrmse[k][i]);
}

static int report_md(const char *path, const calib *c, const optim *o, const run_info *ri, const assess *before,
                     const assess *after) {
    FILE *f = fopen(path, "w");
    if (!f) { fprintf(stderr, PROG ": %s: cannot write: %s\n", path, strerror(errno)); return -1; }
    fprintf(f, "# Calibration report: %s\n\n", ri->calib_path);
    fprintf(f, "- model: `%s`\n- data: `%s`\n", c->model_path, c->data_path);
    if (ri->out_model) fprintf(f, "- calibrated model written to `%s`\n", ri->out_model);
    fprintf(f, "- algorithm: NLopt %s in scaled coordinates (bounds mapped to [0, 1], logarithmic where marked), "
               "stopping at %d evaluations, xtol_rel %g, ftol_rel %g%s\n",
            c->alg_name, c->max_evals, c->xtol_rel, c->ftol_rel, c->max_time > 0 ? ", or the time limit" : "");
    fprintf(f, "- calibration window: %g to %g s (%d samples); validation window: ", c->cal.t0, c->cal.t1,
            c->cal.i1 - c->cal.i0 + 1);
    if (c->val.present) fprintf(f, "%g to %g s (%d samples)\n", c->val.t0, c->val.t1, c->val.i1 - c->val.i0 + 1);
    else fprintf(f, "none (no data after the calibration window)\n");
    fprintf(f, "- initial state of every simulation: %s\n",
            c->init == INIT_STEADY ? "the steady state at the inputs of the window's first row"
            : c->init == INIT_GIVEN ? "the states given by the model" : c->init_file);
    fprintf(f, "\nThe objective is the weighted mean over the signals of the normalised RMSE, NRMSE = RMSE / "
               "standard deviation of the measured signal over the calibration window (1 is no better than the "
               "signal's mean; the floor is the measurement noise).\n\n");
    fprintf(f, "## Result\n\n%s after %d evaluations (%d failed simulations) in %.1f s.  ", ri->status, ri->evals,
            ri->failed_evals, ri->wall_s);
    if (ri->have_best)
        fprintf(f, "The objective went from %.5g at the start to %.5g (%.1f %% lower).\n\n", ri->J_start, ri->J_best,
                isfinite(ri->J_start) && ri->J_start > 0 ? 100 * (1 - ri->J_best / ri->J_start) : 0.0);
    else fprintf(f, "No evaluation succeeded: the model file was not changed.\n\n");
    if (ri->interrupted)
        fprintf(f, "The run was interrupted: the parameters below are the best found until then.\n\n");
    fprintf(f, "| parameter | start | final | change | lower | upper | scale |\n|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < c->np; i++) {
        const cparam *p = &c->p[i];
        double fin = ri->have_best ? ri->best_v[i] : p->start;
        fprintf(f, "| `%s` | %.6g | %.6g | %+.1f %% | %g | %g | %s |\n", p->name, p->start, fin,
                p->start != 0 ? 100 * (fin / p->start - 1) : 0.0, p->lower, p->upper, p->log ? "log" : "linear");
    }
    fprintf(f, "\n## Errors before and after\n\n| signal | weight | window | RMSE before | NRMSE before | RMSE after | NRMSE after |\n"
               "|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < c->ns; i++)
        for (int k = 0; k < 2; k++) {
            if (k && !c->val.present) continue;
            fprintf(f, "| `%s` | %g | %s |", c->sg[i].name, c->sg[i].weight, k ? "validation" : "calibration");
            md_err(f, c, before, k, i);
            md_err(f, c, after, k, i);
            fprintf(f, "\n");
        }
    if (before->ok && after->ok && c->val.present)
        fprintf(f, "\nOn the validation window, which the optimiser never saw, the objective went from %.5g to %.5g%s.\n",
                before->J[1], after->J[1], after->J[1] < before->J[1] ? "" : " (no better: check the model or the data)");
    if (!before->ok || !after->ok)
        fprintf(f, "\nThe %s simulation over both windows did not complete: its errors are missing.\n",
                !before->ok ? "start" : "final");
    if (ri->fig_dir)
        fprintf(f, "\n## Figures\n\nMeasured against simulated before and after, per signal, and the objective history: "
                   "`%s/`.\n", ri->fig_dir);
    fprintf(f, "\n## Objective history\n\n| evaluation | objective | best so far |\n|---|---|---|\n");
    for (int k = 0; k < o->nevals; k++) {
        /* every evaluation that improved the best, and the last */
        if (k == 0 || k == o->nevals - 1 || o->hbest[k] < o->hbest[k - 1])
            fprintf(f, "| %d | %.6g | %.6g |\n", k + 1, o->hJ[k], o->hbest[k]);
    }
    int bad = ferror(f);
    if (fclose(f) || bad) { fprintf(stderr, PROG ": %s: write failed\n", path); return -1; }
    return 0;
}

static int write_timeseries(const char *path, const runner *r, const calib *c, int i0, int i1, const assess *before,
                            const assess *after) {
    FILE *f = fopen(path, "w");
    if (!f) { fprintf(stderr, PROG ": %s: cannot write: %s\n", path, strerror(errno)); return -1; }
    fprintf(f, "time");
    for (int i = 0; i < c->ns; i++)
        fprintf(f, ",%s_measured,%s_before,%s_after", c->sg[i].name, c->sg[i].name, c->sg[i].name);
    fprintf(f, "\n");
    int n = i1 - i0 + 1;
    for (int k = i0; k <= i1; k++) {
        fprintf(f, "%.10g", edl_csv_value(r->data, k, 0));
        for (int i = 0; i < c->ns; i++) {
            fprintf(f, ",%.10g", edl_csv_value(r->data, k, c->sg[i].col));
            if (before->ok) fprintf(f, ",%.10g", before->y[(size_t)i * n + (k - i0)]); else fprintf(f, ",nan");
            if (after->ok) fprintf(f, ",%.10g", after->y[(size_t)i * n + (k - i0)]); else fprintf(f, ",nan");
        }
        fprintf(f, "\n");
    }
    int bad = ferror(f);
    if (fclose(f) || bad) { fprintf(stderr, PROG ": %s: write failed\n", path); return -1; }
    return 0;
}

/* build/bin/edl-calibrate-plot next to this executable. */
static int run_plot(const char *report, const char *series, const char *dir) {
    char exe[4096];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 64);
    if (n <= 0) return -1;
    exe[n] = 0;
    char *s = strrchr(exe, '/');
    if (!s) return -1;
    strcpy(s + 1, "edl-calibrate-plot");
    pid_t pid = fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        execl(exe, exe, "--report", report, "--timeseries", series, "--out", dir, (char *)NULL);
        fprintf(stderr, PROG ": cannot run %s: %s\n", exe, strerror(errno));
        _exit(127);
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) return -1;
    return WIFEXITED(st) && WEXITSTATUS(st) == 0 ? 0 : -1;
}

/* ---- main ---------------------------------------------------------------------------- */
static void usage(void) {
    fprintf(stderr,
            "usage: edl-calibrate CALIB.yaml [--out-model NEW.yaml] [--report-json R.json] [--report-md R.md]\n"
            "                     [--figures DIR] [--quiet]\n"
            "Tunes model parameters so that the simulation follows measured data (docs/calibration-file.md).\n");
}

int main(int argc, char **argv) {
    const char *calib_path = NULL, *out_model = NULL, *rep_json = NULL, *rep_md = NULL, *fig_dir = NULL;
    int quiet = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
        if (!strcmp(a, "--out-model") && has) out_model = argv[++i];
        else if (!strcmp(a, "--report-json") && has) rep_json = argv[++i];
        else if (!strcmp(a, "--report-md") && has) rep_md = argv[++i];
        else if (!strcmp(a, "--figures") && has) fig_dir = argv[++i];
        else if (!strcmp(a, "--quiet")) quiet = 1;
        else if (!strcmp(a, "-h") || !strcmp(a, "--help")) { usage(); return 0; }
        else if (a[0] != '-' && !calib_path) calib_path = a;
        else { tool_fail(PROG, "unknown argument '%s'", a); usage(); return 2; }
    }
    if (!calib_path) { usage(); return 2; }
    tool_catch_signals();
    double w0 = now_s();
    calib c;
    if (parse_calib(&c, calib_path)) return 1;
    int rc = 1;
    edl_registry *reg = tool_registry();
    edl_model *m = edl_model_load(c.model_path, reg, &tool_log);
    if (!m) {
        fprintf(stderr, PROG ": %s:%d: the model %s does not load (see above)\n", calib_path, c.model_line, c.model_path);
        edl_registry_free(reg);
        return 1;
    }
    edl_csv *data = edl_csv_load(c.data_path, &tool_log);
    if (!data || edl_csv_check_increasing(data, 0, &tool_log)) {
        fprintf(stderr, PROG ": %s:%d: the data %s does not load (see above)\n", calib_path, c.data_line, c.data_path);
        edl_csv_free(data);
        edl_model_free(m);
        edl_registry_free(reg);
        return 1;
    }
    if (check_calib(&c, m, data)) { edl_csv_free(data); edl_model_free(m); edl_registry_free(reg); return 1; }
    if (fig_dir && mkdir(fig_dir, 0777) && errno != EEXIST) {
        tool_fail(PROG, "%s: cannot create the figures directory: %s", fig_dir, strerror(errno));
        edl_csv_free(data); edl_model_free(m); edl_registry_free(reg);
        return 1;
    }
    int kept = 0;
    edl_csv *cyc = thin_cycle(m, data, &kept);
    if (!cyc) { edl_csv_free(data); edl_model_free(m); edl_registry_free(reg); return 1; }

    runner r = {.c = &c, .m = m, .data = data, .cyc = cyc, .ns = c.ns};
    r.qlog.fn = quiet_fn;
    r.qlog.user = &r.qs;
    optim o = {.r = &r, .c = &c, .quiet = quiet, .out_model = out_model};
    o.y = xcalloc((size_t)c.ns * (size_t)(c.cal.i1 - c.cal.i0 + 1), sizeof(double));
    o.best_v = xcalloc((size_t)c.np, sizeof(double));
    double *start_v = xcalloc((size_t)c.np, sizeof(double)), *z = xcalloc((size_t)c.np, sizeof(double));
    for (int i = 0; i < c.np; i++) { start_v[i] = c.p[i].start; z[i] = to_scaled(&c.p[i], c.p[i].start); }
    if (!quiet)
        fprintf(stderr, PROG ": %d parameters, %d signals; calibration %g..%g s (%d samples), validation %s; %s; "
                "inputs: %d of %d data rows are breakpoints\n",
                c.np, c.ns, c.cal.t0, c.cal.t1, c.cal.i1 - c.cal.i0 + 1, c.val.present ? "the rest" : "none",
                c.alg_name, kept, edl_csv_nrows(data));

    o.opt = nlopt_create(c.alg, (unsigned)c.np);
    double *lb = xcalloc((size_t)c.np, sizeof(double)), *ub = xcalloc((size_t)c.np, sizeof(double));
    for (int i = 0; i < c.np; i++) { lb[i] = 0; ub[i] = 1; }
    nlopt_set_lower_bounds(o.opt, lb);
    nlopt_set_upper_bounds(o.opt, ub);
    nlopt_set_min_objective(o.opt, nlopt_fn, &o);
    if (c.max_evals > 0) nlopt_set_maxeval(o.opt, c.max_evals);
    if (c.xtol_rel > 0) nlopt_set_xtol_rel(o.opt, c.xtol_rel);
    if (c.ftol_rel > 0) nlopt_set_ftol_rel(o.opt, c.ftol_rel);
    if (c.max_time > 0) nlopt_set_maxtime(o.opt, c.max_time);
    nlopt_set_initial_step1(o.opt, c.initial_step);
    double fmin_v = 0;
    nlopt_result nr = nlopt_optimize(o.opt, z, &fmin_v);
    int interrupted = tool_stop != 0;
    nlopt_destroy(o.opt);

    run_info ri = {.calib_path = calib_path, .out_model = out_model, .fig_dir = fig_dir, .nlopt_rc = (int)nr,
                   .interrupted = interrupted, .evals = o.nevals, .failed_evals = (int)r.sim_fail,
                   .J_start = o.nevals ? o.hJ[0] : NAN, .J_best = o.best_J, .have_best = o.have_best,
                   .best_v = o.best_v};
    ri.status = nlopt_result_text(nr, interrupted);
    if (!interrupted && nr < 0 && nr != NLOPT_ROUNDOFF_LIMITED && nr != NLOPT_FORCED_STOP)
        fprintf(stderr, PROG ": NLopt stopped with an error (%d, %s)\n", (int)nr, ri.status);
    if (o.nevals && o.hJ[0] >= PENALTY)
        fprintf(stderr, PROG ": warning: the start parameters could not be simulated\n");

    /* the model file first: it is what an interrupted run must leave */
    rc = interrupted ? 130 : o.have_best ? 0 : 4;
    if (out_model && o.have_best && write_model_atomic(m, &c, o.best_v, out_model)) rc = rc == 130 ? 130 : 1;
    if (!o.have_best) fprintf(stderr, PROG ": no evaluation succeeded; %s\n", out_model ? "no model file written" : "nothing to report");
    ri.wall_s = now_s() - w0;

    /* before/after over the whole span, continuous from its first row;
     * a second signal during this stops it */
    tool_stop = 0;
    const cwindow *first = (c.val.present && c.val.t0 < c.cal.t0) ? &c.val : &c.cal;
    int i0 = first->i0, i1 = c.cal.i1;
    double t0 = first->t0, t1 = c.cal.t1;
    if (c.val.present && c.val.t1 > t1) { t1 = c.val.t1; i1 = c.val.i1; }
    assess before = {0}, after = {0};
    if (rep_json || rep_md || fig_dir) {
        assess_run(&r, &c, start_v, i0, i1, t0, t1, &before, &tool_stop);
        if (o.have_best) assess_run(&r, &c, o.best_v, i0, i1, t0, t1, &after, &tool_stop);
        if (tool_stop) { interrupted = 1; rc = 130; }
    }
    if (!quiet && o.have_best) {
        fprintf(stderr, PROG ": %s after %d evaluations in %.1f s: objective %.6g -> %.6g\n", ri.status, o.nevals,
                ri.wall_s, ri.J_start, o.best_J);
        for (int i = 0; i < c.np; i++)
            fprintf(stderr, PROG ":   %-24s %.6g -> %.6g\n", c.p[i].name, c.p[i].start, o.best_v[i]);
        if (before.ok && after.ok && c.val.present)
            fprintf(stderr, PROG ": validation objective %.6g -> %.6g\n", before.J[1], after.J[1]);
    }
    json_t *rep = (rep_json || fig_dir) ? report_json(&c, &o, &ri, &before, &after) : NULL;
    if (rep_json && json_dump_file(rep, rep_json, JSON_INDENT(2))) {
        fprintf(stderr, PROG ": %s: cannot write the report\n", rep_json);
        if (rc == 0) rc = 1;
    }
    if (rep_md && report_md(rep_md, &c, &o, &ri, &before, &after) && rc == 0) rc = 1;
    if (fig_dir) {
        size_t L = strlen(fig_dir) + 32;
        char *rj = xcalloc(L, 1), *ts = xcalloc(L, 1);
        snprintf(rj, L, "%s/report.json", fig_dir);
        snprintf(ts, L, "%s/timeseries.csv", fig_dir);
        int frc = json_dump_file(rep, rj, JSON_INDENT(2)) ? -1 : 0;
        if (!frc) frc = write_timeseries(ts, &r, &c, i0, i1, &before, &after);
        if (!frc && !interrupted) frc = run_plot(rj, ts, fig_dir);
        if (frc) {
            fprintf(stderr, PROG ": %s: the figures were not made\n", fig_dir);
            if (rc == 0) rc = 1;
        }
        free(rj);
        free(ts);
    }
    if (interrupted)
        tool_fail(PROG, "interrupted after %d evaluations; the best parameters so far are in %s", o.nevals,
                  out_model ? out_model : "the report");
    json_decref(rep);
    free(before.y); free(after.y);
    free(lb); free(ub); free(z); free(start_v);
    free(o.y); free(o.best_v); free(o.hJ); free(o.hbest); free(o.hv);
    free(r.rt); free(r.ry); free(r.x_ref); free(r.acc);
    edl_csv_free(cyc);
    edl_csv_free(data);
    edl_model_free(m);
    edl_registry_free(reg);
    for (int i = 0; i < c.np; i++) free(c.p[i].name);
    for (int i = 0; i < c.ns; i++) free(c.sg[i].name);
    free(c.p); free(c.sg); free(c.model_path); free(c.data_path); free(c.init_file);
    return rc;
}

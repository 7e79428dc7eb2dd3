/* host.c — the host function table handed to every plugin (edl_host_t) and
 * the instance lifecycle shared by models and the test harness. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include "internal.h"

static void host_log(void *ctx, edl_log_level level, const char *fmt, ...) {
    edl_hostctx *c = ctx;
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (c->file)
        edl_logf(c->log, level, "%s:%d: component '%s': %s", c->file, c->line, c->inst_name, msg);
    else
        edl_logf(c->log, level, "component '%s': %s", c->inst_name, msg);
}

static void host_gas_props(void *ctx, double T, const double *X, edl_gas_props *out) {
    edl_medium_props(((edl_hostctx *)ctx)->medium, T, X, out);
}

static double host_gas_T_from_h(void *ctx, double h, const double *X, double T_guess) {
    return edl_medium_T_from_h(((edl_hostctx *)ctx)->medium, h, X, T_guess);
}

static double host_gas_T_from_u(void *ctx, double u, const double *X, double T_guess, edl_gas_props *props) {
    return edl__medium_T_from_u_props(((edl_hostctx *)ctx)->medium, u, X, T_guess, props);
}

static double host_gas_T_isentropic(void *ctx, double T_1, double pi, const double *X, edl_gas_props *props) {
    return edl_medium_T_isentropic(((edl_hostctx *)ctx)->medium, T_1, pi, X, props);
}

static int host_output_wanted(void *ctx, uint32_t index) {
    const edl_hostctx *c = ctx;
    return !c->read_by_inputs || *c->reporting || c->read_by_inputs[index];
}

static double host_gas_s(void *ctx, double T, double p, const double *X) {
    return edl_medium_s(((edl_hostctx *)ctx)->medium, T, p, X);
}

static edl_table *host_table_load(void *ctx, const char *path) {
    edl_hostctx *c = ctx;
    edl_table *t = edl_table_load(path, c->log);
    if (!t) {
        const char *param = "?";
        for (uint32_t i = 0; c->desc && c->str && i < c->desc->nparams; i++)
            if (c->str[i] && strcmp(c->str[i], path) == 0) param = c->desc->params[i].symbol;
        edl_logf(c->log, EDL_LOG_ERROR, "%s%s%d%scomponent '%s': parameter '%s': map '%s' did not load",
                 c->file ? c->file : "", c->file ? ":" : "", c->file ? c->line : 0, c->file ? ": " : "",
                 c->inst_name, param, path);
        return NULL;
    }
    if (c->ntables == c->cap_tables) {
        int cap = c->cap_tables ? 2 * c->cap_tables : 4;
        edl_table **v = realloc(c->tables, (size_t)cap * sizeof *v);
        if (!v) { edl_table_free(t); return NULL; }
        c->tables = v;
        c->cap_tables = cap;
    }
    c->tables[c->ntables++] = t;
    return t;
}

static void host_table_extent(const edl_table *t, edl_table_extent *e) {
    int nx = edl_table_nx(t), ny = edl_table_ny(t), nz = edl_table_dims(t) == 2 ? nx * ny : nx;
    const double *x = edl_table_x(t), *z = edl_table_z(t);
    e->dims = edl_table_dims(t);
    e->x_min = x[0];
    e->x_max = x[nx - 1];
    e->y_min = e->y_max = 0.0;
    if (e->dims == 2) {
        e->y_min = edl_table_y(t)[0];
        e->y_max = edl_table_y(t)[ny - 1];
    }
    e->z_min = e->z_max = z[0];
    for (int i = 1; i < nz; i++) {
        if (z[i] < e->z_min) e->z_min = z[i];
        if (z[i] > e->z_max) e->z_max = z[i];
    }
}

static void *host_alloc(size_t n) { return calloc(1, n ? n : 1); }
static void host_free(void *p) { free(p); }

const edl_host_t edl_host_table = {
    sizeof(edl_host_t), EDL_ABI_MAJOR, EDL_ABI_MINOR,
    host_log, host_gas_props, host_gas_T_from_h, host_gas_s,
    host_table_load, edl_table_dims, edl_table_eval1, edl_table_eval2,
    host_alloc, host_free, host_table_extent, host_gas_T_from_u, host_gas_T_isentropic,
    host_output_wanted,
};

void edl_hostctx_init(edl_hostctx *c, const char *name, const char *file, int line,
                      edl_log *log, const edl_medium *medium) {
    memset(c, 0, sizeof *c);
    c->inst_name = name;
    c->file = file;
    c->line = line;
    c->log = log;
    c->medium = medium;
}

void edl_hostctx_release(edl_hostctx *c) {
    for (int i = 0; i < c->ntables; i++) edl_table_free(c->tables[i]);
    free(c->tables);
    c->tables = NULL;
    c->ntables = c->cap_tables = 0;
}

int edl_instance_setup(edl_instance *in, const edl_component_desc *d, const char *name,
                       const char *file, int line, edl_log *log, const edl_medium *medium,
                       const double *real, const char *const *str) {
    memset(in, 0, sizeof *in);
    in->d = d;
    edl_hostctx_init(&in->hctx, name, file, line, log, medium);
    in->hctx.desc = d;
    in->hctx.str = str;
    in->self = calloc(1, d->instance_size ? d->instance_size : 1);
    if (!in->self) return -1;
    in->set_up = 1;
    edl_status st = d->setup(in->self, &edl_host_table, &in->hctx, real, str);
    if (st >= EDL_DISCARD) {
        if (log && log->nerrors == 0)
            edl_logf(log, EDL_LOG_ERROR, "%s%s%d%scomponent '%s' (%s): setup failed",
                     file ? file : "", file ? ":" : "", file ? line : 0, file ? ": " : "",
                     name, d->id);
        return -1;
    }
    return 0;
}

void edl_instance_release(edl_instance *in) {
    if (in->set_up && in->d->teardown) in->d->teardown(in->self);
    free(in->self);
    edl_hostctx_release(&in->hctx);
    memset(in, 0, sizeof *in);
}

size_t edl_port_state_size(edl_port_kind k) {
    return k == EDL_PORT_GAS ? sizeof(edl_gas_state)
         : k == EDL_PORT_SHAFT ? sizeof(edl_shaft_state) : sizeof(edl_heat_state);
}

size_t edl_port_flow_size(edl_port_kind k) {
    return k == EDL_PORT_GAS ? sizeof(edl_gas_flow)
         : k == EDL_PORT_SHAFT ? sizeof(edl_shaft_flow) : sizeof(edl_heat_flow);
}

char *edl_strdup(const char *s) {
    if (!s) return NULL;
    size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c) memcpy(c, s, n);
    return c;
}

char *edl_path_join(const char *dir, const char *rel) {
    if (!rel) return NULL;
    if (!rel[0] || rel[0] == '/' || !dir || !dir[0]) return edl_strdup(rel); /* "" stays "no file" */
    size_t n = strlen(dir) + strlen(rel) + 2;
    char *p = malloc(n);
    if (p) snprintf(p, n, "%s/%s", dir, rel);
    return p;
}

const char *edl_lib_dir(void) {
    static char dir[4096];
    if (!dir[0]) {
        Dl_info info;
        if (dladdr((void *)&edl_lib_dir, &info) && info.dli_fname) {
            snprintf(dir, sizeof dir, "%s", info.dli_fname);
            char *slash = strrchr(dir, '/');
            if (slash) *slash = 0; else snprintf(dir, sizeof dir, ".");
        }
    }
    return dir;
}

static int is_dir(const char *p) {
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

const char *edl_data_dir(void) {
    static char dir[4096];
    if (dir[0]) return dir;
    const char *env = getenv("EDL_DATA_DIR");
    if (env && is_dir(env)) { snprintf(dir, sizeof dir, "%s", env); return dir; }
    const char *cand[] = {"%s/../../data", "%s/../share/edl"};
    for (int i = 0; i < 2; i++) {
        char p[4096];
        snprintf(p, sizeof p, cand[i], edl_lib_dir());
        char t[4200];
        snprintf(t, sizeof t, "%s/thermo/nasa7.csv", p);
        struct stat st;
        if (stat(t, &st) == 0) { snprintf(dir, sizeof dir, "%s", p); return dir; }
    }
    return dir;
}

#define DESC_FIND(fn, arr, n)                                                    \
    int fn(const edl_component_desc *d, const char *sym) {                       \
        for (uint32_t i = 0; i < d->n; i++)                                      \
            if (strcmp(d->arr[i].symbol, sym) == 0) return (int)i;               \
        return -1;                                                               \
    }
DESC_FIND(edl_desc_param, params, nparams)
DESC_FIND(edl_desc_port, ports, nports)
DESC_FIND(edl_desc_state, states, nstates)
DESC_FIND(edl_desc_input, inputs, ninputs)
DESC_FIND(edl_desc_output, outputs, noutputs)

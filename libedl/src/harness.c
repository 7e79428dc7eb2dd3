/* harness.c — one component driven outside a model (edl/harness.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "edl/harness.h"
#include "internal.h"

struct edl_harness {
    const edl_component_desc *d;
    const edl_medium *medium;
    edl_log *log;
    edl_instance inst;
    double *real;
    char **str;
    double *x, *nominal, *xdot, *u, *y;
    edl_port_io *ports;
    unsigned char *pstate, *pflow; /* one max-size slot per port */
};

#define SLOT 256 /* bytes per port slot, > sizeof(edl_gas_state) */

edl_harness *edl_harness_create(const edl_component_desc *d, const edl_medium *medium,
                                edl_log *log) {
    if (!d) return NULL;
    edl_harness *h = calloc(1, sizeof *h);
    if (!h) return NULL;
    h->d = d;
    h->medium = medium;
    h->log = log;
    size_t np = d->nparams ? d->nparams : 1, ns = d->nstates ? d->nstates : 1;
    h->real = calloc(np, sizeof *h->real);
    h->str = calloc(np, sizeof *h->str);
    h->x = calloc(ns, sizeof(double));
    h->nominal = calloc(ns, sizeof(double));
    h->xdot = calloc(ns, sizeof(double));
    h->u = calloc(d->ninputs + 1, sizeof(double));
    h->y = calloc(d->noutputs + 1, sizeof(double));
    h->ports = calloc(d->nports + 1, sizeof *h->ports);
    h->pstate = calloc(d->nports + 1, SLOT);
    h->pflow = calloc(d->nports + 1, SLOT);
    for (uint32_t i = 0; i < d->nparams; i++) {
        h->real[i] = d->params[i].type == EDL_PARAM_REAL ? d->params[i].def : 0.0;
        h->str[i] = d->params[i].type == EDL_PARAM_STRING ? edl_strdup(d->params[i].def_string) : NULL;
    }
    for (uint32_t i = 0; i < d->ninputs; i++) h->u[i] = d->inputs[i].def;
    for (uint32_t i = 0; i < d->nports; i++) {
        h->ports[i].state = h->pstate + SLOT * i;
        h->ports[i].flow = h->pflow + SLOT * i;
        h->ports[i].connected = 1;
    }
    return h;
}

int edl_harness_set_param(edl_harness *h, const char *sym, double v) {
    int i = edl_desc_param(h->d, sym);
    if (i < 0 || h->d->params[i].type != EDL_PARAM_REAL) {
        edl_logf(h->log, EDL_LOG_ERROR, "%s: no real parameter '%s'", h->d->id, sym);
        return -1;
    }
    const edl_param_desc *p = &h->d->params[i];
    if (!(v >= p->min && v <= p->max)) {
        edl_logf(h->log, EDL_LOG_ERROR, "%s: parameter '%s' = %g outside [%g, %g]", h->d->id, sym,
                 v, p->min, p->max);
        return -1;
    }
    h->real[i] = v;
    return 0;
}

int edl_harness_set_string(edl_harness *h, const char *sym, const char *v, const char *base) {
    int i = edl_desc_param(h->d, sym);
    if (i < 0 || h->d->params[i].type != EDL_PARAM_STRING) {
        edl_logf(h->log, EDL_LOG_ERROR, "%s: no string parameter '%s'", h->d->id, sym);
        return -1;
    }
    free(h->str[i]);
    h->str[i] = (h->d->params[i].flags & EDL_PARAM_FILE) ? edl_path_join(base, v) : edl_strdup(v);
    return 0;
}

edl_status edl_harness_setup(edl_harness *h) {
    for (uint32_t i = 0; i < h->d->nparams; i++)
        if (h->d->params[i].type == EDL_PARAM_STRING && !h->str[i]) {
            edl_logf(h->log, EDL_LOG_ERROR, "%s: string parameter '%s' has no value", h->d->id,
                     h->d->params[i].symbol);
            return EDL_ERROR;
        }
    if (edl_instance_setup(&h->inst, h->d, h->d->id, NULL, 0, h->log, h->medium, h->real,
                           (const char *const *)h->str))
        return EDL_ERROR;
    for (uint32_t i = 0; i < h->d->nstates; i++) h->nominal[i] = h->d->states[i].nominal;
    if (h->d->nstates) return h->d->initial_state(h->inst.self, h->x, h->nominal);
    return EDL_OK;
}

edl_status edl_harness_eval(edl_harness *h, double t) {
    edl_eval ev = {t, h->x, h->ports, h->u, h->y, NULL};
    edl_status st = h->d->compute_outputs(h->inst.self, &ev);
    if (st >= EDL_DISCARD || !h->d->nstates) return st;
    ev.xdot = h->xdot;
    edl_status s2 = h->d->compute_derivatives(h->inst.self, &ev);
    return s2 > st ? s2 : st;
}

edl_status edl_harness_step_completed(edl_harness *h, double t) {
    return h->d->step_completed ? h->d->step_completed(h->inst.self, t, h->x, h->u) : EDL_OK;
}

void edl_harness_free(edl_harness *h) {
    if (!h) return;
    edl_instance_release(&h->inst);
    for (uint32_t i = 0; i < h->d->nparams; i++) free(h->str[i]);
    free(h->real); free(h->str); free(h->x); free(h->nominal); free(h->xdot);
    free(h->u); free(h->y); free(h->ports); free(h->pstate); free(h->pflow);
    free(h);
}

int edl_harness_port(const edl_harness *h, const char *s) { return edl_desc_port(h->d, s); }
int edl_harness_state(const edl_harness *h, const char *s) { return edl_desc_state(h->d, s); }
int edl_harness_input(const edl_harness *h, const char *s) { return edl_desc_input(h->d, s); }
int edl_harness_output(const edl_harness *h, const char *s) { return edl_desc_output(h->d, s); }
void *edl_harness_port_state(edl_harness *h, int p) { return h->ports[p].state; }
void *edl_harness_port_flow(edl_harness *h, int p) { return h->ports[p].flow; }
void edl_harness_port_connect(edl_harness *h, int p, int c) { h->ports[p].connected = c; }
double *edl_harness_x(edl_harness *h) { return h->x; }
const double *edl_harness_nominal(const edl_harness *h) { return h->nominal; }
const double *edl_harness_xdot(const edl_harness *h) { return h->xdot; }
double *edl_harness_u(edl_harness *h) { return h->u; }
const double *edl_harness_y(const edl_harness *h) { return h->y; }

void edl_gas_state_set(const edl_medium *m, edl_gas_state *s, double p, double T, const double *X) {
    edl_gas_props g;
    memcpy(s->X, X, sizeof s->X);
    edl_medium_props(m, T, X, &g);
    s->p = p;
    s->T = T;
    s->h = g.h;
    s->R = g.R;
    s->cp = g.cp;
    s->rho = p / (g.R * T);
}

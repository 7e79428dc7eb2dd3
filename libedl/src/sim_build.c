/* sim_build.c — assembling a model into a system: instances, the state
 * vector, port buffers, evaluation order, structural Jacobian pattern and
 * its column colouring. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cvode/cvode.h>
#include "sim_impl.h"

/* ---- bitsets (sets of states) ---------------------------------------------- */
static void bs_set(uint64_t *s, int j) { s[j >> 6] |= 1ull << (j & 63); }
static int bs_or(uint64_t *d, const uint64_t *s, int w) {
    int ch = 0;
    for (int i = 0; i < w; i++) { uint64_t v = d[i] | s[i]; ch |= v != d[i]; d[i] = v; }
    return ch;
}

/* Edges "B's compute_outputs reads what A's wrote": A owns a node B has a
 * FLOW port on, or A's output feeds an input of B, and something B writes
 * in outputs() reads that port or input by B's declared dependencies
 * (outputs_read; derivatives run after every output).  An input read only
 * in derivatives (an ECU's integrator on the measured torque) orders
 * nothing: without this the EECU and the cylinder it fuels formed a false
 * cycle, evaluated three times an RHS. */
typedef struct { int *from, *to, n, cap; } edges;
static void edge_add(edges *E, int a, int b) {
    if (E->n == E->cap) {
        E->cap = E->cap ? 2 * E->cap : 64;
        E->from = realloc(E->from, (size_t)E->cap * sizeof(int));
        E->to = realloc(E->to, (size_t)E->cap * sizeof(int));
    }
    E->from[E->n] = a; E->to[E->n] = b; E->n++;
}

/* Tarjan's strongly connected components over the feedthrough components. */
typedef struct {
    int nc, *index, *low, *onstack, *stack, sp, counter;
    int *adjstart, *adj;
    int *scc_of, nscc, *scc_order, nord; /* scc_order: members in reverse topological SCC order */
    int *scc_size;
} tarjan;

static void strongconnect(tarjan *T, int v) {
    T->index[v] = T->low[v] = T->counter++;
    T->stack[T->sp++] = v;
    T->onstack[v] = 1;
    for (int k = T->adjstart[v]; k < T->adjstart[v + 1]; k++) {
        int w = T->adj[k];
        if (T->index[w] < 0) {
            strongconnect(T, w);
            if (T->low[w] < T->low[v]) T->low[v] = T->low[w];
        } else if (T->onstack[w] && T->index[w] < T->low[v]) T->low[v] = T->index[w];
    }
    if (T->low[v] == T->index[v]) {
        int id = T->nscc++, w;
        do {
            w = T->stack[--T->sp];
            T->onstack[w] = 0;
            T->scc_of[w] = id;
            T->scc_order[T->nord++] = w;
            T->scc_size[id]++;
        } while (w != v);
    }
}

static void free_cycle(eval_cycle *cy) {
    if (!cy) return;
    free(cy->self); free(cy->eval_at); free(cy->change_at); free(cy->status); free(cy->off); free(cy->snap);
    free(cy);
}

/* The workspace of the cyclic group order[k .. k+len-1] (eval_cycle). */
static eval_cycle *new_cycle(const edl_sim *s, int k, int len, const int *self_loop) {
    eval_cycle *cy = calloc(1, sizeof *cy);
    if (!cy) return NULL;
    cy->self = calloc((size_t)len, 1);
    cy->eval_at = calloc((size_t)len, sizeof(long));
    cy->change_at = calloc((size_t)len, sizeof(long));
    cy->status = calloc((size_t)len, sizeof(int));
    cy->off = calloc((size_t)len + 1, sizeof(size_t));
    if (cy->self && cy->off)
        for (int q = 0; q < len; q++) {
            cy->self[q] = (unsigned char)self_loop[s->order[k + q]];
            cy->off[q + 1] = cy->off[q] + edl__written_count(s, s->order[k + q]);
        }
    if (cy->off) cy->snap = malloc((cy->off[len] + 1) * sizeof(double));
    if (!cy->self || !cy->eval_at || !cy->change_at || !cy->status || !cy->off || !cy->snap) {
        free_cycle(cy);
        return NULL;
    }
    return cy;
}

static int build_order(edl_sim *s, edges *E) {
    int nc = s->nc, rc = 0;
    tarjan T = {0};
    T.nc = nc;
    T.index = malloc(nc * sizeof(int)); T.low = malloc(nc * sizeof(int));
    T.onstack = calloc(nc, sizeof(int)); T.stack = malloc(nc * sizeof(int));
    T.scc_of = malloc(nc * sizeof(int)); T.scc_order = malloc(nc * sizeof(int));
    T.scc_size = calloc(nc, sizeof(int));
    T.adjstart = calloc(nc + 1, sizeof(int));
    T.adj = malloc((E->n + 1) * sizeof(int));
    int *self_loop = calloc(nc, sizeof(int));
    /* Only edges between feedthrough components order anything: the others
     * are evaluated first, from their states alone. */
#define FT_EDGE(k) ((s->inst[E->from[k]].d->flags & EDL_FEEDTHROUGH) && (s->inst[E->to[k]].d->flags & EDL_FEEDTHROUGH))
    for (int k = 0; k < E->n; k++) if (FT_EDGE(k)) T.adjstart[E->from[k] + 1]++;
    for (int i = 0; i < nc; i++) T.adjstart[i + 1] += T.adjstart[i];
    int *fill = malloc((nc + 1) * sizeof(int));
    memcpy(fill, T.adjstart, (nc + 1) * sizeof(int));
    for (int k = 0; k < E->n; k++) {
        if (!FT_EDGE(k)) continue;
        T.adj[fill[E->from[k]]++] = E->to[k];
        if (E->from[k] == E->to[k]) self_loop[E->from[k]] = 1;
    }
#undef FT_EDGE
    free(fill);
    for (int i = 0; i < nc; i++) T.index[i] = -1;
    /* Non-feedthrough components first: their outputs depend on states only. */
    int k = 0;
    s->order = malloc((nc + 1) * sizeof(int));
    s->groups = malloc((nc + 1) * sizeof(eval_group));
    s->ngroups = 0;
    for (int i = 0; i < nc; i++)
        if (!(s->inst[i].d->flags & EDL_FEEDTHROUGH)) {
            s->order[k] = i;
            s->groups[s->ngroups++] = (eval_group){k, 1, 1, NULL};
            k++;
        }
    for (int i = 0; i < nc; i++)
        if ((s->inst[i].d->flags & EDL_FEEDTHROUGH) && T.index[i] < 0) strongconnect(&T, i);
    /* Tarjan emits SCCs in reverse topological order of the edge direction
     * (a sink first); walk it backwards so sources come first. */
    int pos = T.nord;
    while (pos > 0) {
        int id = T.scc_of[T.scc_order[pos - 1]], len = T.scc_size[id];
        int start = pos - len;
        /* members of one SCC are contiguous in scc_order */
        for (int j = start; j < pos; j++) s->order[k + (j - start)] = T.scc_order[j];
        int cyclic = len > 1 || self_loop[T.scc_order[start]];
        s->groups[s->ngroups++] = (eval_group){k, len, cyclic ? len + 1 : 1, NULL};
        if (cyclic && !(s->groups[s->ngroups - 1].cy = new_cycle(s, k, len, self_loop))) rc = -1;
        k += len;
        pos = start;
    }
    free(T.index); free(T.low); free(T.onstack); free(T.stack); free(T.scc_of);
    free(T.scc_order); free(T.scc_size); free(T.adjstart); free(T.adj); free(self_loop);
    return rc;
}

/* ---- sparsity pattern --------------------------------------------------- */
/* The pattern is built over state bitsets: for every value a component
 * writes in outputs() (a port's flow or potential, an output) the states it
 * is computed from, then for every derivative.  A value reads its own
 * component's states and its sources as the component declares them
 * (org.edl.dependencies/1; undeclared: all of them): the potential of the
 * node a FLOW port is on (the node owner's port value) and the output that
 * feeds an input.  A derivative also reads the flows at its NODE ports.
 * The sets grow along feedthrough chains to a fixed point. */
typedef struct {
    const edl_dependencies *ext;
    int ft; /* values may read ports and inputs */
} dep_view;

static int mask_has(uint64_t mask, uint32_t k) { return k < 64 ? (int)((mask >> k) & 1u) : mask == EDL_DEP_ALL; }

/* What result (kind, index) of a component reads; an undeclared result all of it. */
static void dep_masks(const edl_component_desc *d, const dep_view *v, edl_result_kind kind, uint32_t index,
                      uint64_t *ports, uint64_t *inputs, uint64_t *states) {
    int reads_all = kind == EDL_RESULT_DERIVATIVE || v->ft;
    *ports = *inputs = reads_all ? EDL_DEP_ALL : 0;
    *states = EDL_DEP_ALL;
    for (uint32_t k = 0; v->ext && k < v->ext->count; k++) {
        const edl_dependency *e = &v->ext->deps[k];
        if (e->kind != kind || e->index != index) continue;
        *ports = reads_all ? e->ports : 0;
        *inputs = reads_all ? e->inputs : 0;
        *states = e->states;
        break;
    }
    /* more than 64 of a kind: a mask can only say "some", read as all */
    if (d->nports > 64 && *ports) *ports = EDL_DEP_ALL;
    if (d->ninputs > 64 && *inputs) *inputs = EDL_DEP_ALL;
    if (d->nstates > 64 && *states) *states = EDL_DEP_ALL;
}

/* 1 when a value component c writes in outputs() (a port's flow or
 * potential, an output) reads its port p (is_port) or its input p. */
static int outputs_read(const edl_sim *s, int c, int is_port, uint32_t p) {
    const edl_component_desc *d = s->inst[c].d;
    dep_view v = {d->get_extension ? d->get_extension(EDL_EXT_DEPENDENCIES) : NULL, (d->flags & EDL_FEEDTHROUGH) != 0};
    for (uint32_t r = 0; r < d->nports + d->noutputs; r++) {
        uint64_t mp, mi, ms;
        int isport = r < d->nports;
        dep_masks(d, &v, isport ? EDL_RESULT_PORT : EDL_RESULT_OUTPUT, isport ? r : r - d->nports, &mp, &mi, &ms);
        if (mask_has(is_port ? mp : mi, p)) return 1;
    }
    return 0;
}

static void or_states(uint64_t *set, const edl_sim *s, int c, uint64_t states) {
    for (int k = 0; k < s->nx[c]; k++)
        if (mask_has(states, (uint32_t)k)) bs_set(set, s->xoff[c] + k);
}

/* *sout: per component the union of its values' sets (the FD plan re-runs a
 * component whose values a colour reaches); *dep: per component the union
 * of its derivatives' sets.  Both nc sets of n bits. */
static int build_pattern(edl_sim *s, uint64_t **sout, uint64_t **dep) {
    const edl_model *m = s->m;
    int nc = s->nc, n = s->n, w = (n + 63) / 64, nv = 0, nin = 0;
    int *vbase = malloc((nc + 1) * sizeof(int)), *ibase = malloc((nc + 1) * sizeof(int));
    dep_view *dv = malloc((nc + 1) * sizeof(dep_view));
    for (int c = 0; c < nc; c++) {
        const edl_component_desc *d = s->inst[c].d;
        vbase[c] = nv; ibase[c] = nin;
        nv += (int)(d->nports + d->noutputs);
        nin += (int)d->ninputs;
        dv[c].ext = d->get_extension ? d->get_extension(EDL_EXT_DEPENDENCIES) : NULL;
        dv[c].ft = (d->flags & EDL_FEEDTHROUGH) != 0;
    }
    vbase[nc] = nv; ibase[nc] = nin;
    /* sources: the value a FLOW port reads (-1: open or a NODE port), the
     * node a NODE port owns (-1: none), the value an input reads (-1: a
     * model input or left open) */
    int *flow_src = malloc((nv + 1) * sizeof(int)), *node_of = malloc((nv + 1) * sizeof(int));
    int *in_src = malloc((nin + 1) * sizeof(int));
    for (int k = 0; k < nv; k++) flow_src[k] = node_of[k] = -1;
    for (int k = 0; k < nin; k++) in_src[k] = -1;
    for (int k = 0; k < m->nnodes; k++) {
        const model_node *nd = &m->nodes[k];
        const model_end *o = &nd->ends[0];
        if (nd->kind == NODE_SIGNAL) {
            int src = vbase[o->comp] + (int)s->inst[o->comp].d->nports + o->index;
            for (int j = 1; j < nd->n; j++) in_src[ibase[nd->ends[j].comp] + nd->ends[j].index] = src;
            continue;
        }
        node_of[vbase[o->comp] + o->index] = k;
        for (int j = 1; j < nd->n; j++) flow_src[vbase[nd->ends[j].comp] + nd->ends[j].index] = vbase[o->comp] + o->index;
    }
    uint64_t *V = calloc((size_t)(nv + 1) * w, sizeof(uint64_t)), *R = calloc((size_t)(n + 1) * w, sizeof(uint64_t));
    uint64_t *So = calloc((size_t)(nc + 1) * w, sizeof(uint64_t)), *De = calloc((size_t)(nc + 1) * w, sizeof(uint64_t));
    /* per value its source values, CSR */
    int *sp = calloc(nv + 1, sizeof(int)), cap = 4 * nv + 16, ns = 0, *sv = malloc(cap * sizeof(int));
    for (int c = 0; c < nc; c++) {
        const edl_component_desc *d = s->inst[c].d;
        for (uint32_t r = 0; r < d->nports + d->noutputs; r++) {
            uint64_t mp, mi, ms;
            int isport = r < d->nports;
            dep_masks(d, &dv[c], isport ? EDL_RESULT_PORT : EDL_RESULT_OUTPUT, isport ? r : r - d->nports, &mp, &mi, &ms);
            int v = vbase[c] + (int)r;
            or_states(V + (size_t)v * w, s, c, ms);
            if (ns + (int)(d->nports + d->ninputs) > cap) { cap = 2 * (ns + (int)(d->nports + d->ninputs)); sv = realloc(sv, cap * sizeof(int)); }
            for (uint32_t p = 0; p < d->nports; p++)
                if (mask_has(mp, p) && flow_src[vbase[c] + p] >= 0) sv[ns++] = flow_src[vbase[c] + p];
            for (uint32_t i = 0; i < d->ninputs; i++)
                if (mask_has(mi, i) && in_src[ibase[c] + i] >= 0) sv[ns++] = in_src[ibase[c] + i];
            sp[v + 1] = ns;
        }
    }
    for (int changed = 1; changed;) {
        changed = 0;
        for (int v = 0; v < nv; v++)
            for (int q = sp[v]; q < sp[v + 1]; q++) changed |= bs_or(V + (size_t)v * w, V + (size_t)sv[q] * w, w);
    }
    for (int c = 0; c < nc; c++) {
        const edl_component_desc *d = s->inst[c].d;
        for (int v = vbase[c]; v < vbase[c + 1]; v++) bs_or(So + (size_t)c * w, V + (size_t)v * w, w);
        for (int k = 0; k < s->nx[c]; k++) {
            uint64_t mp, mi, ms, *row = R + (size_t)(s->xoff[c] + k) * w;
            dep_masks(d, &dv[c], EDL_RESULT_DERIVATIVE, (uint32_t)k, &mp, &mi, &ms);
            bs_set(row, s->xoff[c] + k); /* the diagonal, for I - gamma J */
            or_states(row, s, c, ms);
            for (uint32_t p = 0; p < d->nports; p++) {
                if (!mask_has(mp, p)) continue;
                int v = vbase[c] + (int)p;
                if (flow_src[v] >= 0) bs_or(row, V + (size_t)flow_src[v] * w, w);
                if (node_of[v] >= 0) {
                    const model_node *nd = &m->nodes[node_of[v]];
                    for (int j = 1; j < nd->n; j++) bs_or(row, V + (size_t)(vbase[nd->ends[j].comp] + nd->ends[j].index) * w, w);
                }
            }
            for (uint32_t i = 0; i < d->ninputs; i++)
                if (mask_has(mi, i) && in_src[ibase[c] + i] >= 0) bs_or(row, V + (size_t)in_src[ibase[c] + i] * w, w);
            bs_or(De + (size_t)c * w, row, w);
        }
    }
    /* CSC: column j holds the rows whose set has bit j, in ascending order
     * (two passes over the set words: count, then fill) */
    s->colptr = calloc(n + 1, sizeof(int));
    int *fill = malloc((n + 1) * sizeof(int));
    for (int pass = 0; pass < 2; pass++) {
        if (pass) {
            for (int j = 0; j < n; j++) s->colptr[j + 1] += s->colptr[j];
            s->nnz = s->colptr[n];
            s->rowind = malloc((s->nnz + 1) * sizeof(int));
            memcpy(fill, s->colptr, (n + 1) * sizeof(int));
        }
        for (int i = 0; i < n; i++)
            for (int k = 0; k < w; k++)
                for (uint64_t b = R[(size_t)i * w + k]; b; b &= b - 1) {
                    int j = 64 * k, bit = 0;
                    while (!((b >> bit) & 1u)) bit++;
                    j += bit;
                    if (pass) s->rowind[fill[j]++] = i;
                    else s->colptr[j + 1]++;
                }
    }
    free(fill); free(vbase); free(ibase); free(dv); free(flow_src); free(node_of); free(in_src);
    free(V); free(R); free(sp); free(sv);
    *sout = So;
    *dep = De;
    return 0;
}

/* Greedy column colouring (Curtis-Powell-Reid): columns sharing no row get
 * the same colour, so one perturbed RHS evaluation fills them all. */
static void build_colors(edl_sim *s) {
    int n = s->n;
    int *rp = calloc(n + 1, sizeof(int)), *ci = malloc((s->nnz + 1) * sizeof(int));
    for (int k = 0; k < s->nnz; k++) rp[s->rowind[k] + 1]++;
    for (int i = 0; i < n; i++) rp[i + 1] += rp[i];
    int *fill = malloc((n + 1) * sizeof(int));
    memcpy(fill, rp, (n + 1) * sizeof(int));
    for (int j = 0; j < n; j++)
        for (int k = s->colptr[j]; k < s->colptr[j + 1]; k++) ci[fill[s->rowind[k]]++] = j;
    s->color = malloc((n + 1) * sizeof(int));
    int *mark = malloc((n + 1) * sizeof(int));
    for (int j = 0; j < n; j++) { s->color[j] = -1; mark[j] = -1; }
    s->ncolors = 0;
    for (int j = 0; j < n; j++) {
        for (int k = s->colptr[j]; k < s->colptr[j + 1]; k++) {
            int r = s->rowind[k];
            for (int q = rp[r]; q < rp[r + 1]; q++)
                if (s->color[ci[q]] >= 0) mark[s->color[ci[q]]] = j;
        }
        int c = 0;
        while (c < s->ncolors && mark[c] == j) c++;
        s->color[j] = c;
        if (c == s->ncolors) s->ncolors++;
    }
    s->color_start = calloc(s->ncolors + 1, sizeof(int));
    s->color_cols = malloc((n + 1) * sizeof(int));
    for (int j = 0; j < n; j++) s->color_start[s->color[j] + 1]++;
    for (int c = 0; c < s->ncolors; c++) s->color_start[c + 1] += s->color_start[c];
    memcpy(fill, s->color_start, (s->ncolors + 1) * sizeof(int));
    for (int j = 0; j < n; j++) s->color_cols[fill[s->color[j]]++] = j;
    free(rp); free(ci); free(fill); free(mark);
}

/* The FD plan: per colour, the evaluation groups that must run again when
 * the colour's columns are perturbed (a component with a value computed from
 * a perturbed state, sout, or that had one for the previous colour, whose
 * perturbed values are still in the buffers), the nodes a flow of those
 * groups enters, and the state-holding components whose derivatives the
 * colour reaches (dep).  Everything else
 * keeps its base-point values in the buffers, bit for bit what a full
 * evaluation would compute again (outputs are pure in t, x, inputs).
 * Stored after the colour offsets in color_start (the layout is read by
 * sim_eval.c, fd_plan):
 *   [0, nk]           colour c's columns: color_cols[cs[c] .. cs[c+1])
 *   [nk, 2 nk]        group offsets go[c] into L
 *   [2 nk, 3 nk]      derivative offsets do[c] into L
 *   [3 nk, 4 nk]      node offsets no[c] into L
 *   [4 nk, ...)       L: group indices, component indices, node indices
 * with nk = ncolors + 1. */
static int build_fd_plan(edl_sim *s, const uint64_t *sout, const uint64_t *dep) {
    int nc = s->nc, w = (s->n + 63) / 64, ncol = s->ncolors, nk = ncol + 1;
    size_t cap = 4 * (size_t)nk + (size_t)ncol * (s->ngroups + s->nwith_states + s->nnodes) + 1;
    int *cs = malloc(cap * sizeof(int)), *gl = malloc(((size_t)ncol * s->ngroups + 1) * sizeof(int)),
        *dl = malloc(((size_t)ncol * s->nwith_states + 1) * sizeof(int)),
        *nl = malloc(((size_t)ncol * s->nnodes + 1) * sizeof(int));
    uint64_t *A = calloc((size_t)w + 1, sizeof(uint64_t));
    unsigned char *out = calloc((size_t)nc + 1, 1), *prev = calloc((size_t)nc + 1, 1),
                  *run = calloc((size_t)nc + 1, 1);
    if (!cs || !gl || !dl || !nl || !A || !out || !prev || !run) {
        free(cs); free(gl); free(dl); free(nl); free(A); free(out); free(prev); free(run);
        return -1;
    }
    memcpy(cs, s->color_start, (size_t)nk * sizeof(int));
    int *go = cs + nk, *dof = cs + 2 * nk, *no = cs + 3 * nk, ng = 0, nd = 0, nn = 0;
    go[0] = dof[0] = no[0] = 0;
    for (int c = 0; c < ncol; c++) {
        memset(A, 0, (size_t)w * sizeof(uint64_t));
        for (int q = s->color_start[c]; q < s->color_start[c + 1]; q++) bs_set(A, s->color_cols[q]);
        for (int i = 0; i < nc; i++) {
            const uint64_t *so = sout + (size_t)i * w;
            int hit = 0;
            for (int k = 0; k < w && !hit; k++) hit = (so[k] & A[k]) != 0;
            out[i] = (unsigned char)hit;
        }
        memset(run, 0, (size_t)nc);
        for (int g = 0; g < s->ngroups; g++) {
            int need = 0;
            for (int q = 0; q < s->groups[g].len && !need; q++) {
                int i = s->order[s->groups[g].start + q];
                need = out[i] || prev[i];
            }
            if (!need) continue;
            gl[ng++] = g;
            for (int q = 0; q < s->groups[g].len; q++) run[s->order[s->groups[g].start + q]] = 1;
        }
        go[c + 1] = ng;
        /* the nodes with a flow from a component the colour evaluates (the
         * others' sums are those of the flows as they are) */
        for (int k = 0; k < s->nnodes; k++) {
            int need = 0;
            for (int j = 0; j < s->nodes[k].nflow && !need; j++) need = run[s->nodes[k].flow_comp[j]];
            if (need) nl[nn++] = k;
        }
        no[c + 1] = nn;
        for (int q = 0; q < s->nwith_states; q++) {
            int i = s->with_states[q];
            const uint64_t *d = dep + (size_t)i * w;
            int hit = 0;
            for (int k = 0; k < w && !hit; k++) hit = (d[k] & A[k]) != 0;
            if (hit) dl[nd++] = i;
        }
        dof[c + 1] = nd;
        memcpy(prev, out, (size_t)nc);
    }
    int *L = cs + 4 * nk;
    memcpy(L, gl, (size_t)ng * sizeof(int));
    for (int c = 0; c <= ncol; c++) dof[c] += ng; /* derivative lists follow the group lists, */
    memcpy(L + ng, dl, (size_t)nd * sizeof(int));
    for (int c = 0; c <= ncol; c++) no[c] += ng + nd; /* node lists the derivative lists */
    memcpy(L + ng + nd, nl, (size_t)nn * sizeof(int));
    free(s->color_start);
    s->color_start = cs;
    free(gl); free(dl); free(nl); free(A); free(out); free(prev); free(run);
    return 0;
}

/* ---- assembly ------------------------------------------------------------- */
static int make_instances(edl_sim *s) {
    const edl_model *m = s->m;
    for (int i = 0; i < s->nc; i++) {
        const model_comp *k = &m->comps[i];
        if (edl_instance_setup(&s->inst[i], k->d, k->name, m->file, k->line, s->log, m->medium,
                               k->real, (const char *const *)k->str))
            return -1;
        s->nx[i] = (int)k->d->nstates;
    }
    s->n = 0;
    for (int i = 0; i < s->nc; i++) { s->xoff[i] = s->n; s->n += s->nx[i]; }
    int n = s->n ? s->n : 1;
    s->x = calloc(n, sizeof(double)); s->nominal = calloc(n, sizeof(double));
    s->xdot = calloc(n, sizeof(double)); s->tmp1 = calloc(n, sizeof(double));
    s->tmp2 = calloc(n, sizeof(double)); s->tmp3 = calloc(n, sizeof(double));
    s->tmp4 = calloc(n, sizeof(double));
    s->state_names = calloc(n, sizeof(char *));
    for (int i = 0; i < s->nc; i++) {
        const edl_component_desc *d = s->inst[i].d;
        for (int j = 0; j < s->nx[i]; j++) {
            size_t len = strlen(m->comps[i].name) + strlen(d->states[j].symbol) + 2;
            s->state_names[s->xoff[i] + j] = malloc(len);
            snprintf(s->state_names[s->xoff[i] + j], len, "%s.%s", m->comps[i].name, d->states[j].symbol);
            s->nominal[s->xoff[i] + j] = d->states[j].nominal;
        }
        if (s->nx[i]) {
            edl_status st = d->initial_state(s->inst[i].self, s->x + s->xoff[i], s->nominal + s->xoff[i]);
            if (st >= EDL_DISCARD) {
                edl_logf(s->log, EDL_LOG_ERROR, "%s:%d: component '%s': initial_state failed", m->file,
                         m->comps[i].line, m->comps[i].name);
                return -1;
            }
        }
    }
    for (int i = 0; i < m->ninitial; i++)
        s->x[s->xoff[m->initial[i].comp] + m->initial[i].state] = m->initial[i].value;
    s->x_init = malloc((size_t)n * sizeof(double));
    memcpy(s->x_init, s->x, (size_t)n * sizeof(double));
    for (int i = 0; i < s->n; i++)
        if (!(s->nominal[i] > 0) || !isfinite(s->x[i])) {
            edl_logf(s->log, EDL_LOG_ERROR, "state '%s': initial value %g or nominal %g invalid",
                     s->state_names[i], s->x[i], s->nominal[i]);
            return -1;
        }
    return 0;
}

static int wire(edl_sim *s, edges *reads) {
    const edl_model *m = s->m;
    int nports = 0, nin = 0;
    for (int i = 0; i < s->nc; i++) { nports += (int)s->inst[i].d->nports; nin += (int)s->inst[i].d->ninputs; }
    /* buffers: per node one state + one sum; per port one flow (own) and a
     * dummy state for unconnected ports */
    size_t nbuf = (size_t)(2 * m->nnodes + 2 * nports + 2);
    s->buf = calloc(nbuf, EDL_SLOT);
    unsigned char *b = s->buf;
    s->ports = calloc(s->nc, sizeof *s->ports);
    s->u = calloc(s->nc, sizeof *s->u); s->y = calloc(s->nc, sizeof *s->y);
    s->y_read = calloc(s->nc, sizeof *s->y_read);
    s->usrc = calloc(s->nc, sizeof *s->usrc);
    s->udef = calloc(nin + 1, sizeof(double));
    int kdef = 0;
    for (int i = 0; i < s->nc; i++) {
        const edl_component_desc *d = s->inst[i].d;
        s->ports[i] = calloc(d->nports + 1, sizeof(edl_port_io));
        for (uint32_t p = 0; p < d->nports; p++) {
            s->ports[i][p].state = b; b += EDL_SLOT; /* dummy until connected */
            s->ports[i][p].flow = b; b += EDL_SLOT;
            s->ports[i][p].connected = 0;
        }
        s->u[i] = calloc(d->ninputs + 1, sizeof(double));
        s->y[i] = calloc(d->noutputs + 1, sizeof(double));
        s->y_read[i] = calloc(d->noutputs + 1, 1);
        s->inst[i].hctx.read_by_inputs = s->y_read[i];
        s->inst[i].hctx.reporting = &s->reporting;
        s->usrc[i] = calloc(d->ninputs + 1, sizeof(double *));
        for (uint32_t j = 0; j < d->ninputs; j++) {
            s->udef[kdef] = d->inputs[j].def;
            s->usrc[i][j] = &s->udef[kdef++];
        }
    }
    s->nodes = calloc(m->nnodes + 1, sizeof(sim_node));
    for (int k = 0; k < m->nnodes; k++) {
        const model_node *nd = &m->nodes[k];
        if (nd->kind == NODE_SIGNAL) {
            int src = nd->ends[0].comp;
            for (int j = 1; j < nd->n; j++) {
                s->usrc[nd->ends[j].comp][nd->ends[j].index] = &s->y[src][nd->ends[0].index];
                s->y_read[src][nd->ends[0].index] = 1;
                if (outputs_read(s, nd->ends[j].comp, 0, (uint32_t)nd->ends[j].index)) edge_add(reads, src, nd->ends[j].comp);
            }
            continue;
        }
        sim_node *sn = &s->nodes[s->nnodes++];
        sn->kind = nd->kind;
        sn->comp = nd->ends[0].comp;
        sn->state = b; b += EDL_SLOT;
        sn->sum = b; b += EDL_SLOT;
        edl_port_io *own = &s->ports[sn->comp][nd->ends[0].index];
        own->state = sn->state;
        own->flow = sn->sum;
        own->connected = 1;
        sn->nflow = nd->n - 1;
        sn->flows = calloc(nd->n, sizeof(unsigned char *));
        sn->flow_comp = calloc(nd->n, sizeof(int));
        if (!sn->flows || !sn->flow_comp) return -1;
        for (int j = 1; j < nd->n; j++) {
            edl_port_io *pio = &s->ports[nd->ends[j].comp][nd->ends[j].index];
            pio->state = sn->state;
            pio->connected = 1;
            sn->flows[j - 1] = pio->flow;
            sn->flow_comp[j - 1] = nd->ends[j].comp;
            if (outputs_read(s, nd->ends[j].comp, 1, (uint32_t)nd->ends[j].index)) edge_add(reads, sn->comp, nd->ends[j].comp);
        }
    }
    s->in_val = calloc(m->ninputs + 1, sizeof(double));
    s->in_comp = calloc(m->ninputs + 1, sizeof(double));
    s->in_col = malloc((m->ninputs + 1) * sizeof(int));
    for (int i = 0; i < m->ninputs; i++) {
        s->in_col[i] = -1;
        s->in_val[i] = m->inputs[i].has_def ? m->inputs[i].def : NAN;
        for (int j = 0; j < m->inputs[i].n; j++)
            s->usrc[m->inputs[i].to[j].comp][m->inputs[i].to[j].index] = &s->in_comp[i];
    }
    s->out_src = calloc(m->noutputs + 1, sizeof(double *));
    s->out_val = calloc(m->noutputs + 1, sizeof(double));
    for (int i = 0; i < m->noutputs; i++) {
        const model_output *o = &m->outputs[i];
        s->out_src[i] = o->kind == REF_OUTPUT ? &s->y[o->comp][o->index]
                      : o->kind == REF_INPUT ? &s->u[o->comp][o->index]
                                             : &s->x[s->xoff[o->comp] + o->index];
    }
    s->comp = calloc(s->nc + 1, sizeof(sim_comp));
    if (!s->comp) return -1;
    for (int i = 0; i < s->nc; i++)
        s->comp[i] = (sim_comp){s->inst[i].d, s->inst[i].self, s->ports[i], s->u[i], s->y[i], s->usrc[i], s->xoff[i],
                                s->inst[i].d->ninputs};
    s->with_states = malloc((s->nc + 1) * sizeof(int));
    s->with_step = malloc((s->nc + 1) * sizeof(int));
    for (int i = 0; i < s->nc; i++) {
        if (s->nx[i]) s->with_states[s->nwith_states++] = i;
        if (s->inst[i].d->step_completed) s->with_step[s->nwith_step++] = i;
    }
    return 0;
}

/* The error for component c of group gr, whose values changed on another
 * evaluation: an algebraic loop in a cyclic group, else a declaration that
 * leaves out something outputs() reads. */
static void log_unsettled(const edl_sim *s, const eval_group *gr, int c) {
    if (gr->passes > 1) {
        char names[512] = "";
        for (int r = 0; r < gr->len; r++) {
            strncat(names, r ? ", " : "", sizeof names - strlen(names) - 1);
            strncat(names, s->m->comps[s->order[gr->start + r]].name, sizeof names - strlen(names) - 1);
        }
        edl_logf(s->log, EDL_LOG_ERROR, "%s: algebraic loop through components %s (put a volume or a state between them)",
                 s->m->file, names);
    } else {
        edl_logf(s->log, EDL_LOG_ERROR,
                 "%s: component '%s' (%s): its outputs changed when evaluated again at the same state: "
                 "outputs() reads a port or input its org.edl.dependencies/1 declaration leaves out",
                 s->m->file, s->m->comps[c].name, s->inst[c].d->id);
    }
}

/* One outputs phase must settle every value outputs() writes: evaluated
 * once more at the same (t, x), in order, no component may write anything
 * else.  In a cyclic group a change is an algebraic loop; elsewhere the
 * component read a port or an input before it was written: its
 * org.edl.dependencies/1 declaration leaves out something its outputs()
 * reads (the order follows the declarations, outputs_read).  Checked at the
 * model's given states with NaN inputs as 0; a model that cannot be
 * evaluated there is not checked (its run reports why). */
static int check_order(edl_sim *s) {
    size_t total = 0, k = 0;
    for (int c = 0; c < s->nc; c++) total += edl__written_count(s, c);
    double *snap = malloc((total + 1) * sizeof(double)), *held = malloc(((size_t)s->m->ninputs + 1) * sizeof(double));
    if (!snap || !held) { free(snap); free(held); return -1; }
    /* NaN inputs (not given yet) as 0 for the check only: a run still
     * reports an input left without a value */
    memcpy(held, s->in_val, (size_t)s->m->ninputs * sizeof(double));
    for (int i = 0; i < s->m->ninputs; i++) if (isnan(s->in_val[i])) s->in_val[i] = 0.0;
    edl__inputs_at(s, 0.0);
    int rc = 0;
    if (edl__outputs(s, 0.0, s->x) >= 0) {
        for (int q = 0; q < s->nc; q++) {
            edl__written_values(s, s->order[q], snap + k, 0);
            k += edl__written_count(s, s->order[q]);
        }
        k = 0;
        for (int g = 0; g < s->ngroups && !rc; g++)
            for (int q = 0; q < s->groups[g].len && !rc; q++) {
                int c = s->order[s->groups[g].start + q];
                edl__component_outputs(s, c, 0.0, s->x);
                if (edl__written_values(s, c, snap + k, 1)) {
                    log_unsettled(s, &s->groups[g], c);
                    rc = -1;
                }
                k += edl__written_count(s, c);
            }
    }
    memcpy(s->in_val, held, (size_t)s->m->ninputs * sizeof(double));
    edl__inputs_at(s, 0.0);
    free(snap);
    free(held);
    return rc;
}

void edl_sim_options_default(edl_sim_options *o) {
    memset(o, 0, sizeof *o);
    o->rtol = 1e-6;
    o->atol = 1e-6;
    o->init = EDL_INIT_STEADY;
    o->jac_refresh_steps = 1;
}

edl_sim *edl_sim_create(const edl_model *m, const edl_sim_options *o, edl_log *log) {
    edl_sim *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->m = m;
    s->log = log;
    if (o) s->o = *o; else edl_sim_options_default(&s->o);
    if (s->o.jac_async_steps < 0 || (s->o.jac_async_steps > 0 && s->o.jac_refresh_steps > 1)) {
        edl_logf(log, EDL_LOG_ERROR, "jac_async_steps must be >= 0 and excludes jac_refresh_steps > 1 (%d, %d)",
                 s->o.jac_async_steps, s->o.jac_refresh_steps);
        free(s);
        return NULL;
    }
    s->nc = m->ncomps;
    s->inst = calloc(s->nc + 1, sizeof(edl_instance));
    s->xoff = calloc(s->nc + 1, sizeof(int));
    s->nx = calloc(s->nc + 1, sizeof(int));
    s->fail.comp = s->fail.state = -1;
    s->hold_pin = s->hold_row = s->jump_from = -1;
    edges reads = {0};
    uint64_t *sout = NULL, *dep = NULL;
    int bad = make_instances(s) || wire(s, &reads) || build_order(s, &reads) ||
              build_pattern(s, &sout, &dep);
    if (!bad) build_colors(s);
    s->fd_rel = EDL_FD_REL;
    if (!bad) bad = build_fd_plan(s, sout, dep);
    free(sout); free(dep);
    free(reads.from); free(reads.to);
    if (!bad) bad = check_order(s);
    if (bad) { edl_sim_free(s); return NULL; }
    return s;
}

void edl_sim_free(edl_sim *s) {
    if (!s) return;
    edl__worker_free(s->worker); /* first: its job may be using s's matrix */
    if (s->cvode) CVodeFree(&s->cvode);
    if (s->LS) SUNLinSolFree(s->LS);
    if (s->A) SUNMatDestroy(s->A);
    if (s->LS_kin) SUNLinSolFree(s->LS_kin);
    if (s->A_kin) SUNMatDestroy(s->A_kin);
    if (s->yv) N_VDestroy(s->yv);
    if (s->abstol) N_VDestroy(s->abstol);
    if (s->constraints) N_VDestroy(s->constraints);
    if (s->kv) N_VDestroy(s->kv);
    if (s->bv) N_VDestroy(s->bv);
    if (s->sunctx) SUNContext_Free(&s->sunctx);
    for (int i = 0; i < s->nc; i++) {
        if (s->inst[i].d) edl_instance_release(&s->inst[i]);
        if (s->ports) free(s->ports[i]);
        if (s->u) free(s->u[i]);
        if (s->y) free(s->y[i]);
        if (s->y_read) free(s->y_read[i]);
        if (s->usrc) free(s->usrc[i]);
    }
    for (int i = 0; i < s->nnodes; i++) {
        free(s->nodes[i].flows);
        free(s->nodes[i].flow_comp);
    }
    if (s->groups) for (int g = 0; g < s->ngroups; g++) free_cycle(s->groups[g].cy);
    if (s->state_names) for (int i = 0; i < s->n; i++) free(s->state_names[i]);
    free(s->state_names); free(s->inst); free(s->comp); free(s->xoff); free(s->nx);
    free(s->x); free(s->x_init); free(s->nominal); free(s->xdot); free(s->tmp1); free(s->tmp2); free(s->tmp3); free(s->tmp4);
    free(s->ports); free(s->u); free(s->y); free(s->y_read); free(s->usrc); free(s->udef); free(s->buf);
    free(s->nodes); free(s->order); free(s->groups); free(s->with_states); free(s->with_step);
    free(s->in_val); free(s->in_comp); free(s->in_col); free(s->out_src); free(s->out_val);
    free(s->nt_colptr); free(s->nt_rowind); free(s->nt_map); free(s->jac_full); free(s->nt_out); free(s->nt_list); free(s->nt_live); free(s->nt_species);
    free(s->colptr); free(s->rowind); free(s->sun_colptr); free(s->sun_rowind); free(s->color); free(s->color_start); free(s->color_cols);
    free(s->k1); free(s->k2); free(s->xs); free(s->fjac); free(s->fwt); free(s->fest); free(s->fcomp); free(s->flist); free(s->fmark); free(s->fage);
    free(s->fchg); free(s->fhot); free(s->acc); free(s->x_held); free(s->row_live);
    if (s->dense_inv) {
        edl__dense_inv_free(&s->dense_inv[0]);
        edl__dense_inv_free(&s->dense_inv[1]);
        free(s->dense_inv);
    }
    edl__dense_ws_free(s->dense); free(s->dense);
    free(s);
}

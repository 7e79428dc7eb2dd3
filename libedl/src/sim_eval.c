/* sim_eval.c — evaluating the assembled system: inputs at t, the
 * right-hand side in dependency order, and the coloured FD Jacobian. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "sim_impl.h"

/* Piecewise-linear inputs from the bound cycle (held outside its range). */
static void apply_scale(edl_sim *s) {
    for (int i = 0; i < s->m->ninputs; i++)
        s->in_comp[i] = s->m->inputs[i].scale * s->in_val[i] + s->m->inputs[i].offset;
}

int edl__cycle_row(const edl_sim *s, double t) {
    const double *tt = edl_csv_col(s->cycle, 0), t_tol = t + 1e-13 * (1.0 + fabs(t));
    int nr = edl_csv_nrows(s->cycle), r = s->cyc_row < nr ? s->cyc_row : nr - 1;
    while (r >= 0 && tt[r] > t_tol) r--;
    while (r + 1 < nr && tt[r + 1] <= t_tol) r++;
    return r;
}

void edl__inputs_at(edl_sim *s, double t) {
    const edl_csv *c = s->cycle;
    if (!c) { apply_scale(s); return; }
    int nr = edl_csv_nrows(c);
    const double *tt = edl_csv_col(c, 0);
    int r = s->cyc_row;
    if (r >= nr - 1) r = nr - 2;
    if (r < 0) r = 0;
    while (r > 0 && tt[r] > t) r--;
    while (r < nr - 2 && tt[r + 1] <= t) r++;
    s->cyc_row = r;
    double w = 0.0;
    if (nr >= 2) {
        w = (t - tt[r]) / (tt[r + 1] - tt[r]);
        if (w < 0) w = 0;
        if (w > 1) w = 1;
    }
    int rh = s->hold_pin >= 0 ? s->hold_pin : edl__cycle_row(s, t); /* a held input's row */
    if (rh < 0) rh = 0;
    for (int i = 0; i < s->m->ninputs; i++) {
        int col = s->in_col[i];
        if (col < 0) continue;
        const double *v = edl_csv_col(c, col);
        s->in_val[i] = s->m->inputs[i].hold ? v[rh] : nr >= 2 ? v[r] + w * (v[r + 1] - v[r]) : v[0];
    }
    apply_scale(s);
}

static void record_fail(edl_sim *s, int comp, int state, double t, edl_status st) {
    s->fail = (sim_failure){comp, state, t, st, 0};
}

static void sum_node(sim_node *sn) {
    switch (sn->kind) {
    case NODE_GAS: { /* 0 - f_0 - f_1 ..., term by term (the sign of a zero sum too) */
        edl_gas_flow sum = {0.0, 0.0, {0.0}};
        for (int j = 0; j < sn->nflow; j++) {
            const edl_gas_flow *f = (const edl_gas_flow *)sn->flows[j];
            sum.W -= f->W;
            sum.H -= f->H;
            for (int k = 0; k < EDL_NSPECIES; k++) sum.WX[k] -= f->WX[k];
        }
        *(edl_gas_flow *)sn->sum = sum;
        break;
    }
    case NODE_SHAFT: {
        double tau = 0;
        for (int j = 0; j < sn->nflow; j++) tau -= ((const edl_shaft_flow *)sn->flows[j])->tau;
        ((edl_shaft_flow *)sn->sum)->tau = tau;
        break;
    }
    case NODE_HEAT: {
        double q = 0;
        for (int j = 0; j < sn->nflow; j++) q -= ((const edl_heat_flow *)sn->flows[j])->Q;
        ((edl_heat_flow *)sn->sum)->Q = q;
        break;
    }
    default: break;
    }
}

/* One component's outputs, its inputs gathered first.
 * static: run_group's calls stay direct (the exported name below may be
 * interposed in a shared library, so it would be called through the PLT) */
static edl_status component_outputs(edl_sim *s, int c, double t, const double *x) {
    const sim_comp *k = &s->comp[c];
    for (uint32_t j = 0; j < k->ninputs; j++) k->u[j] = *k->usrc[j];
    edl_eval ev = {t, x + k->xoff, k->ports, k->u, k->y, NULL};
    return k->d->compute_outputs(k->self, &ev);
}
edl_status edl__component_outputs(edl_sim *s, int c, double t, const double *x) {
    return component_outputs(s, c, t, x);
}

size_t edl__written_count(const edl_sim *s, int c) {
    return s->inst[c].d->noutputs + (size_t)s->inst[c].d->nports * (EDL_SLOT / sizeof(double));
}

/* One run of n written doubles into snap: 1 when compared and it differed
 * (then stored), 0 else. */
static int written_run(double *snap, const void *src, size_t n, int compare) {
    if (compare && !memcmp(snap, src, n * sizeof(double))) return 0;
    memcpy(snap, src, n * sizeof(double));
    return compare;
}

int edl__written_values(const edl_sim *s, int c, double *snap, int compare) {
    const edl_component_desc *d = s->inst[c].d;
    const size_t nd = EDL_SLOT / sizeof(double);
    int differ = written_run(snap, s->y[c], d->noutputs, compare);
    snap += d->noutputs;
    for (uint32_t p = 0; p < d->nports; p++, snap += nd)
        differ |= written_run(snap, d->ports[p].role == EDL_ROLE_NODE ? s->ports[c][p].state : s->ports[c][p].flow,
                              nd, compare);
    return differ;
}

/* A cyclic group (a feedthrough cycle): passes over its members, each
 * member evaluated again only when another member (itself too, for a
 * self-loop) changed what it wrote since the member's last evaluation, at
 * most gr->passes passes.  outputs() is a function of what it reads, so a
 * member skipped would write again what it wrote: the values are those of
 * gr->passes full passes, bit for bit, for fewer evaluations (we2011's
 * exhaust manifold and cylinder: two each instead of three).  A member's
 * DISCARD counts only from its last evaluation (earlier ones may have seen
 * inputs not settled yet). */
static int run_cycle(edl_sim *s, const eval_group *gr, double t, const double *x) {
    eval_cycle *cy = gr->cy;
    long tick = 0;
    for (int pass = 0; pass < gr->passes; pass++) {
        int any = 0;
        for (int q = 0; q < gr->len; q++) {
            int need = pass == 0;
            for (int r = 0; r < gr->len && !need; r++)
                need = (r != q || cy->self[q]) && cy->change_at[r] > cy->eval_at[q];
            if (!need) continue;
            any = 1;
            int c = s->order[gr->start + q];
            edl_status st = component_outputs(s, c, t, x);
            if (st > EDL_DISCARD) {
                record_fail(s, c, -1, t, st);
                return -1;
            }
            cy->status[q] = st;
            cy->eval_at[q] = tick;
            /* the first pass changes every member (from another (t, x)) */
            if (edl__written_values(s, c, cy->snap + cy->off[q], pass > 0) || pass == 0) cy->change_at[q] = ++tick;
        }
        if (!any) break;
    }
    int worst = 0;
    for (int q = 0; q < gr->len; q++)
        if (cy->status[q] == EDL_DISCARD) {
            record_fail(s, s->order[gr->start + q], -1, t, EDL_DISCARD);
            worst = 1;
        }
    return worst;
}

/* The outputs of one evaluation group: 0, 1 after a DISCARD (recorded),
 * -1 on an error. */
static int run_group(edl_sim *s, const eval_group *gr, double t, const double *x) {
    if (gr->cy) return run_cycle(s, gr, t, x);
    int c = s->order[gr->start];
    edl_status st = component_outputs(s, c, t, x);
    if (st >= EDL_DISCARD) {
        record_fail(s, c, -1, t, st);
        return st > EDL_DISCARD ? -1 : 1;
    }
    return 0;
}

/* 1 when a value of v[0..n) is infinite or NaN: (bits & exponent) + 2^52
 * has its top bit set exactly for those, so one pass of integer ANDs, adds
 * and ORs (vectorised) tests a whole vector. */
static int any_nonfinite(const double *v, int n) {
    uint64_t acc = 0;
    for (int i = 0; i < n; i++) {
        uint64_t b;
        memcpy(&b, v + i, sizeof b);
        acc |= (b & UINT64_C(0x7ff0000000000000)) + UINT64_C(0x0010000000000000);
    }
    return (int)(acc >> 63);
}

/* Component c's non-finite derivatives recorded (the state found); 1 if any. */
static int blame_nonfinite(edl_sim *s, int c, double t, const double *xdot) {
    const double *xd = xdot + s->xoff[c];
    int worst = 0;
    if (any_nonfinite(xd, s->nx[c]))
        for (int j = 0; j < s->nx[c]; j++)
            if (!isfinite(xd[j])) {
                record_fail(s, c, j, t, EDL_ERROR);
                worst = 1;
            }
    return worst;
}

/* The derivatives of component c, its inputs gathered again (a component
 * evaluated in the first phase gathered them before the feedthrough
 * components that feed it had run): 0, 1 after a DISCARD (or, if check, a
 * non-finite derivative; recorded, recoverable: a smaller step may avoid
 * it), -1 on an error. */
static int run_derivatives(edl_sim *s, int c, double t, const double *x, double *xdot, int check) {
    const sim_comp *k = &s->comp[c];
    int worst = 0;
    for (uint32_t j = 0; j < k->ninputs; j++) k->u[j] = *k->usrc[j];
    edl_eval ev = {t, x + k->xoff, k->ports, k->u, k->y, xdot + k->xoff};
    edl_status st = k->d->compute_derivatives(k->self, &ev);
    if (st >= EDL_DISCARD) {
        record_fail(s, c, -1, t, st);
        if (st > EDL_DISCARD) return -1;
        worst = 1;
    }
    return check ? worst | blame_nonfinite(s, c, t, xdot) : worst;
}

int edl__outputs(edl_sim *s, double t, const double *x) {
    int worst = 0;
    for (int g = 0; g < s->ngroups; g++) {
        int w = run_group(s, &s->groups[g], t, x);
        if (w < 0) return -1;
        worst |= w;
    }
    return worst;
}

int edl__rhs(edl_sim *s, double t, const double *x, double *xdot) {
    s->st.rhs_evals++;
    edl__inputs_at(s, t);
    int worst = edl__outputs(s, t, x);
    if (worst < 0) return -1;
    for (int k = 0; k < s->nnodes; k++) sum_node(&s->nodes[k]);
    for (int q = 0; q < s->nwith_states; q++) {
        int w = run_derivatives(s, s->with_states[q], t, x, xdot, 0);
        if (w < 0) return -1;
        worst |= w;
    }
    /* every derivative finite: one test of the whole vector, the states
     * found only on a failure */
    if (any_nonfinite(xdot, s->n))
        for (int q = 0; q < s->nwith_states; q++) worst |= blame_nonfinite(s, s->with_states[q], t, xdot);
    if (worst) s->st.discards++;
    return worst;
}

/* The RHS at a point that differs from the last full evaluation (same t,
 * inputs already applied) only in the columns of colour col, with the
 * previous colour's perturbed values still in the buffers: only the groups,
 * node sums and derivatives of the colour's FD plan (sim_build.c, build_fd_plan; kept
 * after the colour offsets in color_start) run.  Rows of xdot outside the
 * plan's derivatives are left as they were: no column of the colour reaches
 * them. */
static int rhs_colour(edl_sim *s, double t, const double *x, double *xdot, int col) {
    const int nk = s->ncolors + 1, *go = s->color_start + nk, *dof = s->color_start + 2 * nk,
              *no = s->color_start + 3 * nk, *L = s->color_start + 4 * nk;
    s->st.rhs_evals++;
    int worst = 0;
    for (int q0 = go[col]; q0 < go[col + 1]; q0++) {
        int w = run_group(s, &s->groups[L[q0]], t, x);
        if (w < 0) return -1;
        worst |= w;
    }
    for (int q = no[col]; q < no[col + 1]; q++) sum_node(&s->nodes[L[q]]);
    for (int q = dof[col]; q < dof[col + 1]; q++) {
        int w = run_derivatives(s, L[q], t, x, xdot, 1);
        if (w < 0) return -1;
        worst |= w;
    }
    if (worst) s->st.discards++;
    return worst;
}

/* Increment for column j: s->fd_rel * max(|x_j|, nominal_j), EDL_FD_REL
 * (1e-10) in the time integration.
 *
 * Not CVODE's sqrt(unit roundoff) = 1.5e-8: that choice balances truncation
 * against roundoff for a smooth right-hand side, but ours is only piecewise
 * smooth, and its kinks sit where the states sit for long stretches: every
 * flow component switches its upwind density, enthalpy and composition at
 * zero flow, and a closed leg (truck13l's EGR path with the valve shut)
 * rests at flows of 1e-7..1e-6 kg/s, i.e. pressure differences of 1e-4..1e-3
 * Pa across a laminar restriction -- less than the 2.4e-3 Pa a 1.5e-8
 * relative increment of a volume's mass or energy moves its pressure.  The
 * forward difference then straddles the switch and mixes the two sides' slopes
 * (measured at WHTC t = 271.2 s against a central difference: entries of
 * the EGR volumes' U rows off by 50 % and 100x, a spurious eigenvalue of
 * +2.7e3 /s), and CVODE's modified Newton converges slowly or not at all
 * on the leg's stiff modes.  A 1e-10
 * increment keeps the roundoff of the quotient at about eps/1e-10 = 2e-6
 * (the NASA-7 and isentropic Newton inversions converge to full precision;
 * the WE2011 cylinder's fixed point to 1e-10 K, 3e-13 relative) and shrinks
 * the stretch of state space in which a column straddles a kink 150-fold.
 * truck13l EECU, WHTC 0-300 s, rtol 1e-6: steps 20.4 k -> 18.1 k, RHS 103 k
 * -> 77 k, error vs rtol = atol = 1e-8 1.22 % -> 0.37 % (p99 0.38 -> 0.06 %);
 * we2011: unchanged (17.2 k steps, 0.03 %).
 * The initialisation (KINSOL and its settling fallback, edl_sim_initialize)
 * keeps sqrt(unit roundoff): at a point with a closed leg its Jacobian is
 * singular (the stagnant gas's temperature and composition are free), and
 * with 1e-10 KINSOL missed truck13l's WHSC point 1191.76 rpm / EGR shut and
 * the settling fallback stopped elsewhere on the leg's neutral manifold at
 * 976.58 rpm (residual 1.5e-7/s, within EDL_STEADY_TOL, but the state then
 * drifted 4.8e-6 of its nominal in 1 s: tests/python/test_truck13l.py). */
static double increment(const edl_sim *s, const double *x, int j) {
    double a = fabs(x[j]) > s->nominal[j] ? fabs(x[j]) : s->nominal[j];
    return s->fd_rel * a;
}

/* The columns of colour c into vals: x perturbed in the colour's columns
 * (xp = x elsewhere, and back to x on return), its FD plan run; chg[c]
 * (if chg) raised to the largest change (edl__jac_fd_list). */
static int fd_colour(edl_sim *s, double t, const double *x, const double *f0, double *vals, int c, double *xp,
                     double *f1, double *chg) {
    for (int q = s->color_start[c]; q < s->color_start[c + 1]; q++) {
        int j = s->color_cols[q];
        xp[j] = x[j] + increment(s, x, j);
    }
    int st = rhs_colour(s, t, xp, f1, c);
    s->fd_rhs++;
    if (st) return st;
    for (int q = s->color_start[c]; q < s->color_start[c + 1]; q++) {
        int j = s->color_cols[q];
        double inv = 1.0 / (xp[j] - x[j]);
        for (int k = s->colptr[j]; k < s->colptr[j + 1]; k++) {
            int i = s->rowind[k];
            double v = (f1[i] - f0[i]) * inv;
            if (chg) {
                double d = fabs(v - vals[k]) * s->nominal[j] * s->fwt[i];
                if (d > chg[c]) chg[c] = d;
            }
            vals[k] = v;
        }
        xp[j] = x[j];
    }
    return 0;
}

int edl__jac_fd(edl_sim *s, double t, const double *x, const double *f0, double *vals) {
    double *xp = s->tmp3, *f1 = s->tmp4;
    memcpy(xp, x, (size_t)s->n * sizeof(double));
    s->st.jac_evals++;
    /* the base point into the buffers (f0 may come from an evaluation
     * elsewhere), then per colour only its FD plan */
    int st0 = edl__rhs(s, t, x, f1);
    if (st0) return st0;
    for (int c = 0; c < s->ncolors; c++) {
        int st = fd_colour(s, t, x, f0, vals, c, xp, f1, NULL);
        if (st) return st;
    }
    return 0;
}

int edl__jac_fd_list(edl_sim *s, double t, const double *x, const double *f0, double *vals, const int *list,
                     int count, double *chg) {
    double *xp = s->tmp3, *f1 = s->tmp4;
    memcpy(xp, x, (size_t)s->n * sizeof(double));
    for (int q = 0; q < count; q++) {
        int c = list[q];
        /* colour c's plan also re-runs colour c - 1's groups, so after any
         * other colour d (or after the last colour, before colour 0) the
         * groups d perturbed are first put back to the base point by d's
         * own plan at x */
        if (q > 0 && list[q - 1] != c - 1) {
            int st = rhs_colour(s, t, x, f1, list[q - 1]);
            if (st) return st;
        }
        if (chg) chg[c] = 0.0;
        int st = fd_colour(s, t, x, f0, vals, c, xp, f1, chg);
        if (st) return st;
    }
    return 0;
}

int edl_sim_rhs(edl_sim *s, double t, const double *x, double *xdot) {
    return edl__rhs(s, t, x, xdot);
}

int edl_sim_pattern(const edl_sim *s, const int **colptr, const int **rowind) {
    *colptr = s->colptr;
    *rowind = s->rowind;
    return s->nnz;
}

int edl_sim_ncolors(const edl_sim *s) { return s->ncolors; }

int edl_sim_jacobian_dense(edl_sim *s, double t, const double *x, int colored, double *J) {
    int n = s->n;
    double *f0 = malloc(n * sizeof(double)), *vals = malloc((s->nnz + 1) * sizeof(double));
    int st = edl__rhs(s, t, x, f0);
    memset(J, 0, (size_t)n * n * sizeof(double));
    if (!st && colored) {
        st = edl__jac_fd(s, t, x, f0, vals);
        for (int j = 0; j < n && !st; j++)
            for (int k = s->colptr[j]; k < s->colptr[j + 1]; k++) J[(size_t)j * n + s->rowind[k]] = vals[k];
    } else if (!st) {
        double *xp = malloc(n * sizeof(double)), *f1 = malloc(n * sizeof(double));
        memcpy(xp, x, n * sizeof(double));
        for (int j = 0; j < n && !st; j++) {
            double h = increment(s, x, j);
            xp[j] = x[j] + h;
            st = edl__rhs(s, t, xp, f1);
            for (int i = 0; i < n; i++) J[(size_t)j * n + i] = (f1[i] - f0[i]) / (xp[j] - x[j]);
            xp[j] = x[j];
        }
        free(xp); free(f1);
    }
    free(f0); free(vals);
    return st;
}

void edl__fail_message(edl_sim *s, const char *what) {
    if (s->fail.comp >= 0) {
        const char *cname = s->m->comps[s->fail.comp].name;
        if (s->fail.state >= 0)
            edl_logf(s->log, EDL_LOG_ERROR, "t = %.6g s: %s; component '%s', state '%s' (%s)", s->fail.t, what,
                     cname, s->inst[s->fail.comp].d->states[s->fail.state].symbol,
                     s->fail.negative ? "driven below zero" : s->fail.status == EDL_ERROR ? "not finite" : "largest error");
        else
            edl_logf(s->log, EDL_LOG_ERROR, "t = %.6g s: %s; component '%s' returned %s", s->fail.t, what, cname,
                     s->fail.status == EDL_DISCARD ? "DISCARD" : s->fail.status == EDL_FATAL ? "FATAL" : "ERROR");
    } else
        edl_logf(s->log, EDL_LOG_ERROR, "t = %.6g s: %s", s->t, what);
}

/* ---- accessors ------------------------------------------------------------- */
int edl_sim_nstates(const edl_sim *s) { return s->n; }
const char *edl_sim_state_name(const edl_sim *s, int i) { return s->state_names[i]; }
int edl_sim_find_state(const edl_sim *s, const char *name) {
    for (int i = 0; i < s->n; i++) if (strcmp(s->state_names[i], name) == 0) return i;
    return -1;
}
double *edl_sim_states(edl_sim *s) { return s->x; }
const double *edl_sim_nominal(const edl_sim *s) { return s->nominal; }
double edl_sim_time(const edl_sim *s) { return s->t; }
double edl_sim_get_input(const edl_sim *s, int i) { return s->in_val[i]; }

void edl__report_eval(edl_sim *s, double t, const double *x, double *xdot) {
    s->reporting = 1; /* every output, those no input reads too (output_wanted) */
    edl__rhs(s, t, x, xdot);
    s->reporting = 0;
    s->st.rhs_evals--; /* output evaluation is not a solver RHS evaluation */
}

const double *edl_sim_outputs(edl_sim *s) {
    edl__report_eval(s, s->t, s->x, s->xdot);
    for (int i = 0; i < s->m->noutputs; i++) s->out_val[i] = *s->out_src[i];
    return s->out_val;
}

int edl_sim_set_input_at(edl_sim *s, int i, double v) {
    if (i < 0 || i >= s->m->ninputs) {
        edl_logf(s->log, EDL_LOG_ERROR, "model '%s': input index %d out of range (%d inputs)", s->m->name, i,
                 s->m->ninputs);
        return -1;
    }
    s->in_col[i] = -1;
    s->in_val[i] = v;
    return 0;
}

int edl_sim_set_input(edl_sim *s, const char *name, double v) {
    int i = edl_model_find_input(s->m, name);
    if (i < 0) {
        edl_logf(s->log, EDL_LOG_ERROR, "model '%s' has no input '%s'", s->m->name, name);
        return -1;
    }
    return edl_sim_set_input_at(s, i, v);
}

int edl_sim_bind_cycle(edl_sim *s, const edl_csv *c) {
    int bad = 0;
    if (edl_csv_ncols(c) < 1 || strcmp(edl_csv_header(c, 0), "time") != 0) {
        edl_logf(s->log, EDL_LOG_ERROR, "%s: first column must be 'time' [s]", edl_csv_name(c));
        return -1;
    }
    if (edl_csv_nrows(c) < 1) {
        edl_logf(s->log, EDL_LOG_ERROR, "%s: no data rows", edl_csv_name(c));
        return -1;
    }
    if (edl_csv_check_increasing(c, 0, s->log)) return -1;
    for (int i = 0; i < s->m->ninputs; i++) {
        int col = edl_csv_find(c, s->m->inputs[i].name);
        if (col < 0 && !s->m->inputs[i].has_def) {
            char why[256];
            snprintf(why, sizeof why, "input '%s' of model '%s'", s->m->inputs[i].name, s->m->name);
            edl_csv_require(c, s->m->inputs[i].name, why, s->log);
            bad = 1;
        }
        s->in_col[i] = col;
    }
    if (bad) return -1;
    s->cycle = c;
    s->cyc_row = 0;
    s->hold_pin = s->hold_row = s->jump_from = -1;
    s->row_checked = 0;
    return 0;
}

void edl_sim_get_stats(const edl_sim *s, edl_sim_stats *st) { *st = s->st; }

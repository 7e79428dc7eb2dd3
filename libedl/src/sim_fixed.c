/* sim_fixed.c — the fixed-step integrator: ROS2, a linearly implicit
 * W-method, with the matrix made every step, refreshed over R steps
 * (jac_refresh_steps) or made on a worker thread (jac_async_steps,
 * sim_worker.c; dense mode in dense_solve.c).  sim_solve.c drives it
 * (edl__start_fixed at a (re)start, edl__fixed_step per step). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "sim_impl.h"

/* ---- fixed step: ROS2 (Verwer et al. 1999), gamma = 1 + 1/sqrt(2):
 *   (I - g h W) k1 = f(t, x)
 *   (I - g h W) k2 = f(t + h, x + h k1) - 2 k1
 *   x+ = x + 1.5 h k1 + 0.5 h k2
 * second order and L-stable with W = J; a W-method: order 2 for any matrix
 * W; one KLU refactorisation a step.
 *
 * jac_refresh_steps R > 1: W is the FD Jacobian kept between steps, of which
 * each step refreshes
 *   - the next ceil(ncolors / R) colours of a round (all of them over R steps),
 *   - the "hot" colours: those whose entries of h J (nominal units) moved by
 *     more than FIX_HOT a step at their last refresh,
 *   - the colours of the components of the (up to FIX_PICKS) states whose
 *     stage difference |x+ - (x + h k1)| (nominal units) exceeded FIX_EST_LO
 *     in the last step, up to as many colours again as the round's;
 * and a step whose stage difference exceeds FIX_EST_HI is taken again with
 * the whole Jacobian at (t, x) (s->st.fixed_retries).
 * Why: with W = r J on a mode y' = lambda y the step's factor stays within
 * 1 for every h lambda < 0 only while r >= ~0.15 (max |R| = 6.4 at r = 0.1,
 * 46 at 0.05).  truck13l's stiff volumes (the EGR legs v_egr1/v_egr2, the
 * post-turbine pt: entries of h J up to 4e3, flow laws whose conductance
 * changes 300-fold within a few ms near zero pressure drop) make such a W
 * within 2..8 steps: a plain round unstable in 0.02 s from the model's
 * states and at WHTC 37.3 s warm (R = 8), its amplification's spectral
 * radius 1.3..4.8 against 1.0 with the fresh J.
 * FIX_HOT trades accuracy for cost (truck13l, R = 8, WHTC 31..91 s warm /
 * 1..61 s from the steady state; error vs CVODE rtol 1e-8, p99 / max of the
 * bench metric; R = 1: 3.66 M RHS, 0.016 % / 0.037 %):
 *   0.03:  1.70 M RHS, 0.37 % / 8.0 % (p_pt: 81 Pa on a 113 Pa range)
 *   0.01:  2.09 M RHS, 0.11 % / 0.41 %
 *   0.003: 2.41 M RHS, 0.016 % / 0.10 %
 * retries 1..6 in 60 000 steps in each.  With the fixed step landing on the
 * cycle rows (the WHTC's held motoring flag no longer switches a step late)
 * the warm run's max error at 0.01 is 1.69 % (p_pt), at 0.003 0.037 %
 * (W_egr; per-step minimum p99.9 231 -> 245 us; we2011 unchanged, 8 us):
 * 0.003, to stay within the 1 % the fixed step is held to. */
#define FIX_HOT 0.003
#define FIX_EST_LO 1e-4 /* R = 1 runs: p99.9 of the stage difference 8e-5 */
#define FIX_EST_HI 1e-2 /* R = 1: never above 1.7e-2 in 60 s of WHTC */
#define FIX_PICKS 3

/* Colours of the round per step: ceil(ncolors / R), all of them for R <= 1. */
static int fixed_colours_per_step(const edl_sim *s) {
    int r = s->o.jac_refresh_steps > 1 ? s->o.jac_refresh_steps : 1;
    return (s->ncolors + r - 1) / r;
}

static void add_colour(edl_sim *s, int c, int *count) {
    if (s->fmark[c] == s->fjac_stamp) return;
    s->fmark[c] = s->fjac_stamp;
    s->flist[(*count)++] = c;
}

/* This step's colours (see above) into s->flist, ascending; their count. */
static int fixed_refresh_list(edl_sim *s, int per) {
    int count = 0;
    s->fjac_stamp++;
    for (int q = 0; q < per; q++) add_colour(s, (s->fjac_next + q) % s->ncolors, &count);
    for (int pick = 0; pick < FIX_PICKS && count < 2 * per; pick++) {
        int bi = -1;
        double best = FIX_EST_LO;
        for (int i = 0; i < s->n; i++)
            if (s->fest[i] > best) { best = s->fest[i]; bi = i; }
        if (bi < 0) break;
        int c = s->fcomp[bi];
        for (int j = s->xoff[c]; j < s->xoff[c] + s->nx[c]; j++) {
            s->fest[j] = 0.0; /* picked */
            if (count < 2 * per) add_colour(s, s->color[j], &count);
        }
    }
    for (int c = 0; c < s->ncolors; c++)
        if (s->fhot[c] > FIX_HOT) add_colour(s, c, &count);
    for (int q = 1; q < count; q++) /* insertion sort: a few dozen colours */
        for (int r = q; r > 0 && s->flist[r - 1] > s->flist[r]; r--) {
            int tmp = s->flist[r];
            s->flist[r] = s->flist[r - 1];
            s->flist[r - 1] = tmp;
        }
    return count;
}

/* W at (t, x) into A (f0 = f(t, x) just evaluated): the whole FD Jacobian
 * if fresh, the kept one is incomplete or every colour is due each step;
 * else some colours of the kept one (fixed_refresh_list). */
static int fixed_jacobian(edl_sim *s, double h, const double *f0, int fresh, SUNMatrix A) {
    int per = fixed_colours_per_step(s);
    /* the fixed step's matrix is the whole pattern (newton_choose) */
    if (per >= s->ncolors) return edl__jac_fd(s, s->t, s->x, f0, SUNSparseMatrix_Data(A));
    if (fresh || !s->fjac_valid) {
        if (edl__jac_fd(s, s->t, s->x, f0, s->fjac)) return -1;
        s->fjac_valid = 1;
        s->fjac_next = 0;
        for (int c = 0; c < s->ncolors; c++) s->fage[c] = s->fjac_stamp;
    } else {
        int count = fixed_refresh_list(s, per);
        if (edl__jac_fd_list(s, s->t, s->x, f0, s->fjac, s->flist, count, s->fchg)) return -1;
        for (int q = 0; q < count; q++) { /* h |dJ| a step since the colour's last refresh */
            int c = s->flist[q];
            s->fhot[c] = h * s->fchg[c] / (double)(s->fjac_stamp - s->fage[c]);
            s->fage[c] = s->fjac_stamp;
        }
        s->fjac_next += per;
        if (s->fjac_next >= s->ncolors) { s->fjac_next -= s->ncolors; s->st.jac_evals++; }
    }
    memcpy(SUNSparseMatrix_Data(A), s->fjac, (size_t)s->nnz * sizeof(double));
    return 0;
}

#define ROS2_GAMMA (1.0 + 1.0 / sqrt(2.0))

int edl__fixed_matrix(edl_sim *s, double t, const double *x, double h, SUNMatrix A, SUNLinearSolver LS,
                      int strict, edl__dense_inv *minv) {
    if (edl__rhs(s, t, x, s->xdot) || edl__jac_fd(s, t, x, s->xdot, SUNSparseMatrix_Data(A))) return -1;
    SUNMatScaleAddI(-(ROS2_GAMMA * h), A);
    if (minv) return edl__dense_invert(s->dense, A, edl__sls_scale(LS), minv);
    edl__sls_set_strict(LS, strict);
    int st = SUNLinSolSetup(LS, A);
    edl__sls_set_strict(LS, 0);
    return st ? -1 : 0;
}

/* The matrix the steps solve with and its solver: the simulation's own, or
 * (jac_async_steps) the worker sim's after an odd number of hand-overs. */
static SUNMatrix front_A(const edl_sim *s) { return s->front_worker ? edl__worker_sim(s->worker)->A : s->A; }
static SUNLinearSolver front_LS(const edl_sim *s) {
    return s->front_worker ? edl__worker_sim(s->worker)->LS : s->LS;
}

/* k = M^-1 r: with the dense inverse (dense mode) or KLU's factors. */
static int fixed_solve(edl_sim *s, SUNMatrix A, SUNLinearSolver LS, const double *r, double *k) {
    if (s->minv) {
        edl__dense_solve(s->dense, s->minv, s->nominal, r, k);
        return 0;
    }
    double *b = N_VGetArrayPointer(s->bv);
    if (b != r) memcpy(b, r, (size_t)s->n * sizeof(double));
    if (SUNLinSolSolve(LS, A, s->kv, s->bv, 0)) return -1;
    memcpy(k, N_VGetArrayPointer(s->kv), (size_t)s->n * sizeof(double));
    return 0;
}

enum { FIX_ROUND, FIX_FRESH, FIX_KEEP }; /* a step's matrix: refreshed per jac_refresh_steps, fresh, as it is */

/* One attempt at a step of h from (t, x) into xs; x and t stay as they were.
 * 0 ok, -1 failure (recorded for the message). */
static int fixed_attempt(edl_sim *s, double h, int how) {
    int n = s->n;
    double *x = s->x, *f0 = s->xdot, *xs = s->xs;
    SUNMatrix A = front_A(s);
    SUNLinearSolver LS = front_LS(s);
    int st = edl__rhs(s, s->t, x, f0);
    if (st) return -1;
    if (how != FIX_KEEP) {
        if (fixed_jacobian(s, h, f0, how == FIX_FRESH, A)) return -1;
        SUNMatScaleAddI(-(ROS2_GAMMA * h), A); /* M = I - g h W */
        if (s->minv) {
            st = edl__dense_invert(s->dense, A, edl__sls_scale(LS), s->minv);
        } else {
            /* a near-singular M from a partly aged W: retaken with a fresh one
             * (fixed_step) rather than refactorised with new pivots (allocations) */
            edl__sls_set_strict(LS, s->fjac && how != FIX_FRESH);
            st = SUNLinSolSetup(LS, A);
            edl__sls_set_strict(LS, 0);
        }
        if (st) return -1;
        s->st.lin_setups++;
        if (s->minv) s->st.dense_inversions++;
        else s->st.klu_factorizations++;
    }
    double *b = N_VGetArrayPointer(s->bv), *k1 = s->k1, *k2 = s->k2;
    if (fixed_solve(s, A, LS, f0, k1)) return -1;
    for (int i = 0; i < n; i++) xs[i] = x[i] + h * k1[i];
    if (edl__rhs(s, s->t + h, xs, b)) return -1;
    for (int i = 0; i < n; i++) b[i] -= 2.0 * k1[i];
    if (fixed_solve(s, A, LS, b, k2)) return -1;
    for (int i = 0; i < n; i++) xs[i] = x[i] + h * (1.5 * k1[i] + 0.5 * k2[i]);
    const double *posv = N_VGetArrayPointer(s->constraints); /* 1 for positive states */
    for (int i = 0; i < n; i++) {
        if (isfinite(xs[i]) && !(posv[i] != 0.0 && xs[i] < 0)) continue;
        int c = 0;
        edl__is_positive(s, i, &c); /* the component, for the message */
        s->fail = (sim_failure){c, i - s->xoff[c], s->t + h, EDL_ERROR, isfinite(xs[i])};
        return -1;
    }
    return 0;
}

/* max_i |x+ - (x + h k1)|_i / nominal_i = |0.5 h (k1 + k2)|_i / nominal_i over
 * the states other than accumulators (which feed no derivative); per state
 * into s->fest. */
static double stage_difference(edl_sim *s, double h) {
    double m = 0.0;
    for (int i = 0; i < s->n; i++) {
        double e = fabs(0.5 * h * (s->k1[i] + s->k2[i])) * s->fwt[i];
        s->fest[i] = e;
        if (e > m) m = e;
    }
    return m;
}

/* jac_async_steps L: at every L-th step since the matrix was made here the
 * worker's last job (posted L steps before) becomes the steps' matrix, and
 * a job at this step's (t, x) is posted on the other matrix.  A step of
 * another length than H (the end of an advance off the step grid), the
 * first step of a (re)start and a retaken step make the matrix here, fresh,
 * and count again; a job posted before that is dropped at its hand-over. */
static void async_handover(edl_sim *s) {
    int late = 0;
    long rhs = 0;
    int rc = edl__worker_wait(s->worker, &late, &rhs);
    s->st.async_waits += late;
    if (rc == 0 && !s->job_stale) {
        if (s->minv) { /* dense: the worker factorises its own matrix, the inverses swap */
            edl__dense_inv *m = s->minv;
            s->minv = s->minv_back;
            s->minv_back = m;
        } else { /* KLU: the factorisations swap */
            s->front_worker ^= 1;
        }
        s->st.rhs_evals += rhs;
        s->st.jac_evals++;
        s->st.lin_setups++;
        if (s->minv) s->st.dense_inversions++;
        else s->st.klu_factorizations++;
    } else if (rc < 0) {
        edl_logf(s->log, EDL_LOG_DEBUG, "t = %g s: the worker's matrix failed; the one in use is kept", s->t);
    }
    edl_sim *w = edl__worker_sim(s->worker);
    edl__inputs_at(s, s->t);
    edl__worker_post(s->worker, s->t, s->x, s->in_val, s->front_worker ? s->A : w->A,
                     s->front_worker ? s->LS : w->LS, s->minv_back);
    s->job_stale = 0;
}

/* A step; with a partly aged W one that fails or whose stage difference
 * exceeds FIX_EST_HI is taken again with the whole Jacobian at (t, x). */
int edl__fixed_step(edl_sim *s, double h) {
    int aged = fixed_colours_per_step(s) < s->ncolors, how = FIX_ROUND;
    if (s->worker) {
        if (s->fk > 0 && s->fk % s->o.jac_async_steps == 0) async_handover(s);
        int on_grid = fabs(h - s->o.fixed_step) <= 1e-6 * s->o.fixed_step;
        how = s->fk > 0 && on_grid ? FIX_KEEP : FIX_FRESH;
        aged = how == FIX_KEEP;
        if (!on_grid) s->fk = -1;
    }
    int rc = fixed_attempt(s, h, how);
    if (aged && (rc || stage_difference(s, h) > FIX_EST_HI)) {
        s->st.fixed_retries++;
        rc = fixed_attempt(s, h, how = FIX_FRESH);
        if (!rc) stage_difference(s, h);
        if (s->worker) s->fk = 0;
    }
    if (s->worker && how == FIX_FRESH) s->job_stale = 1;
    if (rc) return -1;
    memcpy(s->x, s->xs, (size_t)s->n * sizeof(double));
    s->t += h;
    s->st.steps++;
    edl__step_completed(s, s->t, s->x);
    if (s->worker) {
        s->fk++;
        edl__worker_record(s->worker, s->t, s->x, s->in_val);
    }
    return 0;
}

/* Dense mode while n^2 <= 8 x the entries of KLU's solve: a vector unit's
 * eight doubles against KLU's one at a time (dense_solve.c).  truck13l EECU:
 * 10 201 against 8 x 3 912. */
#define DENSE_PER_KLU_ENTRY 8.0

/* jac_async_steps: the worker, made at the first start, its matrix set up
 * with a first factorisation (the one that allocates) at the start state;
 * at a restart the running job is waited for and dropped. */
static int start_async(edl_sim *s) {
    if (!s->worker) {
        s->worker = edl__worker_create(s);
        if (!s->worker) return -1;
        edl_sim *w = edl__worker_sim(s->worker);
        if (edl__start(w)) return -1;
        edl__inputs_at(s, s->t);
        memcpy(w->in_val, s->in_val, (size_t)s->m->ninputs * sizeof(double));
        if (edl__fixed_matrix(w, s->t, s->x, s->o.fixed_step, w->A, w->LS, 0, NULL)) {
            edl_logf(s->log, EDL_LOG_ERROR, "t = %g s: the worker's first matrix failed", s->t);
            return -1;
        }
        /* dense mode where the product with the inverse (n^2 entries, eight
         * at a time) beats KLU's solve (its entries one at a time) */
        if ((double)s->n * s->n <= DENSE_PER_KLU_ENTRY * edl__klu_solve_entries(w->LS) && edl__dense_available()) {
            s->dense_inv = calloc(2, sizeof *s->dense_inv); /* zeroed: free-able however far this gets */
            s->dense = calloc(1, sizeof *s->dense);
            w->dense = calloc(1, sizeof *w->dense);
            if (!s->dense_inv || !s->dense || !w->dense || edl__dense_inv_init(&s->dense_inv[0], s->n) ||
                edl__dense_inv_init(&s->dense_inv[1], s->n) || edl__dense_ws_init(s->dense, s->n, s->nnz) ||
                edl__dense_ws_init(w->dense, s->n, s->nnz))
                return -1;
            s->minv = &s->dense_inv[0];
            s->minv_back = &s->dense_inv[1];
        }
    } else {
        int late;
        long rhs;
        edl__worker_wait(s->worker, &late, &rhs);
        edl__worker_reset(s->worker);
    }
    s->front_worker = 0;
    s->fk = 0;
    return 0;
}

int edl__start_fixed(edl_sim *s) {
    if (edl__ensure_linear(s)) return -1;
    if (!s->constraints) { /* the positive states, looked up once (not per step) */
        s->constraints = edl__nv_new(s->n, s->sunctx);
        double *cs = N_VGetArrayPointer(s->constraints);
        for (int i = 0; i < s->n; i++) { int c; cs[i] = edl__is_positive(s, i, &c) ? 1.0 : 0.0; }
    }
    if (!s->kv) {
        s->kv = edl__nv_new(s->n, s->sunctx);
        s->bv = edl__nv_new(s->n, s->sunctx);
        s->k1 = calloc(s->n, sizeof(double));
        s->k2 = calloc(s->n, sizeof(double));
        s->xs = calloc(s->n, sizeof(double));
    }
    int aged = fixed_colours_per_step(s) < s->ncolors;
    if ((aged || s->o.jac_async_steps > 0) && !s->fwt) { /* the stage difference's weights */
        int n1 = s->n + 1;
        s->fwt = malloc((size_t)n1 * sizeof(double));
        s->fest = calloc((size_t)n1, sizeof(double));
        s->fcomp = malloc((size_t)n1 * sizeof(int));
        if (!s->fwt || !s->fest || !s->fcomp) return -1;
        for (int c = 0; c < s->nc; c++)
            for (int j = 0; j < s->nx[c]; j++) {
                int i = s->xoff[c] + j;
                s->fcomp[i] = c;
                s->fwt[i] = (s->inst[c].d->states[j].flags & EDL_STATE_ACCUMULATOR) ? 0.0 : 1.0 / s->nominal[i];
            }
    }
    if (aged && !s->fjac) { /* the Jacobian kept between steps, per colour its age */
        int nk = s->ncolors + 1;
        s->fjac = malloc((size_t)(s->nnz + 1) * sizeof(double));
        s->flist = malloc((size_t)nk * sizeof(int));
        s->fmark = calloc((size_t)nk, sizeof(long));
        s->fage = calloc((size_t)nk, sizeof(long));
        s->fchg = calloc((size_t)nk, sizeof(double));
        s->fhot = calloc((size_t)nk, sizeof(double));
        if (!s->fjac || !s->flist || !s->fmark || !s->fage || !s->fchg || !s->fhot) return -1;
    }
    s->fjac_valid = 0; /* the whole Jacobian at the first step of a (re)start */
    if (s->fest) memset(s->fest, 0, (size_t)s->n * sizeof(double));
    if (s->fhot) memset(s->fhot, 0, (size_t)s->ncolors * sizeof(double));
    return s->o.jac_async_steps > 0 ? start_async(s) : 0;
}

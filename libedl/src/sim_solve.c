/* sim_solve.c — time integration (CVODE BDF + KLU; the fixed step in
 * sim_fixed.c), the KLU wrapper both use, steady-state initialisation
 * (KINSOL + KLU) and the cycle run loop. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <cvode/cvode.h>
#include <kinsol/kinsol.h>
#include "sim_impl.h"

/* The component holding state i (the last one whose offset is <= i: the
 * offsets are the running sum of the state counts, sim_build.c), and the
 * state's descriptor. */
static int state_comp(const edl_sim *s, int i) {
    if (i < 0 || i >= s->n) return -1;
    int lo = 0, hi = s->nc - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (s->xoff[mid] <= i) lo = mid;
        else hi = mid - 1;
    }
    return lo;
}
static const edl_state_desc *state_desc(const edl_sim *s, int i) {
    int c = state_comp(s, i);
    return &s->inst[c].d->states[i - s->xoff[c]];
}

/* ---- SUNDIALS callbacks ------------------------------------------------------ */
static int cv_rhs(sunrealtype t, N_Vector y, N_Vector yd, void *user) {
    return edl__rhs(user, t, N_VGetArrayPointer(y), N_VGetArrayPointer(yd));
}

/* The coloured FD Jacobian into J's values (J has the system's pattern,
 * fp_matrix below). */
static int fill_jac(edl_sim *s, double t, const double *x, const double *f0, SUNMatrix J) {
    return edl__jac_fd(s, t, x, f0, SUNSparseMatrix_Data(J));
}

/* The FD Jacobian into CVODE's matrix J (Newton pattern): differenced on
 * the whole pattern's colours (a trace column left out of the matrix still
 * moves the other rows, and sharing a colour with them would corrupt their
 * entries), then the Newton pattern's entries gathered. */
static int fill_newton_jac(edl_sim *s, double t, const double *x, const double *f0, SUNMatrix J) {
    if (!s->nt_map) return fill_jac(s, t, x, f0, J);
    int rc = edl__jac_fd(s, t, x, f0, s->jac_full);
    double *vals = SUNSparseMatrix_Data(J);
    for (int k = 0; k < s->nt_nnz; k++) vals[k] = s->jac_full[s->nt_map[k]];
    if (s->nt_live && !rc) {
        /* a silent entry that is nonzero now: first one branch-free pass
         * (it is rare, and a test per entry was mispredicted) */
        int any = 0;
        for (int k = 0; k < s->nnz; k++) any |= !s->nt_live[k] & (s->jac_full[k] != 0.0);
        for (int k = 0; any && k < s->nnz; k++)
            if (!s->nt_live[k] && s->jac_full[k] != 0.0) { /* back in at the end of this step */
                s->nt_live[k] = 1;
                s->nt_grow = 1;
            }
    }
    return rc;
}

static int cv_jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *user, N_Vector t1,
                  N_Vector t2, N_Vector t3) {
    return fill_newton_jac(user, t, N_VGetArrayPointer(y), N_VGetArrayPointer(fy), J);
}

static void sun_err(int code, const char *module, const char *fn, char *msg, void *user) {
    edl_sim *s = user;
    edl_logf(s->log, code < 0 ? EDL_LOG_DEBUG : EDL_LOG_DEBUG, "%s %s: %s", module, fn, msg);
}

/* ---- KLU on the nominal-scaled system -----------------------------------------
 * The states span many orders of magnitude (trace-species masses of 1e-12 kg
 * beside internal energies of 1e5 J), and so do the columns of I - gamma J.
 * KLU scales rows only; its cheap condition estimate (min/max pivot) then
 * reports a near-singular matrix, SUNLinSol_KLU falls back to a condest and
 * a fresh factorisation with new pivots (and allocations) on many setups,
 * and the pivots are chosen on badly scaled columns.  This wrapper hands
 * KLU  D^-1 A D  (D = diag(nominal)): the Jacobian in nominal units, whose
 * entries are rates of order one per second, and solves A x = b as
 * (D^-1 A D)(D^-1 x) = D^-1 b.  For CVODE and the fixed-step mode A is
 * scaled in place in setup (they rebuild it before every setup and never
 * read it otherwise); KINSOL reads its J again (the line search's J p), so
 * its wrapper factorises a scaled copy (own). */
typedef struct {
    SUNLinearSolver klu;
    const double *nominal;
    double *scale;            /* nominal[j] / nominal[row] per entry, in pattern order */
    SUNMatrix own;            /* NULL: scale A in place */
    int strict;               /* refuse a near-singular matrix (sls_set_strict) */
} scaled_ls;

static SUNLinearSolver_Type sls_type(SUNLinearSolver S) { return SUNLINEARSOLVER_DIRECT; }
static SUNLinearSolver_ID sls_id(SUNLinearSolver S) { return SUNLINEARSOLVER_CUSTOM; }
static int sls_init(SUNLinearSolver S) { return SUNLinSolInitialize_KLU(((scaled_ls *)S->content)->klu); }
static int sls_setup(SUNLinearSolver S, SUNMatrix A) {
    scaled_ls *c = S->content;
    double *v = SUNSparseMatrix_Data(A), *w = c->own ? SUNSparseMatrix_Data(c->own) : v;
    sunindextype nnz = SUNSparseMatrix_IndexPointers(A)[SUNSparseMatrix_Columns(A)];
    for (sunindextype k = 0; k < nnz; k++) w[k] = v[k] * c->scale[k];
    SUNMatrix M = c->own ? c->own : A;
    if (c->strict) {
        /* SUNLinSolSetup_KLU's refactorisation without its fallback: where
         * the pivots' ratio (klu_rcond) is below uround^(2/3) it estimates
         * the condition number and factorises anew with fresh pivots, which
         * allocates; strict setups report such a matrix as a recoverable
         * failure instead, for the caller to build a better one */
        sun_klu_symbolic *sym = SUNLinSol_KLUGetSymbolic(c->klu);
        sun_klu_numeric *num = SUNLinSol_KLUGetNumeric(c->klu);
        sun_klu_common *com = SUNLinSol_KLUGetCommon(c->klu);
        if (!sym || !num) return SUNLinSolSetup_KLU(c->klu, M); /* not factorised yet */
        if (!sun_klu_refactor(SUNSparseMatrix_IndexPointers(M), SUNSparseMatrix_IndexValues(M), w, sym, num, com) ||
            !sun_klu_rcond(sym, num, com) || com->rcond < pow(SUN_UNIT_ROUNDOFF, 2.0 / 3.0))
            return SUNLS_PACKAGE_FAIL_REC;
        return SUNLS_SUCCESS;
    }
    return SUNLinSolSetup_KLU(c->klu, M);
}
void edl__sls_set_strict(SUNLinearSolver S, int strict) { ((scaled_ls *)S->content)->strict = strict; }
static int sls_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol) {
    scaled_ls *c = S->content;
    sunindextype n = N_VGetLength(x);
    double *xv = N_VGetArrayPointer(x);
    const double *bv = N_VGetArrayPointer(b);
    for (sunindextype i = 0; i < n; i++) xv[i] = bv[i] / c->nominal[i];
    int rc = SUNLinSolSolve_KLU(c->klu, c->own ? c->own : A, x, x, tol);
    for (sunindextype i = 0; i < n; i++) xv[i] *= c->nominal[i];
    return rc;
}
static sunindextype sls_lastflag(SUNLinearSolver S) { return SUNLinSolLastFlag_KLU(((scaled_ls *)S->content)->klu); }
static int sls_free(SUNLinearSolver S) {
    if (!S) return 0;
    scaled_ls *c = S->content;
    if (c) {
        SUNLinSolFree(c->klu);
        if (c->own) SUNMatDestroy(c->own);
        free(c->scale);
        free(c);
    }
    S->content = NULL;
    SUNLinSolFreeEmpty(S);
    return 0;
}

const double *edl__sls_scale(SUNLinearSolver LS) { return ((scaled_ls *)LS->content)->scale; }

double edl__klu_solve_entries(SUNLinearSolver LS) {
    sun_klu_numeric *num = SUNLinSol_KLUGetNumeric(((scaled_ls *)LS->content)->klu);
    return num ? (double)num->lnz + (double)num->unz + (double)num->nzoff : 0.0;
}

/* KLU on the matrix M (its pattern: the scale factors), factorising own if
 * not NULL (then own is M) or M in place. */
static SUNLinearSolver scaled_klu(edl_sim *s, SUNLinearSolver klu, SUNMatrix own, SUNMatrix M) {
    if (!klu) { if (own) SUNMatDestroy(own); return NULL; }
    SUNLinearSolver S = SUNLinSolNewEmpty(s->sunctx);
    scaled_ls *c = calloc(1, sizeof *c);
    const sunindextype *cp = SUNSparseMatrix_IndexPointers(M), *ri = SUNSparseMatrix_IndexValues(M);
    double *scale = malloc((size_t)(cp[s->n] + 1) * sizeof(double));
    if (!S || !c || !scale) {
        free(c); free(scale);
        if (S) SUNLinSolFreeEmpty(S);
        SUNLinSolFree(klu);
        if (own) SUNMatDestroy(own);
        return NULL;
    }
    /* the nominals are set when the system is built and never change */
    for (int j = 0; j < s->n; j++)
        for (sunindextype k = cp[j]; k < cp[j + 1]; k++) scale[k] = s->nominal[j] / s->nominal[ri[k]];
    c->klu = klu;
    c->own = own;
    c->nominal = s->nominal;
    c->scale = scale;
    S->content = c;
    S->ops->gettype = sls_type;
    S->ops->getid = sls_id;
    S->ops->initialize = sls_init;
    S->ops->setup = sls_setup;
    S->ops->solve = sls_solve;
    S->ops->lastflag = sls_lastflag;
    S->ops->free = sls_free;
    return S;
}

/* ---- I - gamma J on a fixed pattern ----------------------------------------------
 * CVLS rebuilds A = I - gamma J before each setup from the Jacobian it saved
 * in a clone of A: SUNMatCopy (J to the clone, or back), SUNMatZero (before
 * the Jacobian callback) and SUNMatScaleAddI; KINLS calls SUNMatZero.
 * SUNDIALS' sparse versions check capacities, copy or clear the index arrays
 * and search each column for its diagonal.  Here the pattern is the system's
 * sparsity, the same for the whole run, with the diagonal in it (a
 * component's own block is full, sim_build.c); it is written into the matrix
 * and each clone when they are made and KLU only reads it, so these ops
 * touch the values only.  The matrix's ops table carries the position of
 * each column's diagonal entry after it (fp_ops): SUNDIALS allocates a
 * matrix's table with malloc and frees it with free (SUNMatNewEmpty,
 * SUNMatFreeEmpty), so a longer block in its place goes with the matrix. */
typedef struct {
    struct _generic_SUNMatrix_Ops ops; /* first: freed as the matrix's table */
    sunindextype diag[];               /* per column, the index of its diagonal entry */
} fp_ops;
static sunindextype fp_nnz(SUNMatrix A) { return SM_INDEXPTRS_S(A)[SM_COLUMNS_S(A)]; }
static int fp_zero(SUNMatrix A) {
    memset(SM_DATA_S(A), 0, (size_t)fp_nnz(A) * sizeof(double));
    return 0;
}
static int fp_copy(SUNMatrix A, SUNMatrix B) {
    memcpy(SM_DATA_S(B), SM_DATA_S(A), (size_t)fp_nnz(A) * sizeof(double));
    return 0;
}
/* A = c A + I: the products in one pass (vectorised), then one on each
 * diagonal entry */
static int fp_scaleaddi(sunrealtype c, SUNMatrix A) {
    const sunindextype *diag = ((const fp_ops *)A->ops)->diag, n = SM_COLUMNS_S(A), nnz = fp_nnz(A);
    double *v = SM_DATA_S(A);
    for (sunindextype k = 0; k < nnz; k++) v[k] *= c;
    for (sunindextype j = 0; j < n; j++) v[diag[j]] += 1.0;
    return 0;
}
static SUNMatrix fp_clone(SUNMatrix A);
/* An n x n CSC matrix with pattern (cp, ri), the diagonal in every column,
 * and these ops; NULL if out of memory or a diagonal entry is missing. */
static SUNMatrix fp_matrix(SUNContext ctx, sunindextype n, const sunindextype *cp, const sunindextype *ri) {
    SUNMatrix A = SUNSparseMatrix(n, n, cp[n], CSC_MAT, ctx);
    fp_ops *t = A ? malloc(sizeof(fp_ops) + ((size_t)n + 1) * sizeof(sunindextype)) : NULL;
    if (!t) {
        if (A) SUNMatDestroy(A);
        return NULL;
    }
    t->ops = *A->ops;
    free(A->ops);
    A->ops = &t->ops;
    memcpy(SM_INDEXPTRS_S(A), cp, (size_t)(n + 1) * sizeof(sunindextype));
    memcpy(SM_INDEXVALS_S(A), ri, (size_t)cp[n] * sizeof(sunindextype));
    for (sunindextype j = 0; j < n; j++) {
        sunindextype k = cp[j];
        while (k < cp[j + 1] && ri[k] < j) k++;
        if (k == cp[j + 1] || ri[k] != j) {
            SUNMatDestroy(A);
            return NULL;
        }
        t->diag[j] = k;
    }
    A->ops->clone = fp_clone;
    A->ops->zero = fp_zero;
    A->ops->copy = fp_copy;
    A->ops->scaleaddi = fp_scaleaddi;
    return A;
}
static SUNMatrix fp_clone(SUNMatrix A) {
    return fp_matrix(A->sunctx, SM_COLUMNS_S(A), SM_INDEXPTRS_S(A), SM_INDEXVALS_S(A));
}

/* N_VWrmsNorm replaced for EDL_NORM_MAX: max_i |x_i w_i|.  CVODE's clones
 * of yv inherit it.  With SSE2, in pairs and branch-free (MAXPD keeps its
 * second operand where the first is NaN or not larger, as the comparison
 * below does: a maximum is exact whatever the order); the profile-guided
 * build had made the comparison a branch, mispredicted where the maximum
 * moves. */
static sunrealtype wmax_norm(N_Vector x, N_Vector w) {
    const double *xv = NV_DATA_S(x), *wv = NV_DATA_S(w);
    sunindextype n = NV_LENGTH_S(x), i = 0;
    double m = 0.0;
#if defined(__SSE2__)
    const __m128d mag = _mm_castsi128_pd(_mm_set1_epi64x(INT64_MAX));
    __m128d m0 = _mm_setzero_pd(), m1 = _mm_setzero_pd();
    for (; i + 4 <= n; i += 4) {
        m0 = _mm_max_pd(_mm_and_pd(_mm_mul_pd(_mm_loadu_pd(xv + i), _mm_loadu_pd(wv + i)), mag), m0);
        m1 = _mm_max_pd(_mm_and_pd(_mm_mul_pd(_mm_loadu_pd(xv + i + 2), _mm_loadu_pd(wv + i + 2)), mag), m1);
    }
    m0 = _mm_max_pd(m1, m0);
    m0 = _mm_max_sd(_mm_unpackhi_pd(m0, m0), m0);
    m = _mm_cvtsd_f64(m0);
#endif
    for (; i < n; i++) {
        double v = fabs(xv[i] * wv[i]);
        if (v > m) m = v;
    }
    return m;
}

/* The SUNDIALS context, the state vector and the pattern in SUNDIALS'
 * index type: what the steady-state solve and the integrators share. */
static int ensure_sundials(edl_sim *s) {
    if (s->yv) return 0;
    if (!s->sunctx && SUNContext_Create(NULL, &s->sunctx)) return -1;
    s->yv = edl__nv_new(s->n, s->sunctx);
    s->sun_colptr = malloc((size_t)(s->n + 1) * sizeof(sunindextype));
    s->sun_rowind = malloc((size_t)(s->nnz + 1) * sizeof(sunindextype));
    if (!s->yv || !s->sun_colptr || !s->sun_rowind) return -1;
    if (s->o.error_norm == EDL_NORM_MAX) s->yv->ops->nvwrmsnorm = wmax_norm;
    for (int j = 0; j <= s->n; j++) s->sun_colptr[j] = s->colptr[j];
    for (int k = 0; k < s->nnz; k++) s->sun_rowind[k] = s->rowind[k];
    return 0;
}

/* ---- the time integrators' Newton matrix ------------------------------------------
 * trace_coupling EDL_TRACE_AUTO leaves out of I - gamma J the entries of
 * trace species' columns (EDL_STATE_TRACE) in the other states' rows.  Such
 * a state reaches the other rows only through its volume's total mass, and
 * the other states reach its row through flows times its mass fraction:
 * with J = [A B; C D] (others, trace) the matrix [A 0; C D] makes the
 * Newton iteration's error map [0 -A^-1 B; 0 D^-1 C A^-1 B], of a rate of
 * about the mass fraction times the species' relative change in a step.
 * The iteration still solves the full equations (the residual is the whole
 * f), and KLU's block-triangular form factorises the trace rows apart.
 *   CVODE: the species (the trace states of one symbol) whose mass fraction
 *   x/nominal is below EDL_TRACE_X_DECOUPLE in every component; one that
 *   rises above it is put back for the rest of the run (newton_recouple).
 *   truck13l EECU, WHTC, rtol 1e-4 max norm: soot, HC, CO left out, NOx
 *   (2e-5 at idle, 1e-3 under load) put back at its first load: LU flops a
 *   factorisation 86 k -> 36 k, Newton failures 2769 -> 2889, first 600 s
 *   12.17 -> 10.70 G instructions; NOx left out all the way: 28 k flops,
 *   but Newton failures +35 % and Jacobians +25 %: no faster.
 *   Fixed step: the whole matrix.  ROS2 is a W-method, of order 2 with any
 *   matrix, but its error grows with W - J along a stiff mode: every trace
 *   species left out took the open-loop truck's error (60 s of WHTC against
 *   rtol 1e-8) from 0.023 % to 0.72 % on p_pt, the NOx mass moving the stiff
 *   post-turbine pressure explicitly. */
/* Each state's trace species as a number (s->nt_species; -1: not a trace
 * state), the species told apart by their symbol; 0 ok, -1 out of memory. */
static int number_species(edl_sim *s) {
    s->nt_species = malloc(((size_t)s->n + 1) * sizeof(int));
    int *first = malloc(((size_t)s->n + 1) * sizeof(int)), nsp = 0; /* per species its first state */
    if (!s->nt_species || !first) { free(first); return -1; }
    for (int j = 0; j < s->n; j++) {
        const edl_state_desc *d = state_desc(s, j);
        int q = 0;
        if (d->flags & EDL_STATE_TRACE) {
            while (q < nsp && strcmp(state_desc(s, first[q])->symbol, d->symbol)) q++;
            if (q == nsp) first[nsp++] = j;
        }
        s->nt_species[j] = (d->flags & EDL_STATE_TRACE) ? q : -1;
    }
    s->nt_nspecies = nsp;
    free(first);
    return 0;
}

/* The columns left out (s->nt_out, s->nt_list) at the current states: at
 * the first call the trace states per the rule above, later only fewer. */
static int newton_choose(edl_sim *s) {
    if (!s->nt_out) {
        s->nt_out = calloc((size_t)s->n + 1, 1);
        s->nt_list = malloc(((size_t)s->n + 1) * sizeof(int));
        if (!s->nt_out || !s->nt_list || number_species(s)) return -1;
        for (int j = 0; j < s->n; j++)
            s->nt_out[j] = s->o.trace_coupling == EDL_TRACE_AUTO && s->o.fixed_step <= 0 && s->nt_species[j] >= 0;
    }
    unsigned char *big = calloc((size_t)s->nt_nspecies + 1, 1); /* per species: above the threshold somewhere */
    if (!big) return -1;
    for (int k = 0; k < s->n; k++)
        if (s->nt_species[k] >= 0 && !(fabs(s->x[k]) < EDL_TRACE_X_DECOUPLE * s->nominal[k])) big[s->nt_species[k]] = 1;
    s->nt_nlist = 0;
    for (int j = 0; j < s->n; j++) {
        if (s->nt_out[j]) s->nt_out[j] = !big[s->nt_species[j]];
        if (s->nt_out[j]) s->nt_list[s->nt_nlist++] = j;
    }
    free(big);
    return 0;
}

/* The Newton pattern from s->nt_out (nt_map NULL when nothing is left out):
 * a column left out keeps its own species' rows only (its transport from
 * volume to volume); the other trace species see it as the others do,
 * through the total mass, and keeping those entries would chain it into
 * the block of the species kept in. */
static int newton_pattern(edl_sim *s) {
    free(s->nt_colptr); free(s->nt_rowind); free(s->nt_map);
    s->nt_colptr = s->nt_rowind = s->nt_map = NULL;
    s->nt_grow = 0;
    if (newton_choose(s)) return -1;
    if (!s->nt_nlist && !s->nt_live) return 0;
    s->nt_colptr = calloc((size_t)s->n + 1, sizeof(int));
    s->nt_rowind = malloc((size_t)(s->nnz + 1) * sizeof(int));
    s->nt_map = malloc((size_t)(s->nnz + 1) * sizeof(int));
    if (!s->jac_full) s->jac_full = malloc((size_t)(s->nnz + 1) * sizeof(double));
    if (!s->nt_colptr || !s->nt_rowind || !s->nt_map || !s->jac_full) return -1;
    int q = 0;
    for (int j = 0; j < s->n; j++) {
        for (int k = s->colptr[j]; k < s->colptr[j + 1]; k++) {
            int i = s->rowind[k];
            if (s->nt_out[j] && s->nt_species[i] != s->nt_species[j]) continue;
            if (s->nt_live && !s->nt_live[k] && i != j) continue;
            s->nt_rowind[q] = i;
            s->nt_map[q++] = k;
        }
        s->nt_colptr[j + 1] = q;
    }
    s->nt_nnz = q;
    edl_logf(s->log, EDL_LOG_DEBUG,
             "t = %g s: Newton matrix %d of the pattern's %d entries (%d trace states left out, entries zero so far too)",
             s->t, s->nt_nnz, s->nnz, s->nt_nlist);
    return 0;
}

int edl_sim_newton_pattern(const edl_sim *s, const int **colptr, const int **rowind) {
    if (!s->A) return -1;
    *colptr = s->nt_map ? s->nt_colptr : s->colptr;
    *rowind = s->nt_map ? s->nt_rowind : s->rowind;
    return s->nt_map ? s->nt_nnz : s->nnz;
}

/* A and its scaled KLU on the Newton pattern. */
static int make_newton_solver(edl_sim *s) {
    if (s->nt_map) {
        sunindextype *cp = malloc((size_t)(s->n + 1) * sizeof(sunindextype));
        sunindextype *ri = malloc((size_t)(s->nt_nnz + 1) * sizeof(sunindextype));
        if (cp && ri) {
            for (int j = 0; j <= s->n; j++) cp[j] = s->nt_colptr[j];
            for (int k = 0; k < s->nt_nnz; k++) ri[k] = s->nt_rowind[k];
            s->A = fp_matrix(s->sunctx, s->n, cp, ri);
        }
        free(cp);
        free(ri);
    } else {
        s->A = fp_matrix(s->sunctx, s->n, s->sun_colptr, s->sun_rowind);
    }
    if (!s->A) return -1;
    SUNLinearSolver klu = SUNLinSol_KLU(s->yv, s->A, s->sunctx);
    /* AMD on A + A^T, not SUNDIALS' default COLAMD: the pattern is
     * structurally symmetric (a component's states read each other), and
     * AMD gives the sparser factors (truck13l: L+U 3384 entries against
     * 3978, 65 k flops against 90 k a factorisation) */
    if (klu) SUNLinSol_KLUSetOrdering(klu, 0);
    /* No row scaling by KLU (scale -1: none, and no check of the matrix,
     * which is built here): the wrapper below already hands it the
     * nominal-scaled matrix, and klu_scale's pass over it was 3.6 % of the
     * truck13l WHTC run (first 600 s, fast setting: 6.97 -> 6.72 G
     * instructions; steps 69 105 -> 69 136, error 0.230 -> 0.196 %, fewer
     * allocations: no more fresh factorisations) */
    if (klu) SUNLinSol_KLUGetCommon(klu)->scale = -1;
    s->LS = scaled_klu(s, klu, NULL, s->A);
    return s->LS ? 0 : -1;
}

/* CVODE with trace_coupling auto: the entries of the Jacobian at the
 * start that are zero are left out of the Newton matrix until a later
 * Jacobian has them nonzero (newton_recouple).  The pattern is structural
 * (what a component may read), but at a given state much of it is exactly
 * zero: upwind flows do not see their downstream volume, a shut valve
 * passes nothing, a controller at its limit ignores its error.  Leaving
 * out an entry that is zero changes nothing in the matrix, only what KLU
 * factorises: truck13l EECU, WHTC, rtol 1e-4: 1 696 of the 2 702 Newton
 * entries are nonzero at some Jacobian of the cycle; KLU refactorisation
 * 39 -> 25 us, solve 4.9 -> 3.4 us.  0 ok (all entries kept if the start's
 * Jacobian cannot be made), -1 out of memory. */
#define NEWTON_GROWTHS_MAX 32 /* see newton_recouple */
static int newton_live_init(edl_sim *s) {
    if (s->o.fixed_step > 0 || s->o.trace_coupling != EDL_TRACE_AUTO || s->nt_live ||
        s->nt_ngrow >= NEWTON_GROWTHS_MAX)
        return 0;
    s->nt_live = malloc((size_t)s->nnz + 1);
    if (!s->jac_full) s->jac_full = malloc((size_t)(s->nnz + 1) * sizeof(double));
    if (!s->nt_live || !s->jac_full) return -1;
    int ok = edl__rhs(s, s->t, s->x, s->tmp1) == 0 && edl__jac_fd(s, s->t, s->x, s->tmp1, s->jac_full) == 0;
    for (int k = 0; k < s->nnz; k++) s->nt_live[k] = !ok || s->jac_full[k] != 0.0;
    return 0;
}

/* The time integrators' matrix A (Newton pattern) and its KLU, made at the
 * start of the first integration. */
int edl__ensure_linear(edl_sim *s) {
    if (s->A) return 0;
    if (ensure_sundials(s) || newton_live_init(s) || newton_pattern(s)) return -1;
    return make_newton_solver(s);
}

static int start_cvode(edl_sim *s) {
    if (edl__ensure_linear(s)) return -1;
    memcpy(N_VGetArrayPointer(s->yv), s->x, (size_t)s->n * sizeof(double));
    s->hold_row = -1;
    memset(&s->st_cv0, 0, sizeof s->st_cv0);
    if (s->cvode) {
        CVodeReInit(s->cvode, s->t, s->yv);
        return 0;
    }
    s->cvode = CVodeCreate(CV_BDF, s->sunctx);
    if (!s->cvode || CVodeInit(s->cvode, cv_rhs, s->t, s->yv)) return -1;
    CVodeSetUserData(s->cvode, s);
    CVodeSetErrHandlerFn(s->cvode, sun_err, s);
    s->abstol = edl__nv_new(s->n, s->sunctx);
    if (s->constraints) N_VDestroy(s->constraints); /* from a fixed-step start */
    s->constraints = edl__nv_new(s->n, s->sunctx);
    double *at = N_VGetArrayPointer(s->abstol), *cs = N_VGetArrayPointer(s->constraints);
    int any_pos = 0;
    for (int c = 0; c < s->nc; c++)
        for (int j = 0; j < s->nx[c]; j++) {
            int i = s->xoff[c] + j;
            at[i] = s->o.atol * s->nominal[i];
            cs[i] = (s->inst[c].d->states[j].flags & EDL_STATE_POSITIVE) ? 1.0 : 0.0; /* >= 0 */
            any_pos |= cs[i] != 0.0;
        }
    CVodeSVtolerances(s->cvode, s->o.rtol, s->abstol);
    if (any_pos) CVodeSetConstraints(s->cvode, s->constraints);
    CVodeSetLinearSolver(s->cvode, s->LS, s->A);
    CVodeSetJacFn(s->cvode, cv_jac);
    CVodeSetMaxNumSteps(s->cvode, 500000);
    CVodeSetMaxErrTestFails(s->cvode, 20);
    CVodeSetMaxConvFails(s->cvode, 20);
    /* No engine model needs steps below a picosecond; without a floor the
     * solver can creep towards a point it cannot pass (a component failing
     * from t* on) in ever smaller accepted steps instead of failing. */
    CVodeSetMinStep(s->cvode, 1e-12); /* (1e-9 refused the first steps of a stiff start) */
    /* Newton iteration error allowed: 0.03 of the local error tolerance
     * (CVODE's default 0.1).  A flow across a laminar restriction between two
     * small volumes is G (p_a - p_b), a small difference of large pressures:
     * an iteration error in the volumes' masses and energies that the 0.1
     * test accepts is a large error in that flow, which shows in the local
     * error estimate of the states it feeds and makes the step control
     * chatter.  truck13l EECU, WHTC, rtol 1e-6: steps 157 k -> 119 k, wall
     * 9.7 -> 8.3 s, error vs rtol 1e-8 0.88 -> 0.38 %; rtol 1e-5: 111 k -> 69 k
     * steps, 7.5 -> 6.2 s, 1.95 -> 1.41 %. */
    CVodeSetNonlinConvCoef(s->cvode, 0.03);
    /* Up to 5 Newton iterations a step (CVODE's default 3): under that
     * strict coefficient a third iteration that has not yet converged is
     * usually converging, and a failure costs a new 58-colour Jacobian.
     * truck13l EECU, WHTC, rtol 1e-4 max norm: Jacobians 6.1 k -> 4.2 k,
     * wall 3.46 -> 3.20 s (two runs each), error 0.88 -> 0.92 %; rtol 1e-6
     * and we2011 unchanged. */
    CVodeSetMaxNonlinIters(s->cvode, 5);
    if (s->o.max_order > 0) CVodeSetMaxOrd(s->cvode, s->o.max_order);
    if (s->o.max_step > 0) CVodeSetMaxStep(s->cvode, s->o.max_step);
    return 0;
}

void edl__step_completed(edl_sim *s, double t, const double *x) {
    for (int q = 0; q < s->nwith_step; q++) {
        int c = s->with_step[q];
        s->inst[c].d->step_completed(s->inst[c].self, t, x + s->xoff[c], s->u[c]);
    }
}

int edl__is_positive(const edl_sim *s, int i, int *comp) {
    *comp = state_comp(s, i);
    return (state_desc(s, i)->flags & EDL_STATE_POSITIVE) != 0;
}

/* A positive state the solver could not keep >= 0: the one that would
 * reach zero first along the current derivative, if within horizon [s]. */
static void blame_constraint(edl_sim *s, double horizon) {
    if (edl__rhs(s, s->t, s->x, s->tmp1) < 0) return;
    double best = horizon;
    for (int i = 0; i < s->n; i++) {
        int c;
        if (!edl__is_positive(s, i, &c) || !(s->tmp1[i] < 0)) continue;
        double t0 = s->x[i] / -s->tmp1[i];
        if (t0 < best) { best = t0; s->fail.comp = c; s->fail.state = i - s->xoff[c]; }
    }
    s->fail.t = s->t;
    s->fail.negative = s->fail.comp >= 0;
}

/* Largest weighted local error: the state the solver struggled with. */
static void blame_state(edl_sim *s) {
    if (s->fail.comp >= 0 || !s->cvode) return;
    N_Vector ele = N_VClone(s->yv), ewt = N_VClone(s->yv);
    if (CVodeGetEstLocalErrors(s->cvode, ele) == 0 && CVodeGetErrWeights(s->cvode, ewt) == 0) {
        double *e = N_VGetArrayPointer(ele), *w = N_VGetArrayPointer(ewt), best = -1;
        int bi = -1;
        for (int i = 0; i < s->n; i++) if (fabs(e[i] * w[i]) > best) { best = fabs(e[i] * w[i]); bi = i; }
        for (int c = 0; c < s->nc && bi >= 0; c++)
            if (bi >= s->xoff[c] && bi < s->xoff[c] + s->nx[c]) { s->fail.comp = c; s->fail.state = bi - s->xoff[c]; }
        s->fail.t = s->t;
        s->fail.status = EDL_WARNING; /* named for its error, not for a failure of its own */
        s->fail.negative = 0;
    }
    N_VDestroy(ele);
    N_VDestroy(ewt);
}

/* The row a held input takes from t on; -1 without a cycle (or before it). */
static int hold_row_at(const edl_sim *s, double t) { return s->cycle ? edl__cycle_row(s, t) : -1; }

/* The next cycle row after the time whose row is r (hold_row_at), on which
 * the fixed step lands (rows at that time, to rounding, are behind). */
static double next_breakpoint(const edl_sim *s, int r) {
    return s->cycle && r + 1 < edl_csv_nrows(s->cycle) ? edl_csv_col(s->cycle, 0)[r + 1] : INFINITY;
}

/* 1 when a held input changes between rows r0 and r1: the right-hand side
 * jumps there, and CVODE's history from before the jump is of no use. */
static int hold_jumps(const edl_sim *s, int r0, int r1) {
    for (int i = 0; i < s->m->ninputs; i++)
        if (s->m->inputs[i].hold && s->in_col[i] >= 0) {
            const double *v = edl_csv_col(s->cycle, s->in_col[i]);
            if (v[r0] != v[r1]) return 1;
        }
    return 0;
}

/* The first input of cycle row r outside the model's range (model file
 * 'range:'), -1 if none. */
static int row_out_of_range(const edl_sim *s, int r) {
    for (int i = 0; i < s->m->ninputs; i++) {
        const model_input *in = &s->m->inputs[i];
        if (!in->has_range || s->in_col[i] < 0) continue;
        double v = edl_csv_col(s->cycle, s->in_col[i])[r];
        if (!(v >= in->lo && v <= in->hi)) return i;
    }
    return -1;
}

/* Cycle rows are checked against the inputs' ranges as the run reaches
 * them: every row the interpolation up to t uses, those before t and the
 * first at or after it.  Returns t when they are all good, else the time of
 * the row before the first bad one (-INFINITY for the first row): the run
 * may go that far and keeps its results up to there. */
static double rows_good_until(edl_sim *s, double t) {
    const edl_csv *c = s->cycle;
    if (!c) return t;
    const double *tt = edl_csv_col(c, 0);
    int nr = edl_csv_nrows(c);
    while (s->row_checked < nr && !(s->row_checked > 0 && tt[s->row_checked - 1] >= t)) {
        if (row_out_of_range(s, s->row_checked) >= 0) return s->row_checked > 0 ? tt[s->row_checked - 1] : -INFINITY;
        s->row_checked++;
    }
    return t;
}

/* The bad row rows_good_until stopped at, logged as FILE:LINE. */
static void report_bad_row(const edl_sim *s) {
    const edl_csv *c = s->cycle;
    int r = s->row_checked, i = row_out_of_range(s, r);
    const model_input *in = &s->m->inputs[i];
    edl_logf(s->log, EDL_LOG_ERROR, "%s:%d: input '%s' = %g is outside the model's range [%g, %g] (%s:%d)",
             edl_csv_name(c), edl_csv_line(c, r), in->name, edl_csv_col(c, s->in_col[i])[r], in->lo, in->hi,
             s->m->file, in->range_line);
}

/* 0 when the rows the run needs up to t are good, else -1 (logged). */
static int check_rows_upto(edl_sim *s, double t) {
    if (rows_good_until(s, t) >= t) return 0;
    report_bad_row(s);
    return -1;
}

/* CVODE's next stop from the time whose row is r (hold_row_at), at most
 * t_end: the first cycle row at which a held input changes, and no later
 * than the middle of the segment after the next row.  A row where no held
 * input changes is no stop: the interpolated inputs only turn there (the
 * right-hand side stays continuous in t), which the error control
 * follows; stopping at every row cut a step short there and made a new
 * step size, hence a new Newton matrix (truck13l EECU, WHTC, rtol 1e-4:
 * steps 69 420 -> 66 884, KLU factorisations 13 355 -> 11 097).
 * The middle bound: the error control sees the inputs only where a step
 * evaluates them, and a step may not pass a row unseen.  Row r+1 shapes the
 * inputs on (t_r, t_r+2); a step from t in [t_r, t_r+1) that ends before
 * t_r+2 evaluates them there, so by induction every row is seen.  Without
 * the bound the steps of a quiet stretch grow without limit: the truck
 * over the WHSC at rtol 1e-4 went from its idle start to its idle end in
 * 10 steps and kept the starting state throughout.  The bound binds only
 * steps longer than half a segment. */
static double next_stop(edl_sim *s, int r, double t_end) {
    double stop = t_end;
    if (s->cycle && r < 0) stop = edl_csv_col(s->cycle, 0)[0];
    else if (s->cycle) {
        int nr = edl_csv_nrows(s->cycle);
        const double *tt = edl_csv_col(s->cycle, 0);
        if (r + 2 < nr) stop = 0.5 * (tt[r + 1] + tt[r + 2]);
        if (!(s->jump_from >= 0 && s->jump_from <= r && r < s->jump_row)) {
            int q = r + 1;
            while (q < nr && !hold_jumps(s, r, q)) q++;
            s->jump_from = r;
            s->jump_row = q;
        }
        if (s->jump_row < nr && tt[s->jump_row] < stop) stop = tt[s->jump_row];
    }
    return stop < t_end ? stop : t_end;
}

int edl__start(edl_sim *s) {
    if (s->started) return 0;
    int rc = s->o.fixed_step > 0 ? edl__start_fixed(s) : start_cvode(s);
    if (rc) { edl_logf(s->log, EDL_LOG_ERROR, "solver setup failed"); return -1; }
    s->started = 1;
    return 0;
}

static void update_stats(edl_sim *s) {
    if (!s->cvode) return;
    long v;
    const edl_sim_stats *b = &s->st_cv0;
    if (!CVodeGetNumSteps(s->cvode, &v)) s->st.steps = b->steps + v;
    if (!CVodeGetNumLinSolvSetups(s->cvode, &v)) s->st.lin_setups = s->st.klu_factorizations = b->lin_setups + v;
    if (!CVodeGetNumErrTestFails(s->cvode, &v)) s->st.err_test_fails = b->err_test_fails + v;
    if (!CVodeGetNumNonlinSolvConvFails(s->cvode, &v)) s->st.nonlin_conv_fails = b->nonlin_conv_fails + v;
}

/* CVODE: a trace species left out of the Newton matrix that has risen to
 * EDL_TRACE_X_DECOUPLE somewhere goes back in for the rest of the run, and
 * so do the entries zero so far that a Jacobian found nonzero: a new
 * pattern, KLU analysis and linear solver interface, and a restart (CVODE
 * initialises a new interface only then); once per species at most.  A
 * restart begins again at order 1 with a small step, so after
 * NEWTON_GROWTHS_MAX growths of the zero entries the whole pattern is kept
 * (the truck13l runs take 1-18 over their cycles).  0 ok, -1 failure. */
static int newton_recouple(edl_sim *s) {
    int due = s->nt_grow;
    for (int q = 0; q < s->nt_nlist && !due; q++) {
        int j = s->nt_list[q];
        due = !(fabs(s->x[j]) < EDL_TRACE_X_DECOUPLE * s->nominal[j]);
    }
    if (!due) return 0;
    if (s->nt_grow && ++s->nt_ngrow >= NEWTON_GROWTHS_MAX) {
        free(s->nt_live);
        s->nt_live = NULL;
        edl_logf(s->log, EDL_LOG_INFO, "t = %g s: %d growths of the Newton matrix; the whole pattern from now on",
                 s->t, s->nt_ngrow);
    }
    SUNMatrix A_old = s->A;
    SUNLinearSolver LS_old = s->LS;
    s->A = NULL;
    s->LS = NULL;
    int rc = newton_pattern(s) || make_newton_solver(s) || CVodeSetLinearSolver(s->cvode, s->LS, s->A) ||
             CVodeSetJacFn(s->cvode, cv_jac);
    SUNLinSolFree(LS_old);
    SUNMatDestroy(A_old);
    if (rc) return -1;
    update_stats(s); /* ReInit zeroes CVODE's counters */
    s->st_cv0 = s->st;
    memcpy(N_VGetArrayPointer(s->yv), s->x, (size_t)s->n * sizeof(double));
    return CVodeReInit(s->cvode, s->t, s->yv) ? -1 : 0;
}

static const char *cv_flag_text(int flag) {
    switch (flag) {
    case CV_TOO_MUCH_WORK: return "solver took too many steps (CV_TOO_MUCH_WORK)";
    case CV_TOO_MUCH_ACC: return "solver could not reach the accuracy (CV_TOO_MUCH_ACC)";
    case CV_ERR_FAILURE: return "solver error tests failed repeatedly (CV_ERR_FAILURE)";
    case CV_CONV_FAILURE: return "solver failed to converge (CV_CONV_FAILURE)";
    case CV_RHSFUNC_FAIL: return "a component failed (CV_RHSFUNC_FAIL)";
    case CV_REPTD_RHSFUNC_ERR: return "a component kept failing or returning non-finite derivatives (CV_REPTD_RHSFUNC_ERR)";
    case CV_UNREC_RHSFUNC_ERR: return "a component failed unrecoverably (CV_UNREC_RHSFUNC_ERR)";
    case CV_LSETUP_FAIL: return "sparse Jacobian factorisation failed (CV_LSETUP_FAIL)";
    case CV_LSOLVE_FAIL: return "sparse linear solve failed (CV_LSOLVE_FAIL)";
    case CV_CONSTR_FAIL: return "a positive state (pressure, mass, temperature) could not be kept positive (CV_CONSTR_FAIL)";
    default: return "solver failure (CVODE flag)";
    }
}

/* Integrate to t_end, calling step_completed after every accepted step.
 * With out != NULL, output rows at t0 + k*dt_out are produced on the way. */
typedef struct { double dt, next; edl_row_fn row; void *user; int noutputs; } out_ctl;

static int emit_rows_upto(edl_sim *s, double t_reached, out_ctl *oc, N_Vector tmp) {
    while (oc && oc->row && oc->next <= t_reached * (1 + 1e-14) + 1e-12) {
        double tout = oc->next;
        s->hold_pin = hold_row_at(s, tout); /* a row at a cycle row shows that row's held value */
        double *xs = N_VGetArrayPointer(tmp);
        /* between steps: CVODE's interpolant; at the current point (or in
         * fixed-step mode, where rows fall on steps) the state itself */
        if (s->cvode && s->o.fixed_step <= 0 && tout < s->t) {
            if (CVodeGetDky(s->cvode, tout, 0, tmp)) memcpy(xs, s->x, s->n * sizeof(double));
        } else memcpy(xs, s->x, s->n * sizeof(double));
        edl__report_eval(s, tout, xs, s->tmp2);
        for (int i = 0; i < s->m->noutputs; i++)
            s->out_val[i] = s->m->outputs[i].kind == REF_STATE
                                ? xs[s->xoff[s->m->outputs[i].comp] + s->m->outputs[i].index]
                                : *s->out_src[i];
        if (oc->row(oc->user, tout, s->out_val, s->m->noutputs)) return -1;
        oc->next += oc->dt;
    }
    return 0;
}

/* Returns 0 at t_end, 1 when *stop_flag was raised (polled after every
 * step; rows up to the current time are out), -1 on failure. */
static int integrate(edl_sim *s, double t_end, out_ctl *oc, volatile int *stop_flag) {
    if (edl__start(s)) return -1;
    /* a vector for output rows only: edl_sim_advance (no rows) allocates nothing */
    N_Vector tmp = oc && oc->row ? N_VClone(s->yv) : NULL;
    int rc = 0;
    if (s->o.fixed_step > 0) {
        double h = s->o.fixed_step;
        while (s->t < t_end - 1e-12 * (fabs(t_end) + 1)) {
            int hr = hold_row_at(s, s->t);
            double hh = fmin(h, t_end - s->t), bp = next_breakpoint(s, hr);
            /* a step ending within rounding of a cycle row ends on it exactly
             * (bp - t is exact there), so the sum of steps does not drift off
             * the rows where held inputs change */
            if (bp < INFINITY && fabs(s->t + hh - bp) <= 1e-6 * h) hh = bp - s->t;
            if (check_rows_upto(s, s->t + hh)) { rc = -1; break; }
            s->hold_pin = hr;
            if (edl__fixed_step(s, hh)) { edl__fail_message(s, "fixed-step integration failed"); rc = -1; break; }
            if (emit_rows_upto(s, s->t, oc, tmp)) { rc = -1; break; }
            if (stop_flag && *stop_flag) { rc = 1; break; }
        }
        s->hold_pin = -1;
        if (tmp) N_VDestroy(tmp);
        return rc;
    }
    long nsteps = 0;
    while (s->t < t_end) {
        if (s->step_budget > 0 && nsteps++ >= s->step_budget) {
            edl_logf(s->log, EDL_LOG_DEBUG, "t = %g s: step budget of %ld spent", s->t, s->step_budget);
            rc = -1;
            break;
        }
        int hr = hold_row_at(s, s->t);
        /* the rows up to the stop are checked: it moves back to just before a bad one */
        double want = next_stop(s, hr, t_end), stop = rows_good_until(s, want);
        if (stop < want && !(stop > s->t)) {
            report_bad_row(s);
            rc = -1;
            break;
        }
        if (s->hold_row >= 0 && hr != s->hold_row && hold_jumps(s, s->hold_row, hr)) {
            update_stats(s); /* ReInit zeroes CVODE's counters */
            s->st_cv0 = s->st;
            CVodeReInit(s->cvode, s->t, s->yv); /* a held input jumps at this row: restart BDF */
        }
        s->hold_row = s->hold_pin = hr;
        CVodeSetStopTime(s->cvode, stop);
        sunrealtype tret;
        s->fail.comp = -1;
        int flag = CVode(s->cvode, t_end, s->yv, &tret, CV_ONE_STEP);
        if (flag < 0) {
            if (flag == CV_CONSTR_FAIL) blame_constraint(s, INFINITY);
            else if (flag == CV_CONV_FAILURE || flag == CV_ERR_FAILURE) {
                /* a positive state about to cross zero makes Newton and the
                 * error test fail too */
                sunrealtype h = 0;
                CVodeGetCurrentStep(s->cvode, &h);
                blame_constraint(s, 100.0 * fabs(h) + 1e-9);
            }
            blame_state(s);
            char what[200];
            snprintf(what, sizeof what, "%s [%d]", cv_flag_text(flag), flag);
            edl__fail_message(s, what);
            rc = -1;
            break;
        }
        s->t = tret;
        memcpy(s->x, N_VGetArrayPointer(s->yv), s->n * sizeof(double));
        edl__step_completed(s, s->t, s->x);
        if (emit_rows_upto(s, s->t, oc, tmp)) { rc = -1; break; }
        if ((s->nt_nlist || s->nt_grow) && newton_recouple(s)) {
            edl_logf(s->log, EDL_LOG_ERROR, "t = %g s: rebuilding the Newton matrix failed", s->t);
            rc = -1;
            break;
        }
        if (flag == CV_TSTOP_RETURN && stop >= t_end) break;
        if (stop_flag && *stop_flag) { rc = 1; break; }
    }
    s->hold_pin = -1;
    update_stats(s);
    if (tmp) N_VDestroy(tmp);
    return rc;
}

int edl_sim_advance(edl_sim *s, double t) {
    if (!(t > s->t)) return 0;
    double w0 = edl__now_s();
    int rc = integrate(s, t, NULL, NULL);
    s->st.wall_time_s += edl__now_s() - w0;
    s->st.sim_time_s = s->t;
    return rc;
}

int edl_sim_run(edl_sim *s, double dt_out, double t_end, edl_row_fn row, void *user,
                volatile int *stop_flag) {
    double t0 = s->t;
    if (t_end <= 0) {
        if (!s->cycle) { edl_logf(s->log, EDL_LOG_ERROR, "no cycle bound and no end time"); return -1; }
        t_end = edl_csv_col(s->cycle, 0)[edl_csv_nrows(s->cycle) - 1];
    }
    if (dt_out <= 0) dt_out = 0.1;
    out_ctl oc = {dt_out, t0, row, user, s->m->noutputs};
    double w0 = edl__now_s();
    int rc = 0;
    if (edl__start(s)) return -1;
    N_Vector tmp = N_VClone(s->yv);
    rc = emit_rows_upto(s, t0, &oc, tmp);
    N_VDestroy(tmp);
    if (!rc && stop_flag && *stop_flag) rc = 1;
    if (!rc && s->t < t_end - 1e-12 * (fabs(t_end) + 1)) rc = integrate(s, t_end, &oc, stop_flag);
    s->st.wall_time_s += edl__now_s() - w0;
    s->st.sim_time_s = s->t - t0;
    return rc;
}

/* ---- steady state -------------------------------------------------------------- */
static int is_accumulator(const edl_sim *s, int i) {
    return (state_desc(s, i)->flags & EDL_STATE_ACCUMULATOR) != 0;
}

/* x' = 0 for the dynamic states; accumulators are held at their value
 * (residual x - x_held) so the Jacobian stays regular. */
static int kin_f(N_Vector x, N_Vector f, void *user) {
    edl_sim *s = user;
    const double *xv = N_VGetArrayPointer(x);
    double *fv = N_VGetArrayPointer(f);
    s->fail.comp = -1;
    int rc = edl__rhs(s, s->t, xv, fv);
    if (rc && s->fail.comp >= 0)
        edl_logf(s->log, EDL_LOG_DEBUG, "steady state: component '%s' refused a Newton iterate (%s)",
                 s->m->comps[s->fail.comp].name, s->fail.state >= 0 ? s->inst[s->fail.comp].d->states[s->fail.state].symbol : "DISCARD");
    for (int i = 0; i < s->n; i++)
        if (s->acc[i]) fv[i] = (xv[i] - s->x_held[i]) / s->nominal[i];
    return rc;
}

/* The Jacobian of kin_f: the ODE's, with the accumulator rows replaced by
 * those of x - x_held.  A state whose row is all zero here (its derivative
 * depends on no state, e.g. a controller integrator frozen in the present
 * mode) makes J singular though its residual is zero: it gets the row of
 * x - x_held too, so Newton leaves it where it is. */
static int kin_jac(N_Vector x, N_Vector fx, SUNMatrix J, void *user, N_Vector t1, N_Vector t2) {
    edl_sim *s = user;
    double *f0 = s->tmp1;
    int rc = edl__rhs(s, s->t, N_VGetArrayPointer(x), f0);
    if (!rc) rc = fill_jac(s, s->t, N_VGetArrayPointer(x), f0, J);
    double *vals = SUNSparseMatrix_Data(J);
    unsigned char *live = s->row_live;
    memset(live, 0, (size_t)s->n);
    for (int k = 0; k < s->nnz; k++)
        if (vals[k] != 0.0) live[s->rowind[k]] = 1;
    for (int j = 0; j < s->n; j++)
        for (int k = s->colptr[j]; k < s->colptr[j + 1]; k++) {
            int i = s->rowind[k];
            if (s->acc[i] || !live[i]) vals[k] = i == j ? 1.0 / s->nominal[j] : 0.0;
        }
    return rc;
}

/* A steady state: every |dx_i/dt| below this many nominal scales per second
 * (half the 1e-6 the engines are tested against). */
#define EDL_STEADY_TOL 5e-7

/* max_i |f_i| * 1 s / nominal_i: the derivative in nominal scales per second */
static double scaled_residual(edl_sim *s, const double *x, int *worst) {
    double r = 0;
    if (edl__rhs(s, s->t, x, s->tmp1)) return INFINITY;
    for (int i = 0; i < s->n; i++) {
        if (s->acc[i]) continue;
        double v = fabs(s->tmp1[i]) / s->nominal[i];
        if (!(v <= r)) { r = v; if (worst) *worst = i; }
    }
    return r;
}

/* KINSOL gets its own KLU object: klu_refactor reuses the pivot order of
 * the previous factorisation, and one made for CVODE's I - gamma J is a
 * poor (inaccurate) order for J itself.  Each solve starts with a fresh
 * numeric factorisation.  It factorises the nominal-scaled copy of J (see
 * scaled_ls): on J itself KLU's cheap condition estimate failed on nearly
 * every setup, each then a condest and a full factorisation. */
static int ensure_kin_linear(edl_sim *s) {
    if (ensure_sundials(s)) return -1;
    if (!s->A_kin) {
        s->A_kin = fp_matrix(s->sunctx, s->n, s->sun_colptr, s->sun_rowind);
        SUNMatrix own = fp_matrix(s->sunctx, s->n, s->sun_colptr, s->sun_rowind);
        if (!s->A_kin || !own) {
            if (own) SUNMatDestroy(own);
            return -1;
        }
        s->LS_kin = scaled_klu(s, SUNLinSol_KLU(s->yv, own, s->sunctx), own, own);
        return s->LS_kin ? 0 : -1;
    }
    scaled_ls *c = s->LS_kin->content;
    return SUNLinSol_KLUReInit(c->klu, c->own, s->nnz, SUNKLU_REINIT_PARTIAL);
}

/* One KINSOL solve from x with the given globalisation; returns the scaled
 * residual reached (x holds the iterate). */
static double kin_attempt(edl_sim *s, int strategy, N_Vector x, N_Vector us, N_Vector fs,
                          N_Vector cons) {
    void *kin = KINCreate(s->sunctx);
    KINInit(kin, kin_f, x);
    KINSetUserData(kin, s);
    KINSetErrHandlerFn(kin, sun_err, s);
    KINSetConstraints(kin, cons);
    KINSetFuncNormTol(kin, 1e-10);
    KINSetScaledStepTol(kin, 1e-14);
    /* 30 iterations: from a start in its basin Newton converges in a few;
     * one that needs more is stalling in the line search at a kink of the
     * residual, and the settling run (initialize_steady) is the cheaper way
     * on.  truck13l EECU at the WHTC's first row: 170 + 31 + 6 + 177
     * iterations (a Jacobian and a factorisation each) after settling 5, 20,
     * 80 and 320 s took 0.10 s; capped, 0.045 s to the same state (1e-12);
     * 17 WHSC points (edl-steady) 0.97 -> 0.51 s, outputs within 6e-8. */
    KINSetNumMaxIters(kin, 30);
    KINSetMaxSetupCalls(kin, 1);
    KINSetLinearSolver(kin, s->LS_kin, s->A_kin);
    KINSetJacFn(kin, kin_jac);
    KINSol(kin, x, strategy, us, fs); /* judged by the residual */
    KINFree(&kin);
    return scaled_residual(s, N_VGetArrayPointer(x), NULL);
}

/* Newton with a line search, then, from the same start, with full steps: a
 * line search stalls where the residual is not smooth on the scale of the
 * last steps (a flow law's kink near the solution), where full Newton steps
 * still converge (truck13l at 1500 rpm / 110 mg / EGR 30 % / VGT 60 %). */
static int newton(edl_sim *s) {
    if (ensure_kin_linear(s)) return -1;
    if (!s->acc) {
        s->acc = calloc((size_t)s->n + 1, 1);
        for (int i = 0; i < s->n; i++) s->acc[i] = (unsigned char)is_accumulator(s, i);
        s->x_held = calloc((size_t)s->n + 1, sizeof(double));
        s->row_live = calloc((size_t)s->n + 1, 1);
    }
    memcpy(s->x_held, s->x, (size_t)s->n * sizeof(double));
    N_Vector x = edl__nv_new(s->n, s->sunctx), us = N_VClone(x), fs = N_VClone(x), cons = N_VClone(x);
    double *u = N_VGetArrayPointer(us), *f = N_VGetArrayPointer(fs), *c = N_VGetArrayPointer(cons);
    for (int ci = 0; ci < s->nc; ci++)
        for (int j = 0; j < s->nx[ci]; j++) {
            int i = s->xoff[ci] + j;
            u[i] = 1.0 / s->nominal[i];
            f[i] = 1.0 / s->nominal[i];
            c[i] = (s->inst[ci].d->states[j].flags & EDL_STATE_POSITIVE) ? 1.0 : 0.0;
        }
    const int strategies[] = {KIN_LINESEARCH, KIN_NONE};
    int ok = 0;
    for (int k = 0; k < 2 && !ok; k++) {
        memcpy(N_VGetArrayPointer(x), s->x, s->n * sizeof(double));
        ok = kin_attempt(s, strategies[k], x, us, fs, cons) < EDL_STEADY_TOL;
    }
    if (ok) memcpy(s->x, N_VGetArrayPointer(x), s->n * sizeof(double));
    N_VDestroy(x); N_VDestroy(us); N_VDestroy(fs); N_VDestroy(cons);
    return ok ? 0 : -1;
}

static int initialize_steady(edl_sim *s, double t0);

int edl_sim_initialize(edl_sim *s, double t0) {
    s->t = t0;
    s->started = 0; /* the next integration restarts the solver at (t0, x) */
    edl__inputs_at(s, t0);
    for (int i = 0; i < s->m->ninputs; i++)
        if (isnan(s->in_val[i])) {
            edl_logf(s->log, EDL_LOG_ERROR, "input '%s' has no value (no cycle column, no default)",
                     s->m->inputs[i].name);
            return -1;
        }
    if (check_rows_upto(s, t0)) return -1;
    if (s->o.init == EDL_INIT_GIVEN || s->n == 0) return 0;
    /* the initialisation (KINSOL and the settling fallback) differences
     * with sqrt(unit roundoff), as before EDL_FD_REL (see increment() in
     * sim_eval.c for why and what changed with the smaller increment) */
    s->fd_rel = EDL_FD_REL_SQRT_EPS;
    int rc = initialize_steady(s, t0);
    s->fd_rel = EDL_FD_REL;
    return rc;
}

static int initialize_steady(edl_sim *s, double t0) {
    if (newton(s) == 0) return 0;
    /* Fallback: settle with the inputs frozen at t0, then Newton again. */
    const edl_csv *cyc = s->cycle;
    double *frozen = malloc((s->m->ninputs + 1) * sizeof(double));
    memcpy(frozen, s->in_val, s->m->ninputs * sizeof(double));
    int *cols = malloc((s->m->ninputs + 1) * sizeof(int));
    memcpy(cols, s->in_col, s->m->ninputs * sizeof(int));
    s->cycle = NULL;
    double *x_save = malloc(s->n * sizeof(double));
    memcpy(x_save, s->x, s->n * sizeof(double));
    int rc = -1;
    edl_log *keep = s->log;
    edl_log quiet = {0};
    s->log = &quiet;
    edl_sim_options keep_o = s->o;
    s->o.fixed_step = 0;
    if (keep_o.fixed_step > 0) s->o.trace_coupling = EDL_TRACE_FULL; /* the matrix the fixed step will use */
    /* bounded effort, the same on every machine: an oscillating point has
     * no steady state, and a span of settling is one CVODE run */
    const long budget = 200000;
    long steps_used = 0;
    /* First into Newton's basin cheaply: settle at the run's own tolerances
     * over growing spans, Newton after each (the start states of a model can
     * be far from a point's solution, and a slow thermal mode makes the
     * tight settling below expensive). */
    for (double span = 5.0; span <= 1280.0 && rc && steps_used < budget; span *= 4) {
        s->started = 0;
        s->step_budget = budget - steps_used;
        int adv = edl_sim_advance(s, s->t + span);
        steps_used += s->st.steps;
        if (adv) break;
        if (newton(s) == 0) rc = 0;
    }
    if (rc) { /* the tight settling starts over from the given state */
        memcpy(s->x, x_save, (size_t)s->n * sizeof(double));
        s->t = t0;
    }
    /* then settle with tight tolerances (the residual of a settled state is
     * bounded by the integration error) over growing spans, polishing with
     * Newton after each */
    s->o.rtol = s->o.atol = 1e-8;
    /* from the given state, then (if that differs) from the model's own
     * initial state: a neighbouring point's solution can sit in a basin
     * the settling run leaves only slowly */
    for (int attempt = 0; attempt < 2 && rc; attempt++) {
        if (attempt) {
            if (!memcmp(s->x, s->x_init, (size_t)s->n * sizeof(double))) break;
            memcpy(s->x, s->x_init, (size_t)s->n * sizeof(double));
            s->t = t0;
            if (newton(s) == 0) { rc = 0; break; }
        }
        for (double span = 5.0; span <= 6000.0 && rc && steps_used < budget; span *= 4) {
            s->started = 0;
            s->step_budget = budget - steps_used;
            int adv = edl_sim_advance(s, s->t + span);
            steps_used += s->st.steps; /* each span restarts CVODE and its count */
            if (adv) break;
            if (newton(s) == 0 || scaled_residual(s, s->x, NULL) < EDL_STEADY_TOL) rc = 0;
        }
    }
    s->o = keep_o;
    s->step_budget = 0;
    s->log = keep;
    s->cycle = cyc;
    memcpy(s->in_col, cols, s->m->ninputs * sizeof(int));
    memcpy(s->in_val, frozen, s->m->ninputs * sizeof(double));
    s->t = t0;
    s->started = 0;
    if (s->cvode) { CVodeFree(&s->cvode); N_VDestroy(s->abstol); N_VDestroy(s->constraints); s->abstol = s->constraints = NULL; }
    /* the settling run moved the bookkeeping integrals too: a run starts
     * them from where they were */
    if (!rc)
        for (int i = 0; i < s->n; i++)
            if (s->acc[i]) s->x[i] = x_save[i];
    if (rc) {
        int worst = -1;
        edl_logf(s->log, EDL_LOG_ERROR, "no steady state found at t = %g s; residuals |dx/dt|/nominal [1/s] per state:", t0);
        scaled_residual(s, s->x, &worst);
        for (int i = 0; i < s->n; i++)
            if (!s->acc[i]) edl_logf(s->log, EDL_LOG_ERROR, "  %-28s %.3e%s", s->state_names[i],
                     fabs(s->tmp1[i]) / s->nominal[i], i == worst ? "  <- largest" : "");
        memcpy(s->x, x_save, s->n * sizeof(double));
    }
    free(frozen); free(cols); free(x_save);
    return rc;
}

int edl_sim_load_states(edl_sim *s, const char *path) {
    edl_csv *c = edl_csv_load(path, s->log);
    if (!c) return -1;
    /* columns named like states; the first row is used */
    int used = 0;
    for (int j = 0; j < edl_csv_ncols(c); j++) {
        int i = edl_sim_find_state(s, edl_csv_header(c, j));
        if (i < 0) {
            if (strcmp(edl_csv_header(c, j), "time") == 0) continue;
            edl_logf(s->log, EDL_LOG_ERROR, "%s: column '%s' is not a state of the model", path, edl_csv_header(c, j));
            edl_csv_free(c);
            return -1;
        }
        s->x[i] = edl_csv_value(c, edl_csv_nrows(c) - 1, j);
        used++;
    }
    edl_csv_free(c);
    return used ? 0 : -1;
}

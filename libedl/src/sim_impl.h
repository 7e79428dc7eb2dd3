/* sim_impl.h — the assembled system, shared by the sim*.c files. */
#ifndef EDL_SIM_IMPL_H
#define EDL_SIM_IMPL_H

#include <time.h>
#include <sundials/sundials_context.h>
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <sunlinsol/sunlinsol_klu.h>
#include "edl/sim.h"
#include "model_impl.h"

/* CLOCK_MONOTONIC in seconds (the vDSO: tens of ns): run times, the
 * worker's polling budget, edl_sim_wait_until's deadline. */
static inline double edl__now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#define EDL_SLOT 256 /* bytes of one port buffer, >= sizeof(edl_gas_state) */

/* A cyclic group's workspace (sim_eval.c, run_cycle), per member q:
 * whether it reads its own values (a self-loop), the stamps of its last
 * evaluation and of its last change, the status of its last evaluation,
 * and from snap + off[q] the values it wrote then (edl__written_values). */
typedef struct {
    unsigned char *self;
    long *eval_at, *change_at;
    int *status;
    size_t *off;          /* len + 1 offsets into snap */
    double *snap;
} eval_cycle;

typedef struct {
    int start, len, passes; /* a run of order[] evaluated at most `passes` times */
    eval_cycle *cy;         /* cyclic groups (passes > 1) only, else NULL */
} eval_group;

/* Where and when the last failure happened: the component (-1: none) and
 * its state (-1: the component's own status, not a state), the time, the
 * status, and whether the state went below zero (else non-finite). */
typedef struct {
    int comp, state;
    double t;
    edl_status status;
    int negative;
} sim_failure;

/* What one evaluation of a component reads, in one place (sim_eval.c's
 * hot path): copies of inst[c], xoff[c], ports[c], u[c], y[c] and usrc[c],
 * set once the system is wired and never changed after. */
typedef struct {
    const edl_component_desc *d;
    void *self;
    edl_port_io *ports;
    double *u, *y;
    const double **usrc;
    int xoff;
    uint32_t ninputs;
} sim_comp;

typedef struct {
    int comp;                 /* owner of the node (NODE port) */
    node_kind kind;
    unsigned char *state;     /* potential */
    unsigned char *sum;       /* net flow into the node (= -sum of FLOW ports) */
    int nflow;
    unsigned char **flows;    /* the FLOW ports' own flow buffers */
    int *flow_comp;           /* the component of each */
} sim_node;

/* dense_solve.c: the inverse of the fixed step's matrix M in block upper
 * triangular order, X = T^-1 with T = (D^-1 M D)(p, q) (T's row k is row
 * p[k] of the nominal-scaled M, its column k column q[k]); X is stored in
 * single precision, column-major (leading dimension edl__dense_ld(n)),
 * and row block r (DENSE_BLOCK rows) has entries in columns jlo[r].. only.
 * It travels with its permutations from the worker to the stepping thread. */
typedef struct { float *x; int *p, *q, *jlo; } edl__dense_inv;
/* dense_solve.c: the workspace for n states: LAPACK's pivots, T and X in
 * double while they are made, the BTF's pattern, permutations and blocks,
 * the solve's single-precision vector */
typedef struct {
    int n, ld;
    int *ipiv;
    double *a, *b;
    float *y;
    int *ap, *ai, *pinv, *qinv, *r, *g, *work;
} edl__dense_ws;

struct edl_sim {
    const edl_model *m;
    edl_log *log;
    edl_sim_options o;
    int nc;
    edl_instance *inst;
    sim_comp *comp;           /* per component, for evaluation */
    int *xoff, *nx;           /* state offset and count per component */
    int n;                    /* number of states */
    double *x_init;           /* initial states of the components and model file */
    double *x, *nominal, *xdot, *tmp1, *tmp2, *tmp3, *tmp4;
    char **state_names;
    edl_port_io **ports;      /* per component */
    double **u, **y;          /* per component inputs and outputs */
    unsigned char **y_read;   /* per component output: 1 when a component input reads it */
    int reporting;            /* raised while an evaluation reports every output (output_wanted) */
    const double ***usrc;     /* per component input: where its value comes from */
    double *udef;             /* storage of unconnected input defaults */
    unsigned char *buf;       /* all port buffers */
    sim_node *nodes; int nnodes;
    int *order; eval_group *groups; int ngroups;
    int *with_states, nwith_states;
    int *with_step, nwith_step;
    /* model inputs */
    double *in_val;           /* model inputs in their own units */
    double *in_comp;          /* as the components see them: scale*in_val + offset */
    const edl_csv *cycle;
    int *in_col; int cyc_row;
    /* inputs with interpolation: hold take the value of row hold_pin while
     * it is >= 0 (the segment being integrated: its value also at the step
     * ending on the next row); -1: of the last row at or before t */
    int hold_pin;
    int hold_row;             /* the segment the integrator is in, -1 before a (re)start */
    int jump_from, jump_row;  /* CVODE: held inputs keep row jump_from's values up to row
                                 jump_row (the row count if to the end); jump_from -1: unknown */
    int row_checked;          /* cycle rows below this index passed the inputs' ranges */
    /* model outputs */
    const double **out_src; double *out_val;
    /* sparsity and colouring */
    int nnz; int *colptr, *rowind; int ncolors; int *color;
    sunindextype *sun_colptr, *sun_rowind; /* the pattern in SUNDIALS' index type */
    /* the time integrators' Newton matrix (sim_solve.c, newton_pattern): the
     * pattern without the decoupled trace species' entries in other rows
     * and, for CVODE, without the entries zero in every Jacobian so far */
    int nt_nnz; int *nt_colptr, *nt_rowind;
    int *nt_map;              /* per entry its index in the pattern; NULL: the whole pattern */
    unsigned char *nt_out;    /* per state: a trace column left out */
    int *nt_list, nt_nlist;   /* the states left out */
    int *nt_species, nt_nspecies; /* per state its trace species' number, -1: not a trace state */
    unsigned char *nt_live;   /* per pattern entry: nonzero in a Jacobian so far; NULL: all kept */
    int nt_grow;              /* an entry left out as zero was not: the matrix is to be rebuilt */
    int nt_ngrow;             /* such rebuilds so far (newton_recouple) */
    double *jac_full;         /* the FD Jacobian on the whole pattern, before the gather */
    int *color_start, *color_cols; /* columns grouped by colour */
    /* solver */
    SUNContext sunctx;
    void *cvode;
    N_Vector yv, abstol, constraints;
    SUNMatrix A;
    SUNLinearSolver LS;
    SUNMatrix A_kin;          /* the steady-state solve's own matrix and KLU object */
    SUNLinearSolver LS_kin;
    double t;
    int started;
    long step_budget;         /* > 0: a variable-step integration fails after this many steps
                                 (the steady-state settling's bounded effort) */
    /* fixed-step */
    double *k1, *k2, *xs;
    N_Vector kv, bv;
    /* jac_refresh_steps > 1 (sim_solve.c, fixed step) */
    double *fjac;             /* the Jacobian kept between steps (pattern order) */
    double *fwt;              /* 1/nominal per state, 0 for accumulators */
    double *fest;             /* per state: stage difference of the last step (fwt units) */
    int *fcomp;               /* component of each state */
    int *flist;               /* colours of this step's refresh */
    long *fmark, *fage;       /* per colour: step stamp of this list, of its last refresh */
    double *fchg, *fhot;      /* per colour: max |dJ| (nominal units) at its refresh, h |dJ| a step */
    long fjac_stamp;          /* refresh steps so far */
    int fjac_valid;           /* fjac complete (every colour filled) */
    int fjac_next;            /* the next colour of the round */
    /* jac_async_steps > 0 (sim_fixed.c async_handover, sim_worker.c) */
    struct edl__worker *worker;
    int front_worker;         /* the steps solve with the worker sim's (A, LS), else with s's own */
    long fk;                  /* fixed steps since the matrix was last made on this thread */
    int job_stale;            /* the posted job is older than the matrix made here since: dropped */
    edl__dense_inv *dense_inv;            /* dense mode: two inverses (owned) */
    edl__dense_inv *minv, *minv_back;     /* the front and back matrix's inverse in dense_inv (dense_solve.c); NULL: KLU */
    edl__dense_ws *dense;     /* dense mode: LAPACK's workspace (also in the worker's simulation) */
    /* failure attribution */
    sim_failure fail;         /* the last failure's record (edl__fail_message) */
    edl_sim_stats st;
    edl_sim_stats st_cv0;    /* CVODE's counters before its last restart at a held input's jump */
    long fd_rhs;
    double warm_eval_s;       /* edl_sim_wait_until: running mean of a warm evaluation's wall time [s] */
    double fd_rel;   /* FD Jacobian increment relative to max(|x_j|, nominal_j) (sim_eval.c) */
    unsigned char *acc;       /* 1 for EDL_STATE_ACCUMULATOR states */
    double *x_held;           /* accumulators' values during the steady-state solve */
    unsigned char *row_live;  /* steady-state Jacobian: rows with a nonzero entry */
};

/* The right-hand side at (t, x): 0 ok, 1 recoverable (DISCARD / non-finite),
 * -1 error.  Records the failing component. */
int edl__rhs(edl_sim *s, double t, const double *x, double *xdot);
/* The outputs phase alone (every group's outputs(), inputs applied by the
 * caller): 0, 1 recoverable, -1 error. */
int edl__outputs(edl_sim *s, double t, const double *x);
/* Component c's outputs() at (t, x), its inputs gathered first; unrecorded. */
edl_status edl__component_outputs(edl_sim *s, int c, double t, const double *x);
/* The values component c writes in outputs() (its outputs, the state slot
 * of each NODE port, the flow slot of each FLOW port) into snap,
 * edl__written_count doubles: stored (compare 0, returns 0), or compared
 * bit for bit with what snap holds and stored (compare 1: 1 when any
 * differed). */
int edl__written_values(const edl_sim *s, int c, double *snap, int compare);
size_t edl__written_count(const edl_sim *s, int c);
/* Coloured FD Jacobian into the CSC value array vals (pattern order);
 * f0 = f(t, x) given. */
/* Default FD increment of the time integration (why: sim_eval.c, increment()). */
#define EDL_FD_REL 1e-10
#define EDL_FD_REL_SQRT_EPS 1.4901161193847656e-08
int edl__jac_fd(edl_sim *s, double t, const double *x, const double *f0, double *vals);
/* An evaluation that reports: the right-hand side at (t, x) into xdot with
 * every output computed (output_wanted), not counted as a solver RHS. */
void edl__report_eval(edl_sim *s, double t, const double *x, double *xdot);
/* The columns of the colours list[0..count-1] (distinct; runs of
 * consecutive colours cost least) into vals, the other entries left as they
 * are.  The port buffers must hold the base point: the caller has just
 * evaluated f0 = f(t, x) with edl__rhs.  chg (per colour, may be NULL): the
 * largest change of a colour's entries, |new - old| nominal_j / nominal_i
 * over rows i with s->fwt[i] != 0. */
int edl__jac_fd_list(edl_sim *s, double t, const double *x, const double *f0, double *vals, const int *list,
                     int count, double *chg);
/* The last cycle row at or before t to rounding (1e-13 relative: fixed steps
 * and CVODE's stops reach a row only to rounding), -1 before the first: the
 * row a held input takes from t on; the next breakpoint is the row after it.
 * A cycle must be bound. */
int edl__cycle_row(const edl_sim *s, double t);
void edl__inputs_at(edl_sim *s, double t);
void edl__fail_message(edl_sim *s, const char *what);

/* ---- sim_solve.c, for the fixed step (sim_fixed.c) ------------------------ */
/* The solver set up at the first integration (CVODE or the fixed step). */
int edl__start(edl_sim *s);
/* The time integrators' matrix s->A (their Newton pattern) and its KLU. */
int edl__ensure_linear(edl_sim *s);
/* KLU on the nominal-scaled matrix (sim_solve.c): strict = 1, the next
 * setups refuse a near-singular matrix instead of factorising it anew. */
void edl__sls_set_strict(SUNLinearSolver LS, int strict);
/* Entries KLU's solve runs through (L, U, off-diagonal blocks); 0 before
 * the first factorisation. */
double edl__klu_solve_entries(SUNLinearSolver LS);
/* nominal[col] / nominal[row] per entry of LS's pattern (the scaling it
 * hands KLU), owned by LS. */
const double *edl__sls_scale(SUNLinearSolver LS);
/* State i has EDL_STATE_POSITIVE; *comp its component. */
int edl__is_positive(const edl_sim *s, int i, int *comp);

/* ---- sim_fixed.c: the fixed-step integrator -------------------------------- */
/* Buffers and matrices at a (re)start; the worker with jac_async_steps. */
int edl__start_fixed(edl_sim *s);
/* One step of h from (s->t, s->x): 0, or -1 with the failure recorded. */
int edl__fixed_step(edl_sim *s, double h);
/* The fixed step's matrix M = I - g h J(t, x) (ROS2's g, J by coloured FD at
 * the current inputs) into A (the system's pattern), then its inverse into
 * minv if not NULL (dense mode, s->dense), else its factorisation on LS;
 * strict: refuse a near-singular M (-1) rather than factorise it with new
 * pivots, which allocates.  0 ok, -1 failure. */
int edl__fixed_matrix(edl_sim *s, double t, const double *x, double h, SUNMatrix A, SUNLinearSolver LS,
                      int strict, edl__dense_inv *minv);
/* The instances' step_completed at (t, x), after an evaluation there. */
void edl__step_completed(edl_sim *s, double t, const double *x);

/* ---- nvector_ops.c --------------------------------------------------------- */
/* A serial N_Vector of n elements (SUNDIALS' own) whose arithmetic is the
 * project's compiled copy of nvector_serial.c's (same results); its clones
 * share it.  NULL if out of memory.  Free with N_VDestroy. */
N_Vector edl__nv_new(sunindextype n, SUNContext ctx);

/* ---- dense_solve.c: the async fixed step's dense mode --------------------- */
#define DENSE_BLOCK 8
/* Rows a dense inverse's column takes: n rounded up to DENSE_BLOCK (the
 * padding rows zero). */
int edl__dense_ld(int n);
/* The workspace for n states and a pattern of nnz entries (edl_sim.dense). */
int edl__dense_ws_init(edl__dense_ws *w, int n, int nnz); /* 0 ok; free with edl__dense_ws_free either way */
void edl__dense_ws_free(edl__dense_ws *w);
/* An inverse's arrays for n states. */
int edl__dense_inv_init(edl__dense_inv *v, int n); /* 0 ok; free with edl__dense_inv_free either way */
void edl__dense_inv_free(edl__dense_inv *v);
/* LAPACK loaded (first call: dlopen of liblapack.so.3, and OpenBLAS, if
 * that is the LAPACK, set to one thread process-wide); 1 if available.
 * Thread-safe.  The other functions need it. */
int edl__dense_available(void);
/* inv = the inverse of D^-1 M D, D = diag(nominal), M sparse (the
 * system's pattern, scale its entries' nominal[col] / nominal[row]:
 * edl__sls_scale), in the block upper triangular order of M's nonzero
 * values; computed in double, stored in single precision.  0 ok, -1 M
 * singular (or an entry of the inverse beyond the float range).  No
 * allocation. */
int edl__dense_invert(edl__dense_ws *w, SUNMatrix M, const double *scale, edl__dense_inv *inv);
/* x = D Q X P^T D^-1 b, the product in single precision; x may be b. */
void edl__dense_solve(const edl__dense_ws *w, const edl__dense_inv *inv, const double *nominal, const double *b,
                      double *x);

/* ---- sim_worker.c: the fixed step's matrix on a second thread -------------
 * A worker owns a simulation of the same model (its own instances and
 * buffers, its own SUNDIALS context, a silent log) and one thread.  Jobs:
 * replay the steps recorded since the last job through the worker sim's
 * step_completed (instance memory such as a dead-time history; the steps
 * before its creation it does not see), then edl__fixed_matrix at the
 * job's (t, x, inputs) on the matrix and solver given.  All calls from the
 * simulation's own thread; post and wait are the only synchronisation. */
typedef struct edl__worker edl__worker;
/* The worker for s (fixed step H = s->o.fixed_step, L = jac_async_steps):
 * its simulation created, solver set up (start_fixed) by the caller through
 * edl__worker_sim.  NULL on failure (logged). */
edl__worker *edl__worker_create(edl_sim *s);
/* Waits for a running job, ends the thread, frees the worker sim. */
void edl__worker_free(edl__worker *wk);
edl_sim *edl__worker_sim(edl__worker *wk);
/* After each accepted step: (t, x, model inputs) for the next job's replay
 * (kept only when the model has step_completed instances; no allocation). */
void edl__worker_record(edl__worker *wk, double t, const double *x, const double *in_val);
/* Forget the recorded steps (a restart: the next job replays from here). */
void edl__worker_reset(edl__worker *wk);
/* Start a job at (t, x, in_val) on (A, LS), and the inverse into minv if
 * not NULL; copies what it needs.  At most one job runs: call
 * edl__worker_wait first. */
void edl__worker_post(edl__worker *wk, double t, const double *x, const double *in_val, SUNMatrix A,
                      SUNLinearSolver LS, edl__dense_inv *minv);
/* Wait for the posted job: 0 done, -1 it failed, 1 none was posted; *late
 * set to 1 if the job was still running, *rhs_evals to the RHS evaluations
 * it spent. */
int edl__worker_wait(edl__worker *wk, int *late, long *rhs_evals);

#endif

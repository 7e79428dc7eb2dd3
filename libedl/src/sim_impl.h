/* sim_impl.h — the assembled system, shared by the sim*.c files. */
#ifndef EDL_SIM_IMPL_H
#define EDL_SIM_IMPL_H

#include <sundials/sundials_context.h>
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <sunlinsol/sunlinsol_klu.h>
#include "edl/sim.h"
#include "model_impl.h"

#define EDL_SLOT 256 /* bytes of one port buffer, >= sizeof(edl_gas_state) */

typedef struct {
    int start, len, passes; /* a run of order[] evaluated `passes` times */
} eval_group;

typedef struct {
    int comp;                 /* owner of the node (NODE port) */
    node_kind kind;
    unsigned char *state;     /* potential */
    unsigned char *sum;       /* net flow into the node (= -sum of FLOW ports) */
    int nflow;
    unsigned char **flows;    /* the FLOW ports' own flow buffers */
} sim_node;

struct edl_sim {
    const edl_model *m;
    edl_log *log;
    edl_sim_options o;
    int nc;
    edl_instance *inst;
    int *xoff, *nx;           /* state offset and count per component */
    int n;                    /* number of states */
    double *x_init;           /* initial states of the components and model file */
    double *x, *nominal, *xdot, *tmp1, *tmp2, *tmp3, *tmp4;
    char **state_names;
    edl_port_io **ports;      /* per component */
    double **u, **y;          /* per component inputs and outputs */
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
    int row_checked;          /* cycle rows below this index passed the inputs' ranges */
    /* model outputs */
    const double **out_src; double *out_val;
    /* sparsity and colouring */
    int nnz; int *colptr, *rowind; int ncolors; int *color;
    sunindextype *sun_colptr, *sun_rowind; /* the pattern in SUNDIALS' index type */
    /* the time integrators' Newton matrix (sim_solve.c, newton_pattern): the
     * pattern without the decoupled trace species' entries in other rows */
    int nt_nnz; int *nt_colptr, *nt_rowind;
    int *nt_map;              /* per entry its index in the pattern; NULL: the whole pattern */
    unsigned char *nt_out;    /* per state: a trace column left out */
    int *nt_list, nt_nlist;   /* the states left out */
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
    /* failure attribution */
    int fail_comp, fail_state; double fail_t; edl_status fail_status;
    int fail_negative;        /* the failing state went below zero (else non-finite) */
    edl_sim_stats st;
    edl_sim_stats st_cv0;    /* CVODE's counters before its last restart at a held input's jump */
    long fd_rhs;
    double fd_rel;   /* FD Jacobian increment relative to max(|x_j|, nominal_j) (sim_eval.c) */
    unsigned char *acc;       /* 1 for EDL_STATE_ACCUMULATOR states */
    double *x_held;           /* accumulators' values during the steady-state solve */
    unsigned char *row_live;  /* steady-state Jacobian: rows with a nonzero entry */
};

/* The right-hand side at (t, x): 0 ok, 1 recoverable (DISCARD / non-finite),
 * -1 error.  Records the failing component. */
int edl__rhs(edl_sim *s, double t, const double *x, double *xdot);
/* Coloured FD Jacobian into the CSC value array vals (pattern order);
 * f0 = f(t, x) given. */
/* Default FD increment of the time integration (why: sim_eval.c, increment()). */
#define EDL_FD_REL 1e-10
#define EDL_FD_REL_SQRT_EPS 1.4901161193847656e-08
int edl__jac_fd(edl_sim *s, double t, const double *x, const double *f0, double *vals);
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

#endif

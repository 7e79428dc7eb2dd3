/*
 * edl/sim.h — simulating a model.
 *
 * The assembled system is the explicit ODE  x' = f(t, x, u(t))  of every
 * component's states; inputs u(t) are piecewise linear in time between the
 * rows of a cycle (or held constant in step-wise co-simulation).
 *   Variable step: CVODE BDF with SUNLinSol_KLU; the sparse Jacobian is
 *   filled by coloured finite differences from the structural pattern
 *   (Curtis-Powell-Reid: one RHS evaluation per colour), with CVODE's own
 *   increment rule; integration stops at every input breakpoint.
 *   Fixed step: linearly implicit (ROS2, a W-method) step of size H with
 *   the same sparse Jacobian, refreshed every step or a few colours a step
 *   (jac_refresh_steps), KLU numeric refactor only; bounded cost, no
 *   allocation within a step, repeatable bit for bit.  With
 *   jac_async_steps the matrix is made on a worker thread and a step is two
 *   RHS evaluations and two solves, products with a dense inverse (LAPACK)
 *   where that is cheaper than KLU's (hard real time on two cores).
 * Not thread-safe: one simulation per thread; several simulations of the
 * same model may run in parallel.  With jac_async_steps > 0 a simulation
 * runs one worker thread of its own (started at the first fixed step, ended
 * by edl_sim_free); the caller's thread is the only one that calls in.
 */
#ifndef EDL_SIM_H
#define EDL_SIM_H

#include "edl/model.h"
#include "edl/csv.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct edl_sim edl_sim;

typedef enum {
    EDL_INIT_STEADY = 0, /* Newton (KINSOL) on x' = 0 at the first inputs; settling run as fallback */
    EDL_INIT_GIVEN = 1   /* states from the components / model file / edl_sim_set_state */
} edl_init_mode;

/* How CVODE weighs the states' local errors (and Newton corrections) against
 * their tolerances rtol |x_i| + atol nominal_i. */
typedef enum {
    EDL_NORM_RMS = 0, /* CVODE's weighted root-mean-square: one state may exceed
                         its tolerance by up to sqrt(n) while the rest are quiet */
    EDL_NORM_MAX = 1  /* weighted maximum: every state within its own tolerance */
} edl_error_norm;

/* What the time integrators' Newton matrix I - gamma J keeps of the trace
 * species' states (EDL_STATE_TRACE, plugin.h) and of the entries that are
 * zero.  Either way the iteration solves the full equations; only its
 * matrix differs. */
typedef enum {
    EDL_TRACE_AUTO = 0, /* leave out the effect on the other states of each trace species
                           whose mass fraction is below EDL_TRACE_X_DECOUPLE in every
                           volume: a sparser factorisation, the Newton rate changes by
                           about that fraction; a species that rises above it goes
                           back in.  Also leave out the entries of the pattern that have
                           been exactly zero in every Jacobian so far (the same matrix,
                           factorised sparser); one found nonzero goes back in at the
                           end of that step (a new KLU analysis and a restart of
                           CVODE).  CVODE only: the fixed step always uses the whole
                           matrix (a W-method's error grows with W - J) */
    EDL_TRACE_FULL = 1  /* the whole Jacobian */
} edl_trace_coupling;
#define EDL_TRACE_X_DECOUPLE 1e-4

typedef struct {
    double rtol;        /* relative tolerance (default 1e-6) */
    double atol;        /* absolute tolerance as a fraction of each state's nominal (default 1e-6) */
    double fixed_step;  /* > 0: fixed-step mode with this step [s] */
    double max_step;    /* > 0: upper bound on the variable step [s] */
    edl_init_mode init; /* default EDL_INIT_STEADY */
    edl_error_norm error_norm; /* variable step only; default EDL_NORM_RMS */
    int max_order;      /* highest BDF order CVODE may use, 1..5; 0 (default): 5.  Orders
                           above 2 are not A-stable: with long steps a lightly damped fast
                           mode can ring (2 suits loose tolerances) */
    int jac_refresh_steps; /* fixed step only: R > 1 refreshes the FD Jacobian over R steps,
                              ceil(colours / R) colours a step besides those seen changing
                              fast, the others kept from earlier steps (a W-method is of
                              order 2 with any matrix); a step that looks unstable is taken
                              again with the whole Jacobian.  Default 1: all of it every
                              step; values < 1 count as 1 */
    edl_trace_coupling trace_coupling; /* default EDL_TRACE_AUTO */
    int jac_async_steps; /* fixed step only: L > 0 makes the step's matrix I - g H W on a
                            worker thread with a model instance of its own: the FD Jacobian
                            at the state of every L-th step and its KLU refactorisation,
                            taken into use L steps later (W is L..2L-1 steps old; a W-method
                            is of order 2 with any matrix).  The step that hands over waits
                            for the worker if it is late, so results do not depend on the
                            threads' timing (bit for bit); the worker needs about ncolors + 2
                            RHS evaluations and a refactorisation per L steps, and polls for
                            the next job for 2 L H after each (a core of its own).  A step that
                            looks unstable, or one shorter than H, is taken with a fresh
                            matrix on the caller's thread (fixed_retries).  Where n^2 is
                            below 8 times the entries of KLU's solve and liblapack.so.3 can
                            be loaded, the worker inverts the matrix (LAPACK) and the step
                            multiplies; OpenBLAS, if that is the LAPACK, is then set to one
                            thread for the whole process.  0 (default): off; not with
                            jac_refresh_steps > 1 */
} edl_sim_options;

void edl_sim_options_default(edl_sim_options *o);

typedef struct {
    long steps, rhs_evals, jac_evals, lin_setups, klu_factorizations, err_test_fails,
        nonlin_conv_fails, discards;
    double wall_time_s, sim_time_s;
    long fixed_retries; /* fixed step, jac_refresh_steps > 1 or jac_async_steps > 0: steps taken
                           (again) with a fresh whole Jacobian */
    long async_waits;   /* jac_async_steps > 0: hand-overs at which the worker was not done yet */
    long dense_inversions; /* jac_async_steps > 0, dense mode: matrices inverted by LAPACK (the
                              steps' setups; in KLU mode klu_factorizations counts them) */
} edl_sim_stats;

/* Instantiate every component (setup + initial states).  NULL on error
 * (logged, naming the component).  The model is borrowed. */
edl_sim *edl_sim_create(const edl_model *m, const edl_sim_options *o, edl_log *log);
void edl_sim_free(edl_sim *s);

int edl_sim_nstates(const edl_sim *s);
const char *edl_sim_state_name(const edl_sim *s, int i); /* "component.state" */
int edl_sim_find_state(const edl_sim *s, const char *name);
double *edl_sim_states(edl_sim *s);          /* current x (writable before start) */
const double *edl_sim_nominal(const edl_sim *s);
/* Outputs (in model-output order) at the current time and state. */
const double *edl_sim_outputs(edl_sim *s);
double edl_sim_time(const edl_sim *s);

/* Inputs: either a cycle (columns matched by name, checked: missing
 * column, non-increasing time — logged FILE:LINE) or values set directly
 * (held until set again; a value set detaches that input from the cycle).
 * 0 ok, -1 error (logged: no such input).  The value is in the input's own
 * unit (the model file's, e.g. rpm, %) and is not range-checked here.
 * set_input_at takes the index i in [0, edl_model_ninputs) of
 * edl_model_input_name's order (edl_model_find_input gives it): the form
 * for loops that set inputs every step (HIL, as FMI's value references),
 * with no name look-up.  get_input returns input i's value as last set or
 * taken from the cycle. */
int edl_sim_bind_cycle(edl_sim *s, const edl_csv *cycle);
int edl_sim_set_input(edl_sim *s, const char *name, double value);
int edl_sim_set_input_at(edl_sim *s, int i, double value);
double edl_sim_get_input(const edl_sim *s, int i);

/* Initialise at time t0 per the options' init mode.  For EDL_INIT_STEADY a
 * failure logs each state's scaled residual and returns -1. */
int edl_sim_initialize(edl_sim *s, double t0);
/* Read initial states from a CSV with columns state,value; -1 on error. */
int edl_sim_load_states(edl_sim *s, const char *path);

/* Integrate to time t (> current time).  0 ok; -1 on failure, which is
 * logged with the time, component and state concerned; the simulation
 * then stays at the last good time. */
int edl_sim_advance(edl_sim *s, double t);

/* Real time: wait until CLOCK_MONOTONIC reaches deadline [s, as
 * clock_gettime(CLOCK_MONOTONIC) gives it], polling the clock on the
 * calling thread as a hard real-time loop on a core of its own waits for
 * its next tick (no sleep: a woken thread starts tens to hundreds of us
 * late).  warm != 0: meanwhile the right-hand side is evaluated over and
 * over at the current time, state and inputs, into scratch memory, while
 * the deadline is more than three such evaluations away (100 us before the
 * first one); the step after the wait then finds the model's code and data
 * as the last step left them, not gone cold (docs/performance.md).
 * Nothing the simulation computes or counts changes: results, statistics
 * and the last failure's record are those of a run without the wait.  No
 * allocation.  Returns at or after the deadline (at once if it has passed)
 * with the number of warm evaluations; an evaluation that fails ends the
 * warming, not the wait.  The simulation's thread only, between steps. */
int edl_sim_wait_until(edl_sim *s, double deadline, int warm);

/* Run the bound cycle from its first to its last time (or t_end > 0),
 * writing outputs every dt_out to the writer (may be NULL); rows are
 * written as they are produced so a failed or interrupted run keeps them.
 * *stop_flag (may be NULL) is polled between output times: non-zero stops
 * the run cleanly.  Returns 0, -1 (failure) or 1 (stopped). */
typedef int (*edl_row_fn)(void *user, double t, const double *outputs, int noutputs);
int edl_sim_run(edl_sim *s, double dt_out, double t_end, edl_row_fn row, void *user,
                volatile int *stop_flag);

/* The right-hand side and Jacobians, for tests and tools.
 * rhs: xdot = f(t, x) at the current inputs; 0 ok, else status. */
int edl_sim_rhs(edl_sim *s, double t, const double *x, double *xdot);
/* Structural pattern in CSC form (column pointers n+1, row indices). */
int edl_sim_pattern(const edl_sim *s, const int **colptr, const int **rowind);
int edl_sim_ncolors(const edl_sim *s);
/* The time integrators' Newton-matrix pattern (CSC; the structural pattern
 * without the entries trace_coupling leaves out) as it is now: made when
 * the solver first starts (in edl_sim_initialize's settling run or at the
 * first step), with fewer entries left out once a species rises or an
 * entry zero so far is not.  Its
 * number of entries, -1 before the solver started.  Arrays owned by the
 * simulation, valid until the next call that integrates. */
int edl_sim_newton_pattern(const edl_sim *s, const int **colptr, const int **rowind);
/* Dense Jacobian (n*n, column-major) by the coloured sparse FD (colored=1)
 * or by plain one-column-at-a-time FD (colored=0), same increments. */
int edl_sim_jacobian_dense(edl_sim *s, double t, const double *x, int colored, double *J);

void edl_sim_get_stats(const edl_sim *s, edl_sim_stats *st);

#ifdef __cplusplus
}
#endif
#endif

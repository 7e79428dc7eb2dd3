/* sim_worker.c — the fixed step's matrix made on a second thread
 * (edl_sim_options.jac_async_steps; the protocol in sim_impl.h).
 *
 * The stepping thread posts a job at the state of every L-th step and takes
 * its factorisation into use at the next hand-over, L steps later, waiting
 * if it is not done: what a step computes never depends on the threads'
 * timing.  The worker evaluates its own simulation of the model (instances
 * write their own memory while evaluating), so nothing but the job's
 * inputs, the matrix and the solver it fills crosses the threads.
 *
 * Both sides poll before they sleep: a thread woken from a condition
 * variable started 70 us after the signal, often 700 us (measured on this
 * project's 2-core KVM machines: an idle virtual CPU is descheduled), which
 * is more than the steps' whole budget.  The worker polls for the next job
 * for up to SPIN_STEPS x L steps of H (twice the time to it in real time),
 * the stepping thread for the job's end for up to SPIN_WAIT_S; then each
 * sleeps on its condition variable.  A hard real-time set-up gives the
 * worker a core of its own. */
#define _GNU_SOURCE
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include "sim_impl.h"

#define SPIN_STEPS 2.0   /* the worker polls for up to 2 L H after a job */
#define SPIN_WAIT_S 0.05 /* the stepping thread polls for the job's end for up to 50 ms */

struct edl__worker {
    edl_sim *w;                 /* the worker's simulation */
    edl_log quiet;              /* its log: counts errors, prints nothing */
    double h;
    int n, nin, rsize;          /* states, model inputs, doubles per record (t, x, inputs) */
    int replay;                 /* the model has step_completed instances */
    /* records of accepted steps, two batches: one filled by the stepping
     * thread, one replayed by the running job */
    double *rec[2];
    int nrec[2], cap, fill;     /* counts, capacity per batch, the batch being filled */
    /* the posted job */
    double t, *x, *in_val;
    SUNMatrix A;
    SUNLinearSolver LS;
    edl__dense_inv *minv;
    int batch;                  /* the batch the job replays */
    int status;
    long rhs_evals;
    /* thread: jobs posted and done so far (read and written with __atomic
     * acquire / release; the mutex and condition variables for sleeping) */
    pthread_t th;
    pthread_mutex_t mu;
    pthread_cond_t cv_job, cv_done;
    long posted, done;
    int quit;
    double spin_s;             /* the worker's polling time after a job */
};

/* Poll until *seq differs from (want_diff) or equals (!want_diff) v, or
 * quit, for up to budget seconds; 1 if it did. */
static int poll_for(const long *seq, long v, int want_diff, const int *quit, double budget) {
    double t0 = edl__now_s();
    for (unsigned k = 1;; k++) {
        long q = __atomic_load_n(seq, __ATOMIC_ACQUIRE);
        if ((q != v) == want_diff || __atomic_load_n(quit, __ATOMIC_ACQUIRE)) return 1;
        if (k % 64 == 0 && edl__now_s() - t0 > budget) return 0;
    }
}

static void run_job(edl__worker *wk) {
    edl_sim *w = wk->w;
    long r0 = w->st.rhs_evals;
    size_t nin = (size_t)wk->nin * sizeof(double);
    for (int q = 0; q < wk->nrec[wk->batch]; q++) {
        const double *r = wk->rec[wk->batch] + (size_t)q * wk->rsize;
        memcpy(w->in_val, r + 1 + wk->n, nin);
        if (edl__rhs(w, r[0], r + 1, w->xdot) >= 0) edl__step_completed(w, r[0], r + 1);
    }
    memcpy(w->in_val, wk->in_val, nin);
    memcpy(w->x, wk->x, (size_t)wk->n * sizeof(double));
    w->t = wk->t;
    /* strict: the refactorisation with the pivots of the first, no allocation;
     * a matrix they no longer suit is factorised anew, off the stepping thread */
    wk->status = edl__fixed_matrix(w, w->t, w->x, wk->h, wk->A, wk->LS, 1, wk->minv);
    if (wk->status && !wk->minv) wk->status = edl__fixed_matrix(w, w->t, w->x, wk->h, wk->A, wk->LS, 0, NULL);
    wk->rhs_evals = w->st.rhs_evals - r0;
}

static void *worker_main(void *arg) {
    edl__worker *wk = arg;
    long done = 0;
    for (;;) {
        if (!poll_for(&wk->posted, done, 1, &wk->quit, wk->spin_s)) {
            pthread_mutex_lock(&wk->mu);
            while (__atomic_load_n(&wk->posted, __ATOMIC_ACQUIRE) == done && !wk->quit)
                pthread_cond_wait(&wk->cv_job, &wk->mu);
            pthread_mutex_unlock(&wk->mu);
        }
        if (__atomic_load_n(&wk->quit, __ATOMIC_ACQUIRE)) break;
        run_job(wk);
        done++;
        pthread_mutex_lock(&wk->mu);
        __atomic_store_n(&wk->done, done, __ATOMIC_RELEASE);
        pthread_cond_signal(&wk->cv_done);
        pthread_mutex_unlock(&wk->mu);
    }
    return NULL;
}

edl__worker *edl__worker_create(edl_sim *s) {
    edl__worker *wk = calloc(1, sizeof *wk);
    if (!wk) return NULL;
    edl_sim_options o = s->o;
    o.jac_async_steps = 0;
    o.jac_refresh_steps = 1;
    o.init = EDL_INIT_GIVEN;
    wk->w = edl_sim_create(s->m, &o, &wk->quiet);
    wk->h = s->o.fixed_step;
    wk->spin_s = SPIN_STEPS * s->o.jac_async_steps * s->o.fixed_step;
    wk->n = s->n;
    wk->nin = s->m->ninputs;
    wk->rsize = 1 + wk->n + wk->nin;
    wk->replay = s->nwith_step > 0;
    /* a batch holds the steps between two jobs: L, or up to 2L - 1 after a
     * step of another length restarts the count (async_step); beyond that
     * the oldest are dropped (the memory they carry fades anyway) */
    wk->cap = wk->replay ? 2 * s->o.jac_async_steps + 1 : 0;
    int ok = wk->w != NULL;
    for (int b = 0; b < 2 && ok; b++) {
        wk->rec[b] = malloc(((size_t)wk->cap * wk->rsize + 1) * sizeof(double));
        ok = wk->rec[b] != NULL;
    }
    wk->x = malloc(((size_t)wk->n + 1) * sizeof(double));
    wk->in_val = malloc(((size_t)wk->nin + 1) * sizeof(double));
    ok = ok && wk->x && wk->in_val;
    if (ok) {
        pthread_mutex_init(&wk->mu, NULL);
        pthread_cond_init(&wk->cv_job, NULL);
        pthread_cond_init(&wk->cv_done, NULL);
        if (pthread_create(&wk->th, NULL, worker_main, wk)) {
            pthread_cond_destroy(&wk->cv_done);
            pthread_cond_destroy(&wk->cv_job);
            pthread_mutex_destroy(&wk->mu);
            ok = 0;
        }
    }
    if (!ok) {
        edl_logf(s->log, EDL_LOG_ERROR, "jac_async_steps: the worker (simulation and thread) could not be made");
        edl_sim_free(wk->w);
        free(wk->rec[0]); free(wk->rec[1]); free(wk->x); free(wk->in_val);
        free(wk);
        return NULL;
    }
    return wk;
}

void edl__worker_free(edl__worker *wk) {
    if (!wk) return;
    pthread_mutex_lock(&wk->mu);
    __atomic_store_n(&wk->quit, 1, __ATOMIC_RELEASE); /* after a running job */
    pthread_cond_signal(&wk->cv_job);
    pthread_mutex_unlock(&wk->mu);
    pthread_join(wk->th, NULL);
    pthread_cond_destroy(&wk->cv_done);
    pthread_cond_destroy(&wk->cv_job);
    pthread_mutex_destroy(&wk->mu);
    edl_sim_free(wk->w);
    free(wk->rec[0]); free(wk->rec[1]); free(wk->x); free(wk->in_val);
    free(wk);
}

edl_sim *edl__worker_sim(edl__worker *wk) { return wk->w; }

void edl__worker_record(edl__worker *wk, double t, const double *x, const double *in_val) {
    if (!wk->replay) return;
    int b = wk->fill;
    if (wk->nrec[b] == wk->cap) { /* drop the oldest */
        memmove(wk->rec[b], wk->rec[b] + wk->rsize, (size_t)(wk->cap - 1) * wk->rsize * sizeof(double));
        wk->nrec[b]--;
    }
    double *r = wk->rec[b] + (size_t)wk->nrec[b]++ * wk->rsize;
    r[0] = t;
    memcpy(r + 1, x, (size_t)wk->n * sizeof(double));
    memcpy(r + 1 + wk->n, in_val, (size_t)wk->nin * sizeof(double));
}

void edl__worker_reset(edl__worker *wk) { wk->nrec[wk->fill] = 0; }

void edl__worker_post(edl__worker *wk, double t, const double *x, const double *in_val, SUNMatrix A,
                      SUNLinearSolver LS, edl__dense_inv *minv) {
    pthread_mutex_lock(&wk->mu);
    wk->t = t;
    memcpy(wk->x, x, (size_t)wk->n * sizeof(double));
    memcpy(wk->in_val, in_val, (size_t)wk->nin * sizeof(double));
    wk->A = A;
    wk->LS = LS;
    wk->minv = minv;
    wk->batch = wk->fill;
    wk->fill ^= 1;
    wk->nrec[wk->fill] = 0;
    __atomic_store_n(&wk->posted, wk->posted + 1, __ATOMIC_RELEASE);
    pthread_cond_signal(&wk->cv_job);
    pthread_mutex_unlock(&wk->mu);
}

int edl__worker_wait(edl__worker *wk, int *late, long *rhs_evals) {
    long posted = wk->posted; /* written by this thread only */
    *late = __atomic_load_n(&wk->done, __ATOMIC_ACQUIRE) != posted;
    if (*late && !poll_for(&wk->done, posted, 0, &wk->quit, SPIN_WAIT_S)) {
        pthread_mutex_lock(&wk->mu);
        while (__atomic_load_n(&wk->done, __ATOMIC_ACQUIRE) != posted) pthread_cond_wait(&wk->cv_done, &wk->mu);
        pthread_mutex_unlock(&wk->mu);
    }
    int had = wk->A != NULL;
    int rc = had ? (wk->status ? -1 : 0) : 1;
    *rhs_evals = had ? wk->rhs_evals : 0;
    wk->A = NULL;
    wk->LS = NULL;
    return rc;
}

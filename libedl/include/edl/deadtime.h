/* edl/deadtime.h — for plugins (header only, like gasmix.h): a transport
 * delay u(t - tau_d) of a component input (an actuator's or a sensor's dead
 * time).
 *
 * The input's history is a ring buffer of (t, u) points written only in
 * step_completed() (edl_deadtime_record), so compute_outputs() and
 * compute_derivatives() stay pure: edl_deadtime_value() interpolates linearly
 * in the history at t - tau_d, and on the chord from the newest stored point
 * to the present (t, u(t)) when t - tau_d is newer than the history.  Older
 * than the oldest point: that point's value; no history yet (the initial
 * steady state): the present input.  Points are kept at least
 * dt_min = (1 - 1e-6) dt_hist apart (a shorter step is covered by the chord
 * to the present; the margin lets a fixed step h = dt_hist store every step
 * despite rounding in t), so ceil(tau_d / dt_min) + 3 points always span the
 * delay and the buffer is bounded whatever the solver does.  An accepted time
 * before the newest point (a restart) drops the newer ones.
 * Memory through the host table (alloc/free); one delay per instance, used
 * from the instance's thread. */
#ifndef EDL_DEADTIME_H
#define EDL_DEADTIME_H

#include <math.h>
#include "edl/plugin.h"

#define EDL_DEADTIME_MAX_POINTS 10000000

typedef struct {
    double tau_d, dt_min;
    double *t, *u; /* cap points each, one allocation */
    int cap, head, n;
} edl_deadtime;

/* Allocate the history for a dead time tau_d [s] at resolution dt_hist [s]
 * (nothing for tau_d <= 0); 0 ok, -1 (logged, naming the parameter tau_name)
 * when it would need more than EDL_DEADTIME_MAX_POINTS or memory runs out. */
static inline int edl_deadtime_init(edl_deadtime *d, const edl_host_t *host, void *ctx, double tau_d,
                                    double dt_hist, const char *tau_name) {
    d->tau_d = tau_d;
    d->dt_min = (1.0 - 1e-6) * dt_hist;
    d->t = d->u = NULL;
    d->cap = d->head = d->n = 0;
    if (tau_d <= 0.0) return 0;
    double need = ceil(tau_d / d->dt_min) + 3.0;
    if (!(need <= EDL_DEADTIME_MAX_POINTS)) {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'dt_hist': %s / dt_hist = %g needs more than %d history points",
                  tau_name, tau_d / dt_hist, EDL_DEADTIME_MAX_POINTS);
        return -1;
    }
    d->cap = (int)need;
    d->t = host->alloc(2 * (size_t)d->cap * sizeof(double));
    if (!d->t) {
        host->log(ctx, EDL_LOG_ERROR, "dead-time history: out of memory (%d points)", d->cap);
        return -1;
    }
    d->u = d->t + d->cap;
    return 0;
}

/* Release the history (host->free); the delay is then empty. */
static inline void edl_deadtime_free(edl_deadtime *d, const edl_host_t *host) {
    if (d->t) host->free(d->t);
    d->t = d->u = NULL;
}

static inline int edl_deadtime_at(const edl_deadtime *d, int i) { return (d->head + i) % d->cap; }

/* Record the accepted input u at time t: from step_completed() only. */
static inline void edl_deadtime_record(edl_deadtime *d, double t, double u) {
    if (d->cap == 0 || isnan(u)) return;
    while (d->n > 0 && d->t[edl_deadtime_at(d, d->n - 1)] > t) d->n--;
    if (d->n > 0 && t - d->t[edl_deadtime_at(d, d->n - 1)] < d->dt_min) return;
    if (d->n == d->cap) {
        d->head = (d->head + 1) % d->cap;
        d->n--;
    }
    int k = edl_deadtime_at(d, d->n++);
    d->t[k] = t;
    d->u[k] = u;
}

/* u(t - tau_d) given the present input u_now = u(t).  Pure. */
static inline double edl_deadtime_value(const edl_deadtime *d, double t, double u_now) {
    if (d->tau_d <= 0.0 || d->n == 0) return u_now;
    double tq = t - d->tau_d;
    int last = edl_deadtime_at(d, d->n - 1), first = d->head;
    if (tq >= d->t[last]) {
        double span = t - d->t[last];
        return span > 0.0 ? d->u[last] + (u_now - d->u[last]) * (tq - d->t[last]) / span : d->u[last];
    }
    if (tq <= d->t[first]) return d->u[first];
    int lo = 0, hi = d->n - 1; /* t(lo) <= tq < t(hi) */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (d->t[edl_deadtime_at(d, mid)] <= tq) lo = mid;
        else hi = mid;
    }
    int a = edl_deadtime_at(d, lo), b = edl_deadtime_at(d, hi);
    return d->u[a] + (d->u[b] - d->u[a]) * (tq - d->t[a]) / (d->t[b] - d->t[a]);
}

#endif

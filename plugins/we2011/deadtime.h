/*
 * deadtime.h — a transport delay u(t - tau_d) for the WE2011 actuators.
 *
 * The history of the input is a ring buffer of (t, u) points, recorded only
 * in step_completed() (we_deadtime_record), so that outputs() and
 * derivatives() stay pure: we_deadtime_value() interpolates linearly in the
 * stored history at t - tau_d, and between the last stored point and the
 * present (t, u(t)) when t - tau_d lies beyond the history.  Before the
 * first stored point the input is taken as constant at that point's value;
 * with no history at all the delayed input is the present one.
 *
 * Points are stored at least dt_min = (1 - 1e-6) dt_hist apart (a step
 * shorter than that since the last stored point is not stored; the chord to
 * the present covers it; the margin lets a fixed step h = dt_hist store
 * every step despite rounding in t), so ceil(tau_d / dt_min) + 3 points
 * always span the dead time: the buffer is bounded whatever the solver's
 * step sizes, and the history resolution is dt_hist.  An accepted time
 * earlier than the stored history (a restart) discards the points after it.
 */
#ifndef WE2011_DEADTIME_H
#define WE2011_DEADTIME_H

#include <math.h>
#include "edl/plugin.h"

#define WE_DEADTIME_MAX_POINTS 10000000

typedef struct {
    double tau_d, dt_min;
    double *t, *u; /* cap points each, one allocation */
    int cap, head, n; /* ring: oldest at head, n stored */
} we_deadtime;

/* Allocate the history; 0 ok, -1 (logged, naming the parameters) if too large
 * or out of memory. */
static inline int we_deadtime_init(we_deadtime *d, const edl_host_t *host, void *ctx,
                                   double tau_d, double dt_hist, const char *tau_name) {
    d->tau_d = tau_d;
    d->dt_min = (1.0 - 1e-6) * dt_hist;
    double need = ceil(tau_d / d->dt_min) + 3.0;
    if (!(need <= WE_DEADTIME_MAX_POINTS)) {
        host->log(ctx, EDL_LOG_ERROR,
                  "parameter 'dt_hist': %s / dt_hist = %g needs more than %d history points",
                  tau_name, tau_d / dt_hist, WE_DEADTIME_MAX_POINTS);
        return -1;
    }
    d->cap = (int)need;
    d->t = host->alloc(2 * (size_t)d->cap * sizeof(double));
    if (!d->t) {
        host->log(ctx, EDL_LOG_ERROR, "dead-time history: out of memory (%d points)", d->cap);
        return -1;
    }
    d->u = d->t + d->cap;
    d->head = d->n = 0;
    return 0;
}

static inline void we_deadtime_free(we_deadtime *d, const edl_host_t *host) {
    if (d->t) host->free(d->t);
    d->t = d->u = NULL;
}

static inline int we_deadtime_at(const we_deadtime *d, int i) { return (d->head + i) % d->cap; }

/* Record the accepted input u at time t (step_completed only). */
static inline void we_deadtime_record(we_deadtime *d, double t, double u) {
    if (isnan(u)) return;
    while (d->n > 0 && d->t[we_deadtime_at(d, d->n - 1)] > t) d->n--;
    if (d->n > 0 && t - d->t[we_deadtime_at(d, d->n - 1)] < d->dt_min) return;
    if (d->n == d->cap) {
        d->head = (d->head + 1) % d->cap;
        d->n--;
    }
    int k = we_deadtime_at(d, d->n++);
    d->t[k] = t;
    d->u[k] = u;
}

/* u(t - tau_d), given the present input u_now = u(t).  Pure. */
static inline double we_deadtime_value(const we_deadtime *d, double t, double u_now) {
    if (d->tau_d <= 0.0 || d->n == 0) return u_now;
    double tq = t - d->tau_d;
    int last = we_deadtime_at(d, d->n - 1), first = d->head;
    if (tq >= d->t[last]) {
        double span = t - d->t[last];
        return span > 0.0 ? d->u[last] + (u_now - d->u[last]) * (tq - d->t[last]) / span
                          : d->u[last];
    }
    if (tq <= d->t[first]) return d->u[first];
    int lo = 0, hi = d->n - 1; /* t(lo) < tq < t(hi) */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (d->t[we_deadtime_at(d, mid)] <= tq) lo = mid;
        else hi = mid;
    }
    int a = we_deadtime_at(d, lo), b = we_deadtime_at(d, hi);
    return d->u[a] + (d->u[b] - d->u[a]) * (tq - d->t[a]) / (d->t[b] - d->t[a]);
}

#endif

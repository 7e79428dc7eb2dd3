/* delay.h — a transport delay u(t - tau_d) for edl.effects.lag.
 *
 * The input's history is a ring buffer of (t, u) points written only in
 * step_completed() (fx_delay_record), so outputs() and derivatives() stay
 * pure: fx_delay_value() interpolates linearly in the history at t - tau_d,
 * and on the chord from the newest stored point to the present (t, u(t))
 * when t - tau_d is newer than the history.  Older than the oldest point:
 * that point's value; no history yet (the initial steady state): the
 * present input.  Points are kept at least dt_hist apart (a shorter step is
 * covered by the chord to the present), so ceil(tau_d / dt_hist) + 3 points
 * always span the delay and the buffer is bounded whatever the solver does.
 * An accepted time before the newest point (a restart) drops the newer ones. */
#ifndef EDL_EFFECTS_DELAY_H
#define EDL_EFFECTS_DELAY_H

#include <math.h>
#include "edl/plugin.h"

#define FX_DELAY_MAX_POINTS 10000000

typedef struct {
    double tau_d, dt_min;
    double *t, *u; /* cap points each, one allocation */
    int cap, head, n;
} fx_delay;

static inline int fx_delay_init(fx_delay *d, const edl_host_t *host, void *ctx, double tau_d, double dt_hist) {
    d->tau_d = tau_d;
    d->dt_min = (1.0 - 1e-6) * dt_hist;
    d->t = d->u = NULL;
    d->cap = d->head = d->n = 0;
    if (tau_d <= 0.0) return 0;
    double need = ceil(tau_d / d->dt_min) + 3.0;
    if (!(need <= FX_DELAY_MAX_POINTS)) {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'dt_hist': tau_d / dt_hist = %g needs more than %d history points",
                  tau_d / dt_hist, FX_DELAY_MAX_POINTS);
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

static inline void fx_delay_free(fx_delay *d, const edl_host_t *host) {
    if (d->t) host->free(d->t);
    d->t = d->u = NULL;
}

static inline int fx_delay_at(const fx_delay *d, int i) { return (d->head + i) % d->cap; }

static inline void fx_delay_record(fx_delay *d, double t, double u) {
    if (d->cap == 0 || isnan(u)) return;
    while (d->n > 0 && d->t[fx_delay_at(d, d->n - 1)] > t) d->n--;
    if (d->n > 0 && t - d->t[fx_delay_at(d, d->n - 1)] < d->dt_min) return;
    if (d->n == d->cap) {
        d->head = (d->head + 1) % d->cap;
        d->n--;
    }
    int k = fx_delay_at(d, d->n++);
    d->t[k] = t;
    d->u[k] = u;
}

/* u(t - tau_d) given the present input u_now = u(t).  Pure. */
static inline double fx_delay_value(const fx_delay *d, double t, double u_now) {
    if (d->tau_d <= 0.0 || d->n == 0) return u_now;
    double tq = t - d->tau_d;
    int last = fx_delay_at(d, d->n - 1), first = d->head;
    if (tq >= d->t[last]) {
        double span = t - d->t[last];
        return span > 0.0 ? d->u[last] + (u_now - d->u[last]) * (tq - d->t[last]) / span : d->u[last];
    }
    if (tq <= d->t[first]) return d->u[first];
    int lo = 0, hi = d->n - 1; /* t(lo) <= tq < t(hi) */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (d->t[fx_delay_at(d, mid)] <= tq) lo = mid;
        else hi = mid;
    }
    int a = fx_delay_at(d, lo), b = fx_delay_at(d, hi);
    return d->u[a] + (d->u[b] - d->u[a]) * (tq - d->t[a]) / (d->t[b] - d->t[a]);
}

#endif

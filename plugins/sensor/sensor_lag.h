/* sensor_lag.h — what the node sensors share: a FLOW port drawing nothing
 * and a first-order lag of the measured quantity,
 *   d(y_meas)/dt = (y - y_meas) / tau.
 * tau > 0 always (its minimum is 1e-6 s): the state list of a descriptor is
 * fixed, and a lag far below the model's time scales reads as "no lag"; the
 * unlagged value is also available as the node owner's own output. */
#ifndef EDL_SENSOR_LAG_H
#define EDL_SENSOR_LAG_H

#include <string.h>
#include "edl/plugin.h"

typedef struct {
    double tau, y_init;
} sensor_lag_t;

#define SENSOR_TAU_PARAM \
    {"tau", "s", EDL_PARAM_REAL, 0.01, 1e-6, 1e4, NULL, 0, "time constant of the first-order sensor lag"}

static inline edl_status sensor_lag_setup(void *self, const edl_host_t *host, void *ctx,
                                          const double *rp, const char *const *sp) {
    sensor_lag_t *s = self;
    (void)host; (void)ctx; (void)sp;
    s->tau = rp[0];
    s->y_init = rp[1];
    return EDL_OK;
}

static inline edl_status sensor_lag_initial(void *self, double *x0, double *nominal) {
    sensor_lag_t *s = self;
    (void)nominal;
    x0[0] = s->y_init;
    return EDL_OK;
}

/* outputs(): draw no flow, report the lagged state. */
static inline edl_status sensor_lag_outputs(void *self, const edl_eval *ev) {
    (void)self;
    memset(ev->ports[0].flow, 0, sizeof(edl_gas_flow));
    ev->y[0] = ev->x[0];
    return EDL_OK;
}

#endif

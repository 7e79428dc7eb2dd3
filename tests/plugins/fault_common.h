/* fault_common.h — a minimal valid component that the fault plugins vary:
 * one state x with dx/dt = -x/tau (tau parameter), output y = x. */
#include <math.h>
#include "edl/plugin.h"

typedef struct { double tau, t_fault; int discarded; } fault_self;

static const edl_param_desc fault_params[] = {
    {"tau", "s", EDL_PARAM_REAL, 1.0, 1e-6, 1e6, NULL, 0, "time constant"},
    {"t_fault", "s", EDL_PARAM_REAL, 0.5, 0, 1e9, NULL, 0, "time of the fault"},
};
static const edl_state_desc fault_states[] = {{"x", "-", 1.0, 0, "decaying state"}};
static const edl_signal_desc fault_outputs[] = {{"y", "-", "the state", 0}};

static edl_status fault_setup(void *self, const edl_host_t *h, void *ctx, const double *r,
                              const char *const *s) {
    fault_self *f = self;
    f->tau = r[0];
    f->t_fault = r[1];
    return EDL_OK;
}
static edl_status fault_init(void *self, double *x0, double *nom) { x0[0] = 1.0; return EDL_OK; }
static edl_status fault_out(void *self, const edl_eval *ev) { ev->y[0] = ev->x[0]; return EDL_OK; }

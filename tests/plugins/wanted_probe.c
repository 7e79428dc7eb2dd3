/* wanted_probe — test plugin of the host's output_wanted (ABI 1.4):
 *   test.wanted_probe: x' = -k x; outputs y_wired = x and y_extra = 2 x,
 *   y_extra computed only when the host says it is wanted.
 * It counts its outputs() calls and the calls that computed y_extra in
 * exported globals, so that a test can see which evaluations wanted it. */
#include "edl/plugin.h"

EDL_EXPORT long wanted_probe_calls, wanted_probe_extra_calls;

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double k;
} probe_self;
static const edl_param_desc params[] = {{"k", "1/s", EDL_PARAM_REAL, 2.0, 0.0, 1e3, NULL, 0, "decay rate"}};
static const edl_state_desc states[] = {{"x", "-", 1.0, 0, "decaying state"}};
static const edl_signal_desc outputs[] = {{"y_wired", "-", "x", 0}, {"y_extra", "-", "2 x, only when wanted", 0}};

static edl_status setup(void *self, const edl_host_t *h, void *ctx, const double *p, const char *const *s) {
    probe_self *w = self;
    w->host = h;
    w->ctx = ctx;
    w->k = p[0];
    return EDL_OK;
}
static edl_status init(void *self, double *x0, double *nom) {
    x0[0] = 1.0;
    return EDL_OK;
}
static edl_status out(void *self, const edl_eval *ev) {
    const probe_self *w = self;
    wanted_probe_calls++;
    ev->y[0] = ev->x[0];
    if (w->host->output_wanted(w->ctx, 1)) {
        wanted_probe_extra_calls++;
        ev->y[1] = 2.0 * ev->x[0];
    }
    return EDL_OK;
}
static edl_status der(void *self, const edl_eval *ev) {
    ev->xdot[0] = -((const probe_self *)self)->k * ev->x[0];
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.wanted_probe", "1.0", "a decay whose second output is computed only when wanted",
    0, sizeof(probe_self), 0, NULL, 1, params, 1, states, 0, NULL, 2, outputs, setup, init, out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("wanted_probe", all);

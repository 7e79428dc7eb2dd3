/* test_plugin_signal — edl.signal.gain computes k u + b. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

int main(void) {
    edl_registry *r = edl_registry_create(NULL);
    CHECK(edl_registry_load_file(r, "build/plugins/signal.so") == 0, "plugin loads");
    edl_harness *h = edl_harness_create(edl_registry_find(r, "edl.signal.gain"), NULL, NULL);
    CHECK(h != NULL, "harness");
    if (!h) return check_done();
    edl_harness_set_param(h, "k", 0.01);
    edl_harness_set_param(h, "b", -0.5);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    double us[] = {0.0, 80.0, -20.0, 1e6};
    for (int i = 0; i < 4; i++) {
        edl_harness_u(h)[0] = us[i];
        edl_harness_eval(h, 0.0);
        CHECK_REL(edl_harness_y(h)[0], 0.01 * us[i] - 0.5, 1e-15, 1e-300);
    }
    edl_harness_free(h);
    /* the integrator: xdot = k u, output = state, held by the steady-state solve */
    const edl_component_desc *d = edl_registry_find(r, "edl.signal.integrator");
    CHECK(d && (d->states[0].flags & EDL_STATE_ACCUMULATOR), "integrator is an accumulator");
    h = edl_harness_create(d, NULL, NULL);
    edl_harness_set_param(h, "k", 2.5);
    edl_harness_set_param(h, "y0", 7.0);
    CHECK(edl_harness_setup(h) == EDL_OK, "setup");
    CHECK(edl_harness_x(h)[0] == 7.0, "initial value");
    edl_harness_u(h)[0] = 0.4;
    edl_harness_eval(h, 0.0);
    CHECK_REL(edl_harness_xdot(h)[0], 1.0, 1e-15, 1e-300);
    CHECK(edl_harness_y(h)[0] == 7.0, "output is the state");
    edl_harness_free(h);
    edl_registry_free(r);
    return check_done();
}

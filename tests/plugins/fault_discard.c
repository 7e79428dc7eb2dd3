/* fault_discard — test plugin: the first evaluation past t_fault returns
 * DISCARD, later ones succeed.  (It keeps that count inside the evaluation,
 * which a real component must not do: this one simulates a one-off
 * transient failure so the host's retry with a smaller step can be tested.) */
#include "fault_common.h"
static edl_status der(void *self, const edl_eval *ev) {
    fault_self *f = self;
    if (!f->discarded && ev->t > f->t_fault) {
        f->discarded = 1;
        return EDL_DISCARD;
    }
    ev->xdot[0] = -ev->x[0] / f->tau;
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.fault_discard", "1.0", "DISCARD once past t_fault", 0,
    sizeof(fault_self), 0, NULL, 2, fault_params, 1, fault_states, 0, NULL, 1, fault_outputs,
    fault_setup, fault_init, fault_out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("fault_discard", all);

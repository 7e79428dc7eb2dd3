/* fault_nan — test plugin: dx/dt = -x/tau until t_fault, then NaN. */
#include "fault_common.h"
static edl_status der(void *self, const edl_eval *ev) {
    const fault_self *f = self;
    ev->xdot[0] = ev->t < f->t_fault ? -ev->x[0] / f->tau : NAN;
    return EDL_OK;
}
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.fault_nan", "1.0", "derivative NaN after t_fault", 0, sizeof(fault_self),
    0, NULL, 2, fault_params, 1, fault_states, 0, NULL, 1, fault_outputs,
    fault_setup, fault_init, fault_out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("fault_nan", all);

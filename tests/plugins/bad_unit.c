/* bad_unit — test plugin whose parameter has no unit: must be refused. */
#include "fault_common.h"
static edl_status der(void *self, const edl_eval *ev) { ev->xdot[0] = -ev->x[0]; return EDL_OK; }
static const edl_param_desc params[] = {{"tau", NULL, EDL_PARAM_REAL, 1.0, 0, 2, NULL, 0, "no unit"},
                                        {"t_fault", "s", EDL_PARAM_REAL, 0.5, 0, 1e9, NULL, 0, ""}};
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.bad_unit", "1.0", "", 0, sizeof(fault_self),
    0, NULL, 2, params, 1, fault_states, 0, NULL, 1, fault_outputs,
    fault_setup, fault_init, fault_out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
EDL_DECLARE_PLUGIN("bad_unit", all);

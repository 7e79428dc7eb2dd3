/* good_decay — test plugin: a valid plugin: loading continues with it */
#include "fault_common.h"
static edl_status der(void *self, const edl_eval *ev) { ev->xdot[0] = -ev->x[0] / ((fault_self *)self)->tau; return EDL_OK; }
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.good_decay", "1.0", "a valid plugin: loading continues with it", 0, sizeof(fault_self),
    0, NULL, 2, fault_params, 1, fault_states, 0, NULL, 1, fault_outputs,
    fault_setup, fault_init, fault_out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
static uint32_t count(void) { return 1; }
static const edl_component_desc *get(uint32_t i) { return i == 0 ? all[0] : NULL; }
EDL_EXPORT const edl_plugin_entry_t edl_plugin_entry = {EDL_ABI_MAJOR, EDL_ABI_MINOR, sizeof(edl_plugin_entry_t), "good_decay", count, get};

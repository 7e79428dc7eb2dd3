/* abi_major2 — test plugin: built for ABI major 2: must be refused */
#include "fault_common.h"
static edl_status der(void *self, const edl_eval *ev) { ev->xdot[0] = -ev->x[0] / ((fault_self *)self)->tau; return EDL_OK; }
static const edl_component_desc desc = {
    sizeof(edl_component_desc), "test.abi_major2", "1.0", "built for ABI major 2: must be refused", 0, sizeof(fault_self),
    0, NULL, 2, fault_params, 1, fault_states, 0, NULL, 1, fault_outputs,
    fault_setup, fault_init, fault_out, der, NULL, NULL, NULL};
static const edl_component_desc *all[] = {&desc};
static uint32_t count(void) { return 1; }
static const edl_component_desc *get(uint32_t i) { return i == 0 ? all[0] : NULL; }
EDL_EXPORT const edl_plugin_entry_t edl_plugin_entry = {2, 0, sizeof(edl_plugin_entry_t), "abi_major2", count, get};

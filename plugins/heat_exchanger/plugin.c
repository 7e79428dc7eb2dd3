/* plugins/heat_exchanger — the plugin entry. */
#include "hx.h"

static const edl_component_desc *const hx_components[] = {&hx_gas_desc, &hx_coolant_desc};

EDL_DECLARE_PLUGIN("heat_exchanger", hx_components);

/* plugin.c — the engine-control-unit plugin: its component descriptors. */
#include "eecu.h"

static const edl_component_desc *const components[] = {&eecu_diesel_desc};

EDL_DECLARE_PLUGIN("eecu", components);

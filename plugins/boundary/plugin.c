/* The boundary plugin: ambient reservoirs and prescribed mass-flow sources. */
#include "edl/plugin.h"

extern const edl_component_desc edl_ambient_desc, edl_massflow_source_desc;

static const edl_component_desc *const components[] = {&edl_ambient_desc, &edl_massflow_source_desc};

EDL_DECLARE_PLUGIN("boundary", components);

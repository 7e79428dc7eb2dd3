/* The heat plugin: conductance, fixed-temperature reservoir, heat capacity. */
#include "edl/plugin.h"

extern const edl_component_desc edl_heat_conductance_desc, edl_heat_fixed_temperature_desc,
    edl_heat_capacity_desc;

static const edl_component_desc *const components[] = {
    &edl_heat_conductance_desc, &edl_heat_fixed_temperature_desc, &edl_heat_capacity_desc};

EDL_DECLARE_PLUGIN("heat", components);

/* The valve plugin: measured valve, IEC 60534 control valve, butterfly throttle. */
#include "edl/plugin.h"

extern const edl_component_desc edl_valve_measured_desc, edl_valve_iec60534_desc,
    edl_throttle_butterfly_desc;

static const edl_component_desc *const components[] = {
    &edl_valve_measured_desc, &edl_valve_iec60534_desc, &edl_throttle_butterfly_desc};

EDL_DECLARE_PLUGIN("valve", components);

/* The effects plugin: lag and dead time, offset and gain, friction torque. */
#include "effects.h"

static const edl_component_desc *const components[] = {
    &edl_effects_lag_desc, &edl_effects_gain_desc, &edl_effects_friction_desc};

EDL_DECLARE_PLUGIN("effects", components);

/* plugin.c — the WE2011 reference-engine plugin: its component descriptors. */
#include "we2011.h"

static const edl_component_desc *const components[] = {
    &we2011_manifold_desc,     &we2011_cylinder_desc,     &we2011_egr_valve_desc,
    &we2011_turbine_desc,      &we2011_compressor_desc,   &we2011_actuator_vgt_desc,
    &we2011_actuator_egr_desc, &we2011_egr_fraction_desc,
};

EDL_DECLARE_PLUGIN("we2011", components);

/* plugins/mechanics — the plugin entry. */
#include "mechanics.h"

static const edl_component_desc *const mech_components[] = {
    &mech_inertia_desc, &mech_speed_desc, &mech_torque_desc};

EDL_DECLARE_PLUGIN("mechanics", mech_components);

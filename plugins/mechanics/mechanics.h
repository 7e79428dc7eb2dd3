/* plugins/mechanics — shaft components: inertia (with an optional ideal
 * gear), a prescribed-speed source and a torque source. */
#ifndef EDL_PLUGIN_MECHANICS_H
#define EDL_PLUGIN_MECHANICS_H
#include "edl/plugin.h"

#define MECH_PI 3.14159265358979323846
#define MECH_RPM_TO_RAD_S (MECH_PI / 30.0)

extern const edl_component_desc mech_inertia_desc;
extern const edl_component_desc mech_speed_desc;
extern const edl_component_desc mech_torque_desc;
#endif

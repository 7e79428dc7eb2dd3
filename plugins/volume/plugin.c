/* The volume plugin: gas volumes holding mass, energy and composition. */
#include "edl/plugin.h"

extern const edl_component_desc edl_volume_desc, edl_volume_wall_desc, edl_volume_im_desc;

static const edl_component_desc *const components[] = {&edl_volume_desc, &edl_volume_wall_desc,
                                                       &edl_volume_im_desc};

EDL_DECLARE_PLUGIN("volume", components);

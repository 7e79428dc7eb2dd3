/* The pipe plugin: quasi-static and dynamic (gas-inertia) pipes. */
#include "edl/plugin.h"

extern const edl_component_desc edl_pipe_desc, edl_pipe_dynamic_desc;

static const edl_component_desc *const components[] = {&edl_pipe_desc, &edl_pipe_dynamic_desc};

EDL_DECLARE_PLUGIN("pipe", components);

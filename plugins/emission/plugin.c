/* plugins/emission — the plugin entry. */
#include "emission.h"

static const edl_component_desc *const emission_components[] = {
    &emission_regression_desc, &emission_constant_ei_desc};

EDL_DECLARE_PLUGIN("emission", emission_components);

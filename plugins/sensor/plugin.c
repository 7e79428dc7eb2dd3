/* The sensor plugin: lagged pressure and temperature sensors, venturi flow meter. */
#include "edl/plugin.h"

extern const edl_component_desc edl_sensor_pressure_desc, edl_sensor_temperature_desc,
    edl_sensor_venturi_desc;

static const edl_component_desc *const components[] = {
    &edl_sensor_pressure_desc, &edl_sensor_temperature_desc, &edl_sensor_venturi_desc};

EDL_DECLARE_PLUGIN("sensor", components);

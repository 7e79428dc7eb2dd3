/* edl.sensor.temperature — thermocouple at a gas node, first-order lag
 * (sensor_lag.h): dT_meas/dt = (T - T_meas) / tau. */
#include "sensor_lag.h"

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "node whose temperature is measured (no flow drawn)"},
};
static const edl_param_desc params[] = {
    SENSOR_TAU_PARAM,
    {"T_init", "K", EDL_PARAM_REAL, 298.15, 0.0, 5000.0, NULL, 0, "initial reading"},
};
static const edl_state_desc states[] = {
    {"T_meas", "K", 300.0, 0, "lagged temperature reading"},
};
static const edl_signal_desc outputs[] = {
    {"T_meas", "K", "measured temperature", 0},
};

static edl_status derivatives(void *self, const edl_eval *ev) {
    const sensor_lag_t *s = self;
    ev->xdot[0] = (((const edl_gas_state *)ev->ports[0].state)->T - ev->x[0]) / s->tau;
    return EDL_OK;
}

const edl_component_desc edl_sensor_temperature_desc = {
    sizeof(edl_component_desc), "edl.sensor.temperature", "1.0.0",
    "Temperature sensor at a gas node with a first-order lag tau; draws no flow.",
    0, sizeof(sensor_lag_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs), outputs,
    sensor_lag_setup, sensor_lag_initial, sensor_lag_outputs, derivatives, NULL, NULL, NULL};

/* edl.sensor.pressure — pressure transducer at a gas node, first-order lag
 * (sensor_lag.h): dp_meas/dt = (p - p_meas) / tau. */
#include "sensor_lag.h"

static const edl_port_desc ports[] = {
    {"port", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "node whose pressure is measured (no flow drawn)"},
};
static const edl_param_desc params[] = {
    SENSOR_TAU_PARAM,
    {"p_init", "Pa", EDL_PARAM_REAL, 101325.0, 0.0, 1e8, NULL, 0, "initial reading"},
};
static const edl_state_desc states[] = {
    {"p_meas", "Pa", 1e5, 0, "lagged pressure reading"},
};
static const edl_signal_desc outputs[] = {
    {"p_meas", "Pa", "measured pressure", 0},
};

static edl_status derivatives(void *self, const edl_eval *ev) {
    const sensor_lag_t *s = self;
    ev->xdot[0] = (((const edl_gas_state *)ev->ports[0].state)->p - ev->x[0]) / s->tau;
    return EDL_OK;
}

const edl_component_desc edl_sensor_pressure_desc = {
    sizeof(edl_component_desc), "edl.sensor.pressure", "1.0.0",
    "Pressure sensor at a gas node with a first-order lag tau; draws no flow.",
    0, sizeof(sensor_lag_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs), outputs,
    sensor_lag_setup, sensor_lag_initial, sensor_lag_outputs, derivatives, NULL, NULL, NULL};

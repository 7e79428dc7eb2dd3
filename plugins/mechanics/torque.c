/* edl.mech.torque — a torque source acting on a shaft node (a load or a
 * starter).  tau_set > 0 drives the shaft (accelerates it); the flow it
 * writes is the torque acting on the component, flow.tau = -tau_set. */
#include <math.h>
#include "mechanics.h"

enum { P_TAU, NPARAM };
enum { U_TAU_SET };
enum { Y_TAU_APPLIED, Y_P };

typedef struct {
    double tau;
} torque_src;

static const edl_port_desc ports[] = {
    {"flange", EDL_PORT_SHAFT, EDL_ROLE_FLOW, 0, "the shaft the torque acts on"},
};

static const edl_param_desc params[] = {
    {"tau", "N m", EDL_PARAM_REAL, 0.0, -1e7, 1e7, NULL, 0,
     "torque applied to the shaft while the input tau_set is unconnected (NAN); "
     "positive drives the shaft, negative brakes it"},
};

static const edl_signal_desc inputs[] = {
    {"tau_set", "N m", "torque applied to the shaft; NAN (unconnected): the parameter tau", NAN},
};

static const edl_signal_desc outputs_desc[] = {
    {"tau_applied", "N m", "torque applied to the shaft", 0},
    {"P", "W", "power delivered to the shaft, tau w", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    ((torque_src *)self)->tau = rp[P_TAU];
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    const torque_src *s = self;
    double tau = isnan(ev->u[U_TAU_SET]) ? s->tau : ev->u[U_TAU_SET];
    double w = ((const edl_shaft_state *)ev->ports[0].state)->w;
    ((edl_shaft_flow *)ev->ports[0].flow)->tau = -tau;
    ev->y[Y_TAU_APPLIED] = tau;
    ev->y[Y_P] = tau * w;
    return EDL_OK;
}

const edl_component_desc mech_torque_desc = {
    sizeof(edl_component_desc), "edl.mech.torque", "1.0.0",
    "Torque source on a shaft (a load, a brake or a starter), from the input tau_set or the "
    "parameter tau.",
    EDL_FEEDTHROUGH, sizeof(torque_src),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_desc), outputs_desc,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

/* edl.mech.speed — a shaft turning at a prescribed speed (an engine speed
 * source, a dynamometer).  It supplies whatever torque the connected
 * components draw:
 *   tau_load = -flow.tau = sum of the torques drawn at the flange
 *   dE/dt    = tau_load w  (work supplied, for energy checks) */
#include <math.h>
#include "mechanics.h"

enum { P_N, NPARAM };
enum { U_N_SET };
enum { Y_W, Y_TAU_LOAD, Y_P };

typedef struct {
    double n;
} speed_src;

static const edl_port_desc ports[] = {
    {"flange", EDL_PORT_SHAFT, EDL_ROLE_NODE, 0, "the driven shaft, turning at the set speed"},
};

static const edl_param_desc params[] = {
    {"n", "rpm", EDL_PARAM_REAL, 1500.0, -1e6, 1e6, NULL, 0,
     "speed used while the input n_set is unconnected (NAN)"},
};

static const edl_state_desc states[] = {
    {"E", "J", 1e7, EDL_STATE_ACCUMULATOR, "work supplied to the shaft since the start, integral of tau_load w"},
};

static const edl_signal_desc inputs[] = {
    {"n_set", "rpm", "set speed; NAN (unconnected): the parameter n", NAN},
};

static const edl_signal_desc outputs_desc[] = {
    {"w", "rad/s", "shaft speed, n*pi/30", 0},
    {"tau_load", "N m",
     "torque the source supplies (sum drawn by the connected components); computed with the "
     "derivatives (it needs the summed torques)", 0},
    {"P", "W", "power the source supplies, tau_load w; computed with the derivatives", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    ((speed_src *)self)->n = rp[P_N];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    x0[0] = 0.0;
    return EDL_OK;
}

static double speed_w(const speed_src *s, const edl_eval *ev) {
    double n = isnan(ev->u[U_N_SET]) ? s->n : ev->u[U_N_SET];
    return n * MECH_RPM_TO_RAD_S;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    double w = speed_w(self, ev);
    ((edl_shaft_state *)ev->ports[0].state)->w = w;
    ev->y[Y_W] = w;
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    double w = speed_w(self, ev);
    double tau_load = -((const edl_shaft_flow *)ev->ports[0].flow)->tau;
    ev->xdot[0] = tau_load * w;
    ev->y[Y_TAU_LOAD] = tau_load;
    ev->y[Y_P] = tau_load * w;
    return EDL_OK;
}

const edl_component_desc mech_speed_desc = {
    sizeof(edl_component_desc), "edl.mech.speed", "1.0.0",
    "Prescribed shaft speed (from the input n_set or the parameter n): supplies the torque "
    "the connected components draw and integrates the work supplied (state E).",
    EDL_FEEDTHROUGH, sizeof(speed_src),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_desc), outputs_desc,
    setup, initial_state, outputs, derivatives, NULL, NULL, NULL};

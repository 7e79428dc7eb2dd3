/* edl.mech.inertia — a rotating inertia holding the shaft speed, with an
 * optional second flange behind an ideal gear.
 *
 *   w_b = ratio w                              (kinematics of the gear)
 *   (J + J_b ratio^2) dw/dt = tau_a + ratio tau_b
 * tau_a, tau_b: net torques the connected components exert on the flanges
 * (the host's summed flow, = -sum of the torques they draw).  The gear is
 * lossless: tau_a w + tau_b w_b = (tau_a + ratio tau_b) w. */
#include <math.h>
#include "mechanics.h"

enum { P_J, P_RATIO, P_J_B, P_W_INIT, NPARAM };
enum { PORT_A, PORT_B };
enum { Y_N_RPM, Y_P_NET };

typedef struct {
    double J, ratio, J_b, w_init;
} inertia;

static const edl_port_desc ports[] = {
    {"flange", EDL_PORT_SHAFT, EDL_ROLE_NODE, 0,
     "main flange, turning at w (e.g. the turbocharger shaft: turbine and compressor connect here)"},
    {"flange_b", EDL_PORT_SHAFT, EDL_ROLE_NODE, EDL_PORT_OPTIONAL,
     "geared flange, turning at w_b = ratio*w; optional"},
};

static const edl_param_desc params[] = {
    {"J", "kg m2", EDL_PARAM_REAL, 2e-4, 1e-9, 1e4, NULL, 0,
     "moment of inertia of the main shaft (the turbocharger rotor of WE2011: J_t = 2e-4 kg m2)"},
    {"ratio", "-", EDL_PARAM_REAL, 1.0, -1e4, 1e4, NULL, 0,
     "gear ratio w_b/w of flange_b (negative: reversing gear); unused when flange_b is open"},
    {"J_b", "kg m2", EDL_PARAM_REAL, 0.0, 0.0, 1e4, NULL, 0,
     "moment of inertia on the flange_b side, reflected to the main shaft as J_b ratio^2"},
    {"w_init", "rad/s", EDL_PARAM_REAL, 1000.0, 0.0, 1e6, NULL, 0,
     "initial speed of the main shaft"},
};

static const edl_state_desc states[] = {
    {"w", "rad/s", 1000.0, EDL_STATE_POSITIVE, "speed of the main shaft"},
};

static const edl_signal_desc outputs_desc[] = {
    {"n_rpm", "rpm", "speed of the main shaft, w*30/pi", 0},
    {"P_net", "W",
     "net power into the inertia, (tau_a + ratio tau_b) w = d(kinetic energy)/dt; "
     "computed with the derivatives (it needs the summed torques)", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    inertia *s = self;
    s->J = rp[P_J];
    s->ratio = rp[P_RATIO];
    s->J_b = rp[P_J_B];
    s->w_init = rp[P_W_INIT];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    inertia *s = self;
    x0[0] = s->w_init;
    if (s->w_init > 0.0) nominal[0] = s->w_init;
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    inertia *s = self;
    double w = ev->x[0];
    ((edl_shaft_state *)ev->ports[PORT_A].state)->w = w;
    if (ev->ports[PORT_B].connected)
        ((edl_shaft_state *)ev->ports[PORT_B].state)->w = s->ratio * w;
    ev->y[Y_N_RPM] = w / MECH_RPM_TO_RAD_S;
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    inertia *s = self;
    double tau = ((const edl_shaft_flow *)ev->ports[PORT_A].flow)->tau;
    double J_tot = s->J;
    if (ev->ports[PORT_B].connected) {
        tau += s->ratio * ((const edl_shaft_flow *)ev->ports[PORT_B].flow)->tau;
        J_tot += s->J_b * s->ratio * s->ratio;
    }
    ev->xdot[0] = tau / J_tot;
    ev->y[Y_P_NET] = tau * ev->x[0];
    return EDL_OK;
}

const edl_component_desc mech_inertia_desc = {
    sizeof(edl_component_desc), "edl.mech.inertia", "1.0.0",
    "Rotating inertia (e.g. the turbocharger rotor): holds the shaft speed w and integrates "
    "the net torque of the components on its flange(s); an optional second flange turns at "
    "ratio*w through a lossless gear.",
    0, sizeof(inertia),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs_desc), outputs_desc,
    setup, initial_state, outputs, derivatives, NULL, NULL, NULL};

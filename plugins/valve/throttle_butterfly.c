/* edl.throttle.butterfly — electronic butterfly throttle: flap mechanics and
 * the gas flow through the flap.
 *
 * Flap angle phi from the plane normal to the pipe axis (closed at phi_0,
 * fully open at pi/2), states phi and omega = dphi/dt:
 *   J domega/dt = tau_motor - tau_gas - tau_fric - k_spring (phi - phi_rest) + tau_stop
 *   tau_motor = tau_m_max u,                      u in [-1, 1] (motor command)
 *   tau_fric  = tau_c tanh(omega / omega_c) + b_v omega   (Coulomb, smoothed, + viscous)
 *   tau_gas   = c_tq |p_a - p_b| D^3 g(phi_s),   g(phi) = sin(2 phi)
 *   tau_stop  = k_stop (phi_0 - phi) below phi_0, k_stop (pi/2 - phi) above pi/2, else 0
 * g is the simplest shape of the flow-induced torque on a centred disc:
 * zero when closed (uniform load on both halves) and fully open (symmetric
 * flow), largest in between, closing the flap whatever the flow direction;
 * c_tq carries the magnitude (a dimensionless torque coefficient referred
 * to dp D^3).  phi_s = phi clamped to [phi_0, pi/2].
 * Open area (Heywood, Internal Combustion Engine Fundamentals, ch. 7,
 * without the shaft-diameter terms) plus a leakage area:
 *   A(phi) = (pi D^2 / 4) (1 - cos(phi_s) / cos(phi_0)) + A_leak,
 * flow with the compressible orifice law of orifice_law.h through Cd A. */
#include "edl/orifice_law.h"

#define HALF_PI 1.57079632679489661923

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double D, phi_0, Cd, A_leak, PI_lin, J, tau_m_max, k_spring, phi_rest, tau_c, omega_c, b_v,
        c_tq, k_stop, phi_init;
} throttle_t;

static const edl_port_desc ports[] = {
    {"a", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side a (positive flow goes from a to b)"},
    {"b", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side b"},
};

static const edl_param_desc params[] = {
    {"D", "m", EDL_PARAM_REAL, 0.06, 1e-3, 2.0, NULL, 0, "bore (flap) diameter"},
    {"phi_0", "rad", EDL_PARAM_REAL, 0.1, 0.0, 1.0, NULL, 0, "flap angle at which the flap closes the bore"},
    {"Cd", "-", EDL_PARAM_REAL, 0.85, 0.0, 1.0, NULL, 0, "discharge coefficient of the open area"},
    {"A_leak", "m2", EDL_PARAM_REAL, 0.0, 0.0, 1.0, NULL, 0, "leakage area with the flap closed"},
    {"PI_lin", "-", EDL_PARAM_REAL, 0.999, 0.9, 0.999999, NULL, 0, "pressure ratio above which the flow function is linear to 0"},
    {"J", "kg m2", EDL_PARAM_REAL, 2e-5, 1e-9, 10.0, NULL, 0, "moment of inertia of flap, shaft, gears and motor (at the flap)"},
    {"tau_m_max", "N m", EDL_PARAM_REAL, 1.0, 0.0, 1e3, NULL, 0, "motor torque at the flap for u = 1"},
    {"k_spring", "N m/rad", EDL_PARAM_REAL, 0.3, 0.0, 1e3, NULL, 0, "return spring stiffness"},
    {"phi_rest", "rad", EDL_PARAM_REAL, 0.15, 0.0, HALF_PI, NULL, 0, "spring rest angle (limp-home position)"},
    {"tau_c", "N m", EDL_PARAM_REAL, 0.01, 0.0, 100.0, NULL, 0, "Coulomb friction torque"},
    {"omega_c", "rad/s", EDL_PARAM_REAL, 0.1, 1e-6, 100.0, NULL, 0, "speed scale of the smoothed Coulomb friction (tanh)"},
    {"b_v", "N m s/rad", EDL_PARAM_REAL, 1e-3, 0.0, 100.0, NULL, 0, "viscous friction coefficient"},
    {"c_tq", "-", EDL_PARAM_REAL, 0.05, 0.0, 10.0, NULL, 0, "flow-torque coefficient: tau_gas = c_tq |dp| D^3 sin(2 phi)"},
    {"k_stop", "N m/rad", EDL_PARAM_REAL, 100.0, 0.0, 1e6, NULL, 0, "stiffness of the end stops at phi_0 and pi/2"},
    {"phi_init", "rad", EDL_PARAM_REAL, 0.15, 0.0, HALF_PI, NULL, 0, "initial flap angle"},
};

static const edl_state_desc states[] = {
    {"phi", "rad", 1.0, 0, "flap angle from the plane normal to the pipe axis"},
    {"omega", "rad/s", 10.0, 0, "flap angular speed"},
};

static const edl_signal_desc inputs[] = {
    {"u", "-", "motor command, -1 .. 1 (torque tau_m_max u, positive opens)", 0.0},
};

static const edl_signal_desc outputs[] = {
    {"phi", "rad", "flap angle", 0},
    {"W", "kg/s", "mass flow from a to b", 0},
    {"A", "m2", "open area", 0},
    {"tau_gas", "N m", "closing torque of the flow on the flap", 0},
    {"choked", "-", "1 when the flow is choked, else 0", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    throttle_t *t = self;
    (void)sp;
    t->host = host;
    t->ctx = ctx;
    double *dst[] = {&t->D, &t->phi_0, &t->Cd, &t->A_leak, &t->PI_lin, &t->J, &t->tau_m_max,
                     &t->k_spring, &t->phi_rest, &t->tau_c, &t->omega_c, &t->b_v, &t->c_tq,
                     &t->k_stop, &t->phi_init};
    for (unsigned i = 0; i < sizeof dst / sizeof dst[0]; i++) *dst[i] = rp[i];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    throttle_t *t = self;
    (void)nominal;
    x0[0] = t->phi_init;
    x0[1] = 0.0;
    return EDL_OK;
}

static double clamp_phi(const throttle_t *t, double phi) {
    return phi < t->phi_0 ? t->phi_0 : (phi > HALF_PI ? HALF_PI : phi);
}

static double open_area(const throttle_t *t, double phi) {
    static const double pi = 3.14159265358979323846;
    return pi * t->D * t->D / 4.0 * (1.0 - cos(clamp_phi(t, phi)) / cos(t->phi_0)) + t->A_leak;
}

static double gas_torque(const throttle_t *t, const edl_eval *ev) {
    const edl_gas_state *a = ev->ports[0].state, *b = ev->ports[1].state;
    return t->c_tq * fabs(a->p - b->p) * t->D * t->D * t->D * sin(2.0 * clamp_phi(t, ev->x[0]));
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    throttle_t *t = self;
    double A = open_area(t, ev->x[0]);
    int choked;
    double W = orifice_W(ev->ports[0].state, ev->ports[1].state, t->Cd * A, t->PI_lin, &choked);
    restriction_write(&ev->ports[0], &ev->ports[1], W);
    ev->y[0] = ev->x[0];
    ev->y[1] = W;
    ev->y[2] = A;
    ev->y[3] = gas_torque(t, ev);
    ev->y[4] = choked;
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    throttle_t *t = self;
    double phi = ev->x[0], omega = ev->x[1];
    double u = ev->u[0];
    if (isnan(u)) {
        t->host->log(t->ctx, EDL_LOG_ERROR, "input u is NaN");
        return EDL_ERROR;
    }
    u = u < -1.0 ? -1.0 : (u > 1.0 ? 1.0 : u);
    double tau_stop = phi < t->phi_0 ? t->k_stop * (t->phi_0 - phi)
                      : phi > HALF_PI ? t->k_stop * (HALF_PI - phi) : 0.0;
    double tau = t->tau_m_max * u - gas_torque(t, ev) - t->tau_c * tanh(omega / t->omega_c) -
                 t->b_v * omega - t->k_spring * (phi - t->phi_rest) + tau_stop;
    ev->xdot[0] = omega;
    ev->xdot[1] = tau / t->J;
    return EDL_OK;
}

const edl_component_desc edl_throttle_butterfly_desc = {
    sizeof(edl_component_desc), "edl.throttle.butterfly", "1.0.0",
    "Electronic butterfly throttle: flap angle and speed as states (motor, return spring, smoothed "
    "Coulomb + viscous friction, flow torque, end stops); gas flow through the flap's open area "
    "by the compressible orifice law.",
    EDL_FEEDTHROUGH, sizeof(throttle_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, NULL};

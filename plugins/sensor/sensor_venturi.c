/* edl.sensor.venturi — venturi flow meter between two gas nodes; the flow
 * through it follows the incompressible ISO 5167-4 form with the
 * differential pressure dp = p_a - p_b and the upstream density:
 *   W = Cd A2 sqrt(2 rho |dp| / (1 - beta^4)) sign(dp),  beta = d2/d1, A2 = pi d2^2/4
 * linear through 0 below |dp| < dp_lin (finite Jacobian); reading lagged:
 *   dW_meas/dt = (W - W_meas) / tau. */
#include <math.h>
#include "edl/orifice_law.h"

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double K; /* Cd A2 sqrt(2 / (1 - beta^4)) */
    double dp_lin, tau, W_init;
} venturi_t;

static const edl_port_desc ports[] = {
    {"a", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "inlet side a (positive flow goes from a to b)"},
    {"b", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side b"},
};
static const edl_param_desc params[] = {
    {"d1", "m", EDL_PARAM_REAL, 0.05, 1e-4, 10.0, NULL, 0, "pipe (inlet) diameter"},
    {"d2", "m", EDL_PARAM_REAL, 0.025, 1e-4, 10.0, NULL, 0, "throat diameter (< d1)"},
    {"Cd", "-", EDL_PARAM_REAL, 0.985, 0.5, 1.0, NULL, 0, "discharge coefficient (ISO 5167-4: 0.985 rough-welded, 0.995 machined)"},
    {"dp_lin", "Pa", EDL_PARAM_REAL, 10.0, 1e-6, 1e5, NULL, 0, "differential pressure below which the flow law is linear"},
    {"tau", "s", EDL_PARAM_REAL, 0.01, 1e-6, 1e4, NULL, 0, "time constant of the first-order reading lag"},
    {"W_init", "kg/s", EDL_PARAM_REAL, 0.0, -1e3, 1e3, NULL, 0, "initial reading"},
};
static const edl_state_desc states[] = {
    {"W_meas", "kg/s", 0.1, 0, "lagged mass-flow reading"},
};
static const edl_signal_desc outputs[] = {
    {"W_meas", "kg/s", "measured mass flow (lagged)", 0},
    {"W", "kg/s", "mass flow from a to b", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    static const double pi = 3.14159265358979323846;
    venturi_t *v = self;
    (void)sp;
    v->host = host;
    v->ctx = ctx;
    if (!(rp[1] < rp[0])) {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'd2': throat diameter %g m must be below d1 = %g m", rp[1], rp[0]);
        return EDL_ERROR;
    }
    double beta = rp[1] / rp[0];
    v->K = rp[2] * pi * rp[1] * rp[1] / 4.0 * sqrt(2.0 / (1.0 - pow(beta, 4)));
    v->dp_lin = rp[3];
    v->tau = rp[4];
    v->W_init = rp[5];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    venturi_t *v = self;
    x0[0] = v->W_init;
    if (v->W_init != 0.0) nominal[0] = fabs(v->W_init);
    return EDL_OK;
}

static double flow(const venturi_t *v, const edl_eval *ev) {
    const edl_gas_state *a = ev->ports[0].state, *b = ev->ports[1].state;
    double dp = a->p - b->p, adp = fabs(dp);
    double rho = dp >= 0.0 ? a->rho : b->rho;
    if (adp < v->dp_lin) return v->K * sqrt(rho * v->dp_lin) * dp / v->dp_lin;
    return copysign(v->K * sqrt(rho * adp), dp);
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    venturi_t *v = self;
    double W = flow(v, ev);
    restriction_write(&ev->ports[0], &ev->ports[1], W);
    ev->y[0] = ev->x[0];
    ev->y[1] = W;
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    venturi_t *v = self;
    ev->xdot[0] = (flow(v, ev) - ev->x[0]) / v->tau;
    return EDL_OK;
}

/* org.edl.dependencies/1: the reading W_meas is the state alone. */
static const edl_dependency deps[] = {
    {EDL_RESULT_PORT, 0, EDL_BIT(0) | EDL_BIT(1), 0, 0},
    {EDL_RESULT_PORT, 1, EDL_BIT(0) | EDL_BIT(1), 0, 0},
    {EDL_RESULT_OUTPUT, 0, 0, 0, EDL_BIT(0)},
    {EDL_RESULT_OUTPUT, 1, EDL_BIT(0) | EDL_BIT(1), 0, 0},
};
EDL_DECLARE_DEPENDENCIES(get_extension, deps)

const edl_component_desc edl_sensor_venturi_desc = {
    sizeof(edl_component_desc), "edl.sensor.venturi", "1.0.0",
    "Venturi flow meter between two gas nodes: W = Cd A2 sqrt(2 rho dp / (1 - beta^4)) "
    "(incompressible ISO 5167-4 form), bidirectional, linear below dp_lin; lagged reading W_meas.",
    EDL_FEEDTHROUGH, sizeof(venturi_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, get_extension};

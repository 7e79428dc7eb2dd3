/* edl.pipe.dynamic — pipe with the mass flow W as a state: the momentum
 * balance of an incompressible gas plug of length L and area A
 * (d(rho A L v)/dt = A (p_a - p_b - dp_fric), rho A v = W):
 *   dW/dt = (A / L) (p_a - p_b - dp_fric(W)),
 * dp_fric from pipe_law.h with the density of the node the flow comes from;
 * flows and heat transfer as in edl.pipe. */
#include "pipe_law.h"

typedef struct {
    pipe_cfg c;
    double W_init;
} pipe_dyn_t;

static const edl_port_desc ports[] = {PIPE_PORTS};
static const edl_param_desc params[] = {
    PIPE_PARAMS,
    {"W_init", "kg/s", EDL_PARAM_REAL, 0.0, -1e3, 1e3, NULL, 0, "initial mass flow from a to b"},
};
static const edl_state_desc states[] = {
    {"W", "kg/s", 0.1, 0, "mass flow from a to b"},
};
static const edl_signal_desc outputs[] = {
    {"W", "kg/s", "mass flow from a to b", 0},
    PIPE_HEAT_OUTPUTS,
    {"dp_fric", "Pa", "friction pressure drop at the current flow", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    pipe_dyn_t *p = self;
    p->W_init = rp[PIPE_NPARAMS];
    return pipe_cfg_setup(&p->c, host, ctx, rp, sp);
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    pipe_dyn_t *p = self;
    x0[0] = p->W_init;
    if (p->W_init != 0.0) nominal[0] = fabs(p->W_init);
    return EDL_OK;
}

static const edl_gas_state *upstream(const edl_eval *ev) {
    return ev->x[0] >= 0.0 ? ev->ports[0].state : ev->ports[1].state;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    pipe_dyn_t *p = self;
    double W = ev->x[0];
    const edl_gas_state *up = upstream(ev);
    pipe_heat ht;
    pipe_heat_eval(&p->c, up, fabs(W), ev->ports[2].connected ? ev->ports[2].state : NULL, &ht);
    pipe_write_flows(ev, W, ht.Q);
    pipe_write_outputs(ev, W, &ht, ev->y);
    ev->y[6] = pipe_dp_of_W(&p->c, W, up->rho);
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    pipe_dyn_t *p = self;
    const edl_gas_state *a = ev->ports[0].state, *b = ev->ports[1].state;
    double dp_fric = pipe_dp_of_W(&p->c, ev->x[0], upstream(ev)->rho);
    ev->xdot[0] = p->c.A / p->c.L * (a->p - b->p - dp_fric);
    return EDL_OK;
}

const edl_component_desc edl_pipe_dynamic_desc = {
    sizeof(edl_component_desc), "edl.pipe.dynamic", "1.0.0",
    "Pipe with gas inertia: mass flow state from the momentum balance of an incompressible plug, "
    "dW/dt = (A/L)(p_a - p_b - dp_fric(W)); friction and heat transfer as edl.pipe.",
    EDL_FEEDTHROUGH, sizeof(pipe_dyn_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    0, NULL, EDL_COUNT(outputs), outputs,
    setup, initial_state, eval_outputs, derivatives, NULL, NULL, NULL};

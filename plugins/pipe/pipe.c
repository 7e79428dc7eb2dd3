/* edl.pipe — quasi-static pipe: the mass flow that the friction law of
 * pipe_law.h gives for the pressure difference p_a - p_b (upstream density),
 * with optional heat transfer to the wall port. */
#include "pipe_law.h"

typedef struct {
    pipe_cfg c;
} pipe_t;

static const edl_port_desc ports[] = {PIPE_PORTS};
static const edl_param_desc params[] = {PIPE_PARAMS};
static const edl_signal_desc outputs[] = {
    {"W", "kg/s", "mass flow from a to b", 0},
    PIPE_HEAT_OUTPUTS,
    {"dp", "Pa", "pressure difference p_a - p_b", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    return pipe_cfg_setup(&((pipe_t *)self)->c, host, ctx, rp, sp);
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    pipe_t *p = self;
    const edl_gas_state *a = ev->ports[0].state, *b = ev->ports[1].state;
    double dp = a->p - b->p;
    const edl_gas_state *up = dp >= 0.0 ? a : b;
    double W = pipe_W_of_dp(&p->c, dp, up->rho);
    pipe_heat ht;
    pipe_heat_eval(&p->c, up, fabs(W), ev->ports[2].connected ? ev->ports[2].state : NULL, &ht);
    pipe_write_flows(ev, W, ht.Q);
    pipe_write_outputs(ev, W, &ht, ev->y);
    ev->y[6] = dp;
    return EDL_OK;
}

const edl_component_desc edl_pipe_desc = {
    sizeof(edl_component_desc), "edl.pipe", "1.0.0",
    "Quasi-static pipe: mass flow from the inverted friction law dp = f (L/d) rho/2 |v|^n "
    "(Darcy-Weisbach for n = 2), bidirectional, linear below dp_lin; optional wall heat transfer "
    "(constant hA or Dittus-Boelter) with the outlet temperature from the effectiveness 1 - exp(-hA/(W cp)).",
    EDL_FEEDTHROUGH, sizeof(pipe_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    0, NULL, EDL_COUNT(outputs), outputs,
    setup, NULL, eval_outputs, NULL, NULL, NULL, NULL};

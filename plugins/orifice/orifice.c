/* edl.orifice — compressible flow through an effective area Cd A u between
 * two gas nodes (orifice_law.h), both directions, choked below PI_crit. */
#include "edl/orifice_law.h"

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double Cd, A, PI_lin;
} orifice_t;

static const edl_port_desc ports[] = {
    {"a", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side a (positive flow goes from a to b)"},
    {"b", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side b"},
};

static const edl_param_desc params[] = {
    {"Cd", "-", EDL_PARAM_REAL, 1.0, 0.0, 1.0, NULL, 0, "discharge coefficient"},
    {"A", "m2", EDL_PARAM_REAL, 1e-4, 0.0, 10.0, NULL, 0, "geometric area at u = 1"},
    {"PI_lin", "-", EDL_PARAM_REAL, 0.999, 0.9, 0.999999, NULL, 0,
     "pressure ratio above which the flow function is linearised to 0 at PI = 1 (keeps dW/ddp finite at dp = 0)"},
};

static const edl_signal_desc inputs[] = {
    {"u", "-", "relative open area (clamped to [0, 1])", 1.0},
};

static const edl_signal_desc outputs[] = {
    {"W", "kg/s", "mass flow from a to b", 0},
    {"choked", "-", "1 when the flow is choked (PI <= PI_crit), else 0", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    orifice_t *o = self;
    (void)sp;
    o->host = host;
    o->ctx = ctx;
    o->Cd = rp[0];
    o->A = rp[1];
    o->PI_lin = rp[2];
    return EDL_OK;
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    orifice_t *o = self;
    double u = ev->u[0];
    if (isnan(u)) {
        o->host->log(o->ctx, EDL_LOG_ERROR, "input u is NaN");
        return EDL_ERROR;
    }
    u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
    int choked;
    double W = orifice_W(ev->ports[0].state, ev->ports[1].state, o->Cd * o->A * u, o->PI_lin, &choked);
    restriction_write(&ev->ports[0], &ev->ports[1], W);
    ev->y[0] = W;
    ev->y[1] = choked;
    return EDL_OK;
}

static const edl_component_desc orifice_desc = {
    sizeof(edl_component_desc), "edl.orifice", "1.0.0",
    "Compressible isentropic flow through an effective area Cd*A*u between two gas nodes; "
    "bidirectional, choked below the critical pressure ratio, linearised near dp = 0.",
    EDL_FEEDTHROUGH, sizeof(orifice_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs), outputs,
    setup, NULL, eval_outputs, NULL, NULL, NULL, NULL};

static const edl_component_desc *const components[] = {&orifice_desc};
EDL_DECLARE_PLUGIN("orifice", components);

/* edl.valve.measured — a valve described by its measured loss at full
 * opening and a relative open area phi(u).
 * Full opening: the pipe friction law with f L/d lumped into a loss
 * coefficient zeta, upstream density rho, v = W / (rho A):
 *   dp = zeta (rho/2) |v|^n sign(v)   ->   W_full = sign(dp) rho A (2 |dp| / (zeta rho))^(1/n),
 * linear through 0 below |dp| < dp_lin (finite Jacobian at dp = 0).
 * Partial opening scales the area:  W = phi(u) W_full(dp), u clamped to [0, 1],
 *   linear: phi = u;  quadratic: phi = u^2;  table: phi = map(u) clamped to [0, 1].
 * Leakage (as Modelica.Fluid's opening_min): phi_eff = phi_leak + (1 - phi_leak) phi, so a
 * closed valve still passes a small flow: a volume behind it keeps a through-flow, and
 * with it a defined composition and temperature, instead of being a dead end. */
#include <string.h>
#include "edl/orifice_law.h"

typedef enum { CHAR_LINEAR = 0, CHAR_QUADRATIC, CHAR_TABLE } characteristic;

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double zeta, n, A, dp_lin, phi_leak;
    characteristic ch;
    const edl_table *map;
} valve_measured_t;

static const edl_port_desc ports[] = {
    {"a", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side a (positive flow goes from a to b)"},
    {"b", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side b"},
};

static const edl_param_desc params[] = {
    {"zeta", "-", EDL_PARAM_REAL, 1.0, 1e-6, 1e6, NULL, 0, "loss coefficient at full opening (dp = zeta rho/2 |v|^n)"},
    {"n", "-", EDL_PARAM_REAL, 2.0, 1.0, 3.0, NULL, 0, "velocity exponent of the loss law (2: quadratic)"},
    {"d", "m", EDL_PARAM_REAL, 0.05, 1e-4, 10.0, NULL, 0, "reference diameter of the loss coefficient"},
    {"A", "m2", EDL_PARAM_REAL, 0.0, 0.0, 100.0, NULL, 0, "reference flow area (0: pi d^2 / 4)"},
    {"dp_lin", "Pa", EDL_PARAM_REAL, 10.0, 1e-6, 1e5, NULL, 0, "pressure drop below which the flow law is linear"},
    {"characteristic", "-", EDL_PARAM_STRING, 0, 0, 0, "linear", 0,
     "relative open area phi(u): linear (u) | quadratic (u^2) | table (1-D map u -> phi)"},
    {"map", "-", EDL_PARAM_STRING, 0, 0, 0, "", EDL_PARAM_FILE,
     "1-D map file u [-] -> phi [-], used with characteristic 'table'"},
    {"phi_leak", "-", EDL_PARAM_REAL, 0.0, 0.0, 0.1, NULL, 0,
     "relative open area left when closed (leakage): phi_eff = phi_leak + (1 - phi_leak) phi"},
};

static const edl_signal_desc inputs[] = {
    {"u", "-", "valve actuation (0 closed .. 1 fully open)", 1.0},
};

static const edl_signal_desc outputs[] = {
    {"W", "kg/s", "mass flow from a to b", 0},
    {"phi", "-", "relative open area", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    static const double pi = 3.14159265358979323846;
    valve_measured_t *v = self;
    v->host = host;
    v->ctx = ctx;
    v->zeta = rp[0];
    v->n = rp[1];
    v->A = rp[3] > 0.0 ? rp[3] : pi * rp[2] * rp[2] / 4.0;
    v->dp_lin = rp[4];
    v->phi_leak = rp[7];
    const char *c = sp[5];
    if (c && strcmp(c, "linear") == 0) v->ch = CHAR_LINEAR;
    else if (c && strcmp(c, "quadratic") == 0) v->ch = CHAR_QUADRATIC;
    else if (c && strcmp(c, "table") == 0) v->ch = CHAR_TABLE;
    else {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'characteristic': '%s' is not one of linear, quadratic, table",
                  c ? c : "(null)");
        return EDL_ERROR;
    }
    if (v->ch == CHAR_TABLE) {
        size_t len = sp[6] ? strlen(sp[6]) : 0;
        if (len == 0 || sp[6][len - 1] == '/') { /* empty (resolved to the model's directory) */
            host->log(ctx, EDL_LOG_ERROR, "parameter 'map': characteristic 'table' needs a map file");
            return EDL_ERROR;
        }
        v->map = host->table_load(ctx, sp[6]);
        if (!v->map) return EDL_ERROR;
        if (host->table_dims(v->map) != 1) {
            host->log(ctx, EDL_LOG_ERROR, "parameter 'map': '%s' is a 2-D map, a 1-D map u -> phi is needed", sp[6]);
            return EDL_ERROR;
        }
    }
    return EDL_OK;
}

static double W_mag(const valve_measured_t *v, double adp, double rho) {
    return rho * v->A * edl_flow_root(2.0 * adp / (v->zeta * rho), v->n);
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    valve_measured_t *v = self;
    double u = ev->u[0];
    if (isnan(u)) {
        v->host->log(v->ctx, EDL_LOG_ERROR, "input u is NaN");
        return EDL_ERROR;
    }
    u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
    double phi = v->ch == CHAR_LINEAR ? u : v->ch == CHAR_QUADRATIC ? u * u : v->host->table_eval1(v->map, u);
    phi = phi < 0.0 ? 0.0 : (phi > 1.0 ? 1.0 : phi);
    phi = v->phi_leak + (1.0 - v->phi_leak) * phi;
    const edl_gas_state *a = ev->ports[0].state, *b = ev->ports[1].state;
    double dp = a->p - b->p, adp = fabs(dp);
    double rho = dp >= 0.0 ? a->rho : b->rho;
    double W = adp < v->dp_lin ? W_mag(v, v->dp_lin, rho) * dp / v->dp_lin : copysign(W_mag(v, adp, rho), dp);
    W *= phi;
    restriction_write(&ev->ports[0], &ev->ports[1], W);
    ev->y[0] = W;
    ev->y[1] = phi;
    return EDL_OK;
}

const edl_component_desc edl_valve_measured_desc = {
    sizeof(edl_component_desc), "edl.valve.measured", "1.0.0",
    "Valve from a measured full-opening loss coefficient (dp = zeta rho/2 |v|^n) times a relative open "
    "area phi(u): linear, quadratic or a 1-D map; bidirectional, linear below dp_lin.",
    EDL_FEEDTHROUGH, sizeof(valve_measured_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs), outputs,
    setup, NULL, eval_outputs, NULL, NULL, NULL, NULL};

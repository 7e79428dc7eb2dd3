/* edl.valve.iec60534 — control valve sized per IEC 60534-2-1 (ISA-75.01.01)
 * for compressible fluids, ideal gas (Z = 1), no piping geometry factor
 * (F_P = 1):
 *   x = (p_up - p_dn) / p_up,  F_gamma = gamma / 1.4,  gamma = cp/(cp - R) upstream
 *   Y = 1 - x / (3 F_gamma x_T)            for x < F_gamma x_T
 *   x = F_gamma x_T, Y = 2/3               choked, x >= F_gamma x_T
 *   W = N6 Kv_eff Y sqrt(x p_up rho_up)
 * The standard's constant N6 = 3.16 for W in kg/h, Kv in m3/h, p in kPa,
 * rho in kg/m3 (31.6 with p in bar; 2.73 / 27.3 for Cv); in SI units (W in
 * kg/s, p in Pa, Kv still in m3/h) this is N6 = 3.16/3600/sqrt(1000) =
 * 1/36000 exactly (Kv: m3/h of water, 1000 kg/m3, at 1 bar:
 * W = (Kv/3600) sqrt(1000 rho dp / 1e5) ).  Cv [US gal/min]: Kv = 0.865 Cv.
 * Opening characteristic, u clamped to [0, 1]:
 *   linear: Kv_eff = Kv u;  equal_percentage: Kv_eff = Kv R^(u - 1)
 *   (rangeability R; leaks Kv/R at u = 0, as the inherent characteristic does).
 * Regularisation: W ~ sqrt(x) near x = 0; below x_lin W is the straight line
 * through 0 and W(x_lin); the direction follows the sign of p_a - p_b. */
#include <string.h>
#include "edl/orifice_law.h"

#define N6_SI (1.0 / 36000.0)

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double Kv, x_T, R, x_lin;
    int equal_pct;
} valve_iec_t;

static const edl_port_desc ports[] = {
    {"a", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side a (positive flow goes from a to b)"},
    {"b", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "side b"},
};

static const edl_param_desc params[] = {
    {"Kv", "m3/h", EDL_PARAM_REAL, 10.0, 1e-6, 1e6, NULL, 0, "flow coefficient at full opening (water m3/h at 1 bar)"},
    {"Cv", "US gal/min", EDL_PARAM_REAL, 0.0, 0.0, 1e6, NULL, 0, "flow coefficient in US units; > 0 overrides Kv (Kv = 0.865 Cv)"},
    {"x_T", "-", EDL_PARAM_REAL, 0.7, 0.01, 1.0, NULL, 0, "pressure differential ratio factor (choked at x = F_gamma x_T)"},
    {"characteristic", "-", EDL_PARAM_STRING, 0, 0, 0, "linear", 0, "inherent opening characteristic: linear | equal_percentage"},
    {"R", "-", EDL_PARAM_REAL, 50.0, 1.0, 1e4, NULL, 0, "rangeability of the equal_percentage characteristic"},
    {"x_lin", "-", EDL_PARAM_REAL, 1e-3, 1e-9, 0.01, NULL, 0, "pressure differential ratio below which the flow is linear in dp"},
};

static const edl_signal_desc inputs[] = {
    {"u", "-", "valve travel (0 closed .. 1 fully open)", 1.0},
};

static const edl_signal_desc outputs[] = {
    {"W", "kg/s", "mass flow from a to b", 0},
    {"x", "-", "pressure differential ratio (p_up - p_dn)/p_up", 0},
    {"Y", "-", "expansion factor", 0},
    {"choked", "-", "1 when x >= F_gamma x_T, else 0", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *ctx, const double *rp,
                        const char *const *sp) {
    valve_iec_t *v = self;
    v->host = host;
    v->ctx = ctx;
    v->Kv = rp[1] > 0.0 ? 0.865 * rp[1] : rp[0];
    v->x_T = rp[2];
    v->R = rp[4];
    v->x_lin = rp[5];
    const char *c = sp[3];
    if (c && strcmp(c, "linear") == 0) v->equal_pct = 0;
    else if (c && strcmp(c, "equal_percentage") == 0) v->equal_pct = 1;
    else {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'characteristic': '%s' is not one of linear, equal_percentage",
                  c ? c : "(null)");
        return EDL_ERROR;
    }
    return EDL_OK;
}

/* |W| at pressure differential ratio x (no regularisation). */
static double W_of_x(double Kv, double x, double x_ch, const edl_gas_state *up, double *Y, int *choked) {
    *choked = x >= x_ch;
    if (*choked) x = x_ch;
    *Y = *choked ? 2.0 / 3.0 : 1.0 - x / (3.0 * x_ch);
    return N6_SI * Kv * *Y * sqrt(x * up->p * up->rho);
}

static edl_status eval_outputs(void *self, const edl_eval *ev) {
    valve_iec_t *v = self;
    double u = ev->u[0];
    if (isnan(u)) {
        v->host->log(v->ctx, EDL_LOG_ERROR, "input u is NaN");
        return EDL_ERROR;
    }
    u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
    double Kv = v->equal_pct ? v->Kv * pow(v->R, u - 1.0) : v->Kv * u;
    const edl_gas_state *a = ev->ports[0].state, *b = ev->ports[1].state;
    int fwd = a->p >= b->p;
    const edl_gas_state *up = fwd ? a : b, *dn = fwd ? b : a;
    double x = (up->p - dn->p) / up->p;
    double x_ch = up->cp / (up->cp - up->R) / 1.4 * v->x_T;
    double Y, W;
    int choked;
    if (x < v->x_lin) {
        W = W_of_x(Kv, v->x_lin, x_ch, up, &Y, &choked) * x / v->x_lin;
        Y = 1.0 - x / (3.0 * x_ch);
        choked = 0;
    } else W = W_of_x(Kv, x, x_ch, up, &Y, &choked);
    W = fwd ? W : -W;
    restriction_write(&ev->ports[0], &ev->ports[1], W);
    ev->y[0] = W;
    ev->y[1] = x;
    ev->y[2] = Y;
    ev->y[3] = choked;
    return EDL_OK;
}

const edl_component_desc edl_valve_iec60534_desc = {
    sizeof(edl_component_desc), "edl.valve.iec60534", "1.0.0",
    "Control valve per IEC 60534-2-1 / ISA-75.01 for compressible flow: W = N6 Kv Y sqrt(x p1 rho1), "
    "expansion factor Y = 1 - x/(3 F_gamma x_T), choked at x >= F_gamma x_T; linear or equal-percentage trim.",
    EDL_FEEDTHROUGH, sizeof(valve_iec_t),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs), outputs,
    setup, NULL, eval_outputs, NULL, NULL, NULL, NULL};

/* edl.turbine.vgt_map — a variable-geometry turbine from maps at several
 * vane positions, quasi-static (holds no mass; between two volumes).
 *
 * At each vane position u_k there is a pair of 2-D maps over the expansion
 * ratio and the corrected speed:
 *   PI_t   = p_in/p_out,  n_corr = n sqrt(T_ref/T_in)  [rpm], n = w 30/pi
 *   W_corr = map_flow_k(PI_t, n_corr),  W = W_corr (p_in/p_ref) sqrt(T_ref/T_in)
 *   eta_is = map_eta_k(PI_t, n_corr)
 * Between positions both are interpolated linearly in u_vgt (clamped to the
 * outer positions).  Enthalpy (isentropic expansion of the inlet mixture):
 *   s(T_is, p_out) = s(T_in, p_in),  eta_is = (h_in - h_out)/(h_in - h(T_is))
 *   P_gas = W (h_in - h_out),  P_t = eta_m P_gas  (shaft power),
 *   Q_loss = (1 - eta_m) P_gas  (housing heat and friction, leaves the model)
 *   tau = -P_t / max(w, w_min)   (torque the shaft exerts on the turbine)
 *   BSR = R_t w / sqrt(2 (h_in - h(T_is)))  (blade speed ratio)
 * Flows: W >= 0 (in -> out): "in" W, W h_in, W X_in; "out" -W, -W h_out, -W X_in.
 * Reverse flow (W < 0, PI_t < 1 through the maps' extrapolation) takes the
 * gas from "out" with the same enthalpy change backwards, continuous through
 * W = 0.  eta_is is floored at eta_min and capped at 1 where maps extrapolate. */
#include <math.h>
#include <stdio.h>
#include "edl/isentropic.h"

#define PI_ 3.14159265358979323846
#define NPOS 6

/* Parameter indices, descriptor order: positions, flow maps, efficiency
 * maps (NPOS each), then the scalars. */
enum {
    P_U_1 = 0,
    P_MAP_FLOW_1 = P_U_1 + NPOS,
    P_MAP_ETA_1 = P_MAP_FLOW_1 + NPOS,
    P_T_REF = P_MAP_ETA_1 + NPOS, P_P_REF, P_ETA_M, P_R_T, P_ETA_MIN, P_W_MIN, P_U_VGT_FIXED, NPARAM
};
enum { PORT_IN, PORT_OUT, PORT_FLANGE };
enum { U_VGT };
enum { Y_W_T, Y_PI_T, Y_ETA_T, Y_P_T, Y_T_OUT, Y_BSR, Y_Q_LOSS, Y_N_CORR, Y_W_CORR };

typedef struct {
    const edl_host_t *host;
    void *ctx;
    int npos;                               /* positions in use, >= 2 */
    double u[NPOS];                         /* increasing */
    const edl_table *flow[NPOS], *eta[NPOS];
    double T_ref, p_ref, eta_m, R_t, eta_min, w_min, u_vgt_fixed;
} turbine;

static const edl_port_desc ports[] = {
    {"in", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "turbine inlet (exhaust manifold side)"},
    {"out", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "turbine outlet (exhaust system side)"},
    {"flange", EDL_PORT_SHAFT, EDL_ROLE_FLOW, 0, "turbocharger shaft (an edl.mech.inertia)"},
};

#define POS_PARAM(k, def)                                                                    \
    {"u_" #k, "%", EDL_PARAM_REAL, def, -1.0, 100.0, NULL, 0,                               \
     "vane position of map pair " #k " [% open]; negative: pair absent. Positions in use "  \
     "are u_1 < u_2 < ... without gaps (at least u_1, u_2)"}
#define FLOW_PARAM(k, def)                                                                   \
    {"map_flow_" #k, "kg/s", EDL_PARAM_STRING, 0, 0, 0, def, EDL_PARAM_FILE,                  \
     "2-D map of the corrected mass flow W_corr [kg/s] at vane position u_" #k              \
     ", over expansion ratio PI_t = p_in/p_out [-] (rows) and corrected speed n_corr [rpm] " \
     "(columns); ignored when u_" #k " < 0"}
#define ETA_PARAM(k, def)                                                                    \
    {"map_eta_" #k, "-", EDL_PARAM_STRING, 0, 0, 0, def, EDL_PARAM_FILE,                      \
     "2-D map of the isentropic efficiency eta_is [-] at vane position u_" #k               \
     ", over PI_t [-] (rows) and n_corr [rpm] (columns), values in (0, 1]; ignored when u_" \
     #k " < 0"}

static const edl_param_desc params[] = {
    POS_PARAM(1, 0.0), POS_PARAM(2, 100.0), POS_PARAM(3, -1.0),
    POS_PARAM(4, -1.0), POS_PARAM(5, -1.0), POS_PARAM(6, -1.0),
    FLOW_PARAM(1, NULL), FLOW_PARAM(2, NULL), FLOW_PARAM(3, ""),
    FLOW_PARAM(4, ""), FLOW_PARAM(5, ""), FLOW_PARAM(6, ""),
    ETA_PARAM(1, NULL), ETA_PARAM(2, NULL), ETA_PARAM(3, ""),
    ETA_PARAM(4, ""), ETA_PARAM(5, ""), ETA_PARAM(6, ""),
    {"T_ref", "K", EDL_PARAM_REAL, 298.15, 1.0, 3000.0, NULL, 0,
     "reference inlet temperature of the maps' corrected quantities"},
    {"p_ref", "Pa", EDL_PARAM_REAL, 101325.0, 1.0, 1e8, NULL, 0,
     "reference inlet pressure of the maps' corrected mass flow"},
    {"eta_m", "-", EDL_PARAM_REAL, 1.0, 0.0, 1.0, NULL, 0,
     "fraction of the gas power reaching the shaft (housing heat loss and bearing friction "
     "as a constant factor); the rest leaves the model as Q_loss"},
    {"R_t", "m", EDL_PARAM_REAL, 0.04, 1e-4, 10.0, NULL, 0,
     "turbine wheel radius, for the blade speed ratio BSR"},
    {"eta_min", "-", EDL_PARAM_REAL, 0.05, 1e-3, 1.0, NULL, 0,
     "floor of the efficiency where a map extrapolates below it"},
    {"w_min", "rad/s", EDL_PARAM_REAL, 10.0, 1e-9, 1e5, NULL, 0,
     "speed below which the torque is -P_t/w_min (bounded at standstill; energy exact above)"},
    {"u_vgt_fixed", "%", EDL_PARAM_REAL, 100.0, 0.0, 100.0, NULL, 0,
     "vane position used while the input u_vgt is unconnected (NAN)"},
};

static const edl_signal_desc inputs[] = {
    {"u_vgt", "%",
     "vane position [% open], interpolated linearly between the map positions and clamped "
     "to the outer ones; NAN (unconnected): the parameter u_vgt_fixed", NAN},
};

static const edl_signal_desc outputs_desc[] = {
    {"W_t", "kg/s", "mass flow from in to out (negative: reverse flow)", 0},
    {"PI_t", "-", "expansion ratio p_in/p_out", 0},
    {"eta_t", "-", "isentropic efficiency used, (h_in - h_out)/(h_in - h_out,is)", 0},
    {"P_t", "W", "shaft power, eta_m W (h_in - h_out)", 0},
    {"T_out", "K", "temperature of the expanded gas, T(h_out)", 0},
    {"BSR", "-", "blade speed ratio R_t w / sqrt(2 (h_in - h_out,is)), (h_in - h_out,is) "
     "floored at 1 J/kg", 0},
    {"Q_loss", "W", "heat and friction loss, (1 - eta_m) W (h_in - h_out)", 0},
    {"n_corr", "rpm", "corrected speed n sqrt(T_ref/T_in)", 0},
    {"W_corr", "kg/s", "corrected mass flow interpolated from the maps", 0},
};

static edl_status load_map(turbine *s, const char *kind, int k, const char *path,
                           const edl_table **t, edl_table_extent *ext) {
    char name[32];
    snprintf(name, sizeof name, "map_%s_%d", kind, k + 1);
    *t = s->host->table_load(s->ctx, path);
    if (!*t) return EDL_ERROR;
    if (s->host->table_dims(*t) != 2) {
        s->host->log(s->ctx, EDL_LOG_ERROR, "parameter '%s': '%s' is not a 2-D map", name, path);
        return EDL_ERROR;
    }
    s->host->table_extent(*t, ext);
    return EDL_OK;
}

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    turbine *s = self;
    s->host = host;
    s->ctx = host_ctx;
    s->T_ref = rp[P_T_REF];
    s->p_ref = rp[P_P_REF];
    s->eta_m = rp[P_ETA_M];
    s->R_t = rp[P_R_T];
    s->eta_min = rp[P_ETA_MIN];
    s->w_min = rp[P_W_MIN];
    s->u_vgt_fixed = rp[P_U_VGT_FIXED];
    s->npos = 0;
    for (int k = 0; k < NPOS; k++) {
        double u = rp[P_U_1 + k];
        if (u < 0.0) continue;
        if (k != s->npos) {
            host->log(host_ctx, EDL_LOG_ERROR,
                      "parameter 'u_%d': positions in use must be u_1, u_2, ... without gaps "
                      "(u_%d is absent)", k + 1, s->npos + 1);
            return EDL_ERROR;
        }
        if (k > 0 && !(u > s->u[k - 1])) {
            host->log(host_ctx, EDL_LOG_ERROR,
                      "parameter 'u_%d': %g %% is not above u_%d = %g %% (positions must increase)",
                      k + 1, u, k, s->u[k - 1]);
            return EDL_ERROR;
        }
        edl_table_extent ext;
        if (load_map(s, "flow", k, sp[P_MAP_FLOW_1 + k], &s->flow[k], &ext) != EDL_OK ||
            load_map(s, "eta", k, sp[P_MAP_ETA_1 + k], &s->eta[k], &ext) != EDL_OK)
            return EDL_ERROR;
        if (ext.z_min <= 0.0 || ext.z_max > 1.0) {
            host->log(host_ctx, EDL_LOG_ERROR,
                      "parameter 'map_eta_%d': efficiencies must lie in (0, 1], the map holds "
                      "[%g, %g]", k + 1, ext.z_min, ext.z_max);
            return EDL_ERROR;
        }
        s->u[k] = u;
        s->npos++;
    }
    if (s->npos < 2) {
        host->log(host_ctx, EDL_LOG_ERROR,
                  "parameter 'u_2': at least two vane positions are needed (u_1, u_2 >= 0)");
        return EDL_ERROR;
    }
    return EDL_OK;
}

/* Map values at (PI_t, n_corr) interpolated linearly in the vane position. */
static void vane_interp(const turbine *s, double u, double PI_t, double n_corr, double *W_corr,
                        double *eta) {
    int k = 0;
    double f;
    if (u <= s->u[0]) {
        f = 0.0;
    } else if (u >= s->u[s->npos - 1]) {
        k = s->npos - 2;
        f = 1.0;
    } else {
        while (u > s->u[k + 1]) k++;
        f = (u - s->u[k]) / (s->u[k + 1] - s->u[k]);
    }
    const edl_host_t *h = s->host;
    *W_corr = (1.0 - f) * h->table_eval2(s->flow[k], PI_t, n_corr) +
              f * h->table_eval2(s->flow[k + 1], PI_t, n_corr);
    *eta = (1.0 - f) * h->table_eval2(s->eta[k], PI_t, n_corr) +
           f * h->table_eval2(s->eta[k + 1], PI_t, n_corr);
}

static edl_status outputs(void *self, const edl_eval *ev) {
    turbine *s = self;
    const edl_gas_state *a = ev->ports[PORT_IN].state, *b = ev->ports[PORT_OUT].state;
    edl_gas_flow *fa = ev->ports[PORT_IN].flow, *fb = ev->ports[PORT_OUT].flow;
    double w = ((const edl_shaft_state *)ev->ports[PORT_FLANGE].state)->w;
    if (!(a->p > 0.0 && a->T > 0.0 && b->p > 0.0)) return EDL_DISCARD;

    double u = isnan(ev->u[U_VGT]) ? s->u_vgt_fixed : ev->u[U_VGT];
    double theta = sqrt(s->T_ref / a->T);
    double n_corr = w * 30.0 / PI_ * theta;
    double PI_t = a->p / b->p;
    double W_corr, eta;
    vane_interp(s, u, PI_t, n_corr, &W_corr, &eta);
    eta = eta < s->eta_min ? s->eta_min : (eta > 1.0 ? 1.0 : eta);
    double W = W_corr * (a->p / s->p_ref) * theta;

    double T_is;
    edl_gas_props g_is;
    if (isentropic_T(s->host, s->ctx, a->T, a->p, b->p, a->X, &T_is, &g_is) != 0) {
        s->host->log(s->ctx, EDL_LOG_ERROR,
                     "isentropic outlet temperature: no convergence (T_in %g K, PI_t %g)", a->T,
                     PI_t);
        return EDL_ERROR;
    }
    /* enthalpy differences from the medium at the node's temperatures, so the
     * machine is right whatever reference the node's h uses */
    edl_gas_props g_in;
    s->host->gas_props(s->ctx, a->T, a->X, &g_in);
    double dh_is = g_in.h - g_is.h;  /* h_in - h_out,is, > 0 in expansion */
    double dh = -eta * dh_is;      /* h_out - h_in */
    double P_gas = -W * dh;        /* W (h_in - h_out) */
    double P_t = s->eta_m * P_gas;

    if (W >= 0.0) {
        fa->W = W;
        fa->H = W * a->h;
        fb->W = -W;
        fb->H = -W * (a->h + dh);
        for (int i = 0; i < EDL_NSPECIES; i++) {
            fa->WX[i] = W * a->X[i];
            fb->WX[i] = -W * a->X[i];
        }
    } else { /* reverse: the gas comes from "out" */
        fb->W = -W;
        fb->H = -W * b->h;
        fa->W = W;
        fa->H = W * (b->h - dh);
        for (int i = 0; i < EDL_NSPECIES; i++) {
            fb->WX[i] = -W * b->X[i];
            fa->WX[i] = W * b->X[i];
        }
    }
    ((edl_shaft_flow *)ev->ports[PORT_FLANGE].flow)->tau = -P_t / (w > s->w_min ? w : s->w_min);

    ev->y[Y_W_T] = W;
    ev->y[Y_PI_T] = PI_t;
    ev->y[Y_ETA_T] = eta;
    ev->y[Y_P_T] = P_t;
    if (s->host->output_wanted(s->ctx, Y_T_OUT)) /* a T(h) inversion: only when read */
        ev->y[Y_T_OUT] = s->host->gas_T_from_h(s->ctx, g_in.h + dh, a->X, a->T + dh / g_in.cp);
    ev->y[Y_BSR] = s->R_t * w / sqrt(2.0 * (dh_is > 1.0 ? dh_is : 1.0));
    ev->y[Y_Q_LOSS] = P_gas - P_t;
    ev->y[Y_N_CORR] = n_corr;
    ev->y[Y_W_CORR] = W_corr;
    return EDL_OK;
}

static const edl_component_desc turbine_desc = {
    sizeof(edl_component_desc), "edl.turbine.vgt_map", "1.0.0",
    "Variable-geometry turbine from maps of corrected mass flow and isentropic efficiency "
    "over expansion ratio and corrected speed, at 2 to 6 vane positions interpolated "
    "linearly in u_vgt; quasi-static between two volumes, delivers eta_m W (h_in - h_out) "
    "to the shaft.",
    EDL_FEEDTHROUGH, sizeof(turbine),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_desc), outputs_desc,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

static const edl_component_desc *const turbine_components[] = {&turbine_desc};
EDL_DECLARE_PLUGIN("turbine", turbine_components);

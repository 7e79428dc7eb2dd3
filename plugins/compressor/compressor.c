/* edl.compressor.map — a map-based compressor, quasi-static (holds no mass;
 * it sits between two volumes).
 *
 * Maps in corrected quantities (SAE J1826 style), over the corrected speed
 * and the pressure ratio:
 *   n_corr = n sqrt(T_ref/T_in)            [rpm], n = w 30/pi
 *   PI_c   = p_out/p_in
 *   W_corr = map_W(n_corr, PI_c),  W = W_corr (p_in/p_ref) sqrt(T_ref/T_in)
 *   eta_is = map_eta(n_corr, PI_c)
 * Enthalpy (isentropic compression of the inlet mixture, composition fixed):
 *   s(T_is, p_out) = s(T_in, p_in),  h_out = h_in + (h(T_is) - h_in)/eta_is
 *   P_c = W (h_out - h_in),  tau = P_c / max(w, w_min)   (torque drawn from the shaft)
 * Flows: W >= 0 (in -> out): "in" W, W h_in, W X_in; "out" -W, -W h_out, -W X_in;
 * so H_in + H_out + tau w = 0: the shaft power appears in the gas.
 * Reverse flow (W < 0, from the map's extrapolation, e.g. PI_c above the
 * map in surge) takes the gas from "out" and applies the same enthalpy
 * change backwards (h delivered to "in" = h_out,node - dh), continuous
 * through W = 0.  Where a map extrapolates linearly, eta_is is floored at
 * eta_min and capped at 1 (inside the map the values are used as read). */
#include <math.h>
#include "edl/isentropic.h"

#define PI_ 3.14159265358979323846

enum { P_MAP_W, P_MAP_ETA, P_T_REF, P_P_REF, P_ETA_MIN, P_W_MIN, NPARAM };
enum { PORT_IN, PORT_OUT, PORT_FLANGE };
enum { Y_W_C, Y_PI_C, Y_ETA_C, Y_P_C, Y_T_OUT, Y_N_CORR, Y_W_CORR, Y_MAP_STATUS };

/* map_status values */
enum { MAP_INSIDE = 0, MAP_SURGE_SIDE = 1, MAP_CHOKE_SIDE = 2, MAP_SPEED_OUTSIDE = 3 };

typedef struct {
    const edl_host_t *host;
    void *ctx;
    const edl_table *map_W, *map_eta;
    edl_table_extent ext_W;
    double T_ref, p_ref, eta_min, w_min;
} compressor;

static const edl_port_desc ports[] = {
    {"in", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "compressor inlet (air filter side)"},
    {"out", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "compressor outlet (intercooler / intake side)"},
    {"flange", EDL_PORT_SHAFT, EDL_ROLE_FLOW, 0, "turbocharger shaft (an edl.mech.inertia)"},
};

static const edl_param_desc params[] = {
    {"map_W", "kg/s", EDL_PARAM_STRING, 0, 0, 0, NULL, EDL_PARAM_FILE,
     "2-D map of the corrected mass flow W_corr [kg/s] over corrected speed n_corr [rpm] "
     "(rows) and pressure ratio PI_c = p_out/p_in [-] (columns)"},
    {"map_eta", "-", EDL_PARAM_STRING, 0, 0, 0, NULL, EDL_PARAM_FILE,
     "2-D map of the isentropic efficiency eta_is [-] over n_corr [rpm] (rows) and PI_c [-] "
     "(columns); values in (0, 1]"},
    {"T_ref", "K", EDL_PARAM_REAL, 298.15, 1.0, 2000.0, NULL, 0,
     "reference inlet temperature of the maps' corrected quantities"},
    {"p_ref", "Pa", EDL_PARAM_REAL, 101325.0, 1.0, 1e8, NULL, 0,
     "reference inlet pressure of the maps' corrected mass flow"},
    {"eta_min", "-", EDL_PARAM_REAL, 0.05, 1e-3, 1.0, NULL, 0,
     "floor of the efficiency where the map extrapolates below it"},
    {"w_min", "rad/s", EDL_PARAM_REAL, 10.0, 1e-9, 1e5, NULL, 0,
     "speed below which the torque is P_c/w_min (bounded at standstill; energy exact above)"},
};

static const edl_signal_desc outputs_desc[] = {
    {"W_c", "kg/s", "mass flow from in to out (negative: reverse flow)", 0},
    {"PI_c", "-", "pressure ratio p_out/p_in", 0},
    {"eta_c", "-", "isentropic efficiency used (map, floored at eta_min)", 0},
    {"P_c", "W", "power absorbed from the shaft, W (h_out - h_in)", 0},
    {"T_out", "K", "temperature of the compressed gas, T(h_in + (h_is - h_in)/eta_is)", 0},
    {"n_corr", "rpm", "corrected speed n sqrt(T_ref/T_in)", 0},
    {"W_corr", "kg/s", "corrected mass flow read from the map", 0},
    {"map_status", "-",
     "0 inside the map; 1 surge side (PI_c above the map's range or W_corr < 0); "
     "2 choke side (PI_c below the map's range); 3 speed outside the map's range; "
     "values there follow the map's declared extrapolation", 0},
};

static const edl_table *load_map(compressor *s, const char *param, const char *path,
                                 edl_table_extent *ext) {
    const edl_table *t = s->host->table_load(s->ctx, path);
    if (!t) return NULL;
    if (s->host->table_dims(t) != 2) {
        s->host->log(s->ctx, EDL_LOG_ERROR, "parameter '%s': '%s' is not a 2-D map", param,
                     path);
        return NULL;
    }
    s->host->table_extent(t, ext);
    return t;
}

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    compressor *s = self;
    edl_table_extent ext_eta;
    s->host = host;
    s->ctx = host_ctx;
    s->T_ref = rp[P_T_REF];
    s->p_ref = rp[P_P_REF];
    s->eta_min = rp[P_ETA_MIN];
    s->w_min = rp[P_W_MIN];
    s->map_W = load_map(s, "map_W", sp[P_MAP_W], &s->ext_W);
    s->map_eta = load_map(s, "map_eta", sp[P_MAP_ETA], &ext_eta);
    if (!s->map_W || !s->map_eta) return EDL_ERROR;
    if (ext_eta.z_min <= 0.0 || ext_eta.z_max > 1.0) {
        host->log(host_ctx, EDL_LOG_ERROR,
                  "parameter 'map_eta': efficiencies must lie in (0, 1], the map holds [%g, %g]",
                  ext_eta.z_min, ext_eta.z_max);
        return EDL_ERROR;
    }
    return EDL_OK;
}

static int map_status(const compressor *s, double n_corr, double PI_c, double W_corr) {
    if (PI_c > s->ext_W.y_max || W_corr < 0.0) return MAP_SURGE_SIDE;
    if (PI_c < s->ext_W.y_min) return MAP_CHOKE_SIDE;
    if (n_corr < s->ext_W.x_min || n_corr > s->ext_W.x_max) return MAP_SPEED_OUTSIDE;
    return MAP_INSIDE;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    compressor *s = self;
    const edl_gas_state *a = ev->ports[PORT_IN].state, *b = ev->ports[PORT_OUT].state;
    edl_gas_flow *fa = ev->ports[PORT_IN].flow, *fb = ev->ports[PORT_OUT].flow;
    double w = ((const edl_shaft_state *)ev->ports[PORT_FLANGE].state)->w;
    if (!(a->p > 0.0 && a->T > 0.0 && b->p > 0.0)) return EDL_DISCARD;

    double theta = sqrt(s->T_ref / a->T);
    double n_corr = w * 30.0 / PI_ * theta;
    double PI_c = b->p / a->p;
    double W_corr = s->host->table_eval2(s->map_W, n_corr, PI_c);
    double eta = s->host->table_eval2(s->map_eta, n_corr, PI_c);
    eta = eta < s->eta_min ? s->eta_min : (eta > 1.0 ? 1.0 : eta);
    double W = W_corr * (a->p / s->p_ref) * theta;

    double T_is;
    edl_gas_props g_is;
    if (isentropic_T(s->host, s->ctx, a->T, a->p, b->p, a->X, &T_is, &g_is) != 0) {
        s->host->log(s->ctx, EDL_LOG_ERROR,
                     "isentropic outlet temperature: no convergence (T_in %g K, PI_c %g)", a->T,
                     PI_c);
        return EDL_ERROR;
    }
    /* enthalpy differences from the medium at the node's temperatures, so the
     * machine is right whatever reference the node's h uses */
    edl_gas_props g_in;
    s->host->gas_props(s->ctx, a->T, a->X, &g_in);
    double dh = (g_is.h - g_in.h) / eta; /* h_out - h_in */
    double P_c = W * dh;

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
    ((edl_shaft_flow *)ev->ports[PORT_FLANGE].flow)->tau = P_c / (w > s->w_min ? w : s->w_min);

    ev->y[Y_W_C] = W;
    ev->y[Y_PI_C] = PI_c;
    ev->y[Y_ETA_C] = eta;
    ev->y[Y_P_C] = P_c;
    if (s->host->output_wanted(s->ctx, Y_T_OUT)) /* a T(h) inversion: only when read */
        ev->y[Y_T_OUT] = s->host->gas_T_from_h(s->ctx, g_in.h + dh, a->X, a->T + dh / g_in.cp);
    ev->y[Y_N_CORR] = n_corr;
    ev->y[Y_W_CORR] = W_corr;
    ev->y[Y_MAP_STATUS] = map_status(s, n_corr, PI_c, W_corr);
    return EDL_OK;
}

static const edl_component_desc compressor_desc = {
    sizeof(edl_component_desc), "edl.compressor.map", "1.0.0",
    "Turbocharger compressor from maps of corrected mass flow and isentropic efficiency over "
    "corrected speed and pressure ratio; quasi-static between two volumes, draws "
    "P_c = W (h_out - h_in) from the shaft.",
    EDL_FEEDTHROUGH, sizeof(compressor),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL, 0, NULL,
    EDL_COUNT(outputs_desc), outputs_desc,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

static const edl_component_desc *const compressor_components[] = {&compressor_desc};
EDL_DECLARE_PLUGIN("compressor", compressor_components);

/* edl.cylinder.mean_value — the mean-value cylinder block of a four-stroke
 * diesel: charge, fuel, torque (Willans), exhaust composition and enthalpy.
 * Quasi-static between the intake and the exhaust manifold volumes.
 * (Guzzella & Onder, Introduction to Modeling and Control of IC Engine
 * Systems, ch. 2; Wahlstrom & Eriksson 2011 for the flows.)
 *
 *   n_e      [rpm] from the crank shaft when connected, else the input n_e
 *   W_ei   = rho_im lambda_v(p_im, n_e) V_d n_e / 120
 *   W_f    = 1e-6 u_delta n_e n_cyl / 120
 *   burnt fuel W_b = min(W_f, W_ei X_O2,im / o2)   (o2 = kg O2 per kg fuel)
 *   p_mphi = q_HV m_phi / V_d,  m_phi = 120 W_b / n_e = burnt fuel per cycle
 *   p_me   = e(p_mphi, n_e) p_mphi - p_me0f(n_e) - (p_em - p_im)
 *   M_e    = p_me V_d / (4 pi),  P_e = M_e w_e
 * Exhaust species: CH_y + (1 + y/4) O2 -> CO2 + y/2 H2O on W_b; fuel that
 * finds no O2 (lambda < 1) leaves unburnt as HC.  W_eo = W_ei + W_f.
 * Energy, with the medium's absolute enthalpies and the fuel's h_fuel
 * chosen so that its lower heating value is q_HV (combustion.h):
 *   W_ei h_im + W_b h_fuel = (W_ei + W_b) h_exh + P_e + Q_block
 * (unburnt fuel passes at the exhaust's specific enthalpy: trace species
 * carry no energy of their own, its chemical energy is not released).
 * h_exh from T_exh(n_e, u_delta) of a map, Q_block the residual; or, in the
 * energy-balance mode, Q_block = x_heat W_b q_HV and h_exh the residual. */
#include <math.h>
#include <string.h>
#include "combustion.h"

#define PI_ 3.14159265358979323846
#define LAMBDA_CAP 1e6 /* lambda (lambda_inv) reported without fuel (air) */

enum {
    P_V_D, P_N_CYL, P_Q_HV, P_AFS, P_Y_HC, P_MAP_LAMBDA_V, P_MAP_E, P_MAP_P_ME0F,
    P_T_EXH_MODEL, P_MAP_T_EXH, P_X_HEAT, P_N_E_FIXED, NPARAM
};
enum { PORT_INTAKE, PORT_EXHAUST, PORT_CRANK, PORT_BLOCK };
enum { U_U_DELTA, U_N_E };
enum {
    Y_W_EI, Y_W_F, Y_W_EO, Y_M_E, Y_P_E, Y_P_ME, Y_P_MPHI, Y_LAMBDA, Y_LAMBDA_INV, Y_LAMBDA_V,
    Y_T_E, Y_Q_BLOCK, Y_X_CO2_IM, Y_W_UNBURNT, Y_N_E_USED, Y_H_FUEL
};

typedef struct {
    const edl_host_t *host;
    void *ctx;
    double V_d, n_cyl, q_HV, x_heat, n_e_fixed;
    fuel_data fuel;
    const edl_table *lambda_v, *e, *p_me0f, *T_exh; /* T_exh NULL: energy balance */
} cylinder;

static const edl_port_desc ports[] = {
    {"intake", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "draws the charge from the intake manifold"},
    {"exhaust", EDL_PORT_GAS, EDL_ROLE_FLOW, 0, "delivers the exhaust into the exhaust manifold"},
    {"crank", EDL_PORT_SHAFT, EDL_ROLE_FLOW, EDL_PORT_OPTIONAL,
     "crank shaft: the engine speed comes from it and M_e acts on it; open: speed from n_e"},
    {"block", EDL_PORT_HEAT, EDL_ROLE_FLOW, EDL_PORT_OPTIONAL,
     "engine block: receives Q_block; open: the heat leaves the model"},
};

static const edl_param_desc params[] = {
    {"V_d", "m3", EDL_PARAM_REAL, 0.01274, 1e-5, 1.0, NULL, 0, "total displaced volume (all cylinders)"},
    {"n_cyl", "-", EDL_PARAM_REAL, 6.0, 1.0, 64.0, NULL, 0, "number of cylinders"},
    {"q_HV", "J/kg", EDL_PARAM_REAL, 42.9e6, 1e6, 1.5e8, NULL, 0, "lower heating value of the fuel"},
    {"AFs", "-", EDL_PARAM_REAL, 14.57, 1.0, 100.0, NULL, 0,
     "stoichiometric air/fuel ratio; the stoichiometry follows y_HC, AFs only checks it "
     "(setup warns when they differ by more than 2 %)"},
    {"y_HC", "-", EDL_PARAM_REAL, 1.8, 0.0, 4.0, NULL, 0,
     "hydrogen/carbon ratio y of the fuel CH_y (diesel ~1.8)"},
    {"map_lambda_v", "-", EDL_PARAM_STRING, 0, 0, 0, NULL, EDL_PARAM_FILE,
     "2-D map of the volumetric efficiency lambda_v [-] over intake manifold pressure p_im "
     "[Pa] (rows) and engine speed n_e [rpm] (columns); values in [0, 2]"},
    {"map_e", "-", EDL_PARAM_STRING, 0, 0, 0, NULL, EDL_PARAM_FILE,
     "2-D map of the Willans efficiency e [-] over fuel mean effective pressure p_mphi [Pa] "
     "(rows) and n_e [rpm] (columns); values in (0, 1]"},
    {"map_p_me0f", "Pa", EDL_PARAM_STRING, 0, 0, 0, NULL, EDL_PARAM_FILE,
     "1-D map of the friction mean effective pressure p_me0f [Pa] over n_e [rpm]; values >= 0"},
    {"T_exh_model", "-", EDL_PARAM_STRING, 0, 0, 0, "energy_balance", 0,
     "exhaust temperature: 'map' (map_T_exh, Q_block from the energy balance) or "
     "'energy_balance' (Q_block = x_heat W_b q_HV, T_e from the energy balance)"},
    {"map_T_exh", "K", EDL_PARAM_STRING, 0, 0, 0, "", EDL_PARAM_FILE,
     "2-D map of the exhaust temperature T_e [K] over n_e [rpm] (rows) and u_delta "
     "[mg/cycle/cyl] (columns); used when T_exh_model = map"},
    {"x_heat", "-", EDL_PARAM_REAL, 0.3, 0.0, 1.0, NULL, 0,
     "energy_balance mode: fraction of the released fuel heat W_b q_HV going to the block "
     "(wall heat and friction heat)"},
    {"n_e_fixed", "rpm", EDL_PARAM_REAL, 1500.0, 0.0, 1e5, NULL, 0,
     "engine speed while the crank is open and the input n_e is unconnected (NAN)"},
};

static const edl_signal_desc inputs[] = {
    {"u_delta", "mg/cycle/cyl", "injected fuel per cycle and cylinder (negative: 0)", 0.0},
    {"n_e", "rpm", "engine speed when the crank port is open; NAN: the parameter n_e_fixed", NAN},
};

static const edl_signal_desc outputs_desc[] = {
    {"W_ei", "kg/s", "charge mass flow into the cylinders", 0},
    {"W_f", "kg/s", "injected fuel mass flow", 0},
    {"W_eo", "kg/s", "exhaust mass flow out of the cylinders, W_ei + W_f", 0},
    {"M_e", "N m", "brake torque p_me V_d / (4 pi)", 0},
    {"P_e", "W", "brake power M_e w_e", 0},
    {"p_me", "Pa", "brake mean effective pressure", 0},
    {"p_mphi", "Pa", "fuel mean effective pressure q_HV m_phi / V_d (burnt fuel)", 0},
    {"lambda", "-",
     "air-fuel equivalence ratio on oxygen: O2 in the charge / O2 the fuel needs (EGR "
     "counted by its O2); 1e6 without fuel", 0},
    {"lambda_inv", "-", "1/lambda (fuel-air equivalence ratio), 0 without fuel", 0},
    {"lambda_v", "-", "volumetric efficiency from the map", 0},
    {"T_e", "K", "exhaust temperature leaving the cylinders", 0},
    {"Q_block", "W", "heat to the block (wall heat and friction heat)", 0},
    {"x_CO2_im", "-", "CO2 mole fraction of the intake charge (main species)", 0},
    {"W_unburnt", "kg/s", "fuel that found no O2 (lambda < 1), leaving as HC", 0},
    {"n_e_used", "rpm", "engine speed used (crank or n_e input), >= 0", 0},
    {"H_fuel", "W", "enthalpy the fuel brings into the gas path: burnt fuel at h_fuel, unburnt fuel at the "
                    "exhaust enthalpy (the source term of an engine energy balance)", 0},
};

static const edl_table *load_map(cylinder *s, const char *param, const char *path, int dims,
                                 double z_lo, double z_hi, int lo_open) {
    edl_table_extent ext;
    const edl_table *t = s->host->table_load(s->ctx, path);
    if (!t) return NULL;
    if (s->host->table_dims(t) != dims) {
        s->host->log(s->ctx, EDL_LOG_ERROR, "parameter '%s': '%s' is not a %d-D map", param,
                     path, dims);
        return NULL;
    }
    s->host->table_extent(t, &ext);
    if (ext.z_min < z_lo || (lo_open && ext.z_min == z_lo) || ext.z_max > z_hi) {
        s->host->log(s->ctx, EDL_LOG_ERROR,
                     "parameter '%s': values must lie in %s%g, %g], the map holds [%g, %g]",
                     param, lo_open ? "(" : "[", z_lo, z_hi, ext.z_min, ext.z_max);
        return NULL;
    }
    return t;
}

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    cylinder *s = self;
    s->host = host;
    s->ctx = host_ctx;
    s->V_d = rp[P_V_D];
    s->n_cyl = rp[P_N_CYL];
    s->q_HV = rp[P_Q_HV];
    s->x_heat = rp[P_X_HEAT];
    s->n_e_fixed = rp[P_N_E_FIXED];
    fuel_data_init(&s->fuel, rp[P_Y_HC], s->q_HV, host, host_ctx);

    double AFs_y = s->fuel.o2 / comb_air_O2_mass_fraction();
    if (fabs(rp[P_AFS] / AFs_y - 1.0) > 0.02)
        host->log(host_ctx, EDL_LOG_WARNING,
                  "parameter 'AFs': %g differs from %g, the stoichiometric ratio of CH_%g in "
                  "dry air; the stoichiometry follows y_HC",
                  rp[P_AFS], AFs_y, rp[P_Y_HC]);

    s->lambda_v = load_map(s, "map_lambda_v", sp[P_MAP_LAMBDA_V], 2, 0.0, 2.0, 0);
    s->e = load_map(s, "map_e", sp[P_MAP_E], 2, 0.0, 1.0, 1);
    s->p_me0f = load_map(s, "map_p_me0f", sp[P_MAP_P_ME0F], 1, 0.0, 1e8, 0);
    if (!s->lambda_v || !s->e || !s->p_me0f) return EDL_ERROR;
    if (strcmp(sp[P_T_EXH_MODEL], "map") == 0) {
        s->T_exh = load_map(s, "map_T_exh", sp[P_MAP_T_EXH], 2, 0.0, 1e4, 1);
        if (!s->T_exh) return EDL_ERROR;
    } else if (strcmp(sp[P_T_EXH_MODEL], "energy_balance") != 0) {
        host->log(host_ctx, EDL_LOG_ERROR,
                  "parameter 'T_exh_model': '%s' is neither 'map' nor 'energy_balance'",
                  sp[P_T_EXH_MODEL]);
        return EDL_ERROR;
    }
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    cylinder *s = self;
    const edl_host_t *host = s->host;
    const fuel_data *f = &s->fuel;
    const edl_gas_state *im = ev->ports[PORT_INTAKE].state, *em = ev->ports[PORT_EXHAUST].state;
    edl_gas_flow *fi = ev->ports[PORT_INTAKE].flow, *fe = ev->ports[PORT_EXHAUST].flow;
    if (!(im->p > 0.0 && im->T > 0.0 && im->rho > 0.0)) return EDL_DISCARD;

    double n;
    if (ev->ports[PORT_CRANK].connected)
        n = ((const edl_shaft_state *)ev->ports[PORT_CRANK].state)->w * 30.0 / PI_;
    else
        n = isnan(ev->u[U_N_E]) ? s->n_e_fixed : ev->u[U_N_E];
    if (n < 0.0) n = 0.0;
    double u_delta = ev->u[U_U_DELTA] > 0.0 ? ev->u[U_U_DELTA] : 0.0;

    /* Flows per rpm (a: charge, b_f: fuel, b_b: burnt fuel), so that the
     * specific quantities stay defined at n_e = 0. */
    double lv = host->table_eval2(s->lambda_v, im->p, n);
    double a = im->rho * lv * s->V_d / 120.0;
    double b_f = 1e-6 * u_delta * s->n_cyl / 120.0;
    double O2_avail = a * im->X[EDL_SP_O2], O2_need = b_f * f->o2;
    int rich = O2_need > O2_avail;
    double b_b = rich ? O2_avail / f->o2 : b_f;

    double p_mphi = s->q_HV * 120.0 * b_b / s->V_d;
    double p_me = host->table_eval2(s->e, p_mphi, n) * p_mphi - host->table_eval1(s->p_me0f, n) -
                  (em->p - im->p);
    double M_e = p_me * s->V_d / (4.0 * PI_);
    double w = n * PI_ / 30.0;

    /* Exhaust species per rpm. */
    double X_exh[EDL_NSPECIES], WX_r[EDL_NSPECIES], a_out = a + b_f;
    for (int i = 0; i < EDL_NSPECIES; i++) WX_r[i] = a * im->X[i];
    WX_r[EDL_SP_O2] = rich ? 0.0 : WX_r[EDL_SP_O2] - b_b * f->o2;
    WX_r[EDL_SP_CO2] += b_b * f->co2;
    WX_r[EDL_SP_H2O] += b_b * f->h2o;
    WX_r[EDL_SP_HC] += b_f - b_b;
    double inv_out = a_out > 0.0 ? 1.0 / a_out : 0.0; /* one division, not one a species */
    for (int i = 0; i < EDL_NSPECIES; i++) X_exh[i] = a_out > 0.0 ? WX_r[i] * inv_out : im->X[i];

    /* Exhaust enthalpy (per rpm energy balance: a h_im + b_b h_fuel =
     * (a + b_b) h_exh + M_e pi/30 + q_block). */
    double h_exh, T_e = NAN;
    double E_in = a * im->h + b_b * f->h_fuel - M_e * PI_ / 30.0;
    if (s->T_exh) {
        edl_gas_props g;
        T_e = host->table_eval2(s->T_exh, n, u_delta);
        host->gas_props(s->ctx, T_e, X_exh, &g);
        h_exh = g.h;
    } else {
        double q_block = s->x_heat * b_b * s->q_HV;
        h_exh = a + b_b > 0.0 ? (E_in - q_block) / (a + b_b) : im->h;
        if (host->output_wanted(s->ctx, Y_T_E)) { /* a T(h) inversion: only when read */
            T_e = host->gas_T_from_h(s->ctx, h_exh, X_exh, 800.0);
            if (!(T_e > 0.0)) return EDL_DISCARD;
        } else if (!isfinite(h_exh)) return EDL_DISCARD; /* (the exhaust volume's T(u) refuses what it cannot hold) */
    }
    double Q_block = n * (E_in - (a + b_b) * h_exh);

    double W_ei = a * n, W_eo = a_out * n;
    fi->W = W_ei;
    fi->H = W_ei * im->h;
    fe->W = -W_eo;
    fe->H = -W_eo * h_exh;
    for (int i = 0; i < EDL_NSPECIES; i++) {
        fi->WX[i] = W_ei * im->X[i];
        fe->WX[i] = -n * WX_r[i];
    }
    if (ev->ports[PORT_CRANK].connected) ((edl_shaft_flow *)ev->ports[PORT_CRANK].flow)->tau = -M_e;
    if (ev->ports[PORT_BLOCK].connected) ((edl_heat_flow *)ev->ports[PORT_BLOCK].flow)->Q = -Q_block;

    ev->y[Y_W_EI] = W_ei;
    ev->y[Y_W_F] = b_f * n;
    ev->y[Y_W_EO] = W_eo;
    ev->y[Y_M_E] = M_e;
    ev->y[Y_P_E] = M_e * w;
    ev->y[Y_P_ME] = p_me;
    ev->y[Y_P_MPHI] = p_mphi;
    ev->y[Y_LAMBDA] = O2_need > O2_avail / LAMBDA_CAP ? O2_avail / O2_need : LAMBDA_CAP;
    ev->y[Y_LAMBDA_INV] = O2_avail > O2_need / LAMBDA_CAP ? O2_need / O2_avail
                          : (O2_need > 0.0 ? LAMBDA_CAP : 0.0);
    ev->y[Y_LAMBDA_V] = lv;
    if (T_e == T_e) ev->y[Y_T_E] = T_e;
    ev->y[Y_Q_BLOCK] = Q_block;
    ev->y[Y_X_CO2_IM] = comb_mole_fraction(im->X, EDL_SP_CO2);
    ev->y[Y_W_UNBURNT] = (b_f - b_b) * n;
    ev->y[Y_N_E_USED] = n;
    ev->y[Y_H_FUEL] = n * (b_b * f->h_fuel + (b_f - b_b) * h_exh);
    return EDL_OK;
}

/* org.edl.dependencies/1.  The engine speed comes from the crank port or the
 * n_e input; the charge (intake flow, lambda_v, W_ei) reads the intake
 * manifold and the speed only; what the torque enters (the exhaust
 * enthalpy, M_e, the heat to the block) also reads the exhaust manifold's
 * pressure (pumping) and the fuel. */
#define IN_ EDL_BIT(PORT_INTAKE)
#define N_P EDL_BIT(PORT_CRANK)
#define N_U EDL_BIT(U_N_E)
#define GAS_ (IN_ | EDL_BIT(PORT_EXHAUST) | N_P)
#define FUEL_ (N_U | EDL_BIT(U_U_DELTA))
static const edl_dependency deps[] = {
    {EDL_RESULT_PORT, PORT_INTAKE, IN_ | N_P, N_U, 0},
    {EDL_RESULT_PORT, PORT_EXHAUST, GAS_, FUEL_, 0},
    {EDL_RESULT_PORT, PORT_CRANK, GAS_, FUEL_, 0},
    {EDL_RESULT_PORT, PORT_BLOCK, GAS_, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_W_EI, IN_ | N_P, N_U, 0},
    {EDL_RESULT_OUTPUT, Y_W_F, N_P, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_W_EO, IN_ | N_P, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_M_E, GAS_, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_P_E, GAS_, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_P_ME, GAS_, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_P_MPHI, IN_ | N_P, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_LAMBDA, IN_ | N_P, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_LAMBDA_INV, IN_ | N_P, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_LAMBDA_V, IN_ | N_P, N_U, 0},
    {EDL_RESULT_OUTPUT, Y_T_E, GAS_, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_Q_BLOCK, GAS_, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_X_CO2_IM, IN_, 0, 0},
    {EDL_RESULT_OUTPUT, Y_W_UNBURNT, IN_ | N_P, FUEL_, 0},
    {EDL_RESULT_OUTPUT, Y_N_E_USED, N_P, N_U, 0},
    {EDL_RESULT_OUTPUT, Y_H_FUEL, GAS_, FUEL_, 0},
};
EDL_DECLARE_DEPENDENCIES(get_extension, deps)

static const edl_component_desc cylinder_desc = {
    sizeof(edl_component_desc), "edl.cylinder.mean_value", "1.0.0",
    "Mean-value cylinder block of a four-stroke diesel: charge flow from the volumetric "
    "efficiency, fuel flow, Willans torque with friction and pumping, exhaust composition by "
    "complete combustion of CH_y, exhaust temperature from a map or the energy balance, heat "
    "to the block.",
    EDL_FEEDTHROUGH, sizeof(cylinder),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, 0, NULL,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_desc), outputs_desc,
    setup, NULL, outputs, NULL, NULL, NULL, get_extension};

static const edl_component_desc *const cylinder_components[] = {&cylinder_desc};
EDL_DECLARE_PLUGIN("cylinder", cylinder_components);

/*
 * edl.eecu.diesel — engine control unit of a turbocharged EGR diesel: turns
 * a torque demand at a given speed (WHTC/WHSC-type cycles) into the
 * actuator commands of an engine model.  A signal component (no ports).
 *
 * Fuel: feed-forward by inverting the Willans torque law (fuel.c) plus the
 * integral x_I of the torque error, limited by the smoke limiter:
 *     u_ff    = Willans^-1(M_demand; n_e, p_im)
 *     u_raw   = u_ff + x_I,   u_req = clamp(u_raw, 0, u_delta_max)
 *     u_delta = clamp(u_raw, 0, min(u_delta_max, u_smoke(p_im)))
 *     dx_I/dt = K_i g_ff (M_demand - M_e),  g_ff = d u_ff / d M = 4 pi 1e6 / (e q_HV n_cyl)
 * so that K_i [1/s] is the bandwidth of the torque correction when the
 * Willans model has the engine's slope.  No proportional term: M_e comes
 * from the cylinder, whose torque follows u_delta algebraically, so a term in
 * M_e would close an algebraic loop; the outputs depend on M_e through the
 * state x_I only.  Anti-windup by conditional integration: x_I stops when
 * u_raw is at a limit (0 or min(u_delta_max, u_smoke)) and the error drives
 * it further, and at its bounds [x_I_min, x_I_max] (x_I is clamped there in
 * the outputs too); the integrand fades out linearly over the last
 * AW_BAND_FUEL before the limit (AW_BAND_PCT for VGT and EGR), so that xdot
 * stays continuous.  Motoring (input motoring > 0.5 or M_demand <= M_cut,
 * default 0): no fuel, x_I bleeds to 0 with tau_bleed, VGT and EGR at their
 * motoring positions, x_vgt and x_egr_I frozen.
 * Boost: PI with sign so that a boost below its setpoint closes the vanes,
 * which raises the boost in the normal operating region:
 *     e_p = p_im_set - p_im,  u_vgt = clamp(x_vgt - K_p_vgt e_p, u_vgt_min, u_vgt_max)
 *     dx_vgt/dt = -K_i_vgt e_p   (stopped while u_vgt is clamped and e_p drives further)
 * p_im is a volume state, so the proportional term closes no algebraic loop.
 * EGR: the scheduled position (schedules.c); with map_x_egr_set given and
 * the input x_egr connected, plus the integral of the fraction error:
 *     u_egr = clamp(u_egr_sched + x_egr_I, 0, 100),  dx_egr_I/dt = K_i_egr (x_egr_set - x_egr)
 * integral only, because the valve flow, and with it x_egr, follows u_egr
 * algebraically when the valve has no actuator state.
 * Throttle, injection timing and needle duration: schedules.c.
 */
#include <math.h>
#include "eecu.h"

#define LAMBDA_CAP 1e6   /* lambda_est reported without fuel */
#define AW_BAND_FUEL 1.0 /* mg/cycle/cyl: anti-windup fade before a fuel limit */
#define AW_BAND_PCT 1.0  /* %: anti-windup fade before a VGT or EGR limit */

enum { U_M_DEMAND, U_N_E, U_MOTORING, U_P_IM, U_M_E, U_X_EGR, U_P_AMB };
enum {
    Y_U_DELTA, Y_U_VGT, Y_U_EGR, Y_U_THR, Y_PHI_INJ, Y_THETA_NEEDLE, Y_P_IM_SET, Y_M_FF,
    Y_U_DELTA_FF, Y_U_DELTA_SMOKE, Y_W_AIR_EST, Y_LAMBDA_EST, Y_FUEL_LIMIT
};
enum { X_I, X_VGT, X_EGR_I };
enum { LIMIT_NONE = 0, LIMIT_SMOKE = 1, LIMIT_MAX = 2, LIMIT_NO_FUEL = 3 };

#define REAL(sym, unit, def, lo, hi, text) {sym, unit, EDL_PARAM_REAL, def, lo, hi, NULL, 0, text}
#define MAP(sym, unit, text) {sym, unit, EDL_PARAM_STRING, 0, 0, 0, "", EDL_PARAM_FILE, text}
static const edl_param_desc params[] = {
    /* engine model of the ECU (Willans); defaults: the Scania 13 L six-cylinder
     * of Wahlstrom & Eriksson 2011 (data/engines/we2011) */
    REAL("V_d", "m3", 0.01274, 1e-5, 1.0, "total displaced volume (all cylinders)"),
    REAL("n_cyl", "-", 6.0, 1.0, 64.0, "number of cylinders"),
    REAL("q_HV", "J/kg", 42.9e6, 1e6, 1.5e8, "lower heating value of the fuel"),
    REAL("e", "-", 0.43362338676497814, 0.05, 1.0,
         "constant indicated (Willans) efficiency estimate; default eta_igch (1 - r_c^(1 - gamma_c)) "
         "= 0.6894 (1 - 17^-0.35) of the WE2011 13 L engine"),
    REAL("c_fr0", "bar", 0.5981891259721203, -10.0, 10.0,
         "friction mep p_me0f = 1e5 (c_fr0 + c_fr1 (n_e/1000) + c_fr2 (n_e/1000)^2) Pa: constant; "
         "default the WE2011 fit of the Scania 13 L (c_fric3)"),
    REAL("c_fr1", "bar", -0.6768830302567218, -10.0, 10.0,
         "friction mep coefficient of n_e/1000 [rpm/1000] (WE2011 c_fric2)"),
    REAL("c_fr2", "bar", 0.9727227568984633, -10.0, 10.0,
         "friction mep coefficient of (n_e/1000)^2 (WE2011 c_fric1)"),
    REAL("p_me0g0", "Pa", 0.0, -1e6, 1e6,
         "pumping mep estimate p_me0g = p_me0g0 + k_pump (p_im - p_amb): constant part"),
    REAL("k_pump", "-", 0.15, -5.0, 5.0,
         "pumping mep estimate: slope on the boost p_im - p_amb (stands for p_em - p_im, not "
         "measured; a VGT engine runs p_em a little above p_im)"),
    /* fuel loop */
    REAL("K_i", "1/s", 5.0, 0.0, 1000.0,
         "torque integrator: dx_I/dt = K_i g_ff (M_demand - M_e), g_ff = 4 pi 1e6 / (e q_HV n_cyl) "
         "mg/cycle/cyl per N m; K_i is the bandwidth of the correction; 0: feed-forward only"),
    REAL("x_I_min", "mg/cycle/cyl", -50.0, -1000.0, 0.0, "lower bound of the torque integrator x_I"),
    REAL("x_I_max", "mg/cycle/cyl", 50.0, 0.0, 1000.0, "upper bound of the torque integrator x_I"),
    REAL("tau_bleed", "s", 1.0, 1e-3, 1e4, "time constant with which x_I decays to 0 while motoring"),
    REAL("u_delta_max", "mg/cycle/cyl", 250.0, 1.0, 5000.0,
         "largest injected fuel (full-load limit); also the fuel of load fraction 1"),
    REAL("M_cut", "N m", 0.0, -1e5, 1e5,
         "fuel cut (motoring) when M_demand <= M_cut; below 0: a zero torque demand (idle) "
         "gets the fuel of zero brake torque, and only the motoring input cuts the fuel"),
    REAL("lambda_min", "-", 1.2, 0.5, 10.0,
         "smoke limit: smallest air-fuel equivalence ratio W_air_est / (AFs W_f) allowed"),
    REAL("AFs", "-", 14.57, 1.0, 100.0, "stoichiometric air-fuel ratio"),
    REAL("eta_v_est", "-", 0.93, 0.1, 2.0,
         "volumetric efficiency of the speed-density charge estimate W_air_est = rho_im eta_v_est "
         "V_d n_e / 120 (EGR counted as air: choose lambda_min accordingly)"),
    REAL("T_im", "K", 300.6, 150.0, 1000.0, "intake manifold temperature of the charge estimate"),
    REAL("R_a", "J/(kg K)", 287.0, 100.0, 1000.0, "gas constant of the charge, rho_im = p_im / (R_a T_im)"),
    /* boost loop */
    MAP("map_p_im_set", "Pa",
        "optional 2-D map of the boost setpoint p_im_set [Pa] over n_e [rpm] (rows) and requested "
        "fuel u_req [mg/cycle/cyl] (columns); values in [1e4, 1e7] Pa; empty: the analytic schedule "
        "(lambda_set)"),
    REAL("lambda_set", "-", 2.4, 0.5, 10.0,
         "analytic boost setpoint: the p_im whose charge estimate is lambda_set AFs times the "
         "requested fuel, p_im_set = lambda_set AFs R_a T_im 1e-6 u_req n_cyl / (eta_v_est V_d)"),
    REAL("dp_im_set_min", "Pa", 0.0, 0.0, 1e6,
         "analytic boost setpoint: lower bound p_amb + dp_im_set_min"),
    REAL("p_im_set_max", "Pa", 3.0e5, 1e4, 1e7, "analytic boost setpoint: upper bound"),
    REAL("K_p_vgt", "%/Pa", 2e-4, 0.0, 1.0,
         "VGT proportional gain: u_vgt = x_vgt - K_p_vgt (p_im_set - p_im)"),
    REAL("K_i_vgt", "%/(Pa s)", 5e-5, 0.0, 10.0,
         "VGT integral gain: dx_vgt/dt = -K_i_vgt (p_im_set - p_im) (boost low: vanes close)"),
    REAL("u_vgt_min", "%", 20.0, 0.0, 100.0, "most closed VGT command"),
    REAL("u_vgt_max", "%", 100.0, 0.0, 100.0, "most open VGT command"),
    REAL("u_vgt_mot", "%", 100.0, 0.0, 100.0, "VGT command while motoring"),
    REAL("x_vgt_init", "%", 60.0, 0.0, 100.0,
         "initial VGT integrator (the steady-state initialisation replaces it)"),
    /* EGR */
    MAP("map_u_egr", "%",
        "optional 2-D map of the EGR valve position [%] over n_e [rpm] (rows) and requested fuel "
        "u_req [mg/cycle/cyl] (columns); values in [0, 100]; empty: the analytic schedule"),
    REAL("u_egr_pl", "%", 80.0, 0.0, 100.0, "analytic EGR schedule: opening at part load"),
    REAL("l_egr_full", "-", 0.3, 0.0, 1.0,
         "analytic EGR schedule: load fraction u_req / u_delta_max up to which the valve is open u_egr_pl"),
    REAL("l_egr_off", "-", 0.8, 0.0, 2.0,
         "analytic EGR schedule: load fraction from which on the valve is closed (linear between)"),
    REAL("n_egr_lo", "rpm", 500.0, 0.0, 1e5, "analytic EGR schedule: closed at and below this speed"),
    REAL("n_egr_hi", "rpm", 800.0, 0.0, 1e5,
         "analytic EGR schedule: full schedule from this speed on (linear from n_egr_lo)"),
    REAL("dp_egr_off", "Pa", 0.5e5, 1.0, 1e8,
         "air priority: the scheduled EGR position (map or analytic) is scaled by "
         "clamp(1 - (p_im_set - p_im) / dp_egr_off, 0, 1), closing the valve while the boost lags"),
    MAP("map_x_egr_set", "-",
        "optional 2-D map of the EGR fraction setpoint [-] over n_e [rpm] (rows) and u_req "
        "[mg/cycle/cyl] (columns); values in [0, 1]; with the input x_egr connected the valve "
        "position gets the integral of x_egr_set - x_egr added; empty: position schedule only"),
    REAL("K_i_egr", "%/s", 200.0, 0.0, 1e5,
         "EGR fraction integrator: dx_egr_I/dt = K_i_egr (x_egr_set - x_egr)"),
    REAL("u_egr_mot", "%", 0.0, 0.0, 100.0, "EGR valve position while motoring"),
    /* throttle */
    REAL("u_thr_close", "%", 10.0, 0.0, 100.0,
         "throttle closing at zero load with the EGR valve fully open: u_thr = 100 - u_thr_close "
         "(u_egr/100) clamp(1 - l/l_thr, 0, 1)"),
    REAL("l_thr", "-", 0.3, 0.01, 2.0, "load fraction from which on the throttle is fully open"),
    /* injection */
    REAL("phi_inj_0", "deg", 4.0, -30.0, 60.0,
         "start of injection [deg crank angle before TDC] at 1000 rpm and zero load: "
         "phi_inj = phi_inj_0 + dphi_inj_n (n_e/1000 - 1) + dphi_inj_l l"),
    REAL("dphi_inj_n", "deg", 3.0, -30.0, 30.0, "advance of the start of injection per 1000 rpm"),
    REAL("dphi_inj_l", "deg", -2.0, -30.0, 30.0,
         "change of the start of injection at full load (l = 1); negative: retarded"),
    REAL("W_inj", "kg/s", 0.09, 1e-4, 10.0,
         "mean injection rate of one injector: theta_needle = 6 n_e 1e-6 u_delta / W_inj"),
};

static const edl_state_desc states[] = {
    {"x_I", "mg/cycle/cyl", 10.0, 0, "integral of the torque error, added to the feed-forward fuel"},
    {"x_vgt", "%", 50.0, 0,
     "integral part of the VGT command (% open); falls while the boost is below its setpoint"},
    {"x_egr_I", "%", 10.0, 0,
     "integral of the EGR fraction error added to the scheduled valve position; stays at its "
     "initial 0 without map_x_egr_set or x_egr"},
};

static const edl_signal_desc inputs[] = {
    {"M_demand", "N m", "brake torque demand (<= M_cut: motoring)", NAN},
    {"n_e", "rpm", "engine speed", NAN},
    {"motoring", "-", "> 0.5: motoring (no fuel)", 0.0},
    {"p_im", "Pa", "measured boost pressure (intake manifold volume state)", NAN},
    {"M_e", "N m",
     "measured (actual) brake torque, e.g. the cylinder block's M_e; NaN: no torque feedback, "
     "feed-forward only", NAN},
    {"x_egr", "-", "measured EGR fraction of the charge; NaN: not available (no EGR feedback)", NAN},
    {"p_amb", "Pa", "ambient pressure", 101325.0},
};

static const edl_signal_desc outputs_[] = {
    {"u_delta", "mg/cycle/cyl", "injected fuel command", 0},
    {"u_vgt", "%", "VGT position command (0 closed .. 100 open)", 0},
    {"u_egr", "%", "EGR valve position command (0 closed .. 100 open)", 0},
    {"u_thr", "%", "intake throttle command (100 = open)", 0},
    {"phi_inj", "deg", "start of injection, crank angle before TDC (schedule)", 0},
    {"theta_needle", "deg", "needle-open duration of the injection in crank angle", 0},
    {"p_im_set", "Pa", "boost pressure setpoint", 0},
    {"M_ff", "N m",
     "torque the ECU's Willans model predicts for the commanded u_delta (= M_demand while "
     "neither x_I nor a limit acts)", 0},
    {"u_delta_ff", "mg/cycle/cyl", "feed-forward fuel from the torque demand (0 when motoring)", 0},
    {"u_delta_smoke", "mg/cycle/cyl", "smoke-limiter fuel bound at the measured boost", 0},
    {"W_air_est", "kg/s", "charge flow estimate rho_im eta_v_est V_d n_e / 120", 0},
    {"lambda_est", "-", "air-fuel equivalence ratio of the commanded fuel on W_air_est (1e6 without fuel)", 0},
    {"fuel_limit", "-",
     "fuel state: 0 free, 1 smoke limiter, 2 u_delta_max, 3 no fuel (motoring or request <= 0)", 0},
};

/* Everything outputs() and derivatives() share at one evaluation. */
typedef struct {
    int motoring, egr_fb, limit;
    double n, p_im, p_me0f, p_me0g;
    double u_ff, u_raw, u_upper, u_smoke, u_delta, u_req;
    double p_im_set, e_p, u_vgt_raw, u_vgt;
    double x_egr_set, u_egr_raw, u_egr;
} point;

static const edl_table *load_map(eecu *s, const char *param, const char *path, double z_lo,
                                 double z_hi, int *failed) {
    if (!path[0]) return NULL;
    const edl_table *t = s->host->table_load(s->ctx, path);
    edl_table_extent ext;
    if (!t) {
        *failed = 1;
        return NULL;
    }
    s->host->table_extent(t, &ext);
    if (ext.dims != 2) {
        s->host->log(s->ctx, EDL_LOG_ERROR, "parameter '%s': '%s' is not a 2-D map", param, path);
        *failed = 1;
    } else if (ext.z_min < z_lo || ext.z_max > z_hi) {
        s->host->log(s->ctx, EDL_LOG_ERROR,
                     "parameter '%s': values must lie in [%g, %g], the map holds [%g, %g]", param,
                     z_lo, z_hi, ext.z_min, ext.z_max);
        *failed = 1;
    }
    return t;
}

static int refuse_order(eecu *s, int lo, int hi, int strict) {
    const double *P = s->p;
    if (strict ? P[lo] < P[hi] : P[lo] <= P[hi]) return 0;
    s->host->log(s->ctx, EDL_LOG_ERROR, "parameter '%s': %g must be %s '%s' (%g)",
                 params[lo].symbol, P[lo], strict ? "below" : "at most", params[hi].symbol, P[hi]);
    return 1;
}

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx, const double *rp,
                        const char *const *sp) {
    eecu *s = self;
    int failed = 0;
    s->host = host;
    s->ctx = host_ctx;
    for (int i = 0; i < NPARAM; i++) s->p[i] = rp[i];
    failed |= refuse_order(s, P_X_I_MIN, P_X_I_MAX, 0);
    failed |= refuse_order(s, P_U_VGT_MIN, P_U_VGT_MAX, 1);
    failed |= refuse_order(s, P_L_EGR_FULL, P_L_EGR_OFF, 1);
    failed |= refuse_order(s, P_N_EGR_LO, P_N_EGR_HI, 1);
    s->p_im_set = load_map(s, "map_p_im_set", sp[P_MAP_P_IM_SET], 1e4, 1e7, &failed);
    s->u_egr = load_map(s, "map_u_egr", sp[P_MAP_U_EGR], 0.0, 100.0, &failed);
    s->x_egr_set = load_map(s, "map_x_egr_set", sp[P_MAP_X_EGR_SET], 0.0, 1.0, &failed);
    return failed ? EDL_ERROR : EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    eecu *s = self;
    x0[X_I] = 0.0;
    x0[X_VGT] = s->p[P_X_VGT_INIT];
    x0[X_EGR_I] = 0.0;
    return EDL_OK;
}

static int missing(const eecu *s, double u, const char *name) {
    if (!isnan(u)) return 0;
    s->host->log(s->ctx, EDL_LOG_ERROR, "input '%s' is NaN (not connected?)", name);
    return 1;
}

static edl_status eval_point(const eecu *s, const double *x, const double *u, point *pt) {
    const double *P = s->p;
    if (missing(s, u[U_M_DEMAND], "M_demand") || missing(s, u[U_N_E], "n_e") ||
        missing(s, u[U_P_IM], "p_im") || missing(s, u[U_P_AMB], "p_amb"))
        return EDL_ERROR;
    if (!(u[U_P_IM] > 0.0)) return EDL_DISCARD; /* an overshooting step of the volume */
    double M_dem = u[U_M_DEMAND], p_amb = u[U_P_AMB];
    pt->p_im = u[U_P_IM];
    pt->n = u[U_N_E] > 0.0 ? u[U_N_E] : 0.0;
    pt->motoring = u[U_MOTORING] > 0.5 || !(M_dem > P[P_M_CUT]);
    pt->egr_fb = s->x_egr_set && !isnan(u[U_X_EGR]);

    /* fuel */
    pt->p_me0f = eecu_p_me0f(s, pt->n);
    pt->p_me0g = eecu_p_me0g(s, pt->p_im, p_amb);
    pt->u_smoke = eecu_smoke_fuel(s, pt->p_im);
    pt->u_upper = pt->u_smoke < P[P_U_DELTA_MAX] ? pt->u_smoke : P[P_U_DELTA_MAX];
    if (pt->motoring) {
        pt->u_ff = pt->u_raw = pt->u_req = pt->u_delta = 0.0;
        pt->limit = LIMIT_NO_FUEL;
    } else {
        pt->u_ff = eecu_fuel_for_torque(s, M_dem, pt->p_me0f, pt->p_me0g);
        pt->u_raw = pt->u_ff + eecu_clamp(x[X_I], P[P_X_I_MIN], P[P_X_I_MAX]);
        pt->u_req = eecu_clamp(pt->u_raw, 0.0, P[P_U_DELTA_MAX]);
        pt->u_delta = eecu_clamp(pt->u_raw, 0.0, pt->u_upper);
        pt->limit = pt->u_raw <= 0.0 ? LIMIT_NO_FUEL
                  : pt->u_raw < pt->u_upper ? LIMIT_NONE
                  : pt->u_smoke < P[P_U_DELTA_MAX] ? LIMIT_SMOKE : LIMIT_MAX;
    }

    /* boost */
    pt->p_im_set = eecu_p_im_set(s, pt->n, pt->u_req, p_amb);
    pt->e_p = pt->p_im_set - pt->p_im;
    pt->u_vgt_raw = x[X_VGT] - P[P_K_P_VGT] * pt->e_p;
    pt->u_vgt = pt->motoring ? P[P_U_VGT_MOT]
                             : eecu_clamp(pt->u_vgt_raw, P[P_U_VGT_MIN], P[P_U_VGT_MAX]);

    /* EGR */
    pt->x_egr_set = pt->egr_fb ? s->host->table_eval2(s->x_egr_set, pt->n, pt->u_req) : NAN;
    pt->u_egr_raw = pt->motoring ? P[P_U_EGR_MOT]
                  : eecu_u_egr_sched(s, pt->n, pt->u_req, pt->e_p) + (pt->egr_fb ? x[X_EGR_I] : 0.0);
    pt->u_egr = eecu_clamp(pt->u_egr_raw, 0.0, 100.0);
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    const eecu *s = self;
    const double *P = s->p;
    point pt;
    edl_status st = eval_point(s, ev->x, ev->u, &pt);
    if (st != EDL_OK) return st;
    double l = pt.u_req / P[P_U_DELTA_MAX];
    double W_air = eecu_air_flow(s, pt.p_im, pt.n);
    double m_air = eecu_air_flow(s, pt.p_im, 120.0);   /* charge per cycle [kg] */
    double m_phi = 1e-6 * pt.u_delta * P[P_N_CYL];    /* fuel per cycle [kg] */
    double *y = ev->y;
    y[Y_U_DELTA] = pt.u_delta;
    y[Y_U_VGT] = pt.u_vgt;
    y[Y_U_EGR] = pt.u_egr;
    y[Y_U_THR] = eecu_u_thr(s, pt.u_egr, l);
    y[Y_PHI_INJ] = eecu_phi_inj(s, pt.n, l);
    y[Y_THETA_NEEDLE] = eecu_theta_needle(s, pt.n, pt.u_delta);
    y[Y_P_IM_SET] = pt.p_im_set;
    y[Y_M_FF] = eecu_torque_for_fuel(s, pt.u_delta, pt.p_me0f, pt.p_me0g);
    y[Y_U_DELTA_FF] = pt.u_ff;
    y[Y_U_DELTA_SMOKE] = pt.u_smoke;
    y[Y_W_AIR_EST] = W_air;
    y[Y_LAMBDA_EST] = m_phi * P[P_AFS] * LAMBDA_CAP > m_air ? m_air / (P[P_AFS] * m_phi) : LAMBDA_CAP;
    y[Y_FUEL_LIMIT] = pt.limit;
    return EDL_OK;
}

/* Conditional integration (anti-windup): the integrand r, faded out
 * linearly over the last `band` before a limit it drives towards, 0 at and
 * beyond it.  head_hi / head_lo: distance to the upper / lower limit.  The
 * fade keeps xdot continuous in the states: a hard switch on a limit that
 * moves with p_im (smoke, P-term) would make the solver chatter on it. */
static double integrate_within(double r, double head_hi, double head_lo, double band) {
    return r * eecu_clamp((r > 0.0 ? head_hi : head_lo) / band, 0.0, 1.0);
}

static double min2(double a, double b) { return a < b ? a : b; }

static edl_status derivatives(void *self, const edl_eval *ev) {
    const eecu *s = self;
    const double *P = s->p, *x = ev->x, *u = ev->u;
    point pt;
    edl_status st = eval_point(s, x, u, &pt);
    if (st != EDL_OK) return st;
    double *xdot = ev->xdot;
    if (pt.motoring) {
        xdot[X_I] = -x[X_I] / P[P_TAU_BLEED];
        xdot[X_VGT] = xdot[X_EGR_I] = 0.0;
        return EDL_OK;
    }
    double r_I = isnan(u[U_M_E]) ? 0.0 : P[P_K_I] * eecu_fuel_gain(s) * (u[U_M_DEMAND] - u[U_M_E]);
    xdot[X_I] = integrate_within(r_I, min2(pt.u_upper - pt.u_raw, P[P_X_I_MAX] - x[X_I]),
                                 min2(pt.u_raw, x[X_I] - P[P_X_I_MIN]), AW_BAND_FUEL);
    xdot[X_VGT] = integrate_within(-P[P_K_I_VGT] * pt.e_p, P[P_U_VGT_MAX] - pt.u_vgt_raw,
                                   pt.u_vgt_raw - P[P_U_VGT_MIN], AW_BAND_PCT);
    xdot[X_EGR_I] = pt.egr_fb ? integrate_within(P[P_K_I_EGR] * (pt.x_egr_set - u[U_X_EGR]),
                                                 100.0 - pt.u_egr_raw, pt.u_egr_raw, AW_BAND_PCT)
                              : 0.0;
    return EDL_OK;
}

/* org.edl.dependencies/1: outputs() reads the measured torque and the EGR
 * fraction only in derivatives() (the integrators; of x_egr outputs() asks
 * only whether it is NaN), so the commands do not depend on the states
 * behind M_e and x_egr. */
#define OUT_INPUTS_ (EDL_BIT(U_M_DEMAND) | EDL_BIT(U_N_E) | EDL_BIT(U_MOTORING) | EDL_BIT(U_P_IM) | EDL_BIT(U_P_AMB))
#define OUT_DEP_(y) {EDL_RESULT_OUTPUT, y, 0, OUT_INPUTS_, EDL_DEP_ALL}
static const edl_dependency deps[] = {
    OUT_DEP_(Y_U_DELTA), OUT_DEP_(Y_U_VGT), OUT_DEP_(Y_U_EGR), OUT_DEP_(Y_U_THR),
    OUT_DEP_(Y_PHI_INJ), OUT_DEP_(Y_THETA_NEEDLE), OUT_DEP_(Y_P_IM_SET), OUT_DEP_(Y_M_FF),
    OUT_DEP_(Y_U_DELTA_FF), OUT_DEP_(Y_U_DELTA_SMOKE), OUT_DEP_(Y_W_AIR_EST), OUT_DEP_(Y_LAMBDA_EST),
    OUT_DEP_(Y_FUEL_LIMIT),
};
EDL_DECLARE_DEPENDENCIES(get_extension, deps)

const edl_component_desc eecu_diesel_desc = {
    sizeof(edl_component_desc), "edl.eecu.diesel", "1.0.0",
    "Engine control unit of a turbocharged EGR diesel (signal component, no ports): fuel from "
    "the torque demand by inverting a Willans torque model plus an integrator on the measured "
    "torque (no proportional term: the fuel does not depend on M_e algebraically), smoke "
    "limiter on a speed-density air estimate from p_im, anti-windup, motoring; VGT PI on the "
    "boost against a setpoint map or a lambda schedule; EGR position schedule with optional "
    "integral feedback on x_egr; throttle and injection schedules. Defaults: the WE2011 13 L engine.",
    EDL_FEEDTHROUGH, sizeof(eecu),
    0, NULL, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_), outputs_,
    setup, initial_state, outputs, derivatives, NULL, NULL, get_extension};

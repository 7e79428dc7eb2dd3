/* edl.emission.regression — engine-out NOx and soot from linear
 * regressions in the injection and charge signals (Wahlstrom & Eriksson's
 * emission model structure):
 *   y = phi' theta,  phi = [1, s_1, s_1^2, s_1^3, ..., s_6, s_6^2, s_6^3]  (19 terms)
 * with s = (u_delta, phi_inj, theta_needle, x_CO2_im, lambda_inv, n_e) in
 * the inputs' units; y_NOx in ppm, y_soot in mg/m3.  The coefficients are
 * estimated offline (least squares on measured data).  Negative regression
 * values are reported as computed but inject nothing. */
#include "emission.h"

#define NSIG 6
#define NREG (1 + 3 * NSIG)

enum { P_THETA_NOX_0 = 0, P_THETA_SOOT_0 = NREG, NPARAM = 2 * NREG };

typedef struct {
    double theta_NOx[NREG], theta_soot[NREG];
} regression;

static const edl_param_desc params[] = {
    {"theta_NOx_0", "ppm", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: constant term"},
    {"theta_NOx_1", "ppm/(mg/cycle/cyl)", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of u_delta"},
    {"theta_NOx_2", "ppm/(mg/cycle/cyl)^2", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of u_delta^2"},
    {"theta_NOx_3", "ppm/(mg/cycle/cyl)^3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of u_delta^3"},
    {"theta_NOx_4", "ppm/(deg)", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of phi_inj"},
    {"theta_NOx_5", "ppm/(deg)^2", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of phi_inj^2"},
    {"theta_NOx_6", "ppm/(deg)^3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of phi_inj^3"},
    {"theta_NOx_7", "ppm/(deg)", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of theta_needle"},
    {"theta_NOx_8", "ppm/(deg)^2", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of theta_needle^2"},
    {"theta_NOx_9", "ppm/(deg)^3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of theta_needle^3"},
    {"theta_NOx_10", "ppm", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of x_CO2_im"},
    {"theta_NOx_11", "ppm", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of x_CO2_im^2"},
    {"theta_NOx_12", "ppm", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of x_CO2_im^3"},
    {"theta_NOx_13", "ppm", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of lambda_inv"},
    {"theta_NOx_14", "ppm", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of lambda_inv^2"},
    {"theta_NOx_15", "ppm", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of lambda_inv^3"},
    {"theta_NOx_16", "ppm/(rpm)", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of n_e"},
    {"theta_NOx_17", "ppm/(rpm)^2", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of n_e^2"},
    {"theta_NOx_18", "ppm/(rpm)^3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "NOx_ppm regression: coefficient of n_e^3"},
    {"theta_soot_0", "mg/m3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: constant term"},
    {"theta_soot_1", "mg/m3/(mg/cycle/cyl)", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of u_delta"},
    {"theta_soot_2", "mg/m3/(mg/cycle/cyl)^2", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of u_delta^2"},
    {"theta_soot_3", "mg/m3/(mg/cycle/cyl)^3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of u_delta^3"},
    {"theta_soot_4", "mg/m3/(deg)", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of phi_inj"},
    {"theta_soot_5", "mg/m3/(deg)^2", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of phi_inj^2"},
    {"theta_soot_6", "mg/m3/(deg)^3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of phi_inj^3"},
    {"theta_soot_7", "mg/m3/(deg)", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of theta_needle"},
    {"theta_soot_8", "mg/m3/(deg)^2", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of theta_needle^2"},
    {"theta_soot_9", "mg/m3/(deg)^3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of theta_needle^3"},
    {"theta_soot_10", "mg/m3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of x_CO2_im"},
    {"theta_soot_11", "mg/m3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of x_CO2_im^2"},
    {"theta_soot_12", "mg/m3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of x_CO2_im^3"},
    {"theta_soot_13", "mg/m3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of lambda_inv"},
    {"theta_soot_14", "mg/m3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of lambda_inv^2"},
    {"theta_soot_15", "mg/m3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of lambda_inv^3"},
    {"theta_soot_16", "mg/m3/(rpm)", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of n_e"},
    {"theta_soot_17", "mg/m3/(rpm)^2", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of n_e^2"},
    {"theta_soot_18", "mg/m3/(rpm)^3", EDL_PARAM_REAL, 0.0, -1e30, 1e30, NULL, 0,
     "soot_mg_m3 regression: coefficient of n_e^3"},
};

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    regression *s = self;
    for (int k = 0; k < NREG; k++) {
        s->theta_NOx[k] = rp[P_THETA_NOX_0 + k];
        s->theta_soot[k] = rp[P_THETA_SOOT_0 + k];
    }
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    const regression *s = self;
    const edl_gas_state *g = ev->ports[0].state;
    double phi[NREG];
    phi[0] = 1.0;
    for (int i = 0; i < NSIG; i++) { /* inputs EM_U_DELTA .. EM_N_E in regressor order */
        double v = ev->u[EM_U_DELTA + i];
        phi[1 + 3 * i] = v;
        phi[2 + 3 * i] = v * v;
        phi[3 + 3 * i] = v * v * v;
    }
    double NOx = 0.0, soot = 0.0;
    for (int k = 0; k < NREG; k++) {
        NOx += phi[k] * s->theta_NOx[k];
        soot += phi[k] * s->theta_soot[k];
    }
    double W_exh = ev->u[EM_W_EXH] > 0.0 ? ev->u[EM_W_EXH] : 0.0;
    double W_NOx = emission_W_NOx(g, W_exh, NOx > 0.0 ? NOx : 0.0);
    double W_soot = emission_W_soot(g, W_exh, soot > 0.0 ? soot : 0.0);
    emission_inject(ev->ports[0].flow, ev->ports[0].state, W_NOx, W_soot);
    ev->y[EM_Y_NOX_PPM] = NOx;
    ev->y[EM_Y_SOOT_MG_M3] = soot;
    ev->y[EM_Y_W_NOX] = W_NOx;
    ev->y[EM_Y_W_SOOT] = W_soot;
    return EDL_OK;
}

const edl_component_desc emission_regression_desc = {
    sizeof(edl_component_desc), "edl.emission.regression", "1.0.0",
    "Engine-out NOx [ppm] and soot [mg/m3] as linear regressions phi' theta over 1 and the "
    "powers 1..3 of u_delta, phi_inj, theta_needle, x_CO2_im, lambda_inv and n_e (19 "
    "coefficients each, theta_*_0 constant, then 3 per signal in that order); injects the "
    "mass flows into the exhaust node at zero net mass and enthalpy.",
    EDL_FEEDTHROUGH, sizeof(regression),
    EDL_COUNT(emission_ports), emission_ports, EDL_COUNT(params), params, 0, NULL,
    EM_NINPUTS, emission_inputs, EM_NOUTPUTS, emission_outputs,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

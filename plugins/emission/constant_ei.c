/* edl.emission.constant_ei — engine-out NOx and soot from constant emission
 * indices (g per kg of fuel), with the interface of edl.emission.regression
 * so the two swap in a model file.  Fuel flow from the injected amount:
 *   W_f = 1e-6 u_delta n_e n_cyl / 120,  W_NOx = 1e-3 EI_NOx W_f,
 *   W_soot = 1e-3 EI_soot W_f
 * and the concentrations in the exhaust flow W_exh at the node state.
 * phi_inj, theta_needle, x_CO2_im and lambda_inv are accepted for that
 * interface and not used. */
#include "emission.h"

enum { P_EI_NOX, P_EI_SOOT, P_N_CYL, NPARAM };

typedef struct {
    double EI_NOx, EI_soot, n_cyl;
} constant_ei;

static const edl_param_desc params[] = {
    {"EI_NOx", "g/kg", EDL_PARAM_REAL, 30.0, 0.0, 1000.0, NULL, 0,
     "NOx emission index (as NO2), g per kg of fuel"},
    {"EI_soot", "g/kg", EDL_PARAM_REAL, 0.5, 0.0, 1000.0, NULL, 0,
     "soot emission index, g per kg of fuel"},
    {"n_cyl", "-", EDL_PARAM_REAL, 6.0, 1.0, 64.0, NULL, 0,
     "number of cylinders, for the fuel flow from u_delta"},
};

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    constant_ei *s = self;
    s->EI_NOx = rp[P_EI_NOX];
    s->EI_soot = rp[P_EI_SOOT];
    s->n_cyl = rp[P_N_CYL];
    return EDL_OK;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    const constant_ei *s = self;
    const edl_gas_state *g = ev->ports[0].state;
    double u = ev->u[EM_U_DELTA] > 0.0 ? ev->u[EM_U_DELTA] : 0.0;
    double n = ev->u[EM_N_E] > 0.0 ? ev->u[EM_N_E] : 0.0;
    double W_exh = ev->u[EM_W_EXH] > 0.0 ? ev->u[EM_W_EXH] : 0.0;
    double W_f = 1e-6 * u * n * s->n_cyl / 120.0;
    double W_NOx = 1e-3 * s->EI_NOx * W_f, W_soot = 1e-3 * s->EI_soot * W_f;
    emission_inject(ev->ports[0].flow, ev->ports[0].state, W_NOx, W_soot);
    /* inverse of emission_W_NOx / emission_W_soot (per unit concentration) */
    double per_ppm = emission_W_NOx(g, W_exh, 1.0), per_mg = emission_W_soot(g, W_exh, 1.0);
    ev->y[EM_Y_NOX_PPM] = per_ppm > 0.0 ? W_NOx / per_ppm : 0.0;
    ev->y[EM_Y_SOOT_MG_M3] = per_mg > 0.0 ? W_soot / per_mg : 0.0;
    ev->y[EM_Y_W_NOX] = W_NOx;
    ev->y[EM_Y_W_SOOT] = W_soot;
    return EDL_OK;
}

const edl_component_desc emission_constant_ei_desc = {
    sizeof(edl_component_desc), "edl.emission.constant_ei", "1.0.0",
    "Engine-out NOx and soot from constant emission indices [g/kg fuel]; same ports, inputs "
    "and outputs as edl.emission.regression (only u_delta, n_e and W_exh are used).",
    EDL_FEEDTHROUGH, sizeof(constant_ei),
    EDL_COUNT(emission_ports), emission_ports, EDL_COUNT(params), params, 0, NULL,
    EM_NINPUTS, emission_inputs, EM_NOUTPUTS, emission_outputs,
    setup, NULL, outputs, NULL, NULL, NULL, NULL};

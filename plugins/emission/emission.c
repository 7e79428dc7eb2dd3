/* plugins/emission — the shared interface and the trace injection. */
#include "emission.h"

const edl_port_desc emission_ports[1] = {
    {"exhaust", EDL_PORT_GAS, EDL_ROLE_FLOW, 0,
     "exhaust manifold node: receives the NOx and soot mass flows (W = 0, H = 0)"},
};

const edl_signal_desc emission_inputs[EM_NINPUTS] = {
    {"u_delta", "mg/cycle/cyl", "injected fuel per cycle and cylinder", 0.0},
    {"phi_inj", "deg", "injection timing (crank angle)", 0.0},
    {"theta_needle", "deg", "needle opening duration (crank angle)", 0.0},
    {"x_CO2_im", "-", "CO2 mole fraction of the intake charge (cylinder output x_CO2_im)", 0.0},
    {"lambda_inv", "-", "1/lambda, fuel-air equivalence ratio (cylinder output lambda_inv)", 0.0},
    {"n_e", "rpm", "engine speed (cylinder output n_e_used)", 0.0},
    {"W_exh", "kg/s", "exhaust mass flow the concentrations refer to (cylinder output W_eo)",
     0.0},
};

const edl_signal_desc emission_outputs[EM_NOUTPUTS] = {
    {"NOx_ppm", "ppm", "engine-out NOx, ppm by volume of the exhaust, counted as NO2", 0},
    {"soot_mg_m3", "mg/m3", "engine-out soot, mg per m3 of exhaust at the manifold state", 0},
    {"W_NOx", "kg/s", "NOx (as NO2) mass flow injected into the exhaust node", 0},
    {"W_soot", "kg/s", "soot (as C) mass flow injected into the exhaust node", 0},
};

/* x_NOx = 1e-6 ppm; molar flow of exhaust W_exh/M_exh with M_exh = R_u/R. */
double emission_W_NOx(const edl_gas_state *g, double W_exh, double NOx_ppm) {
    return 1e-6 * NOx_ppm * W_exh * EMIS_M_NO2 * g->R / EMIS_R_U;
}

/* volume flow W_exh/rho at the node state; 1 mg/m3 = 1e-6 kg/m3. */
double emission_W_soot(const edl_gas_state *g, double W_exh, double soot_mg_m3) {
    return 1e-6 * soot_mg_m3 * W_exh / g->rho;
}

/* The trace mass is taken from the main species in proportion to the
 * node's composition, so the carrier's (renormalised) composition and with
 * it every property stays exactly as it was. */
void emission_inject(edl_gas_flow *f, const edl_gas_state *g, double W_NOx, double W_soot) {
    double S = 0.0;
    for (int i = 0; i < EDL_NMAIN; i++) S += g->X[i];
    for (int i = 0; i < EDL_NSPECIES; i++) f->WX[i] = 0.0;
    f->W = 0.0;
    f->H = 0.0;
    f->WX[EDL_SP_NOX] = -W_NOx;
    f->WX[EDL_SP_SOOT] = -W_soot;
    for (int i = 0; i < EDL_NMAIN; i++)
        f->WX[i] = S > 0.0 ? (W_NOx + W_soot) * g->X[i] / S : (i == EDL_SP_N2 ? W_NOx + W_soot : 0.0);
}

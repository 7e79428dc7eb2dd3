/* plugins/emission — engine-out NOx and soot models sharing one interface
 * (same ports, inputs and outputs), so that a model file swaps one for the
 * other by naming another plugin id.
 *
 * Trace injection into the exhaust manifold node (FLOW port "exhaust"):
 * NOx counted as NO2 mass, soot as carbon mass.  Their mass is taken from the
 * node's N2, so the written flow has W = 0 and H = 0 (trace species carry no
 * properties of their own): WX[NOx] = -W_NOx, WX[soot] = -W_soot,
 * WX[N2] = W_NOx + W_soot.
 * Concentrations refer to the exhaust at the node's state: NOx in ppm by
 * volume (mole fraction, M_exh = R_u/R), soot in mg per m3 at (p, T). */
#ifndef EDL_PLUGIN_EMISSION_H
#define EDL_PLUGIN_EMISSION_H
#include "edl/plugin.h"

#define EMIS_R_U 8314.46261815324 /* J/(kmol K) */
#define EMIS_M_NO2 46.005         /* kg/kmol, as data/thermo/nasa7.csv */

enum { EM_U_DELTA, EM_PHI_INJ, EM_THETA_NEEDLE, EM_X_CO2_IM, EM_LAMBDA_INV, EM_N_E, EM_W_EXH,
       EM_NINPUTS };
enum { EM_Y_NOX_PPM, EM_Y_SOOT_MG_M3, EM_Y_W_NOX, EM_Y_W_SOOT, EM_NOUTPUTS };

extern const edl_port_desc emission_ports[1];
extern const edl_signal_desc emission_inputs[EM_NINPUTS];
extern const edl_signal_desc emission_outputs[EM_NOUTPUTS];

/* Mass flows from concentrations at the node state of the "exhaust" port. */
double emission_W_NOx(const edl_gas_state *g, double W_exh, double NOx_ppm);
double emission_W_soot(const edl_gas_state *g, double W_exh, double soot_mg_m3);
/* Write the trace injection (W = H = 0) into the port's flow. */
void emission_inject(edl_gas_flow *f, const edl_gas_state *g, double W_NOx, double W_soot);

extern const edl_component_desc emission_regression_desc;
extern const edl_component_desc emission_constant_ei_desc;
#endif

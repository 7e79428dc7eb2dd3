/* edl.coolant.path — the engine block's thermal mass cooled by a liquid
 * coolant flow (lumped block at one temperature, coolant passing through it).
 *   C_block dT_block/dt = Q_in - Q_cool
 *   NTU = UA / (W_cool cp_cool),  eps = 1 - exp(-NTU)   (C_max -> infinity: the
 *   block's temperature is uniform; Incropera, eps-NTU for C_r = 0)
 *   Q_cool = eps W_cool cp_cool (T_block - T_cool_in)
 *   T_cool_out = T_cool_in + eps (T_block - T_cool_in)
 * Q_in: the heat the connected components deliver to the block node (e.g.
 * the cylinder's Q_block), summed by the host. */
#include <math.h>
#include "edl/plugin.h"

enum { P_C_BLOCK, P_UA, P_CP_COOL, P_T_BLOCK_INIT, NPARAM };
enum { PORT_BLOCK };
enum { U_T_COOL_IN, U_W_COOL };
enum { Y_T_COOL_OUT, Y_Q_COOL, Y_Q_IN };

typedef struct {
    double C_block, UA, cp_cool, T_init;
} coolant_path;

static const edl_port_desc ports[] = {
    {"block", EDL_PORT_HEAT, EDL_ROLE_NODE, 0,
     "engine block node at T_block (connect the cylinder's block port here)"},
};

static const edl_param_desc params[] = {
    {"C_block", "J/K", EDL_PARAM_REAL, 2e5, 1.0, 1e9, NULL, 0,
     "heat capacity of the block (and the coolant it holds)"},
    {"UA", "W/K", EDL_PARAM_REAL, 5000.0, 0.0, 1e8, NULL, 0,
     "heat-transfer conductance block to coolant"},
    {"cp_cool", "J/(kg K)", EDL_PARAM_REAL, 3600.0, 100.0, 1e5, NULL, 0,
     "specific heat of the coolant (water/glycol 50 %: ~3600)"},
    {"T_block_init", "K", EDL_PARAM_REAL, 353.15, 200.0, 1000.0, NULL, 0,
     "initial block temperature"},
};

static const edl_state_desc states[] = {
    {"T_block", "K", 360.0, EDL_STATE_POSITIVE, "block temperature"},
};

static const edl_signal_desc inputs[] = {
    {"T_cool_in", "K", "coolant inlet temperature", 353.15},
    {"W_cool", "kg/s", "coolant mass flow (negative: 0)", 2.0},
};

static const edl_signal_desc outputs_desc[] = {
    {"T_cool_out", "K", "coolant outlet temperature", 0},
    {"Q_cool", "W", "heat from the block to the coolant", 0},
    {"Q_in", "W", "heat delivered to the block by the connected components; computed with "
     "the derivatives (it needs the summed flows)", 0},
};

static edl_status setup(void *self, const edl_host_t *host, void *host_ctx,
                        const double *rp, const char *const *sp) {
    coolant_path *s = self;
    s->C_block = rp[P_C_BLOCK];
    s->UA = rp[P_UA];
    s->cp_cool = rp[P_CP_COOL];
    s->T_init = rp[P_T_BLOCK_INIT];
    return EDL_OK;
}

static edl_status initial_state(void *self, double *x0, double *nominal) {
    x0[0] = ((coolant_path *)self)->T_init;
    return EDL_OK;
}

/* eps of the coolant pass; 1 in the limit of no flow (the coolant leaves
 * at the block temperature, carrying nothing). */
static double pass_eps(const coolant_path *s, double W) {
    double C = W * s->cp_cool;
    return C > 0.0 ? -expm1(-s->UA / C) : 1.0;
}

static double W_cool(const edl_eval *ev) {
    return ev->u[U_W_COOL] > 0.0 ? ev->u[U_W_COOL] : 0.0;
}

static edl_status outputs(void *self, const edl_eval *ev) {
    const coolant_path *s = self;
    double T = ev->x[0], T_in = ev->u[U_T_COOL_IN], W = W_cool(ev);
    double eps = pass_eps(s, W);
    ((edl_heat_state *)ev->ports[PORT_BLOCK].state)->T = T;
    ev->y[Y_T_COOL_OUT] = T_in + eps * (T - T_in);
    ev->y[Y_Q_COOL] = eps * W * s->cp_cool * (T - T_in);
    return EDL_OK;
}

static edl_status derivatives(void *self, const edl_eval *ev) {
    const coolant_path *s = self;
    double T = ev->x[0], T_in = ev->u[U_T_COOL_IN], W = W_cool(ev);
    double Q_in = ((const edl_heat_flow *)ev->ports[PORT_BLOCK].flow)->Q;
    double Q_cool = pass_eps(s, W) * W * s->cp_cool * (T - T_in);
    ev->xdot[0] = (Q_in - Q_cool) / s->C_block;
    ev->y[Y_Q_IN] = Q_in;
    return EDL_OK;
}

static const edl_component_desc coolant_desc = {
    sizeof(edl_component_desc), "edl.coolant.path", "1.0.0",
    "Engine block thermal mass with a liquid coolant pass (eps-NTU, uniform block "
    "temperature); holds T_block, takes the heat delivered to its block node, and gives the "
    "coolant outlet temperature for an inlet temperature and flow.",
    EDL_FEEDTHROUGH, sizeof(coolant_path),
    EDL_COUNT(ports), ports, EDL_COUNT(params), params, EDL_COUNT(states), states,
    EDL_COUNT(inputs), inputs, EDL_COUNT(outputs_desc), outputs_desc,
    setup, initial_state, outputs, derivatives, NULL, NULL, NULL};

static const edl_component_desc *const coolant_components[] = {&coolant_desc};
EDL_DECLARE_PLUGIN("coolant", coolant_components);

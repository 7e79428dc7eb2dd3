/* channel — the friction law of one heat-exchanger gas path (see hx.h). */
#include <math.h>
#include <string.h>
#include "edl/orifice_law.h"
#include "hx.h"

int hx_channel_setup(hx_channel *c, const edl_host_t *host, void *ctx, const char *side,
                     const double *rp, const char *const *sp, int i0) {
    const char *law = sp[i0 + CH_FRICTION];
    if (strcmp(law, "power_law") == 0) {
        c->linear = 0;
    } else if (strcmp(law, "linear") == 0) {
        c->linear = 1;
    } else {
        host->log(ctx, EDL_LOG_ERROR,
                  "parameter 'friction_%s': '%s' is neither 'power_law' nor 'linear'", side, law);
        return -1;
    }
    c->f = rp[i0 + CH_F];
    c->n = rp[i0 + CH_N];
    c->A = rp[i0 + CH_A];
    c->k = rp[i0 + CH_K];
    c->dp_lin = rp[i0 + CH_DP_LIN];
    return 0;
}

double hx_channel_flow(const hx_channel *c, double dp, double rho_up) {
    if (c->linear) return dp / c->k;
    if (!(rho_up > 0.0)) return 0.0;
    double adp = fabs(dp);
    double scale = adp > c->dp_lin ? 1.0 : adp / c->dp_lin;
    if (adp < c->dp_lin) adp = c->dp_lin;
    double W = rho_up * c->A * edl_flow_root(2.0 * adp / (c->f * rho_up), c->n) * scale;
    return dp >= 0.0 ? W : -W;
}

void hx_channel_write(const edl_gas_state *up, edl_gas_flow *f_up, edl_gas_flow *f_dn, double W,
                      double q) {
    double aW = fabs(W);
    f_up->W = aW;
    f_up->H = aW * up->h;
    f_dn->W = -aW;
    f_dn->H = -aW * (up->h - q);
    for (int i = 0; i < EDL_NSPECIES; i++) {
        f_up->WX[i] = aW * up->X[i];
        f_dn->WX[i] = -aW * up->X[i];
    }
}

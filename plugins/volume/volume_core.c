/* volume_core.c — the shared mass/energy balance of the volume components. */
#include <math.h>
#include <string.h>
#include "edl/gasmix.h"
#include "volume_core.h"

#define T_MIN 50.0   /* outside [T_MIN, T_MAX] a step has overshot: DISCARD */
#define T_MAX 6000.0

edl_status vol_core_setup(vol_core *c, const edl_host_t *host, void *ctx, const double *rp,
                          const char *const *sp) {
    double X[EDL_NSPECIES];
    c->host = host;
    c->ctx = ctx;
    c->V = rp[0];
    c->T_init = rp[2];
    if (gm_composition(host, ctx, sp[3], rp[4], rp[5], X)) return EDL_ERROR;
    edl_gas_props pr;
    host->gas_props(ctx, rp[2], X, &pr);
    double m = rp[1] * rp[0] / (pr.R * rp[2]);
    for (int i = 0; i < EDL_NSPECIES; i++) {
        c->x0[i] = m * X[i];
        c->nominal[i] = m; /* trace masses start at 0: scale all by the total */
    }
    c->x0[VOL_U] = m * (pr.h - pr.R * rp[2]);
    c->nominal[VOL_U] = m * (pr.cp - pr.R) * rp[2];
    return EDL_OK;
}

edl_status vol_core_thermo(const vol_core *c, const double *x, vol_thermo *th) {
    double m = 0.0;
    for (int i = 0; i < EDL_NSPECIES; i++) m += x[i];
    if (!(m > 0.0) || !isfinite(m) || !isfinite(x[VOL_U])) return EDL_DISCARD;
    double inv_m = 1.0 / m; /* one division, not one a species */
    for (int i = 0; i < EDL_NSPECIES; i++) th->X[i] = x[i] * inv_m;
    double u = x[VOL_U] * inv_m;
    /* T from u = h(T) - R T by the host's medium (ABI 1.2), started near the
     * volume's initial temperature; with the properties there */
    double T = c->host->gas_T_from_u(c->ctx, u, th->X, c->T_init, &th->pr);
    if (!(T > T_MIN && T < T_MAX)) return EDL_DISCARD;
    th->m = m;
    th->T = T;
    th->rho = m / c->V;
    th->p = th->rho * th->pr.R * T;
    return EDL_OK;
}

void vol_core_thermo_of_node(const double *x, const edl_gas_state *s, vol_thermo *th) {
    double m = 0.0;
    for (int i = 0; i < EDL_NSPECIES; i++) m += x[i];
    th->m = m;
    th->T = s->T;
    th->p = s->p;
    th->rho = s->rho;
    memcpy(th->X, s->X, sizeof th->X);
    th->pr.h = s->h;
    th->pr.cp = s->cp;
    th->pr.R = s->R;
}

void vol_core_node(const vol_thermo *th, edl_gas_state *s) {
    s->p = th->p;
    s->T = th->T;
    s->h = th->pr.h;
    s->R = th->pr.R;
    s->cp = th->pr.cp;
    s->rho = th->rho;
    memcpy(s->X, th->X, sizeof s->X);
}

void vol_core_outputs(const vol_thermo *th, double *y) {
    y[0] = th->p;
    y[1] = th->T;
    y[2] = th->m;
    y[3] = th->rho;
    y[4] = th->X[EDL_SP_O2];
    y[5] = th->X[EDL_SP_CO2];
}

void vol_core_balance(const edl_gas_flow *in, double Q, double *xdot) {
    for (int i = 0; i < EDL_NSPECIES; i++) xdot[i] = in->WX[i];
    xdot[VOL_U] = in->H + Q;
}

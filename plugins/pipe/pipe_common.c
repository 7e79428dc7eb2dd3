/* pipe_common.c — parameter reading, heat transfer and flow writing of the
 * pipes (laws in pipe_law.h). */
#include <string.h>
#include "pipe_law.h"
#include "edl/orifice_law.h"

edl_status pipe_cfg_setup(pipe_cfg *c, const edl_host_t *host, void *ctx, const double *rp,
                          const char *const *sp) {
    static const double pi = 3.14159265358979323846;
    c->host = host;
    c->ctx = ctx;
    c->f = rp[0];
    c->n = rp[1];
    c->d = rp[2];
    c->A = rp[3] > 0.0 ? rp[3] : pi * rp[2] * rp[2] / 4.0;
    c->L = rp[4];
    c->dp_lin = rp[5];
    c->hA = rp[7];
    c->C = rp[8];
    c->a = rp[9];
    c->b_heat = rp[10];
    c->b_cool = rp[11];
    const char *hm = sp[6];
    if (hm && strcmp(hm, "none") == 0) c->heat = PIPE_HEAT_NONE;
    else if (hm && strcmp(hm, "constant") == 0) c->heat = PIPE_HEAT_CONSTANT;
    else if (hm && strcmp(hm, "dittus_boelter") == 0) c->heat = PIPE_HEAT_DITTUS_BOELTER;
    else {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'heat_model': '%s' is not one of none, constant, dittus_boelter",
                  hm ? hm : "(null)");
        return EDL_ERROR;
    }
    return EDL_OK;
}

static double mu_sutherland(double T) {
    return 1.716e-5 * pow(T / 273.15, 1.5) * (273.15 + 110.4) / (T + 110.4);
}

static double k_sutherland(double T) {
    return 0.0241 * pow(T / 273.15, 1.5) * (273.15 + 194.0) / (T + 194.0);
}

void pipe_heat_eval(const pipe_cfg *c, const edl_gas_state *in, double W_abs,
                    const edl_heat_state *wall, pipe_heat *out) {
    static const double pi = 3.14159265358979323846;
    int db = wall && c->heat == PIPE_HEAT_DITTUS_BOELTER;
    /* mu (two pows) for Re, read by Dittus-Boelter or as the output Re */
    double mu = db || c->host->output_wanted(c->ctx, PIPE_Y_RE) ? mu_sutherland(in->T) : NAN;
    out->Re = W_abs * c->d / (c->A * mu);
    out->Nu = 0.0;
    out->hA = 0.0;
    out->Q = 0.0;
    out->T_out = in->T;
    if (!wall || c->heat == PIPE_HEAT_NONE) return;
    if (c->heat == PIPE_HEAT_CONSTANT) out->hA = c->hA;
    else {
        double k = k_sutherland(in->T), Pr = mu * in->cp / k;
        double b = wall->T > in->T ? c->b_heat : c->b_cool;
        out->Nu = c->C * pow(out->Re, c->a) * pow(Pr, b);
        out->hA = out->Nu * k / c->d * pi * c->d * c->L;
    }
    double Wcp = W_abs * in->cp;
    if (Wcp > 0.0 && out->hA > 0.0) {
        out->Q = -expm1(-out->hA / Wcp) * Wcp * (wall->T - in->T);
        out->T_out = in->T + out->Q / Wcp;
    }
}

void pipe_write_flows(const edl_eval *ev, double m, double Q) {
    restriction_write(&ev->ports[0], &ev->ports[1], m);
    /* the heat Q leaves with the gas at the downstream end */
    edl_gas_flow *dn = m >= 0.0 ? ev->ports[1].flow : ev->ports[0].flow;
    dn->H -= Q;
}

void pipe_write_outputs(const edl_eval *ev, double W, const pipe_heat *ht, double *y) {
    if (ev->ports[2].connected) ((edl_heat_flow *)ev->ports[2].flow)->Q = ht->Q;
    y[0] = W;
    if (!isnan(ht->Re)) y[1] = ht->Re; /* not computed when not wanted */
    y[2] = ht->Nu;
    y[3] = ht->hA;
    y[4] = ht->Q;
    y[5] = ht->T_out;
}

/* Unit test of plugins/heat_exchanger: edl.hx.eps_map (gas/gas) and
 * edl.hx.eps_map.coolant (gas/liquid) through the harness.  Checks: the
 * channel friction laws (power law inverted by hand, its linear
 * regularisation, the linear law, reverse flow); eps = 0 (no heat) and
 * eps = 1 (the side of smaller capacity flow leaves at the other side's
 * inlet temperature, both ways round); Q = eps Q_max against enthalpies
 * computed here; energy and mass balance of the written flows; the eps map
 * at a grid point and a cell centre; refusal of a bad friction law. */
#include "check.h"
#include "edl/harness.h"
#include "edl/registry.h"

static edl_log tlog = {edl_log_stderr, NULL, 0};

typedef struct {
    edl_harness *h;
    edl_gas_state *s[4];
    edl_gas_flow *f[4];
} rig;
enum { HI, HO, CI, CO };

static double Y(const rig *r, const char *s) {
    int i = edl_harness_output(r->h, s);
    CHECK(i >= 0, "output %s", s);
    return i >= 0 ? edl_harness_y(r->h)[i] : NAN;
}

static void rig_ports(rig *r, int n) {
    static const char *names[4] = {"hot_in", "hot_out", "cold_in", "cold_out"};
    for (int i = 0; i < n; i++) {
        int p = edl_harness_port(r->h, names[i]);
        r->s[i] = edl_harness_port_state(r->h, p);
        r->f[i] = edl_harness_port_flow(r->h, p);
    }
}

static double W_power(double dp, double rho, double A, double f, double n) {
    return rho * A * pow(2.0 * dp / (f * rho), 1.0 / n);
}

/* Mass, species and energy of the gas/gas exchanger's written flows. */
static void check_balances(const rig *r, double Q) {
    for (int c = 0; c < 2; c++) {
        const edl_gas_flow *a = r->f[2 * c], *b = r->f[2 * c + 1];
        CHECK(a->W + b->W == 0.0, "channel %d mass", c);
        for (int i = 0; i < EDL_NSPECIES; i++)
            CHECK(a->WX[i] + b->WX[i] == 0.0, "channel %d species %d", c, i);
        /* the hot channel's gas gives Q away, the cold one takes it */
        CHECK_REL(a->H + b->H, c == 0 ? Q : -Q, 1e-12, fabs(a->H) + 1.0);
    }
}

int main(void) {
    edl_registry *reg = edl_registry_create(&tlog);
    CHECK(reg && edl_registry_load_file(reg, "build/plugins/heat_exchanger.so") == 0, "load");
    edl_species_data *sd = edl_species_data_load("data/thermo/nasa7.csv", &tlog);
    edl_medium *m = sd ? edl_medium_create(sd, EDL_MEDIUM_NASA7, &tlog) : NULL;
    const edl_component_desc *dg = reg ? edl_registry_find(reg, "edl.hx.eps_map") : NULL;
    const edl_component_desc *dc = reg ? edl_registry_find(reg, "edl.hx.eps_map.coolant") : NULL;
    CHECK(m && dg && dc, "medium and descriptors");
    if (!m || !dg || !dc) return check_done();

    double Xa[EDL_NSPECIES], Xe[EDL_NSPECIES];
    edl_preset_air(Xa);
    edl_preset_exhaust(2.0, 1.8, Xe);
    const double A_h = 0.004, f_h = 3.0, n_h = 2.0, k_c = 5e4, dp_lin = 50.0;

    /* 1. Friction laws and eps = 0, 0.7, 1 with a constant eps. */
    const double eps_set[3] = {0.0, 0.7, 1.0};
    for (int e = 0; e < 3; e++)
        for (int minside = 0; minside < 2; minside++) {
            rig r;
            r.h = edl_harness_create(dg, m, &tlog);
            edl_harness_set_param(r.h, "eps", eps_set[e]);
            edl_harness_set_param(r.h, "A_hot", A_h);
            edl_harness_set_param(r.h, "f_hot", f_h);
            edl_harness_set_param(r.h, "n_hot", n_h);
            edl_harness_set_param(r.h, "dp_lin_hot", dp_lin);
            edl_harness_set_string(r.h, "friction_cold", "linear", NULL);
            edl_harness_set_param(r.h, "k_cold", k_c);
            CHECK(edl_harness_setup(r.h) == EDL_OK, "setup");
            rig_ports(&r, 4);
            /* hot: EGR-like exhaust at 750 K; cold: air at 300 K.  minside 0:
             * small hot flow (hot side is C_min), 1: small cold flow. */
            double dp_h = minside ? 4000.0 : 600.0, dp_c = minside ? 500.0 : 30000.0;
            edl_gas_state_set(m, r.s[HI], 1.5e5, 750.0, Xe);
            edl_gas_state_set(m, r.s[HO], 1.5e5 - dp_h, 400.0, Xe);
            edl_gas_state_set(m, r.s[CI], 1.1e5, 300.0, Xa);
            edl_gas_state_set(m, r.s[CO], 1.1e5 - dp_c, 320.0, Xa);
            CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
            double W_h = W_power(dp_h, r.s[HI]->rho, A_h, f_h, n_h), W_c = dp_c / k_c;
            CHECK_REL(r.f[HI]->W, W_h, 1e-13, 1e-9);
            CHECK_REL(r.f[CI]->W, W_c, 1e-14, 1e-9);
            /* Q_max from enthalpies of each gas between the inlet temperatures */
            double Qh = W_h * (edl_medium_h(m, 750.0, Xe) - edl_medium_h(m, 300.0, Xe));
            double Qc = W_c * (edl_medium_h(m, 750.0, Xa) - edl_medium_h(m, 300.0, Xa));
            CHECK((Qh < Qc) == (minside == 0), "C_min side as intended %g %g", Qh, Qc);
            double Q = eps_set[e] * (Qh < Qc ? Qh : Qc);
            CHECK_REL(Y(&r, "Q"), Q, 1e-12, 1e-6);
            check_balances(&r, Y(&r, "Q"));
            double h_ho = r.f[HO]->H / r.f[HO]->W, h_co = r.f[CO]->H / r.f[CO]->W;
            CHECK_REL(edl_medium_h(m, Y(&r, "T_hot_out"), Xe), h_ho, 1e-10, 1e5);
            CHECK_REL(edl_medium_h(m, Y(&r, "T_cold_out"), Xa), h_co, 1e-10, 1e5);
            if (e == 0) {
                CHECK(Y(&r, "Q") == 0.0, "eps 0: no heat");
                CHECK_REL(Y(&r, "T_hot_out"), 750.0, 1e-10, 1.0);
                CHECK_REL(Y(&r, "T_cold_out"), 300.0, 1e-10, 1.0);
            }
            if (e == 2) { /* eps 1: the C_min side reaches the other inlet temperature */
                if (minside == 0) CHECK_REL(Y(&r, "T_hot_out"), 300.0, 1e-9, 1.0);
                else CHECK_REL(Y(&r, "T_cold_out"), 750.0, 1e-9, 1.0);
            }
            if (e == 1 && minside == 0)
                printf("eps 0.7: W_hot %.4f kg/s, W_cold %.3f kg/s, Q %.0f W, T_hot_out %.1f K\n",
                       W_h, W_c, Y(&r, "Q"), Y(&r, "T_hot_out"));

            /* Reverse flow in the hot channel: gas from hot_out, same law. */
            edl_gas_state_set(m, r.s[HO], 1.5e5 + 800.0, 420.0, Xe);
            CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval reverse");
            CHECK_REL(r.f[HO]->W, W_power(800.0, r.s[HO]->rho, A_h, f_h, n_h), 1e-13, 1e-9);
            CHECK_REL(r.f[HO]->H, r.f[HO]->W * r.s[HO]->h, 1e-14, 1.0);
            check_balances(&r, Y(&r, "Q"));
            /* Regularised below dp_lin: linear through zero. */
            edl_gas_state_set(m, r.s[HO], 1.5e5 - 0.5 * dp_lin, 420.0, Xe);
            CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval small dp");
            CHECK_REL(r.f[HI]->W, 0.5 * W_power(dp_lin, r.s[HI]->rho, A_h, f_h, n_h), 1e-13, 1e-12);
            edl_gas_state_set(m, r.s[HO], 1.5e5, 420.0, Xe);
            CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval dp 0");
            CHECK(r.f[HI]->W == 0.0 && Y(&r, "Q") == 0.0, "no flow, no heat");
            CHECK(isfinite(Y(&r, "T_hot_out")), "finite T_hot_out without flow");
            edl_harness_free(r.h);
        }

    /* 2. eps map: a grid point and a cell centre. */
    {
        rig r;
        r.h = edl_harness_create(dg, m, &tlog);
        edl_harness_set_string(r.h, "eps_model", "map", NULL);
        edl_harness_set_string(r.h, "map_eps", "eps.csv", "tests/data/heat_exchanger");
        edl_harness_set_string(r.h, "friction_hot", "linear", NULL);
        edl_harness_set_string(r.h, "friction_cold", "linear", NULL);
        edl_harness_set_param(r.h, "k_hot", 1e4);
        edl_harness_set_param(r.h, "k_cold", 1e4);
        CHECK(edl_harness_setup(r.h) == EDL_OK, "setup map");
        rig_ports(&r, 4);
        edl_gas_state_set(m, r.s[HI], 1.5e5, 450.0, Xa);
        edl_gas_state_set(m, r.s[HO], 1.5e5 - 2000.0, 400.0, Xa); /* W_hot 0.2 */
        edl_gas_state_set(m, r.s[CI], 1.1e5, 300.0, Xa);
        edl_gas_state_set(m, r.s[CO], 1.1e5 - 5000.0, 320.0, Xa); /* W_cold 0.5 */
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "eps"), 0.84, 1e-14, 1.0);
        check_balances(&r, Y(&r, "Q"));
        edl_gas_state_set(m, r.s[HO], 1.5e5 - 1500.0, 400.0, Xa); /* W_hot 0.15 */
        edl_gas_state_set(m, r.s[CO], 1.1e5 - 3500.0, 320.0, Xa); /* W_cold 0.35 */
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        CHECK_REL(Y(&r, "eps"), 0.25 * (0.80 + 0.90 + 0.70 + 0.84), 1e-13, 1.0);
        edl_harness_free(r.h);
    }

    /* 3. Coolant variant: eps 1 both ways round, Q = C_cool dT_cool. */
    for (int minside = 0; minside < 2; minside++) {
        rig r;
        r.h = edl_harness_create(dc, m, &tlog);
        edl_harness_set_param(r.h, "eps", 1.0);
        edl_harness_set_param(r.h, "cp_cool", 3600.0);
        edl_harness_set_string(r.h, "friction_hot", "linear", NULL);
        edl_harness_set_param(r.h, "k_hot", 1e5);
        CHECK(edl_harness_setup(r.h) == EDL_OK, "setup coolant");
        rig_ports(&r, 2);
        edl_gas_state_set(m, r.s[HI], 2.0e5, 700.0, Xe);
        edl_gas_state_set(m, r.s[HO], 2.0e5 - 5000.0, 400.0, Xe); /* 0.05 kg/s */
        double *u = edl_harness_u(r.h);
        u[edl_harness_input(r.h, "T_cool")] = 360.0;
        u[edl_harness_input(r.h, "W_cool")] = minside ? 0.002 : 0.5;
        CHECK(edl_harness_eval(r.h, 0.0) == EDL_OK, "eval");
        double C = u[edl_harness_input(r.h, "W_cool")] * 3600.0;
        CHECK_REL(Y(&r, "Q"), C * (Y(&r, "T_cool_out") - 360.0), 1e-12, 1.0);
        CHECK_REL(r.f[HI]->H + r.f[HO]->H, Y(&r, "Q"), 1e-12, 1.0);
        if (minside == 0) CHECK_REL(Y(&r, "T_hot_out"), 360.0, 1e-9, 1.0);
        else CHECK_REL(Y(&r, "T_cool_out"), 700.0, 1e-12, 1.0);
        edl_harness_free(r.h);
    }

    /* 4. A bad friction law is refused. */
    {
        edl_harness *h = edl_harness_create(dg, m, &tlog);
        edl_harness_set_string(h, "friction_cold", "darcy", NULL);
        tlog.fn = NULL;
        CHECK(edl_harness_setup(h) != EDL_OK, "friction law refused");
        tlog.fn = edl_log_stderr;
        edl_harness_free(h);
    }

    edl_medium_free(m);
    edl_species_data_free(sd);
    edl_registry_free(reg);
    return check_done();
}

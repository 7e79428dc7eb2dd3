/* isentropic — Newton solve of s(T, p_2) = s(T_1, p_1) at fixed composition. */
#include <math.h>
#include "isentropic.h"

int isentropic_T(const edl_host_t *host, void *host_ctx, double T_1, double p_1, double p_2,
                 const double *X, double *T_is, edl_gas_props *props) {
    edl_gas_props g;
    host->gas_props(host_ctx, T_1, X, &g);
    double s_1 = host->gas_s(host_ctx, T_1, p_1, X);
    double T = T_1 * pow(p_2 / p_1, g.R / g.cp);
    for (int k = 0; k < 50; k++) {
        host->gas_props(host_ctx, T, X, &g);
        double dT = -(host->gas_s(host_ctx, T, p_2, X) - s_1) * T / g.cp;
        T += dT;
        if (fabs(dT) <= 1e-12 * T) {
            *T_is = T;
            if (props) host->gas_props(host_ctx, T, X, props);
            return 0;
        }
    }
    return -1;
}

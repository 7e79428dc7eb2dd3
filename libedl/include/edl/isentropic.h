/* edl/isentropic.h — for plugins (header only: a static inline function, so a
 * plugin still links nothing): the end temperature of an isentropic change
 * of state of a gas mixture of fixed composition, with the host's medium
 * (compressor and turbine maps give their efficiencies against it). */
#ifndef EDL_ISENTROPIC_H
#define EDL_ISENTROPIC_H

#include <math.h>
#include "edl/plugin.h"

/* T_is with s(T_is, p_2, X) = s(T_1, p_1, X), i.e. int cp/T dT = R ln(p_2/p_1)
 * (the host's s includes the mixing term; at fixed X it cancels).  Newton on
 * ds/dT = cp/T from the constant-cp guess T_1 (p_2/p_1)^(R/cp); converges to
 * 1e-12 relative in 2-4 steps.  0 on success, -1 when it does not converge.
 * props (may be NULL) receives the medium's properties at T_is. */
static inline int isentropic_T(const edl_host_t *host, void *host_ctx, double T_1, double p_1, double p_2,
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
#endif

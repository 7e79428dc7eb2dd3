/* edl/isentropic.h — for plugins (header only: a static inline function, so a
 * plugin still links nothing): the end temperature of an isentropic change
 * of state of a gas mixture of fixed composition, with the host's medium
 * (compressor and turbine maps give their efficiencies against it). */
#ifndef EDL_ISENTROPIC_H
#define EDL_ISENTROPIC_H

#include <math.h>
#include "edl/plugin.h"

/* T_is with s(T_is, p_2, X) = s(T_1, p_1, X), by the host's medium (ABI 1.3
 * gas_T_isentropic: int cp/T dT = R ln(p_2/p_1) on the mixture polynomial).
 * 0 on success, -1 when it has no such temperature (non-positive T_1 or
 * pressures).  props (may be NULL) receives the medium's properties at T_is. */
static inline int isentropic_T(const edl_host_t *host, void *host_ctx, double T_1, double p_1, double p_2,
                               const double *X, double *T_is, edl_gas_props *props) {
    double T = host->gas_T_isentropic(host_ctx, T_1, p_2 / p_1, X, props);
    if (!(T > 0) || !isfinite(T)) return -1;
    *T_is = T;
    return 0;
}
#endif

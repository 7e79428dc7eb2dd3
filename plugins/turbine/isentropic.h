/* isentropic — the end temperature of an isentropic change of state of a
 * gas mixture of fixed composition, with the host's medium. */
#ifndef EDL_ISENTROPIC_H
#define EDL_ISENTROPIC_H
#include "edl/plugin.h"

/* T_is with s(T_is, p_2, X) = s(T_1, p_1, X), i.e. int cp/T dT = R ln(p_2/p_1)
 * (the host's s includes the mixing term; at fixed X it cancels).  Newton on
 * ds/dT = cp/T from the constant-cp guess T_1 (p_2/p_1)^(R/cp); converges to
 * 1e-12 relative in 2-4 steps.  0 on success, -1 when it does not converge.
 * props (may be NULL) receives the medium's properties at T_is. */
int isentropic_T(const edl_host_t *host, void *host_ctx, double T_1, double p_1, double p_2,
                 const double *X, double *T_is, edl_gas_props *props);
#endif

/*
 * edl/harness.h — one component outside a model, for unit tests of plugins
 * (by the project and by plugin authors).
 *
 * The test sets parameters, lets the component set up and give its initial
 * state, writes what the connected world would (potentials at FLOW ports,
 * summed flows at NODE ports, inputs), calls edl_harness_eval() and reads
 * flows, potentials, outputs and derivatives back.  Uses the same host table
 * as a model, so table loading, media and logging behave as in a run.
 * Not thread-safe; one harness per thread.
 */
#ifndef EDL_HARNESS_H
#define EDL_HARNESS_H

#include "edl/media.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct edl_harness edl_harness;

/* medium is borrowed (must outlive the harness).  Parameters start at
 * their descriptor defaults. */
edl_harness *edl_harness_create(const edl_component_desc *desc, const edl_medium *medium,
                                edl_log *log);
/* Set a parameter before setup; -1 (logged) if unknown or out of range. */
int edl_harness_set_param(edl_harness *h, const char *symbol, double value);
/* A STRING parameter; paths relative to base_dir (NULL: as given). */
int edl_harness_set_string(edl_harness *h, const char *symbol, const char *value,
                           const char *base_dir);
/* Call setup() and initial_state(); returns the component's status. */
edl_status edl_harness_setup(edl_harness *h);
/* outputs() then (when the component has states) derivatives() at time t
 * with the current x, port values and inputs. */
edl_status edl_harness_eval(edl_harness *h, double t);
edl_status edl_harness_step_completed(edl_harness *h, double t);
void edl_harness_free(edl_harness *h);

/* Index lookups (-1 when absent). */
int edl_harness_port(const edl_harness *h, const char *symbol);
int edl_harness_state(const edl_harness *h, const char *symbol);
int edl_harness_input(const edl_harness *h, const char *symbol);
int edl_harness_output(const edl_harness *h, const char *symbol);

/* Port storage: cast to edl_gas_state / edl_gas_flow etc. by port kind. */
void *edl_harness_port_state(edl_harness *h, int port);
void *edl_harness_port_flow(edl_harness *h, int port);
/* Mark an optional port connected (default: every port connected). */
void edl_harness_port_connect(edl_harness *h, int port, int connected);
double *edl_harness_x(edl_harness *h);       /* states, set by setup, writable */
const double *edl_harness_nominal(const edl_harness *h);
const double *edl_harness_xdot(const edl_harness *h);
double *edl_harness_u(edl_harness *h);       /* inputs */
const double *edl_harness_y(const edl_harness *h); /* outputs */

/* Fill a FLOW-port gas state from (p, T, X) with the medium's properties. */
void edl_gas_state_set(const edl_medium *m, edl_gas_state *s, double p, double T, const double *X);

#ifdef __cplusplus
}
#endif
#endif

/* tests/c/fixed_chain.h — the fixed-step tests' model and harness: three
 * volumes in a chain, the middle one small (a stiff pressure mode, h lambda
 * ~ -30 at h = 1 ms), blowing down through orifices to the ambient; its
 * pressures every 10 ms over 1 s, from a CVODE reference or fixed steps of
 * 1 ms taken one edl_sim_advance at a time (allocations counted from the
 * second step on where alloc_count.h can).  Include after check.h. */
#ifndef EDL_TEST_FIXED_CHAIN_H
#define EDL_TEST_FIXED_CHAIN_H
#include <time.h>
#include "edl/sim.h"
#include "alloc_count.h"

static const char *chain_yaml =
    "components:\n"
    "  a: {plugin: edl.volume, V: 0.01, p_init: 5.0e5, T_init: 400}\n"
    "  b: {plugin: edl.volume, V: 2.0e-5, p_init: 2.0e5, T_init: 300}\n"
    "  c: {plugin: edl.volume, V: 0.005, p_init: 1.5e5, T_init: 300}\n"
    "  o1: {plugin: edl.orifice, A: 2.0e-5, Cd: 0.8}\n"
    "  o2: {plugin: edl.orifice, A: 3.0e-5, Cd: 0.8}\n"
    "  o3: {plugin: edl.orifice, A: 1.5e-5, Cd: 0.8}\n"
    "  amb: {plugin: edl.ambient, p: 1.0e5, T: 300}\n"
    "connections:\n  - [a.port, o1.a]\n  - [o1.b, b.port, o2.a]\n  - [o2.b, c.port, o3.a]\n  - [o3.b, amb.port]\n"
    "outputs: {p_a: a.p, p_b: b.p, p_c: c.p, T_b: b.T}\n";

#define CHAIN_NROW 101 /* every 10 ms over 1 s */
#define CHAIN_NY 4
typedef struct { double y[CHAIN_NROW][CHAIN_NY]; int n; } chain_rows;

static inline int chain_keep(void *u, double t, const double *y, int ny) {
    chain_rows *r = u;
    (void)t;
    if (r->n < CHAIN_NROW && ny == CHAIN_NY) memcpy(r->y[r->n++], y, sizeof r->y[0]);
    return 0;
}

/* CVODE at rtol = atol = 1e-10 from the given states: the reference. */
static inline int chain_reference(const edl_model *m, edl_log *log, chain_rows *ref) {
    edl_sim_options o;
    edl_sim_options_default(&o);
    o.init = EDL_INIT_GIVEN;
    o.rtol = o.atol = 1e-10;
    ref->n = 0;
    edl_sim *s = edl_sim_create(m, &o, log);
    int ok = s && edl_sim_initialize(s, 0.0) == 0 && edl_sim_run(s, 0.01, 1.0, chain_keep, ref, NULL) == 0 &&
             ref->n == CHAIN_NROW;
    edl_sim_free(s);
    return ok;
}

/* 1000 fixed steps of 1 ms with the options o (fixed_step set here), a
 * pause of 1 ms after each if paced; *st its statistics, *allocs the
 * allocations within the steps after the first (0 where not counted);
 * rows every 10 ms.  The rows' n is short of CHAIN_NROW on a failure. */
static inline chain_rows chain_run_fixed(const edl_model *m, edl_log *log, edl_sim_options o, int paced,
                                         edl_sim_stats *st, long *allocs) {
    chain_rows r = {{{0}}, 0};
    o.init = EDL_INIT_GIVEN;
    o.fixed_step = 1e-3;
    edl_sim *s = edl_sim_create(m, &o, log);
    int ok = s && edl_sim_initialize(s, 0.0) == 0;
    if (ok) chain_keep(&r, 0.0, edl_sim_outputs(s), CHAIN_NY);
    *allocs = 0;
    for (int k = 1; ok && k <= 1000; k++) {
#if ALLOC_COUNTING
        alloc_armed = k > 1; /* the first step sets the solver up */
#endif
        ok = edl_sim_advance(s, k * 1e-3) == 0;
#if ALLOC_COUNTING
        alloc_armed = 0;
#endif
        if (ok && k % 10 == 0) chain_keep(&r, k * 1e-3, edl_sim_outputs(s), CHAIN_NY);
        if (paced) {
            struct timespec ts = {0, 1000000};
            nanosleep(&ts, NULL);
        }
    }
#if ALLOC_COUNTING
    *allocs = alloc_count;
    alloc_count = 0;
#endif
    if (s) edl_sim_get_stats(s, st);
    edl_sim_free(s);
    return r;
}

/* max over rows and the three pressures of |p - p_ref| / p_a0 */
static inline double chain_err(const chain_rows *a, const chain_rows *ref) {
    double e = 0;
    for (int i = 0; i < ref->n && i < a->n; i++)
        for (int j = 0; j < 3; j++) e = fmax(e, fabs(a->y[i][j] - ref->y[i][j]) / 5.0e5);
    return e;
}

#endif

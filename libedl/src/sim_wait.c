/* sim_wait.c — a real-time loop's wait for its next tick, with the model
 * kept warm (edl_sim_wait_until, edl/sim.h).
 *
 * Why warm: on this project's 2-core KVM machines a truck13l fixed step of
 * 1 ms (async matrix) took 6.2-6.8 us back to back but 9.6-10.4 us after a
 * wait that only polled the clock, and 16-17 us after a sleep; with the
 * right-hand side evaluated over and over in the wait it took 7.1-7.6 us
 * (per-step minimum, medians; docs/performance.md, session 15).  Whatever
 * the machine lets go cold while a core only polls (caches, predictors, the
 * memory system's power states), the step that follows finds it as the
 * previous step left it. */
#include "sim_impl.h"

/* A warm evaluation starts only while the deadline is more than
 * WARM_MARGIN times the evaluations' running mean away (the first one
 * only WARM_FIRST_S before it, its cost unknown). */
#define WARM_MARGIN 3.0
#define WARM_FIRST_S 100e-6

int edl_sim_wait_until(edl_sim *s, double deadline, int warm) {
    int count = 0;
    double now = edl__now_s();
    if (warm) {
        /* nothing of the simulation's record changes: not its counters,
         * not a failure a warm evaluation would record */
        edl_sim_stats st = s->st;
        sim_failure fail = s->fail;
        for (;;) {
            double ahead = s->warm_eval_s > 0.0 ? WARM_MARGIN * s->warm_eval_s : WARM_FIRST_S;
            if (now + ahead >= deadline) break;
            double a = now;
            /* tmp2 is scratch within a call (output rows); f(t, x) at the
             * inputs in force is what the next step evaluates first */
            if (edl__rhs(s, s->t, s->x, s->tmp2)) break;
            now = edl__now_s();
            s->warm_eval_s = s->warm_eval_s > 0.0 ? 0.9 * s->warm_eval_s + 0.1 * (now - a) : now - a;
            count++;
        }
        s->st = st;
        s->fail = fail;
    }
    while (now < deadline) now = edl__now_s();
    return count;
}

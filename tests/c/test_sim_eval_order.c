/* test_sim_eval_order — the evaluation order follows what outputs() reads by
 * the components' declared dependencies (sim_build.c, outputs_read): a loop
 * closed only through a controller's derivative (tests/plugins/loop_pair.c:
 * cmd = z + bias, z' = k (ref - meas), meas = g cmd) is no algebraic cycle,
 * so each component's outputs() runs once a right-hand side (the
 * component-level cycle ran each three times), and the derivative sees the
 * settled loop: z' = k (ref - g (z + bias)).  A component whose outputs()
 * reads an input its declaration leaves out (test.liar) is caught when the
 * simulation is built (sim_build.c, check_order): refused, named.  A
 * component cycle that is no loop of values (test.split between the
 * controller and the plant, its outputs declaring nothing) is evaluated in
 * passes, a member again only when another changed what it wrote
 * (sim_eval.c, run_cycle): at most 5 calls in the cycle where 3 full passes
 * made 6, and the derivative still sees the settled loop. */
#include "check.h"
#include "sim_registry.h"
#include "edl/sim.h"

static const char text[] =
    "components:\n"
    "  ctl: {plugin: test.integral_ctl, k: 2, ref: 1}\n"
    "  plant: {plugin: test.gain, g: 3}\n"
    "connections:\n"
    "  - [ctl.cmd, plant.u]\n"
    "  - [plant.y, ctl.meas]\n"
    "inputs:\n"
    "  bias: ctl.bias\n"
    "outputs: {y: plant.y}\n";

static const char cycle_text[] =
    "components:\n"
    "  ctl: {plugin: test.integral_ctl, k: 2, ref: 1}\n"
    "  split: {plugin: test.split}\n"
    "  plant: {plugin: test.gain, g: 3}\n"
    "connections:\n"
    "  - [ctl.cmd, split.v]\n"
    "  - [split.c, plant.u]\n"
    "  - [plant.y, split.u]\n"
    "  - [split.y, ctl.meas]\n"
    "inputs:\n"
    "  bias: ctl.bias\n"
    "outputs: {y: plant.y}\n";

/* ctl first, liar after it: with no edge between them (the liar declares no
 * input) the later one is evaluated first and reads the command unwritten */
static const char liar_text[] =
    "components:\n"
    "  ctl: {plugin: test.integral_ctl}\n"
    "  liar: {plugin: test.liar}\n"
    "connections:\n"
    "  - [ctl.cmd, liar.u]\n"
    "outputs: {y: liar.y}\n";

static char last_error[1024];
static void keep_error(void *user, edl_log_level level, const char *msg) {
    if (level >= EDL_LOG_ERROR) snprintf(last_error, sizeof last_error, "%s", msg);
}

int main(void) {
    edl_log log = SIM_TEST_LOG;
    edl_registry *reg = sim_test_registry(&log, 1);
    edl_model *m = edl_model_parse(text, strlen(text), "loop.yaml", ".", reg, &log);
    CHECK(m != NULL, "model parses");
    void *so;
    long *calls = sim_test_counter("loop_pair", "loop_pair_output_calls", &so);
    CHECK(calls != NULL, "the plugin's counter is found");
    if (m && calls) {
        edl_sim *s = sim_test_create(m, &log);
        CHECK(s != NULL, "simulation builds");
        if (s) {
            CHECK(edl_sim_set_input(s, "bias", 0.5) == 0, "bias set");
            double x = 0.25, xdot = 0.0;
            *calls = 0;
            CHECK(edl_sim_rhs(s, 0.0, &x, &xdot) == 0, "rhs evaluates");
            CHECK(*calls == 2, "each outputs() once a right-hand side: %ld calls", *calls);
            CHECK_REL(xdot, 2.0 * (1.0 - 3.0 * (0.25 + 0.5)), 1e-15, 1e-12);
            x = -1.0;
            CHECK(edl_sim_rhs(s, 0.0, &x, &xdot) == 0, "rhs evaluates again");
            CHECK_REL(xdot, 2.0 * (1.0 - 3.0 * (-1.0 + 0.5)), 1e-15, 1e-12);
            edl_sim_free(s);
        }
    }
    edl_model *mc = edl_model_parse(cycle_text, strlen(cycle_text), "cycle.yaml", ".", reg, &log);
    CHECK(mc != NULL, "the cycle's model parses");
    if (mc && calls) {
        edl_sim *s = sim_test_create(mc, &log);
        CHECK(s != NULL, "the cycle's simulation builds");
        if (s) {
            CHECK(edl_sim_set_input(s, "bias", 0.5) == 0, "bias set");
            const double zs[] = {0.25, -1.0, 3.0};
            for (int k = 0; k < 3; k++) {
                double x = zs[k], xdot = 0.0;
                *calls = 0;
                CHECK(edl_sim_rhs(s, 0.0, &x, &xdot) == 0, "rhs evaluates (z = %g)", zs[k]);
                /* plant, split in order: split, plant, plant again (split
                 * changed), split again (plant changed), plant once more
                 * (split changed, if only in what plant does not read); the
                 * other order takes 4 */
                CHECK(*calls <= 6, "controller once, the cycle at most 5 where 3 full passes made 6: %ld calls", *calls);
                CHECK_REL(xdot, 2.0 * (1.0 - 3.0 * (zs[k] + 0.5)), 1e-15, 1e-12);
            }
            edl_sim_free(s);
        }
    }
    edl_model_free(mc);
    edl_log keep = {keep_error, NULL, 0};
    edl_model *ml = edl_model_parse(liar_text, strlen(liar_text), "liar.yaml", ".", reg, &keep);
    CHECK(ml != NULL, "the liar's model parses");
    if (ml) {
        edl_sim *s = sim_test_create(ml, &keep);
        CHECK(s == NULL, "a component reading an undeclared input is refused");
        CHECK(strstr(last_error, "'liar'") && strstr(last_error, "org.edl.dependencies/1"), "the error names it: %s",
              last_error);
        edl_sim_free(s);
        edl_model_free(ml);
    }
    if (so) dlclose(so);
    edl_model_free(m);
    edl_registry_free(reg);
    return check_done();
}

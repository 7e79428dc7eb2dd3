/* test_registry — plugins of another ABI, a missing entry symbol or a bad
 * descriptor are refused with one line naming the file and the reason,
 * and loading goes on with the others. */
#include "check.h"
#include "edl/plugin.h"
#include "edl/registry.h"

static char msgs[16][600];
static int nmsg;
static void capture(void *u, edl_log_level l, const char *m) {
    if (l == EDL_LOG_ERROR && nmsg < 16) snprintf(msgs[nmsg++], sizeof msgs[0], "%s", m);
}

static int find_msg(const char *a, const char *b) {
    for (int i = 0; i < nmsg; i++)
        if (strstr(msgs[i], a) && strstr(msgs[i], b)) return 1;
    return 0;
}

int main(void) {
    edl_log log = {capture, NULL, 0};
    edl_registry *r = edl_registry_create(&log);
    int bad = edl_registry_load_dir(r, "build/test-plugins");
    CHECK(edl_registry_find(r, "test.good_decay") != NULL, "the valid plugin was loaded");
    CHECK(edl_registry_find(r, "test.fault_nan") != NULL, "fault_nan loaded");
    char speaks[64];
    snprintf(speaks, sizeof speaks, "built for EDL ABI 2.0, this host speaks %d.%d", EDL_ABI_MAJOR, EDL_ABI_MINOR);
    CHECK(find_msg("abi_major2.so", speaks), "major refused: %s", msgs[0]);
    CHECK(find_msg("abi_newer_minor.so", "built for EDL ABI 1.99"), "newer minor refused");
    CHECK(find_msg("missing_symbol.so", "missing symbol 'edl_plugin_entry'"), "missing symbol refused");
    CHECK(find_msg("bad_unit.so", "parameter 'tau' has no unit"), "missing unit refused");
    CHECK(find_msg("bad_default.so", "parameter 'tau' default 5 outside [0, 2]"), "bad default refused");
    CHECK(find_msg("dup_symbol.so", "duplicate symbol 'tau'"), "duplicate symbol refused");
    CHECK(!edl_registry_find(r, "test.abi_major2") && !edl_registry_find(r, "test.bad_unit"),
          "refused components are not registered");
    CHECK(bad == 6, "six plugins refused, got %d", bad);
    CHECK(edl_registry_refused_count(r) == 6, "refusals recorded");
    for (int i = 0; i < nmsg; i++) CHECK(strchr(msgs[i], '\n') == NULL, "one line per refusal");
    edl_registry_free(r);
    return check_done();
}

/* cli/tool.c — shared plumbing of the command-line tools. */
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "tool.h"

static int verbose;
edl_log tool_log = {edl_log_stderr, &verbose, 0};
volatile int tool_stop;

static void on_signal(int sig) { tool_stop = sig; }

void tool_catch_signals(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

edl_registry *tool_registry(void) {
    const char *v = getenv("EDL_VERBOSE"); /* any value: INFO and DEBUG lines too */
    verbose = v && *v;
    edl_registry *r = edl_registry_create(&tool_log);
    if (r) edl_registry_load_default(r);
    return r;
}

void tool_fail(const char *prog, const char *fmt, ...) {
    va_list ap;
    fprintf(stderr, "%s: ", prog);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

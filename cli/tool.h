/* cli/tool.h — what the command-line tools share: logging to stderr,
 * loading the registry and a model, the stop flag for SIGINT/SIGTERM. */
#ifndef EDL_TOOL_H
#define EDL_TOOL_H
#include "edl/sim.h"

extern edl_log tool_log;
extern volatile int tool_stop;

/* Installs SIGINT/SIGTERM handlers setting tool_stop. */
void tool_catch_signals(void);
/* Registry from the default search path (refusals already logged). */
edl_registry *tool_registry(void);
/* Writes a one-line error to stderr: "PROG: message". */
void tool_fail(const char *prog, const char *fmt, ...);
#endif

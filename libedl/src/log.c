/*
 * log.c — the core's message sink (edl/log.h).  The library never prints:
 * edl_logf formats into a stack buffer and hands the line to the installed
 * handler; edl_log_stderr is a ready-made handler for applications.
 */
#include "edl/log.h"

#include <stdarg.h>
#include <stdio.h>

#define EDL_LOG_LINE_MAX 2048 /* longer messages are truncated */

void edl_logf(edl_log *log, edl_log_level level, const char *fmt, ...) {
    char buf[EDL_LOG_LINE_MAX];
    va_list ap;
    if (!log) return;
    if (level == EDL_LOG_ERROR) log->nerrors++;
    if (!log->fn) return;
    va_start(ap, fmt);
    if (vsnprintf(buf, sizeof buf, fmt ? fmt : "", ap) < 0) buf[0] = '\0';
    va_end(ap);
    /* one message, one line: control characters from user text (a name, a
     * CSV header) would split it */
    for (char *q = buf; *q; q++)
        if ((unsigned char)*q < 0x20 || *q == 0x7f) *q = '?';
    log->fn(log->user, level, buf);
}

void edl_log_stderr(void *user, edl_log_level level, const char *msg) {
    const char *tag;
    switch (level) {
    case EDL_LOG_ERROR: tag = "error"; break;
    case EDL_LOG_WARNING: tag = "warning"; break;
    case EDL_LOG_INFO: tag = "info"; break;
    default: tag = "debug"; break;
    }
    if (level < EDL_LOG_WARNING && !(user && *(const int *)user > 0)) return;
    fprintf(stderr, "edl: %s: %s\n", tag, msg ? msg : "");
}

/*
 * edl/log.h — the core's only way to speak.  The library never prints and
 * never exits: every message goes to the handler the application installed.
 */
#ifndef EDL_LOG_H
#define EDL_LOG_H

#include "edl/plugin.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A log sink.  fn may be NULL (messages dropped).  msg is a complete line
 * without trailing newline, owned by the caller and valid only in the call.
 * Thread rule: called on the thread that triggered the message. */
typedef void (*edl_log_fn)(void *user, edl_log_level level, const char *msg);

typedef struct {
    edl_log_fn fn;
    void *user;
    int nerrors; /* incremented on every EDL_LOG_ERROR message */
} edl_log;

/* printf-style message to log (log may be NULL). */
void edl_logf(edl_log *log, edl_log_level level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* A handler writing "edl: level: msg" lines to stderr (user ignored),
 * WARNING and above only unless user points to an int > 0 (verbose). */
void edl_log_stderr(void *user, edl_log_level level, const char *msg);

#ifdef __cplusplus
}
#endif
#endif

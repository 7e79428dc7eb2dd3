/* effects.h — what the components of the effects plugin share: the host
 * pointers, the descriptors, and a guard for inputs that must be wired.
 * The effects are the small signal components edl-diagnose and edl-synth
 * insert into a model to add an effect it lacks (docs/diagnose.md): a lag
 * and dead time on a measured signal or an actuator command, an offset and
 * gain on a measured signal or a command, a speed-dependent friction torque. */
#ifndef EDL_EFFECTS_H
#define EDL_EFFECTS_H

#include <math.h>
#include "edl/plugin.h"

extern const edl_component_desc edl_effects_lag_desc;
extern const edl_component_desc edl_effects_gain_desc;
extern const edl_component_desc edl_effects_friction_desc;

typedef struct {
    const edl_host_t *host;
    void *ctx;
} fx_host;

/* An input that must be connected: NaN is a wiring error (logged). */
static inline int fx_input_missing(const fx_host *h, double u, const char *name) {
    if (!isnan(u)) return 0;
    h->host->log(h->ctx, EDL_LOG_ERROR, "input '%s' is NaN (not connected?)", name);
    return 1;
}

#endif

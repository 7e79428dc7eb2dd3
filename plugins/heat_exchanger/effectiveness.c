/* effectiveness — constant or mapped heat-exchanger effectiveness (hx.h). */
#include <string.h>
#include "hx.h"

int hx_eps_setup(hx_eps *e, const edl_host_t *host, void *ctx, const double *rp,
                 const char *const *sp, int i0) {
    const char *model = sp[i0 + EPS_MODEL];
    e->eps = rp[i0 + EPS_CONST];
    e->map = NULL;
    if (strcmp(model, "constant") == 0) return 0;
    if (strcmp(model, "map") != 0) {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'eps_model': '%s' is neither 'constant' nor 'map'",
                  model);
        return -1;
    }
    edl_table_extent ext;
    const char *path = sp[i0 + EPS_MAP];
    e->map = host->table_load(ctx, path);
    if (!e->map) return -1;
    if (host->table_dims(e->map) != 2) {
        host->log(ctx, EDL_LOG_ERROR, "parameter 'map_eps': '%s' is not a 2-D map", path);
        return -1;
    }
    host->table_extent(e->map, &ext);
    if (ext.z_min < 0.0 || ext.z_max > 1.0) {
        host->log(ctx, EDL_LOG_ERROR,
                  "parameter 'map_eps': effectiveness must lie in [0, 1], the map holds [%g, %g]",
                  ext.z_min, ext.z_max);
        return -1;
    }
    return 0;
}

/* Linear extrapolation of a map may leave [0, 1]: clamped. */
double hx_eps_eval(const hx_eps *e, const edl_host_t *host, double W_hot, double W_cold) {
    if (!e->map) return e->eps;
    double eps = host->table_eval2(e->map, W_hot, W_cold);
    return eps < 0.0 ? 0.0 : (eps > 1.0 ? 1.0 : eps);
}

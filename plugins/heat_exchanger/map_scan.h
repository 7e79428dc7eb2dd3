/* map_scan — the extent of a map file: axis ranges and value range.
 *
 * The host table (edl_host_t) loads and evaluates maps but gives no access to
 * their axes or values; a component that reports whether it runs inside its
 * map, or refuses a map whose values are out of physical bounds, reads the
 * extents from the file itself.  Call after host->table_load succeeded on the
 * same file (the layout is then known to be valid, see edl/table.h).
 * Setup time only: reads the file and allocates through the host. */
#ifndef EDL_MAP_SCAN_H
#define EDL_MAP_SCAN_H
#include "edl/plugin.h"

typedef struct {
    int dims;              /* 1 or 2 */
    double x_min, x_max;   /* first axis (the rows) */
    double y_min, y_max;   /* second axis (header cells), 2-D only */
    double z_min, z_max;   /* values */
} map_extent;

/* 0 on success; -1 with an ERROR logged naming the parameter. */
int map_scan(const edl_host_t *host, void *host_ctx, const char *param, const char *path,
             map_extent *out);
#endif

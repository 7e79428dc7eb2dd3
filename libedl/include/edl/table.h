/*
 * edl/table.h — 1-D and 2-D maps with linear interpolation and a declared
 * extrapolation rule.
 *
 * CSV layout (read with edl/csv.h; '#' comment lines allowed at the top; an
 * optional "# extrapolation: clamp|linear" comment line sets the rule,
 * default clamp):
 *   1-D:  header "x_name,y_name", then rows "x,y"; x strictly increasing.
 *   2-D:  header "x_name\y_name,y1,y2,...,yn" (first cell any text), then
 *         rows "x_i,z_i1,...,z_in"; x and y strictly increasing.  z(x, y).
 * Tables are immutable after loading: evaluation is thread-safe and
 * allocation-free.
 */
#ifndef EDL_TABLE_H
#define EDL_TABLE_H

#include "edl/log.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { EDL_EXTRAP_CLAMP = 0, EDL_EXTRAP_LINEAR = 1 } edl_extrap;

/* Load from a CSV file; NULL on error (logged with file:line). */
edl_table *edl_table_load(const char *path, edl_log *log);
/* Build from arrays (copied).  ny == 0 makes a 1-D table z(x) (z has nx
 * values); otherwise z is nx*ny row-major (z[i*ny + j] = z(x_i, y_j)).
 * NULL (logged) when an axis is not strictly increasing or has < 2 points. */
edl_table *edl_table_create(int nx, const double *x, int ny, const double *y,
                            const double *z, edl_extrap rule, edl_log *log);
void edl_table_free(edl_table *t);

int edl_table_dims(const edl_table *t);
double edl_table_eval1(const edl_table *t, double x);
double edl_table_eval2(const edl_table *t, double x, double y);
/* 1 when (x[, y]) lies outside the axes' range. */
int edl_table_outside(const edl_table *t, double x, double y);
/* Axis and value access for tools and tests. */
int edl_table_nx(const edl_table *t);
int edl_table_ny(const edl_table *t);
const double *edl_table_x(const edl_table *t);
const double *edl_table_y(const edl_table *t);
const double *edl_table_z(const edl_table *t);
edl_extrap edl_table_rule(const edl_table *t);

#ifdef __cplusplus
}
#endif
#endif

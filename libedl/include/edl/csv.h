/*
 * edl/csv.h — the plain-C CSV reader and writer of the core.
 *
 * Reads numeric tables with a header row: '#' comment lines (and blank
 * lines) anywhere before the header and between rows, LF or CRLF line ends,
 * header cells optionally in double quotes ("" escapes a quote).  Every data
 * cell must be a finite number (strtod, whole cell); NaN and Inf are
 * refused.  Errors are logged as "FILE:LINE: message" and the load fails.
 * The object is immutable after loading and may be shared between threads.
 */
#ifndef EDL_CSV_H
#define EDL_CSV_H

#include <stdio.h>
#include "edl/log.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct edl_csv edl_csv;

/* Load a whole file.  NULL on error (logged). */
edl_csv *edl_csv_load(const char *path, edl_log *log);
/* Parse text already in memory; name is used in messages. */
edl_csv *edl_csv_parse(const char *text, size_t len, const char *name, edl_log *log);
void edl_csv_free(edl_csv *c);

int edl_csv_ncols(const edl_csv *c);
int edl_csv_nrows(const edl_csv *c);
const char *edl_csv_header(const edl_csv *c, int col);
/* Column index by header name, -1 when absent. */
int edl_csv_find(const edl_csv *c, const char *name);
/* Column index by name; when absent logs "FILE: missing column 'NAME'"
 * (with what it is needed for) and returns -1. */
int edl_csv_require(const edl_csv *c, const char *name, const char *needed_for, edl_log *log);
/* Pointer to the nrows values of a column (contiguous). */
const double *edl_csv_col(const edl_csv *c, int col);
double edl_csv_value(const edl_csv *c, int row, int col);
/* Source line number (1-based) of a data row, for messages. */
int edl_csv_line(const edl_csv *c, int row);
/* Source line number (1-based) of the header row, for messages about header
 * cells (e.g. the y axis values of a 2-D table). */
int edl_csv_header_line(const edl_csv *c);
const char *edl_csv_name(const edl_csv *c);
/* The comment lines before the header, without the leading '#', joined by
 * '\n' ("" if none). */
const char *edl_csv_comments(const edl_csv *c);
/* Check that column col strictly increases (e.g. time); logs
 * "FILE:LINE: column 'time' not increasing (a after b)" and returns -1. */
int edl_csv_check_increasing(const edl_csv *c, int col, edl_log *log);

/* Writer: rows are written whole with one fwrite and flushed, so a reader
 * (or a run interrupted between rows) never sees a truncated line.
 * Numbers in %.10g. */
typedef struct edl_csv_writer edl_csv_writer;
edl_csv_writer *edl_csv_writer_open(const char *path, int ncols, const char *const *names,
                                    edl_log *log);
int edl_csv_writer_row(edl_csv_writer *w, const double *values); /* 0 ok, -1 error */
int edl_csv_writer_close(edl_csv_writer *w);                     /* 0 ok */

#ifdef __cplusplus
}
#endif
#endif

/* edl-steady — steady states of a model at operating points.
 *   edl-steady MODEL --points IN.csv --out OUT.csv [--states-out S.csv]
 * IN.csv has the model inputs as columns (a 'time' column, if present, is
 * ignored as an input and copied); each row is solved for x' = 0 (KINSOL +
 * KLU, settling-run fallback), starting from the previous row's solution.
 * OUT.csv: 'point' (row number), then every model output.  A row without a
 * steady state is reported (its residuals per state on stderr), written as
 * NaN-free by being left out, and makes the exit status 3.  Exit 1: bad input. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "tool.h"

int main(int argc, char **argv) {
    const char *model_path = NULL, *pts_path = NULL, *out_path = NULL, *states_path = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--points") && i + 1 < argc) pts_path = argv[++i];
        else if (!strcmp(argv[i], "--out") && i + 1 < argc) out_path = argv[++i];
        else if (!strcmp(argv[i], "--states-out") && i + 1 < argc) states_path = argv[++i];
        else if (argv[i][0] != '-' && !model_path) model_path = argv[i];
        else { fprintf(stderr, "usage: edl-steady MODEL --points IN.csv --out OUT.csv [--states-out S.csv]\n"); return 2; }
    }
    if (!model_path || !pts_path || !out_path) {
        fprintf(stderr, "usage: edl-steady MODEL --points IN.csv --out OUT.csv [--states-out S.csv]\n");
        return 2;
    }
    int rc = 1;
    edl_registry *reg = tool_registry();
    edl_model *m = edl_model_load(model_path, reg, &tool_log);
    edl_csv *pts = m ? edl_csv_load(pts_path, &tool_log) : NULL;
    edl_sim *s = pts ? edl_sim_create(m, NULL, &tool_log) : NULL;
    edl_csv_writer *w = NULL, *ws = NULL;
    double *row = NULL;
    if (!s) goto done;
    int ni = edl_model_ninputs(m), ny = edl_model_noutputs(m), n = edl_sim_nstates(s);
    int *col = malloc((size_t)(ni + 1) * sizeof(int));
    int bad = 0;
    for (int i = 0; i < ni; i++) {
        double def;
        col[i] = edl_csv_find(pts, edl_model_input_name(m, i));
        if (col[i] < 0 && !edl_model_input_default(m, i, &def)) {
            edl_csv_require(pts, edl_model_input_name(m, i), "a model input", &tool_log);
            bad = 1;
        }
    }
    if (bad) { free(col); goto done; }
    const char **names = malloc((size_t)(ny + n + 2) * sizeof *names);
    names[0] = "point";
    for (int i = 0; i < ny; i++) names[i + 1] = edl_model_output_name(m, i);
    w = edl_csv_writer_open(out_path, ny + 1, names, &tool_log);
    if (states_path) {
        for (int i = 0; i < n; i++) names[i + 1] = edl_sim_state_name(s, i);
        ws = edl_csv_writer_open(states_path, n + 1, names, &tool_log);
    }
    free(names);
    if (!w || (states_path && !ws)) { free(col); goto done; }
    row = malloc((size_t)(ny + n + 2) * sizeof(double));
    rc = 0;
    for (int r = 0; r < edl_csv_nrows(pts) && !tool_stop; r++) {
        for (int i = 0; i < ni; i++)
            if (col[i] >= 0) edl_sim_set_input_at(s, i, edl_csv_value(pts, r, col[i]));
        if (edl_sim_initialize(s, 0.0)) {
            fprintf(stderr, "edl-steady: %s:%d: no steady state at this point\n", pts_path, edl_csv_line(pts, r));
            rc = 3;
            continue;
        }
        const double *y = edl_sim_outputs(s);
        row[0] = r + 1;
        memcpy(row + 1, y, (size_t)ny * sizeof(double));
        edl_csv_writer_row(w, row);
        if (ws) {
            memcpy(row + 1, edl_sim_states(s), (size_t)n * sizeof(double));
            edl_csv_writer_row(ws, row);
        }
    }
    free(col);
done:
    if (w) edl_csv_writer_close(w);
    if (ws) edl_csv_writer_close(ws);
    free(row);
    edl_sim_free(s);
    edl_csv_free(pts);
    edl_model_free(m);
    edl_registry_free(reg);
    return rc;
}

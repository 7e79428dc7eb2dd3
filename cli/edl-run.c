/* edl-run — simulate a model over a cycle CSV (contract in DESIGN.md):
 *   edl-run MODEL --cycle IN.csv --out OUT.csv [--dt-out S] [--rtol R]
 *           [--atol A] [--fixed-step H] [--max-step H] [--t-end T]
 *           [--init FILE | --init-given] [--error-norm rms|max] [--max-order Q]
 *           [--jac-refresh-steps R | --jac-async-steps L] [--stats-json FILE] [--quiet]
 * --jac-refresh-steps R (fixed step): the Jacobian refreshed over R steps, a
 * share of its colours each step (default 1: all of it every step).
 * --jac-async-steps L (fixed step): the step's matrix made on a worker thread
 * every L steps (edl_sim_options.jac_async_steps).
 * Many runs:
 *   edl-run MODEL --cycles A.csv B.csv ... --out-dir DIR [--jobs N] [options]
 *   edl-run MODEL --design DOE.csv [--cycle C.csv] --out-dir DIR [--jobs N] [options]
 *   edl-run --jobs-file JOBS.csv --out-dir DIR [--jobs N] [options]
 * hand the whole command line to edl-batch beside this program: one edl-run
 * process per job, on every local core unless --jobs N.
 * Exit: 0 ok; 1 bad input (model, cycle, options); 2 usage; 3 no steady
 * state; 4 solver failure (results so far kept); 130 interrupted. */
#include <errno.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "tool.h"

typedef struct {
    edl_csv_writer *w;
    double *row;
    int n;
    double t0, t1, last_draw;
    int bar;
} sink;

static void draw_bar(sink *k, double t) {
    double f = (t - k->t0) / (k->t1 - k->t0 > 0 ? k->t1 - k->t0 : 1);
    if (f < k->last_draw + 0.01 && f < 1) return;
    k->last_draw = f;
    int w = 40, full = (int)(f * w + 0.5);
    fprintf(stderr, "\r[%.*s%*s] %5.1f%%  t = %.1f s", full, "########################################",
            w - full, "", 100 * f, t);
    fflush(stderr);
}

static int on_row(void *user, double t, const double *y, int ny) {
    sink *k = user;
    k->row[0] = t;
    memcpy(k->row + 1, y, (size_t)ny * sizeof(double));
    if (k->bar) draw_bar(k, t);
    return k->w ? edl_csv_writer_row(k->w, k->row) : 0;
}

static int write_stats(const char *path, const edl_sim *s, const char *model, const char *cycle,
                       int status) {
    edl_sim_stats st;
    edl_sim_get_stats(s, &st);
    json_t *o = json_pack("{s:s, s:s, s:f, s:f, s:f, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:i}",
                          "model", model, "cycle", cycle ? cycle : "", "wall_time_s", st.wall_time_s,
                          "sim_time_s", st.sim_time_s,
                          "real_time_factor", st.wall_time_s > 0 ? st.sim_time_s / st.wall_time_s : 0.0,
                          "steps", (json_int_t)st.steps, "rhs_evals", (json_int_t)st.rhs_evals,
                          "jac_evals", (json_int_t)st.jac_evals, "lin_setups", (json_int_t)st.lin_setups,
                          "klu_factorizations", (json_int_t)st.klu_factorizations,
                          "err_test_fails", (json_int_t)st.err_test_fails,
                          "nonlin_conv_fails", (json_int_t)st.nonlin_conv_fails,
                          "discards", (json_int_t)st.discards, "fixed_retries", (json_int_t)st.fixed_retries,
                          "async_waits", (json_int_t)st.async_waits, "dense_inversions", (json_int_t)st.dense_inversions,
                          "status", status);
    json_object_set_new(o, "nstates", json_integer(edl_sim_nstates(s)));
    json_object_set_new(o, "jacobian_colors", json_integer(edl_sim_ncolors(s)));
    int rc = json_dump_file(o, path, JSON_INDENT(2));
    json_decref(o);
    return rc;
}

/* A list of runs (--cycles, --design, --jobs-file) is edl-batch's job: it
 * starts one edl-run per job (this program, named in EDL_RUN) and gathers
 * their summary.  Returns 0 when argv asks for none; else does not return
 * unless edl-batch cannot be started (then 2, reported). */
static int run_many(int argc, char **argv) {
    int many = 0;
    for (int i = 1; i < argc && !many; i++)
        many = !strcmp(argv[i], "--cycles") || !strcmp(argv[i], "--design") || !strcmp(argv[i], "--jobs-file");
    if (!many) return 0;
    char self[4096], batch[4096 + 16];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) {
        tool_fail("edl-run", "a list of runs goes through edl-batch, but this program's path is unknown (%s)",
                  strerror(errno));
        return 2;
    }
    self[n] = '\0';
    const char *slash = strrchr(self, '/');
    snprintf(batch, sizeof batch, "%.*sedl-batch", (int)(slash - self + 1), self);
    setenv("EDL_RUN", self, 1);
    argv[0] = batch;
    execv(batch, argv);
    tool_fail("edl-run", "a list of runs goes through edl-batch: cannot start %s (%s)", batch, strerror(errno));
    return 2;
}

static void usage(void) {
    fprintf(stderr,
            "usage: edl-run MODEL --cycle IN.csv --out OUT.csv [--dt-out S] [--rtol R] [--atol A]\n"
            "               [--fixed-step H] [--max-step H] [--t-end T] [--init FILE | --init-given]\n"
            "               [--error-norm rms|max] [--max-order Q] [--jac-refresh-steps R | --jac-async-steps L]\n"
            "               [--trace-coupling auto|full] [--stats-json FILE] [--quiet]\n"
            "       edl-run MODEL --cycles A.csv B.csv ... | --design DOE.csv [--cycle C.csv] --out-dir DIR\n"
            "               [--jobs N] [options]   (many runs on all local cores: edl-batch)\n");
}

int main(int argc, char **argv) {
    const char *model_path = NULL, *cycle_path = NULL, *out_path = NULL, *stats_path = NULL,
               *init_path = NULL;
    double dt_out = 0.1, t_end = 0;
    int quiet = 0;
    edl_sim_options o;
    edl_sim_options_default(&o);
    int many = run_many(argc, argv);
    if (many) return many;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
#define NEXT_D(var) do { if (!has) { usage(); return 2; } char *e_; var = strtod(argv[++i], &e_); if (*e_) { tool_fail("edl-run", "%s: expected a number, got '%s'", a, argv[i]); return 2; } } while (0)
        if (!strcmp(a, "--cycle") && has) cycle_path = argv[++i];
        else if (!strcmp(a, "--out") && has) out_path = argv[++i];
        else if (!strcmp(a, "--stats-json") && has) stats_path = argv[++i];
        else if (!strcmp(a, "--init") && has) { init_path = argv[++i]; o.init = EDL_INIT_GIVEN; }
        else if (!strcmp(a, "--init-given")) o.init = EDL_INIT_GIVEN;
        else if (!strcmp(a, "--dt-out")) NEXT_D(dt_out);
        else if (!strcmp(a, "--rtol")) NEXT_D(o.rtol);
        else if (!strcmp(a, "--atol")) NEXT_D(o.atol);
        else if (!strcmp(a, "--fixed-step")) NEXT_D(o.fixed_step);
        else if (!strcmp(a, "--max-step")) NEXT_D(o.max_step);
        else if (!strcmp(a, "--t-end")) NEXT_D(t_end);
        else if (!strcmp(a, "--jac-refresh-steps") || !strcmp(a, "--jac-async-steps")) {
            double r = 0;
            NEXT_D(r);
            if (!(r >= 1 && r <= 1e6) || r != (int)r) {
                tool_fail("edl-run", "%s: expected an integer >= 1, got '%s'", a, argv[i]);
                return 2;
            }
            if (!strcmp(a, "--jac-refresh-steps")) o.jac_refresh_steps = (int)r;
            else o.jac_async_steps = (int)r;
        }
        else if (!strcmp(a, "--error-norm") && has) {
            const char *v = argv[++i];
            if (!strcmp(v, "rms")) o.error_norm = EDL_NORM_RMS;
            else if (!strcmp(v, "max")) o.error_norm = EDL_NORM_MAX;
            else { tool_fail("edl-run", "--error-norm: expected 'rms' or 'max', got '%s'", v); return 2; }
        } else if (!strcmp(a, "--trace-coupling") && has) {
            const char *v = argv[++i];
            if (!strcmp(v, "auto")) o.trace_coupling = EDL_TRACE_AUTO;
            else if (!strcmp(v, "full")) o.trace_coupling = EDL_TRACE_FULL;
            else { tool_fail("edl-run", "--trace-coupling: expected 'auto' or 'full', got '%s'", v); return 2; }
        } else if (!strcmp(a, "--max-order") && has) {
            char *e_;
            long q = strtol(argv[++i], &e_, 10);
            if (*e_ || q < 1 || q > 5) { tool_fail("edl-run", "--max-order: expected 1..5, got '%s'", argv[i]); return 2; }
            o.max_order = (int)q;
        }
        else if (!strcmp(a, "--quiet")) quiet = 1;
        else if (!strcmp(a, "-h") || !strcmp(a, "--help")) { usage(); return 0; }
        else if (a[0] != '-' && !model_path) model_path = a;
        else { tool_fail("edl-run", "unknown argument '%s'", a); usage(); return 2; }
    }
    if (!model_path || !cycle_path || !out_path) { usage(); return 2; }
    if (!(dt_out > 0) || !(o.rtol > 0) || !(o.atol > 0) || o.fixed_step < 0) {
        tool_fail("edl-run", "--dt-out, --rtol and --atol must be > 0, --fixed-step >= 0");
        return 2;
    }
    tool_catch_signals();
    int rc = 1;
    edl_registry *reg = tool_registry();
    edl_model *m = edl_model_load(model_path, reg, &tool_log);
    edl_csv *cyc = m ? edl_csv_load(cycle_path, &tool_log) : NULL;
    edl_sim *s = cyc ? edl_sim_create(m, &o, &tool_log) : NULL;
    sink k = {0};
    if (!s || edl_sim_bind_cycle(s, cyc)) goto done;
    if (init_path && edl_sim_load_states(s, init_path)) goto done;
    double t0 = edl_csv_col(cyc, 0)[0];
    if (edl_sim_initialize(s, t0)) { rc = 3; goto done; }
    int ny = edl_model_noutputs(m);
    const char **names = malloc((size_t)(ny + 1) * sizeof *names);
    names[0] = "time";
    for (int i = 0; i < ny; i++) names[i + 1] = edl_model_output_name(m, i);
    k.w = edl_csv_writer_open(out_path, ny + 1, names, &tool_log);
    free(names);
    if (!k.w) goto done;
    k.row = malloc((size_t)(ny + 1) * sizeof(double));
    k.n = ny;
    k.t0 = t0;
    k.t1 = t_end > 0 ? t_end : edl_csv_col(cyc, 0)[edl_csv_nrows(cyc) - 1];
    k.last_draw = -1;
    k.bar = !quiet && isatty(2);
    int r = edl_sim_run(s, dt_out, t_end, on_row, &k, &tool_stop);
    if (k.bar) fputc('\n', stderr);
    if (r == 0) {
        rc = 0;
        if (!quiet) {
            edl_sim_stats st;
            edl_sim_get_stats(s, &st);
            fprintf(stderr, "edl-run: %s: %.1f s simulated in %.3f s (%.0fx real time), %ld steps; results in %s\n",
                    edl_model_name(m), st.sim_time_s, st.wall_time_s,
                    st.wall_time_s > 0 ? st.sim_time_s / st.wall_time_s : 0.0, st.steps, out_path);
        }
    } else if (r == 1) {
        tool_fail("edl-run", "interrupted at t = %.6g s; results up to there are in %s", edl_sim_time(s), out_path);
        rc = 130;
    } else {
        tool_fail("edl-run", "run failed at t = %.6g s; results up to there are in %s", edl_sim_time(s), out_path);
        rc = 4;
    }
done:
    if (k.w && edl_csv_writer_close(k.w)) rc = rc ? rc : 1;
    if (s && stats_path) write_stats(stats_path, s, model_path, cycle_path, rc);
    free(k.row);
    edl_sim_free(s);
    edl_csv_free(cyc);
    edl_model_free(m);
    edl_registry_free(reg);
    return rc;
}

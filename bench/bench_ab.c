/* bench/bench_ab.c — two builds of EDL timed against each other in one
 * process, for changes too small for wall time on a shared machine:
 *
 *   bench_ab BUILD_A BUILD_B MODEL --cycle IN.csv [--t-end T] [--chunk S] [--rounds N]
 *            [--rtol R] [--atol A] [--error-norm rms|max] [--max-order Q]
 *
 * Each BUILD is a build directory (lib/libedl.so, plugins/).  Its libedl is
 * opened with dlopen(RTLD_LOCAL), so the two libraries and their plugin sets
 * sit side by side in the process with their own symbols (a path opened
 * twice is one library: A against A measures the method's own noise).  Both
 * simulate the same model and cycle with the same options, advanced in
 * alternating chunks of S seconds of cycle time (edl_sim_advance, no output
 * rows), the order of the two swapped every chunk; what the machine does to
 * one chunk it does to its neighbour.  Each round simulates t0 .. T from a
 * fresh simulation pair; the figure of a round is the ratio of the thread
 * CPU times B / A, and the median over the rounds is printed with the
 * ratios (JSON on stdout).  Both builds must share this header's ABI
 * (edl_sim_options); results may differ in their last bits, so the two runs
 * take about, not exactly, the same steps (their counts are printed).
 *
 * Exit status: 0, 1 on a build or model that does not load or a run that
 * fails, 2 on usage. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "edl/csv.h"
#include "edl/log.h"
#include "edl/model.h"
#include "edl/registry.h"
#include "edl/sim.h"

/* The API of one build, looked up in its own libedl. */
typedef struct {
    edl_log log;
    edl_registry *(*registry_create)(edl_log *);
    int (*registry_load_dir)(edl_registry *, const char *);
    edl_model *(*model_load)(const char *, const edl_registry *, edl_log *);
    edl_csv *(*csv_load)(const char *, edl_log *);
    const double *(*csv_col)(const edl_csv *, int);
    int (*csv_nrows)(const edl_csv *);
    void (*options_default)(edl_sim_options *);
    edl_sim *(*sim_create)(const edl_model *, const edl_sim_options *, edl_log *);
    int (*bind_cycle)(edl_sim *, const edl_csv *);
    int (*initialize)(edl_sim *, double);
    int (*advance)(edl_sim *, double);
    void (*stats)(const edl_sim *, edl_sim_stats *);
    void (*sim_free)(edl_sim *);
    edl_model *m;
    edl_csv *cyc;
} build;

static double thread_cpu(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

#define LOOKUP(b, h, field, name) ((*(void **)&(b)->field = dlsym(h, name)) != NULL)

/* The build in dir with the model and cycle loaded; 0 ok, -1 (printed). */
static int open_build(build *b, const char *dir, const char *model, const char *cycle) {
    char path[4096];
    snprintf(path, sizeof path, "%s/lib/libedl.so", dir);
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        fprintf(stderr, "bench_ab: %s\n", dlerror());
        return -1;
    }
    void (*to_stderr)(void *, edl_log_level, const char *) = NULL;
    *(void **)&to_stderr = dlsym(h, "edl_log_stderr");
    int ok = to_stderr && LOOKUP(b, h, registry_create, "edl_registry_create") &&
             LOOKUP(b, h, registry_load_dir, "edl_registry_load_dir") && LOOKUP(b, h, model_load, "edl_model_load") &&
             LOOKUP(b, h, csv_load, "edl_csv_load") && LOOKUP(b, h, csv_col, "edl_csv_col") &&
             LOOKUP(b, h, csv_nrows, "edl_csv_nrows") && LOOKUP(b, h, options_default, "edl_sim_options_default") &&
             LOOKUP(b, h, sim_create, "edl_sim_create") && LOOKUP(b, h, bind_cycle, "edl_sim_bind_cycle") &&
             LOOKUP(b, h, initialize, "edl_sim_initialize") && LOOKUP(b, h, advance, "edl_sim_advance") &&
             LOOKUP(b, h, stats, "edl_sim_get_stats") && LOOKUP(b, h, sim_free, "edl_sim_free");
    if (!ok) {
        fprintf(stderr, "bench_ab: %s lacks a function of the API\n", path);
        return -1;
    }
    b->log = (edl_log){to_stderr, NULL, 0};
    edl_registry *reg = b->registry_create(&b->log);
    snprintf(path, sizeof path, "%s/plugins", dir);
    if (!reg || b->registry_load_dir(reg, path) < 0) {
        fprintf(stderr, "bench_ab: no plugins in %s\n", path);
        return -1;
    }
    b->m = b->model_load(model, reg, &b->log);
    b->cyc = b->m ? b->csv_load(cycle, &b->log) : NULL;
    if (!b->cyc) {
        fprintf(stderr, "bench_ab: %s: cannot load %s with %s\n", dir, model, cycle);
        return -1;
    }
    return 0;
}

static int cmp_d(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv) {
    const char *dirs[2] = {NULL, NULL}, *model = NULL, *cycle = NULL;
    double t_end = 0, chunk = 5.0;
    int rounds = 5, ndir = 0;
    edl_sim_options o;
    int rtol_set = 0, atol_set = 0, norm = -1, order = -1;
    double rtol = 0, atol = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
        if (!strcmp(a, "--cycle") && has) cycle = argv[++i];
        else if (!strcmp(a, "--t-end") && has) t_end = atof(argv[++i]);
        else if (!strcmp(a, "--chunk") && has) chunk = atof(argv[++i]);
        else if (!strcmp(a, "--rounds") && has) rounds = atoi(argv[++i]);
        else if (!strcmp(a, "--rtol") && has) rtol = atof(argv[++i]), rtol_set = 1;
        else if (!strcmp(a, "--atol") && has) atol = atof(argv[++i]), atol_set = 1;
        else if (!strcmp(a, "--error-norm") && has) norm = !strcmp(argv[++i], "max") ? EDL_NORM_MAX : EDL_NORM_RMS;
        else if (!strcmp(a, "--max-order") && has) order = atoi(argv[++i]);
        else if (a[0] != '-' && ndir < 2) dirs[ndir++] = a;
        else if (a[0] != '-' && !model) model = a;
        else {
            fprintf(stderr, "bench_ab: unknown or incomplete argument '%s'\n", a);
            return 2;
        }
    }
    if (ndir < 2 || !model || !cycle || !(chunk > 0) || rounds < 1) {
        fprintf(stderr, "usage: bench_ab BUILD_A BUILD_B MODEL --cycle IN.csv [--t-end T] [--chunk S] [--rounds N]\n"
                        "                [--rtol R] [--atol A] [--error-norm rms|max] [--max-order Q]\n");
        return 2;
    }
    build b[2];
    memset(b, 0, sizeof b);
    for (int k = 0; k < 2; k++)
        if (open_build(&b[k], dirs[k], model, cycle)) return 1;
    b[0].options_default(&o);
    if (rtol_set) o.rtol = rtol;
    if (atol_set) o.atol = atol;
    if (norm >= 0) o.error_norm = (edl_error_norm)norm;
    if (order >= 0) o.max_order = order;
    double t0 = b[0].csv_col(b[0].cyc, 0)[0];
    double t1 = t_end > t0 ? t_end : b[0].csv_col(b[0].cyc, 0)[b[0].csv_nrows(b[0].cyc) - 1];
    double *ratio = malloc((size_t)rounds * sizeof(double)), cpu[2] = {0, 0};
    long steps[2] = {0, 0};
    for (int r = 0; r < rounds; r++) {
        edl_sim *s[2];
        double sum[2] = {0, 0};
        for (int k = 0; k < 2; k++) {
            s[k] = b[k].sim_create(b[k].m, &o, &b[k].log);
            if (!s[k] || b[k].bind_cycle(s[k], b[k].cyc) || b[k].initialize(s[k], t0)) {
                fprintf(stderr, "bench_ab: %s: no simulation of %s\n", dirs[k], model);
                return 1;
            }
        }
        int q = 0;
        for (double t = t0; t < t1; q++) {
            double tn = t + chunk < t1 ? t + chunk : t1;
            for (int j = 0; j < 2; j++) {
                int k = (q + r) & 1 ? 1 - j : j;
                double c0 = thread_cpu();
                if (b[k].advance(s[k], tn)) {
                    fprintf(stderr, "bench_ab: %s: the run failed before t = %g s\n", dirs[k], tn);
                    return 1;
                }
                sum[k] += thread_cpu() - c0;
            }
            t = tn;
        }
        for (int k = 0; k < 2; k++) {
            edl_sim_stats st;
            b[k].stats(s[k], &st);
            steps[k] = st.steps;
            cpu[k] += sum[k];
            b[k].sim_free(s[k]);
        }
        ratio[r] = sum[1] / sum[0];
    }
    printf("{\"a\": \"%s\", \"b\": \"%s\", \"model\": \"%s\", \"t0\": %g, \"t1\": %g, \"chunk\": %g,\n", dirs[0], dirs[1],
           model, t0, t1, chunk);
    printf(" \"steps_a\": %ld, \"steps_b\": %ld, \"cpu_a_s\": %.6g, \"cpu_b_s\": %.6g, \"ratios\": [", steps[0], steps[1],
           cpu[0], cpu[1]);
    for (int r = 0; r < rounds; r++) printf("%s%.4f", r ? ", " : "", ratio[r]);
    qsort(ratio, (size_t)rounds, sizeof(double), cmp_d);
    double med = rounds % 2 ? ratio[rounds / 2] : 0.5 * (ratio[rounds / 2 - 1] + ratio[rounds / 2]);
    printf("], \"median_b_over_a\": %.4f}\n", med);
    free(ratio);
    return 0;
}

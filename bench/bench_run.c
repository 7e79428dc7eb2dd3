/* bench/bench_run.c — one benchmark run of a model over a cycle, through the
 * C API, with the figures `make bench` needs (bench/run.py drives it):
 *
 *   bench_run MODEL --cycle IN.csv [--rtol R] [--atol A] [--error-norm rms|max] [--max-order Q]
 *             [--fixed-step H] [--jac-refresh-steps R] [--jac-async-steps L] [--max-step H] [--dt-out S] [--t-end T] [--init-given]
 *             [--warm-start T] [--reps N] [--pace [--pace-poll]] [--out OUT.csv] [--json FILE]
 *             [--steps-out STEPS.csv]
 *
 * Variable step: edl_sim_run with a row callback that copies the outputs into
 * memory allocated before the run (no I/O in the timed part).
 * Fixed step: edl_sim_advance one step H at a time, each step timed with
 * CLOCK_MONOTONIC into a preallocated array (percentiles in the JSON), and
 * with the thread's CPU clock read outside that interval (its time includes
 * about one read of that clock, a system call);
 * outputs every dt_out between steps, outside the step times.  --pace: each
 * step starts at its real time, waited for by edl_sim_wait_until with the
 * model kept warm, as a hard real-time loop built on EDL waits for its tick;
 * --pace-poll: by polling the clock alone.
 * --steps-out: every step's times (wall, thread CPU, and their minima over
 * --reps) in a CSV, to see which steps make the tail.
 *
 * Allocation check: this executable defines malloc/calloc/realloc/free (and
 * the aligned forms) over glibc's __libc_* entries, so every allocation of
 * libedl, the plugins, SUNDIALS and KLU passes through it; the counter is
 * armed only around the steps (fixed step) or the whole run (variable step).
 *
 * The outputs are written after the run with %.17g (exact round trip): two
 * runs are identical bit for bit iff their OUT files are byte for byte.
 * JSON: wall and CPU time of initialisation and run, the solver statistics,
 * allocations, step-time percentiles (fixed step), ru_maxrss. */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include "edl/sim.h"

/* ---- allocation counter ---------------------------------------------------- */
#include "../tests/c/alloc_count.h"

/* ---- clocks ------------------------------------------------------------------ */
static double clk(clockid_t id) {
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
static double wall(void) { return clk(CLOCK_MONOTONIC); }
static double cpu(void) { return clk(CLOCK_PROCESS_CPUTIME_ID); }

static void log_stderr(void *user, edl_log_level lv, const char *msg) {
    (void)user;
    if (lv >= EDL_LOG_WARNING) fprintf(stderr, "bench_run: %s\n", msg);
}

/* ---- output rows in memory ------------------------------------------------------ */
typedef struct { double *v; long n, cap; int ny; } rows;
static int on_row(void *user, double t, const double *y, int ny) {
    rows *r = user;
    if (r->n >= r->cap) return 0; /* sized for the run: never reached */
    double *d = r->v + (size_t)r->n * (ny + 1);
    d[0] = t;
    memcpy(d + 1, y, (size_t)ny * sizeof(double));
    r->n++;
    return 0;
}

/* Peak resident set of this program (VmHWM): unlike ru_maxrss it does not
 * include the image of the parent that forked us before the exec. */
static long vm_hwm_kb(void) {
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kb = -1;
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, "VmHWM:", 6)) kb = atol(line + 6);
    if (f) fclose(f);
    return kb;
}

static int cmp_d(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}
static double pct(const double *sorted, long n, double p) {
    if (n <= 0) return 0;
    long k = (long)ceil(p / 100.0 * (double)n) - 1;
    if (k < 0) k = 0;
    if (k >= n) k = n - 1;
    return sorted[k];
}

static void usage(void) {
    fprintf(stderr, "usage: bench_run MODEL --cycle IN.csv [--rtol R] [--atol A] [--error-norm rms|max] [--max-order Q]\n"
                    "                 [--fixed-step H] [--jac-refresh-steps R] [--jac-async-steps L] [--max-step H]\n"
                    "                 [--dt-out S] [--t-end T] [--init-given] [--warm-start T] [--reps N] [--pace [--pace-poll]]\n"
                    "                 [--out OUT.csv] [--json FILE] [--steps-out STEPS.csv]\n");
}

/* One fixed-step run from the simulation's current time to t1, step by step
 * through edl_sim_advance; step times into tw/tc (wall, thread CPU), rows
 * every dt_out.  Returns the solver status; *nsteps, *allocs set. */
/* --pace: each step starts at its real time (t0 + k H after the first),
 * waited for on this thread as a hard real-time loop on a core of its own
 * would (edl_sim_wait_until: warm, or polling alone with --pace-poll);
 * steps that end after the next one is due are overruns. */
static int pace, pace_poll;
static long overruns, warm_evals;

static int run_fixed(edl_sim *s, double h, double t1, double dt_out, rows *r, double *tw, double *tc, long *nsteps,
                     long *allocs) {
    int ny = r->ny, rc = 0;
    double t0 = edl_sim_time(s);
    on_row(r, t0, edl_sim_outputs(s), ny);
    double next_out = t0 + dt_out;
    double tol = 1e-9 * h + 4e-12 * (fabs(t1) + 1); /* edl_sim_advance's own end tolerance is 1e-12 (|t|+1) */
    long kmax = (long)ceil((t1 - t0) / h - 1e-9), k = 0, n = 0;
    /* rows every per_row steps when dt_out is a multiple of h: the sum of the
     * steps drifts from t0 + k h by rounding, a step count does not */
    long per_row = fabs(dt_out / h - floor(dt_out / h + 0.5)) < 1e-9 ? (long)floor(dt_out / h + 0.5) : 0;
    alloc_count = 0;
    double due = 0;
    while (!rc && k < kmax && edl_sim_time(s) < t1 - tol) {
        double target = edl_sim_time(s) + h; /* one step of exactly h, as edl_sim_run takes them */
        if (target > t1) target = t1;
        /* the first step sets the solver up (allocates): outside the count and the times */
        if (k == 1) { alloc_armed = 1; alloc_count = 0; }
        if (pace && k >= 1) warm_evals += edl_sim_wait_until(s, due, !pace_poll);
        /* the wall clock (vDSO, 40 ns) innermost: the thread CPU clock is a
         * system call (1.2 us on this project's KVM machines), which inside
         * the wall interval added 1.9-2.2 us to every step's time */
        double ac = clk(CLOCK_THREAD_CPUTIME_ID), a = wall();
        rc = edl_sim_advance(s, target);
        double b = wall(), bc = clk(CLOCK_THREAD_CPUTIME_ID);
        if (pace) {
            due = (k >= 1 ? due : a) + h;
            if (k >= 1 && b > due) overruns++;
        }
        if (k >= 1) { tw[n] = b - a; tc[n++] = bc - ac; }
        k++;
        if (per_row > 0 ? k % per_row == 0 : edl_sim_time(s) >= next_out - tol) {
            int armed = alloc_armed;
            alloc_armed = 0; /* output rows are not steps */
            on_row(r, edl_sim_time(s), edl_sim_outputs(s), ny);
            next_out += dt_out;
            alloc_armed = armed;
        }
    }
    alloc_armed = 0;
    *allocs = alloc_count;
    *nsteps = n;
    return rc;
}

static edl_sim *new_sim(const edl_model *m, const edl_csv *cyc, const edl_sim_options *o, edl_log *lg) {
    edl_sim *s = edl_sim_create(m, o, lg);
    if (s && edl_sim_bind_cycle(s, cyc)) { edl_sim_free(s); s = NULL; }
    return s;
}

int main(int argc, char **argv) {
    const char *model_path = NULL, *cycle_path = NULL, *out_path = NULL, *json_path = NULL, *steps_path = NULL;
    double dt_out = 0.1, t_end = 0, warm = 0;
    int reps = 1;
    edl_sim_options o;
    edl_sim_options_default(&o);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
        if (!strcmp(a, "--cycle") && has) cycle_path = argv[++i];
        else if (!strcmp(a, "--out") && has) out_path = argv[++i];
        else if (!strcmp(a, "--json") && has) json_path = argv[++i];
        else if (!strcmp(a, "--steps-out") && has) steps_path = argv[++i];
        else if (!strcmp(a, "--rtol") && has) o.rtol = atof(argv[++i]);
        else if (!strcmp(a, "--atol") && has) o.atol = atof(argv[++i]);
        else if (!strcmp(a, "--fixed-step") && has) o.fixed_step = atof(argv[++i]);
        else if (!strcmp(a, "--max-step") && has) o.max_step = atof(argv[++i]);
        else if (!strcmp(a, "--jac-refresh-steps") && has) o.jac_refresh_steps = atoi(argv[++i]);
        else if (!strcmp(a, "--jac-async-steps") && has) o.jac_async_steps = atoi(argv[++i]);
        else if (!strcmp(a, "--error-norm") && has) o.error_norm = !strcmp(argv[++i], "max") ? EDL_NORM_MAX : EDL_NORM_RMS;
        else if (!strcmp(a, "--max-order") && has) o.max_order = atoi(argv[++i]);
        else if (!strcmp(a, "--trace-coupling") && has) o.trace_coupling = !strcmp(argv[++i], "full") ? EDL_TRACE_FULL : EDL_TRACE_AUTO;
        else if (!strcmp(a, "--dt-out") && has) dt_out = atof(argv[++i]);
        else if (!strcmp(a, "--t-end") && has) t_end = atof(argv[++i]);
        else if (!strcmp(a, "--warm-start") && has) warm = atof(argv[++i]);
        else if (!strcmp(a, "--reps") && has) reps = atoi(argv[++i]);
        else if (!strcmp(a, "--pace")) pace = 1;
        else if (!strcmp(a, "--pace-poll")) pace_poll = 1;
        else if (!strcmp(a, "--init-given")) o.init = EDL_INIT_GIVEN;
        else if (a[0] != '-' && !model_path) model_path = a;
        else { usage(); return 2; }
    }
    if (!model_path || !cycle_path || !(dt_out > 0) || reps < 1) { usage(); return 2; }
    edl_log lg = {log_stderr, NULL, 0};
    double w_load = wall();
    edl_registry *reg = edl_registry_create(&lg);
    if (reg) edl_registry_load_default(reg);
    edl_model *m = reg ? edl_model_load(model_path, reg, &lg) : NULL;
    edl_csv *cyc = m ? edl_csv_load(cycle_path, &lg) : NULL;
    edl_sim *s = cyc ? new_sim(m, cyc, &o, &lg) : NULL;
    if (!s) { fprintf(stderr, "bench_run: cannot set up %s\n", model_path); return 1; }
    w_load = wall() - w_load;
    double t0 = edl_csv_col(cyc, 0)[0];
    double t1 = t_end > 0 ? t_end : edl_csv_col(cyc, 0)[edl_csv_nrows(cyc) - 1];
    /* --warm-start T: a CVODE run (rtol = atol = 1e-6) from t0 to T gives the
     * states the measured run starts from at T (as a HIL bench starts from a
     * settled engine, not from a model file's guesses) */
    double *xw = NULL;
    int n = edl_sim_nstates(s);
    if (warm > t0) {
        edl_sim_options ow;
        edl_sim_options_default(&ow);
        ow.init = o.init;
        edl_sim *sw = new_sim(m, cyc, &ow, &lg);
        if (!sw || edl_sim_initialize(sw, t0) || edl_sim_advance(sw, warm)) {
            fprintf(stderr, "bench_run: warm-start run to %g s failed\n", warm);
            return 3;
        }
        xw = malloc((size_t)n * sizeof(double));
        memcpy(xw, edl_sim_states(sw), (size_t)n * sizeof(double));
        edl_sim_free(sw);
        t0 = warm;
        o.init = EDL_INIT_GIVEN;
        edl_sim_free(s);
        s = new_sim(m, cyc, &o, &lg);
    }
    if (xw) memcpy(edl_sim_states(s), xw, (size_t)n * sizeof(double));
    double w_init = wall(), c_init = cpu();
    if (edl_sim_initialize(s, t0)) { fprintf(stderr, "bench_run: no initial state for %s\n", model_path); return 3; }
    w_init = wall() - w_init;
    c_init = cpu() - c_init;

    int ny = edl_model_noutputs(m);
    rows r = {0}, r2 = {0};
    r.ny = r2.ny = ny;
    r.cap = r2.cap = (long)((t1 - t0) / dt_out) + 3;
    r.v = malloc((size_t)r.cap * (ny + 1) * sizeof(double));
    /* touch the memory the run will use (no page faults in the timed part) */
    memset(r.v, 0, (size_t)r.cap * (ny + 1) * sizeof(double));
    long nsteps_max = o.fixed_step > 0 ? (long)ceil((t1 - t0) / o.fixed_step) + 2 : 0;
    double *step_t = nsteps_max ? calloc((size_t)nsteps_max, sizeof(double)) : NULL;
    double *step_c = nsteps_max ? calloc((size_t)nsteps_max, sizeof(double)) : NULL; /* thread CPU time */
    double *min_t = NULL, *min_c = NULL, *rep_t = NULL, *rep_c = NULL;
    long nsteps = 0;
    int rc = 0, identical_in_process = -1;
    long allocs_in_steps = -1, allocs_run = 0;
    double w_run, c_run;
    if (o.fixed_step > 0) {
        double w = wall(), c = cpu();
        rc = run_fixed(s, o.fixed_step, t1, dt_out, &r, step_t, step_c, &nsteps, &allocs_in_steps);
        w_run = wall() - w;
        c_run = cpu() - c;
        /* --reps N: the same run N - 1 more times in this process; the step
         * work is the same every time, so the minimum per step over the
         * repetitions is the step's own cost without what the machine did
         * meanwhile (preemption, interrupts, other processes' cache use) */
        if (reps > 1 && !rc) {
            min_t = malloc((size_t)nsteps_max * sizeof(double));
            min_c = malloc((size_t)nsteps_max * sizeof(double));
            rep_t = malloc((size_t)nsteps_max * sizeof(double));
            rep_c = malloc((size_t)nsteps_max * sizeof(double));
            memcpy(min_t, step_t, (size_t)nsteps * sizeof(double));
            memcpy(min_c, step_c, (size_t)nsteps * sizeof(double));
            r2.v = malloc((size_t)r2.cap * (ny + 1) * sizeof(double));
            identical_in_process = 1;
            for (int q = 1; q < reps; q++) {
                edl_sim *s2 = new_sim(m, cyc, &o, &lg);
                if (xw) memcpy(edl_sim_states(s2), xw, (size_t)n * sizeof(double));
                long n2 = 0, al2 = 0;
                r2.n = 0;
                if (!s2 || edl_sim_initialize(s2, t0) ||
                    run_fixed(s2, o.fixed_step, t1, dt_out, &r2, rep_t, rep_c, &n2, &al2) || n2 != nsteps) {
                    identical_in_process = 0;
                    edl_sim_free(s2);
                    break;
                }
                for (long k = 0; k < nsteps; k++) {
                    if (rep_t[k] < min_t[k]) min_t[k] = rep_t[k];
                    if (rep_c[k] < min_c[k]) min_c[k] = rep_c[k];
                }
                if (r2.n != r.n || memcmp(r.v, r2.v, (size_t)r.n * (ny + 1) * sizeof(double))) identical_in_process = 0;
                if (al2 > allocs_in_steps) allocs_in_steps = al2;
                edl_sim_free(s2);
            }
        }
    } else {
        alloc_count = 0;
        alloc_armed = 1;
        double w = wall(), c = cpu();
        rc = edl_sim_run(s, dt_out, t1, on_row, &r, NULL);
        w_run = wall() - w;
        c_run = cpu() - c;
        alloc_armed = 0;
        allocs_run = alloc_count;
    }
    edl_sim_stats st;
    edl_sim_get_stats(s, &st);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    long hwm = vm_hwm_kb();

    if (steps_path && nsteps > 0) {
        FILE *f = fopen(steps_path, "w");
        if (!f) { perror(steps_path); return 1; }
        fputs("step,step_us,step_cpu_us,step_us_min,step_cpu_us_min\n", f);
        for (long q = 0; q < nsteps; q++)
            fprintf(f, "%ld,%.4f,%.4f,%.4f,%.4f\n", q, 1e6 * step_t[q], 1e6 * step_c[q], 1e6 * (min_t ? min_t : step_t)[q],
                    1e6 * (min_c ? min_c : step_c)[q]);
        fclose(f);
    }
    if (out_path) {
        FILE *f = fopen(out_path, "w");
        if (!f) { perror(out_path); return 1; }
        fputs("time", f);
        for (int i = 0; i < ny; i++) fprintf(f, ",%s", edl_model_output_name(m, i));
        fputc('\n', f);
        for (long q = 0; q < r.n; q++) {
            const double *d = r.v + (size_t)q * (ny + 1);
            for (int i = 0; i <= ny; i++) fprintf(f, i ? ",%.17g" : "%.17g", d[i]);
            fputc('\n', f);
        }
        fclose(f);
    }
    const int *cp, *ri;
    int nnz = edl_sim_pattern(s, &cp, &ri);
    FILE *j = json_path ? fopen(json_path, "w") : stdout;
    if (!j) { perror(json_path); return 1; }
    fprintf(j, "{\"model\": \"%s\", \"cycle\": \"%s\", \"status\": %d,\n", model_path, cycle_path, rc);
    fprintf(j, " \"mode\": \"%s\", \"rtol\": %g, \"atol\": %g, \"error_norm\": \"%s\", \"max_order\": %d, \"fixed_step\": %g,\n"
               " \"jac_refresh_steps\": %d, \"jac_async_steps\": %d, \"trace_coupling\": \"%s\", \"dt_out\": %g,\n",
            o.fixed_step > 0 ? "fixed" : "cvode", o.rtol, o.atol, o.error_norm == EDL_NORM_MAX ? "max" : "rms",
            o.max_order ? o.max_order : 5, o.fixed_step, o.jac_refresh_steps, o.jac_async_steps,
            o.trace_coupling == EDL_TRACE_FULL ? "full" : "auto", dt_out);
    const int *ncp, *nri;
    fprintf(j, " \"nstates\": %d, \"jacobian_nnz\": %d, \"newton_nnz\": %d, \"jacobian_colors\": %d, \"noutputs\": %d,\n",
            edl_sim_nstates(s), nnz, edl_sim_newton_pattern(s, &ncp, &nri), edl_sim_ncolors(s), ny);
    fprintf(j, " \"t0\": %.17g, \"t1\": %.17g, \"sim_time_s\": %.17g, \"rows\": %ld,\n", t0, t1, st.sim_time_s, r.n);
    fprintf(j, " \"load_wall_s\": %.9g, \"init_wall_s\": %.9g, \"init_cpu_s\": %.9g,\n", w_load, w_init, c_init);
    fprintf(j, " \"wall_time_s\": %.9g, \"cpu_time_s\": %.9g, \"real_time_factor\": %.9g,\n", w_run, c_run,
            w_run > 0 ? (t1 - t0) / w_run : 0.0);
    fprintf(j, " \"steps\": %ld, \"rhs_evals\": %ld, \"jac_evals\": %ld, \"lin_setups\": %ld, "
               "\"klu_factorizations\": %ld, \"err_test_fails\": %ld, \"nonlin_conv_fails\": %ld, \"discards\": %ld, \"fixed_retries\": %ld, \"async_waits\": %ld, \"dense_inversions\": %ld,\n",
            st.steps, st.rhs_evals, st.jac_evals, st.lin_setups, st.klu_factorizations, st.err_test_fails,
            st.nonlin_conv_fails, st.discards, st.fixed_retries, st.async_waits, st.dense_inversions);
    fprintf(j, " \"allocs_run\": %ld, \"allocs_in_steps\": %ld, \"reps_in_process\": %d, "
               "\"identical_in_process\": %d, \"warm_start\": %g, \"paced\": %d, \"pace_wait\": \"%s\", "
               "\"warm_evals\": %ld, \"overruns\": %ld,\n",
            allocs_run, allocs_in_steps, reps, identical_in_process, warm, pace,
            !pace ? "none" : pace_poll ? "poll" : "warm", warm_evals, overruns);
    const char *names[4] = {"step_us", "step_cpu_us", "step_us_min", "step_cpu_us_min"};
    double *arrs[4] = {step_t, step_c, min_t, min_c};
    for (int which = 0; which < 4 && nsteps > 0; which++) {
        if (!arrs[which]) continue;
        double *srt = malloc((size_t)nsteps * sizeof(double)), sum = 0;
        memcpy(srt, arrs[which], (size_t)nsteps * sizeof(double));
        qsort(srt, (size_t)nsteps, sizeof(double), cmp_d);
        for (long q = 0; q < nsteps; q++) sum += srt[q];
        fprintf(j, " \"%s\": {\"n\": %ld, \"mean\": %.4f, \"p50\": %.4f, \"p99\": %.4f, \"p999\": %.4f, \"max\": %.4f},\n",
                names[which], nsteps, 1e6 * sum / (double)nsteps, 1e6 * pct(srt, nsteps, 50),
                1e6 * pct(srt, nsteps, 99), 1e6 * pct(srt, nsteps, 99.9), 1e6 * srt[nsteps - 1]);
        free(srt);
    }
    fprintf(j, " \"maxrss_kb\": %ld, \"vm_hwm_kb\": %ld}\n", ru.ru_maxrss, hwm);
    if (j != stdout) fclose(j);
    free(r.v);
    free(step_t);
    free(step_c);
    free(min_t); free(min_c); free(rep_t); free(rep_c); free(r2.v); free(xw);
    edl_sim_free(s);
    edl_csv_free(cyc);
    edl_model_free(m);
    edl_registry_free(reg);
    return rc ? 4 : 0;
}

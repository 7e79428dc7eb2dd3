#!/usr/bin/env python3
"""make bench: speed, accuracy and scaling figures of EDL (issue 8).

Every case runs bench/bench_run (built by mk/bench.mk) in a child process,
REPS times; the figures quoted are medians over the repetitions.  One JSON
object per case goes to stdout as it finishes, a table at the end, and all
of it to BUILD/bench/results.json.

Cases
  <engine>_cvode_default   CVODE BDF + KLU at the library default rtol = atol = 1e-6
  <engine>_cvode_fast      rtol = atol = 2e-4 with the max error norm (every state within its
                           own tolerance) and BDF order <= 2 (edl-run --error-norm max
                           --max-order 2): the fast setting
  <engine>_fixed_1ms       the fixed-step ROS2 mode, H = 1 ms (twice: bit-identity)
  <engine>_fixed_1ms_refresh8  the same with the Jacobian refreshed over 8 steps
                           (--jac-refresh-steps 8; fixed_retries: steps taken again with
                           the whole Jacobian)
  <engine>_fixed_1ms_async32   the matrix made on a worker thread every 32 steps
                           (--jac-async-steps 32), steps back to back: the step's own cost
                           (async_waits: hand-overs at which the worker was late)
  <engine>_fixed_1ms_async4_paced  every 4 steps, each step started at its real time
                           (--pace: the hard real-time loop, waiting in edl_sim_wait_until
                           with the model kept warm) over PACED_WINDOW s; also run once back
                           to back, which must give the same output byte for byte
  <engine>_fixed_1ms_async4_paced_poll  the same, waiting by polling the clock alone
                           (--pace-poll): what the warm wait buys on this machine
  <engine>_reference       rtol = atol = 1e-8, run once (cached while its inputs are unchanged): the reference
  scaling_<family>_N       generated networks of N branches (see scaling_model)

Error metric (per signal s, pressures p_*, flows W_*, speeds w_t/n_t/n_e):
  e_s = max_t |y_s(t) - y_ref,s(t)| / max(range(y_ref,s), 0.01 mean|y_ref,s|)
on the common 0.1 s output grid, in %; a case reports max_s e_s and the
signal where it is reached, and the same with the 99th percentile over time
in place of the maximum (p99_err_pct: tells a single event from a general
error).  Peak memory: VmHWM of the child (its own high-water mark; the
child's ru_maxrss from os.wait4 is kept as ru_maxrss_kb, but it also counts
the forked Python image before the exec).  CPU time (CLOCK_PROCESS_CPUTIME_ID
of the child) is quoted beside wall time: on a shared machine wall time also
counts the time the run waited for a core.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# The fast setting of every engine: CVODE at rtol = atol = 2e-4, each state held to its
# own tolerance (the max error norm; the RMS norm lets one state exceed it by sqrt(n)),
# BDF orders up to 2 (A-stable: at orders 3-5 truck13l's post-turbine pressure rang with
# long steps).  2e-4: 8 % less CPU than 1e-4 on the truck's WHTC, the largest error
# against rtol 1e-8 on the bench's cases 0.63 % (0.24 % at 1e-4).  The largest error is
# one steep event's timing and jumps with the tolerance: 0.88 % at 3e-4 and 1.02 % at
# 4e-4 on a truck variant, so 3e-4 (17 % less CPU) would leave too little of the 1 %
# (docs/performance.md, session 12).  The options live in bench/fast_options, which
# mk/pgo.mk's training set reads too.
with open(os.path.join(ROOT, "bench", "fast_options")) as _f:
    FAST = _f.read().split()
PACED_WINDOW = 10.0  # s of real time a repetition of a paced case takes


def engines():
    """The engines and cycles measured.
    truck13l_whtc:   truck13l with its EECU over its WHTC (torque demand) once
                     data/cycles/whtc_truck13l.csv exists, else the open-loop model over
                     the WHTC of the same-hardware we2011 (actuator schedules);
    truck13l_openloop: the open-loop truck13l over whtc_we2011.csv, fixed step only
                     (a second truck-size fixed-step figure);
    truck13l_whsc:   truck13l with its EECU over its WHSC, CVODE only: long steady modes
                     joined by ramps, where steps grow long (a check of accuracy more
                     than of speed);
    we2011_steps:    we2011 over its 20 min step-and-ramp excitation.
    Fixed-step runs start warm (fixed_warm: states of a CVODE run to that time) and
    cover fixed_window seconds (None: the whole cycle)."""
    d = lambda *p: os.path.join(ROOT, "data", *p)
    out = []
    eecu, whtc = d("engines", "truck13l", "truck13l_eecu.yaml"), d("cycles", "whtc_truck13l.csv")
    openloop = d("engines", "truck13l", "truck13l.yaml")
    if os.path.exists(eecu) and os.path.exists(whtc):
        out.append(dict(name="truck13l_whtc", model=eecu, cycle=whtc, fast=FAST, fixed_window=60.0,
                        fixed_warm=30.0))
        if os.path.exists(openloop):
            out.append(dict(name="truck13l_openloop", model=openloop, cycle=d("cycles", "whtc_we2011.csv"),
                            fast=FAST, fixed_window=60.0, fixed_warm=30.0, only="fixed"))
        whsc = d("cycles", "whsc_truck13l.csv")
        if os.path.exists(whsc):
            out.append(dict(name="truck13l_whsc", model=eecu, cycle=whsc, fast=FAST, fixed_window=None,
                            fixed_warm=None, only="cvode"))
    elif os.path.exists(openloop):
        out.append(dict(name="truck13l_whtc", model=openloop, cycle=d("cycles", "whtc_we2011.csv"), fast=FAST,
                        fixed_window=60.0, fixed_warm=30.0,
                        note="open-loop truck13l.yaml over whtc_we2011.csv (whtc_truck13l.csv not there yet)"))
    out.append(dict(name="we2011_steps", model=d("engines", "we2011", "we2011.yaml"),
                    cycle=d("cycles", "we2011_steps.csv"), fast=FAST, fixed_window=None, fixed_warm=None))
    return out


def is_key_signal(c):
    return c.startswith("p_") or c.startswith("W_") or c in ("w_t", "n_t", "n_e")


def read_csv(path):
    with open(path) as f:
        head = f.readline().strip().split(",")
        cols = [[] for _ in head]
        for line in f:
            for i, v in enumerate(line.split(",")):
                cols[i].append(float(v))
    return dict(zip(head, cols))


def error_vs(ref_path, path):
    """max over key signals of the range-normalised max error [%], and where."""
    ref, d = read_csv(ref_path), read_csv(path)
    worst, where, per, p99 = 0.0, "", {}, {}
    # rows at the same times (the 0.1 s grid; a warm-started or shorter run covers part of it)
    at = {round(t, 6): i for i, t in enumerate(ref["time"])}
    pairs = [(at[round(t, 6)], j) for j, t in enumerate(d["time"]) if round(t, 6) in at]
    if len(pairs) < 2:
        return None
    n = len(pairs)
    for c in ref:
        if c == "time" or c not in d or not is_key_signal(c):
            continue
        yr, y = [ref[c][i] for i, _ in pairs], [d[c][j] for _, j in pairs]
        rng = max(yr) - min(yr)
        scale = max(rng, 0.01 * sum(abs(v) for v in yr) / n, 1e-300)
        errs = sorted(abs(a - b) for a, b in zip(y, yr))
        e = 100.0 * errs[-1] / scale
        per[c] = round(e, 4)
        p99[c] = round(100.0 * errs[min(len(errs) - 1, int(0.99 * len(errs)))] / scale, 4)
        if e > worst or not where:
            worst, where = e, c
    return dict(max_err_pct=round(worst, 4), worst_signal=where, err_pct=per,
                p99_err_pct=max(p99.values()) if p99 else None, p99_err_pct_by_signal=p99)


def run_once(exe, model, cycle, opts, out, js):
    args = [exe, model, "--cycle", cycle, "--out", out, "--json", js] + opts
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = p.stderr.read()
    _, status, ru = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0 or not os.path.exists(js):
        return dict(status=p.returncode, error=err.strip().splitlines()[-3:] if err else [])
    with open(js) as f:
        r = json.load(f)
    r["maxrss_kb_child"] = ru.ru_maxrss
    return r


def median_case(name, exe, model, cycle, opts, reps, work, note=None):
    runs = []
    for k in range(reps):
        out, js = os.path.join(work, f"{name}.{k}.csv"), os.path.join(work, f"{name}.{k}.json")
        if os.path.exists(js):
            os.remove(js)
        r = run_once(exe, model, cycle, opts, out, js)
        if r.get("status", 0) == 3 and "--init-given" not in opts:
            # no steady state at the first inputs: start from the model's given states
            opts = opts + ["--init-given"]
            note = ((note + "; ") if note else "") + "no steady state at t0: --init-given"
            r = run_once(exe, model, cycle, opts, out, js)
        if r.get("status", 0) != 0:
            return dict(case=name, status=r.get("status"), error=r.get("error"), options=" ".join(opts))
        runs.append(r)
    med = lambda key: statistics.median(r[key] for r in runs)
    r0 = runs[0]
    res = dict(case=name, model=os.path.relpath(model, ROOT), cycle=os.path.relpath(cycle, ROOT),
               options=" ".join(opts), reps=reps, nstates=r0["nstates"], jacobian_nnz=r0["jacobian_nnz"],
               newton_nnz=r0.get("newton_nnz"),
               jacobian_colors=r0["jacobian_colors"], sim_time_s=r0["t1"] - r0["t0"],
               wall_time_s=med("wall_time_s"), cpu_time_s=med("cpu_time_s"),
               init_wall_s=med("init_wall_s"))
    res["real_time_factor"] = res["sim_time_s"] / res["wall_time_s"] if res["wall_time_s"] > 0 else None
    res["real_time_factor_cpu"] = res["sim_time_s"] / res["cpu_time_s"] if res["cpu_time_s"] > 0 else None
    for k in ("steps", "rhs_evals", "jac_evals", "lin_setups", "klu_factorizations", "err_test_fails",
              "nonlin_conv_fails", "allocs_run", "allocs_in_steps", "fixed_retries", "async_waits", "overruns", "dense_inversions",
              "pace_wait", "warm_evals"):
        if k in r0:
            res[k] = r0[k]
    # peak memory: the program's own high-water mark (VmHWM); ru_maxrss of the child
    # (os.wait4) also counts the forked Python image before the exec, so it is kept aside
    res["peak_rss_kb"] = int(med("vm_hwm_kb"))
    res["ru_maxrss_kb"] = int(med("maxrss_kb_child"))
    if "identical_in_process" in r0:
        res["identical_in_process"] = r0["identical_in_process"]
    for key in ("step_us", "step_cpu_us", "step_us_min", "step_cpu_us_min"):
        if key in r0:
            res[key] = {q: round(statistics.median(r[key][q] for r in runs), 3)
                        for q in ("mean", "p50", "p99", "p999", "max")}
    if reps >= 2:  # bit for bit: the output files of two runs byte for byte
        with open(os.path.join(work, f"{name}.0.csv"), "rb") as a, open(os.path.join(work, f"{name}.1.csv"), "rb") as b:
            res["identical_runs"] = a.read() == b.read()
    res["_out"] = os.path.join(work, f"{name}.0.csv")
    if note:
        res["note"] = note
    return res


def linear_cp_variant(model, work):
    """The model with `medium: linear_cp` (the cheap medium: cp linear in T per
    segment, explicit T(h)) in the work directory, map paths made absolute by
    writing it through the bindings; None when the model is not on nasa7."""
    with open(model) as f:
        text = f.read()
    if "\nmedium: nasa7" not in text:
        return None
    try:
        sys.path.insert(0, os.path.join(ROOT, "bindings", "python"))
        import edl
        out = os.path.join(work, os.path.basename(model).replace(".yaml", "_linear_cp.yaml"))
        edl.Model(model).save(out)
        with open(out) as f:
            t = f.read()
        t = t.replace("medium: nasa7", "medium: linear_cp", 1)
        with open(out, "w") as f:
            f.write(t)
        return out
    except Exception as ex:  # the bindings are optional for the bench
        print("bench: no linear_cp variant of %s (%s)" % (model, ex), file=sys.stderr)
        return None


REF_TOL = "1e-8"


def inputs_key(e, build):
    """A hash of what a reference run depends on: model directory, cycle, library, plugins."""
    import hashlib
    h = hashlib.sha1(REF_TOL.encode())
    files = [e["cycle"], os.path.join(build, "lib", "libedl.so")]
    mdir = os.path.dirname(e["model"])
    for dp, _, fs in os.walk(mdir):
        files += [os.path.join(dp, f) for f in fs]
    pdir = os.path.join(build, "plugins")
    files += [os.path.join(pdir, f) for f in os.listdir(pdir)] if os.path.isdir(pdir) else []
    for f in sorted(files):
        try:
            st = os.stat(f)
        except OSError:
            continue
        h.update(("%s %d %d\n" % (f, st.st_size, st.st_mtime_ns)).encode())
    return h.hexdigest()[:16]


def reference(e, exe, work, build, t_end=None):
    """The tight-tolerance run (rtol = atol = REF_TOL), reused while its inputs are unchanged."""
    name = e["name"] + "_reference"
    key = inputs_key(e, build) + ("_to%g" % t_end if t_end else "")
    cache = os.path.join(work, "%s.%s.result.json" % (name, key))
    if os.path.exists(cache):
        with open(cache) as f:
            r = json.load(f)
        if os.path.exists(r.get("_out", "")):
            r["cached"] = True
            return r
    opts = ["--rtol", REF_TOL, "--atol", REF_TOL] + (["--t-end", "%g" % t_end] if t_end else [])
    r = median_case(name, exe, e["model"], e["cycle"], opts, 1, work, e.get("note"))
    if r.get("status", 0) == 0:
        keep = os.path.join(work, "%s.%s.csv" % (name, key))
        os.replace(r["_out"], keep)
        r["_out"] = keep
        with open(cache, "w") as f:
            json.dump(r, f)
    return r


# ---- scaling family -------------------------------------------------------------
def scaling_model(family, n, path):
    """Generated gas networks of n identical branches, sized so that every branch sees
    the same conditions whatever n (the dynamics, and so the step count, stay put):
    parallel: n independent lines  amb_i -> pipe -> v_i -> valve -> w_i -> pipe -> out_i
              (block-diagonal: what the core costs per state, colours constant);
    manifold: amb -> pipe -> plenum -> n x (valve_i -> v_i -> pipe_i) -> collector -> pipe -> amb_out
              (a cylinder bank / parallel-branch layout; plenum, collector and the in/out
               pipes scaled with n; the plenum rows see every branch, so the colours grow with n)."""
    L = ["# generated by bench/run.py (scaling family %s, n = %d)" % (family, n), "name: scale_%s_%d" % (family, n),
         "medium: nasa7", "components:"]
    C = ["connections:"]
    valves, ambs = [], []
    if family == "parallel":
        for i in range(1, n + 1):
            L += ["  a%d: {plugin: edl.ambient, p: 101325, T: 298.15}" % i,
                  "  o%d: {plugin: edl.ambient, p: 101325, T: 298.15}" % i,
                  "  pi%d: {plugin: edl.pipe, d: 0.04, L: 1.0, f: 0.02, dp_lin: 20}" % i,
                  "  v%d: {plugin: edl.volume, V: 0.004, p_init: 150000, T_init: 300}" % i,
                  "  k%d: {plugin: edl.valve.measured, zeta: 1.0, d: 0.03, characteristic: linear, dp_lin: 50}" % i,
                  "  w%d: {plugin: edl.volume, V: 0.002, p_init: 130000, T_init: 300}" % i,
                  "  po%d: {plugin: edl.pipe, d: 0.03, L: 0.5, f: 0.02, dp_lin: 20}" % i]
            C += ["  - [a%d.port, pi%d.a]" % (i, i), "  - [pi%d.b, v%d.port, k%d.a]" % (i, i, i),
                  "  - [k%d.b, w%d.port, po%d.a]" % (i, i, i), "  - [po%d.b, o%d.port]" % (i, i)]
            valves.append("k%d" % i)
            ambs.append("a%d" % i)
    else:
        dn = 0.04 * n ** 0.5
        L += ["  amb: {plugin: edl.ambient, p: 101325, T: 298.15}",
              "  amb_out: {plugin: edl.ambient, p: 101325, T: 298.15}",
              "  p_in: {plugin: edl.pipe, d: %.6g, L: 1.0, f: 0.02, dp_lin: %g}" % (dn, 20.0),
              "  p_out: {plugin: edl.pipe, d: %.6g, L: 1.0, f: 0.02, dp_lin: %g}" % (dn, 20.0),
              "  plenum: {plugin: edl.volume, V: %g, p_init: 150000, T_init: 300}" % (0.004 * n),
              "  collector: {plugin: edl.volume, V: %g, p_init: 120000, T_init: 300}" % (0.004 * n)]
        for i in range(1, n + 1):
            L.append("  k%d: {plugin: edl.valve.measured, zeta: 1.0, d: 0.03, characteristic: linear, dp_lin: 50}" % i)
            L.append("  v%d: {plugin: edl.volume, V: 0.002, p_init: 130000, T_init: 300}" % i)
            L.append("  q%d: {plugin: edl.pipe, d: 0.03, L: 0.5, f: 0.02, dp_lin: 20}" % i)
            valves.append("k%d" % i)
        ambs.append("amb")
        C.append("  - [amb.port, p_in.a]")
        C.append("  - [p_in.b, plenum.port, " + ", ".join("k%d.a" % i for i in range(1, n + 1)) + "]")
        for i in range(1, n + 1):
            C.append("  - [k%d.b, v%d.port, q%d.a]" % (i, i, i))
        C.append("  - [collector.port, p_out.a, " + ", ".join("q%d.b" % i for i in range(1, n + 1)) + "]")
        C.append("  - [p_out.b, amb_out.port]")
    I = ["inputs:", "  p_amb: {to: [%s]}" % ", ".join(a + ".p_set" for a in ambs),
         "  u: {to: [%s], scale: 0.01}" % ", ".join(v + ".u" for v in valves)]
    O = ["outputs:", "  p_1: v1.p", "  T_1: v1.T"] + (["  p_%d: v%d.p" % (n, n)] if n > 1 else [])
    if family == "manifold":
        O += ["  p_plenum: plenum.p", "  p_collector: collector.p"]
    with open(path, "w") as f:
        f.write("\n".join(L + C + I + O) + "\n")


def scaling_cycle(path, t_end):
    rows = ["time,p_amb,u", "0,200000,60", "2,200000,60", "2.1,250000,30", "6,250000,30", "8,180000,90",
            "12,180000,90", "12.1,220000,50", "%g,220000,50" % t_end]
    with open(path, "w") as f:
        f.write("# scaling excitation: inlet pressure and valve steps and ramps (bench/run.py)\n")
        f.write("\n".join(r for r in rows if r.startswith("time") or float(r.split(",")[0]) <= t_end) + "\n")


def fit_exponent(xs, ys):
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    sxx = sum((a - mx) ** 2 for a in lx)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sxx if sxx > 0 else float("nan")


def plot_scaling(results, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10.5, 4.3))
    for fam, mk in (("parallel", "o-"), ("manifold", "s-")):
        rs = sorted((r for r in results if r.get("family") == fam and r.get("status", 0) == 0),
                    key=lambda r: r["nstates"])
        if len(rs) < 2:
            continue
        xs = [r["nstates"] for r in rs]
        k = fit_exponent(xs, [r["cpu_time_s"] for r in rs])
        ax.loglog(xs, [r["cpu_time_s"] for r in rs], mk, label="%s: CPU time (slope %.2f)" % (fam, k))
        ks = fit_exponent(xs, [r["cpu_time_s"] / max(r["steps"], 1) for r in rs])
        ax2.loglog(xs, [1e6 * r["cpu_time_s"] / max(r["steps"], 1) for r in rs], mk,
                   label="%s: per step (slope %.2f)" % (fam, ks))
        ax2.loglog(xs, [r["jacobian_colors"] for r in rs], mk.replace("-", ":"), alpha=0.5,
                   label="%s: Jacobian colours" % fam)
    xs = [r["nstates"] for r in results if r.get("family")]
    if xs:
        x0, x1 = min(xs), max(xs)
        y0 = min(r["cpu_time_s"] for r in results if r.get("family"))
        ax.loglog([x0, x1], [y0, y0 * x1 / x0], "k:", lw=0.8, label="linear")
    ax.set_xlabel("number of states")
    ax.set_ylabel("CPU time of the run [s]")
    ax.set_title("generated networks, 20 s simulated, rtol 1e-6")
    ax2.set_xlabel("number of states")
    ax2.set_ylabel("CPU us per step  /  colours")
    ax2.set_title("cost per step and Jacobian colours")
    for a_ in (ax, ax2):
        a_.grid(True, which="both", alpha=0.3)
        a_.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


# ---- main -------------------------------------------------------------------------
def targets(results):
    """The issue's targets (figures, not tests), judged on the medians."""
    ok = lambda r: r.get("status", 0) == 0
    by = {r["case"]: r for r in results if "case" in r}
    out = {}

    def best(prefix, limit_s):
        if not any(n.startswith(prefix) and "_cvode_" in n for n in by):
            return None  # not run (--only)
        cands = [r for n, r in by.items() if n.startswith(prefix) and "_cvode_" in n and ok(r)
                 and r.get("accuracy", {}).get("max_err_pct", 1e9) <= 1.0]
        if not cands:
            return "no case within 1 % error"
        r = min(cands, key=lambda r: r["wall_time_s"])
        return "%s: wall %.3f s, cpu %.3f s (limit %g s) -> %s" % (
            r["case"], r["wall_time_s"], r["cpu_time_s"], limit_s, "MET" if r["wall_time_s"] <= limit_s else
            ("met on CPU time only" if r["cpu_time_s"] <= limit_s else "NOT MET"))
    for name, prefix, limit in (("truck13l_whtc_under_1s", "truck13l_whtc", 1.0),
                                ("we2011_20min_under_0.1s", "we2011_steps", 0.1)):
        verdict = best(prefix, limit)
        if verdict:
            out[name] = verdict
    # every CVODE case against its reference: a loose tolerance must not buy speed
    # with a wrong answer (a step that passes the inputs unseen, say)
    far = ["%s %.3f %%" % (n, r["accuracy"]["max_err_pct"]) for n, r in sorted(by.items())
           if "_cvode_" in n and ok(r) and r.get("accuracy", {}).get("max_err_pct", 0.0) > 1.0]
    if any("_cvode_" in n for n in by):
        out["cvode_within_1pct"] = "NOT MET: " + ", ".join(far) if far else "MET (every CVODE case)"
    for n, r in by.items():
        fixed = "_fixed_1ms" in n
        if fixed and not ok(r):
            out[n] = "FAILED: %s" % " ".join(r.get("error") or [])
        if fixed and ok(r) and "step_us" in r:
            p, pc = r["step_us"]["p999"], r["step_cpu_us"]["p999"]
            pm = r.get("step_us_min", {}).get("p999")
            verdict = "MET" if p <= 20 else ("met by the step's own cost (per-step minimum of the in-process "
                                             "repetitions), not on this shared machine's raw wall time"
                                             if pm is not None and pm <= 20 else "NOT MET")
            out[n + "_p999_under_20us"] = "wall p99.9 %.1f us, cpu p99.9 %.1f us, per-step minimum p99.9 %s us -> %s" % (
                p, pc, "-" if pm is None else "%.1f" % pm, verdict)
            out[n + "_no_alloc_in_step"] = "%d allocations in %d steps -> %s" % (
                r["allocs_in_steps"], r["steps"], "MET" if r["allocs_in_steps"] == 0 else "NOT MET")
            if r.get("fixed_retries"):
                out[n + "_retries"] = "%d steps taken again with the whole Jacobian (%.3f %% of %d)" % (
                    r["fixed_retries"], 100.0 * r["fixed_retries"] / max(r["steps"], 1), r["steps"])
            if r.get("async_waits"):
                out[n + "_async_waits"] = "%d hand-overs waited for the worker" % r["async_waits"]
            if r.get("overruns"):
                out[n + "_overruns"] = "%d steps ended after the next was due" % r["overruns"]
            same = r.get("identical_runs") and r.get("identical_in_process", 1) != 0 and r.get("identical_unpaced", 1)
            out[n + "_bit_identical"] = "%s (two processes: %s, repetitions in one process: %s%s)" % (
                "MET" if same else "NOT MET", r.get("identical_runs"),
                {1: True, 0: False}.get(r.get("identical_in_process"), "-"),
                ", back to back: %s" % r["identical_unpaced"] if "identical_unpaced" in r else "")
            e = r.get("accuracy", {}).get("max_err_pct")
            out[n + "_within_1pct"] = "n/a" if e is None else "%.3f %% (%s) -> %s" % (
                e, r["accuracy"]["worst_signal"], "MET" if e <= 1.0 else "NOT MET")
    # the growth of cost with problem size (the issue: the sparse solve should
    # keep it near linear); an exponent above 1.2 is a super-linear cost, e.g.
    # a loop over all states inside one over all states
    for r in results:
        if r.get("case") != "scaling_summary":
            continue
        for fam, e in r["exponents"].items():
            k = e.get("exponent_cpu_time_large") or e.get("exponent_cpu_time")
            out["scaling_%s_near_linear" % fam] = "CPU time ~ states^%.2f above 100 states -> %s" % (
                k, "MET" if k <= 1.2 else "NOT MET")
    return out


def fmt_table(results):
    h = "%-34s %6s %6s %9s %9s %8s %8s %9s %7s %7s %7s %8s %8s" % (
        "case", "states", "colors", "wall_s", "cpu_s", "RTF", "steps", "rhs", "jac", "klu", "rss_MB", "err_%", "p99err_%")
    lines = [h, "-" * len(h)]
    for r in results:
        if r.get("status", 0) != 0:
            lines.append("%-30s FAILED (%s) %s" % (r["case"], r.get("status"), " ".join(r.get("error") or [])))
            continue
        e = r.get("accuracy", {}).get("max_err_pct")
        e99 = r.get("accuracy", {}).get("p99_err_pct")
        lines.append("%-34s %6d %6d %9.4f %9.4f %8.0f %8d %9d %7d %7d %7.1f %8s %8s" % (
            r["case"], r["nstates"], r["jacobian_colors"], r["wall_time_s"], r["cpu_time_s"],
            r["real_time_factor"] or 0, r["steps"], r["rhs_evals"], r["jac_evals"], r["klu_factorizations"],
            r["peak_rss_kb"] / 1024.0, "-" if e is None else "%.3f" % e, "-" if e99 is None else "%.3f" % e99))
        if "step_cpu_us" in r:
            s, c = r["step_us"], r["step_cpu_us"]
            lines.append("%-34s step wall us p50 %.1f p99 %.1f p99.9 %.1f max %.0f | cpu us p50 %.1f p99 %.1f p99.9 %.1f"
                         " | allocs in steps %d | identical %s" % (
                             "", s["p50"], s["p99"], s["p999"], s["max"], c["p50"], c["p99"], c["p999"],
                             r["allocs_in_steps"], r.get("identical_runs")))
            if "step_us_min" in r:
                m_ = r["step_us_min"]
                lines.append("%-34s per-step minimum of the repetitions: wall us p50 %.1f p99 %.1f p99.9 %.1f max %.1f" % (
                    "", m_["p50"], m_["p99"], m_["p999"], m_["max"]))
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--reps", type=int, default=5, help="repetitions of the timed cases (median quoted)")
    ap.add_argument("--quick", action="store_true", help="3 repetitions, short fixed-step windows, small scaling series")
    ap.add_argument("--only", default="", help="comma-separated: engines, fixed, scaling")
    ap.add_argument("--plot", help="write the scaling plot here (default BUILD/bench/scaling.png)")
    a = ap.parse_args()
    build = os.path.join(ROOT, a.build) if not os.path.isabs(a.build) else a.build
    exe = os.path.join(build, "bench", "bench_run")
    if not os.path.exists(exe):
        sys.exit("bench: %s missing (make bench builds it)" % exe)
    work = os.path.join(build, "bench", "work")
    os.makedirs(work, exist_ok=True)
    reps = 3 if a.quick else a.reps
    only = set(filter(None, a.only.split(","))) or {"engines", "fixed", "scaling"}
    results = []

    def emit(r):
        pub = {k: v for k, v in r.items() if not k.startswith("_")}
        print(json.dumps(pub), flush=True)
        results.append(r)

    t_start = time.time()
    for e in engines():
        if not os.path.exists(e["cycle"]):
            continue
        ref = None
        t0 = read_cycle_t0(e["cycle"])
        fixed_end = None
        if e["fixed_window"]:
            win = min(e["fixed_window"], 20.0) if a.quick else e["fixed_window"]
            fixed_end = t0 + (e["fixed_warm"] or 0.0) + win
        if e.get("only") == "fixed":
            if "fixed" not in only:
                continue
            # a reference over the fixed-step window only
            ref = reference(e, exe, work, build, t_end=fixed_end)
            emit(ref)
        elif e.get("only") == "cvode" and "engines" not in only:
            continue
        elif "engines" in only or "fixed" in only:
            ref = reference(e, exe, work, build)
            emit(ref)
        cases = []
        if "engines" in only and e.get("only") != "fixed":
            cases.append((e["name"] + "_cvode_default", ["--rtol", "1e-6", "--atol", "1e-6"], reps))
            cases.append((e["name"] + "_cvode_fast", e["fast"], reps))
        if "fixed" in only and e.get("only") != "cvode":
            # 3 repetitions in one process (per-step minimum: the step's own cost),
            # a second process for the bit-for-bit comparison of two runs
            opts = ["--fixed-step", "0.001", "--reps", "1" if a.quick else "3"]
            if e["fixed_warm"]:
                opts += ["--warm-start", "%g" % (t0 + e["fixed_warm"])]
            if fixed_end:
                opts += ["--t-end", "%g" % fixed_end]
            elif a.quick:
                opts += ["--t-end", "%g" % (t0 + 20.0)]
            cases.append((e["name"] + "_fixed_1ms", opts, 2))
            cases.append((e["name"] + "_fixed_1ms_refresh8", opts + ["--jac-refresh-steps", "8"], 2))
            cases.append((e["name"] + "_fixed_1ms_async32", opts + ["--jac-async-steps", "32"], 2))
            # paced: PACED_WINDOW s from the fixed-step cases' warm start, or from 10 s into
            # a cycle they run whole (we2011_steps holds its first 10 s)
            warm = e["fixed_warm"] if e["fixed_warm"] else 10.0
            popts, k = [], 0
            while k < len(opts):  # the window's own start and end in place of the others'
                if opts[k] in ("--warm-start", "--t-end"):
                    k += 2
                    continue
                popts.append(opts[k])
                k += 1
            popts += ["--warm-start", "%g" % (t0 + warm), "--t-end", "%g" % (t0 + warm + PACED_WINDOW)]
            cases.append((e["name"] + "_fixed_1ms_async4_paced", popts + ["--jac-async-steps", "4", "--pace"], 2))
            cases.append((e["name"] + "_fixed_1ms_async4_paced_poll",
                          popts + ["--jac-async-steps", "4", "--pace", "--pace-poll"], 2))
        if "engines" in only and e.get("only") is None:
            lcp = linear_cp_variant(e["model"], work)
            if lcp:
                cases.append((e["name"] + "_cvode_fast_linear_cp", e["fast"], reps, lcp))
        for case in cases:
            name, opts, k = case[:3]
            model = case[3] if len(case) > 3 else e["model"]
            r = median_case(name, exe, model, e["cycle"], opts, k, work, e.get("note"))
            if "--pace" in opts and r.get("status", 0) == 0:
                # the same steps back to back: the worker's timing differs, the output must not
                out, js = os.path.join(work, name + ".unpaced.csv"), os.path.join(work, name + ".unpaced.json")
                u = run_once(exe, model, e["cycle"], [o for o in opts if o not in ("--pace", "--pace-poll")] + ["--reps", "1"], out, js)
                with open(r["_out"], "rb") as a_, open(out, "rb") as b_:
                    r["identical_unpaced"] = u.get("status", 0) == 0 and a_.read() == b_.read()
            if r.get("status", 0) == 0 and ref and ref.get("status", 0) == 0:
                acc = error_vs(ref["_out"], r["_out"])
                if acc:
                    r["accuracy"] = acc
            emit(r)

    if "scaling" in only:
        sdir = os.path.join(build, "bench", "scaling")
        os.makedirs(sdir, exist_ok=True)
        t_end = 20.0
        cyc = os.path.join(sdir, "cycle.csv")
        scaling_cycle(cyc, t_end)
        ns = [1, 2, 4, 8, 16] if a.quick else [1, 2, 4, 8, 16, 32, 64]
        for fam in ("parallel", "manifold"):
            for n in ns:
                mp = os.path.join(sdir, "%s_%d.yaml" % (fam, n))
                scaling_model(fam, n, mp)
                # runs of 3-120 ms, so 2 reps - 1 of them: with a median of 3 the
                # manifold's exponent read 0.78-1.23 over six readings on the shared
                # machine, with 9 1.05-1.14 over seven (docs/performance.md, session 18)
                r = median_case("scaling_%s_%d" % (fam, n), exe, mp, cyc, ["--rtol", "1e-6", "--atol", "1e-6"],
                                2 * reps - 1, work)
                r["family"], r["branches"] = fam, n
                emit(r)
        summary = {}
        for fam in ("parallel", "manifold"):
            pts = [(r["nstates"], r["cpu_time_s"], r["cpu_time_s"] / max(r["steps"], 1), r["jacobian_colors"])
                   for r in results if r.get("family") == fam and r.get("status", 0) == 0]
            if len(pts) >= 2:
                xs = [p[0] for p in pts]
                big = [p for p in pts if p[0] >= 100] or pts
                summary[fam] = dict(
                    exponent_cpu_time=round(fit_exponent(xs, [p[1] for p in pts]), 3),
                    exponent_cpu_time_large=round(fit_exponent([p[0] for p in big], [p[1] for p in big]), 3)
                    if len(big) >= 2 else None,
                    exponent_cpu_per_step=round(fit_exponent(xs, [p[2] for p in pts]), 3),
                    exponent_colors=round(fit_exponent(xs, [p[3] for p in pts]), 3))
        plot = plot_scaling(results, a.plot or os.path.join(build, "bench", "scaling.png"))
        emit(dict(case="scaling_summary", exponents=summary, plot=plot))

    emit(dict(case="targets", **targets(results)))
    print()
    print(fmt_table([r for r in results if r.get("case") not in ("scaling_summary", "targets")]))
    for k, v in results[-1].items():
        if k != "case":
            print("target %-34s %s" % (k, v))
    for r in results:
        if r.get("case") == "scaling_summary":
            print("scaling: wall time ~ nstates^k:", json.dumps(r["exponents"]))
    print("bench: %.0f s in all; results in %s" % (time.time() - t_start, os.path.join(build, "bench", "results.json")))
    with open(os.path.join(build, "bench", "results.json"), "w") as f:
        json.dump([{k: v for k, v in r.items() if not k.startswith("_")} for r in results], f, indent=1)


def read_cycle_t0(path):
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            if line.startswith("time"):
                continue
            return float(line.split(",")[0])
    return 0.0


if __name__ == "__main__":
    main()

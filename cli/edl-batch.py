#!/usr/bin/env python3
"""edl-batch — many edl-run runs at once, one process per local core.

    edl-batch MODEL --cycles A.csv B.csv ... --out-dir DIR [--jobs N] [edl-run options]
    edl-batch MODEL --design DOE.csv [--cycle C.csv] --out-dir DIR [--jobs N] [edl-run options]
    edl-batch --jobs-file JOBS.csv --out-dir DIR ...
(edl-run takes the same command lines and hands them here.)

A job is one edl-run: a model, a cycle and optionally parameter values.
  --cycles    one job per cycle, same model.
  --design    one job per row of a CSV: columns "component.symbol" are parameter values
              (written into DIR/<job>.yaml with the Python bindings; map paths stay those
              of MODEL), a column "cycle" the job's cycle (else --cycle), a column
              "name" the job's name (else job0001, ...).
  --jobs-file CSV with columns name, model, cycle (and parameter columns as --design).
Every job writes DIR/<name>.csv (results) and DIR/<name>.json (--stats-json); the
summary of all jobs goes to DIR/summary.csv (name, model, cycle, parameters, status,
exit code, wall time, real-time factor, steps, and the error line of a failed run)
and to stdout as a table.  Exit status 0 when every job succeeded, 1 otherwise.

Options after the known ones (--rtol, --atol, --fixed-step, --dt-out, --init-given,
--max-step, --t-end, --error-norm, --max-order) are passed to every edl-run.  Jobs run in parallel as separate
processes (--jobs, default: the number of cores); each is single-threaded, so N jobs
use N cores.  Ctrl-C stops the running jobs (edl-run keeps their partial results).
"""
import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def edl_run_path():
    """The edl-run that started this batch (EDL_RUN), else the build tree's."""
    for cand in (os.environ.get("EDL_RUN"),
                 os.environ.get("EDL_BUILD") and os.path.join(ROOT, os.environ["EDL_BUILD"], "bin", "edl-run"),
                 os.path.join(ROOT, "build", "bin", "edl-run")):
        if cand and os.path.exists(cand):
            return cand
    sys.exit("edl-batch: edl-run not found (make build)")


def read_rows(path):
    with open(path, newline="") as f:
        lines = [ln for ln in f if not ln.startswith("#")]
    return list(csv.DictReader(lines))


def param_model(model, params, out_yaml):
    """MODEL with the parameter values, written next to the results."""
    sys.path.insert(0, os.path.join(ROOT, "bindings", "python"))
    import edl  # the bindings (ctypes): the same library as edl-run

    m = edl.Model(model)
    for k, v in params.items():
        try:
            m[k] = float(v)
        except ValueError:
            m[k] = v
    m.save(out_yaml)
    return out_yaml


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model", nargs="?")
    ap.add_argument("--cycles", nargs="+")
    ap.add_argument("--cycle")
    ap.add_argument("--design")
    ap.add_argument("--jobs-file")
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--jobs", "-j", type=int, default=os.cpu_count() or 1)
    a, passthru = ap.parse_known_args()
    os.makedirs(a.out_dir, exist_ok=True)
    jobs = []  # dicts: name, model, cycle, params
    if a.cycles:
        if not a.model:
            sys.exit("edl-batch: --cycles needs MODEL")
        for c in a.cycles:
            jobs.append(dict(name=os.path.splitext(os.path.basename(c))[0], model=a.model, cycle=c, params={}))
    elif a.design or a.jobs_file:
        rows = read_rows(a.design or a.jobs_file)
        for i, r in enumerate(rows):
            name = r.pop("name", None) or "job%04d" % (i + 1)
            model = r.pop("model", None) or a.model
            cycle = r.pop("cycle", None) or a.cycle
            if not model or not cycle:
                sys.exit("edl-batch: job %s has no model or no cycle" % name)
            jobs.append(dict(name=name, model=model, cycle=cycle, params={k: v for k, v in r.items() if v not in ("", None)}))
    else:
        sys.exit("edl-batch: give --cycles, --design or --jobs-file")
    names = [j["name"] for j in jobs]
    if len(set(names)) != len(names):
        sys.exit("edl-batch: job names are not unique")
    exe = edl_run_path()
    for j in jobs:  # parameter sets become model files (sequentially: cheap)
        j["run_model"] = j["model"]
        if j["params"]:
            try:
                j["run_model"] = param_model(j["model"], j["params"], os.path.join(a.out_dir, j["name"] + ".yaml"))
            except Exception as e:  # a bad value fails its job, not the batch
                j["bad"] = str(e).splitlines()[0]
    procs = {}

    def one(j):
        if "bad" in j:
            return dict(name=j["name"], model=j["model"], cycle=j["cycle"], **j["params"], exit_code=1,
                        status="failed", wall_s=0.0, error=j["bad"])
        out, js = os.path.join(a.out_dir, j["name"] + ".csv"), os.path.join(a.out_dir, j["name"] + ".json")
        args = [exe, j["run_model"], "--cycle", j["cycle"], "--out", out, "--stats-json", js, "--quiet"] + passthru
        t0 = time.time()
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
        procs[j["name"]] = p
        err = p.communicate()[1]
        res = dict(name=j["name"], model=j["model"], cycle=j["cycle"], **j["params"], exit_code=p.returncode,
                   status="ok" if p.returncode == 0 else "failed", wall_s=round(time.time() - t0, 4))
        try:
            with open(js) as f:
                st = json.load(f)
            res.update(sim_wall_s=st.get("wall_time_s"), real_time_factor=st.get("real_time_factor"),
                       steps=st.get("steps"))
        except (OSError, ValueError):
            pass
        if p.returncode != 0:
            res["error"] = (err.strip().splitlines() or [""])[-1]
        return res

    def on_int(sig, frm):
        for p in list(procs.values()):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass

    signal.signal(signal.SIGINT, on_int)
    t0 = time.time()
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
        results = list(ex.map(one, jobs))
    keys = []
    for r in results:
        keys += [k for k in r if k not in keys]
    with open(os.path.join(a.out_dir, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(results)
    nok = sum(r["status"] == "ok" for r in results)
    for r in results:
        rtf = r.get("real_time_factor")
        print("%-24s %-6s %8.3f s  %s%s" % (r["name"], r["status"], r["wall_s"],
                                            ("%.0fx real time" % rtf) if rtf else "", ("  " + r["error"]) if "error" in r else ""))
    print("edl-batch: %d jobs, %d ok, %d failed, %.2f s on %d processes; summary in %s" % (
        len(results), nok, len(results) - nok, time.time() - t0, a.jobs, os.path.join(a.out_dir, "summary.csv")))
    return 0 if nok == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())

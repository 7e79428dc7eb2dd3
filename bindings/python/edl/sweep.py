"""edl.sweep — a design of experiments run on Dask, results in one table.

    import edl.sweep
    design = pd.DataFrame({"cyl.eta_sc": [1.0, 1.05, 1.1], "turb.K_t": [2.8, 2.9, 3.0]})
    table = edl.sweep.run("data/engines/we2011/we2011.yaml", design, cycle="data/cycles/we2011_steps.csv")
    table = edl.sweep.run(model, design, cycle, scheduler="tcp://host:8786")   # any Dask scheduler

Each row of the design is one case: columns named "component.symbol" set model
parameters (edl.Model.set), "initial:component.state" initial states, and an
optional column "cycle" gives the case its own cycle (a path, else the
`cycle` argument).  Every case is simulated in a Dask task (one process per
worker and one thread each: a simulation holds the GIL only between rows) and
reduced to one row of the table: the design columns, then `status` ("ok" or the
error), `wall_s`, and per output the reduction `summary` of its time series:

    "mean" (default) | "last" | "max" | "min" | a callable DataFrame -> dict
    | a list of these names (columns "<output>_<name>").

With `series=True` the table is long instead: the design columns repeated on
every row of each case's results (time + outputs), for plots over the sweep.

Where it runs: `client` (a dask.distributed.Client) if given; else
`scheduler` (an address such as "tcp://10.0.0.2:8786"); else a LocalCluster of
`n_workers` processes (default: all local cores) started for the call and
closed after it.  Model, map and cycle paths must be readable on the workers
(give absolute paths on a shared file system for a remote cluster); cycles
given as DataFrames travel with the task.
"""
import os
import time

import numpy as np
import pandas as pd

SUMMARIES = ("mean", "last", "max", "min")

__all__ = ["run", "run_case", "SUMMARIES"]


def _reduce(df, summary):
    out = {}
    cols = [c for c in df.columns if c != "time"]
    if callable(summary):
        return dict(summary(df))
    names = [summary] if isinstance(summary, str) else list(summary)
    for name in names:
        if name not in SUMMARIES:
            raise ValueError(f"summary {name!r}: one of {SUMMARIES} or a callable")
        if len(df) == 0:
            vals = {c: np.nan for c in cols}
        elif name == "last":
            vals = df[cols].iloc[-1].to_dict()
        else:
            vals = getattr(df[cols], name)().to_dict()
        suffix = "" if isinstance(summary, str) else "_" + name
        out.update({c + suffix: float(v) for c, v in vals.items()})
    return out


def run_case(model_path, case, cycle=None, dt_out=0.1, t_end=None, options=None, summary="mean",
             series=False):
    """One case (a dict of design values) -> (summary dict, results DataFrame or None).
    Runs in the worker process; imports edl there."""
    import edl  # noqa: the worker's own import (libedl loaded per process)

    t0 = time.perf_counter()
    case = dict(case)
    cyc = case.pop("cycle", None)
    cyc = cycle if cyc is None or (isinstance(cyc, float) and np.isnan(cyc)) else cyc
    row = {}
    try:
        m = edl.Model(str(model_path))
        for k, v in case.items():
            if k.startswith("initial:"):
                m.set_initial(k[len("initial:"):], float(v))
            else:
                m.set(k, v)
        if cyc is None:
            raise ValueError("no cycle for this case (design column 'cycle' or the cycle argument)")
        df = m.run(cyc, dt_out=dt_out, t_end=t_end, **(options or {}))
        row["status"] = "ok"
    except Exception as e:  # a failed case is a row of the table, not a failed sweep
        df = getattr(e, "results", None)
        row["status"] = f"{type(e).__name__}: {e}".splitlines()[0]
    row["wall_s"] = time.perf_counter() - t0
    if df is not None and len(df):
        row.update(_reduce(df, summary))
    return row, (df if series else None)


def _client(client, scheduler, n_workers):
    from dask.distributed import Client, LocalCluster

    if client is not None:
        return client, None
    if scheduler:
        c = Client(scheduler)
        return c, c
    cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, dashboard_address=":0")
    c = Client(cluster)
    return c, (c, cluster)


def run(model, design, cycle=None, *, dt_out=0.1, t_end=None, summary="mean", series=False,
        client=None, scheduler=None, n_workers=None, **options):
    """Run every row of `design` (DataFrame, list of dicts or dict of lists) on Dask and
    return one DataFrame (see the module doc).  options: rtol, atol, fixed_step, max_step,
    init — as edl.Model.run."""
    model_path = os.path.abspath(str(getattr(model, "path", model)))
    if not os.path.exists(model_path):
        raise FileNotFoundError(model_path)
    design = pd.DataFrame(design).reset_index(drop=True)
    if isinstance(cycle, (str, os.PathLike)):
        cycle = os.path.abspath(str(cycle))
    if "cycle" in design.columns:
        design["cycle"] = [os.path.abspath(str(c)) if isinstance(c, (str, os.PathLike)) else c
                           for c in design["cycle"]]
    cases = design.to_dict("records")
    c, owned = _client(client, scheduler, n_workers)
    try:
        futs = c.map(run_case, [model_path] * len(cases), cases, cycle=cycle, dt_out=dt_out, t_end=t_end,
                     options=options, summary=summary, series=series, pure=False)
        got = c.gather(futs)
    finally:
        if owned:
            for o in (owned if isinstance(owned, tuple) else (owned,)):
                o.close()
    if series:
        parts = []
        for i, (row, df) in enumerate(got):
            if df is None:
                continue
            df = df.copy()
            for k, v in cases[i].items():
                df.insert(0, k, v)
            df.insert(0, "case", i)
            df["status"] = row["status"]
            parts.append(df)
        return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
    rows = [{**cases[i], **row} for i, (row, _) in enumerate(got)]
    table = pd.DataFrame(rows)
    table.index.name = "case"
    return table

#!/usr/bin/env python3
"""edl-calibrate-plot — the before/after figures of an edl-calibrate run.

    edl-calibrate-plot --report DIR/report.json --timeseries DIR/timeseries.csv --out DIR

edl-calibrate writes the report and the time series (time, then per signal
NAME_measured, NAME_before, NAME_after) and calls this script when it is given
--figures DIR.  Writes, as PNG:
    DIR/SIGNAL.png      measured against simulated with the start and the final
                        parameters, the calibration and validation windows
                        shaded, and the errors below
    DIR/objective.png   the objective of every evaluation and the best so far
    DIR/parameters.png  each parameter over the evaluations, relative to its start
Exit 0 on success, 1 on bad input.
"""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load_series(path):
    with open(path) as f:
        head = f.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1, ndmin=2)
    return {h: data[:, i] for i, h in enumerate(head)}


def shade(ax, rep):
    w = rep["windows"]
    if w.get("calibration"):
        ax.axvspan(*w["calibration"], color="tab:blue", alpha=0.06, lw=0)
    if w.get("validation"):
        ax.axvspan(*w["validation"], color="tab:green", alpha=0.06, lw=0)


def fmt(v):
    return "-" if v is None else f"{v:.3g}"


def signal_figure(rep, ts, sig, out):
    name = sig["name"]
    t = ts["time"]
    meas, before, after = ts[f"{name}_measured"], ts[f"{name}_before"], ts[f"{name}_after"]
    fig, (ax, ae) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.4]})
    shade(ax, rep)
    shade(ae, rep)
    ax.plot(t, meas, color="0.55", lw=0.6, label="measured")
    b, a = sig["before"], sig["after"]

    def label(kind, e):
        parts = []
        for win in ("calibration", "validation"):
            if e.get(win):
                parts.append(f"{win[:3]}. NRMSE {fmt(e[win]['nrmse'])}")
        return f"{kind} ({', '.join(parts)})" if parts else kind

    if np.isfinite(before).any():
        ax.plot(t, before, color="tab:red", lw=1.1, label=label("start parameters", b))
        ae.plot(t, before - meas, color="tab:red", lw=0.6)
    if np.isfinite(after).any():
        ax.plot(t, after, color="tab:blue", lw=1.1, label=label("calibrated", a))
        ae.plot(t, after - meas, color="tab:blue", lw=0.6)
    ae.axhline(0, color="k", lw=0.5)
    ax.set_ylabel(name)
    ae.set_ylabel("simulated - measured")
    ae.set_xlabel("time [s]")
    ax.legend(loc="best", fontsize=8)
    w = rep["windows"]
    ax.set_title(f"{name}: calibration {w['calibration'][0]:g}-{w['calibration'][1]:g} s (blue band)"
                 + (f", validation {w['validation'][0]:g}-{w['validation'][1]:g} s (green band)"
                    if w.get("validation") else ""), fontsize=10)
    ax.grid(alpha=0.3)
    ae.grid(alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out, f"{name}.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def objective_figure(rep, out):
    h = rep["history"]
    if not h["eval"]:
        return None
    fig, ax = plt.subplots(figsize=(8, 4.5))
    J = np.array([math.nan if v is None else v for v in h["objective"]])
    best = np.array([math.nan if v is None else v for v in h["best"]])
    ax.semilogy(h["eval"], J, ".", color="0.6", ms=4, label="evaluation")
    ax.semilogy(h["eval"], best, "-", color="tab:blue", label="best so far")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("objective (weighted NRMSE)")
    ax.set_title(f"{rep['algorithm']}: {rep['status']} after {rep['evaluations']} evaluations", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    path = os.path.join(out, "objective.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def parameter_figure(rep, out):
    h = rep["history"]
    if not h["eval"]:
        return None
    P = np.array(h["parameters"], dtype=float)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, p in enumerate(rep["parameters"]):
        ax.semilogy(h["eval"], P[:, i] / p["start"], lw=1, label=f"{p['name']} (final {p['final']:.4g})")
    ax.axhline(1, color="k", lw=0.5)
    ax.set_xlabel("evaluation")
    ax.set_ylabel("value / start value")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(out, "parameters.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main():
    ap = argparse.ArgumentParser(description="before/after figures of an edl-calibrate run")
    ap.add_argument("--report", required=True)
    ap.add_argument("--timeseries", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    try:
        with open(a.report) as f:
            rep = json.load(f)
        ts = load_series(a.timeseries)
    except (OSError, ValueError) as e:
        print(f"edl-calibrate-plot: {e}", file=sys.stderr)
        return 1
    os.makedirs(a.out, exist_ok=True)
    made = []
    for sig in rep["signals"]:
        if f"{sig['name']}_measured" not in ts:
            print(f"edl-calibrate-plot: {a.timeseries}: no column '{sig['name']}_measured'", file=sys.stderr)
            return 1
        made.append(signal_figure(rep, ts, sig, a.out))
    made += [p for p in (objective_figure(rep, a.out), parameter_figure(rep, a.out)) if p]
    print("edl-calibrate-plot: " + ", ".join(made), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

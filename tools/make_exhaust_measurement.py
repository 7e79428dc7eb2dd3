#!/usr/bin/env python3
"""Make the "measured" data of the exhaust-path calibration example.

    .venv/bin/python tools/make_exhaust_measurement.py [--out CSV] [--duration S]
        [--rate HZ] [--noise K] [--seed N] [--settle S] [--param NAME=VALUE ...]

Runs data/examples/exhaust_path/exhaust.yaml with known ("true") thermal
parameters through the project's own simulator (build/bin/edl-run) over a
realistic turbine-outlet excitation, samples the thermocouple reading 1 m after
the turbine at --rate, adds white Gaussian sensor noise of --noise K (numpy
generator with a fixed --seed) and writes the data CSV that edl-calibrate reads:

    time [s], W_exh [kg/s], T_exh [K]   (model inputs, as excited: noise-free)
    T_exh_1m [K]                         (the measured signal, with noise)

The excitation repeats a fixed pattern of operating points of a 13 l truck
engine (idle, part load, full load, motoring with fuel cut, ...): holds of
30-120 s joined by load steps (1 s) and ramps (10-60 s), with small
deterministic variations per repetition (same --seed).  All breakpoints lie
on the sample grid, so the sampled inputs reproduce the excitation exactly.
Before t = 0 the inputs are held at their first values for --settle seconds
(the engine idled before the recording), so the data starts at the steady
state of the first row, as edl-calibrate assumes by default.

The true values are written into the CSV's comment lines; the shipped model
file holds handbook estimates about 50 % off them.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, ".."))
MODEL = os.path.join(ROOT, "data", "examples", "exhaust_path", "exhaust.yaml")
EDL_RUN = os.path.join(ROOT, os.environ.get("EDL_BUILD", "build"), "bin", "edl-run")

TRUE = {"pipe.C_w": 4000.0, "pipe.hA_gw": 40.0, "loss.G": 12.0}

# operating points after the turbine: (W_exh [kg/s], T_exh [K], hold [s])
PATTERN = [
    (0.05, 430.0, 90),    # idle
    (0.16, 620.0, 60),    # part load (step)
    (0.30, 760.0, 80),    # high load (ramp)
    (0.12, 390.0, 50),    # motoring, fuel cut: cold air through a hot pipe
    (0.38, 810.0, 100),   # full load (step)
    (0.22, 700.0, 40),    # part load
    (0.06, 460.0, 120),   # idle after load: the wall cools slowly
    (0.26, 560.0, 60),    # high flow, moderate temperature
]


def excitation(duration, seed):
    """Breakpoints (t, W, T) of the piecewise-linear excitation, t in 0.1 s units."""
    rng = np.random.default_rng(seed)
    pts = [(0.0, PATTERN[0][0], PATTERN[0][1])]
    t, k = 0.0, 0
    while t < duration:
        W, T, hold = PATTERN[k % len(PATTERN)]
        rep = k // len(PATTERN)
        if rep:  # later repetitions: levels and holds vary a little
            W = round(W * (1 + 0.15 * rng.uniform(-1, 1)), 4)
            T = round(T + 30 * rng.uniform(-1, 1), 1)
            hold = int(hold * rng.uniform(0.7, 1.3))
        if k:
            ramp = 1.0 if rng.uniform() < 0.5 else float(rng.integers(10, 61))
            t = round(t + ramp, 1)
            pts.append((t, W, T))
        t = round(t + hold, 1)
        pts.append((t, W, T))
        k += 1
    out = [p for p in pts if p[0] <= duration]
    if out[-1][0] < duration:  # cut the last segment at the end
        (t0, W0, T0), (t1, W1, T1) = out[-1], pts[len(out)]
        f = (duration - t0) / (t1 - t0)
        out.append((duration, W0 + f * (W1 - W0), T0 + f * (T1 - T0)))
    return out


def model_with(params, path):
    """The shipped model with the given parameter values (text edit of the
    'C_w:', 'hA_gw:', 'G:' lines of components pipe and loss)."""
    lines, comp = [], None
    with open(MODEL) as f:
        for line in f:
            s = line.rstrip("\n")
            bare = s.split("#")[0].rstrip()
            if bare.startswith("  ") and not bare.startswith("   ") and bare.endswith(":"):
                comp = bare.strip()[:-1]
            elif s.startswith("    ") and ":" in s and comp:
                key = s.split(":")[0].strip()
                if f"{comp}.{key}" in params:
                    s = f"    {key}: {params[comp + '.' + key]!r}"
            if s.startswith("thermo:"):
                continue
            lines.append(s)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "data", "examples", "exhaust_path",
                                                  "exhaust_measured.csv"))
    ap.add_argument("--duration", type=float, default=1200.0, help="length of the record [s]")
    ap.add_argument("--rate", type=float, default=10.0, help="sample rate [Hz] (divides 10)")
    ap.add_argument("--noise", type=float, default=1.0, help="sensor noise, standard deviation [K]")
    ap.add_argument("--seed", type=int, default=2011)
    ap.add_argument("--settle", type=float, default=3000.0, help="constant inputs before t = 0 [s]")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="override a true value, e.g. pipe.C_w=5000")
    a = ap.parse_args()
    params = dict(TRUE)
    for p in a.param:
        k, v = p.split("=", 1)
        if k not in params:
            sys.exit(f"make_exhaust_measurement: unknown parameter '{k}' (expected {', '.join(TRUE)})")
        params[k] = float(v)
    dt = 1.0 / a.rate
    if abs(round(dt * 10) - dt * 10) > 1e-9:
        sys.exit("make_exhaust_measurement: --rate must divide 10 Hz (10, 5, 2, 1, 0.5, ...)")
    exc = excitation(a.duration, a.seed)
    with tempfile.TemporaryDirectory() as tmp:
        model = os.path.join(tmp, "exhaust_true.yaml")
        model_with(params, model)
        with open(model) as f:
            text = f.read()
        for k, v in params.items():  # the substitution took place
            assert f"    {k.split('.')[1]}: {v!r}" in text, k
        cyc = os.path.join(tmp, "excitation.csv")
        with open(cyc, "w") as f:
            f.write("time,W_exh,T_exh\n")
            # the settling phase runs from 0 to --settle (libedl's run loop
            # wants non-negative times); the record starts at --settle
            f.write(f"0.0,{exc[0][1]!r},{exc[0][2]!r}\n")
            for t, W, T in exc:
                f.write(f"{round(t + a.settle, 1)!r},{W!r},{T!r}\n")
        out = os.path.join(tmp, "truth.csv")
        # 0.1 s output grid from the settling start: rows fall on the sample grid
        subprocess.run([EDL_RUN, model, "--cycle", cyc, "--out", out, "--dt-out", "0.1",
                        "--rtol", "1e-9", "--atol", "1e-9", "--init-given", "--quiet"],
                       check=True)
        truth = np.genfromtxt(out, delimiter=",", names=True)
    step = int(round(dt * 10))
    keep = truth["time"] >= a.settle - 1e-6
    tr = {k: truth[k][keep][::step] for k in truth.dtype.names}
    t = np.round(tr["time"] - a.settle, 6)
    et, eW, eT = (np.array(c) for c in zip(*exc))
    W = np.interp(t, et, eW)
    T = np.interp(t, et, eT)
    rng = np.random.default_rng(a.seed + 1)
    meas = tr["T_exh_1m"] + rng.normal(0.0, a.noise, t.size)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as f:
        f.write("# Exhaust path calibration example: synthetic measurement made by\n")
        f.write("#   tools/make_exhaust_measurement.py --duration %g --rate %g --noise %g --seed %d --settle %g\n"
                % (a.duration, a.rate, a.noise, a.seed, a.settle))
        f.write("# simulating data/examples/exhaust_path/exhaust.yaml (build/bin/edl-run, rtol 1e-9) with\n")
        f.write("# the true values " + ", ".join(f"{k} = {v:g}" for k, v in params.items()) + "\n")
        f.write("# time [s]; inputs W_exh [kg/s], T_exh [K] as excited (noise-free); T_exh_1m [K]:\n")
        f.write("# thermocouple 1 m after the turbine (2 s lag) with white noise of %g K.\n" % a.noise)
        f.write("time,W_exh,T_exh,T_exh_1m\n")
        for i in range(t.size):
            f.write(f"{t[i]:.1f},{W[i]:.9g},{T[i]:.9g},{meas[i]:.4f}\n")
    print(f"make_exhaust_measurement: {t.size} rows, {t[0]:g}..{t[-1]:g} s -> {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()

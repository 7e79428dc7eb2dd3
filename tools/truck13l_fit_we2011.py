#!/usr/bin/env python3
"""Fit the two truck13l parameters that have no counterpart in the WE2011
equations to the WE2011 engine (same hardware): the cylinder's heat fraction
x_heat (energy-balance exhaust temperature) against WE2011's cylinder-out
temperature T_e, and the EGR valve's loss coefficient zeta against WE2011's
EGR flow W_egr (the valve, cooler and venturi of truck13l together are
WE2011's lumped EGR restriction).

Both engines are solved to steady state at fitting points that are NOT the
agreement points of tests/python/test_truck13l.py; the objective is the sum
of squared relative errors of T_e and W_egr over them, minimised on a grid.
Prints the table and the best pair; the values go into truck13l.yaml by hand
(with this script named as their source).

    tools/truck13l_fit_we2011.py [--build build]
"""
import argparse
import csv
import itertools
import os
import re
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TRUCK = os.path.join(ROOT, "data/engines/truck13l/truck13l.yaml")
WE = os.path.join(ROOT, "data/engines/we2011/we2011.yaml")

# n_e [rpm], u_delta [mg], u_egr [%], u_vgt [%]: speeds and loads across the map
POINTS = [(n, *load) for n in (1100, 1400, 1700)
          for load in ((70, 30, 60), (120, 60, 45), (100, 15, 80), (150, 40, 35))]
X_HEAT = [0.14 + 0.02 * i for i in range(7)]        # 0.14 .. 0.26
ZETA = [200 + 25 * i for i in range(5)]             # 200 .. 300
TIMEOUT = 60  # s per steady-state run: a pair without steady states within it is skipped


def steady(build, model, pts_csv, out_csv):
    subprocess.run([os.path.join(build, "bin", "edl-steady"), model, "--points", pts_csv,
                    "--out", out_csv], check=True, capture_output=True, text=True, timeout=TIMEOUT)
    with open(out_csv) as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


def with_params(text, x_heat, zeta):
    text, n1 = re.subn(r"(\n    x_heat: )[0-9.eE+-]+", lambda m: f"{m.group(1)}{x_heat:g}", text)
    text, n2 = re.subn(r"(egr_valve: \{plugin: edl.valve.measured, zeta: )[0-9.eE+-]+",
                       lambda m: f"{m.group(1)}{zeta:g}", text)
    assert n1 == 1 and n2 == 1, "x_heat or the EGR valve's zeta not found in truck13l.yaml"
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    a = ap.parse_args()
    base = open(TRUCK).read()
    with tempfile.TemporaryDirectory() as d:
        pts = os.path.join(d, "pts.csv")
        with open(pts, "w") as f:
            f.write("n_e,u_delta,u_egr,u_vgt\n" + "".join(",".join(map(str, p)) + "\n" for p in POINTS))
        we = steady(a.build, WE, pts, os.path.join(d, "we.csv"))
        # the variant sits beside the original so its map paths resolve
        variant = os.path.join(os.path.dirname(TRUCK), f".fit_{os.getpid()}.yaml")
        best = None
        try:
            for xh, z in itertools.product(X_HEAT, ZETA):
                with open(variant, "w") as f:
                    f.write(with_params(base, xh, z))
                try:
                    tr = steady(a.build, variant, pts, os.path.join(d, "tr.csv"))
                except (subprocess.TimeoutExpired, subprocess.CalledProcessError):
                    print(f"x_heat {xh:.2f}  zeta {z:4.0f}  no steady state at every point", flush=True)
                    continue
                J = sum((float(t[k]) / float(w[k]) - 1.0) ** 2 for t, w in zip(tr, we) for k in ("T_e", "W_egr"))
                rms = (J / (2 * len(POINTS))) ** 0.5
                print(f"x_heat {xh:.2f}  zeta {z:4.0f}  RMS relative error (T_e, W_egr) {100 * rms:5.2f} %", flush=True)
                if best is None or rms < best[0]:
                    best = (rms, xh, z)
        finally:
            os.remove(variant)
    print(f"best: x_heat {best[1]:.2f}, zeta {best[2]:.0f} (RMS {100 * best[0]:.2f} % over {len(POINTS)} points)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""edl-cycle — the WHTC and WHSC denormalised for an engine (UN GTR No. 4).

    edl-cycle --full-load FL.csv --cycle whtc|whsc|FILE --n-idle RPM --out OUT.csv
              [--open-loop [--schedule NAME=KNOTS ...]] [--info]

Input: a full-load curve (columns speed_rpm, torque_Nm; with --open-loop also
fuel and fuel_zero_torque, as written by edl-fullload) and a normalised cycle:
`whtc` (data/cycles/whtc_normalized.csv: time_s,speed_pct,torque_pct, "m" for
motoring), `whsc` (data/cycles/whsc_modes.csv: mode,speed_pct,load_pct,...,
length_s) or a file of either layout.

Reference speeds (GTR No. 4, 7.4.6), with the full-load torque linear between
the points of the table and the power P = M n exact on it:
    P_max   the maximum power over the curve
    n_lo    the lowest speed where P = 55 % of P_max
    n_hi    the highest speed where P = 70 % of P_max
    n_95h   the highest speed where P = 95 % of P_max
    n_pref  the speed where the integral of the full-load torque from n_idle
            reaches 51 % of the integral from n_idle to n_95h
Denormalisation:
    n = n_norm/100 (0.45 n_lo + 0.45 n_pref + 0.1 n_hi - n_idle) 2.0327 + n_idle
    M_demand = M_norm/100 M_fl(n)          (M_fl: the full-load torque at n)
Motoring points ("m") are written as a fuel cut: motoring = 1 and M_demand = 0
(no negative torque demand; GTR No. 4 would ask for -40 % of the positive
torque or a measured motoring curve; a closed-loop EECU may map motoring = 1
to its own fuel cut).

WHSC: the modes in order at 1 Hz; each mode's length includes the 20 s linear
ramp into it (--ramp): speed and torque demand move linearly in rpm and N m
from the previous mode's set point, then hold.  Mode 1 (idle) starts the
cycle at its set point (no previous mode); mode 0 (motoring) is not run.
The time column runs 0 .. sum of the lengths (1895 s: 1896 samples).  The
WHTC keeps its schedule's time column (1 .. 1800 s).

Output columns: time, n_e [rpm] (named by --speed-input), M_demand [N m],
motoring [0/1].

--open-loop (engines without an EECU): a fuel column (--fuel-input, default
u_delta) from the torque demand.  At each speed the fuel-versus-torque
relation is taken as the straight line (a Willans line) through
(0, fuel_zero_torque(n)) and (M_fl(n), fuel_fl(n)), both interpolated
linearly in speed from the full-load table:
    fuel = fuel_zero_torque(n) + M_demand/M_fl(n) (fuel_fl(n) - fuel_zero_torque(n))
and fuel = --fuel-cut (0) where motoring = 1.  This is an approximation: it
ignores the change of pumping work with boost and EGR at part load, so the
engine's torque does not follow M_demand exactly; an EECU component with
closed-loop torque control replaces it.  Further input columns come from
--schedule NAME=KNOTS: a piecewise-linear function of the load
L = M_demand/M_fl(n) (0 when motoring), KNOTS = value@load,value@load,...
where a value is a number or `fl` (the column NAME of the full-load table at
that speed), constant beyond the first and last knot.  E.g. for WE2011:
    --schedule u_egr=40@0.3,0@0.8   --schedule u_vgt=60@0,fl@1
The full-load table may have the rows of a governor: speeds above those of the
table take the torque of its last point (a warning).

Every output starts with comment lines stating the source files, the
reference speeds and the options (no date: reruns give the same file).
--info prints the reference speeds as JSON on stdout.
Exit status: 0 ok, 1 bad input, 2 usage.
"""
import argparse
import hashlib
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROG = "edl-cycle"
WHTC = ROOT / "data" / "cycles" / "whtc_normalized.csv"
WHSC = ROOT / "data" / "cycles" / "whsc_modes.csv"


class ToolError(Exception):
    pass


# ---------------------------------------------------------------------------
# GTR No. 4 reference speeds on a piecewise-linear full-load torque curve
# ---------------------------------------------------------------------------
def _power_crossings(n, M, level):
    """All speeds where P(n) = M(n) n equals `level` (same units as M n),
    with M linear on each segment: P quadratic, roots solved exactly."""
    out = []
    for i in range(len(n) - 1):
        n0, n1, M0, M1 = n[i], n[i + 1], M[i], M[i + 1]
        s = (M1 - M0) / (n1 - n0)
        # P(x) = (M0 + s (x - n0)) x = s x^2 + (M0 - s n0) x
        a, b, c = s, M0 - s * n0, -level
        roots = []
        if abs(a) < 1e-15 * max(1.0, abs(b)):
            if b != 0:
                roots = [-c / b]
        else:
            d = b * b - 4 * a * c
            if d >= 0:
                q = math.sqrt(d)
                roots = [(-b - q) / (2 * a), (-b + q) / (2 * a)]
        tol = 1e-9 * (n1 - n0)
        for r in roots:
            if n0 - tol <= r <= n1 + tol:
                out.append(min(max(r, n0), n1))
    return sorted(out)


def _power_max(n, M):
    """(n at P_max, P_max in M n units) over the piecewise-linear curve."""
    best = max(((x * y, x) for x, y in zip(n, M)))
    for i in range(len(n) - 1):
        n0, n1, M0, M1 = n[i], n[i + 1], M[i], M[i + 1]
        s = (M1 - M0) / (n1 - n0)
        if s < 0:  # interior maximum of s x^2 + (M0 - s n0) x
            x = -(M0 - s * n0) / (2 * s)
            if n0 < x < n1:
                best = max(best, ((M0 + s * (x - n0)) * x, x))
    return best[1], best[0]


def _torque_integral(n, M, x0, x1):
    """Integral of the piecewise-linear torque from x0 to x1."""
    xs = [x0] + [v for v in n if x0 < v < x1] + [x1]
    ys = np.interp(xs, n, M)
    return float(np.trapezoid(ys, xs)) if hasattr(np, "trapezoid") else float(np.trapz(ys, xs))


def _integral_reaches(n, M, x0, target):
    """Speed x where the integral of the torque from x0 reaches target."""
    xs = [x0] + [v for v in n if v > x0]
    acc = 0.0
    for i in range(len(xs) - 1):
        a, b = xs[i], xs[i + 1]
        Ma, Mb = float(np.interp(a, n, M)), float(np.interp(b, n, M))
        seg = 0.5 * (Ma + Mb) * (b - a)
        if acc + seg >= target:
            # integral over [a, a+h] of Ma + s t = Ma h + s h^2 / 2 = rest
            rest, s = target - acc, (Mb - Ma) / (b - a)
            if abs(s) < 1e-15:
                h = rest / Ma
            else:
                h = (-Ma + math.sqrt(max(0.0, Ma * Ma + 2 * s * rest))) / s
            return a + min(max(h, 0.0), b - a)
        acc += seg
    raise ToolError("full-load torque integral never reaches its 51 % point")


def gtr_speeds(speed, torque, n_idle):
    """Reference speeds of GTR No. 4 (7.4.6) for a full-load curve given as
    points (speed [rpm], torque [N m]), linear between them."""
    n = [float(x) for x in speed]
    M = [float(x) for x in torque]
    if len(n) < 2 or any(b <= a for a, b in zip(n, n[1:])):
        raise ToolError("full-load curve: need at least two speeds, strictly increasing")
    if not (n[0] <= n_idle < n[-1]):
        raise ToolError(f"n_idle = {n_idle:g} rpm is outside the full-load curve ({n[0]:g} .. {n[-1]:g} rpm)")
    n_pmax, pm = _power_max(n, M)
    P = [a * b for a, b in zip(n, M)]

    def lowest(f):
        c = _power_crossings(n, M, f * pm)
        up = [x for x in c]
        if P[0] >= f * pm:
            raise ToolError(f"power at the lowest speed {n[0]:g} rpm is already {100 * f:g} % of P_max: "
                            "the full-load curve must start lower")
        return up[0]

    def highest(f):
        c = _power_crossings(n, M, f * pm)
        if P[-1] >= f * pm * (1 + 1e-12):
            raise ToolError(f"power at the highest speed {n[-1]:g} rpm is still above {100 * f:g} % of P_max: "
                            "the full-load curve must extend beyond n_hi (with its governor part)")
        return c[-1]

    n_lo, n_hi, n_95h = lowest(0.55), highest(0.70), highest(0.95)
    total = _torque_integral(n, M, n_idle, n_95h)
    n_pref = _integral_reaches(n, M, n_idle, 0.51 * total)
    n_100 = (0.45 * n_lo + 0.45 * n_pref + 0.1 * n_hi - n_idle) * 2.0327 + n_idle
    return dict(n_idle=n_idle, n_lo=n_lo, n_pref=n_pref, n_hi=n_hi, n_95h=n_95h,
                n_Pmax=n_pmax, P_max_kW=pm * math.pi / 30 / 1000, n_100=n_100,
                M_max=max(M), n_Mmax=n[int(np.argmax(M))])


def denorm_speed(pct, sp):
    """GTR No. 4 speed denormalisation, sp from gtr_speeds."""
    pct = np.asarray(pct, dtype=float)
    return pct / 100.0 * (0.45 * sp["n_lo"] + 0.45 * sp["n_pref"] + 0.1 * sp["n_hi"] - sp["n_idle"]) \
        * 2.0327 + sp["n_idle"]


# ---------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------
def read_csv(path, what):
    """(comment lines, header, rows of strings) of a CSV with '#' comments."""
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise ToolError(f"{path}: {e.strerror} ({what})")
    comments, body = [], []
    for i, ln in enumerate(lines, 1):
        if not ln.strip():
            continue
        if ln.lstrip().startswith("#") and not body:
            comments.append(ln.lstrip()[1:].strip())
        elif ln.lstrip().startswith("#"):
            continue
        else:
            body.append((i, [c.strip() for c in ln.split(",")]))
    if not body:
        raise ToolError(f"{path}: no header line ({what})")
    header = body[0][1]
    rows = body[1:]
    for i, r in rows:
        if len(r) != len(header):
            raise ToolError(f"{path}:{i}: {len(r)} fields, the header has {len(header)}")
    return comments, header, rows


def column(path, header, rows, name, what, allow=()):
    if name not in header:
        raise ToolError(f"{path}: no column '{name}' ({what}; columns: {', '.join(header)})")
    j = header.index(name)
    out = []
    for i, r in rows:
        v = r[j]
        if v in allow:
            out.append(v)
            continue
        try:
            x = float(v)
        except ValueError:
            raise ToolError(f"{path}:{i}: column '{name}': '{v}' is not a number")
        if not math.isfinite(x):
            raise ToolError(f"{path}:{i}: column '{name}': '{v}' is not finite")
        out.append(x)
    return out


class FullLoad:
    def __init__(self, path):
        self.path = Path(path)
        self.comments, h, rows = read_csv(path, "full-load curve")
        self.header = h
        self.speed = np.array(column(path, h, rows, "speed_rpm", "full-load curve"))
        self.torque = np.array(column(path, h, rows, "torque_Nm", "full-load curve"))
        if len(self.speed) < 2 or np.any(np.diff(self.speed) <= 0):
            raise ToolError(f"{path}: speed_rpm must increase strictly over at least two rows")
        self.cols, self.bad = {}, {}
        for name in h:
            if name not in ("speed_rpm", "torque_Nm"):
                try:
                    self.cols[name] = np.array(column(path, h, rows, name, "full-load curve"))
                except ToolError as e:
                    self.bad[name] = str(e)  # unusable extra columns: an error only if needed
        self.sha = hashlib.sha256(self.path.read_bytes()).hexdigest()[:16]

    def at(self, name, n):
        ys = self.torque if name == "torque_Nm" else self.cols.get(name)
        if ys is None:
            raise ToolError(self.bad.get(name, f"{self.path}: no column '{name}'"))
        return np.interp(n, self.speed, ys)


def load_transient(path):
    comments, h, rows = read_csv(path, "normalised transient cycle")
    t = np.array(column(path, h, rows, "time_s" if "time_s" in h else "time", "cycle time"))
    sp = np.array(column(path, h, rows, "speed_pct", "normalised speed"))
    tq = column(path, h, rows, "torque_pct", "normalised torque", allow=("m", "M"))
    mot = np.array([1 if v in ("m", "M") else 0 for v in tq])
    tq = np.array([0.0 if v in ("m", "M") else v for v in tq])
    if np.any(np.diff(t) <= 0):
        raise ToolError(f"{path}: time must increase strictly")
    return t, sp, tq, mot


def load_modes(path):
    comments, h, rows = read_csv(path, "normalised modal cycle")
    mode = column(path, h, rows, "mode", "mode number")
    sp = column(path, h, rows, "speed_pct", "normalised speed")
    ld = column(path, h, rows, "load_pct", "normalised load")
    ln = column(path, h, rows, "length_s", "mode length including the ramp")
    return mode, sp, ld, ln


def whsc_timeline(speed, torque, lengths, ramp=20.0, dt=1.0):
    """Sample the ramped modal cycle: set points (speed[k], torque[k]) held
    for lengths[k] seconds each, the first `ramp` seconds of every mode but
    the first a linear ramp from the previous set point.  Returns t, n, M."""
    tb, nb, Mb = [0.0], [speed[0]], [torque[0]]
    t = 0.0
    for k, L in enumerate(lengths):
        if L < ramp and k > 0:
            raise ToolError(f"mode {k + 1}: length {L:g} s is shorter than the {ramp:g} s ramp")
        if k > 0:
            t_r = t + ramp
            tb.append(t_r); nb.append(speed[k]); Mb.append(torque[k])
        t += L
        tb.append(t); nb.append(speed[k]); Mb.append(torque[k])
    ts = np.arange(0.0, t + 1e-9, dt)
    return ts, np.interp(ts, tb, nb), np.interp(ts, tb, Mb)


def parse_schedule(spec):
    if "=" not in spec:
        raise ToolError(f"--schedule: expected NAME=value@load,..., got '{spec}'")
    name, knots = spec.split("=", 1)
    pts = []
    for item in knots.split(","):
        item = item.strip()
        if not item:
            continue
        if "@" not in item:
            raise ToolError(f"--schedule {name}: knot '{item}' is not value@load")
        v, l = item.split("@", 1)
        try:
            l = float(l)
        except ValueError:
            raise ToolError(f"--schedule {name}: load '{l}' is not a number")
        if v.strip() != "fl":
            try:
                v = float(v)
            except ValueError:
                raise ToolError(f"--schedule {name}: value '{v}' is neither a number nor 'fl'")
        else:
            v = "fl"
        pts.append((l, v))
    if not pts:
        raise ToolError(f"--schedule {name}: no knots")
    pts.sort(key=lambda p: p[0])
    if any(b[0] <= a[0] for a, b in zip(pts, pts[1:])):
        raise ToolError(f"--schedule {name}: loads must differ")
    return name.strip(), pts


def eval_schedule(name, pts, load, n, fl):
    vals = np.empty((len(pts), len(n)))
    for k, (_, v) in enumerate(pts):
        vals[k] = fl.at(name, n) if v == "fl" else v
    loads = np.array([p[0] for p in pts])
    out = np.empty(len(n))
    for i in range(len(n)):
        out[i] = np.interp(load[i], loads, vals[:, i])
    return out


def relpath(p):
    p = Path(p).resolve()
    try:
        return str(p.relative_to(ROOT))
    except ValueError:
        return str(p)


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="See the header of cli/edl-cycle.py for the method.")
    ap.add_argument("--full-load", "-f", required=True, help="full-load curve CSV (edl-fullload)")
    ap.add_argument("--cycle", "-c", default="whtc", help="whtc, whsc or a normalised cycle file")
    ap.add_argument("--n-idle", type=float, help="idle speed [rpm] (default: the lowest speed of the curve)")
    ap.add_argument("--out", "-o")
    ap.add_argument("--speed-input", default="n_e")
    ap.add_argument("--open-loop", action="store_true", help="add the fuel column (Willans-line approximation)")
    ap.add_argument("--fuel-input", default="u_delta")
    ap.add_argument("--fuel-cut", type=float, default=0.0, help="fuel at motoring points (default 0)")
    ap.add_argument("--schedule", action="append", default=[], metavar="NAME=v@L,...",
                    help="further input columns over the load (with --open-loop)")
    ap.add_argument("--ramp", type=float, default=20.0, help="WHSC ramp into each mode [s] (default 20)")
    ap.add_argument("--info", action="store_true", help="print the reference speeds as JSON")
    ap.add_argument("--note", action="append", default=[], help="a further comment line for the output")
    a = ap.parse_args(argv)
    try:
        if not a.out and not a.info:
            raise ToolError("give --out OUT.csv (or --info)")
        fl = FullLoad(a.full_load)
        n_idle = a.n_idle if a.n_idle is not None else float(fl.speed[0])
        sp = gtr_speeds(fl.speed, fl.torque, n_idle)
        if a.info:
            print(json.dumps({k: round(v, 3) for k, v in sp.items()}, indent=2))
            if not a.out:
                return 0
        kind = a.cycle.lower()
        src = WHTC if kind == "whtc" else WHSC if kind == "whsc" else Path(a.cycle)
        if kind not in ("whtc", "whsc"):
            _, h, _ = read_csv(src, "normalised cycle")
            kind = "whsc" if "length_s" in h else "whtc"
        if kind == "whtc":
            t, spct, tpct, mot = load_transient(src)
            n = denorm_speed(spct, sp)
            load = np.where(mot == 1, 0.0, tpct / 100.0)
            M = load * fl.at("torque_Nm", n)
            what = "WHTC"
        else:
            mode, spct, lpct, lengths = load_modes(src)
            n_set = denorm_speed(spct, sp)
            M_set = np.array(lpct) / 100.0 * fl.at("torque_Nm", n_set)
            t, n, M = whsc_timeline(list(n_set), list(M_set), lengths, a.ramp)
            mot = np.zeros(len(t), dtype=int)
            Mfl = fl.at("torque_Nm", n)
            load = np.where(Mfl > 0, M / np.where(Mfl > 0, Mfl, 1.0), 0.0)
            what = "WHSC"
        if n.max() > fl.speed[-1] + 1e-9 or n.min() < fl.speed[0] - 1e-9:
            print(f"{PROG}: warning: cycle speeds {n.min():.0f}..{n.max():.0f} rpm leave the full-load curve "
                  f"({fl.speed[0]:g}..{fl.speed[-1]:g} rpm): its end values are used", file=sys.stderr)
        cols = {"time": t, a.speed_input: n, "M_demand": M, "motoring": mot}
        notes = []
        if a.open_loop:
            for need in ("fuel", "fuel_zero_torque"):
                if need in fl.bad:
                    raise ToolError(fl.bad[need])
                if need not in fl.cols:
                    raise ToolError(f"{fl.path}: --open-loop needs the column '{need}' (write the curve "
                                    "with edl-fullload)")
            f0, ffl = fl.at("fuel_zero_torque", n), fl.at("fuel", n)
            fuel = f0 + load * (ffl - f0)
            cols[a.fuel_input] = np.where(mot == 1, a.fuel_cut, fuel)
            notes.append(f"Open loop: {a.fuel_input} = fuel_zero_torque(n) + L (fuel(n) - fuel_zero_torque(n)), "
                         f"L = M_demand/M_fl(n), the line through zero and full load at that speed "
                         f"(an approximation: no closed-loop torque control); {a.fuel_input} = {a.fuel_cut:g} "
                         "when motoring.")
            for spec in a.schedule:
                name, pts = parse_schedule(spec)
                if any(v == "fl" for _, v in pts) and name in fl.bad:
                    raise ToolError(fl.bad[name])
                if any(v == "fl" for _, v in pts) and name not in fl.cols:
                    raise ToolError(f"--schedule {name}: 'fl' needs the column '{name}' in {fl.path}")
                cols[name] = eval_schedule(name, pts, load, n, fl)
                notes.append(f"{name} over the load L (0 when motoring): " + ", ".join(
                    f"{v if v == 'fl' else format(v, 'g')} at L = {l:g}" for l, v in pts)
                    + " (fl: the full-load curve's value at that speed), linear between, constant outside.")
        elif a.schedule:
            raise ToolError("--schedule needs --open-loop")

        header = [
            f"{what} denormalised per UN GTR No. 4 by cli/edl-cycle.py from {relpath(src)} and the full-load",
            f"curve {relpath(fl.path)} (sha256 {fl.sha}...), torque linear between its points.",
            "Reference speeds [rpm]: " + ", ".join(f"{k} = {sp[k]:.1f}" for k in
                                                   ("n_idle", "n_lo", "n_pref", "n_hi", "n_95h")) +
            f"; P_max = {sp['P_max_kW']:.1f} kW at {sp['n_Pmax']:.0f} rpm; 100 % speed = {sp['n_100']:.1f} rpm.",
            f"n = n_norm/100 (0.45 n_lo + 0.45 n_pref + 0.1 n_hi - n_idle) 2.0327 + n_idle; "
            "M_demand = M_norm/100 M_fl(n) [N m].",
            "Motoring points (m): motoring = 1, M_demand = 0 (fuel cut, no negative torque demand).",
        ]
        if what == "WHSC":
            header.append(f"Modes in order at 1 Hz, lengths including a {a.ramp:g} s linear ramp (rpm, N m) "
                          f"into each mode but the first; {len(t) - 1:g} s in total.")
        header += notes + a.note
        header.append("Columns: time [s], " + ", ".join(
            f"{k} [{u}]" for k, u in [(a.speed_input, "rpm"), ("M_demand", "N m"), ("motoring", "0/1")])
            + (f", {a.fuel_input} [fuel unit of the curve]" if a.open_loop else "")
            + "".join(f", {k}" for k in list(cols)[5:]))
        cmd = list(argv if argv is not None else sys.argv[1:])
        cmd = [x for i, x in enumerate(cmd) if x != "--note" and (i == 0 or cmd[i - 1] != "--note")]
        cmd = [x for x in cmd if not x.startswith("--note=")] + (["--note ..."] if a.note else [])
        header.append("Command: edl-cycle " + " ".join(
            relpath(x) if os.path.isabs(x) and Path(x).resolve().is_relative_to(ROOT) else x for x in cmd))
        out = Path(a.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        fmts = {"time": "{:g}", a.speed_input: "{:.2f}", "M_demand": "{:.2f}", "motoring": "{:d}",
                a.fuel_input: "{:.4f}"}
        with open(out, "w") as f:
            for c in header:
                f.write("# " + c + "\n")
            f.write(",".join(cols) + "\n")
            names = list(cols)
            arrs = [cols[k] for k in names]
            for i in range(len(t)):
                f.write(",".join(fmts.get(k, "{:.3f}").format(int(v[i]) if k == "motoring" else float(v[i]))
                                 for k, v in zip(names, arrs)) + "\n")
    except ToolError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

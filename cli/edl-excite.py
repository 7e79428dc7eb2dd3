#!/usr/bin/env python3
"""edl-excite — an identification-style excitation cycle for an engine.

    edl-excite --out OUT.csv [--duration 1200] [--seed 1]
               [--range NAME=LO:HI ...] [--hold 6:30] [--ramp 5:30] [--ramp-share 0.3]
               [--rate NAME=R ...] [--step-time 0.1] [--settle 10] [--dt S]

Every input (one --range each; default the WE2011 inputs n_e 1000:1900 rpm,
u_delta 60:200 mg/cycle/cyl, u_egr 0:80 %, u_vgt 25:100 %) gets its own
sequence of levels, independent of the others: it starts at the middle of its
range for --settle seconds (a benign operating point to start from), then
repeatedly holds a level for a time drawn from --hold [s] (long enough for the
turbocharger to settle, several seconds) and moves to a new level drawn
uniformly from its range, at least --min-change of the range away from the
last one.  The move is a ramp over a time drawn from --ramp with probability
--ramp-share, else a step (a linear move over --step-time seconds, so that the
time column stays strictly increasing).  --rate NAME=R bounds the rate of an
input [unit/s] (default n_e=200 rpm/s: a dynamometer does not step speed):
a move never takes less than |change|/R.

The random draws come from Python's random.Random seeded with
"edl-excite:<seed>:<input>", so a seed gives the same file on any machine and
the sequence of one input does not depend on the others.

The cycle is piecewise linear: the output has a row at every breakpoint of
any input (edl-run interpolates linearly between rows); --dt S samples it at
a fixed step instead.  Columns: time [s], then the inputs in --range order.
Exit status: 0 ok, 1 bad options, 2 usage.
"""
import argparse
import math
import os
import random
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROG = "edl-excite"
DEFAULT_RANGES = [("n_e", 1000.0, 1900.0), ("u_delta", 60.0, 200.0), ("u_egr", 0.0, 80.0),
                  ("u_vgt", 25.0, 100.0)]
DEFAULT_RATES = {"n_e": 200.0}


class ToolError(Exception):
    pass


def pair(spec, what):
    try:
        a, b = (float(x) for x in spec.split(":"))
    except ValueError:
        raise ToolError(f"{what}: expected LO:HI, got '{spec}'")
    if not (math.isfinite(a) and math.isfinite(b)) or b < a:
        raise ToolError(f"{what}: expected LO <= HI, got '{spec}'")
    return a, b


def sequence(name, lo, hi, duration, seed, hold, ramp, ramp_share, rate, step_time, settle, min_change):
    """Breakpoints [(t, value)] of one input over [0, duration]."""
    rng = random.Random(f"edl-excite:{seed}:{name}")
    v = 0.5 * (lo + hi)
    pts = [(0.0, v)]
    # the first move of each input at its own time after the settling
    t = round(settle + rng.uniform(0.0, hold[1]), 3)  # breakpoints on a millisecond grid
    span = hi - lo
    while t < duration:
        pts.append((t, v))
        if span <= 0:
            break
        while True:
            new = rng.uniform(lo, hi)
            if abs(new - v) >= min_change * span:
                break
        d = rng.uniform(*ramp) if rng.random() < ramp_share else step_time
        if rate:
            d = max(d, abs(new - v) / rate)
        t = round(t + max(d, 1e-3), 3)
        v = new
        pts.append((t, v))
        t = round(t + rng.uniform(*hold), 3)
    pts.append((max(t, duration), v))
    # cut at the duration
    out = []
    for (t0, v0), (t1, v1) in zip(pts, pts[1:] + [pts[-1]]):
        if t0 > duration:
            break
        out.append((t0, v0))
        if t1 > duration > t0:
            out.append((duration, v0 + (v1 - v0) * (duration - t0) / (t1 - t0)))
            break
    if out[-1][0] < duration:
        out.append((duration, out[-1][1]))
    # drop repeated times (a hold of zero length)
    clean = [out[0]]
    for p in out[1:]:
        if p[0] > clean[-1][0] + 1e-9:
            clean.append(p)
        else:
            clean[-1] = p
    return clean


def relpath(x):
    """An absolute path inside the tree, relative to it (reproducible comments)."""
    if os.path.isabs(x):
        try:
            return str(Path(x).resolve().relative_to(ROOT))
        except ValueError:
            return x
    return x


def interp(x, pts):
    """Value at x of the piecewise-linear function through pts (sorted)."""
    lo, hi = 0, len(pts) - 1
    if x <= pts[0][0]:
        return pts[0][1]
    if x >= pts[-1][0]:
        return pts[-1][1]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if pts[mid][0] <= x:
            lo = mid
        else:
            hi = mid
    (t0, v0), (t1, v1) = pts[lo], pts[hi]
    return v0 + (v1 - v0) * (x - t0) / (t1 - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="See the header of cli/edl-excite.py for the method.")
    ap.add_argument("--out", "-o", required=True)
    ap.add_argument("--duration", type=float, default=1200.0, help="[s] (default 1200: 20 min)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--range", action="append", default=[], metavar="NAME=LO:HI")
    ap.add_argument("--hold", default="6:30", help="hold time range [s] (default 6:30)")
    ap.add_argument("--ramp", default="5:30", help="ramp time range [s] (default 5:30)")
    ap.add_argument("--ramp-share", type=float, default=0.3, help="share of moves that are ramps (default 0.3)")
    ap.add_argument("--rate", action="append", default=[], metavar="NAME=R",
                    help="rate bound [unit/s] (default n_e=200)")
    ap.add_argument("--step-time", type=float, default=0.1, help="duration of a step [s] (default 0.1)")
    ap.add_argument("--settle", type=float, default=10.0, help="initial time at the mid-range point [s]")
    ap.add_argument("--min-change", type=float, default=0.15, help="smallest move, share of the range")
    ap.add_argument("--dt", type=float, help="sample at this fixed step [s] instead of the breakpoints")
    a = ap.parse_args(argv)
    try:
        ranges = []
        for spec in a.range:
            if "=" not in spec:
                raise ToolError(f"--range: expected NAME=LO:HI, got '{spec}'")
            k, v = spec.split("=", 1)
            k = k.strip()
            if not k or k == "time" or any(r[0] == k for r in ranges):
                raise ToolError(f"--range: bad or repeated input name '{k}'")
            ranges.append((k, *pair(v, f"--range {k}")))
        if not ranges:
            ranges = list(DEFAULT_RANGES)
        rates = dict(DEFAULT_RATES)
        for spec in a.rate:
            if "=" not in spec:
                raise ToolError(f"--rate: expected NAME=R, got '{spec}'")
            k, v = spec.split("=", 1)
            try:
                rates[k.strip()] = float(v)
            except ValueError:
                raise ToolError(f"--rate {k}: '{v}' is not a number")
            if rates[k.strip()] < 0:
                raise ToolError(f"--rate {k}: must not be negative")
        hold, ramp = pair(a.hold, "--hold"), pair(a.ramp, "--ramp")
        if not a.duration > 0:
            raise ToolError("--duration must be positive")
        if hold[0] <= 0:
            raise ToolError("--hold: the shortest hold must be positive")
        if not a.step_time > 0:
            raise ToolError("--step-time must be positive")
        if not 0 <= a.ramp_share <= 1:
            raise ToolError("--ramp-share must be in [0, 1]")
        if not 0 <= a.min_change < 0.5:
            raise ToolError("--min-change must be in [0, 0.5)")
        if a.dt is not None and not a.dt > 0:
            raise ToolError("--dt must be positive")
        if not 0 <= a.settle < a.duration:
            raise ToolError("--settle must be in [0, duration)")

        seqs = {}
        for name, lo, hi in ranges:
            r = rates.get(name) or None
            seqs[name] = sequence(name, lo, hi, a.duration, a.seed, hold, ramp, a.ramp_share, r,
                                  a.step_time, a.settle, a.min_change)
        if a.dt:
            n = int(math.floor(a.duration / a.dt + 1e-9))
            times = [i * a.dt for i in range(n + 1)]
            if a.duration - times[-1] > 1e-9:
                times.append(a.duration)
        else:
            # every breakpoint (all on a millisecond grid, the precision written)
            times = sorted({round(t, 3) for s in seqs.values() for t, _ in s})
        out = Path(a.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        cmd = argv if argv is not None else sys.argv[1:]
        with open(out, "w") as f:
            f.write(f"# Identification excitation by cli/edl-excite.py, seed {a.seed}, {a.duration:g} s: "
                    "steps and ramps of every input, each independent of the others.\n")
            f.write("# Ranges: " + ", ".join(f"{k} {lo:g}..{hi:g}" for k, lo, hi in ranges)
                    + f"; holds {hold[0]:g}..{hold[1]:g} s; {100 * a.ramp_share:g} % of the moves ramps of "
                    f"{ramp[0]:g}..{ramp[1]:g} s, the others steps over {a.step_time:g} s"
                    + ("; rate bounds " + ", ".join(f"{k} {v:g}/s" for k, v in rates.items()
                                                    if any(r[0] == k for r in ranges)) if rates else "")
                    + f"; first {a.settle:g} s at mid-range; moves of at least {100 * a.min_change:g} % of "
                    "the range.\n")
            f.write("# Piecewise linear between rows. Command: edl-excite " + " ".join(
                relpath(x) for x in cmd) + "\n")
            f.write("time," + ",".join(k for k, _, _ in ranges) + "\n")
            for t in times:
                f.write(f"{t:.3f}," + ",".join(f"{interp(t, seqs[k]):.6g}" for k, _, _ in ranges) + "\n")
    except ToolError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

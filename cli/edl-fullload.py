#!/usr/bin/env python3
"""edl-fullload — an engine's full-load curve from its steady states.

    edl-fullload MODEL --out FL.csv [--speeds 500:2000:100] [--lambda-min 1.2]
                 [--fuel-cap 250] [--hold u_egr=0,u_vgt=60] [--best u_vgt=20:100:10]
                 [--governor 1800:2000] [--max OUTPUT=VALUE ...] [...]

At every speed of the grid the tool finds the largest fuel input for which the
steady state of MODEL (solved by build/bin/edl-steady) satisfies every limit:

  * the smoke limit   LAMBDA >= --lambda-min            (default lambda_O >= 1.2)
  * the fuel cap      FUEL   <= --fuel-cap               (default 250 mg/cycle/cyl)
  * optional limits   OUTPUT <= VALUE                    (--max, e.g. p_em=4e5)
  * optional governor TORQUE <= M(n_rated) (n_hi - n)/(n_hi - n_rated) for n > n_rated
                      (--governor n_rated:n_hi; the torque falls linearly to zero at n_hi)

Torque rises and lambda falls with fuel, so the set of admissible fuels is an
interval [fuel_min, fuel*]; fuel* is found per speed by a safeguarded
regula falsi (Illinois) on the largest normalised limit violation, every speed
(and every candidate setting, below) advancing together: one points CSV and
one edl-steady call per iteration.

Other inputs of the model are held at the values given with --hold (an input
with a default in the model file may be left out).  With --best NAME=VALUES
one input is chosen per speed among the listed candidates (a:b:step or
v1,v2,...): the candidate that gives the highest limited torque wins (a plain
grid search: no interpolation between candidates).  For the WE2011 engine
`--hold u_egr=0 --best u_vgt=20:100:10` gives the curve with EGR closed and the
best VGT position of the grid at every speed.

At the end the fuel that gives zero torque at each speed (same settings) is
solved too: the column fuel_zero_torque, so that a tool without the model
(edl-cycle --open-loop) can draw the fuel-versus-torque line at that speed.

Output CSV (comment lines first: model, its SHA-256, limits, settings; no date,
so that a rerun gives the same file):
    speed_rpm,torque_Nm,fuel,lambda,fuel_zero_torque,power_kW,<other inputs...>
A steady state that cannot be found (edl-steady reports none, or a point takes
longer than --point-timeout) drops that candidate at that speed with a
warning; a speed where every candidate was dropped is left out of the curve.
Exit status: 0 ok; 1 bad input or no curve; 2 usage.
"""
import argparse
import hashlib
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROG = "edl-fullload"


class ToolError(Exception):
    pass


def die(msg, code=1):
    print(f"{PROG}: {msg}", file=sys.stderr)
    sys.exit(code)


def parse_values(spec, what):
    """Comma-separated items, each a value or an inclusive range a:b:step
    ('500:1800:100,1850:2000:50') -> sorted list of distinct floats."""
    vals = []
    try:
        for item in spec.split(","):
            item = item.strip()
            if not item:
                continue
            if ":" in item:
                parts = [float(x) for x in item.split(":")]
                if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
                    raise ValueError
                a, b, h = parts
                n = int(math.floor((b - a) / h + 1e-9))
                vals += [a + i * h for i in range(n + 1)]
                if b - vals[-1] > 1e-9 * max(1.0, abs(b)):
                    vals.append(b)
            else:
                vals.append(float(item))
        if not vals:
            raise ValueError
    except ValueError:
        raise ToolError(f"{what}: expected values or ranges a:b:step separated by commas, got '{spec}'")
    out = []
    for v in sorted(vals):
        if not out or v - out[-1] > 1e-9 * max(1.0, abs(v)):
            out.append(v)
    return out


def parse_assignments(specs, what):
    """['a=1,b=2', 'c=3'] -> {'a': 1.0, 'b': 2.0, 'c': 3.0}"""
    out = {}
    for spec in specs or []:
        for item in spec.split(","):
            item = item.strip()
            if not item:
                continue
            if "=" not in item:
                raise ToolError(f"{what}: expected NAME=VALUE, got '{item}'")
            k, v = item.split("=", 1)
            try:
                out[k.strip()] = float(v)
            except ValueError:
                raise ToolError(f"{what}: '{item}': value is not a number")
    return out


def fmt(v):
    return repr(float(v)) if isinstance(v, float) else str(v)


# ---------------------------------------------------------------------------
# edl-steady driver: one batch of points per call, robust to points without a
# steady state (reported by edl-steady, or stuck longer than point_timeout)
# ---------------------------------------------------------------------------
class Steady:
    def __init__(self, model, exe=None, point_timeout=5.0, log=None):
        self.model = str(model)
        self.exe = str(exe or ROOT / "build" / "bin" / "edl-steady")
        if not os.access(self.exe, os.X_OK):
            raise ToolError(f"{self.exe}: not found or not executable (run make build)")
        self.point_timeout = point_timeout
        self.calls = 0
        self.points = 0
        self.failed = 0
        self.log = log or (lambda msg: None)

    def solve(self, rows, columns):
        """rows: list of dicts over `columns`.  Returns a list (same order) of
        dicts of the model outputs, or None where no steady state was found."""
        results = [None] * len(rows)
        todo = list(range(len(rows)))
        with tempfile.TemporaryDirectory(prefix="edl-fullload-") as tmp:
            while todo:
                done_upto = self._run(rows, columns, todo, results, Path(tmp))
                todo = todo[done_upto:]
        self.points += len(rows)
        self.failed += sum(r is None for r in results)
        return results

    def _run(self, rows, columns, idx, results, tmp):
        """Solve rows[idx...]; returns how many of idx are settled (solved or
        given up); the caller restarts after a stuck point."""
        pts, out, err = tmp / "points.csv", tmp / "out.csv", tmp / "err.txt"
        with open(pts, "w") as f:
            f.write(",".join(columns) + "\n")
            for i in idx:
                f.write(",".join(fmt(rows[i][c]) for c in columns) + "\n")
        for p in (out,):
            if p.exists():
                p.unlink()
        self.calls += 1
        with open(err, "w") as ferr:
            proc = subprocess.Popen([self.exe, self.model, "--points", str(pts), "--out", str(out)],
                                    stdout=subprocess.DEVNULL, stderr=ferr)
            last_count, last_change = -1, time.monotonic()
            stuck = False
            while True:
                try:
                    proc.wait(timeout=0.05)
                    break
                except subprocess.TimeoutExpired:
                    pass
                count = self._progress(out, err)
                now = time.monotonic()
                if count != last_count:
                    last_count, last_change = count, now
                elif now - last_change > self.point_timeout:
                    proc.kill()
                    proc.wait()
                    stuck = True
                    break
        header, data = self._read(out)
        failed_lines = self._failures(err, pts)
        if not stuck and proc.returncode not in (0, 3):
            msg = err.read_text().strip().splitlines()
            raise ToolError("edl-steady failed: " + (msg[-1] if msg else f"exit {proc.returncode}"))
        last = 0
        for point, vals in data:
            k = int(point) - 1
            if 0 <= k < len(idx):
                results[idx[k]] = dict(zip(header[1:], vals))
                last = max(last, k + 1)
        for k in failed_lines:
            last = max(last, k + 1)
        if not stuck:
            return len(idx)
        # the point after the last one settled is the one that got stuck
        if last < len(idx):
            self.log(f"no steady state within {self.point_timeout:g} s at "
                     + ", ".join(f"{c}={fmt(rows[idx[last]][c])}" for c in columns) + " (given up)")
        return last + 1

    @staticmethod
    def _progress(out, err):
        n = 0
        try:
            with open(out) as f:
                n += sum(1 for _ in f)
        except OSError:
            pass
        try:
            n += err.read_text().count("no steady state at this point")
        except OSError:
            pass
        return n

    @staticmethod
    def _read(path):
        try:
            with open(path) as f:
                lines = [ln.strip() for ln in f if ln.strip() and not ln.startswith("#")]
        except OSError:
            return [], []
        if not lines:
            return [], []
        header = lines[0].split(",")
        data = []
        for ln in lines[1:]:
            parts = ln.split(",")
            if len(parts) != len(header):
                continue  # a row cut by a kill
            try:
                vals = [float(x) for x in parts]
            except ValueError:
                continue
            data.append((vals[0], vals[1:]))
        return header, data

    @staticmethod
    def _failures(err, pts):
        """Row indices (0-based over the data rows) edl-steady reported as
        without a steady state: 'edl-steady: FILE:LINE: no steady state'."""
        out = []
        try:
            text = err.read_text()
        except OSError:
            return out
        for ln in text.splitlines():
            if "no steady state at this point" in ln:
                try:
                    line = int(ln.split(str(pts) + ":", 1)[1].split(":", 1)[0])
                    out.append(line - 2)  # line 1 is the header
                except (IndexError, ValueError):
                    pass
        return out


# ---------------------------------------------------------------------------
# batched root finding: per case the largest u in [u_min, u_max] with g(u) <= 0,
# g increasing in u (a normalised limit violation)
# ---------------------------------------------------------------------------
class Case:
    def __init__(self, key, inputs, u_min, u_max, g, first=None, hi=None, tol_g=1e-4, tol_u=1e-3):
        self.key, self.inputs = key, dict(inputs)
        self.u_min, self.u_max = u_min, u_max
        self.g = g                      # outputs, u -> violation (<= 0 admissible)
        self.lo = None                  # (u, g, outputs): admissible end
        self.hi = None                  # (u, g, outputs): violating end (may be given)
        if hi is not None:
            self.hi = (hi[0], g(hi[1], hi[0]), hi[1])
        self.side = 0                   # Illinois: which end was kept last
        self.next_u = u_max if first is None else first
        self.result = None              # (u, outputs) when done
        self.dropped = False
        self.tol_g, self.tol_u = tol_g, tol_u
        self.evals = 0
        self.history = []               # (u, g) as evaluated
        self.why = None                 # why dropped

    @property
    def active(self):
        return self.result is None and not self.dropped

    def secant_estimate(self):
        """Root of the line through the evaluated points nearest to g = 0 on
        either side (true values), or None."""
        neg = [h for h in self.history if h[1] <= 0]
        pos = [h for h in self.history if h[1] > 0]
        if self.hi is not None and not pos:
            pos = [(self.hi[0], self.hi[1])]
        if not neg or not pos:
            return None
        a, ga = max(neg, key=lambda h: h[1])
        b, gb = min(pos, key=lambda h: h[1])
        return a - ga * (b - a) / (gb - ga) if gb != ga else None

    def update(self, u, y):
        self.evals += 1
        if y is None:
            self.dropped, self.why = True, f"no steady state at {u:.6g}"
            return
        gv = self.g(y, u)
        if not math.isfinite(gv):
            self.dropped, self.why = True, f"limit not evaluable at {u:.6g}"
            return
        self.history.append((u, gv))
        if abs(gv) <= self.tol_g:
            self.result = (u, y)
            return
        if gv <= 0:
            if self.lo is not None and self.hi is not None and self.side == -1:
                self.hi = (self.hi[0], self.hi[1] / 2, self.hi[2])
            self.lo, self.side = (u, gv, y), -1
            if self.hi is None and u >= self.u_max:
                self.result = (u, y)  # admissible at the cap: the cap binds
                return
        else:
            if self.lo is not None and self.hi is not None and self.side == 1:
                self.lo = (self.lo[0], self.lo[1] / 2, self.lo[2])
            self.hi, self.side = (u, gv, y), 1
            if self.lo is None and u <= self.u_min:
                self.dropped, self.why = True, f"not admissible even at {u:.6g}"
                return
        if self.lo is not None and self.hi is not None:
            (a, ga, ya), (b, gb, _) = self.lo, self.hi
            if b - a <= self.tol_u:
                self.result = (a, ya)
                return
            u_new = a - ga * (b - a) / (gb - ga) if gb > ga else 0.5 * (a + b)
            if not (a < u_new < b):
                u_new = 0.5 * (a + b)
            self.next_u = min(max(u_new, a + 0.01 * (b - a)), b - 0.01 * (b - a))
        elif self.lo is None:
            # only too-high points so far: scale down as if the violated
            # quantity were proportional to u, a little beyond to bracket
            b, gb, _ = self.hi
            self.next_u = max(self.u_min, min(0.95 * b, b / (1.0 + gb) * 0.97))
        else:
            a, ga, _ = self.lo
            self.next_u = min(self.u_max, max(1.05 * a, a / (1.0 + ga) * 1.03))


def solve_cases(steady, cases, u_name, columns, order_key, max_iter=40, log=None):
    it = 0
    while any(c.active for c in cases):
        it += 1
        if it > max_iter:
            for c in cases:
                if c.active:
                    if c.lo is not None:
                        c.result = (c.lo[0], c.lo[2])
                    else:
                        c.dropped = True
            break
        act = sorted((c for c in cases if c.active), key=order_key)
        rows = []
        for c in act:
            r = dict(c.inputs)
            r[u_name] = c.next_u
            rows.append(r)
        res = steady.solve(rows, columns)
        for c, r, y in zip(act, rows, res):
            c.update(r[u_name], y)
            if c.dropped and log:
                log(f"dropped {describe(c.inputs)}: {c.why} ({u_name})")
    return it


def describe(inputs):
    return ", ".join(f"{k}={v:g}" for k, v in inputs.items())


def model_io(model):
    """(input names, output names) of a model file from edl-inspect; empty
    lists if it cannot tell (edl-steady reports the problem then)."""
    exe = ROOT / "build" / "bin" / "edl-inspect"
    try:
        import json
        p = subprocess.run([str(exe), str(model)], capture_output=True, text=True, timeout=60)
        if p.returncode != 0:
            msg = p.stderr.strip().splitlines()
            raise ToolError(f"{model}: " + (msg[-1] if msg else "edl-inspect cannot load the model"))
        d = json.loads(p.stdout)
        ins = [i["name"] if isinstance(i, dict) else str(i) for i in d.get("inputs", [])]
        outs = [o["name"] if isinstance(o, dict) else str(o) for o in d.get("outputs", [])]
        return ins, outs
    except (OSError, ValueError, KeyError, subprocess.TimeoutExpired):
        return [], []


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="See the header of cli/edl-fullload.py for the method.")
    ap.add_argument("model")
    ap.add_argument("--out", "-o", required=True)
    ap.add_argument("--speeds", default="500:2000:100", help="a:b:step or v1,v2,... [rpm] (default 500:2000:100)")
    ap.add_argument("--speed-input", default="n_e")
    ap.add_argument("--fuel-input", default="u_delta")
    ap.add_argument("--lambda-output", default="lambda_O")
    ap.add_argument("--torque-output", default="M_e")
    ap.add_argument("--lambda-min", type=float, default=1.2)
    ap.add_argument("--fuel-cap", type=float, default=250.0)
    ap.add_argument("--fuel-min", type=float, default=1.0)
    ap.add_argument("--hold", action="append", default=[], metavar="NAME=V,...",
                    help="other inputs held at these values")
    ap.add_argument("--best", metavar="NAME=VALUES",
                    help="choose this input per speed among VALUES (a:b:step or v1,v2,...) for the highest torque")
    ap.add_argument("--max", action="append", default=[], metavar="OUTPUT=VALUE",
                    help="further limits OUTPUT <= VALUE")
    ap.add_argument("--refine", type=int, default=5,
                    help="golden-section steps refining the --best input between grid values (default 5; 0: grid only)")
    ap.add_argument("--governor", metavar="N_RATED:N_HI",
                    help="torque falls linearly from its value at N_RATED to zero at N_HI")
    ap.add_argument("--no-zero-torque", action="store_true", help="do not solve fuel_zero_torque")
    ap.add_argument("--tol-lambda", type=float, default=1e-4, help="relative tolerance on the active limit")
    ap.add_argument("--point-timeout", type=float, default=5.0,
                    help="give a point up after this many seconds without progress")
    ap.add_argument("--max-iter", type=int, default=40)
    ap.add_argument("--steady", help="edl-steady executable (default build/bin/edl-steady)")
    ap.add_argument("--note", action="append", default=[], help="a further comment line for the output")
    ap.add_argument("--quiet", "-q", action="store_true")
    a = ap.parse_args(argv)

    def log(msg):
        if not a.quiet:
            print(f"{PROG}: {msg}", file=sys.stderr)

    t_start = time.monotonic()
    try:
        model = Path(a.model)
        if not model.is_file():
            raise ToolError(f"{a.model}: no such model file")
        speeds = parse_values(a.speeds, "--speeds")
        hold = parse_assignments(a.hold, "--hold")
        limits = parse_assignments(a.max, "--max")
        best_name, best_vals = None, [None]
        if a.best:
            if "=" not in a.best:
                raise ToolError(f"--best: expected NAME=VALUES, got '{a.best}'")
            best_name, spec = a.best.split("=", 1)
            best_name = best_name.strip()
            best_vals = parse_values(spec, "--best")
        gov = None
        if a.governor:
            g = parse_values(a.governor.replace(":", ","), "--governor")
            if len(g) != 2 or not g[0] < g[1]:
                raise ToolError("--governor: expected N_RATED:N_HI with N_RATED < N_HI")
            gov = tuple(g)
        if not (a.fuel_min < a.fuel_cap):
            raise ToolError("--fuel-min must be below --fuel-cap")
        if a.lambda_min <= 0:
            raise ToolError("--lambda-min must be positive")

        names, outputs = model_io(model)
        for o in [a.lambda_output, a.torque_output, *limits]:
            if outputs and o not in outputs:
                raise ToolError(f"{a.model}: model has no output '{o}'")
        if names:
            for n in [a.speed_input, a.fuel_input, *hold, *([best_name] if best_name else [])]:
                if n not in names:
                    raise ToolError(f"{a.model}: model has no input '{n}' (inputs: {', '.join(names)})")
            missing = [n for n in names if n not in (a.speed_input, a.fuel_input, best_name) and n not in hold]
            if missing:
                log("inputs left at their model defaults: " + ", ".join(missing))
        columns = [a.speed_input, a.fuel_input] + [k for k in hold if k != best_name]
        if best_name:
            columns.append(best_name)
        if best_name in hold:
            del hold[best_name]

        steady = Steady(model, a.steady, a.point_timeout, log)
        lam_min, tol = a.lambda_min, a.tol_lambda
        M_name, L_name = a.torque_output, a.lambda_output

        def violation(tcap=None, mref=1.0):
            def g(y, u):
                if L_name not in y or M_name not in y:
                    raise ToolError(f"model has no output '{L_name if L_name not in y else M_name}'")
                v = lam_min / y[L_name] - 1.0 if y[L_name] > 0 else math.inf
                for k, lim in limits.items():
                    if k not in y:
                        raise ToolError(f"--max: model has no output '{k}'")
                    v = max(v, y[k] / lim - 1.0)
                if tcap is not None:
                    v = max(v, (y[M_name] - tcap) / mref)
                return v
            return g

        def order(c):  # serpentine over the candidates: neighbouring rows are close
            j, n = c.key
            return (j, n if j % 2 == 0 else -n)

        # ---- phase 1: smoke limit, fuel cap and --max at every speed and candidate
        def limited(pairs):
            """{(n, v): (fuel, outputs, inputs) or None} for (speed, candidate, rank)
            triples; rank orders the rows (serpentine over the ranks)."""
            cases = []
            for n, bv, rank in pairs:
                inp = {a.speed_input: n, **hold}
                if best_name:
                    inp[best_name] = bv
                cases.append(Case((rank, n), inp, a.fuel_min, a.fuel_cap, violation(), tol_g=tol))
            solve_cases(steady, cases, a.fuel_input, columns, order, a.max_iter, log)
            return {(c.key[1], c.inputs.get(best_name) if best_name else None):
                    (c.result[0], c.result[1], c.inputs) if c.result else None for c in cases}

        found = limited([(n, v, j) for j, v in enumerate(best_vals) for n in speeds])
        log(f"limits solved on the grid: {len(found)} cases, {steady.points} points")

        def torque_of(r):
            return r[1][M_name] if r else -math.inf

        if best_name and a.refine > 0 and len(best_vals) > 1:
            # golden-section search around the grid winner, all speeds together
            phi = (math.sqrt(5) - 1) / 2
            br = {}
            for n in speeds:
                f = [torque_of(found[(n, v)]) for v in best_vals]
                j = max(range(len(f)), key=lambda k: f[k])
                if f[j] == -math.inf:
                    continue
                lo_, hi_ = best_vals[max(j - 1, 0)], best_vals[min(j + 1, len(best_vals) - 1)]
                c_, d_ = hi_ - phi * (hi_ - lo_), lo_ + phi * (hi_ - lo_)
                br[n] = [lo_, c_, d_, hi_]
            more = limited([(n, br[n][1], 0) for n in br] + [(n, br[n][2], 1) for n in br])
            found.update(more)
            for _ in range(a.refine):
                new_pairs = []
                for n, (lo_, c_, d_, hi_) in br.items():
                    if torque_of(found[(n, c_)]) >= torque_of(found[(n, d_)]):
                        hi_, d_ = d_, c_
                        c_ = hi_ - phi * (hi_ - lo_)
                        new_pairs.append((n, c_, 0))
                    else:
                        lo_, c_ = c_, d_
                        d_ = lo_ + phi * (hi_ - lo_)
                        new_pairs.append((n, d_, 0))
                    br[n] = [lo_, c_, d_, hi_]
                found.update(limited(new_pairs))
            log(f"{best_name} refined by {a.refine} golden-section steps: {steady.points} points")

        best = {}
        for (n, v), r in found.items():
            if r is None:
                continue
            if n not in best or torque_of(r) > torque_of(best[n]) + 1e-9:
                best[n] = r
        if not best:
            raise ToolError("no speed has an admissible steady state: no curve")
        for n in speeds:
            if n not in best:
                log(f"speed {n:g} left out: no admissible steady state")

        # ---- phase 2: governor above n_rated
        if gov:
            n_r, n_h = gov
            sp = sorted(best)
            if not (sp[0] <= n_r <= sp[-1]):
                raise ToolError(f"--governor: N_RATED {n_r:g} outside the speeds")
            m_r = interp(n_r, sp, [best[n][1][M_name] for n in sp])
            gcases = []
            for n in sp:
                if n <= n_r:
                    continue
                cap = m_r * max(0.0, (n_h - n) / (n_h - n_r))
                if best[n][1][M_name] <= cap:
                    continue
                c = Case((0, n), best[n][2], a.fuel_min, best[n][0], violation(cap, m_r),
                         first=best[n][0] * max(0.05, cap / best[n][1][M_name]),
                         hi=(best[n][0], best[n][1]), tol_g=tol)
                gcases.append(c)
            if gcases:
                solve_cases(steady, gcases, a.fuel_input, columns, order, a.max_iter, log)
                for c in gcases:
                    if c.result is None:
                        log(f"speed {c.key[1]:g} left out: governor point not solved")
                        del best[c.key[1]]
                    else:
                        best[c.key[1]] = (c.result[0], c.result[1], c.inputs)

        # ---- phase 3: zero torque (Willans-line anchor for edl-cycle --open-loop)
        zero = {}
        if not a.no_zero_torque:
            zcases = []
            for n, (u, y, inp) in best.items():
                mref = max(abs(y[M_name]), 1.0)
                if y[M_name] <= 0:
                    zero[n] = u
                    continue
                zcases.append(Case((0, n), inp, a.fuel_min, u,
                                   (lambda mref: (lambda y, uu: y[M_name] / mref))(mref),
                                   first=a.fuel_min, hi=(u, y), tol_g=1e-5))
            solve_cases(steady, zcases, a.fuel_input, columns, order, a.max_iter, log)
            for c in zcases:
                if c.result is not None:
                    zero[c.key[1]] = c.result[0]
                elif c.secant_estimate() is not None:  # torque is close to affine in fuel
                    zero[c.key[1]] = c.secant_estimate()
                    log(f"speed {c.key[1]:g}: zero-torque fuel {zero[c.key[1]]:.4g} from a secant "
                        "through the points solved")
                elif c.why and c.why.startswith("not admissible"):
                    zero[c.key[1]] = a.fuel_min  # torque > 0 even at the smallest fuel
                else:
                    log(f"speed {c.key[1]:g}: zero-torque fuel not found")

        # ---- write
        out_cols = ["speed_rpm", "torque_Nm", "fuel", "lambda", "fuel_zero_torque", "power_kW"]
        extra = [k for k in columns if k not in (a.speed_input, a.fuel_input)]
        out_cols += extra
        rows = []
        for n in sorted(best):
            u, y, inp = best[n]
            M = y[M_name]
            rows.append([n, M, u, y[L_name], zero.get(n, math.nan), M * n * math.pi / 30 / 1000]
                        + [inp[k] for k in extra])
        sha = hashlib.sha256(model.read_bytes()).hexdigest()[:16]
        try:
            mrel = os.path.relpath(model.resolve(), ROOT)
            if mrel.startswith(".."):
                mrel = str(model)
        except ValueError:
            mrel = str(model)
        binding = []
        for r in rows:
            n, M, u, lam = r[:4]
            if gov and n > gov[0] and lam > lam_min * (1 + 10 * tol) and u < a.fuel_cap - 1e-3:
                binding.append("governor")
            elif u >= a.fuel_cap - 1e-6:
                binding.append("fuel cap")
            elif abs(lam / lam_min - 1) <= 10 * tol:
                binding.append("smoke")
            else:
                binding.append("--max")
        ranges = {}
        for n, b in zip([r[0] for r in rows], binding):
            ranges.setdefault(b, []).append(n)
        comment = [
            f"Full-load curve of {mrel} (model file sha256 {sha}...), computed by cli/edl-fullload.py",
            f"from the model's steady states (edl-steady) at the speeds {a.speed_input} = "
            + ",".join(f"{n:g}" for n in speeds) + " rpm.",
            f"Maximum torque {M_name} [N m] under the smoke limit {L_name} >= {lam_min:g} and the fuel cap "
            f"{a.fuel_input} <= {a.fuel_cap:g} (fuel: {a.fuel_input}, the model's unit)"
            + ("; limits " + ", ".join(f"{k} <= {v:g}" for k, v in limits.items()) if limits else "") + ".",
        ]
        if hold:
            comment.append("Inputs held: " + ", ".join(f"{k} = {v:g}" for k, v in hold.items()) + ".")
        if best_name:
            comment.append(f"{best_name} chosen per speed for the highest limited torque (column {best_name}): "
                           "the best of " + ",".join(f"{v:g}" for v in best_vals)
                           + (f", refined by {a.refine} golden-section steps between its neighbours"
                              if a.refine > 0 and len(best_vals) > 1 else "") + ".")
        if gov:
            comment.append(f"Governor: above {gov[0]:g} rpm the torque falls linearly to zero at {gov[1]:g} rpm.")
        comment.append("Binding limit: " + "; ".join(
            f"{b} at " + ",".join(f"{n:g}" for n in ns) for b, ns in ranges.items()) + ".")
        comment.append("fuel_zero_torque: the fuel giving zero torque at that speed with the same settings.")
        comment += a.note
        cmd = list(argv if argv is not None else sys.argv[1:])
        cmd = [x for i, x in enumerate(cmd) if x != "--note" and (i == 0 or cmd[i - 1] != "--note")]
        cmd = [x for x in cmd if not x.startswith("--note=")]
        comment.append("Command: edl-fullload " + " ".join(
            (str(Path(x).resolve().relative_to(ROOT)) if os.path.isabs(x) and Path(x).resolve().is_relative_to(ROOT)
             else x)
            for x in cmd if x not in ("-q", "--quiet")) + (" --note ..." if a.note else ""))
        out = Path(a.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        with open(out, "w") as f:
            for c in comment:
                f.write("# " + c + "\n")
            f.write(",".join(out_cols) + "\n")
            for r in rows:
                f.write(",".join(f"{v:.6g}" if k not in ("torque_Nm", "fuel", "lambda", "fuel_zero_torque")
                                 else f"{v:.7g}" for k, v in zip(out_cols, r)) + "\n")
        log(f"wrote {out}: {len(rows)} speeds, {steady.calls} edl-steady calls, {steady.points} points "
            f"({steady.failed} without steady state), {time.monotonic() - t_start:.1f} s")
        i = max(range(len(rows)), key=lambda k: rows[k][1])
        k = max(range(len(rows)), key=lambda k: rows[k][5])
        log(f"max torque {rows[i][1]:.1f} N m at {rows[i][0]:g} rpm; max power {rows[k][5]:.1f} kW "
            f"at {rows[k][0]:g} rpm")
    except ToolError as e:
        die(str(e))
    return 0


def interp(x, xs, ys):
    if x <= xs[0]:
        return ys[0]
    for i in range(1, len(xs)):
        if x <= xs[i]:
            f = (x - xs[i - 1]) / (xs[i] - xs[i - 1])
            return ys[i - 1] + f * (ys[i] - ys[i - 1])
    return ys[-1]


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""edl-diagnose — find what a model lacks from measured data, add it, report before/after.

    edl-diagnose MODEL --data MEASURED.csv [--calibrate T0:T1] [--validate T1:T2]
                 --report-json R.json [--report-md R.md] [--out-model NEW.yaml]
                 [--max-calibrate K] [--max-evals N] [--quiet]

1. Residual: the model is simulated with the measured inputs (libedl); for every measured
   signal (a column named like a model output that is not an input) the residual
   measured - model and its statistics on both windows: bias, RMSE, NRMSE, the noise
   level, the lag that best aligns model and measurement (cross-correlation), the
   residual's time scale, and its correlation with the inputs and their derivatives.
2. Trace: candidate effects are generated from the model's structure (cli/edl_effects.py:
   heat transfer, thermal mass, leak, restriction, sensor dynamics, sensor offset,
   actuator dynamics, efficiency, fuel, friction); the fingerprint prunes them, one
   perturbed simulation each ranks the survivors by the part of the residual a linear
   step explains, and the best are calibrated with NLopt on the calibration window and
   scored on the validation window (BIC with the effective sample size).
3. Add: the best hypothesis is accepted only where it beats "no effect" strongly and
   explains most of the residual; it is written into NEW as ordinary components.
4. Report: R.json, R.md and PNG figures beside R.md.
Exit status: 0 (whether or not an effect was accepted), 1 bad input or a model that
does not simulate the data, 2 usage.  Nothing is written on failure.
See docs/diagnose.md.
"""
import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

PROG = "edl-diagnose"
BIC_STRONG = 10.0        # Kass & Raftery: a BIC difference above 10 is very strong evidence
MIN_EXPLAINED = 0.5      # an accepted effect explains at least half the residual above the noise
AFFECTED_NOISE = 2.0     # a signal is affected when its RMSE exceeds this many noise levels ...
AFFECTED_NRMSE = 0.02    # ... and 2 % of its standard deviation ...
AFFECTED_SHARE = 0.15    # ... and its excess NRMSE is at least this share of the largest one


class ToolError(Exception):
    pass


def log(msg, quiet=False):
    if not quiet:
        print(f"{PROG}: {msg}", file=sys.stderr, flush=True)


# ---- data ------------------------------------------------------------------------------------------
def read_data(path):
    try:
        df = pd.read_csv(path, comment="#")
    except FileNotFoundError:
        raise ToolError(f"{path}: no such file")
    except Exception as e:
        raise ToolError(f"{path}: cannot read the measured data: {e}")
    if df.shape[1] < 2 or df.columns[0] != "time":
        raise ToolError(f"{path}: the first column must be 'time' [s], then the inputs and measured signals")
    try:
        df = df.apply(pd.to_numeric)
    except ValueError as e:
        raise ToolError(f"{path}: a value is not a number ({e})")
    t = df["time"].to_numpy()
    if len(t) < 10:
        raise ToolError(f"{path}: fewer than 10 rows")
    if not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise ToolError(f"{path}: the time column is not strictly increasing")
    return df


def window(spec, name, t):
    if spec is None:
        return None
    try:
        a, b = (float(x) for x in spec.split(":"))
    except ValueError:
        raise ToolError(f"--{name}: expected T0:T1 in seconds, got '{spec}'")
    if not b > a:
        raise ToolError(f"--{name}: the end {b:g} s must be after the start {a:g} s")
    eps = 1e-9 * (abs(t[0]) + abs(t[-1]) + 1)
    if a < t[0] - eps or b > t[-1] + eps:
        raise ToolError(f"--{name} window [{a:g}, {b:g}] s is outside the data ({t[0]:g} to {t[-1]:g} s)")
    if np.count_nonzero((t >= a - eps) & (t <= b + eps)) < 10:
        raise ToolError(f"--{name} window [{a:g}, {b:g}] s holds fewer than 10 samples")
    return a, b


def thin(t, U, tol=1e-8):
    """Rows of a piecewise-linear input table that lie on the line through their neighbours
    are dropped (the input is the same and the solver is not stopped at every sample)."""
    n = len(t)
    if n <= 2 or U.shape[1] == 0:
        return np.array([0, n - 1]) if n > 1 else np.arange(n)
    scale = tol * np.maximum(np.abs(U).max(axis=0), 1e-300)
    keep, last = [0], 0
    for r in range(1, n - 1):
        f = (t[last + 1:r + 1] - t[last]) / (t[r + 1] - t[last])
        line = U[last] + f[:, None] * (U[r + 1] - U[last])
        if np.any(np.abs(line - U[last + 1:r + 1]) > scale):
            keep.append(r)
            last = r
    keep.append(n - 1)
    return np.array(keep)


def one_line(e):
    """A library error as one line: what failed and the library's first reason."""
    head = str(e).splitlines()[0].rstrip(":")
    msgs = [m.splitlines()[0].strip().rstrip(":") for m in getattr(e, "messages", []) if m.strip()]
    return head + (f": {msgs[0]}" if msgs else "")


# ---- simulation --------------------------------------------------------------------------------------
class SimFailed(Exception):
    pass


class SettleInstead(Exception):
    pass


SETTLE_S = 600.0   # settling run [s] where libedl finds no steady state (walls, blocks settle in it)


class Runner:
    """Simulations of model variants over the measured inputs (libedl)."""

    def __init__(self, data, inputs, tmpdir, dt_fine, rtol=None):
        self.data, self.inputs, self.tmp = data, inputs, Path(tmpdir)
        self.t = data["time"].to_numpy()
        self.dt_fine = dt_fine
        self.rtol = rtol
        self._cycles = {}
        self.nsims, self.sim_time = 0, 0.0
        self.timeout = None    # set from the first simulation's time: a variant may crawl
        self.settle = False    # start by a settling run (when the steady state is not found)
        self.notes = []

    def cycle(self, t0, settle=0.0):
        """The measured inputs from t0 as a thinned cycle file; with settle > 0 preceded by
        the inputs of t0 held for settle seconds (a settling run from the given states)."""
        key = (t0, settle)
        if key not in self._cycles:
            t = self.t
            cols = [c for c in self.inputs if c in self.data.columns]
            U = self.data[cols].to_numpy(dtype=float)
            i0 = int(np.searchsorted(t, t0, side="right"))
            tt = np.concatenate([[t0], t[i0:]])
            UU = np.vstack([np.array([np.interp(t0, t, U[:, j]) for j in range(U.shape[1])])[None, :], U[i0:]]) \
                if U.shape[1] else np.zeros((len(tt), 0))
            if len(tt) > 1 and tt[1] - tt[0] < 1e-9:
                tt, UU = tt[1:], UU[1:]
            k = thin(tt, UU)
            p = self.tmp / f"cycle_{len(self._cycles)}.csv"
            with open(p, "w") as f:
                f.write(",".join(["time"] + cols) + "\n")
                if settle > 0:
                    f.write(",".join(repr(float(v)) for v in [tt[0] - settle, *UU[0]]) + "\n")
                for r in k:
                    f.write(",".join(repr(float(v)) for v in [tt[r], *UU[r]]) + "\n")
            self._cycles[key] = str(p)
        return self._cycles[key]

    def run(self, model, t0, t1, signals, fine=False):
        """Outputs of signals at the data times in [t0, t1] ({s: array}), and with fine=True
        also (tf, {s: array}) on a fine uniform grid.  SimFailed on a solver failure."""
        import edl
        dt = self.dt_fine if fine else float(np.median(np.diff(self.t)))
        w0 = time.time()
        self.nsims += 1
        opts = {"rtol": self.rtol} if self.rtol else {}
        try:
            if self.settle:
                raise SettleInstead()
            df = edl.Simulation(model, **opts).run(self.cycle(t0), dt_out=dt, t_end=t1, timeout=self.timeout)
        except (edl.EdlError, SettleInstead) as e:
            if not isinstance(e, SettleInstead) and not str(e).startswith("initialisation"):
                self.sim_time += time.time() - w0
                raise SimFailed(one_line(e))
            # libedl's Newton found no steady state: settle with the first inputs held instead
            T = dt * math.ceil(SETTLE_S / dt)
            try:
                df = edl.Simulation(model, init="given", **opts).run(self.cycle(t0, T), dt_out=dt, t_end=t1,
                                                                     timeout=self.timeout)
            except edl.EdlError as e2:
                self.sim_time += time.time() - w0
                raise SimFailed(one_line(e2 if isinstance(e, SettleInstead) else e))
            if not self.settle:
                self.settle = True
                self.notes.append(f"libedl found no steady state at t = {t0:g} s: every simulation starts "
                                  f"with a settling run of {T:g} s at the first inputs instead")
            df = df[df["time"] >= t0 - 1e-9 * max(1.0, abs(t0))]
        self.sim_time += time.time() - w0
        tr = df["time"].to_numpy()
        if len(tr) < 2 or tr[-1] < t1 - 1e-6 * max(1.0, abs(t1)):
            raise SimFailed(f"the simulation stopped at t = {tr[-1] if len(tr) else t0:g} s")
        sel = (self.t >= t0 - 1e-9) & (self.t <= t1 + 1e-9)
        out = {s: np.interp(self.t[sel], tr, df[s].to_numpy()) for s in signals}
        for s, v in out.items():
            if not np.all(np.isfinite(v)):
                raise SimFailed(f"output '{s}' is not finite")
        if fine:
            return out, (tr, {s: df[s].to_numpy() for s in df.columns if s != "time"})
        return out


# ---- statistics ---------------------------------------------------------------------------------------
def noise_level(r):
    """Standard deviation of white measurement noise in a residual: the robust spread (MAD)
    of its second differences / sqrt(6); smooth model errors hardly enter."""
    d2 = np.diff(r, 2)
    if len(d2) < 3:
        return 0.0
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6))


def rho1(r):
    r = r - r.mean()
    den = float(np.dot(r, r))
    return float(np.dot(r[1:], r[:-1]) / den) if den > 0 else 0.0


def n_eff(r):
    """Effective sample size of a residual with AR(1) correlation rho: n (1 - rho)/(1 + rho)."""
    p = min(max(rho1(r), 0.0), 0.98)
    return len(r) * (1 - p) / (1 + p)


def best_lag(meas, model, dt, max_s=30.0):
    """Lag [s] that best aligns the measurement with the model (cross-correlation of their
    increments); positive: the measurement comes later."""
    a, b = np.diff(meas), np.diff(model)
    a, b = a - a.mean(), b - b.mean()
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0:
        return 0.0, 0.0
    L = int(min(max_s / dt, len(a) // 4))
    best, bk = -2.0, 0
    for k in range(-L, L + 1):
        c = np.dot(a[k:], b[:len(b) - k]) if k >= 0 else np.dot(a[:k], b[-k:])
        c /= na * nb
        if c > best:
            best, bk = c, k
    return bk * dt, float(best)


def time_scale(r, dt):
    """Time [s] at which the residual's autocorrelation falls below 1/e."""
    r = r - r.mean()
    den = float(np.dot(r, r))
    if den == 0:
        return 0.0
    n = len(r)
    for k in range(1, n // 2):
        if np.dot(r[k:], r[:-k]) / den < math.exp(-1):
            return k * dt
    return n // 2 * dt


def corr(a, b):
    a, b = a - a.mean(), b - b.mean()
    d = np.linalg.norm(a) * np.linalg.norm(b)
    return float(np.dot(a, b) / d) if d > 0 else 0.0


# ---- the diagnosis ---------------------------------------------------------------------------------------
class Diagnosis:
    def __init__(self, args):
        self.a = args
        self.quiet = args.quiet

    def say(self, msg):
        log(msg, self.quiet)

    # -- set-up
    def load(self):
        import edl
        import edl_effects as fx
        self.fx = fx
        a = self.a
        self.data = read_data(a.data)
        try:
            edl.Model(a.model)            # the library's own checks first (file:line messages)
            self.doc = fx.ModelDoc(a.model)
            self.model = self.doc.model()
        except (OSError, fx.EffectError) as e:
            raise ToolError(f"{a.model}: {e}")
        except edl.EdlError as e:
            raise ToolError(f"{a.model}: " + (e.messages[0].splitlines()[0] if e.messages else one_line(e)))
        except Exception as e:   # YAML syntax
            raise ToolError(f"{a.model}: cannot read the model file: {e}")
        m = self.model
        defaults = m.input_defaults
        missing = [i for i in m.inputs if i not in self.data.columns and i not in defaults]
        if missing:
            raise ToolError(f"{a.data}: no column for the model input(s) {', '.join(missing)} "
                            f"(and they have no default)")
        for i in m.inputs:
            if i in self.data.columns and not np.all(np.isfinite(self.data[i].to_numpy())):
                raise ToolError(f"{a.data}: input column '{i}' holds a value that is not a number")
        self.signals = [c for c in self.data.columns[1:] if c in m.outputs and c not in m.inputs]
        if not self.signals:
            raise ToolError(f"{a.data}: no measured signal the model outputs (its columns: "
                            f"{', '.join(self.data.columns[1:])}; the model's outputs: {', '.join(m.outputs)})")
        ok = []
        for s in self.signals:
            v = self.data[s].to_numpy()
            if np.all(np.isfinite(v)) and np.std(v) > 0:
                ok.append(s)
            else:
                self.say(f"note: signal '{s}' is constant or holds NaN: not used")
        self.signals = ok
        if not self.signals:
            raise ToolError(f"{a.data}: every measured signal is constant or holds NaN")
        t = self.data["time"].to_numpy()
        self.t = t
        self.dt = float(np.median(np.diff(t)))
        cal = window(a.calibrate, "calibrate", t)
        val = window(a.validate, "validate", t)
        if cal is None:
            mid = t[0] + 0.5 * (t[-1] - t[0])
            cal = (t[0], mid if val is None else (val[0] if val[0] > t[0] + 10 * self.dt else mid))
        if val is None:
            val = (cal[1], t[-1]) if t[-1] - cal[1] > 10 * self.dt else (t[0], t[-1])
            window(f"{val[0]}:{val[1]}", "validate", t)
        self.cal, self.val = cal, val
        self.span = (min(cal[0], val[0]), max(cal[1], val[1]))
        self.units = fx.output_units(m)
        self.sim_doc = self.doc.without_unused(self.signals)   # what the simulations run
        dropped = sorted(set(self.doc.components) - set(self.sim_doc.components))
        if dropped:
            self.say("simulating without the components no measured signal depends on: " + ", ".join(dropped))
        self.sim_model = self.sim_doc.model()

    def masks(self, t0, t1):
        return (self.t >= t0 - 1e-9) & (self.t <= t1 + 1e-9)

    # -- step 1: the residual
    def residual(self):
        fx = self.fx
        self.tmp = tempfile.TemporaryDirectory(prefix="edl-diagnose-")
        self.dt_fine = min(self.dt, 0.1)
        self.runner = Runner(self.data, self.model.inputs, self.tmp.name, self.dt_fine)
        try:
            base, (tf, yf) = self.runner.run(self.sim_model, self.span[0], self.span[1], self.signals, fine=True)
        except SimFailed as e:
            raise ToolError(f"the model {self.a.model} fails to simulate the measured inputs of {self.a.data}: {e}")
        self.runner.timeout = max(30.0, 20.0 * self.runner.sim_time)
        for n in self.runner.notes:
            self.say("note: " + n)
        self.base = base
        self.fine_t, self.fine = tf, yf
        self.runner.cycle(self.cal[0])   # made before any parallel use
        ts = self.t[self.masks(*self.span)]
        self.ts = ts
        self.meas = {s: self.data[s].to_numpy()[self.masks(*self.span)] for s in self.signals}
        self.wcal = (ts >= self.cal[0] - 1e-9) & (ts <= self.cal[1] + 1e-9)
        self.wval = (ts >= self.val[0] - 1e-9) & (ts <= self.val[1] + 1e-9)
        self.std = {w: {s: float(np.std(self.meas[s][m])) for s in self.signals}
                    for w, m in (("calibration", self.wcal), ("validation", self.wval))}
        self.floor = {s: (1e-4 * max(self.std["calibration"][s], self.std["validation"][s], 1e-300)) ** 2
                      for s in self.signals}
        self.noise = {s: noise_level(self.meas[s] - base[s]) for s in self.signals}
        fp = {}
        inputs = [i for i in self.model.inputs if i in self.data.columns and np.std(self.data[i]) > 0]
        U = {i: self.data[i].to_numpy()[self.masks(*self.span)] for i in inputs}
        dU = {i: np.gradient(U[i], ts) for i in inputs}
        for s in self.signals:
            r = self.meas[s] - base[s]
            st = {}
            for w, m in (("calibration", self.wcal), ("validation", self.wval)):
                rm = r[m]
                rmse = float(np.sqrt(np.mean(rm ** 2)))
                st[w] = {"bias": float(rm.mean()), "rmse": rmse, "nrmse": rmse / self.std[w][s]}
            lag, c = best_lag(self.meas[s], base[s], self.dt)
            rmse_all = float(np.sqrt(np.mean(r ** 2)))
            fp[s] = {"unit": self.units.get(s, ""), **st, "noise": self.noise[s],
                     "excess": max(0.0, rmse_all ** 2 - self.noise[s] ** 2) ** 0.5 / float(np.std(self.meas[s])),
                     "lag_s": lag, "lag_corr": c, "time_scale_s": time_scale(r, self.dt),
                     "sign": "measured above model" if r.mean() > 0 else "measured below model",
                     "corr_inputs": {i: corr(r, U[i]) for i in inputs},
                     "corr_input_rates": {i: corr(r, dU[i]) for i in inputs}}
            fp[s]["affected"] = bool(rmse_all > AFFECTED_NOISE * self.noise[s]
                                     and rmse_all / float(np.std(self.meas[s])) > AFFECTED_NRMSE)
        top = max(fp[s]["excess"] for s in self.signals)
        for s in self.signals:   # small misfits beside a large one are not what is to be explained
            fp[s]["affected"] = fp[s]["affected"] and fp[s]["excess"] >= AFFECTED_SHARE * top
        self.fp = fp
        self.affected = sorted([s for s in self.signals if fp[s]["affected"]], key=lambda s: -fp[s]["excess"])

    # -- scores
    def mse(self, pred, mask):
        return {s: float(np.mean((self.meas[s][mask] - pred[s][mask]) ** 2)) for s in self.signals}

    def J(self, mse):
        """Calibration objective: sum over the signals of ln(MSE) (the Gaussian likelihood
        with an unknown noise level per signal, up to constants)."""
        return float(sum(math.log(mse[s] + self.floor[s]) for s in self.signals))

    def bic(self, pred, k):
        """BIC of a hypothesis relative to no effect on the validation window: sum over the
        signals of n_eff ln(MSE / MSE_before) + k ln n."""
        m = self.wval
        n = int(m.sum())
        tot = 0.0
        for s in self.signals:
            r1 = self.meas[s][m] - pred[s][m]
            e1, e0 = float(np.mean(r1 ** 2)), self.mse0_val[s]
            tot += n_eff(r1) * math.log((e1 + self.floor[s]) / (e0 + self.floor[s]))
        return tot + k * math.log(n)

    def explained(self, mse1):
        """Share of the validation residual above the noise that a hypothesis removes, over
        the affected signals (in units of each signal's variance)."""
        num = den = 0.0
        for s in self.affected:
            v = self.std["validation"][s] ** 2
            e0, e1, nz = self.mse0_val[s] / v, mse1[s] / v, self.noise[s] ** 2 / v
            num += e0 - e1
            den += max(e0 - nz, 0.0)
        return num / den if den > 0 else 0.0

    # -- step 2: candidates, pruning, screening
    def candidates(self):
        fx = self.fx
        scales = {s: float(np.std(self.meas[s])) * 5 for s in self.signals}
        st, cands = fx.generate(self.doc, self.model, self.signals, self.dt, scales)
        self.struct = st
        self.pruned = []
        keep = []
        unaff = [s for s in self.signals if s not in self.affected]
        thermal_only = (self.affected and all(self.units.get(s) == "K" for s in self.affected)
                        and any(self.units.get(s) != "K" for s in unaff))
        single = len(self.affected) == 1 and len(unaff) >= 2
        src = st.output_source(self.affected[0]) if single else None
        for c in cands:
            why = None
            if not self.affected:
                why = "no signal moves beyond its noise: nothing to explain"
            elif c.side == "output" and c.signal not in self.affected:
                why = f"acts on {c.signal} only, which is at its noise level"
            elif c.side == "model" and thermal_only and c.category not in fx.THERMAL:
                why = ("only temperatures move (" + ", ".join(self.affected) + "); pressures, flows and "
                       "speeds stay within their noise: not a gas-exchange effect")
            elif c.side == "model" and single and src and st.distance(src[0], c.near) > 2:
                why = (f"only {self.affected[0]} moves while {len(unaff)} other signals stay within their "
                       f"noise: an effect far from its source ({src[0]}) would move them too")
            if why:
                self.pruned.append({"category": c.category, "location": c.location, "detail": c.detail,
                                    "reason": why})
            else:
                keep.append(c)
        return keep

    def screen(self, cands):
        """One perturbed simulation per parameter on the calibration window; a weighted
        linear least-squares step on the residual ranks the candidates and starts them."""
        m = self.wcal
        base = {s: self.base[s][m] for s in self.signals}
        r = {s: self.meas[s][m] - base[s] for s in self.signals}
        w = {s: 1.0 / (float(np.mean(r[s] ** 2)) + self.floor[s]) for s in self.signals}
        out = []
        for c, res in zip(cands, self.pmap(lambda c: self.screen_one(c, base, r, w), cands)):
            if isinstance(res, str):
                self.pruned.append({"category": c.category, "location": c.location, "detail": c.detail,
                                    "reason": res})
            else:
                out.append((res[0], c, res[1]))
        out.sort(key=lambda x: x[0])
        return out

    def pmap(self, fn, items):
        items = list(items)
        if self.a.jobs > 1 and len(items) > 1:
            from concurrent.futures import ThreadPoolExecutor
            with ThreadPoolExecutor(self.a.jobs) as ex:
                return list(ex.map(fn, items))
        return [fn(x) for x in items]

    def screen_one(self, c, base, r, w):
        """(predicted score, start values) of one candidate, or the reason it is pruned."""
        t0, t1 = self.cal
        idx = list(getattr(c, "screen_params", range(len(c.params))))
        S, coords = [], []
        for j in idx:
            p = c.params[j]
            vals = [q.none if q.none is not None else q.start for q in c.params]
            vals[j] = p.pert
            try:
                y = self.runner.run(c.apply(self.sim_doc, vals).model(), t0, t1, self.signals)
            except SimFailed as e:
                return f"the perturbed model does not simulate: {e}"
            except Exception as e:  # a variant the library refuses
                return f"the perturbed model does not load: {str(e).splitlines()[-1]}"
            x0 = p.none if p.none is not None else p.start
            if p.none is None and p.log:
                d, kind = math.log(p.pert / x0), "log"
            else:
                d, kind = p.pert - x0, "lin"
            coords.append((kind, x0))
            S.append({s: (y[s] - base[s]) / d for s in self.signals})
        k = len(S)
        A = np.zeros((k, k))
        bvec = np.zeros(k)
        for s in self.signals:
            for i in range(k):
                bvec[i] += w[s] * float(np.dot(S[i][s], r[s]))
                for j in range(k):
                    A[i, j] += w[s] * float(np.dot(S[i][s], S[j][s]))
        try:
            delta = np.linalg.solve(A + 1e-12 * max(np.trace(A), 1e-300) * np.eye(k), bvec)
        except np.linalg.LinAlgError:
            delta = np.zeros(k)
        start = [p.start for p in c.params]
        for n_, j in enumerate(idx):
            p, (kind, x0) = c.params[j], coords[n_]
            v = x0 * math.exp(delta[n_]) if kind == "log" else x0 + delta[n_]
            if p.none is not None and v <= p.none and p.lo >= p.none:
                return ("the residual asks for the opposite of this effect (a negative "
                        + ", ".join(c.params[i].short for i in idx) + ")")
            vc = min(max(v, p.lo), p.hi)
            delta[n_] = math.log(vc / x0) if kind == "log" else vc - x0
            start[j] = vc
        pred = {s: r[s] - sum(delta[i] * S[i][s] for i in range(k)) for s in self.signals}
        score = sum(math.log((float(np.mean(pred[s] ** 2)) + self.floor[s]) /
                             (float(np.mean(r[s] ** 2)) + self.floor[s])) for s in self.signals)
        return score, start

    # -- step 2b: calibration with NLopt
    def calibrate(self, c, start):
        import nlopt
        m = self.wcal
        t0, t1 = self.cal
        n = len(c.params)
        best = {"J": math.inf, "v": list(start)}

        def evaluate(vals):
            if c.side == "output":
                pred = self.predict_output(c, vals)
                mse = {s: float(np.mean((self.meas[s][m] - pred[s][m]) ** 2)) for s in self.signals}
            else:
                try:
                    y = self.runner.run(c.apply(self.sim_doc, vals).model(), t0, t1, self.signals)
                except (SimFailed, Exception):
                    return 1e6
                mse = {s: float(np.mean((self.meas[s][m] - y[s]) ** 2)) for s in self.signals}
            return self.J(mse)

        def f(z, grad):
            vals = [p.v(zi) for p, zi in zip(c.params, z)]
            J = evaluate(vals)
            if J < best["J"]:
                best["J"], best["v"] = J, vals
            return J

        if c.side == "output" and c.category in ("sensor_offset", "friction"):
            vals = self.linear_output_fit(c)
            best["v"], best["J"] = vals, evaluate(vals)
            return best["v"], best["J"], 1
        opt = nlopt.opt(nlopt.LN_BOBYQA if n > 1 else nlopt.LN_SBPLX, n)
        opt.set_lower_bounds([0.0] * n)
        opt.set_upper_bounds([1.0] * n)
        opt.set_min_objective(f)
        opt.set_xtol_abs(4e-3)
        opt.set_ftol_abs(1e-3)
        maxe = self.a.max_evals if c.side == "model" else 4 * self.a.max_evals
        opt.set_maxeval(maxe)
        opt.set_initial_step([0.08] * n)
        z0 = [min(max(p.z(v), 0.0), 1.0) for p, v in zip(c.params, start)]
        evals0 = self.runner.nsims
        cnt = {"n": 0}

        def fc(z, g):
            cnt["n"] += 1
            return f(z, g)

        opt.set_min_objective(fc)
        try:
            opt.optimize(z0)
        except (nlopt.RoundoffLimited, RuntimeError, ValueError):
            pass
        return best["v"], best["J"], cnt["n"]

    def linear_output_fit(self, c):
        """Offset/gain and friction are linear in their parameters: least squares on the
        calibration window (the optimum NLopt would find, in one step)."""
        m = self.wcal
        y = self.base[c.signal][m]
        z = self.meas[c.signal][m]
        if c.category == "sensor_offset":
            A = np.column_stack([y, np.ones_like(y)])
            g, o = np.linalg.lstsq(A, z, rcond=None)[0]
            return [float(min(max(g, c.params[0].lo), c.params[0].hi)), float(o)]
        n = self.speed_at_data()[m] / 1000.0
        A = np.column_stack([np.ones_like(n), n, n * n])
        coef = np.linalg.lstsq(A, y - z, rcond=None)[0]
        return [float(v) for v in coef]

    def speed_at_data(self):
        sp = self.struct.speed_input()
        col = self.data[sp].to_numpy() if sp in self.data.columns else np.full(len(self.t),
                                                                               self.model.input_defaults[sp])
        return col[self.masks(*self.span)]

    def predict_output(self, c, vals):
        """Signals of the base simulation with a measurement-side effect applied."""
        pred = dict(self.base)
        s = c.signal
        if c.category == "sensor_dynamics":
            yf = self.fx.SensorLagCandidate.predict(self.fine_t, self.fine[s], vals)
            pred[s] = np.interp(self.ts, self.fine_t, yf)
        elif c.category == "sensor_offset":
            pred[s] = self.fx.SensorGainCandidate.predict(self.ts, self.base[s], vals)
        elif c.category == "friction":
            pred[s] = self.fx.FrictionCandidate.predict_with_speed(self.base[s], self.speed_at_data(), vals)
        return pred

    def full_prediction(self, c, vals):
        if c.side == "output":
            return self.predict_output(c, vals)
        return self.runner.run(c.apply(self.sim_doc, vals).model(), self.span[0], self.span[1], self.signals)

    # -- the whole method
    def run(self):
        w0 = time.time()
        self.load()
        self.say(f"{len(self.signals)} measured signals; calibration {self.cal[0]:g}..{self.cal[1]:g} s, "
                 f"validation {self.val[0]:g}..{self.val[1]:g} s")
        self.residual()
        self.mse0_val = self.mse(self.base, self.wval)
        self.mse0_cal = self.mse(self.base, self.wcal)
        self.say("affected signals: " + (", ".join(f"{s} (NRMSE {self.fp[s]['validation']['nrmse']:.3f})"
                                                   for s in self.affected) or "none"))
        cands = self.candidates()
        model_side = [c for c in cands if c.side == "model"]
        out_side = [c for c in cands if c.side == "output"]
        self.say(f"{len(cands)} candidates after pruning ({len(model_side)} in the model, "
                 f"{len(out_side)} on the measurements); {len(self.pruned)} pruned")
        ranked = self.screen(model_side)
        J0 = self.J(self.mse0_cal)
        chosen = []
        if ranked:
            best_score = ranked[0][0]
            for score, c, start in ranked[:self.a.max_calibrate]:
                if score < -0.02 and score <= 0.2 * best_score:
                    chosen.append((c, start, score))
                else:
                    self.pruned.append({"category": c.category, "location": c.location, "detail": c.detail,
                                        "reason": f"a linear step explains little (predicted change of the "
                                                  f"log-likelihood sum {score:+.3f})"})
            for score, c, start in ranked[self.a.max_calibrate:]:
                self.pruned.append({"category": c.category, "location": c.location, "detail": c.detail,
                                    "reason": f"ranked below the {self.a.max_calibrate} best by the screening "
                                              f"(predicted {score:+.3f})"})
        for c in out_side:
            chosen.append((c, [p.start if p.none is None else (p.start if c.category == "sensor_dynamics"
                                                                  else p.none) for p in c.params], None))
        hyps = []
        results = self.pmap(lambda x: self.calibrate(x[0], x[1]), chosen)
        for (c, start, score), (vals, Jc, nev) in zip(chosen, results):
            try:
                pred = self.full_prediction(c, vals)
            except SimFailed as e:
                self.pruned.append({"category": c.category, "location": c.location, "detail": c.detail,
                                    "reason": f"the calibrated model does not simulate the validation window: {e}"})
                continue
            mse1 = self.mse(pred, self.wval)
            h = {"category": c.category, "location": c.location, "detail": c.detail,
                 "parameters": c.describe_values(vals), "n_params": len(c.params),
                 "score": self.bic(pred, len(c.params)),
                 "calibration_objective_change": Jc - J0,
                 "validation_rmse": {s: math.sqrt(mse1[s]) for s in self.signals},
                 "explained": self.explained(mse1), "evaluations": nev,
                 "screening": score, "_c": c, "_v": vals, "_pred": pred}
            hyps.append(h)
            self.say(f"  {c.key:<40s} BIC {h['score']:+10.1f}  explained {h['explained']:6.1%}  "
                     + ", ".join(f"{k}={v:.4g}" for k, v in h["parameters"].items()))
        hyps.sort(key=lambda h: h["score"])
        self.hyps = hyps
        self.accept()
        self.wall = time.time() - w0

    def accept(self):
        self.accepted = None
        self.verdict = ""
        if not self.affected:
            self.verdict = ("Every measured signal follows the model within its noise: there is no residual to "
                            "explain and no effect was added.")
            return
        if not self.hyps:
            self.verdict = ("No candidate effect survived the screening: none of the effects the model's "
                            "structure offers moves the signals the way the residual does. The fingerprint "
                            "below is left for the engineer.")
            return
        h = self.hyps[0]
        if h["score"] < -BIC_STRONG and h["explained"] >= MIN_EXPLAINED:
            self.accepted = h
            self.verdict = (f"The model lacks {h['category'].replace('_', ' ')} at {h['location']}: it explains "
                            f"{h['explained']:.0%} of the residual above the noise on the validation window "
                            f"(BIC {h['score']:+.1f} against no effect).")
        elif h["score"] < -BIC_STRONG:
            self.verdict = (f"The best candidate, {h['category']} at {h['location']}, explains only "
                            f"{h['explained']:.0%} of the residual above the noise (at least {MIN_EXPLAINED:.0%} "
                            f"needed): no candidate explains the residual, none was added. The residual's "
                            f"fingerprint is left for the engineer.")
        else:
            self.verdict = (f"No candidate beats 'no effect' significantly on the validation window (best: "
                            f"{h['category']} at {h['location']}, BIC {h['score']:+.1f}; below -{BIC_STRONG:g} "
                            f"needed): none was added. The residual's fingerprint is left for the engineer.")

    # -- step 3/4: the new model and the reports
    def finish(self):
        a = self.a
        after = dict(self.mse0_val)
        new_doc = self.doc
        if self.accepted:
            c = self.accepted["_c"]
            new_doc = c.apply(self.doc, self.accepted["_v"])
            try:
                new_doc.model()   # the full new model loads
                pred = self.runner.run(new_doc.without_unused(self.signals).model(), self.span[0], self.span[1],
                                       self.signals)
            except SimFailed as e:
                raise ToolError(f"the model with the accepted effect does not simulate: {e}")
            after = self.mse(pred, self.wval)
            self.after_pred = pred
        else:
            self.after_pred = self.base
        rep = {
            "tool": PROG, "model": str(a.model), "data": str(a.data),
            "windows": {"calibration": list(self.cal), "validation": list(self.val)},
            "signals": self.signals, "affected_signals": self.affected,
            "accepted": None, "verdict": self.verdict,
            "hypotheses": [], "pruned": self.pruned,
            "validation_rmse_before": {s: math.sqrt(self.mse0_val[s]) for s in self.signals},
            "validation_rmse_after": {s: math.sqrt(after[s]) for s in self.signals},
            "validation_nrmse_before": {s: math.sqrt(self.mse0_val[s]) / self.std["validation"][s]
                                        for s in self.signals},
            "validation_nrmse_after": {s: math.sqrt(after[s]) / self.std["validation"][s] for s in self.signals},
            "fingerprint": self.fp,
            "scoring": {"score": "validation BIC relative to no effect: sum_s n_eff,s ln(MSE_s/MSE_s,before) "
                                 "+ k ln n (lower is better)", "accept_below": -BIC_STRONG,
                        "min_explained": MIN_EXPLAINED},
            "notes": self.runner.notes,
            "simulations": self.runner.nsims, "simulation_time_s": self.runner.sim_time,
            "wall_time_s": self.wall,
        }
        for h in self.hyps:
            rep["hypotheses"].append({k: v for k, v in h.items() if not k.startswith("_")})
        if self.accepted:
            rep["accepted"] = {k: self.accepted[k] for k in ("category", "location", "detail", "parameters")}
        outs = {}
        outs[a.report_json] = json.dumps(rep, indent=2, default=float) + "\n"
        if a.out_model:
            hdr = (f"# {a.model} with the effect edl-diagnose found in {a.data}: "
                   + (f"{self.accepted['category']} at {self.accepted['location']}\n" if self.accepted
                      else "none accepted (the model unchanged)\n"))
            outs[a.out_model] = new_doc.write(a.out_model, header=hdr)
        figs = {}
        if a.report_md:
            figs = self.figures(Path(a.report_md))
            outs[a.report_md] = self.markdown(rep, figs)
        # all or nothing: temporary files first, then renamed
        tmps = []
        try:
            for path, text in outs.items():
                p = Path(path)
                p.parent.mkdir(parents=True, exist_ok=True)
                tp = p.with_name(p.name + ".tmp")
                tp.write_text(text)
                tmps.append((tp, p))
            for path, fig in figs.items():
                tp = Path(path).with_name(Path(path).name + ".tmp.png")
                fig.savefig(tp, dpi=90)
                tmps.append((tp, Path(path)))
        except OSError as e:
            for tp, _ in tmps:
                tp.unlink(missing_ok=True)
            raise ToolError(f"cannot write the results: {e}")
        for tp, p in tmps:
            os.replace(tp, p)
        return rep

    def figures(self, md):
        from matplotlib.figure import Figure
        stem = md.with_suffix("")
        figs = {}
        show = self.affected[:6] or self.signals[:4]
        ts = self.ts
        fig = Figure(figsize=(10, 2.4 * len(show)))
        for i, s in enumerate(show):
            ax = fig.add_subplot(len(show), 1, i + 1)
            ax.plot(ts, self.meas[s], ".", ms=1.5, color="0.5", label="measured")
            ax.plot(ts, self.base[s], lw=0.9, label="model before")
            if self.accepted:
                ax.plot(ts, self.after_pred[s], lw=0.9, label="model after")
            ax.axvspan(*self.val, color="0.92", zorder=0)
            ax.set_ylabel(f"{s} [{self.units.get(s, '')}]")
            if i == 0:
                ax.legend(loc="upper right", fontsize=7)
                ax.set_title("measured vs model (validation window shaded)")
        ax.set_xlabel("time [s]")
        fig.tight_layout()
        figs[f"{stem}_signals.png"] = fig
        fig = Figure(figsize=(10, 2.0 * len(show)))
        for i, s in enumerate(show):
            ax = fig.add_subplot(len(show), 1, i + 1)
            ax.plot(ts, self.meas[s] - self.base[s], lw=0.7, label="before")
            if self.accepted:
                ax.plot(ts, self.meas[s] - self.after_pred[s], lw=0.7, label="after")
            ax.axhline(0, color="k", lw=0.5)
            ax.set_ylabel(f"res. {s}")
            if i == 0:
                ax.legend(loc="upper right", fontsize=7)
                ax.set_title("residual measured - model")
        ax.set_xlabel("time [s]")
        fig.tight_layout()
        figs[f"{stem}_residuals.png"] = fig
        fig = Figure(figsize=(10, 4.5))
        ax = fig.add_subplot(1, 2, 1)
        ns = [self.fp[s]["validation"]["nrmse"] for s in self.signals]
        nz = [self.noise[s] / self.std["validation"][s] for s in self.signals]
        y = np.arange(len(self.signals))
        ax.barh(y, ns, color=["C3" if s in self.affected else "C0" for s in self.signals])
        ax.plot(nz, y, "k|", ms=10, label="noise level")
        ax.set_yticks(y, self.signals)
        ax.set_xlabel("validation NRMSE before")
        ax.legend(fontsize=7)
        ax2 = fig.add_subplot(1, 2, 2)
        ins = list(self.fp[self.signals[0]]["corr_inputs"].keys())
        M = np.array([[self.fp[s]["corr_inputs"][i] for i in ins] + [self.fp[s]["corr_input_rates"][i] for i in ins]
                      for s in self.signals]) if ins else np.zeros((len(self.signals), 1))
        im = ax2.imshow(M, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
        ax2.set_yticks(y, self.signals)
        ax2.set_xticks(range(M.shape[1]), ins + [f"d{i}/dt" for i in ins] if ins else [""], rotation=60,
                       fontsize=7)
        ax2.set_title("residual correlation", fontsize=9)
        fig.colorbar(im, ax=ax2)
        fig.tight_layout()
        figs[f"{stem}_fingerprint.png"] = fig
        return figs

    def markdown(self, rep, figs):
        L = [f"# Diagnosis of {Path(self.a.model).name} against {Path(self.a.data).name}", "",
             f"Calibration window {self.cal[0]:g}–{self.cal[1]:g} s, validation window "
             f"{self.val[0]:g}–{self.val[1]:g} s; {len(self.signals)} measured signals.", "",
             "## Verdict", "", self.verdict, ""]
        if self.accepted:
            L += ["Added to the model: " + ", ".join(f"`{k}` = {v:.6g}" for k, v in
                                                   self.accepted["parameters"].items()), ""]
        L += ["## Residual before and after (validation window)", "",
              "| signal | unit | RMSE before | RMSE after | NRMSE before | NRMSE after | noise | affected |",
              "|---|---|---|---|---|---|---|---|"]
        for s in self.signals:
            L.append(f"| {s} | {self.units.get(s, '')} | {rep['validation_rmse_before'][s]:.4g} | "
                     f"{rep['validation_rmse_after'][s]:.4g} | {rep['validation_nrmse_before'][s]:.3f} | "
                     f"{rep['validation_nrmse_after'][s]:.3f} | {self.noise[s]:.3g} | "
                     f"{'yes' if s in self.affected else ''} |")
        L += ["", "## Fingerprint of the residual", "",
              "| signal | bias | lag [s] | time scale [s] | strongest input correlation | strongest rate correlation |",
              "|---|---|---|---|---|---|"]
        for s in self.signals:
            f = self.fp[s]
            ci = max(f["corr_inputs"].items(), key=lambda kv: abs(kv[1]), default=("-", 0))
            cr = max(f["corr_input_rates"].items(), key=lambda kv: abs(kv[1]), default=("-", 0))
            L.append(f"| {s} | {f['validation']['bias']:.4g} | {f['lag_s']:.2f} | {f['time_scale_s']:.1f} | "
                     f"{ci[0]} ({ci[1]:+.2f}) | d{cr[0]}/dt ({cr[1]:+.2f}) |")
        L += ["", "## Hypotheses (ranked by validation BIC against no effect)", "",
              "| rank | category | location | parameters | BIC | explained |", "|---|---|---|---|---|---|"]
        for i, h in enumerate(self.hyps):
            ps = ", ".join(f"{k} = {v:.4g}" for k, v in h["parameters"].items())
            L.append(f"| {i + 1} | {h['category']} | {h['location']}{' (' + h['detail'] + ')' if h['detail'] else ''}"
                     f" | {ps} | {h['score']:+.1f} | {h['explained']:.0%} |")
        if not self.hyps:
            L.append("| – | none survived | | | | |")
        L += ["", f"{len(self.pruned)} candidates were pruned; the reasons are in the JSON report (`pruned`).", ""]
        for p in figs:
            L += [f"![{Path(p).stem}]({Path(p).name})", ""]
        L += [f"{self.runner.nsims} simulations, {self.wall:.1f} s."]
        return "\n".join(L) + "\n"


def main(argv=None):
    import logging
    lg = logging.getLogger("edl.lib")   # the library's messages reach the user as one line each
    lg.addHandler(logging.NullHandler())
    lg.propagate = False
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("model")
    ap.add_argument("--data", required=True)
    ap.add_argument("--calibrate", metavar="T0:T1")
    ap.add_argument("--validate", metavar="T1:T2")
    ap.add_argument("--report-json", required=True)
    ap.add_argument("--report-md")
    ap.add_argument("--out-model")
    ap.add_argument("--max-calibrate", type=int, default=3,
                    help="model-side hypotheses calibrated after the screening (default 3)")
    ap.add_argument("--max-evals", type=int, default=25, help="NLopt evaluations per model-side hypothesis")
    ap.add_argument("--jobs", type=int, default=1, help="simulations run in parallel threads (default 1)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    d = Diagnosis(args)
    try:
        d.run()
        rep = d.finish()
    except ToolError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    acc = rep["accepted"]
    print(f"{PROG}: " + (f"accepted {acc['category']} at {acc['location']}: " + ", ".join(
        f"{k} = {v:.5g}" for k, v in acc["parameters"].items()) if acc else "no effect accepted")
        + f" ({rep['wall_time_s']:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""edl-synth — a synthetic test-cell measurement of a model with effects it does not declare.

    edl-synth MODEL --cycle IN.csv --out MEASURED.csv [--effects SPEC.yaml]
              [--signals p_im,W_c,...] [--rate HZ] [--noise-rel R] [--filter-tau S]
              [--seed N] [--truth TRUTH.json]

The model is run (libedl) over the cycle's inputs with the effects of SPEC inserted (the
same effect library as edl-diagnose, cli/edl_effects.py), every measured signal is
filtered by a first-order anti-alias filter (--filter-tau, default 0.05 s), sampled at
--rate (default 2 Hz) and given white sensor noise of its own standard deviation (the
spec's `noise`, else --noise-rel (default 0.01) times the signal's standard deviation
over the run), from a seeded generator.  The inputs are logged at the same rate and are
what drove the run (linear between samples), as a test cell logs its commands.

MEASURED.csv holds time, the model inputs found in the cycle and the signals; it does not
say what was injected.  --truth writes the injected effects (as edl-diagnose would report
them) to a separate file.

SPEC (YAML or JSON):
    effects:                                   # any number, applied in this order
      - {category: leak, location: im, parameters: {A: 2.0e-5}}
      - {category: thermal_mass, location: pt, parameters: {pt.C_w: 12000, pt_wall_amb.G: 25}}
      - {category: sensor_dynamics, location: lambda_O, parameters: {tau: 1.0, tau_d: 0.5}}
    noise: {p_im: 300.0, T_exh: 1.0}          # optional, per signal, in its unit
Parameters are named as edl-diagnose names them (component.parameter of the new model)
or by the part after the last dot; a heat_transfer location with two candidates takes a
`detail` (gas_wall, wall_ambient, or the parameter's symbol).
Exit status: 0 ok, 1 bad input or a failed run, 2 usage.  Nothing is written on failure.
"""
import argparse
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

PROG = "edl-synth"


class ToolError(Exception):
    pass


def read_spec(path):
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise ToolError(f"{path}: {e.strerror}")
    try:
        spec = yaml.safe_load(text) or {}
    except yaml.YAMLError as e:
        raise ToolError(f"{path}: not YAML/JSON: {e}")
    if not isinstance(spec, dict):
        raise ToolError(f"{path}: expected a mapping with 'effects' (and optionally 'noise')")
    bad = set(spec) - {"effects", "noise", "description"}
    if bad:
        raise ToolError(f"{path}: unknown key(s) {sorted(bad)} (expected effects, noise, description)")
    effects = spec.get("effects") or []
    if not isinstance(effects, list):
        raise ToolError(f"{path}: 'effects' must be a list of {{category, location, parameters}}")
    for i, e in enumerate(effects):
        if not isinstance(e, dict) or "category" not in e or "location" not in e:
            raise ToolError(f"{path}: effect {i + 1}: expected {{category, location, parameters}}")
    noise = spec.get("noise") or {}
    if not isinstance(noise, dict):
        raise ToolError(f"{path}: 'noise' must map signals to standard deviations")
    return effects, {k: float(v) for k, v in noise.items()}


def inject(fx, doc, model, effects, signals, dt):
    """The model with the effects, and the truth as edl-diagnose reports an effect."""
    scales = {s: 1.0 for s in signals}
    _, cands = fx.generate(doc, model, signals, dt, scales)
    truth = []
    new = doc
    for e in effects:
        cat, loc, det = e["category"], str(e["location"]), e.get("detail")
        if cat not in fx.CATEGORIES:
            raise ToolError(f"effect {cat}@{loc}: unknown category (expected one of {', '.join(fx.CATEGORIES)})")
        hits = fx.find(cands, cat, loc, det)
        given = {str(k): v for k, v in (e.get("parameters") or {}).items()}
        if len(hits) > 1:
            names = [h for h in hits if any(k in (p.name, p.short) for p in h.params for k in given)]
            hits = names if len(names) == 1 else [h for h in names if set(given) <= {
                x for p in h.params for x in (p.name, p.short)}][:1] or hits
        if not hits:
            where = sorted({c.location for c in cands if c.category == cat})
            raise ToolError(f"effect {cat}@{loc}: the model offers no such place (it has {cat} at: "
                            f"{', '.join(where) or 'nowhere'})")
        if len(hits) > 1:
            raise ToolError(f"effect {cat}@{loc}: several candidates ({', '.join(h.detail or '' for h in hits)}); "
                            f"give 'detail'")
        c = hits[0]
        try:
            vals = fx.values_from_spec(c, given)
        except fx.EffectError as err:
            raise ToolError(str(err))
        for p, v in zip(c.params, vals):
            if c.category in ("sensor_offset", "friction"):
                continue   # their search ranges follow the data
            if not (p.lo <= v <= p.hi) and not (p.none is not None and v == p.none):
                print(f"{PROG}: note: {p.name} = {v:g} is outside the range edl-diagnose searches "
                      f"[{p.lo:g}, {p.hi:g}]", file=sys.stderr)
        new = c.apply(new, vals)
        truth.append({"category": c.category, "location": c.location, "detail": c.detail,
                      "parameters": c.describe_values(vals)})
    return new, truth


def main(argv=None):
    import logging
    lg = logging.getLogger("edl.lib")   # the library's messages reach the user as one line each
    lg.addHandler(logging.NullHandler())
    lg.propagate = False
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("model")
    ap.add_argument("--cycle", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--effects")
    ap.add_argument("--signals", help="comma-separated outputs to measure (default: every output that is no input)")
    ap.add_argument("--rate", type=float, default=2.0, help="sample rate [Hz] (default 2)")
    ap.add_argument("--noise-rel", type=float, default=0.01)
    ap.add_argument("--filter-tau", type=float, default=0.05, help="anti-alias filter time constant [s]")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--truth")
    a = ap.parse_args(argv)
    try:
        run(a)
    except ToolError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    return 0


def run(a):
    import edl
    import edl_effects as fx
    if not (a.rate > 0) or not (a.noise_rel >= 0) or not (a.filter_tau >= 0):
        raise ToolError("--rate must be > 0, --noise-rel and --filter-tau >= 0")
    effects, noise = read_spec(a.effects) if a.effects else ([], {})
    try:
        edl.Model(a.model)            # the library's own checks first (file:line messages)
        doc = fx.ModelDoc(a.model)
        model = doc.model()
    except (OSError, fx.EffectError) as e:
        raise ToolError(f"{a.model}: {e}")
    except edl.EdlError as e:
        raise ToolError(f"{a.model}: " + "; ".join(e.messages or [str(e)]))
    try:
        cyc = pd.read_csv(a.cycle, comment="#")
    except Exception as e:
        raise ToolError(f"{a.cycle}: cannot read the cycle: {e}")
    if cyc.columns[0] != "time":
        raise ToolError(f"{a.cycle}: the first column must be 'time'")
    signals = a.signals.split(",") if a.signals else [o for o in model.outputs if o not in model.inputs]
    bad = [s for s in signals if s not in model.outputs]
    if bad:
        raise ToolError(f"--signals: {', '.join(bad)} not outputs of the model (its outputs: {', '.join(model.outputs)})")
    unknown_noise = set(noise) - set(signals)
    if unknown_noise:
        raise ToolError(f"noise: {sorted(unknown_noise)} are not measured signals")
    dt = 1.0 / a.rate
    new, truth = inject(fx, doc, model, effects, signals, dt)
    try:
        new.model()                                  # the full model with the effects loads
        m2 = new.without_unused(signals).model()     # and runs without unmeasured bookkeeping
    except edl.EdlError as e:
        raise ToolError("the model with the effects does not load: " + "; ".join(e.messages or [str(e)]))
    t = cyc["time"].to_numpy(dtype=float)
    ts = np.arange(t[0], t[-1] + 1e-9, dt)
    ins = [c for c in cyc.columns[1:] if c in model.inputs]
    logged = pd.DataFrame({"time": ts, **{c: np.interp(ts, t, cyc[c].to_numpy(dtype=float)) for c in ins}})
    dt_fine = min(0.05, dt / 4)
    with tempfile.TemporaryDirectory(prefix="edl-synth-") as td:
        p = Path(td) / "cycle.csv"
        logged.to_csv(p, index=False, float_format="%.10g")
        try:
            try:
                res = edl.Simulation(m2).run(str(p), dt_out=dt_fine)
            except edl.EdlError as e0:
                if not str(e0).startswith("initialisation"):
                    raise
                # no steady state found by libedl: settle 600 s at the first inputs instead
                T = dt_fine * np.ceil(600.0 / dt_fine)
                pre = logged.iloc[:1].copy()
                pre["time"] = ts[0] - T
                pd.concat([pre, logged]).to_csv(p, index=False, float_format="%.10g")
                res = edl.Simulation(m2, init="given").run(str(p), dt_out=dt_fine)
                res = res[res["time"] >= ts[0] - 1e-9].reset_index(drop=True)
                print(f"{PROG}: note: no steady state found at the start: settled {T:g} s at the first inputs",
                      file=sys.stderr)
        except edl.EdlError as e:
            msgs = [x.splitlines()[0] for x in e.messages if x.strip()]
            raise ToolError(f"the run of the model with the effects failed: {str(e).splitlines()[0].rstrip(':')}"
                            + (f": {msgs[0]}" if msgs else ""))
    tf = res["time"].to_numpy()
    if tf[-1] < ts[-1] - 1e-6:
        raise ToolError(f"the run stopped at t = {tf[-1]:g} s")
    rng = np.random.default_rng(a.seed)
    out = logged.copy()
    sigmas = {}
    for s in signals:
        y = res[s].to_numpy()
        if a.filter_tau > 0:      # first-order anti-alias filter, exact for piecewise-linear input
            al = np.exp(-np.diff(tf) / a.filter_tau)
            b = 1 - (a.filter_tau / np.diff(tf)) * (1 - al)
            f = np.empty_like(y)
            f[0] = y[0]
            for k in range(1, len(y)):
                f[k] = al[k - 1] * f[k - 1] + (1 - al[k - 1] - b[k - 1]) * y[k - 1] + b[k - 1] * y[k]
            y = f
        ys = np.interp(ts, tf, y)
        sig = noise.get(s, a.noise_rel * float(np.std(ys)))
        sigmas[s] = sig
        out[s] = ys + rng.normal(0.0, sig, len(ys)) if sig > 0 else ys
    text = (f"# synthetic test-cell measurement by edl-synth: model {Path(a.model).name}, cycle "
            f"{Path(a.cycle).name}, {a.rate:g} Hz, anti-alias filter {a.filter_tau:g} s, seed {a.seed}\n"
            + out.to_csv(index=False, float_format="%.10g"))
    outs = {a.out: text}
    if a.truth:
        outs[a.truth] = json.dumps({"effects": truth, "noise": sigmas, "rate_hz": a.rate,
                                    "filter_tau_s": a.filter_tau, "seed": a.seed}, indent=2) + "\n"
    tmps = []
    try:
        for path, txt in outs.items():
            pth = Path(path)
            tp = pth.with_name(pth.name + ".tmp")
            tp.write_text(txt)
            tmps.append((tp, pth))
    except OSError as e:
        for tp, _ in tmps:
            tp.unlink(missing_ok=True)
        raise ToolError(f"cannot write: {e}")
    for tp, pth in tmps:
        tp.replace(pth)


if __name__ == "__main__":
    sys.exit(main())

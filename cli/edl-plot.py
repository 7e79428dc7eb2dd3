#!/usr/bin/env python3
"""edl-plot — figures of the key signals of a results CSV.

    edl-plot OUT.csv [--measured M.csv] [--signals a,b,c] [-o FIG.png]
             [--time a:b] [--title TEXT] [--dpi 110]

One subplot per signal over time, the simulation as a solid line and, with
--measured, the measured signal of the same column name as a dashed line.
Without --signals the known signals of the shipped engines that exist among
the columns are shown, in this order:
    n_e n_t M_e p_im p_em W_c W_egr T_em lambda_O x_egr NOx soot
(and the first eight columns if none of them exists).  Pressures are drawn in
bar, other quantities in the units of the file (SI, rpm, N m).
Both files: CSV with '#' comment lines first, a 'time' column [s].
The figure is a PNG (matplotlib, Agg backend); -o defaults to OUT.png.
Exit status: 0 ok; 1 missing file, column or data (one line on stderr); 2 usage.
"""
import argparse
import math
import os
import sys
from pathlib import Path

PROG = "edl-plot"
DEFAULT_SIGNALS = ["n_e", "n_t", "M_e", "p_im", "p_em", "W_c", "W_egr", "T_em", "lambda_O", "x_egr",
                   "NOx", "soot"]
# (label, unit, scale) for the display
UNITS = {
    "n_e": ("engine speed", "rpm", 1.0), "n_t": ("turbo speed", "rpm", 1.0),
    "w_t": ("turbo speed", "rad/s", 1.0), "M_e": ("engine torque", "N m", 1.0),
    "M_demand": ("torque demand", "N m", 1.0),
    "p_im": ("intake manifold pressure", "bar", 1e-5), "p_em": ("exhaust manifold pressure", "bar", 1e-5),
    "W_c": ("compressor mass flow", "kg/s", 1.0), "W_egr": ("EGR mass flow", "kg/s", 1.0),
    "W_t": ("turbine mass flow", "kg/s", 1.0), "W_f": ("fuel mass flow", "kg/s", 1.0),
    "T_em": ("exhaust manifold temperature", "K", 1.0), "T_e": ("cylinder-out temperature", "K", 1.0),
    "lambda_O": ("lambda", "-", 1.0), "x_egr": ("EGR fraction", "-", 1.0),
    "u_delta": ("fuel", "mg/cycle/cyl", 1.0), "u_egr": ("EGR valve", "%", 1.0), "u_vgt": ("VGT", "%", 1.0),
}


class ToolError(Exception):
    pass


def read_table(path, what):
    """{column: list of floats} of a CSV with '#' comment lines."""
    p = Path(path)
    if not p.is_file():
        raise ToolError(f"{path}: no such file ({what})")
    try:
        lines = p.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise ToolError(f"{path}: cannot be read ({what}): {e}")
    body = [(i, ln) for i, ln in enumerate(lines, 1) if ln.strip() and not ln.lstrip().startswith("#")]
    if not body:
        raise ToolError(f"{path}: no header line ({what})")
    header = [h.strip() for h in body[0][1].split(",")]
    cols = {h: [] for h in header}
    for i, ln in body[1:]:
        parts = [x.strip() for x in ln.split(",")]
        if len(parts) != len(header):
            raise ToolError(f"{path}:{i}: {len(parts)} fields, the header has {len(header)}")
        for h, x in zip(header, parts):
            try:
                cols[h].append(float(x))
            except ValueError:
                cols[h].append(math.nan)  # text cells are not plottable; numeric columns checked below
    if not body[1:]:
        raise ToolError(f"{path}: no data rows ({what})")
    if "time" not in cols:
        raise ToolError(f"{path}: no column 'time' ({what}; columns: {', '.join(header)})")
    return header, cols


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results")
    ap.add_argument("--measured", "-m")
    ap.add_argument("--signals", "-s", help="comma-separated column names")
    ap.add_argument("-o", "--out")
    ap.add_argument("--time", help="time range a:b [s]")
    ap.add_argument("--title")
    ap.add_argument("--dpi", type=float, default=110)
    a = ap.parse_args(argv)
    try:
        header, sim = read_table(a.results, "results")
        mhead, meas = (read_table(a.measured, "measured data") if a.measured else ([], {}))
        if a.signals:
            sig = [s.strip() for s in a.signals.split(",") if s.strip()]
            if not sig:
                raise ToolError("--signals: no names given")
            for s in sig:
                if s not in sim and s not in meas:
                    where = a.results + (f" or {a.measured}" if a.measured else "")
                    raise ToolError(f"{where}: no column '{s}' (columns: {', '.join(h for h in header if h != 'time')})")
        else:
            sig = [s for s in DEFAULT_SIGNALS if s in sim]
            if not sig:
                sig = [h for h in header if h != "time"][:8]
            if not sig:
                raise ToolError(f"{a.results}: no signal columns besides 'time'")
        for name, tab, path in [(s, sim, a.results) for s in sig] + [(s, meas, a.measured) for s in sig]:
            if name in tab and all(math.isnan(v) for v in tab[name]):
                raise ToolError(f"{path}: column '{name}' has no numbers")
        t0, t1 = -math.inf, math.inf
        if a.time:
            try:
                t0, t1 = (float(x) for x in a.time.split(":"))
            except ValueError:
                raise ToolError(f"--time: expected a:b, got '{a.time}'")
        if a.measured and not any(s in meas for s in sig):
            print(f"{PROG}: warning: {a.measured} has none of the signals " + ", ".join(sig), file=sys.stderr)
        out = Path(a.out) if a.out else Path(a.results).with_suffix(".png")

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(len(sig), 1, sharex=True, figsize=(10, 1.7 * len(sig) + 0.8), squeeze=False)
        for ax, s in zip(axes[:, 0], sig):
            label, unit, scale = UNITS.get(s, (s, "", 1.0))
            for tab, style, who in [(sim, "-", "model"), (meas, "--", "measured")]:
                if s not in tab:
                    continue
                tt = [t for t in tab["time"]]
                pts = [(t, v * scale) for t, v in zip(tt, tab[s]) if t0 <= t <= t1]
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], style, lw=1.0, label=who,
                            color="C0" if who == "model" else "C3")
            ax.set_ylabel(f"{s}\n[{unit}]" if unit else s, fontsize=8)
            ax.grid(True, lw=0.3)
            ax.tick_params(labelsize=8)
            if a.measured and s in meas:
                ax.legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(a.title or os.path.basename(a.results), fontsize=10)
        fig.tight_layout()
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=a.dpi, format="png")
        plt.close(fig)
    except ToolError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""edl-fit-plot — figures of the static fits of edl-fit (PNG, matplotlib).

    edl-fit-plot restriction --points P.csv --out F.png [--title T]
    edl-fit-plot surface     --points P.csv --map MAP.csv --out F.png [--title T]
    edl-fit-plot table       --points P.csv --map T.csv --out F.png [--title T]
    edl-fit-plot emissions   --points P.csv --out F.png [--title T]

P.csv is what `edl-fit ... --points P.csv` writes (edl-fit calls this script
itself with --figure): restriction W,dp,dp_fit,rho,v; surface x,y,z,z_fit;
table x,y,y_fit; emissions time,calibration,NOx,NOx_fit,soot,soot_fit.
MAP.csv is the table written by edl-fit (format of libedl/include/edl/table.h).
Exit: 0 ok, 1 unreadable input, 2 usage.
"""
import argparse
import csv
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_points(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    head = [h.strip() for h in rows[0]]
    data = np.array([[float(v) for v in r] for r in rows[1:]], dtype=float).reshape(-1, len(head))
    return head, data


def read_table(path):
    """(x, y or None, z, x_name, y_name, z_name) of an edl table CSV."""
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    head = rows[0]
    body = np.array([[float(v) for v in r] for r in rows[1:]], dtype=float)
    if len(head) == 2:
        return body[:, 0], None, body[:, 1], head[0], None, head[1]
    xy = head[0].split("\\")
    xn, yn = (xy + [""])[:2]
    return body[:, 0], np.array([float(v) for v in head[1:]]), body[:, 1:], xn, yn, None


def fig_restriction(args):
    head, d = read_points(args.points)
    c = {h: i for i, h in enumerate(head)}
    W, dp, fit, rho, v = (d[:, c[k]] for k in ("W", "dp", "dp_fit", "rho", "v"))
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    o = np.argsort(v)
    ax[0].loglog(v, dp / (rho / 2), "o", ms=4, label="measured")
    ax[0].loglog(v[o], fit[o] / (rho[o] / 2), "-", lw=1.5, label="fit f v^n")
    ax[0].set_xlabel("v = W/(rho A) [m/s]")
    ax[0].set_ylabel("dp / (rho/2) [m2/s2]")
    ax[0].legend()
    ax[0].grid(True, which="both", alpha=0.3)
    lim = [min(dp.min(), fit.min()), max(dp.max(), fit.max())]
    ax[1].plot(dp, fit, "o", ms=4)
    ax[1].plot(lim, lim, "k-", lw=0.8)
    ax[1].set_xlabel("measured dp [Pa]")
    ax[1].set_ylabel("fitted dp [Pa]")
    ax[1].grid(True, alpha=0.3)
    ax[2].plot(W, 100 * (fit - dp) / dp, "o", ms=4)
    ax[2].axhline(0, color="k", lw=0.8)
    ax[2].set_xlabel("W [kg/s]")
    ax[2].set_ylabel("fit - measured [% of dp]")
    ax[2].grid(True, alpha=0.3)
    return fig


def fig_surface(args):
    head, d = read_points(args.points)
    x, y, z, zf = d[:, 0], d[:, 1], d[:, 2], d[:, 3]
    gx, gy, Z, xn, yn, _ = read_table(args.map)
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    fig = plt.figure(figsize=(14, 5.6))
    a3 = fig.add_subplot(1, 2, 1, projection="3d")
    a3.plot_wireframe(X, Y, Z, color="tab:blue", lw=0.7, label="fitted map")
    a3.scatter(x, y, z, c="tab:red", s=6, label="measured")
    a3.set_xlabel(head[0])
    a3.set_ylabel(head[1])
    a3.set_zlabel(head[2])
    a3.legend(loc="upper left")
    a2 = fig.add_subplot(1, 2, 2)
    cs = a2.contourf(X, Y, Z, levels=20, cmap="viridis")
    fig.colorbar(cs, ax=a2, label=head[2])
    r = zf - z
    lim = np.abs(r).max() or 1.0
    sc = a2.scatter(x, y, c=r, s=14, cmap="coolwarm", vmin=-lim, vmax=lim, edgecolors="k", linewidths=0.3)
    fig.colorbar(sc, ax=a2, label="fit - measured")
    a2.set_xlabel(head[0])
    a2.set_ylabel(head[1])
    a2.set_xticks(gx, minor=True)
    a2.set_yticks(gy, minor=True)
    a2.grid(True, which="minor", alpha=0.3)
    return fig


def fig_table(args):
    head, d = read_points(args.points)
    x, y, yf = d[:, 0], d[:, 1], d[:, 2]
    gx, _, gz, xn, _, zn = read_table(args.map)
    fig, ax = plt.subplots(2, 1, figsize=(8, 7), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    ax[0].plot(x, y, "o", ms=4, label="measured")
    ax[0].plot(gx, gz, "-s", ms=4, lw=1.5, label="fitted table")
    ax[0].set_ylabel(head[1])
    ax[0].legend()
    ax[0].grid(True, alpha=0.3)
    ax[1].plot(x, yf - y, "o", ms=3)
    ax[1].axhline(0, color="k", lw=0.8)
    ax[1].set_xlabel(head[0])
    ax[1].set_ylabel("fit - measured")
    ax[1].grid(True, alpha=0.3)
    return fig


def fig_emissions(args):
    head, d = read_points(args.points)
    c = {h: i for i, h in enumerate(head)}
    t, cal = d[:, c["time"]], d[:, c["calibration"]]
    outs = [(k, u) for k, u in (("NOx", "ppm"), ("soot", "mg/m3"))
            if np.any(d[:, c[k]] != 0) or np.any(d[:, c[k + "_fit"]] != 0)]
    fig, ax = plt.subplots(len(outs), 1, figsize=(12, 3.6 * len(outs)), sharex=True, squeeze=False)
    t_cal = t[cal > 0.5]
    for a, (k, unit) in zip(ax[:, 0], outs):
        a.plot(t, d[:, c[k]], lw=0.7, label="measured")
        a.plot(t, d[:, c[k + "_fit"]], lw=0.7, label="regression")
        if t_cal.size:
            a.axvspan(t_cal[0], t_cal[-1], color="0.9", zorder=0, label="calibration")
        a.set_ylabel(f"{k} [{unit}]")
        a.legend(loc="upper right")
        a.grid(True, alpha=0.3)
    ax[-1, 0].set_xlabel("time [s]")
    return fig


def main(argv=None):
    p = argparse.ArgumentParser(prog="edl-fit-plot", description=__doc__.split("\n")[0])
    p.add_argument("kind", choices=["restriction", "surface", "table", "emissions"])
    p.add_argument("--points", required=True)
    p.add_argument("--map")
    p.add_argument("--out", required=True)
    p.add_argument("--title")
    a = p.parse_args(argv)
    if a.kind in ("surface", "table") and not a.map:
        p.error(f"{a.kind} needs --map")
    try:
        fig = {"restriction": fig_restriction, "surface": fig_surface, "table": fig_table,
               "emissions": fig_emissions}[a.kind](a)
    except (OSError, ValueError, KeyError, IndexError) as e:
        print(f"edl-fit-plot: {a.points if not a.map else a.points + ', ' + a.map}: {e}", file=sys.stderr)
        return 1
    if a.title:
        fig.suptitle(a.title)
    fig.tight_layout()
    try:
        fig.savefig(a.out, dpi=110)
    except OSError as e:
        print(f"edl-fit-plot: cannot write {a.out}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

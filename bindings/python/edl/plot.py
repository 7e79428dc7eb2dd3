"""Plots of simulation results with matplotlib.

Figures are made with matplotlib.figure.Figure (no pyplot, no GUI backend needed):
save them with fig.savefig(path), or show them in a notebook as they are.
"""
from matplotlib.figure import Figure

__all__ = ["plot_results", "plot_compare", "plot_timing"]


def _columns(df, columns, x):
    if columns is None:
        columns = [c for c in df.columns if c != x]
    if isinstance(columns, str):
        columns = [columns]
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise KeyError(f"no column(s) {missing} in the results (have {list(df.columns)})")
    return list(columns)


def plot_results(df, columns=None, *, x="time", units=None, title=None, fig=None, ncols=1):
    """One stacked panel per column against x (default 'time'); returns the Figure.
    units: {column: unit} for the axis labels."""
    columns = _columns(df, columns, x)
    units = units or {}
    n = len(columns)
    nrows = -(-n // ncols)
    fig = fig or Figure(figsize=(7 * ncols, max(2.0, 1.8 * nrows)), layout="constrained")
    axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False).ravel()
    xv = df[x] if x in df.columns else df.index
    for ax, c in zip(axes, columns):
        ax.plot(xv, df[c], lw=1.2)
        ax.set_ylabel(f"{c} [{units[c]}]" if c in units else c)
        ax.grid(True, alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    for ax in axes[max(0, n - ncols):n]:
        ax.set_xlabel("time [s]" if x == "time" else x)
    if title:
        fig.suptitle(title)
    return fig


def plot_compare(results, columns, *, x="time", units=None, title=None, fig=None):
    """Overlay several results tables ({label: DataFrame}) column by column."""
    if isinstance(columns, str):
        columns = [columns]
    units = units or {}
    fig = fig or Figure(figsize=(7, max(2.0, 1.8 * len(columns))), layout="constrained")
    axes = fig.subplots(len(columns), 1, sharex=True, squeeze=False).ravel()
    for label, df in results.items():
        _columns(df, columns, x)
        for ax, c in zip(axes, columns):
            ax.plot(df[x], df[c], lw=1.2, label=label)
    for ax, c in zip(axes, columns):
        ax.set_ylabel(f"{c} [{units[c]}]" if c in units else c)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]" if x == "time" else x)
    if title:
        fig.suptitle(title)
    return fig


def plot_timing(timing, *, title="CAN transmit timing", fig=None):
    """Bar chart of a bridge's achieved period (median, with jitter as error bar) against the
    nominal period per parameter group; `timing` is Bridge.timing() (a DataFrame)."""
    fig = fig or Figure(figsize=(7, 3.5), layout="constrained")
    ax = fig.subplots()
    names = list(timing.index)
    pos = range(len(names))
    ax.bar([p - 0.2 for p in pos], timing["nominal_ms"], width=0.4, label="nominal")
    ax.bar([p + 0.2 for p in pos], timing["median_ms"], width=0.4, yerr=timing["jitter_ms"],
           capsize=3, label="achieved (median, ±jitter)")
    ax.set_xticks(list(pos), names, rotation=45, ha="right")
    ax.set_yscale("log")
    ax.set_ylabel("period [ms]")
    ax.legend(fontsize="small")
    ax.set_title(title)
    return fig

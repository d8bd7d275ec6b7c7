"""``rotcli compare --plot FILE``: the errors over time and their distribution, drawn with the
plot command's machinery (matplotlib's Figure without pyplot, the M4 reduction per pixel
column, its colours, atomic output).

Per group one row of panels: the angle errors (and Euler errors) over time on the left,
their histogram on the right; translation errors, when there are positions, in a row below.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import RotcliUsageError
from ..io.atomic import AtomicFile
from .decimate import M4, Bins
from .figure import COLOURS, DPI, FORMATS, import_matplotlib

WIDTH_IN = 12.0
ROW_IN = 2.4


@dataclass
class ErrorPanel:
    """One group's errors: ``x`` in seconds, ``series`` {name: values} in ``unit``,
    ``trans`` {name: values} in the positions' unit (may be empty)."""

    name: str
    x: np.ndarray
    series: dict
    unit: str
    trans: dict = field(default_factory=dict)


def _row(ax_t, ax_h, x, series, ylabel, title, bins):
    m4 = M4(x, bins)
    for k, (name, y) in enumerate(series.items()):
        colour = COLOURS[k % len(COLOURS)]
        y = np.ascontiguousarray(y, dtype=np.float64)
        keep = m4.indices(y)
        ax_t.plot(x[keep], y[keep], color=colour, lw=0.9, label=name)
        fin = y[np.isfinite(y)]
        if fin.size:
            ax_h.hist(fin, bins=60, orientation="horizontal", color=colour, alpha=0.55, label=name)
    ax_t.set_ylabel(ylabel)
    ax_t.set_title(title, loc="left")
    ax_t.grid(True, lw=0.4, alpha=0.5)
    ax_t.legend(loc="upper right", frameon=False)
    ax_h.set_xlabel("rows")
    ax_h.grid(True, lw=0.4, alpha=0.5)
    ax_h.sharey(ax_t)


def build_error_figure(panels, xlabel: str, Figure=None):
    """The matplotlib Figure of the panels (for tests that look at its axes)."""
    if Figure is None:
        import_matplotlib()
        from matplotlib.figure import Figure
    rows = [(p, "angle", p.series, f"error ({p.unit})") for p in panels]
    rows += [(p, "translation", p.trans, "translation error") for p in panels if p.trans]
    fig = Figure(figsize=(WIDTH_IN, 0.8 + ROW_IN * len(rows)), dpi=DPI, layout="constrained")
    grid = fig.add_gridspec(len(rows), 2, width_ratios=[4, 1])
    first = None
    for r, (p, what, series, ylabel) in enumerate(rows):
        ax_t = fig.add_subplot(grid[r, 0], sharex=first)
        first = first or ax_t
        ax_h = fig.add_subplot(grid[r, 1])
        x = np.asarray(p.x, dtype=np.float64)
        fin = x[np.isfinite(x)]
        bins = Bins(float(fin.min()) if fin.size else 0.0, float(fin.max()) if fin.size else 1.0, 1200)
        _row(ax_t, ax_h, x, series, ylabel, f"{p.name}: {what} error", bins)
    if first is not None:
        fig.axes[-2].set_xlabel(xlabel)
    return fig


def check_plot_path(path: str, overwrite: bool) -> str:
    """The figure's format for ``path``, or a usage error (before any work is done)."""
    fmt = FORMATS.get(os.path.splitext(path)[1].lower())
    if fmt is None:
        raise RotcliUsageError(f"--plot {path}: give a file name ending in .png, .svg or .pdf", option="--plot")
    if os.path.isdir(path):
        raise RotcliUsageError(f"--plot {path} is a directory; give a file name", option="--plot")
    if os.path.exists(path) and not overwrite:
        raise RotcliUsageError(f"--plot {path} exists; pass --overwrite to replace it", option="--overwrite")
    import_matplotlib()  # say at once what to install
    return fmt


def render_errors(path: str, panels, overwrite: bool, inputs, xlabel: str) -> None:
    """Write the figure to ``path`` (.png, .svg or .pdf), through a temporary file."""
    fmt = check_plot_path(path, overwrite)
    matplotlib = import_matplotlib()

    rc = {"svg.fonttype": "none", "pdf.fonttype": 42, "svg.hashsalt": "rotcli", "font.size": 9,
          "axes.titlesize": 10, "legend.fontsize": 8}
    with matplotlib.rc_context(rc), np.errstate(over="ignore", invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        fig = build_error_figure(panels, xlabel)
        meta = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}[fmt]
        with AtomicFile(path) as f:
            fig.savefig(f, format=fmt, dpi=DPI, metadata=meta)

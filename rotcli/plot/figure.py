"""Drawing a :class:`rotcli.plot.data.PlotData` with matplotlib (no pyplot, no GUI backend).

Per rotation group two panels share the time axis: the components (Euler angles
unwrapped) and the angular speed.  Marks: NaN rows (red bands), Euler rows at gimbal lock
(amber bands), gaps longer than 10 median steps (grey bands), quaternion sign flips (black
ticks along the top).  --compare files are drawn as dots in the colours of INPUT's lines.
Every series is reduced to the figure's pixel columns first (M4), so a 2e6-row file draws
a few thousand points a line.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..errors import RotcliError
from .decimate import M4, Bins, spans, with_breaks

WIDTH_IN = 12.0
DPI = 100
COMPONENT_IN = 2.3
SPEED_IN = 1.15
SPEED_ONLY_IN = 1.6
# component colours (no red or grey: those are marks)
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#17becf", "#bcbd22", "#e377c2",
           "#393b79")
SPEED_COLOUR = "#333333"
MARKERS = ("o", "s", "^", "D", "v")
MARK_STYLE = {
    "nan": dict(color="#d62728", alpha=0.35),
    "gimbal": dict(color="#ffbf00", alpha=0.45),
    "gap": dict(color="#7f7f7f", alpha=0.25),
    "flip": dict(color="#000000", alpha=0.9),
}

FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def import_matplotlib():
    """matplotlib, or the one line that says what to install."""
    try:
        import matplotlib
        from matplotlib.figure import Figure  # noqa: F401
    except ImportError:
        raise RotcliError('rotcli plot needs matplotlib: pip install "rotcli[plot]" '
                          "(or pip install matplotlib)") from None
    return matplotlib


def render(data, out, fmt: str) -> None:
    """Draw ``data`` into the binary file object ``out`` as png, svg or pdf."""
    matplotlib = import_matplotlib()
    from matplotlib.figure import Figure

    rc = {"svg.fonttype": "none", "pdf.fonttype": 42, "svg.hashsalt": "rotcli", "font.size": 9,
          "axes.titlesize": 10, "legend.fontsize": 8, "path.simplify": True}

    # values near float's limits (1e308 in a time or a component) overflow inside matplotlib's
    # tick locator: its RuntimeWarnings are not the user's (issue 30: found by the fuzz)
    with matplotlib.rc_context(rc), np.errstate(over="ignore", invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        fig = build_figure(data, Figure)
        meta = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}[fmt]
        fig.savefig(out, format=fmt, dpi=DPI, metadata=meta)


def build_figure(data, Figure=None):
    """The matplotlib Figure for ``data`` (for tests that look at its axes)."""
    if Figure is None:
        import_matplotlib()
        from matplotlib.figure import Figure
    groups = data.groups
    with_components = any(g.shown is not None for g in groups)
    per = [COMPONENT_IN, SPEED_IN] if with_components else [SPEED_ONLY_IN]
    height = 0.7 + len(groups) * sum(per)
    fig = Figure(figsize=(WIDTH_IN, height), dpi=DPI, layout="constrained")
    title = f"{os.path.basename(data.source)}: {data.rows:,d} rows"
    if data.compare_sources:
        title += " (line), " + ", ".join(os.path.basename(s) for s in data.compare_sources) + " (dots)"
    fig.suptitle(title, fontsize=11)
    gs = fig.add_gridspec(len(groups) * len(per), 1, height_ratios=per * len(groups))
    lo, hi = data.x_range
    pad = 0.01 * (hi - lo) if hi > lo else 0.5
    # as many bins as the whole figure has pixel columns: the axes are narrower, so every
    # pixel column holds at least one bin (M4's guarantee needs bins no wider than a pixel)
    bins = Bins(lo - pad, hi + pad, int(WIDTH_IN * DPI))
    first = None
    m4s = _M4s()
    for k, gp in enumerate(groups):
        row = k * len(per)
        if with_components:
            ax = fig.add_subplot(gs[row], sharex=first)
            first = first or ax
            _components(ax, gp, data, bins, m4s)
            sp = fig.add_subplot(gs[row + 1], sharex=first)
            ax.tick_params(labelbottom=False)
        else:
            sp = fig.add_subplot(gs[row], sharex=first)
            first = first or sp
        _speed(sp, gp, data, bins, m4s, titled=not with_components)
        if k < len(groups) - 1:
            sp.set_xlabel("")
        else:
            sp.set_xlabel(data.xlabel)
    first.set_xlim(lo - pad, hi + pad)
    return fig


class _M4s:
    """One :class:`M4` per x array (every group of a file shares its x)."""

    def __init__(self):
        self._plans: dict = {}

    def __call__(self, x, bins) -> M4:
        hit = self._plans.get(id(x))
        if hit is None or hit[0] is not x:
            hit = (x, M4(x, bins))
            self._plans[id(x)] = hit
        return hit[1]


def _title(gp) -> str:
    what = f"{gp.spec.text}: {', '.join(gp.columns)}"
    if gp.shown is not None and gp.shown != gp.spec:
        what += f"; shown as {gp.shown.text}"
    return f"{gp.name}  ({what})"


def _components(ax, gp, data, bins, m4s):
    from matplotlib.lines import Line2D

    t = gp.main
    m4 = m4s(t.x, bins)
    m4_others = [None if o is None else m4s(o.x, bins) for o in gp.others]
    handles = []
    for j, label in enumerate(gp.labels):
        colour = COLOURS[j % len(COLOURS)]
        y = np.ascontiguousarray(t.values[:, j])
        keep = m4.indices(y)
        ax.plot(*with_breaks(keep, t.x, y, gp.marks.gaps), color=colour, lw=1.1, label=label)
        handles.append(Line2D([], [], color=colour, lw=1.5, label=label))
        for m, other in enumerate(gp.others):
            if other is None:
                continue
            oy = other.values[:, j]
            ok = m4_others[m].indices(oy)
            ax.plot(other.x[ok], oy[ok], ls="none", marker=MARKERS[m % len(MARKERS)], ms=2.6, mfc=colour,
                    mec="white", mew=0.3, color=colour)
    handles += _file_handles(gp, data)
    handles += _marks(ax, gp, bins)
    ax.set_title(_title(gp), loc="left")
    ax.set_ylabel(gp.ylabel)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0.0,
              frameon=False)


def _speed(ax, gp, data, bins, m4s, titled):
    from matplotlib.lines import Line2D

    t = gp.main
    keep = m4s(t.speed_x, bins).indices(t.speed)
    ax.plot(t.speed_x[keep], t.speed[keep], color=SPEED_COLOUR, lw=0.9)
    tops = [np.nanmax(t.speed[keep]) if np.isfinite(t.speed[keep]).any() else np.nan]
    handles = []
    for m, other in enumerate(gp.others):
        if other is None:
            continue
        ok = m4s(other.speed_x, bins).indices(other.speed)
        if np.isfinite(other.speed[ok]).any():
            tops.append(np.nanmax(other.speed[ok]))
        ax.plot(other.speed_x[ok], other.speed[ok], ls="none", marker=MARKERS[m % len(MARKERS)], ms=2.2,
                color=SPEED_COLOUR, mfc="#ff7f0e", mec="#ff7f0e")
    if gp.others and any(o is not None for o in gp.others):
        handles = [Line2D([], [], color=SPEED_COLOUR, lw=1.2, label=os.path.basename(data.source))]
        for m, (src, other) in enumerate(zip(data.compare_sources, gp.others)):
            if other is not None:
                handles.append(Line2D([], [], ls="none", marker=MARKERS[m % len(MARKERS)], ms=4,
                                      mfc="#ff7f0e", mec="#ff7f0e", label=os.path.basename(src)))
    if titled:
        ax.set_title(_title(gp), loc="left")
        handles += _marks(ax, gp, bins)
    else:
        _marks(ax, gp, bins, legend=False)
    ax.set_ylabel(f"angular speed\n({data.speed_unit})")
    top = np.nanmax(tops) if np.isfinite(tops).any() else 0.0
    ax.set_ylim(0.0, 1.12 * top if top > 0 else 1.0)
    ax.grid(True, lw=0.4, alpha=0.5)
    if handles:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.005, 1.0), borderaxespad=0.0,
                  frameon=False)


def _file_handles(gp, data):
    from matplotlib.lines import Line2D

    if not any(o is not None for o in gp.others):
        return []
    out = [Line2D([], [], color="#555555", lw=1.5, label=f"{os.path.basename(data.source)} (line)")]
    for m, (src, other) in enumerate(zip(data.compare_sources, gp.others)):
        if other is not None:
            out.append(Line2D([], [], ls="none", marker=MARKERS[m % len(MARKERS)], ms=4, color="#555555",
                              label=f"{os.path.basename(src)} (dots)"))
    return out


def _marks(ax, gp, bins, legend=True):
    """Draw the group's marks on ``ax``; legend handles (with counts) for those present."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    x = gp.main.x
    mk = gp.marks
    tr = ax.get_xaxis_transform()  # x in data, y in axes fractions
    handles = []
    for key, rows, label, to_next in (
        ("gap", mk.gaps, "gaps > 10x median step", True),
        ("nan", mk.nan_rows, "NaN / invalid rows", False),
        ("gimbal", mk.gimbal_rows, "gimbal lock rows", False),
    ):
        if len(rows) == 0:
            continue
        # rows get a band at least 3 pixel columns wide, so one bad row among millions shows
        _bars(ax, spans(x, rows, bins, to_next=to_next, pad=0 if to_next else 1), 0.0, 1.0, tr, 0.5,
              MARK_STYLE[key])
        handles.append(Patch(lw=0, label=f"{label} ({len(rows):,d})", **MARK_STYLE[key]))
    if len(mk.sign_flips):
        # a caret just inside the top edge at each (merged) flip: visible however thin the span
        at = [a + 0.5 * w for a, w in spans(x, mk.sign_flips, bins)]
        style = dict(ls="none", marker=7, ms=6, color=MARK_STYLE["flip"]["color"], alpha=MARK_STYLE["flip"]["alpha"])
        ax.plot(at, np.full(len(at), 0.965), transform=tr, clip_on=False, zorder=3, **style)
        handles.append(Line2D([], [], label=f"quaternion sign flips ({len(mk.sign_flips):,d})", **style))
    return handles if legend else []


def _bars(ax, bars, y0, y1, transform, zorder, style):
    """Vertical bands over the x spans ``bars``, from y0 to y1 in axes fractions (one
    collection, kept out of the autoscaling)."""
    from matplotlib.collections import PolyCollection

    verts = [((a, y0), (a, y1), (a + w, y1), (a + w, y0)) for a, w in bars]
    col = PolyCollection(verts, transform=transform, zorder=zorder, linewidths=0,
                         facecolors=style["color"], alpha=style["alpha"])
    ax.add_collection(col, autolim=False)

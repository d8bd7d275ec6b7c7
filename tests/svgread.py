"""Where a matplotlib SVG (or PDF) draws things, read back with xml.etree / zlib alone.

A panel's x and y maps from SVG units to data are fitted through its tick marks and their
labels; its lines (by stroke colour), markers (by fill colour), bands (PolyCollection: fill
colour and x span) and legend entries (label, colour) are read from the elements matplotlib
writes.  The tests then map what is drawn back to times and values and compare them with an
oracle of their own.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import zlib

import numpy as np

SVG = "{http://www.w3.org/2000/svg}"
PIXEL = 72 / 100  # one pixel of rotcli's 100-dpi figures in SVG units (points)


def _style(el, key):
    m = re.search(rf"(?:^|;)\s*{key}:\s*([^;]+)", el.get("style") or "")
    return m.group(1).strip() if m else None


def _vertices(d):
    """The (x, y) vertices of an SVG path's M/L commands, one array per M."""
    runs = []
    for cmd, x, y in re.findall(r"([ML])\s*([-\d.e]+)\s+([-\d.e]+)", d):
        if cmd == "M":
            runs.append([])
        runs[-1].append((float(x), float(y)))
    return [np.array(r) for r in runs]


def _fit(ticks):
    pos = np.array([p for p, v in ticks if v is not None])
    val = np.array([v for p, v in ticks if v is not None])
    assert len(pos) >= 2, ticks
    a, b = np.polyfit(pos, val, 1)
    assert np.abs(a * pos + b - val).max() < 1e-6 * max(1.0, np.abs(val).max()), ticks
    return a, b


class Panel:
    """One axes of the SVG."""

    def __init__(self, g):
        axes = [c for c in g if (c.get("id") or "").startswith("matplotlib.axis")]
        self.xticks, self.yticks = (self._ticks(a, k) for a, k in zip(axes, ("x", "y")))
        self.lines, self.markers, self.bands, self.legend = {}, {}, [], []
        self.x_data = self.x_svg = None  # set by svg_panels (the panels share their x axis)
        for c in g:
            cid = c.get("id") or ""
            if cid.startswith("line2d"):
                uses = list(c.iter(SVG + "use"))
                if uses:
                    defs = list(c.iter(SVG + "path"))
                    fill = _style(uses[0], "fill") or (_style(defs[0], "fill") if defs else None)
                    pts = np.array([(float(u.get("x")), float(u.get("y"))) for u in uses])
                    self.markers.setdefault(fill, []).append(pts)
                else:
                    for p in c.iter(SVG + "path"):
                        self.lines.setdefault(_style(p, "stroke"), []).extend(_vertices(p.get("d")))
            elif cid.startswith("PolyCollection"):
                for p in c.iter(SVG + "path"):
                    (v,) = _vertices(p.get("d"))
                    self.bands.append((_style(p, "fill"), v[:, 0].min(), v[:, 0].max()))
            elif cid.startswith("legend"):
                kids = list(c)
                for a, b in zip(kids, kids[1:]):
                    texts = ["".join(t.itertext()) for t in b.iter(SVG + "text")]
                    if texts and not (a.get("id") or "").startswith("text"):
                        col = None
                        for el in list(a.iter(SVG + "path")) + list(a.iter(SVG + "use")):
                            col = col or _style(el, "stroke") or _style(el, "fill")
                        self.legend.append((texts[0], col))

    @staticmethod
    def _ticks(axis, k):
        out = []
        for tk in axis:
            if not (tk.get("id") or "").startswith(k + "tick"):
                continue
            use = next(tk.iter(SVG + "use"))
            label = "".join("".join(t.itertext()) for t in tk.iter(SVG + "text"))
            out.append((float(use.get(k)), float(label.replace("\u2212", "-")) if label else None))
        return out

    def colour(self, label):
        return dict(self.legend)[label]

    def y_data(self, y):
        a, b = _fit(self.yticks)
        return a * np.asarray(y) + b

    def y_svg(self, v):
        a, b = _fit(self.yticks)
        return (np.asarray(v) - b) / a

    def band_spans(self, fill):
        """The x spans (data units) of the bands of colour ``fill``, sorted."""
        return sorted((float(self.x_data(a)), float(self.x_data(b))) for f, a, b in self.bands if f == fill)


def svg_panels(path) -> list[Panel]:
    """The axes of ``path`` in drawing order, each with the x maps of the labelled x axis."""
    root = ET.parse(path).getroot()
    assert root.tag == SVG + "svg"
    panels = [Panel(g) for g in root.find(SVG + "g") if (g.get("id") or "").startswith("axes_")]
    labelled = [p for p in panels if any(v is not None for _, v in p.xticks)]
    a, b = _fit(labelled[-1].xticks)
    marks = [x for x, _ in labelled[-1].xticks]
    for p in panels:  # the same tick marks in every panel: one x map
        assert np.allclose([x for x, _ in p.xticks], marks, rtol=0, atol=1e-6)
        p.x_data = lambda x, a=a, b=b: a * np.asarray(x) + b
        p.x_svg = lambda t, a=a, b=b: (np.asarray(t) - b) / a
    return panels


def check_curve(panel: Panel, runs, t, v, *, whole=True):
    """The polylines ``runs`` (SVG units) draw the rows (t, v): every vertex is a row, its y
    that row's value (to a hundredth of a pixel), and every finite row lies within a pixel of
    the polyline (matplotlib's path simplification drops the rows closer to it than that).
    ``whole``: the runs start at the first finite row and end at the last."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    fin = np.isfinite(v)
    covered = np.zeros(len(t), bool)
    for run in runs:
        tv = panel.x_data(run[:, 0])
        k = np.clip(np.searchsorted(t, tv), 1, len(t) - 1)
        k = np.where(np.abs(t[k] - tv) < np.abs(t[k - 1] - tv), k, k - 1)
        assert np.abs(t[k] - tv).max() < 1e-6 * max(1.0, np.abs(t).max()), "a vertex that is not a row's time"
        assert np.abs(panel.y_svg(v[k]) - run[:, 1]).max() < PIXEL / 100, "a vertex off its row's value"
        inside = fin & (t >= t[k[0]]) & (t <= t[k[-1]])
        pts = np.column_stack([panel.x_svg(t[inside]), panel.y_svg(v[inside])])
        assert distance_to(pts, run).max() < PIXEL, "a row more than a pixel off the line"
        covered |= inside
    if whole:
        assert covered[np.flatnonzero(fin)[[0, -1]]].all()
    return covered


def distance_to(pts, line):
    """Each point's distance to the polyline ``line`` (both (n, 2), the same units)."""
    if len(line) == 1:
        return np.linalg.norm(pts - line[0], axis=1)
    a, b = line[:-1], line[1:]
    ab = b - a
    out = np.empty(len(pts))
    for i in range(0, len(pts), 256):
        p = pts[i:i + 256, None, :]
        u = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0, 1)
        out[i:i + 256] = np.linalg.norm(p - (a + u[..., None] * ab), axis=2).min(axis=1)
    return out


def pdf_polylines(path, min_vertices=2):
    """(page height, [(stroke colour '#rrggbb', (n, 2) vertices)]) of the PDF's stroked
    polylines, y flipped to the SVG's orientation (down the page)."""
    raw = open(path, "rb").read()
    height = float(re.search(rb"/MediaBox\s*\[\s*0\s+0\s+[\d.]+\s+([\d.]+)\s*\]", raw).group(1))
    out = []
    for m in re.finditer(rb"/Filter\s*/FlateDecode.*?>>\s*stream\r?\n(.*?)endstream", raw, re.S):
        try:
            body = zlib.decompress(m.group(1)).decode("latin-1")
        except zlib.error:
            continue
        stack, colour, run = [], None, []
        for tok in body.split():
            if tok in ("RG", "G"):
                try:
                    rgb = [float(c) for c in stack[-3:]] if tok == "RG" else [float(stack[-1])] * 3
                    colour = "#" + "".join(f"{round(c * 255):02x}" for c in rgb)
                except (ValueError, IndexError):  # not a colour operator (text)
                    pass
            elif tok in ("m", "l"):
                try:
                    xy = (float(stack[-2]), height - float(stack[-1]))
                except (ValueError, IndexError):  # not a path's operator (text, an image)
                    xy = None
                if tok == "m" or xy is None:
                    if len(run) >= min_vertices:
                        out.append((colour, np.array(run)))
                    run = []
                if xy is not None:
                    run.append(xy)
            elif tok in ("S", "Q", "q", "f", "B", "n", "h"):
                if len(run) >= min_vertices:
                    out.append((colour, np.array(run)))
                run = []
            stack.append(tok)
            del stack[:-4]
    return height, out


class PdfPanel:
    """One axes of a PDF matplotlib wrote: its maps to data from its grid lines (at the tick
    values the SVG of the same figure labels) and its lines of ``min_vertices`` or more."""

    def __init__(self, xs, ys, xvals, yvals, lines):
        assert len(xs) == len(xvals) and len(ys) == len(yvals), (xs, xvals, ys, yvals)
        self._x = _fit(list(zip(xs, xvals)))
        self._y = _fit(list(zip(ys, yvals)))
        self.lines = lines

    def x_data(self, x):
        return self._x[0] * np.asarray(x) + self._x[1]

    def x_svg(self, t):
        return (np.asarray(t) - self._x[1]) / self._x[0]

    def y_data(self, y):
        return self._y[0] * np.asarray(y) + self._y[1]

    def y_svg(self, v):
        return (np.asarray(v) - self._y[1]) / self._y[0]


def pdf_panels(path, svg: list[Panel], grid="#b0b0b0", min_vertices=20) -> list[PdfPanel]:
    """The panels of the PDF ``path``, in the order of the SVG panels ``svg`` of the same figure
    (top to bottom), with the tick values that the SVG labels."""
    _, runs = pdf_polylines(path)
    vert = [(r[0, 0], r[:, 1].min(), r[:, 1].max()) for c, r in runs
            if c == grid and len(r) == 2 and abs(r[0, 0] - r[1, 0]) < 1e-6]
    horiz = [(r[0, 1], r[:, 0].min()) for c, r in runs if c == grid and len(r) == 2 and abs(r[0, 1] - r[1, 1]) < 1e-6]
    extents = sorted({(round(a, 3), round(b, 3)) for _, a, b in vert})
    assert len(extents) == len(svg), extents
    xvals = [v for _, v in next(p for p in svg if any(v is not None for _, v in p.xticks)).xticks]
    out = []
    for (top, bottom), p in zip(extents, svg):
        xs = sorted({round(x, 4) for x, a, b in vert if (round(a, 3), round(b, 3)) == (top, bottom)})
        ys = sorted({round(y, 4) for y, _ in horiz if top - 1e-3 <= y <= bottom + 1e-3}, reverse=True)
        yvals = sorted(v for _, v in p.yticks if v is not None)
        lines: dict = {}
        for c, r in runs:
            if len(r) >= min_vertices and c != grid and (r[:, 1] >= top - 1e-3).all() and (r[:, 1] <= bottom + 1e-3).all():
                lines.setdefault(c, []).append(r)
        out.append(PdfPanel(xs, ys, xvals, yvals, lines))
    return out

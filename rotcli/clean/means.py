"""Chordal means of rotations (docs/clean.md): of a track, of each track of a split, and
moving (``--smooth mean:N`` / ``gaussian:SECONDS``), whole or streamed in chunks.

The chordal L2 mean of unit quaternions q_j with weights w_j is the rotation whose
quaternion m maximises sum_j w_j (m . q_j)^2: the eigenvector of the largest eigenvalue of
K = sum_j w_j q_j q_j^T (Markley, Cheng, Crassidis, Oshman 2007), which is what
``scipy.spatial.transform.Rotation.mean`` computes.  q and -q give the same K, so sign
flips of the input change nothing.

Moving means
    ``mean:N``: the N rows i - (N-1)//2 .. i + N//2 around row i, weight 1 each.
    ``gaussian:SECONDS``: the rows with |t_j - t_i| <= 4 SECONDS, weight
    exp(-(t_j - t_i)^2 / (2 SECONDS^2)) (SECONDS is the standard deviation; 4 is
    scipy.ndimage's default truncation).  Windows are cut at the ends of the track; rows
    that are NaN have weight 0; a window with no valid row gives NaN.
    Every row's K is summed over its window in the same order (offsets from -K to +K of the
    row, zero terms adding exactly nothing), so the result does not depend on how the rows
    were split: :class:`MovingMean` streams chunks that overlap by the window and gives
    the same bytes for every chunk size.
"""

from __future__ import annotations

import numpy as np

from ..conversion.arrays import Converter
from ..engine.backend import Backend
from ..errors import RotcliError, RotcliUsageError
from .common import _top_eigvec, as_quats, as_times, chordal_mean, settle_eigvec, spread, window_rows

GAUSS_TRUNCATE = 4.0
ROWS_PER_PASS = 65536  # rows of K built at once (memory: 16 doubles a row)


def parse_smooth_mean(kind: str, size) -> tuple[str, float]:
    """Check ``mean:N`` (an integer N >= 1) or ``gaussian:SECONDS`` (> 0)."""
    if kind == "mean":
        try:
            n = int(size)
        except (TypeError, ValueError):
            raise RotcliUsageError(f"--smooth mean:{size}: N must be a whole number of rows >= 1",
                                   option="--smooth") from None
        if n != float(size) or n < 1:
            raise RotcliUsageError(f"--smooth mean:{size}: N must be a whole number of rows >= 1",
                                   option="--smooth")
        return kind, n
    if kind == "gaussian":
        try:
            s = float(size)
        except (TypeError, ValueError):
            s = np.nan
        if not (np.isfinite(s) and s > 0):
            raise RotcliUsageError(f"--smooth gaussian:{size}: SECONDS must be a positive time", option="--smooth")
        return kind, s
    raise RotcliUsageError(f"--smooth {kind}: expected mean:N, gaussian:SECONDS or lowpass:HZ[:ORDER]",
                           option="--smooth")


def rotation_mean(quats, weights=None, times=None, window=None,
                  option: str = "--window") -> tuple[np.ndarray, float, float, int]:
    """Chordal mean of a track, and its spread.

    Parameters
    ----------
    quats : array_like, shape (n, 4)
        Unit quaternions (w, x, y, z); NaN rows are left out.
    weights : array_like, shape (n,), optional
        Non-negative weights (``--weights COL``); NaN weights leave their row out.
    times, window : optional
        With ``window=(START, END)``, only the rows with START <= time <= END count.

    Returns
    -------
    mean : ndarray, shape (4,)
        The mean quaternion, signed like the first row that counts.
    rms, max : float
        Root mean square (weighted) and largest rotation angle of the rows from the mean, radians.
    count : int
        Rows that counted.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> q = np.array([[1, 0, 0, 0], [np.cos(0.05), 0, 0, np.sin(0.05)]])
    >>> m, rms, mx, n = rotcli.rotation_mean(q)
    >>> (np.round(m, 6) + 0.0).tolist(), round(mx, 6), n
    ([0.999688, 0.0, 0.0, 0.024997], 0.05, 2)
    """
    q, valid = as_quats(quats)
    keep = valid.copy()
    w = None
    if weights is not None:
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        if w.shape[0] != q.shape[0]:
            raise RotcliUsageError(f"weights has {w.shape[0]} values but the rotations have {q.shape[0]} rows",
                                   option="--weights")
        if np.any(w[np.isfinite(w)] < 0):
            i = int(np.flatnonzero(w < 0)[0])
            raise RotcliError(f"--weights: row {i + 1} has a negative weight ({float(w[i])!r})")
        keep &= np.isfinite(w)
    if window is not None:
        if times is None:
            raise RotcliUsageError(f"{option} needs the track's times", option=option)
        t = as_times(times, q.shape[0])
        inside = np.zeros(q.shape[0], dtype=bool)
        inside[window_rows(t, window, option)] = True
        keep &= inside
    if not keep.any():
        raise RotcliError("mean: no row with a valid rotation" + (" and a weight" if w is not None else "")
                          + (f" inside {option}" if window is not None else ""))
    qk = q[keep]
    wk = None if w is None else w[keep]
    if wk is not None and not np.sum(wk) > 0:
        raise RotcliError("mean: the weights of the rows that count sum to 0")
    m = chordal_mean(qk, wk)
    rms, mx = spread(m, qk, wk)
    return m, rms, mx, int(keep.sum())


def track_means(labels, quats, weights=None, times=None, window=None) -> list:
    """:func:`rotation_mean` of each track of a split (``--by``).

    Parameters
    ----------
    labels : array_like, shape (n,)
        The track of each row, sortable scalars (for several ``--by`` columns, one code per
        combination, such as ``pandas.factorize`` of their tuples).
    quats : array_like, shape (n, 4)
        Unit quaternions (w, x, y, z).
    weights, times, window : optional
        As in :func:`rotation_mean`, per row.

    Returns
    -------
    list of tuple
        (label, mean, rms, max, count) per track, in the order of their first row.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> a = np.array([0.0, 0.2, 1.0, 1.2])             # z angles (rad), two tracks
    >>> q = np.column_stack([np.cos(a / 2), 0 * a, 0 * a, np.sin(a / 2)])
    >>> out = rotcli.track_means(["b", "b", "a", "a"], q)
    >>> [(lab, round(float(2 * np.arctan2(m[3], m[0])), 6), n) for lab, m, rms, mx, n in out]
    [('b', 0.1, 2), ('a', 1.1, 2)]
    """
    lab = np.asarray(labels)
    q = np.asarray(quats, dtype=np.float64)
    if lab.shape[0] != q.shape[0]:
        raise RotcliUsageError(f"labels has {lab.shape[0]} values but the rotations have {q.shape[0]} rows")
    uniq, first, inv = np.unique(lab, return_index=True, return_inverse=True)
    out = []
    for u in np.argsort(first, kind="stable"):
        rows = np.flatnonzero(inv.reshape(-1) == u)
        w = None if weights is None else np.asarray(weights, dtype=np.float64)[rows]
        t = None if times is None else np.asarray(times)[rows]
        name = uniq[u].item() if hasattr(uniq[u], "item") else uniq[u]
        try:
            res = rotation_mean(q[rows], w, t, window)
        except RotcliError as exc:
            raise type(exc)(f"track {name!r}: {exc}") from None
        out.append((name,) + res)
    return out


# --------------------------------------------------------------------------- moving means


def _bounds(kind: str, size) -> tuple[int, int, float]:
    """(before, after, reach) of the windows: the box's rows i - before .. i + after, the
    gaussian's rows with |t_j - t_i| <= reach."""
    if kind == "mean":
        return (size - 1) // 2, size // 2, 0.0
    return 0, 0, GAUSS_TRUNCATE * size


def _windows(t: np.ndarray, kind: str, size, rows=None) -> tuple[np.ndarray, np.ndarray]:
    """[lo_i, hi_i) of each row's window (of ``rows``, default every row), in rows of this array."""
    n = t.shape[0]
    i = np.arange(n) if rows is None else rows
    before, after, reach = _bounds(kind, size)
    if kind == "mean":
        return np.maximum(i - before, 0), np.minimum(i + after + 1, n)
    return np.searchsorted(t, t[i] - reach, side="left"), np.searchsorted(t, t[i] + reach, side="right")


def _window_k(t, q, ok, r, a, b, kind, size) -> np.ndarray:
    """(m, 4, 4) window sums K of rows r (a contiguous run, as the callers give) over [a, b),
    in NumPy.  Each offset's rows are slices of a zero-padded copy of the rows the windows
    reach; a term outside a row's window is an exact +-0, which leaves every sum's bits as
    they are (a sum that starts at +0 is never -0), so K is the same as summing only the
    window's terms, in the offsets' order (what kernels/clean.cl does)."""
    m = r.shape[0]
    k = np.zeros((m, 4, 4))
    if m == 0:
        return k
    lo_off, hi_off = int((a - r).min()), int((b - r).max())
    r0, n = int(r[0]), q.shape[0]
    if int(r[-1]) - r0 != m - 1:
        raise ValueError("internal: _window_k takes a contiguous run of rows")
    g0, g1 = r0 + lo_off, r0 + m - 1 + hi_off  # the rows j = r + off reaches: [g0, g1)
    c0, c1 = max(g0, 0), min(g1, n)
    qp, tp, okp = np.zeros((g1 - g0, 4)), np.zeros(g1 - g0), np.zeros(g1 - g0, dtype=bool)
    qp[c0 - g0:c1 - g0], tp[c0 - g0:c1 - g0], okp[c0 - g0:c1 - g0] = q[c0:c1], t[c0:c1], ok[c0:c1]
    tr = t[r]
    for off in range(lo_off, hi_off):
        s = r0 + off - g0
        qj, okj = qp[s:s + m], okp[s:s + m]
        j = r + off
        inside = (j >= a) & (j < b) & okj
        if kind == "mean":
            w = np.where(inside, 1.0, 0.0)
        else:
            d = (tp[s:s + m] - tr) / size
            w = np.where(inside, np.exp(-0.5 * d * d), 0.0)
        qw = qj * w[:, None]  # zero (not NaN) where w is 0: NaN rows were zeroed
        k += qw[:, :, None] * qj[:, None, :]
    return k


def _window_means(t, q, ok, rows, kind, size, ctx=None, scratch=None) -> np.ndarray:
    """Means of the windows of the given rows (all arrays of this buffer); ``ctx``: an OpenCL
    context (double) that finds and sums the windows (kernels/clean.cl), into ``scratch``
    ((ROWS_PER_PASS, 15) float64, reused by every pass; by default one for this call)."""
    out = np.empty((rows.shape[0], 4))
    if ctx is not None:
        from ..engine.clean import means_scratch, symmetric, window_means_cl

        ok32 = ok.astype(np.int32)  # once, not for each pass
        if scratch is None:
            scratch = means_scratch(min(rows.shape[0], ROWS_PER_PASS))
    for s in range(0, rows.shape[0], ROWS_PER_PASS):
        r = rows[s:s + ROWS_PER_PASS]
        ref = q[r].copy()
        has = ok[r]
        if not has.all():  # a NaN centre row: sign like the window's first valid row
            bad = np.flatnonzero(~has)
            for m, a, b in zip(bad, *_windows(t, kind, size, r[bad])):
                v = np.flatnonzero(ok[a:b])
                ref[m] = q[a + v[0]] if v.size else 0.0
        if ctx is None:
            k = _window_k(t, q, ok, r, *_windows(t, kind, size, r), kind, size)
            nothing = np.einsum("ijj->i", k) == 0
            k[nothing] = np.eye(4)
            res = _top_eigvec(k, ref)
        else:  # the windows, sums and power iteration in kernels/clean.cl (the same bits), eigh here
            sums, vec, done = window_means_cl(ctx, t, q, ok32, r, kind == "gaussian", size, ref,
                                              _bounds(kind, size), scratch)
            # no valid row (a zero trace: the diagonal is >= 0): NaN, whatever eigh would say
            nothing = (sums[:, 0] == 0) & (sums[:, 4] == 0) & (sums[:, 7] == 0) & (sums[:, 9] == 0)
            need = ~done & ~nothing  # only these rows' matrices are built, for eigh
            res = settle_eigvec(symmetric(sums[need]), vec, ~need, ref)
        res[nothing] = np.nan
        out[s:s + ROWS_PER_PASS] = res
    return out


def _context(device, converter):
    """The OpenCL context (double precision) of ``device``/``converter``, or None for NumPy."""
    if converter is None:
        if Backend(device).is_numpy:
            return None

        converter = Converter(device, "double")
    if converter.precision != "double":
        return None
    from ..engine.clean import MEANS, MEANS_LANES

    ctx = converter.on_device(lambda ctx: (ctx.kernel_of(MEANS), ctx)[1])
    # the means kernel takes MEANS_LANES rows a work-item in vectors: not where the driver's
    # built-ins get that width wrong (engine/widths.py); NumPy's path gives the same means
    return ctx if ctx is not None and ctx.computes_width(MEANS_LANES) else None


def moving_mean(times, quats, kind: str = "mean", size=3, device: str = "numpy", converter=None) -> np.ndarray:
    """Moving chordal mean of a track (``--smooth mean:N`` / ``gaussian:SECONDS``).

    Parameters
    ----------
    times : array_like, shape (n,)
        Increasing times (any unit; SECONDS of ``gaussian`` is in the same unit).
    quats : array_like, shape (n, 4)
        Unit quaternions (w, x, y, z); NaN rows get no weight.
    kind : {"mean", "gaussian"}
        A box of N rows, or a Gaussian of standard deviation ``size`` truncated at 4 sigma.
    size : int or float
        N (>= 1) or SECONDS (> 0).
    device, converter : optional
        Where the window sums run: "numpy" (default), or an OpenCL device as ``--device``
        (or a :class:`rotcli.Converter`'s), in double precision (kernels/clean.cl); the
        eigenvectors are NumPy's either way.

    Returns
    -------
    ndarray, shape (n, 4)
        Each row's window mean, signed like the row (unit quaternions; NaN where the
        window has no valid row).

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> a = np.array([0.0, 0.1, 0.0, 0.1])
    >>> q = np.column_stack([np.cos(a), np.zeros(4), np.zeros(4), np.sin(a)])
    >>> m = rotcli.moving_mean(np.arange(4.0), q, "mean", 2)
    >>> np.round(2 * np.arctan2(m[:, 3], m[:, 0]), 6).tolist()
    [0.1, 0.1, 0.1, 0.2]
    """
    kind, size = parse_smooth_mean(kind, size)
    q, ok = as_quats(quats)
    t = as_times(times, q.shape[0])
    q[~ok] = 0.0
    return _window_means(t, q, ok, np.arange(q.shape[0]), kind, size, _context(device, converter))


class MovingMean:
    """:func:`moving_mean` in chunks: :meth:`push` each chunk's (times, quats) and get the
    rows whose window is complete; :meth:`finish` gives the rest.  The concatenated output
    is byte-identical to :func:`moving_mean` of the whole track, for any chunk sizes.

    Parameters
    ----------
    kind, size, device, converter
        As in :func:`moving_mean`.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> t = np.arange(10.0); q = np.tile([1.0, 0, 0, 0], (10, 1))
    >>> mm = rotcli.MovingMean("gaussian", 1.0)
    >>> parts = [mm.push(t[:6], q[:6]), mm.push(t[6:], q[6:]), mm.finish()]
    >>> [p.shape[0] for p in parts]
    [1, 4, 5]
    """

    def __init__(self, kind: str = "mean", size=3, device: str = "numpy", converter=None):
        self.kind, self.size = parse_smooth_mean(kind, size)
        self._ctx = _context(device, converter)
        self._t = np.empty(0)
        self._q = np.empty((0, 4))
        self._ok = np.empty(0, dtype=bool)
        self._done = 0  # rows of the buffer already written
        self._scratch = None  # the kernel's output, for every pass of every chunk

    def push(self, times, quats) -> np.ndarray:
        q, ok = as_quats(quats)
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        q[~ok] = 0.0
        self._t = np.concatenate([self._t, t])
        as_times(self._t, self._t.shape[0])
        self._q = np.concatenate([self._q, q])
        self._ok = np.concatenate([self._ok, ok])
        return self._emit(final=False)

    def finish(self) -> np.ndarray:
        return self._emit(final=True)

    def _emit(self, final: bool) -> np.ndarray:
        t, n = self._t, self._t.shape[0]
        rows = np.arange(self._done, n)
        if not final:
            if self.kind == "mean":
                complete = rows + self.size // 2 + 1 <= n
            else:
                complete = t[rows] + GAUSS_TRUNCATE * self.size < t[-1]
            rows = rows[complete]
        if self._ctx is not None and self._scratch is None:
            from ..engine.clean import means_scratch

            self._scratch = means_scratch(ROWS_PER_PASS)
        out = _window_means(t, self._q, self._ok, rows, self.kind, self.size, self._ctx, self._scratch)
        self._done += rows.shape[0]
        # keep only what the next rows' windows can reach
        keep = int(_windows(t, self.kind, self.size, np.array([self._done]))[0][0]) if self._done < n else n
        if self.kind == "mean":
            keep = min(keep, max(self._done - (self.size - 1) // 2, 0))
        self._t, self._q, self._ok = self._t[keep:], self._q[keep:], self._ok[keep:]
        self._done -= keep
        return out

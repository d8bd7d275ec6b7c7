"""Shared pieces of the clean operations (docs/clean.md): input checks, the optional
scipy import, uniform steps, time windows, and the chordal mean of one set of rows."""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..reference.resample import rotation_angle

# Relative tolerance of "uniform" steps: |dt - mean dt| <= UNIFORM_RTOL * mean dt.  A grid
# written by `resample` (exact decimal times, or integer nanoseconds) is far inside it;
# a recording's jitter (EuRoC: 5e-5 of the step) is not.
UNIFORM_RTOL = 1e-6


_PRELOADING: list = []  # the thread importing scipy.signal, while it runs


def preload_scipy_signal() -> None:
    """Start importing scipy.signal in a background thread (``--smooth lowpass``: about 1 s
    of CPU, almost all of it the import of scipy.stats, scipy.special, scipy.optimize ...
    that scipy.signal brings), so that it overlaps the reading of the input, which waits on
    pyarrow's reader threads; :func:`scipy_signal` joins it.  A failed import is only
    noted: :func:`scipy_signal` imports again and turns the error into its message."""
    import sys
    import threading

    if "scipy.signal" in sys.modules or _PRELOADING:
        return

    def run():
        try:
            import scipy.signal  # noqa: F401
        except Exception:  # raised again (or met again) by scipy_signal in the caller's thread
            pass

    th = threading.Thread(target=run, name="rotcli: import scipy.signal", daemon=True)
    _PRELOADING.append(th)
    th.start()


def scipy_signal():
    """scipy.signal, imported on first use (or by :func:`preload_scipy_signal`'s thread,
    joined here); its absence is one clear error."""
    while _PRELOADING:
        _PRELOADING.pop().join()
    try:
        import scipy.signal as signal
    except ImportError:
        raise RotcliError(
            "--smooth lowpass needs scipy (filter design and zero-phase filtering): "
            "pip install rotcli[clean]"
        ) from None
    return signal


def as_quats(q, where: str = "quats") -> tuple[np.ndarray, np.ndarray]:
    """(float64 (n, 4) unit quaternions wxyz with invalid rows NaN, valid mask).

    A row is invalid when it is not finite or has zero norm; valid rows are normalised.
    """
    a = np.array(q, dtype=np.float64, copy=True)
    if a.ndim != 2 or a.shape[1] != 4:
        raise RotcliUsageError(f"{where}: expected quaternions of shape (n, 4) (w, x, y, z), got {a.shape}")
    with np.errstate(invalid="ignore", over="ignore"):
        nrm = np.sqrt(np.einsum("ij,ij->i", a, a))
        valid = np.isfinite(nrm) & (nrm > 0)
    if valid.all():  # the same divisions as a[valid] /= nrm[valid], without the fancy-index copies (5x)
        a /= nrm[:, None]
    else:
        np.divide(a, nrm[:, None], out=a, where=valid[:, None])
        a[~valid] = np.nan
    return a, valid


def as_times(t, n: int, where: str = "times") -> np.ndarray:
    """Float64 times of n rows, finite and strictly increasing."""
    a = np.asarray(t)
    if a.dtype.kind == "M":
        a = a.view(np.int64)
    a = np.asarray(a, dtype=np.float64).reshape(-1)
    if a.shape[0] != n:
        raise RotcliUsageError(f"{where} has {a.shape[0]} values but the rotations have {n} rows")
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise RotcliError(f"{where}: row {i + 1} has no finite time")
    if n > 1:
        d = np.diff(a)
        if not np.all(d > 0):
            i = int(np.flatnonzero(~(d > 0))[0]) + 1
            raise RotcliError(f"{where}: row {i + 1} ({a[i]!r}) does not come after row {i} ({a[i - 1]!r}); "
                              "times must increase (sort or dedupe the track first)")
    return a


def uniform_rate(t: np.ndarray, option: str) -> float:
    """The sampling rate of uniform steps; uneven steps are a usage error suggesting resample."""
    if t.shape[0] < 2:
        raise RotcliError(f"{option}: needs at least 2 rows, got {t.shape[0]}")
    d = np.diff(t)
    step = (t[-1] - t[0]) / (t.shape[0] - 1)
    dev = np.abs(d - step)
    i = int(np.argmax(dev))
    if dev[i] > UNIFORM_RTOL * step:
        raise RotcliUsageError(
            f"{option} needs uniform time steps: the step after row {i + 1} is {d[i]!r}, the mean step "
            f"{step!r}; resample the track onto a uniform grid first (rotcli resample --rate HZ)",
            option=option,
        )
    return float(1.0 / step)


def window_rows(t: np.ndarray, window, option: str) -> np.ndarray:
    """Indices of the rows with START <= t <= END; a window outside the track or with no
    rows is an error naming the track's span."""
    try:
        start, end = (float(v) for v in window)
    except (TypeError, ValueError):
        raise RotcliUsageError(f"{option} {window!r}: give START:END (two times)", option=option) from None
    if not start <= end:
        raise RotcliUsageError(f"{option} {start!r}:{end!r}: START must not be after END", option=option)
    span = f"the track spans [{float(t[0])!r}, {float(t[-1])!r}]" if t.shape[0] else "the track has no rows"
    if not t.shape[0] or end < t[0] or start > t[-1]:
        raise RotcliError(f"{option} {start!r}:{end!r} is outside the track: {span}")
    rows = np.flatnonzero((t >= start) & (t <= end))
    if rows.size == 0:
        raise RotcliError(f"{option} {start!r}:{end!r} has no rows ({span}, with no sample inside the window)")
    return rows


def chordal_mean(q: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
    """Weighted chordal L2 mean of unit quaternions (n, 4): the eigenvector of the largest
    eigenvalue of sum_j w_j q_j q_j^T (Markley et al. 2007; scipy's Rotation.mean), with
    the sign that makes its dot product with the first row >= 0."""
    w = np.ones(q.shape[0]) if w is None else np.asarray(w, dtype=np.float64)
    k = np.einsum("j,ji,jk->ik", w, q, q)
    return _top_eigvec(k[None], q[:1])[0]


POWER_STEPS = 8  # power iterations before the rows that have not provably converged go to eigh
POWER_TOL = 1e-15  # the bound on the eigenvector's angle error that a power-iteration row must meet


def _top_eigvec(k: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(m, 4) eigenvectors of the largest eigenvalue of symmetric (m, 4, 4) matrices (their
    lower triangles, as LAPACK's eigh reads them), each signed so that its dot product with
    ``ref`` (m, 4) is >= 0.

    Power iteration from ``ref`` (a window's own row: near its mean) converges at the rate
    lambda2 / lambda1, which the trace bounds: lambda2 <= trace - lambda1, so with the Rayleigh
    quotient rho <= lambda1, r = (trace - rho) / rho >= lambda2 / lambda1, and the angle left
    after the last step s is at most s r / (1 - r).  Rows where that bound is not below
    POWER_TOL (wide windows, ties) are solved by ``numpy.linalg.eigh`` instead; a smoothing
    window of nearby rotations converges in a few steps, about 50x faster than eigh."""
    # every sum written out in a fixed order (no einsum or norm reductions, whose SIMD paths
    # depend on the arrays' alignment): the same bits for every chunking of a stream.  The
    # operations are those of the plain expressions (c00 x0 + c01 x1 + c02 x2 + c03 x3, each
    # product and sum rounded in that order), written into buffers (no temporaries)
    m = k.shape[0]
    flat = k.reshape(m, 16)
    c = [[np.ascontiguousarray(flat[:, 4 * max(i, j) + min(i, j)]) for j in range(4)] for i in range(4)]
    v = np.ascontiguousarray(np.array(ref, dtype=np.float64).T)  # (4, m): rows x0..x3
    u, tmp, acc = np.empty_like(v), np.empty(m), np.empty(m)
    _sumsq(v, acc, tmp)
    v[:, acc == 0] = np.array([[1.0], [0.0], [0.0], [0.0]])
    _sumsq(v, acc, tmp)
    np.sqrt(acc, out=acc)
    v /= acc
    with np.errstate(invalid="ignore", divide="ignore"):
        for it in range(POWER_STEPS):
            _matvec(c, v, u, tmp)
            _sumsq(u, acc, tmp)
            np.sqrt(acc, out=acc)
            u /= acc
            if it == POWER_STEPS - 1:  # the last step's length (the bound below)
                np.subtract(u, v, out=v)
                _sumsq(v, acc, tmp)
                step = np.sqrt(acc)
            u, v = v, u
        kv = np.empty_like(v)
        _matvec(c, v, kv, tmp)
        rho = v[0] * kv[0] + v[1] * kv[1] + v[2] * kv[2] + v[3] * kv[3]
        r = (c[0][0] + c[1][1] + c[2][2] + c[3][3] - rho) / rho
        out = np.ascontiguousarray(v.T)
        done = (rho > 0) & (r < 0.5) & (step * r / (1.0 - r) < POWER_TOL) & np.isfinite(out).all(axis=1)
    return settle_eigvec(k, out, done, ref)


def settle_eigvec(k: np.ndarray, out: np.ndarray, done: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The power iteration's eigenvectors ``out`` (m, 4), the rows not ``done`` solved by
    ``numpy.linalg.eigh`` of their ``k`` (all m matrices, or only those of the rows not done),
    each signed so that its dot product with ``ref`` is >= 0 (the end of :func:`_top_eigvec`,
    and of kernels/clean.cl's window_means)."""
    if not done.all():
        _, vec = np.linalg.eigh(k[~done] if k.shape[0] == done.shape[0] else k)
        out[~done] = vec[:, :, -1]
    v = np.ascontiguousarray(out)
    neg = np.einsum("ij,ij->i", v, ref) < 0
    v[neg] *= -1
    return v


def _sumsq(x, out, tmp):
    """out = x0 x0 + x1 x1 + x2 x2 + x3 x3 (in that order) of the rows of x (4, m)."""
    np.multiply(x[0], x[0], out=out)
    for i in (1, 2, 3):
        np.multiply(x[i], x[i], out=tmp)
        out += tmp


def _matvec(c, x, out, tmp):
    """out[i] = c[i][0] x0 + c[i][1] x1 + c[i][2] x2 + c[i][3] x3 (in that order)."""
    for i in range(4):
        o = out[i]
        np.multiply(c[i][0], x[0], out=o)
        for j in (1, 2, 3):
            np.multiply(c[i][j], x[j], out=tmp)
            o += tmp


def spread(mean: np.ndarray, q: np.ndarray, w: np.ndarray | None = None) -> tuple[float, float]:
    """(rms, max) rotation angle in radians of the rows of q from ``mean`` (rms weighted by w)."""
    ang = rotation_angle(mean[None, :], q)
    if w is None:
        return float(np.sqrt(np.mean(ang * ang))), float(ang.max())
    w = np.asarray(w, dtype=np.float64)
    return float(np.sqrt(np.sum(w * ang * ang) / np.sum(w))), float(ang.max())

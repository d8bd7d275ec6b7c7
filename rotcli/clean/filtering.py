"""Zero-phase Butterworth low-pass on SO(3) (``--smooth lowpass:HZ[:ORDER]``, docs/clean.md).

Method: filter the log map in charts that move with the track.
    The track is cut into blocks of B rows.  Block b takes a centre c_b (the chordal mean
    of its rows) and a window reaching M rows beyond the block on both sides (M: the rows
    over which the filter's transient decays below 1e-20, from its largest pole).  Each row
    j of the window becomes a tangent vector U_j = log(c_b^-1 q_j) (half the rotation
    vector, in c_b's body frame), *lifted* so that it is continuous: where c_b^-1 q_j
    passes the antipode, U_j continues past |U| = pi along the same axis (u + 2 pi m u/|u|)
    instead of jumping.  The three components of U are filtered with
    ``scipy.signal.sosfiltfilt`` (the design of ``scipy.signal.butter(ORDER, HZ, fs=rate,
    output="sos")``), and the block's rows are mapped back, q'_j = c_b exp(F(U)_j).
    A window that reaches a track end is the track end, so sosfiltfilt's own padding
    applies there; inside the track the margin of M rows makes the block's rows the same
    as one chart over the whole track would give, to 1e-20 of the tangent's size.

Properties
    * For a rotation about a fixed axis a, q_j = exp(alpha_j a) and every chart centre
      is about a as well, so U_j = (alpha_j - alpha_c) a: the filter acts on the
      unwrapped angle, and the output's angle is sosfiltfilt of the input's angle (the
      DC gain of the design is 1 to rounding).  Tested to 1e-12 rad.
    * Every output row is c_b exp(.) normalised: a unit quaternion, whatever the input.
    * Within a window the chart must stay regular: a step whose lifted length is more than
      twice its rotation angle (the log map's distortion 2, reached about 217 degrees from
      the chart's centre about a changing axis) is an error rather than a silent
      distortion; a higher cutoff, a lower order (a shorter M) or a faster rate avoids it.
    * Steps must be uniform (a usage error suggests ``resample`` first); rows must be
      valid rotations (``--fill`` first); 0 < HZ < rate / 2; ORDER >= 1.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..reference.convert import quat_multiply
from ..reference.resample import align_keys, quat_conj, quat_exp, quat_log, rotation_angle
from .common import _top_eigvec, as_quats, as_times, chordal_mean, scipy_signal, uniform_rate

OPTION = "--smooth lowpass"
DECAY = 1e-20  # the transient left at a block's edge, relative to the tangent's size
MIN_BLOCK = 2048
DISTORTION = 2.0
# Lifted tangents shorter than this (1.4 < pi/2) are not lifted (m = 0) and lie in a convex
# ball of S^3 where the log map stretches by at most 1.4/sin(1.4) = 1.42: a step between two
# such rows is at most 1.42 times its rotation angle, never DISTORTION (2) times.
SAFE = 1.4


def design(cutoff, order, rate):
    """(sos, padlen, memory M in rows) of the Butterworth low-pass; checks HZ and ORDER."""
    try:
        order_i = int(order)
        ok = order_i == float(order) and order_i >= 1
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise RotcliUsageError(f"{OPTION}:{cutoff}:{order}: ORDER must be a whole number >= 1", option="--smooth")
    try:
        fc = float(cutoff)
    except (TypeError, ValueError):
        fc = math.nan
    nyq = rate / 2.0
    if not (math.isfinite(fc) and fc > 0):
        raise RotcliUsageError(f"{OPTION}:{cutoff}: HZ must be a positive frequency", option="--smooth")
    if fc >= nyq:
        raise RotcliUsageError(
            f"{OPTION}:{cutoff}: the cutoff is at or above the Nyquist frequency {nyq!r} Hz of this track "
            f"(rate {rate!r} Hz); give HZ below {nyq!r} or resample to a higher rate",
            option="--smooth",
        )
    signal = scipy_signal()
    sos = signal.butter(order_i, fc, fs=rate, output="sos")
    # sosfiltfilt's default padlen (scipy.signal._sosfiltfilt)
    padlen = 3 * (2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum())))
    _, poles, _ = signal.sos2zpk(sos)
    r = float(np.max(np.abs(poles)))
    memory = int(math.ceil(1.5 * math.log(DECAY) / math.log(r))) + padlen + 4 * order_i
    return sos, padlen, memory


def lift(u: np.ndarray) -> np.ndarray:
    """Continuous tangent vectors from half-angle vectors u (n, 3), |u| <= pi, of a path
    that is continuous on the unit sphere: past |u| = pi the lift goes on along the same
    axis, (|u| + 2 pi m) u/|u|, with m chosen afresh, to stay closest to the previous row,
    wherever u jumps (at the antipode) or its direction reverses (through |u| = 0)."""
    n = u.shape[0]
    if n < 2:
        return u.copy()
    norm = np.sqrt(np.einsum("ij,ij->i", u, u))
    du = np.diff(u, axis=0)
    jumps = np.sqrt(np.einsum("ij,ij->i", du, du)) > math.pi
    if not jumps.any():
        return u.copy()
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(norm[:, None] > 0, u / np.where(norm > 0, norm, 1.0)[:, None], 0.0)
    breaks = np.flatnonzero(jumps | (np.einsum("ij,ij->i", unit[1:], unit[:-1]) < 0)) + 1
    m = np.zeros(n)
    bounds = list(breaks) + [n]
    prev = u[bounds[0] - 1]
    for a, b in zip(bounds[:-1], bounds[1:]):
        k = round((float(prev @ unit[a]) - norm[a]) / (2 * math.pi))
        m[a:b] = k
        prev = (norm[b - 1] + 2 * math.pi * k) * unit[b - 1]
    return np.where((m != 0)[:, None], (norm + 2 * math.pi * m)[:, None] * unit, u)


GROUP = 64  # blocks of one shape filtered in one call (memory: GROUP x window x 4 doubles)


def _charts_filter(sos, padlen, q, blocks):
    """The filtered tangents of ``blocks`` [(s, e, lo, hi, centre)], all of one window length
    hi - lo, in one pass each step (every step works row by row, and sosfiltfilt filters
    each signal on its own: the same bits as one block at a time); (s, e, lo, F) each, or
    the first distortion (block index in ``blocks``, row, lifted tangent) as the error's."""
    signal = scipy_signal()
    length = blocks[0][3] - blocks[0][2]
    idx = np.array([b[2] for b in blocks])[:, None] + np.arange(length)
    conj = np.stack([quat_conj(np.asarray(b[4])) for b in blocks])
    u = quat_log(quat_multiply(np.broadcast_to(conj[:, None, :], idx.shape + (4,)), q[idx]))
    for k in range(len(blocks)):
        u[k] = lift(u[k])
    du = np.diff(u, axis=1)
    step = 2.0 * np.sqrt(np.einsum("...j,...j->...", du, du))
    # a step between rows within SAFE of the centre cannot distort by 2 (below): only the
    # others' rotation angles are computed
    norm = np.sqrt(np.einsum("...j,...j->...", u, u))
    far = np.nonzero(np.maximum(norm[:, 1:], norm[:, :-1]) >= SAFE)
    bad = np.zeros(step.shape, dtype=bool)
    if far[0].size:
        rows = idx[:, :-1][far]
        bad[far] = step[far] > DISTORTION * rotation_angle(q[rows], q[rows + 1]) + 1e-9
    if bad.any():
        k = int(np.flatnonzero(bad.any(axis=1))[0])
        i = int(np.flatnonzero(bad[k])[0])
        return None, (k, blocks[k][2] + i + 1, u[k, i + 1])
    f = signal.sosfiltfilt(sos, u, axis=1, padlen=min(padlen, length - 1))
    return f, None


def _too_far(j, u):
    return RotcliError(
        f"{OPTION}: row {j + 1} is too far from its chart's centre ({math.degrees(2 * np.linalg.norm(u)):.0f}"
        " degrees about a changing axis) within the filter's memory; raise the cutoff, lower the order, "
        "or filter shorter pieces of the track"
    )


def _filter_blocks(sos, padlen, q, plan, out):
    """Every block of ``plan`` [(s, e, lo, hi, centre)] filtered in its chart, written into
    ``out``; blocks of the same shape go together, a distortion is the first block's error."""
    shapes: dict = {}
    for b, item in enumerate(plan):
        shapes.setdefault((item[3] - item[2], item[0] - item[2], item[1] - item[0]), []).append(b)
    done, first = [], None
    for members in shapes.values():
        for g in range(0, len(members), GROUP):
            part = members[g:g + GROUP]
            f, err = _charts_filter(sos, padlen, q, [plan[b] for b in part])
            if err is not None:  # the error of the first block (in the track's order) that has one
                here = (part[err[0]],) + err[1:]
                first = here if first is None or here[0] < first[0] else first
                continue
            done.append((part, f))
    if first is not None:
        raise _too_far(first[1], first[2])
    for part, f in done:
        s0, e0, lo0 = plan[part[0]][:3]
        cen = np.stack([plan[b][4] for b in part])
        sel = f[:, s0 - lo0:e0 - lo0]
        res = quat_multiply(np.broadcast_to(cen[:, None, :], sel.shape[:2] + (4,)), quat_exp(sel))
        for k, b in enumerate(part):
            out[plan[b][0]:plan[b][1]] = res[k]


def lowpass(times, quats, cutoff, order: int = 2) -> np.ndarray:
    """Zero-phase Butterworth low-pass of a rotation track, on the rotation group.

    Parameters
    ----------
    times : array_like, shape (n,)
        Uniformly spaced times in seconds (the rate is 1 / step).
    quats : array_like, shape (n, 4)
        Unit quaternions (w, x, y, z), every row a valid rotation (any signs).
    cutoff : float
        The -3 dB frequency in Hz, below the Nyquist frequency rate / 2.
    order : int
        The Butterworth order (>= 1); forward and backward, the response is its square.

    Returns
    -------
    ndarray, shape (n, 4)
        Unit quaternions, each signed like its input row.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> t = np.arange(200) / 100.0
    >>> a = 0.5 * t + 0.01 * np.sin(2 * np.pi * 30 * t)        # angle about z: drift + 30 Hz
    >>> q = np.column_stack([np.cos(a / 2), 0 * t, 0 * t, np.sin(a / 2)])
    >>> out = rotcli.lowpass(t, q, cutoff=5.0, order=4)
    >>> bool(np.abs(2 * np.arctan2(out[100:110, 3], out[100:110, 0]) - 0.5 * t[100:110]).max() < 1e-3)
    True
    """
    q_in, ok = as_quats(quats)
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise RotcliError(f"{OPTION}: row {i + 1} is not a valid rotation; fill or drop such rows first (--fill)")
    t = as_times(times, q_in.shape[0])
    sos, padlen, memory = design(cutoff, order, uniform_rate(t, OPTION))
    n = q_in.shape[0]
    if n <= padlen:
        raise RotcliError(f"{OPTION}:{cutoff}:{order}: the track has {n} rows; this filter needs more than {padlen}")
    q = align_keys(q_in)
    out = np.empty_like(q)
    block = max(MIN_BLOCK, memory)
    starts = list(range(0, n, block))
    # every block's centre (chordal_mean of its rows) in one pass: the same sums, and each
    # row of _top_eigvec is solved on its own, so the same bits as one call per block
    ks = np.stack([np.einsum("j,ji,jk->ik", np.ones(min(n, s + block) - s), q[s:s + block], q[s:s + block])
                   for s in starts])
    centres = _top_eigvec(ks, q[starts])
    plan = []
    for b, s in enumerate(starts):
        e = min(n, s + block)
        lo, hi = max(0, s - memory), min(n, e + memory)
        plan.append((s, e, lo, hi, chordal_mean(q) if lo == 0 and hi == n else centres[b]))
    _filter_blocks(sos, padlen, q, plan, out)
    out /= np.sqrt(np.einsum("ij,ij->i", out, out))[:, None]
    out[np.einsum("ij,ij->i", out, q_in) < 0] *= -1
    return out

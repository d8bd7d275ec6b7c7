"""Continuous angles (``--unwrap``): each row becomes the equivalent value closest to the previous row's.

A rotation has many Euler triples, rotation vectors and axis-angle pairs; the conversion
returns the one in scipy's ranges, which jumps (yaw from +180 to -180 degrees, a rotation
vector from +pi to -pi along its axis) where the motion is smooth.  :class:`Unwrapper` picks,
row by row, the equivalent value nearest to the previous row's output (Euclidean distance,
angles in radians), and carries its state from one chunk to the next, so a streamed file
gives the same values as a whole one.

- Euler: the 2*pi shifts of each angle, and the second solution (a + pi, pi - b, c + pi) of
  Tait-Bryan sequences, (a + pi, -b, c + pi) of proper Euler ones (first axis = third).  At
  gimbal lock (the middle angle at its singularity, within 3e-13 rad) the rotation depends
  on a + c or a - c only: the row becomes the member of that one-parameter family nearest to
  the previous row (the conversion's own choice, third angle 0, jumps up to 180 degrees);
  rows marked ``given`` (the input's own angles) keep their split.
- axis-angle: (u, angle + 2*pi*k) and (-u, -angle + 2*pi*k).
- rotation vector: r + 2*pi*k * r/|r|, the multiples of a full turn along the axis.

Every output row is the input rotation to rounding: a shift adds a multiple of 360 degrees
or 2*pi (one rounding of a number the size of the output), the second solution adds pi.
Rows that are not finite (NaN rows) are left as they are and skipped: the next row follows
the last finite one.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import RotcliUsageError
from .convert import to_quat

KINDS = ("euler", "rotvec", "axisangle")
_TURN = 2.0 * math.pi
_LOCK = 3e-13  # |cos| (|sin| for proper sequences) of the middle angle at gimbal lock


def check_unwrap_spec(spec, option: str = "--unwrap") -> None:
    if spec.kind not in KINDS:
        hint = "; for quaternions --sign continuous keeps consecutive rows together" if spec.kind == "quat" else ""
        raise RotcliUsageError(
            f"{option} applies to Euler, rotation-vector and axis-angle output, not {spec.text}{hint}",
            option=option,
        )


class Unwrapper:
    """Unwraps the output rows of one rotation track, chunk after chunk (call it on each chunk)."""

    def __init__(self, spec):
        check_unwrap_spec(spec)
        self.spec = spec
        self.kind = spec.kind
        self.period = 360.0 if spec.degrees else _TURN
        self.scale = math.pi / 180.0 if spec.degrees else 1.0  # to radians, for distances
        self.proper = spec.kind == "euler" and spec.layout[0].lower() == spec.layout[2].lower()
        self._last = None  # state after the last finite row; its meaning depends on the kind
        self._lock = None  # (s, a - s c) when the last row was at gimbal lock (Euler)
        self._given = None  # during a call: the rows whose lock split is the input's

    def reset(self) -> None:
        """Forget the previous rows (a new track starts)."""
        self._last = None
        self._lock = None

    def __call__(self, values: np.ndarray, given=None) -> np.ndarray:
        """``given``: a mask of Euler rows that are the input's own angles: at gimbal lock they
        keep their split (only whole turns or the second solution move them)."""
        a = np.asarray(values)
        out = np.array(a, dtype=np.float64, copy=True)
        if out.ndim != 2 or out.shape[0] == 0:
            return out.astype(a.dtype, copy=False)
        run = {"euler": self._euler, "axisangle": self._axisangle, "rotvec": self._rotvec}[self.kind]
        ok = np.isfinite(out).all(axis=1)
        self._given = None if given is None else np.asarray(given, dtype=bool)
        if ok.all():
            out = run(out)
        elif ok.any():
            rows = np.flatnonzero(ok)
            self._given = None if self._given is None else self._given[rows]
            out[rows] = run(out[rows])
        self._given = None
        return out.astype(a.dtype, copy=False)

    # ------------------------------------------------------------------ Euler
    def _second(self, v: np.ndarray) -> np.ndarray:
        half = self.period / 2.0
        b = v.copy()
        b[:, 0] += half
        b[:, 1] = -v[:, 1] if self.proper else half - v[:, 1]
        b[:, 2] += half
        return b

    def _dist(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Squared distance (radians) between rows, each angle difference taken modulo a turn."""
        p = self.period
        d = x - y
        d -= p * np.rint(d * (1.0 / p))
        d *= d
        return d[:, 0] + d[:, 1] + d[:, 2]  # in the angles' unit squared: the same order as radians

    def _euler(self, a: np.ndarray) -> np.ndarray:
        """``a``: finite rows; the runs of rows at gimbal lock (:meth:`_at_lock`) and the rows
        between them as blocks."""
        mid = a[:, 1] * self.scale
        lock = np.abs(np.sin(mid) if self.proper else np.cos(mid)) <= _LOCK
        if self._given is not None:
            lock &= ~self._given
        if not lock.any():
            self._lock = None
            return self._euler_block(a)
        out = np.empty_like(a)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], lock.astype(np.int8), [0]])))
        lo = 0
        carry, self._lock = (self._lock if lock[0] else None), None
        for s0, e0 in zip(edges[0::2], edges[1::2]):
            if s0 > lo:
                out[lo:s0] = self._euler_block(a[lo:s0])
            prev = None if self._last is None else self._last[3] + self.period * self._last[2]
            o = self._at_lock(self._euler_block(a[s0:e0]), a[s0:e0], prev, carry if s0 == 0 else None)
            out[s0:e0] = o
            self._last = (o[-1].copy(), 0, np.zeros(3, np.int64), o[-1].copy())
            lo = e0
        if lo < a.shape[0]:
            self._lock = None
            out[lo:] = self._euler_block(a[lo:])
        return out

    def _at_lock(self, o: np.ndarray, raw: np.ndarray, prev, carry=None) -> np.ndarray:
        """Consecutive rows at lock: each the member (a - s t, b, c + t) of its family nearest to
        the row before (``s`` = +1 where a + c is what the rotation depends on, else -1).  The
        nearest member keeps the previous row's a - s c, and a + s c is the row's own (made
        continuous by whole turns, from the conversion's ``raw`` rows); a row that would not stay
        its rotation to 1e-12 rad keeps its own angles ``o``.  ``carry``: (s, a - s c) of the run
        the previous chunk ended in, so that a chunk boundary changes nothing."""
        p, sc = self.period, self.scale
        spec = dataclasses.replace(self.spec, degrees=False) if self.spec.degrees else self.spec

        def quat(v):
            return to_quat(v * sc, spec)[0]

        q0 = quat(raw)
        plus = np.abs(np.sum(quat(raw + [-1.0, 0.0, 1.0]) * q0, axis=1))
        minus = np.abs(np.sum(quat(raw + [1.0, 0.0, 1.0]) * q0, axis=1))
        s = np.where(plus >= minus, 1.0, -1.0)
        out = o.copy()
        # the middle angle: the conversion's own, in the turn the rows continue (its second
        # solution differs from it by rounding only, and the choice would depend on the chunks)
        out[:, 1] = raw[:, 1] + p * np.rint((o[:, 1] - raw[:, 1]) / p)
        start = 0
        if prev is None:  # the track starts at lock: its first row stays as it is
            prev, start = o[0], 1
        bounds = [start] + [int(k) + 1 for k in np.flatnonzero(np.diff(s)) if k + 1 > start] + [o.shape[0]]
        for i, j in zip(bounds[:-1], bounds[1:]):
            if i >= j:
                continue
            si = s[i]
            d = carry[1] if carry is not None and i == 0 and carry[0] == si else prev[0] - si * prev[2]
            self._lock = (si, d)
            sig = np.concatenate([[prev[0] + si * prev[2]], raw[i:j, 0] + si * raw[i:j, 2]])
            turns = np.cumsum(np.rint(-np.diff(sig) / p))
            sig = sig[1:] + p * turns  # one rounding: the same bits whatever the chunks
            out[i:j, 0] = (sig + d) / 2
            out[i:j, 2] = si * (sig - d) / 2
            prev = out[j - 1]
        q1 = quat(out)
        q1 *= np.where(np.sum(q0 * q1, axis=1) < 0, -1.0, 1.0)[:, None]
        err = 2 * np.arctan2(np.linalg.norm(q0 - q1, axis=1), np.linalg.norm(q0 + q1, axis=1))
        bad = err > 1e-12
        out[bad] = o[bad]
        return out

    def _euler_block(self, a: np.ndarray) -> np.ndarray:
        """``a``: finite rows in scipy's ranges (candidate A); returns the unwrapped rows."""
        p = self.period
        b = self._second(a)
        if self._last is None:
            prev_a = a[:1]
            start_branch, k0, c_prev = 0, np.zeros(3, np.int64), None
        else:
            prev_a, start_branch, k0, c_prev = self._last
            prev_a = prev_a[None, :]
        # branch changes: decided against the previous row's candidate A (the distances are
        # the same in the other branch by symmetry, so the decision does not depend on it)
        pa = np.concatenate([prev_a, a[:-1]])
        swap = self._dist(b, pa) < self._dist(a, pa)
        if self._last is None:
            swap[0] = False
        branch = (start_branch + np.cumsum(swap)) % 2
        c = np.where(branch[:, None] == 1, b, a)
        # whole turns: integers, so nothing accumulates however long the track
        cp = np.concatenate([c[:1] if c_prev is None else c_prev[None, :], c[:-1]])
        steps = np.rint((cp - c) / p).astype(np.int64)
        if c_prev is None:
            steps[0] = 0
        k = k0[None, :] + np.cumsum(steps, axis=0)
        self._last = (a[-1].copy(), int(branch[-1]), k[-1].copy(), c[-1].copy())
        return c + p * k

    # ------------------------------------------------------------------ axis-angle
    def _axisangle(self, v: np.ndarray) -> np.ndarray:
        p = self.period
        u, th = v[:, :3], v[:, 3]
        if self._last is None:
            prev, start_sign, k0, c_prev = v[:1], 1, 0, None
        else:
            prev, start_sign, k0, c_prev = self._last
            prev = prev[None, :]
        pv = np.concatenate([prev, v[:-1]])

        def dist(s):
            d = s * th - pv[:, 3]
            d -= p * np.rint(d / p)
            return np.sum((s * u - pv[:, :3]) ** 2, axis=1) + (d * self.scale) ** 2

        swap = dist(-1.0) < dist(1.0)
        if self._last is None:
            swap[0] = False
        sign = np.where((np.cumsum(swap) % 2) == 1, -start_sign, start_sign).astype(np.float64)
        c_th = sign * th
        cp = np.concatenate([[c_th[0] if c_prev is None else c_prev], c_th[:-1]])
        steps = np.rint((cp - c_th) / p).astype(np.int64)
        if c_prev is None:
            steps[0] = 0
        k = k0 + np.cumsum(steps)
        self._last = (v[-1].copy(), int(sign[-1]), int(k[-1]), float(c_th[-1]))
        out = np.empty_like(v)
        out[:, :3] = sign[:, None] * u
        out[:, 3] = c_th + p * k
        return out

    # ------------------------------------------------------------------ rotation vector
    def _rotvec(self, r: np.ndarray) -> np.ndarray:
        p = self.period
        n = r.shape[0]
        th = np.sqrt(np.sum(r * r, axis=1))
        with np.errstate(invalid="ignore", divide="ignore"):
            u = r / th[:, None]
        zero = th == 0
        prev_out, prev_u = (None, None) if self._last is None else self._last
        if zero.any():  # the identity has no axis: take the previous row's
            idx = np.where(~zero, np.arange(n), -1)
            idx = np.maximum.accumulate(idx)
            fill = np.zeros(3) if prev_u is None else prev_u
            u = np.where((idx >= 0)[:, None], u[np.maximum(idx, 0)], fill[None, :])
            u[~zero] = (r / np.where(zero, 1.0, th)[:, None])[~zero]
        # a first guess: a continuous axis (sign flips removed) and a signed angle unwrapped in 1D
        flip = np.ones(n)
        if n > 1:
            flip[1:] = np.where(np.sum(u[1:] * u[:-1], axis=1) < 0, -1.0, 1.0)
        if prev_u is not None and np.sum(u[0] * prev_u) < 0:
            flip[0] = -1.0
        sigma = np.cumprod(flip)
        phi = sigma * th
        base = 0.0
        if prev_out is not None:
            base = float(np.sum(prev_out * u[0])) * sigma[0]  # prev's signed angle along this axis
        phip = np.concatenate([[phi[0] if prev_out is None else base], phi[:-1]])
        kt = np.cumsum(np.rint((phip - phi) / p)).astype(np.int64)

        # check the guess window by window against the rule (each row: the k nearest to the row
        # before it); where it fails, the row is set by the rule and the guess continues from it
        K = np.empty(n, np.int64)
        off = 0
        lo, w = 0, 4096
        lists = None
        while lo < n:
            if w <= 16:  # the guess keeps failing (rows far apart): settle a block row by row
                if lists is None:
                    lists = (r.tolist(), u.tolist())
                hi = min(n, lo + 1024)
                self._rows_one_by_one(K, lo, hi, lists, prev_out)
                off = int(sigma[hi - 1]) * int(K[hi - 1]) - int(kt[hi - 1])
                lo, w = hi, 4096
                continue
            hi = min(n, lo + w)
            kg = sigma[lo:hi].astype(np.int64) * (kt[lo:hi] + off)
            out = r[lo:hi] + p * kg[:, None] * u[lo:hi]
            if lo > 0:
                first = r[lo - 1] + p * K[lo - 1] * u[lo - 1]
            else:
                first = np.zeros(3) if prev_out is None else prev_out
            prevs = np.concatenate([first[None, :], out[:-1]])
            want = np.rint(np.sum((prevs - r[lo:hi]) * u[lo:hi], axis=1) / p).astype(np.int64)
            if lo == 0 and prev_out is None:
                want[0] = 0
            bad = np.flatnonzero(want != kg)
            if bad.size == 0:
                K[lo:hi] = kg
                lo, w = hi, min(2 * w, 1 << 20)
                continue
            b = int(bad[0])
            K[lo:lo + b] = kg[:b]
            K[lo + b] = want[b]  # its previous row is final, so the rule gives it exactly
            j = lo + b
            off = int(sigma[j]) * int(K[j]) - int(kt[j])
            lo, w = j + 1, max(16, 2 * b)
        out = r + p * K[:, None] * u
        self._last = (out[-1].copy(), u[-1].copy())
        return out

    def _rows_one_by_one(self, K, lo, hi, lists, prev_out):
        p = self.period
        rl, ul = lists
        for i in range(lo, hi):
            ri, ui = rl[i], ul[i]
            if i == 0:
                if prev_out is None:
                    K[0] = 0
                    continue
                b = prev_out.tolist()
            else:
                rb, ub, kb = rl[i - 1], ul[i - 1], p * int(K[i - 1])
                b = [rb[0] + kb * ub[0], rb[1] + kb * ub[1], rb[2] + kb * ub[2]]
            d = (b[0] - ri[0]) * ui[0] + (b[1] - ri[1]) * ui[1] + (b[2] - ri[2]) * ui[2]
            K[i] = round(d / p)


def unwrap(values, spec) -> np.ndarray:
    """The rows of one whole track, unwrapped (see the module docstring)."""
    return Unwrapper(spec)(values)

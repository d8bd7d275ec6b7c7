"""Dispatch of the slerp/squad kernel (kernels/resample.cl).

The host does the O(keys) work in float64 NumPy (hemisphere-aligned keys in, squad
control points, per-segment angles and inverse durations: one row per segment, see the
kernel's header), and two bisections per work-group when the output times are sorted.
The kernel does the O(samples) work: key search and evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RotcliError
from ..reference import resample as ref
from .context import DeviceContext, ProgramRef
from .convert import _is_oom

ROW_WIDTH = {"slerp": 12, "squad": 24}
# one program holds both kernels (segments, resample)
RESAMPLING = ProgramRef("resample.cl", "resample", None, (), "resampling")
MODES = {"clamp": 0, "nan": 1}


@dataclass
class PreparedTrack:
    """Everything the kernel needs about one track's keys, in the context's dtype."""

    method: str
    n: int
    times: np.ndarray  # float64 key times, relative (for the host-side bounds)
    kt: np.ndarray  # (n,) real: key times (hi part in single precision)
    kt_lo: np.ndarray  # (n,) real: lo part (single) or a 1-element dummy (double)
    seg: np.ndarray  # (n-1, row width) real
    split: bool


def _inv_sin(om: np.ndarray) -> np.ndarray:
    s = np.sin(om)
    out = np.zeros_like(s)
    np.divide(1.0, s, out=out, where=s > 0)
    return out


def segment_table(times: np.ndarray, q: np.ndarray, method: str, max_gap: float | None = None,
                  controls=None) -> np.ndarray:
    """(n-1, ROW_WIDTH[method]) float64 rows of per-segment data (layout: kernels/resample.cl)."""
    n = q.shape[0]
    seg = np.zeros((n - 1, ROW_WIDTH[method]), dtype=np.float64)
    seg[:, 0:4] = q[:-1]
    seg[:, 4:8] = q[1:]
    om = ref.sphere_angle(q[:-1], q[1:])
    seg[:, 8] = om
    seg[:, 9] = _inv_sin(om)
    dt = np.diff(times)
    inv_dt = 1.0 / dt
    if max_gap is not None:
        inv_dt = np.where(dt > max_gap, -inv_dt, inv_dt)
    seg[:, 10] = inv_dt
    if method == "squad":
        a, b = controls if controls is not None else ref.squad_controls(times, q)
        seg[:, 12:16] = a
        seg[:, 16:20] = b
        om_ab = ref.sphere_angle(a, b)
        seg[:, 20] = om_ab
        seg[:, 21] = _inv_sin(om_ab)
    return seg


def segment_table_cl(ctx: DeviceContext, times: np.ndarray, q: np.ndarray, method: str,
                     max_gap: float | None = None) -> np.ndarray:
    """:func:`segment_table` computed by the ``segments`` kernel, in the context's dtype."""
    n = q.shape[0]
    dt = np.diff(times)
    if max_gap is not None:
        dt = np.where(dt > max_gap, -dt, dt)
    dt = np.ascontiguousarray(dt, dtype=ctx.dtype)
    qk = np.ascontiguousarray(q, dtype=ctx.dtype)
    sw = ROW_WIDTH[method]
    seg = np.empty((n - 1, sw), dtype=ctx.dtype)
    kern = ctx.kernel_of(RESAMPLING._replace(kernel="segments"))
    b_seg = ctx.out_buffer(seg)
    try:
        ctx.launch(
            kern, ctx.global_size(-(-(n - 1) // ctx.vector_width)),
            ctx.in_buffer(qk), ctx.in_buffer(dt), b_seg, np.int32(sw), np.int32(method == "squad"),
            np.int32(n),
        )
        ctx.read_back(b_seg, seg)
    except ctx.cl.Error as exc:
        raise RotcliError(
            f"OpenCL error on {ctx.choice.label} while preparing {n} keys: {exc}; try --device numpy"
        ) from None
    return seg


def split_times(t: np.ndarray, dtype) -> tuple[np.ndarray, np.ndarray | None]:
    """float64 times -> (hi, lo) in ``dtype``; lo is None in double precision."""
    if np.dtype(dtype) == np.float64:
        return np.ascontiguousarray(t, dtype=np.float64), None
    hi = t.astype(np.float32)
    lo = (t - hi.astype(np.float64)).astype(np.float32)
    return hi, lo


def prepare_track(ctx: DeviceContext, times: np.ndarray, q: np.ndarray, method: str = "squad",
                  max_gap: float | None = None, controls=None) -> PreparedTrack:
    """``times``: float64 (n,) strictly increasing, relative to the first key (n >= 2);
    ``q``: (n, 4) float64 unit quaternions already aligned (:func:`ref.align_keys`)."""
    if method not in ROW_WIDTH:
        raise ValueError(f"method must be one of {tuple(ROW_WIDTH)}, got {method!r}")
    times = np.ascontiguousarray(times, dtype=np.float64)
    if controls is not None:
        seg = np.ascontiguousarray(segment_table(times, q, method, max_gap, controls), dtype=ctx.dtype)
    else:
        seg = segment_table_cl(ctx, times, q, method, max_gap)
    hi, lo = split_times(times, ctx.dtype)
    split = lo is not None
    if lo is None:
        lo = np.zeros(1, dtype=ctx.dtype)
    return PreparedTrack(method, q.shape[0], times, hi, lo, seg, split)


def _bounds(times: np.ndarray, new: np.ndarray, per_group: int) -> np.ndarray:
    """[first, last] segment of each work-group's samples (sorted output times)."""
    m = new.shape[0]
    nseg = times.shape[0] - 1
    first = new[::per_group]
    last_idx = np.minimum(np.arange(first.shape[0]) * per_group + per_group - 1, m - 1)
    last = new[last_idx]
    b = np.empty((first.shape[0], 2), dtype=np.int32)
    b[:, 0] = np.searchsorted(times, first, side="right") - 1
    b[:, 1] = np.searchsorted(times, last, side="right") - 1
    np.clip(b, 0, nseg - 1, out=b)
    return b


def resample_cl(ctx: DeviceContext, track: PreparedTrack, new_times: np.ndarray,
                extrapolate: str = "clamp", is_sorted: bool | None = None,
                out: np.ndarray | None = None) -> np.ndarray:
    """Evaluate the prepared track at ``new_times`` (float64, relative like the keys).

    Returns (m, 4) quaternions in the context's dtype.  ``is_sorted`` (None: checked
    here) enables the per-work-group search bounds.
    """
    cl = ctx.cl
    new_times = np.ascontiguousarray(new_times, dtype=np.float64)
    m = new_times.shape[0]
    if out is None or out.shape != (m, 4) or out.dtype != ctx.dtype or not out.flags.c_contiguous:
        out = np.empty((m, 4), dtype=ctx.dtype)
    if m == 0:
        return out
    if is_sorted is None:
        is_sorted = bool(m < 2 or np.all(new_times[1:] >= new_times[:-1]))
    kern = ctx.kernel_of(RESAMPLING)
    vw = ctx.vector_width
    per_group = ctx.local_size * vw
    # pieces: bounded by the largest allocation and a whole number of work-groups (and
    # on a device with its own memory, double-buffered pieces: Pipeline)
    limit = ctx.max_alloc // (4 * ctx.dtype.itemsize)
    if not ctx.unified:
        limit = min(limit, max(1, ctx.transfer_rows))
    piece = m if m <= limit else max(per_group, limit // per_group * per_group)
    b_kt, b_lo, b_seg = ctx.in_buffer(track.kt), ctx.in_buffer(track.kt_lo), ctx.in_buffer(track.seg)
    ctx.finish()  # the keys are on the device before either queue's kernels read them
    pipe = ctx.pipeline()
    start = 0
    try:
        while start < m:
            stop = min(m, start + piece)
            nt = new_times[start:stop]
            k = stop - start
            hi, lo = split_times(nt, ctx.dtype)
            if lo is None:
                lo = np.zeros(1, dtype=ctx.dtype)
            if is_sorted:
                bounds = _bounds(track.times, nt, per_group)
            else:
                bounds = np.zeros(2, dtype=np.int32)
            oi = out[start:stop]
            try:
                q = pipe.next()
                b_out = ctx.out_buffer(oi)
                ctx.launch(
                    kern, ctx.global_size(-(-k // vw)),
                    b_kt, b_lo, b_seg, np.int32(track.seg.shape[1]), np.int32(track.method == "squad"),
                    ctx.in_buffer(hi, q), ctx.in_buffer(lo, q), np.int32(track.split),
                    ctx.in_buffer(bounds, q), np.int32(bool(is_sorted)),
                    b_out, np.int32(track.n), np.int32(k), np.int32(MODES[extrapolate]), queue=q,
                )
                ctx.read_back(b_out, oi, queue=q, wait=pipe.wait)
            except cl.Error as exc:
                if _is_oom(exc) and piece > 4 * per_group:
                    pipe.drain()
                    piece = max(per_group, piece // 2 // per_group * per_group)
                    continue
                raise
            start = stop
        pipe.drain()
    except cl.Error as exc:
        raise RotcliError(
            f"OpenCL error on {ctx.choice.label} while resampling {m} samples: {exc}; "
            "try --device numpy"
        ) from None
    return out

"""``rotcli.compare``: sync, align, errors and statistics of EST against REF, in one call."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..conversion.arrays import open_converter
from ..engine.backend import Backend
from ..errors import RotcliError, RotcliUsageError
from ..reference.compare import sync_errors
from ..timebase import exact
from . import align as al
from . import metrics as mx
from . import sync as sy

UNITS = ("deg", "rad")
_DELTA = re.compile(r"^\s*([0-9.eE+-]+)\s*([sf]?)\s*$")


@dataclass(frozen=True)
class CompareResult:
    """What :func:`compare` found.  Angles are in ``unit``, positions in the input's units.

    ``rows``: the REF rows used (0-based); ``times``: their times as given; ``est_quats``:
    EST at those times (wxyz), after the rotation alignment; ``errors``: per-row columns
    (``angle``, the Euler columns of ``axes_error``, ``trans``); ``relative``: per-pair
    columns (``rel_angle``, ``rel_trans``) for the pairs ``pairs`` (indices into ``rows``);
    ``stats``: :func:`rotcli.comparison.metrics.statistics` of every column;
    ``left_out``: counts of REF rows not used (and EST rows not keys); ``time_offset``:
    the shift added to EST's times, in seconds (given, or given plus estimated);
    ``offset``: the estimate (or None); ``alignment``/``position_alignment``: the solutions.
    """

    rows: np.ndarray
    times: np.ndarray
    est_quats: np.ndarray
    errors: dict
    relative: dict
    pairs: tuple
    stats: dict
    left_out: dict
    time_offset: float
    unit: str
    max_dt: float
    alignment: al.RotationAlignment
    position_alignment: al.PositionAlignment | None = None
    offset: sy.OffsetEstimate | None = None


def parse_delta(delta):
    """``("s", seconds)`` or ``("f", samples)`` from ``"1s"``, ``"0.5"``, ``"10f"`` or a number (s)."""
    if isinstance(delta, (int, float, np.integer, np.floating)) and not isinstance(delta, bool):
        return "s", float(exact(delta, "delta"))
    m = _DELTA.match(str(delta))
    if not m:
        raise RotcliUsageError(f"delta {delta!r}: give seconds (1s, 0.5) or samples (10f)", option="--delta")
    if m.group(2) == "f":
        try:
            return "f", int(m.group(1))
        except ValueError:
            raise RotcliUsageError(f"delta {delta!r}: a delta in samples is a whole number (10f)",
                                   option="--delta") from None
    return "s", float(exact(m.group(1), "delta"))


def _est_positions(est: sy.Track, est_p, ref_seconds: np.ndarray) -> np.ndarray:
    """EST's positions, linear in time over its keys, at the REF seconds."""
    p = np.asarray(est_p, dtype=np.float64)
    if p.shape != (est.seconds.shape[0], 3):
        raise RotcliUsageError(f"est_positions: expected shape ({est.seconds.shape[0]}, 3), got {p.shape}")
    t, pk = est.seconds[est.valid], p[est.valid]
    bad = ~np.all(np.isfinite(pk), axis=1)
    if bad.any():
        raise RotcliError(f"EST row {int(np.flatnonzero(est.valid)[np.argmax(bad)]) + 1} has a rotation but "
                          "no finite position")
    return np.stack([np.interp(ref_seconds, t, pk[:, k]) for k in range(3)], axis=1)


def _ref_positions(ref: sy.Track, ref_p, rows: np.ndarray) -> np.ndarray:
    p = np.asarray(ref_p, dtype=np.float64)
    if p.shape != (ref.seconds.shape[0], 3):
        raise RotcliUsageError(f"ref_positions: expected shape ({ref.seconds.shape[0]}, 3), got {p.shape}")
    p = p[rows]
    bad = ~np.all(np.isfinite(p), axis=1)
    if bad.any():
        raise RotcliError(f"REF row {int(rows[np.argmax(bad)]) + 1} has a rotation but no finite position")
    return p


def _window(times: np.ndarray, window) -> np.ndarray:
    """Mask of the used rows whose REF time (REF's own unit) lies in [start, end]."""
    if window is None:
        return np.ones(times.shape[0], dtype=bool)
    try:
        start, end = window
    except (TypeError, ValueError):
        raise RotcliUsageError(f"align_window {window!r}: give (start, end) in REF's time unit",
                               option="--align-window") from None
    keep = np.ones(times.shape[0], dtype=bool)
    if start is not None:
        keep &= times >= start
    if end is not None:
        keep &= times <= end
    return keep


def _tracks(ref_times, ref_rotations, est_times, est_rotations, opts, offset_range, estimate_offset):
    """(ref, est, total time offset in s, the estimate or None)."""
    shift = exact(opts.pop("time_offset"), "time_offset")
    ref, est = sy.make_tracks(ref_times, ref_rotations, est_times, est_rotations, time_offset=shift, **opts)
    if not estimate_offset:
        return ref, est, float(shift), None
    found = sy.estimate_offset(ref, est, offset_range)
    shift = shift + Fraction(found.offset)
    ref, est = sy.make_tracks(ref_times, ref_rotations, est_times, est_rotations, time_offset=shift, **opts)
    return ref, est, float(shift), found


def compare(ref_times, ref_rotations, est_times, est_rotations, *, ref_from="quat", est_from="quat",
            ref_time_unit="s", est_time_unit="s", ref_positions=None, est_positions=None,
            time_offset=0.0, estimate_offset=False, offset_range=1.0, max_dt=None,
            error_frame="body", axes_error=None, unit="deg", delta=None, pairs="all",
            align="none", up="z", align_window=None, align_positions="none", device="numpy",
            precision="auto") -> CompareResult:
    """How far the rotation track EST is from its reference REF.

    Parameters
    ----------
    ref_times, est_times : array_like
        Increasing times in ``ref_time_unit`` / ``est_time_unit`` (s, ms, us, ns; int64 exact).
    ref_rotations, est_rotations : array_like, shape (n, k)
        In the specs ``ref_from`` / ``est_from`` (default ``"quat"``, w first); non-rotations are counted.
    ref_positions, est_positions : array_like, shape (n, 3), optional
        Positions (EST's interpolated linearly): translation errors.
    time_offset : float or str
        Seconds added to EST's times.
    estimate_offset : bool
        Find and use the shift within ``time_offset`` +- ``offset_range`` s (``result.offset``).
    max_dt : float, optional
        REF times between EST keys further apart (s) are left out (default 1.5x EST's median step).
    error_frame : {"body", "world"}
        The error rotation REF^-1 . EST (body) or EST . REF^-1 (world).
    axes_error : str, optional
        An Euler sequence (``"ZYX"``, ``"xyz"``, ...): the error rotation's angles in it.
    unit : {"deg", "rad"}
        Of every angle in the result.
    delta : str or float, optional
        Relative errors over ``"1s"`` (seconds; a number means seconds) or ``"10f"`` samples.
    pairs : {"all", "consecutive"}
        Pairs for the delta: every row starts one (rotcli's default, evo's ``--all_pairs``)
        or consecutive, non-overlapping pairs (evo's default).
    align : {"none", "world", "body", "both", "yaw"}
        Constant rotation(s) solved before the errors: REF ~ A.EST, EST.B, A.EST.B, or A
        about the ``up`` axis (``"x"``, ``"y"``, ``"z"``); ``result.alignment.options`` gives
        them as ``--pre``/``--post`` options.
    align_window : (start, end), optional
        Solve the alignments on the rows with REF times (REF's unit) in [start, end] only.
    align_positions : {"none", "se3", "sim3"}
        Umeyama alignment of EST's positions (``result.position_alignment``).
    device, precision : str
        Where the sync and per-row errors run: ``"numpy"`` (the reference, default), an
        OpenCL device as ``--device`` names it (kernels/compare.cl), or None for the default
        with the small-job rule; ``precision`` auto, double or single.

    Returns
    -------
    CompareResult

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> t = np.arange(0, 2000) * 0.01
    >>> ref = np.stack([np.cos(t / 2), np.zeros_like(t), np.zeros_like(t), np.sin(t / 2)], axis=1)
    >>> a = np.array([np.cos(0.05), np.sin(0.05), 0.0, 0.0])          # 0.1 rad about x
    >>> est = rotcli.Frame.build(pre=[a]).apply(ref)                    # EST = A . REF
    >>> res = rotcli.compare(t, ref, t, est)
    >>> round(res.stats["angle"]["rmse"], 6)                             # degrees
    5.729578
    >>> res = rotcli.compare(t, ref, t, est, align="world")
    >>> res.stats["angle"]["max"] < 1e-9
    True
    >>> res.alignment.options.startswith("--pre quat=")
    True
    """
    _check_choices(unit=unit, align=align, align_positions=align_positions, error_frame=error_frame,
                   pairs=pairs)
    opts = dict(ref_from=ref_from, est_from=est_from, ref_time_unit=ref_time_unit,
                est_time_unit=est_time_unit, time_offset=time_offset)
    ref, est, shift, found = _tracks(ref_times, ref_rotations, est_times, est_rotations, opts,
                                     offset_range, estimate_offset)
    synced = sy.sync(ref, est, max_dt, interpolate=False)
    rows = synced.rows
    rq = ref.quats[rows]
    win = _window(ref.times[rows], align_window)
    rot, eq_raw, eq, err_q, angle = _synced_errors(_engine(device, precision, rows.shape[0]), synced,
                                                   ref.seconds[rows], rq, error_frame, win, align, up,
                                                   align_window is not None)
    scale = 180.0 / math.pi if unit == "deg" else 1.0
    errors = _rotation_errors(err_q, angle, axes_error, scale)
    pos = _positions(ref, est, rows, win, ref_positions, est_positions, align_positions)
    if pos is not None:
        errors["trans"] = pos[3]
    relative, ij = _relative(ref.seconds[rows], rq, eq, eq_raw, pos, delta, pairs, scale)
    stats = {k: mx.statistics(v) for k, v in {**errors, **relative}.items()}
    return CompareResult(rows, ref.times[rows], eq, errors, relative, ij, stats, synced.left_out, shift,
                         unit, synced.max_dt, rot, pos[0] if pos is not None else None, found)


def estimate_time_offset(ref_times, ref_rotations, est_times, est_rotations, *, ref_from="quat",
                         est_from="quat", ref_time_unit="s", est_time_unit="s", time_offset=0.0,
                         offset_range=1.0) -> sy.OffsetEstimate:
    """The shift (seconds, added to EST's times) that best aligns the two angular speeds.

    Cross-correlation of the angular-speed signals (finite differences) over shifts within
    ``time_offset`` +- ``offset_range`` s, refined below one sample by a golden-section search
    of the continuous (interpolated) correlation; docs/compare.md.

    Parameters
    ----------
    ref_times, ref_rotations, est_times, est_rotations, ref_from, est_from, ref_time_unit, est_time_unit
        As for :func:`compare`.
    time_offset : float or str
        Seconds already added to EST's times; the search is around it.
    offset_range : float
        Half-width of the search, in seconds.

    Returns
    -------
    OffsetEstimate
        ``offset``: the total shift in seconds (``time_offset`` included); ``correlation``:
        the Pearson correlation there; ``step``: the search grid's step in seconds.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> t = np.arange(0, 3000) * 0.01
    >>> angle = np.sin(t) + 0.3 * np.sin(3.1 * t)
    >>> q = np.stack([np.cos(angle / 2), 0 * t, 0 * t, np.sin(angle / 2)], axis=1)
    >>> found = rotcli.estimate_time_offset(t[100:], q[100:], t[:-100] , q[100:])   # EST's clock 1 s early
    >>> round(found.offset, 4)
    1.0
    """
    shift = exact(time_offset, "time_offset")
    ref, est = sy.make_tracks(ref_times, ref_rotations, est_times, est_rotations, ref_from=ref_from,
                              est_from=est_from, ref_time_unit=ref_time_unit, est_time_unit=est_time_unit,
                              time_offset=shift)
    found = sy.estimate_offset(ref, est, offset_range)
    return sy.OffsetEstimate(float(shift + Fraction(found.offset)), found.correlation, found.step)


def _engine(device, precision, rows: int):
    """The sync-and-errors pass: kernels/compare.cl on an OpenCL device, else the NumPy
    reference (``device`` "numpy", or the small-job rule of rotcli.conversion.arrays with no
    device named)."""
    if Backend(device).is_numpy:
        return sync_errors

    conv = open_converter(device, precision, rows=rows)
    if conv.choice.is_numpy:
        return sync_errors

    def on_device(*args):
        from ..engine.compare import sync_errors_cl

        got = conv.on_device(lambda ctx: sync_errors_cl(ctx, *args))  # a build failure: NumPy, as every verb
        return got if got is not None else sync_errors(*args)

    return on_device


def _synced_errors(run, synced, tau, rq, error_frame, win, align, up, windowed):
    """(RotationAlignment, EST at tau, EST aligned, error rotations, angles): the engine's
    pass, and with an alignment a second one with the solution (A . EST . B)."""
    args = (synced.key_t, synced.key_q, tau, rq, error_frame == "world")
    eq_raw, err_q, angle = run(*args)
    if align == "none":
        return al.RotationAlignment("none"), eq_raw, eq_raw, err_q, angle
    if np.count_nonzero(win) < 3:
        raise RotcliError(f"alignment needs at least 3 matched rows, got {np.count_nonzero(win)}"
                          + (" in the align window" if windowed else ""))
    rot = al.align_rotations(rq[win], eq_raw[win], align, up)
    eq, err_q, angle = run(*args, rot.a, rot.b)
    return rot, eq_raw, eq, err_q, angle


def _check_choices(**given):
    options = {"unit": (UNITS, "--unit"), "align": (al.ALIGN, "--align"),
               "align_positions": (al.ALIGN_POSITIONS, "--align-positions"),
               "error_frame": (mx.ERROR_FRAMES, "--error-frame"), "pairs": (mx.PAIRS, "--all-pairs")}
    for name, value in given.items():
        choices, opt = options[name]
        if value not in choices:
            raise RotcliUsageError(f"{name} {value!r}: use one of {', '.join(choices)}", option=opt)


def _rotation_errors(err_q, angle, axes_error, scale) -> dict:
    errors = {"angle": angle * scale}
    if axes_error is not None:
        e = mx.euler_errors(err_q, axes_error) * scale
        errors.update({name: e[:, k] for k, name in enumerate(mx.euler_names(axes_error))})
    return errors


def _positions(ref, est, rows, win, ref_positions, est_positions, align_positions):
    """(alignment, REF positions, EST's interpolated ones before alignment, errors) or None."""
    if (ref_positions is None) != (est_positions is None):
        raise RotcliUsageError("give both ref_positions and est_positions, or neither")
    if ref_positions is None:
        if align_positions != "none":
            raise RotcliUsageError("align_positions needs ref_positions and est_positions",
                                   option="--align-positions")
        return None
    rp = _ref_positions(ref, ref_positions, rows)
    ep_raw = _est_positions(est, est_positions, ref.seconds[rows])
    if align_positions != "none" and np.count_nonzero(win) < 3:
        raise RotcliError(f"position alignment needs at least 3 matched rows, got {np.count_nonzero(win)}")
    pos = al.umeyama(rp[win], ep_raw[win], align_positions)
    d = rp - pos.apply(ep_raw)
    return pos, rp, ep_raw, np.sqrt(np.einsum("ij,ij->i", d, d))


def _relative(seconds, rq, eq, eq_raw, pos, delta, pairs, scale):
    """({rel_angle, rel_trans}, (i, j)) over the delta (empty without one)."""
    if delta is None:
        return {}, (np.empty(0, np.intp), np.empty(0, np.intp))
    kind, amount = parse_delta(delta)
    ij = mx.pairs_by_samples(seconds.shape[0], amount, pairs) if kind == "f" else \
        mx.pairs_by_seconds(seconds, amount, pairs)
    if ij[0].shape[0] == 0:
        raise RotcliError(f"delta {delta!r}: no pair of matched rows is that far apart; give another delta")
    relative = {"rel_angle": mx.relative_rotation_errors(rq, eq, *ij) * scale}
    if pos is not None:
        alignment, rp, ep_raw, _ = pos
        relative["rel_trans"] = mx.relative_translation_errors(rq, rp, eq_raw, ep_raw, *ij, scale=alignment.scale)
    return relative, ij

"""Convert at array level: the engine seen from above: device choice, precision, sign policy, strictness.

:class:`Converter` is what the CLI and the Python API use.  It holds one device (an
OpenCL context or the NumPy reference) and converts (n, k) arrays between any two specs,
chunk after chunk, carrying the quaternion sign across chunks for ``--sign continuous``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..engine.backend import SMALL_JOB_ROWS, Backend  # noqa: F401 - SMALL_JOB_ROWS: its old home
from ..engine.device import Choice
from ..errors import InvalidRowsError, RotcliError, RotcliUsageError
from ..reference import convert as ref
from ..reference.sign import SIGN_MODES, default_sign, make_continuous
from ..specs import Spec, parse_spec


@dataclass
class ConvertResult:
    values: np.ndarray  # (n, dst.ncols)
    status: np.ndarray  # uint8 per row: bit 0 invalid, bit 1 gimbal lock

    @property
    def invalid(self) -> np.ndarray:
        return (self.status & ref.STATUS_INVALID) != 0

    @property
    def n_invalid(self) -> int:
        return int(np.count_nonzero(self.status & ref.STATUS_INVALID))

    @property
    def n_gimbal(self) -> int:
        return int(np.count_nonzero(self.status & ref.STATUS_GIMBAL))


@dataclass
class Track:
    """State carried from one chunk of a stream to the next."""

    prev_quat: np.ndarray | None = None
    rows_done: int = 0
    n_invalid: int = 0
    n_gimbal: int = 0
    first_invalid: list = field(default_factory=list)


def open_converter(backend, precision: str = "auto", on_note=None, rows: int | None = None) -> "Converter":
    """A Converter whose notes (NumPy fallback, no fp64, kernel builds) go to ``on_note``.

    ``backend``: a :class:`rotcli.Backend` (or a device, as ``--device``, with ``precision``).
    ``rows``: the whole input's row count when it is known to be small; the backend's
    small-job rule (:meth:`Backend.sized`) may then give the NumPy reference the work."""
    converter = Converter(Backend.of(backend, precision).sized(rows))
    if on_note is not None:
        for line in converter.notes:
            on_note(line)
        converter.on_note = on_note  # a later fallback to NumPy (kernel build failure) says so
    return converter


class Converter:
    """Converts arrays between specs on one device; reuse one for many calls.

    Parameters
    ----------
    device : str or rotcli.Backend, optional
        A :class:`rotcli.Backend`, or as ``--device``: 'P:D', 'cpu', 'gpu', part of a name, or
        'numpy' (None: ``ROTCLI_DEVICE`` or the default device).
    precision : {'auto', 'double', 'single'}, optional
        auto: double where the device has fp64 (with a string ``device``).

    Attributes
    ----------
    notes : list of str
        One-line messages for stderr (NumPy fallback, no fp64).
    device_label : str
        The device chosen, in words.

    Raises
    ------
    rotcli.RotcliError
        A device named that cannot be used.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> conv = rotcli.Converter(device="numpy")
    >>> conv.device_label
    'numpy (NumPy reference, no OpenCL)'
    >>> m = rotcli.convert([[1.0, 0, 0, 0]], "quat", "matrix", converter=conv)
    >>> m.reshape(3, 3)
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """

    def __init__(self, device: "str | Backend | None" = None, precision: str = "auto"):
        self.backend = Backend.of(device, precision)
        self.notes: list[str] = []
        # called with each note that arises after construction (a fallback to NumPy)
        self.on_note = None
        self.choice, notes, self.precision = self.backend.choose()
        self.notes.extend(notes)
        self.dtype = np.dtype(np.float64 if self.precision == "double" else np.float32)
        self._ctx = None
        if not self.choice.is_numpy:
            try:
                self._ctx = self.backend.context(self.choice, self.precision)
            except RotcliError as exc:
                self.fall_back(exc)
            else:
                self._ctx.on_build = self._note

    @property
    def explicit(self) -> bool:
        """Whether the device was asked for by name (:attr:`Backend.named`)."""
        return self.backend.named

    def _note(self, msg: str) -> None:
        """A note that arises after construction: to ``on_note`` (stderr in the CLI), else kept."""
        if self.on_note is not None:
            self.on_note(msg)
        else:
            self.notes.append(msg)

    @property
    def device_label(self) -> str:
        return self.choice.label

    def fall_back(self, exc: RotcliError) -> None:
        """The OpenCL device failed (kernel build, context): use NumPy, unless the
        device was asked for by name, where the failure is an error."""
        note = self.backend.fallback_note(self.choice.label, exc)  # an error for a named device
        self._ctx = None
        self.choice = Choice(None, None)
        self._note(note)

    def on_device(self, call):
        """``call(ctx)`` on this converter's OpenCL context: its result, or None without a
        context or when the kernel does not build (then :meth:`fall_back`: an error for a
        named device, else the NumPy reference from now on, with a note).  Every verb's
        kernels run through here, so the rule is the same for all of them."""
        if self._ctx is None:
            return None
        from ..engine.program import KernelBuildError

        try:
            return call(self._ctx)
        except KernelBuildError as exc:
            self.fall_back(exc)
            return None

    def convert_array(self, a, src: Spec, dst: Spec, positive: bool = False, out=None, status=None,
                      frame=None, ref_quats=None):
        """One fused conversion: returns :class:`ConvertResult` (no sign continuity).

        ``src``/``dst``: :class:`Spec` or spec strings ('quat:xyzw', 'euler:ZYX:deg').
        ``frame``: a :class:`rotcli.Frame` (axes, pre/post, invert) applied in the same
        pass; ``ref_quats``: (n, 4) unit quaternions (wxyz) of a --relative-to reference (``src``
        quat:wxyz): each row is written as ref^-1 q, in the same pass."""
        src = parse_spec(src, "src") if not isinstance(src, Spec) else src
        dst = parse_spec(dst, "dst") if not isinstance(dst, Spec) else dst
        a = np.asarray(a)
        values, st = self._run(a, src, dst, positive, out, status, frame, ref_quats)
        if self.dtype == np.float32 and src.kind in _SCALE_FREE and a.dtype == np.float64 and a.size:
            # rows of a scale-free kind beyond float32's range (1e300, 1e-300) came out
            # invalid: bring just those into range and convert them again
            bad = np.flatnonzero(st & ref.STATUS_INVALID)
            if bad.size:
                rows = a[bad]
                fixed = _into_single_range(rows)
                if fixed is not rows:
                    v2, s2 = self._run(fixed, src, dst, positive, None, None, frame,
                                       None if ref_quats is None else np.asarray(ref_quats)[bad])
                    values[bad] = v2
                    st[bad] = s2
        return ConvertResult(values, st)

    def _run(self, a, src, dst, positive, out, status, frame=None, ref_quats=None):
        if a.dtype != self.dtype:
            # float64 values beyond float32's range become inf in single precision, and
            # their rows NaN (counted): no RuntimeWarning for that on stderr
            with np.errstate(over="ignore", invalid="ignore"):
                a = a.astype(self.dtype)
        if self._ctx is not None:
            from ..engine.convert import convert_cl

            got = self.on_device(lambda ctx: convert_cl(ctx, a, src, dst, positive=positive, out=out,
                                                        status=status, frame=frame, ref=ref_quats))
            if got is not None:
                return got
        a = np.ascontiguousarray(a, dtype=self.dtype)
        return ref.convert(a, src, dst, positive=positive, frame=frame, ref=ref_quats)

    def convert_chunk(
        self,
        a,
        src: Spec,
        dst: Spec,
        sign: str | None = None,
        strict: bool = False,
        track: Track | None = None,
        where: str = "",
        out=None,
        status=None,
        frame=None,
        ref_quats=None,
    ) -> ConvertResult:
        """Convert one chunk of a stream; ``track`` carries sign and counts across chunks.

        ``strict`` raises :class:`InvalidRowsError` naming the first bad row (1-based,
        counted over the whole stream).  ``where`` prefixes that message (file, group).
        """
        sign = sign or default_sign(src.is_quat)
        if sign not in SIGN_MODES:
            raise RotcliUsageError(f"--sign {sign!r}: use one of {', '.join(SIGN_MODES)}", option="--sign")
        track = track if track is not None else Track()
        res = self.convert_array(a, src, dst, positive=(sign == "positive"), out=out, status=status, frame=frame,
                                 ref_quats=ref_quats)
        n_bad = res.n_invalid
        if n_bad:
            bad_rows = np.flatnonzero(res.invalid)
            if strict:
                row = track.rows_done + int(bad_rows[0]) + 1
                raise InvalidRowsError(
                    f"{where}row {row} is not a rotation ({_why(src)}); "
                    f"{n_bad} such row(s) in this chunk; drop --strict to write NaN for them",
                    rows=bad_rows + track.rows_done,
                )
            if len(track.first_invalid) < 5:
                track.first_invalid.extend((bad_rows[: 5 - len(track.first_invalid)] + track.rows_done + 1).tolist())
        if dst.is_quat and sign == "continuous":
            # the dot product does not depend on the component order: work in the output layout
            _, track.prev_quat = make_continuous(res.values, track.prev_quat, inplace=True)
        track.rows_done += res.values.shape[0]
        track.n_invalid += n_bad
        track.n_gimbal += res.n_gimbal
        return res


# Representations whose rows mean the same rotation when scaled by a positive number.
_SCALE_FREE = {"quat", "matrix", "6d"}


def _into_single_range(a: np.ndarray) -> np.ndarray:
    """Rows of a scale-free kind whose values would overflow or vanish in float32
    (1e300, 1e-300), divided by their largest magnitude: the same rotations, in range."""
    with np.errstate(invalid="ignore"):
        m = np.max(np.abs(a), axis=1, keepdims=True)
        far = np.isfinite(m) & (m > 0) & ((m > 1e30) | (m < 1e-30))
    if not far.any():
        return a
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(far, a / np.where(far, m, 1.0), a)


def _why(src: Spec) -> str:
    if src.kind == "quat":
        return "a zero, NaN or infinite quaternion"
    if src.kind == "matrix":
        return "a NaN/infinite value or a matrix with determinant <= 0"
    return "a NaN, infinite or degenerate value"


def convert_array(a, src: Spec, dst: Spec, *, sign=None, strict=False, converter: Converter,
                  frame=None) -> np.ndarray:
    """An (n, k) or (k,) array in ``src`` -> the same rows in ``dst`` (shape checked);
    ``frame``: a :class:`rotcli.Frame` applied in the same pass (docs/frames.md)."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 1 and a.shape[0] == src.ncols:
        return convert_array(a[None, :], src, dst, sign=sign, strict=strict, converter=converter,
                             frame=frame)[0]
    if a.ndim != 2 or a.shape[1] != src.ncols:
        raise RotcliUsageError(
            f"{src.text} has {src.ncols} columns: expected an array of shape (n, {src.ncols}), got {a.shape}"
        )
    return converter.convert_chunk(a, src, dst, sign=sign, strict=strict, frame=frame).values

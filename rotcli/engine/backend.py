"""The engine's policy in one value: which device, which precision, when a job is small
enough for the NumPy reference, and whether a failed device falls back to it (issue 23).

A :class:`Backend` is frozen and picklable, so a job carries one to a worker process.
:class:`rotcli.Converter` and the resampler take one; nothing else decides whether the user
named a device or whether a job is small::

    backend = Backend("0:0", "double")
    backend.named                  # True: a device was asked for (--device or ROTCLI_DEVICE)
    backend.for_rows(100)          # False unless named: 100 rows go through NumPy
    backend.sized(100).device      # 'numpy'

Nothing here imports numpy or pyopencl: deciding costs nothing at start-up.
"""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass, replace

from ..errors import RotcliError, RotcliUsageError

# Below this many rows in a whole job, the CLI converts with the NumPy reference unless a
# device is named: pyopencl's import, the context and a cached program's load (~0.15 s)
# cost more than the reference's math (1-3.5 us a row), and a job that small never waits
# for a kernel build.  Measured in benchmarks/e2e.py (docs/benchmarks.md).
SMALL_JOB_ROWS = 20_000


def small_job_rows() -> int:
    """SMALL_JOB_ROWS, or ``ROTCLI_SMALL_JOB_ROWS`` where set (0: always the device)."""
    v = os.environ.get("ROTCLI_SMALL_JOB_ROWS", "").strip()
    if not v:
        return SMALL_JOB_ROWS
    try:
        return max(0, int(v))
    except ValueError:
        raise RotcliUsageError(
            f"ROTCLI_SMALL_JOB_ROWS={v!r}: give a whole number of rows (0: always use the OpenCL device)"
        ) from None


@dataclass(frozen=True)
class Backend:
    """Where the math runs: the device asked for, the precision, the small-job rule and the
    NumPy fallback, in one frozen, picklable value.

    Parameters
    ----------
    device : str, optional
        As ``--device``: 'P:D', 'cpu', 'gpu', part of a name, or 'numpy' for the NumPy
        reference (None: ``ROTCLI_DEVICE``, else the default device).
    precision : {'auto', 'double', 'single'}, optional
        auto: double where the device has fp64.

    Attributes
    ----------
    named : bool
        Whether a device was asked for (``device`` or ``ROTCLI_DEVICE``): then it is always
        used, and a device that fails is an error instead of a fallback to NumPy.
    is_numpy : bool
        Whether the NumPy reference is asked for.

    Examples
    --------
    >>> import rotcli
    >>> b = rotcli.Backend("numpy", "double")
    >>> b.named, b.is_numpy
    (True, True)
    >>> rotcli.Converter(b).device_label
    'numpy (NumPy reference, no OpenCL)'
    >>> rotcli.Backend(None).sized(100).device   # a small job without a named device: NumPy
    'numpy'
    """

    device: str | None = None
    precision: str = "auto"

    @classmethod
    def of(cls, device=None, precision: str = "auto") -> "Backend":
        """``device`` itself where it is a Backend, else the Backend of ``device`` (as
        ``--device``) and ``precision``: what the functions that take either accept."""
        if isinstance(device, Backend):
            return device
        return cls(device, precision)

    @property
    def named(self) -> bool:
        """Whether a device was chosen (``device``, as --device, or ``ROTCLI_DEVICE``)."""
        return bool(str(self.device or "").strip() or os.environ.get("ROTCLI_DEVICE", "").strip())

    @property
    def is_numpy(self) -> bool:
        """Whether the NumPy reference is asked for ('numpy', as --device or ROTCLI_DEVICE):
        no OpenCL device is looked for."""
        wanted = str(self.device or "").strip() or os.environ.get("ROTCLI_DEVICE", "").strip()
        return wanted.lower() == "numpy"

    @property
    def key(self) -> tuple:
        """What a process-wide cache of devices is keyed on (``ROTCLI_DEVICE`` resolved)."""
        return (self.device if self.device is not None else os.environ.get("ROTCLI_DEVICE"), self.precision)

    def for_rows(self, rows: int | None) -> bool:
        """Whether a job of ``rows`` rows (None: not known to be small) starts the OpenCL
        device: a named device always; otherwise not below :func:`small_job_rows` (OpenCL's
        import, context and program load cost more than the math: docs/benchmarks.md)."""
        return rows is None or self.named or rows >= small_job_rows()

    def sized(self, rows: int | None) -> "Backend":
        """This backend for a job of ``rows`` rows: the NumPy reference where
        :meth:`for_rows` says no, else itself."""
        return self if self.for_rows(rows) else replace(self, device="numpy")

    def input_rows(self, src, batches):
        """(rows, batches): the whole input's row count where it is below small_job_rows()
        (else None), decided from the input alone, never from how it is chunked (issue 30:
        the first chunk of ``--chunk-rows 7`` looked like a big job, so the output's last
        digits depended on the chunk size).  Parquet: the row count in its metadata; text:
        chunks are read ahead until the threshold is reached or the input ends (at most
        small_job_rows() rows wait).  ``batches``: what to iterate instead of the ones given."""
        limit = small_job_rows()
        known = getattr(src, "num_rows", None)
        if known is not None:
            return (known if known < limit else None), batches
        head, rows = [], 0
        for batch in batches:
            head.append(batch)
            rows += batch.num_rows
            if rows >= limit:
                return None, itertools.chain(_handed_on(head), batches)
        return rows, _handed_on(head)

    def choose(self):
        """(Choice, notes, precision): the device asked for (engine/device.py), the notes
        it brings (NumPy fallback, the environment), and the precision it can run."""
        from .device import choose_device, environment_notes, resolve_precision

        choice = choose_device(self.device)
        notes = [choice.note] if choice.note else []
        if not choice.is_numpy:
            notes.extend(environment_notes())
        fp64 = True if choice.is_numpy else choice.info.fp64
        precision, warn = resolve_precision(self.precision, fp64)
        if warn:
            notes.append(warn)
        return choice, notes, precision

    def fallback_note(self, label: str, exc) -> str:
        """The NumPy fallback after the device ``label`` failed with ``exc`` (a kernel build,
        the context): the note that says so, or, where the device was asked for by name, the
        error (RotcliError)."""
        if self.named:
            raise RotcliError(f"{label}: {exc}; use --device numpy for the NumPy reference path") from None
        return f"note: {label}: {exc}; using the NumPy reference path instead"

    @staticmethod
    def context(choice, precision: str):
        """The OpenCL context of ``choice`` in ``precision`` (engine/context.py; RotcliError
        when it cannot be made)."""
        from .context import get_context

        return get_context(choice, precision)


def _handed_on(items: list):
    """Yield the items of ``items``, emptying the list as it goes: each batch read ahead is
    freed once it is written, not held to the end of the run (issue 29: peak memory)."""
    while items:
        yield items.pop(0)

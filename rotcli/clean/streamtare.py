"""``--tare`` alone (with ``--mark`` or not) in ``convert``, streamed (docs/clean.md).

The tare's mean needs the rows of its window before the first row can be written, and no
more: the batches wait until the time column has passed the window's END, with a valid
rotation of every group inside the window; then each group's tare (rotcli.clean.taring:
``tare_of`` of the rows read so far, which hold the whole window) applies to the waiting
batches and to every later batch as it comes (``apply_tare``, row by row).  The window's
mean is over the same rows, in the same order, as the whole track's, and the tare applies
row by row, so the output is byte-identical to reading the track whole, for every
``--chunk-rows``.  A window that ends after the track, or has no valid row, keeps the
batches waiting to the end of the track: then the whole track is there and its errors
(outside the track, no rows, naming the track's span) are the whole track's.
"""

from __future__ import annotations

import numpy as np

from ..io.budget import WholeFile
from .common import as_quats
from .taring import apply_tare, tare_of, spec_text


def only_tare(opts) -> bool:
    """Whether ``--tare`` is the only operation (``--mark`` aside): then it streams."""
    return opts.taring is not None and opts.limit is None and opts.fill is None and opts.smoothing is None


def _window_ready(held, start, end) -> bool:
    """Whether the waiting rows hold the whole window and a valid row of each group in it."""
    units = held[-1][1]
    if not (units.size and units[-1] > end):
        return False
    for g in range(len(held[0][2])):
        if not any(np.isfinite(qs[g][(u >= start) & (u <= end)]).all(axis=1).any() for _, u, qs in held):
            return False
    return True


def streamed_tare(stage, batches, progress, times_of):
    """(batch, each group's tared rotations, marks or None) of ``batches`` with ``stage``'s
    tare (rotcli.clean.files.ConvertStage); ``times_of(batch)``: the first batch's TrackTimes."""
    opts = stage.opts
    start, end, mode = opts.taring
    guard = WholeFile(stage.src, "convert " + opts.describe() + " (up to the window's end)",
                      "a --tare window near the track's start streams the rest of the file", upfront=False)
    times, held, inverses = None, [], None
    for batch in batches:
        if times is None:
            times = times_of(batch)
        units = times(batch)[1]
        qs = [as_quats(q)[0] for q in stage.tc.frame_quats(batch)]
        if progress is not None:
            progress.update(batch.num_rows)
        if inverses is not None:
            yield batch, [apply_tare(q, inv, mode) for q, inv in zip(qs, inverses)], stage._marks(qs)
            continue
        guard(batch)
        held.append((batch, units, qs))
        if _window_ready(held, start, end):
            inverses = _tares(stage, held)
            yield from _flush(stage, held, inverses, mode)
    if inverses is None and held:
        inverses = _tares(stage, held)
        yield from _flush(stage, held, inverses, mode)


def _tares(stage, held) -> list:
    """Each group's inverse tare from the waiting rows (and its note, as the whole track's)."""
    opts = stage.opts
    start, end, mode = opts.taring
    units = np.concatenate([u for _, u, _ in held])
    out = []
    for g, where in enumerate(stage.where):
        inv = tare_of(units, np.concatenate([qs[g] for _, _, qs in held]), (start, end), mode, up=opts.up)
        if stage.say is not None:
            option = "--post" if mode == "body" else "--pre"
            stage.say(f"note: {where}--tare {opts.tare}: the same tare on the recording's other files is "
                      f"{option} {spec_text(inv)}")
        out.append(inv)
    return out


def _flush(stage, held, inverses, mode):
    for batch, _, qs in held:
        yield batch, [apply_tare(q, inv, mode) for q, inv in zip(qs, inverses)], stage._marks(qs)
    held.clear()

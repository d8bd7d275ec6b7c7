"""Clean rotation tracks on the rotation group (docs/clean.md, issue #27): low-pass and
moving-mean smoothing, glitch rejection, gap filling with marks, means and tare.

Array-level functions on unit quaternions (w, x, y, z); the CLI options are CleanOptions (convert, resample) and mean_file.
"""

from . import meanfile
from .glitches import despike
from .gaps import MARKS, fill
from .filtering import lowpass
from .means import MovingMean, moving_mean, rotation_mean, track_means
from .taring import tare
from .options import CleanOptions


def __getattr__(name):
    if name in ("MeanJob", "mean_file"):  # the file-level verb (reads files; not at import)

        return getattr(meanfile, name)
    raise AttributeError(name)

__all__ = ["CleanOptions", "MeanJob", "mean_file", "MARKS", "MovingMean", "despike", "fill", "lowpass", "moving_mean", "rotation_mean", "tare",
           "track_means"]

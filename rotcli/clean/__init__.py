"""Clean rotation tracks on the rotation group (docs/clean.md, issue #27): low-pass and
moving-mean smoothing, glitch rejection, gap filling with marks, means and tare.

Array-level functions on unit quaternions (w, x, y, z); the CLI options come with #23.
"""

from .glitches import despike
from .gaps import MARKS, fill
from .filtering import lowpass
from .means import MovingMean, moving_mean, rotation_mean, track_means
from .taring import tare

__all__ = ["MARKS", "MovingMean", "despike", "fill", "lowpass", "moving_mean", "rotation_mean", "tare",
           "track_means"]

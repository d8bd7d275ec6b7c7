"""Clean rotation tracks on the rotation group (docs/clean.md, issue #27): low-pass and
moving-mean smoothing, glitch rejection, gap filling with marks, means and tare.

Array-level functions on unit quaternions (w, x, y, z); the CLI options come with #23.
"""

from .means import MovingMean, moving_mean, rotation_mean, track_means

__all__ = ["MovingMean", "moving_mean", "rotation_mean", "track_means"]

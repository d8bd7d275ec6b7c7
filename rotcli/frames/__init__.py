"""Frames (docs/frames.md): axis conventions, handedness, constant offsets, inversion.

:class:`Frame` folds ``--axes``, ``--pre``, ``--post`` and ``--invert`` into one constant
4x4 map of quaternions, which the conversion kernel and the NumPy reference apply in the
same pass as the conversion (reached through :class:`rotcli.Converter`'s ``frame=``).
``--relative-to`` works on two groups of a row, at table level:
:mod:`rotcli.conversion.relative`.
"""

from .constant import AXES_PRESETS, Frame, axes_matrix, parse_rotation

__all__ = ["AXES_PRESETS", "Frame", "axes_matrix", "parse_rotation"]

"""Position units: the factors to metres, what an exporter declares, and scaling.

TUM, KITTI and EuRoC hold metres (their documentation; EuRoC's header says [m]).  Qualisys
QTM's 6DOF TSV export is always in millimetres, and Motive's CSV says its unit in its first
line (``Length Units,Meters``); rotcli/io/textscan.py records both in the header.  Pose
output scales such positions to metres by itself (rotcli/io/poses.py); rotcli.skeleton's
``--position-scale``/``--position-unit`` use the same table and take over when given.
"""

from __future__ import annotations

POSITION_UNITS = {"mm": 0.001, "cm": 0.01, "m": 1.0, "in": 0.0254}


def scale_positions(col, factor: float):
    """``col`` (Arrow, any numeric type) x ``factor`` as float64.  A factor that is 1/N for a
    whole N (mm -> m: 0.001) divides by N, correctly rounded (0.001 itself is inexact)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    col = pc.cast(col, pa.float64())
    inv = 1.0 / factor
    if factor < 1.0 and inv == round(inv):
        return pc.divide(col, float(round(inv)))
    return pc.multiply(col, factor)


def declared_position_unit(source) -> str | None:
    """The unit the input's exporter declares for its positions (Qualisys: mm; Motive's
    ``Length Units``), or None: unknown, or the user scaled them (--position-scale/-unit)."""
    if getattr(source, "positions_scaled", False):
        return None
    return getattr(getattr(source, "header", None), "position_unit", None)

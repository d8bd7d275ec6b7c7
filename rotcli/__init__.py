"""rotcli: convert and resample rotation data on OpenCL devices.

The Python API (nothing heavy is imported until it is used)::

    import rotcli
    m = rotcli.convert(quats, "quat", "matrix")            # (n, 4) -> (n, 9)
    df2 = rotcli.convert_table(df, "quat:xyzw", "euler:ZYX:deg", columns=[["qx", "qy", "qz", "qw"]])
    q2 = rotcli.resample(times, quats, new_times, method="squad")
    f = rotcli.Frame.build(axes="unity-to-ros", pre=["euler:XYZ:deg=90,0,0"])   # docs/frames.md
    q3 = rotcli.convert(quats, "quat", "quat", frame=f)
    q4 = rotcli.lowpass(times, quats, cutoff=5.0, order=2)  # clean tracks: docs/clean.md
"""

__version__ = "0.1.0"

__all__ = [
    "convert",
    "convert_table",
    "resample",
    "resample_table",
    "parse_spec",
    "list_devices",
    "Converter",
    "Frame",
    "RotcliError",
    "lowpass",
    "moving_mean",
    "MovingMean",
    "despike",
    "fill",
    "rotation_mean",
    "track_means",
    "tare",
    "__version__",
]

_CLEAN = ("lowpass", "moving_mean", "MovingMean", "despike", "fill", "rotation_mean", "track_means", "tare")


def __getattr__(name):
    if name in ("convert", "convert_table"):
        from .conversion import tables

        return getattr(tables, name)
    if name == "Converter":
        from .conversion.arrays import Converter

        return Converter
    if name == "resample":
        from .resampling.arrays import resample

        return resample
    if name == "resample_table":
        from .resampling.tables import resample_table

        return resample_table
    if name == "Frame":
        from .frames import Frame

        return Frame
    if name == "parse_spec":
        from .specs import parse_spec

        return parse_spec
    if name == "list_devices":
        from .engine.device import list_devices

        return list_devices
    if name in _CLEAN:
        from . import clean

        return getattr(clean, name)
    if name == "RotcliError":
        from .errors import RotcliError

        return RotcliError
    raise AttributeError(f"module 'rotcli' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))

"""rotcli: convert and resample rotation data on OpenCL devices.

The Python API (nothing heavy is imported until it is used)::

    import rotcli
    m = rotcli.convert(quats, "quat", "matrix")            # (n, 4) -> (n, 9)
    df2 = rotcli.convert_table(df, "quat:xyzw", "euler:ZYX:deg", columns=[["qx", "qy", "qz", "qw"]])
    q2 = rotcli.resample(times, quats, new_times, method="squad")
    f = rotcli.Frame.build(axes="unity-to-ros", pre=["euler:XYZ:deg=90,0,0"])   # docs/frames.md
    q3 = rotcli.convert(quats, "quat", "quat", frame=f)
    rotcli.convert_file("in.csv", "poses.tum", rotcli.ConvertJob())        # any format to any
    rotcli.resample_file("walk.bvh", "walk30.bvh", rotcli.ResampleJob(rate=30))
    w = rotcli.angular_velocity(times, quats, frame="body")                 # docs/rates.md
    q4 = rotcli.integrate(times, gyro, frame="body", method="midpoint")
    res = rotcli.compare(t_ref, q_ref, t_est, q_est, align="world", delta="1s")  # docs/compare.md
    res.stats["angle"]["rmse"], res.alignment.options
    rotcli.compare_files("gt.txt:tum", "est.txt:tum", rotcli.CompareJob(align_positions="se3"))
    b = rotcli.read_bvh("walk.bvh")                          # docs/skeleton.md
    w = rotcli.forward_kinematics(b, end_sites=True)        # world rotations and positions
    q4 = rotcli.lowpass(times, quats, cutoff=5.0, order=2)  # clean tracks: docs/clean.md
"""

__version__ = "0.1.0"

__all__ = [
    "convert",
    "convert_table",
    "convert_file",
    "ConvertJob",
    "guess_file",
    "GuessJob",
    "resample_file",
    "ResampleJob",
    "resample",
    "resample_table",
    "parse_spec",
    "list_devices",
    "Converter",
    "Frame",
    "angular_velocity",
    "angular_acceleration",
    "integrate",
    "RateStream",
    "integrate_file",
    "IntegrateJob",
    "compare",
    "compare_files",
    "CompareJob",
    "estimate_time_offset",
    "align_rotations",
    "align_positions",
    "error_statistics",
    "RotcliError",
    "Skeleton",
    "Bvh",
    "read_bvh",
    "forward_kinematics",
    "inverse_kinematics",
    "rewrite_bvh_orders",
    "scale_bvh_positions",
    "bvh_to_table",
    "table_to_bvh",
    "lowpass",
    "moving_mean",
    "MovingMean",
    "despike",
    "fill",
    "rotation_mean",
    "track_means",
    "tare",
    "CleanOptions",
    "MeanJob",
    "mean_file",
    "__version__",
]

# rotcli name -> (module under rotcli.skeleton, its name): docs/skeleton.md
_SKELETON = {
    "Skeleton": ("hierarchy", "Skeleton"),
    "Bvh": ("hierarchy", "Bvh"),
    "read_bvh": ("hierarchy", "read_bvh"),
    "forward_kinematics": ("kinematics", "forward"),
    "inverse_kinematics": ("kinematics", "inverse"),
    "rewrite_bvh_orders": ("channels", "rewrite_orders"),
    "scale_bvh_positions": ("channels", "scale_positions"),
    "bvh_to_table": ("tables", "to_table"),
    "table_to_bvh": ("tables", "from_table"),
}

_CLEAN = ("lowpass", "moving_mean", "MovingMean", "despike", "fill", "rotation_mean", "track_means", "tare",
          "CleanOptions", "MeanJob", "mean_file")


def __getattr__(name):
    if name in ("convert", "convert_table"):
        from .conversion import tables

        return getattr(tables, name)
    if name in ("convert_file", "ConvertJob"):
        from .conversion import files

        return getattr(files, name)
    if name in ("guess_file", "GuessJob"):
        from .guessing import files as guess_files

        return getattr(guess_files, name)
    if name in ("resample_file", "ResampleJob"):
        from .resampling import files

        return getattr(files, name)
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
    if name in ("angular_velocity", "angular_acceleration", "integrate", "RateStream"):
        from . import rates

        return getattr(rates, name)
    if name in ("compare_files", "CompareJob"):
        from .comparison import files

        return getattr(files, name)
    if name in ("integrate_file", "IntegrateJob"):
        from .rates import integrate_file

        return getattr(integrate_file, name)
    if name in ("compare", "estimate_time_offset"):
        from .comparison import api

        return getattr(api, name)
    if name == "align_rotations":
        from .comparison.align import align_rotations

        return align_rotations
    if name == "align_positions":
        from .comparison.align import umeyama

        return umeyama
    if name == "error_statistics":
        from .comparison.metrics import statistics

        return statistics
    if name == "parse_spec":
        from .specs import parse_spec

        return parse_spec
    if name == "list_devices":
        from .engine.device import list_devices

        return list_devices
    if name in _SKELETON:
        import importlib

        mod, attr = _SKELETON[name]
        return getattr(importlib.import_module(f"rotcli.skeleton.{mod}"), attr)
    if name in _CLEAN:
        from . import clean

        return getattr(clean, name)
    if name == "RotcliError":
        from .errors import RotcliError

        return RotcliError
    raise AttributeError(f"module 'rotcli' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))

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
    rotcli.plot_file("walk.csv", "walk.svg", rotcli.PlotJob(shown="euler:ZYX:deg"))
    w = rotcli.angular_velocity(times, quats, frame="body")                 # docs/rates.md
    q4 = rotcli.integrate(times, gyro, frame="body", method="midpoint")
    res = rotcli.compare(t_ref, q_ref, t_est, q_est, align="world", delta="1s")  # docs/compare.md
    res.stats["angle"]["rmse"], res.alignment.options
    rotcli.compare_files("gt.txt:tum", "est.txt:tum", rotcli.CompareJob(align_positions="se3"))
    b = rotcli.read_bvh("walk.bvh")                          # docs/skeleton.md
    w = rotcli.forward_kinematics(b, end_sites=True)        # world rotations and positions
    q4 = rotcli.lowpass(times, quats, cutoff=5.0, order=2)  # clean tracks: docs/clean.md
"""

import importlib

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
    "TableResample",
    "parse_spec",
    "list_devices",
    "Converter",
    "Backend",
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
    "plot_file",
    "PlotJob",
    "__version__",
]

# rotcli name -> (the module it lives in, its name there); imported on first use, so that
# `import rotcli` stays cheap (tests/test_clean_means.py, tests/test_small_jobs.py).
_WHERE = {
    "convert": ("conversion.tables", "convert"),
    "convert_table": ("conversion.tables", "convert_table"),
    "convert_file": ("conversion.files", "convert_file"),
    "ConvertJob": ("conversion.files", "ConvertJob"),
    "Converter": ("conversion.arrays", "Converter"),
    "Backend": ("engine.backend", "Backend"),
    "resample": ("resampling.arrays", "resample"),
    "resample_table": ("resampling.tables", "resample_table"),
    "TableResample": ("resampling.table_options", "TableResample"),
    "resample_file": ("resampling.files", "resample_file"),
    "ResampleJob": ("resampling.files", "ResampleJob"),
    "guess_file": ("guessing.files", "guess_file"),
    "GuessJob": ("guessing.files", "GuessJob"),
    "Frame": ("frames", "Frame"),
    "angular_velocity": ("rates", "angular_velocity"),
    "angular_acceleration": ("rates", "angular_acceleration"),
    "integrate": ("rates", "integrate"),
    "RateStream": ("rates", "RateStream"),
    "integrate_file": ("rates.integrate_file", "integrate_file"),
    "IntegrateJob": ("rates.integrate_file", "IntegrateJob"),
    "compare": ("comparison.api", "compare"),
    "estimate_time_offset": ("comparison.api", "estimate_time_offset"),
    "compare_files": ("comparison.files", "compare_files"),
    "CompareJob": ("comparison.files", "CompareJob"),
    "align_rotations": ("comparison.align", "align_rotations"),
    "align_positions": ("comparison.align", "umeyama"),
    "error_statistics": ("comparison.metrics", "statistics"),
    "parse_spec": ("specs", "parse_spec"),
    "list_devices": ("engine.device", "list_devices"),
    "RotcliError": ("errors", "RotcliError"),
    "plot_file": ("plot.files", "plot_file"),
    "PlotJob": ("plot.files", "PlotJob"),
    # docs/skeleton.md
    "Skeleton": ("skeleton.hierarchy", "Skeleton"),
    "Bvh": ("skeleton.hierarchy", "Bvh"),
    "read_bvh": ("skeleton.hierarchy", "read_bvh"),
    "forward_kinematics": ("skeleton.kinematics", "forward"),
    "inverse_kinematics": ("skeleton.kinematics", "inverse"),
    "rewrite_bvh_orders": ("skeleton.channels", "rewrite_orders"),
    "scale_bvh_positions": ("skeleton.channels", "scale_positions"),
    "bvh_to_table": ("skeleton.tables", "to_table"),
    "table_to_bvh": ("skeleton.tables", "from_table"),
    # docs/clean.md
    **{name: ("clean", name) for name in ("lowpass", "moving_mean", "MovingMean", "despike", "fill",
                                          "rotation_mean", "track_means", "tare", "CleanOptions", "MeanJob",
                                          "mean_file")},
}


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module 'rotcli' has no attribute {name!r}")

    module, attr = _WHERE[name]
    return getattr(importlib.import_module(f"rotcli.{module}"), attr)


def __dir__():
    return sorted(set(globals()) | set(__all__))

"""`rotcli devices --build` (issue 33): progress off a terminal, the --relative-to
programs among those it builds, and the cheap count of programs not cached yet."""

from __future__ import annotations

import os

import pytest
from clirun import ROOT, run, run_process

STO = os.path.join(ROOT, "tests", "data", "opensense_quaternions_excerpt.sto")


def test_build_off_a_terminal_prints_a_line_every_tenth(opencl, monkeypatch):
    """Planted bug caught: progress printed only on a terminal (off one: the total alone)."""
    from rotcli.conversion.arrays import Converter
    from rotcli.engine import prebuild

    every = prebuild.programs(Converter(opencl.index, "double")._ctx)
    # 20 of them (cached after the first run): a line after each 2, none twice
    monkeypatch.setattr(prebuild, "programs", lambda ctx: every[:20])
    res = run(["devices", "--build", "--device", opencl.index, "--precision", "double"])
    assert res.code == 0, res.err
    lines = [ln for ln in res.err.splitlines() if ln.startswith("building OpenCL programs")]
    assert [ln.split(": ")[1].split(" ")[0] for ln in lines] == [f"{i}/20" for i in range(2, 21, 2)], res.err
    assert "\r" not in res.err
    assert f"built 20 OpenCL programs for {opencl.index}" in res.text


def test_report_points_cover_short_and_long_lists():
    from rotcli.cli.devices import _report_points

    assert _report_points(1) == {1}
    assert _report_points(7) == set(range(1, 8))
    assert _report_points(73) == {8, 16, 24, 32, 40, 48, 56, 64, 72, 73}


def test_relative_to_asks_only_for_programs_devices_build_builds(opencl, monkeypatch):
    """Every program a --relative-to convert (and resample) asks for is in the list of
    `devices --build`.  Planted bug caught: the list without the relative programs (#29)."""
    from rotcli.engine import context as context_mod
    from rotcli.engine import prebuild

    asked = []
    kernel = context_mod.DeviceContext.kernel

    def recording(self, program_name, kernel_name, vector_width=None, defines=(), label=None):
        vw = self.vector_width if vector_width is None else vector_width
        asked.append((self.precision, program_name, vw, tuple(defines)))
        return kernel(self, program_name, kernel_name, vector_width, defines, label)

    monkeypatch.setattr(context_mod, "_contexts", {})  # fresh contexts: nothing memoised
    monkeypatch.setattr(context_mod.DeviceContext, "kernel", recording)
    dev = ["--device", opencl.index, "--precision", "double"]
    for to in ("euler:ZXY:deg", "quat", "matrix", "rotvec"):
        r = run(["convert", STO, "-o", "-", "--to", to, "--relative-to", "pelvis_imu", *dev])
        assert r.code == 0, r.err
    r = run(["resample", STO, "--rate", "50", "-o", "-", "--to", "6d", "--relative-to", "pelvis_imu", *dev])
    assert r.code == 0, r.err
    assert any("-DONLY_REL_OUT" in " ".join(a[3]) for a in asked)
    ctx = next(iter(context_mod._contexts.values()))
    listed = {("double", p.source, p.vector_width or ctx.vector_width, tuple(p.defines))
              for p in prebuild.programs(ctx)}
    assert set(asked) <= listed, sorted(set(asked) - listed)


def test_after_devices_build_a_relative_convert_compiles_nothing(opencl, tmp_path):
    """In fresh processes on the suite's cache (warm after its first run: about 3 s)."""
    dev = ["--device", opencl.index, "--precision", "double"]
    built = run_process(["devices", "--build", *dev], timeout=1800)
    assert built.code == 0, built.err
    out = tmp_path / "joints.csv"
    r = run_process(["convert", STO, "-o", out, "--to", "euler:ZXY:deg", "--relative-to", "pelvis_imu", *dev])
    assert r.code == 0, r.err
    assert "building the OpenCL kernel" not in r.err and out.exists()


def test_uncached_counts_without_building(opencl, tmp_path, monkeypatch):
    """A fresh cache holds none of the programs; one build stores its binary at once (the
    count drops by one) and compiles nothing else.  Planted bug caught: is_cached looking
    only at the programs built in this process."""
    from rotcli.engine import prebuild
    from rotcli.engine.context import DeviceContext
    from rotcli.engine.device import choose_device

    monkeypatch.setenv("ROTCLI_CACHE_DIR", str(tmp_path / "cache"))
    ctx = DeviceContext(choose_device(opencl.index), "double")
    refs = prebuild.programs(ctx)
    assert prebuild.uncached(ctx) == refs
    quat = next(r for r in refs if r.kernel == "convert_0_0")
    ctx.kernel_of(quat)
    assert prebuild.uncached(ctx) == [r for r in refs if r != quat]
    assert len(list((tmp_path / "cache").rglob("programs/*.bin"))) == 1
    ctx2 = DeviceContext(choose_device(opencl.index), "double")  # a later process, as it were
    assert quat not in prebuild.uncached(ctx2)


def test_the_test_runs_first_line_counts_a_cold_cache(opencl, tmp_path, monkeypatch):
    """tests/cachenote.py on an empty cache: every program of both precisions, the time
    it adds, and the folder.  Planted bug caught: is_cached true for any program with a
    cache path (the file not looked at)."""
    from cachenote import SECONDS_PER_PROGRAM, cache_line
    from rotcli.engine import context as context_mod
    from rotcli.engine import prebuild

    monkeypatch.setattr(context_mod, "_contexts", {})  # contexts of no built program
    monkeypatch.setenv("ROTCLI_CACHE_DIR", str(tmp_path))
    line, todo = cache_line(str(tmp_path), opencl.index)
    ctxs = list(context_mod._contexts.values())
    total = sum(len(prebuild.programs(c)) for c in ctxs)
    assert todo == total and len(ctxs) in (1, 2)
    assert f"rotcli kernel cache {tmp_path} ({opencl.index}, double" in line
    assert f"{total} of the {total} programs" in line
    assert f"about {total * SECONDS_PER_PROGRAM / 60:.0f} min more than a warm run" in line
    assert cache_line(str(tmp_path), None) == (
        f"rotcli kernel cache {tmp_path}: no OpenCL device, the OpenCL tests skip", 0)


@pytest.mark.parametrize("to", ["quat", "quat:xyzw", "matrix:col", "euler:zyx:deg", "axisangle", "rotvec:deg",
                                "mrp", "gibbs", "6d"])
def test_relative_to_into_every_output_kind(conv, to):
    """ref^-1 . g into every output kind (one --relative-to program each), against scipy;
    in both precisions, so one cold test run leaves every program of `devices --build`
    cached (the run's first line then says nothing more is to compile)."""
    import numpy as np
    import pyarrow as pa
    from conftest import tol
    from oracle import angular_error, random_rotations

    import rotcli
    from rotcli.specs import parse_spec

    n = 2000
    rots = {"ref": random_rotations(n, 21), "thigh": random_rotations(n, 22)}
    cols, data = [], []
    for pre, r in rots.items():
        q = r.as_quat(scalar_first=True)
        for j, s in enumerate("wxyz"):
            cols.append(f"{pre}_q{s}")
            data.append(pa.array(q[:, j]))
    out = rotcli.convert_table(pa.table(data, names=cols), to=to, converter=conv, relative_to="ref")
    spec = parse_spec(to)
    for pre, want in (("thigh", rots["ref"].inv() * rots["thigh"]), ("ref", rots["ref"])):
        got = np.stack([out.column(c).to_numpy() for c in out.column_names if c.startswith(pre + "_")], axis=1)
        assert got.shape == (n, spec.ncols)
        err = angular_error(spec, got, want)
        assert np.nanmax(err) <= tol(conv), (pre, np.nanmax(err))
        assert not np.isnan(err).any()

"""The vector widths a device computes right (rotcli/engine/widths.py, width_probe.py).

Found on a 2-core AMD EPYC with AVX-512 (PoCL 3.0 compiles for znver3 and links its AVX-512
kernel library): at 8 doubles or 16 floats a row block, every status byte of a conversion
came back as garbage (rows flagged invalid at exit 0) and a float16 kernel crashed the
process.  The suite's conversion and resampling tests catch that on such a machine (planted
bug: ``widest_sound`` returning ``want`` gave 106 failures in tests/test_convert_pairs.py
and the resampling tests there); these tests check the probe's decisions themselves on any
machine, with a driver that lies planted in the child's output.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from conftest import get_converter
from rotcli.engine import width_probe, widths


def _fake_run(monkeypatch, outputs):
    """Make each probe child print the next of ``outputs`` ((stdout, returncode) pairs) and
    record the widths it was asked about."""
    asked = []

    def run(args, **_):
        asked.append([int(a) for a in args[5:]])
        out, rc = outputs[len(asked) - 1]
        if rc == "hung":
            raise subprocess.TimeoutExpired(args, widths._TIMEOUT_S, output=out.encode() or None)
        return subprocess.CompletedProcess(args, rc, out.encode(), b"")

    monkeypatch.setattr(widths.subprocess, "run", run)
    return asked


class _Dev:
    name, version, driver_version = "fake", "OpenCL 3.0 fake", "1"

    class platform:  # noqa: N801 - the attribute pyopencl's device has
        version = "fake platform"


@pytest.fixture
def fake_device(monkeypatch, tmp_path):
    """A device the probe finds at (0, 0), and an empty verdict cache."""
    dev = _Dev()

    class _Platform:
        @staticmethod
        def get_devices():
            return [dev]

    import pyopencl

    monkeypatch.setattr(pyopencl, "get_platforms", lambda: [_Platform()])
    monkeypatch.setattr(widths, "_checked", {})
    monkeypatch.setattr(widths, "kernel_cache_dir", lambda: (tmp_path, None))

    class _Context:
        devices = [dev]

    return _Context()


@pytest.mark.parametrize(
    "outputs, want, width, asked",
    [
        ([("ok 16\n", 0)], 16, 16, [[16]]),  # the common case: one child, one width
        ([("bad 16\n", 0), ("ok 2\nok 4\nbad 8\n", 0)], 16, 4, [[16], [2, 4, 8]]),
        # the second child crashed (a signal) at 8, after 2 and 4 agreed
        ([("bad 16\n", 0), ("ok 2\nok 4\n", -11)], 16, 4, [[16], [2, 4, 8]]),
        ([("", -11), ("", -11)], 8, 1, [[8], [2, 4]]),  # crashed at once: no width is sound
        ([("bad 2\n", 0)], 2, 1, [[2]]),
        # a child that hangs at a width: killed at the timeout, that width unsound, kept
        ([("", "hung"), ("ok 2\n", "hung")], 8, 2, [[8], [2, 4]]),
    ],
)
def test_the_widest_width_before_the_first_wrong_one(monkeypatch, fake_device, outputs, want, width, asked):
    seen = _fake_run(monkeypatch, outputs)
    assert widths.widest_sound(fake_device, "double", want) == width
    assert seen == asked
    # the verdict is kept: a second process reads it and starts no child
    monkeypatch.setattr(widths, "_checked", {})
    _fake_run(monkeypatch, [])
    assert widths.widest_sound(fake_device, "double", want) == width


def test_a_probe_that_says_nothing_is_not_kept(monkeypatch, fake_device):
    """A child that cannot run (no line, a plain exit) gives 1 row a work-item for this run,
    and the next run asks again."""
    _fake_run(monkeypatch, [("", 1)])
    assert widths.widest_sound(fake_device, "single", 16) == 1
    monkeypatch.setattr(widths, "_checked", {})
    seen = _fake_run(monkeypatch, [("ok 16\n", 0)])
    assert widths.widest_sound(fake_device, "single", 16) == 16
    assert seen == [[16]]


def test_a_damaged_verdict_is_probed_again(monkeypatch, fake_device, tmp_path):
    _fake_run(monkeypatch, [("ok 8\n", 0)])
    assert widths.widest_sound(fake_device, "double", 8) == 8
    (verdict,) = (tmp_path / "programs").glob("width-*.txt")
    for damage in ("", "16\n", "3\n", "x\n"):  # empty, wider than asked, not a power of 2
        verdict.write_text(damage)
        monkeypatch.setattr(widths, "_checked", {})
        seen = _fake_run(monkeypatch, [("bad 8\n", 0), ("ok 2\nbad 4\n", 0)])
        assert widths.widest_sound(fake_device, "double", 8) == 2
        assert seen == [[8], [2, 4]]
        assert verdict.read_text() == "2\n"


def test_width_one_needs_no_probe(monkeypatch, fake_device):
    _fake_run(monkeypatch, [])  # any child would fail: none may start
    assert widths.widest_sound(fake_device, "double", 1) == 1


def test_lanes_agree_catches_one_wrong_lane_or_status_byte():
    rng = np.random.default_rng(1)
    values = rng.normal(size=(6, 64))
    status = rng.integers(0, 8, size=64).astype(np.uint8)
    ref = (values, status)
    assert width_probe.lanes_agree((values * (1 + 1e-15), status.copy()), ref, "double")
    bad = values.copy()
    bad[3, 41] += 1e-9
    assert not width_probe.lanes_agree((bad, status), ref, "double")
    nan = values.copy()
    nan[0, 0] = np.nan
    assert not width_probe.lanes_agree((nan, status), ref, "double")
    flipped = status.copy()
    flipped[7] ^= 1
    assert not width_probe.lanes_agree((values, flipped), ref, "double")


@pytest.mark.parametrize("precision", ["double", "single"])
def test_this_devices_widths_pass_the_probe(precision):
    """The real device: the widths a context uses are ones the probe's child found right,
    and the probe agrees with its one-row build there (the child, as rotcli runs it)."""
    conv = get_converter("opencl", precision)
    ctx = conv._ctx
    assert ctx.convert_vector_width <= ctx.sound_width and ctx.vector_width <= ctx.sound_width
    if ctx.sound_width > 1:
        width, final = widths._run_probe(_where(ctx), precision, [ctx.sound_width])
        assert (width, final) == (ctx.sound_width, True)


def _where(ctx):
    import pyopencl as cl

    dev = ctx.context.devices[0]
    for p, platform in enumerate(cl.get_platforms()):
        for d, other in enumerate(platform.get_devices()):
            if other == dev:
                return p, d
    raise AssertionError("the context's device is not listed")


def test_the_four_lane_means_kernel_runs_only_where_four_lanes_are_sound(monkeypatch):
    """kernels/clean.cl's window_means fixes four rows a work-item in its source: on a device
    whose built-ins get 4 lanes wrong, the moving means take NumPy's path (the same means),
    and the kernel is never launched.  Planted bug: _context ignoring computes_width fails it.
    """
    import rotcli
    from rotcli.clean import means
    from rotcli.engine import clean as engine_clean

    conv = get_converter("opencl", "double")
    ctx = conv._ctx
    assert means._context(None, conv) is ctx  # four lanes are sound here (or the probe says so)
    launches = []
    real = engine_clean.window_means_cl
    monkeypatch.setattr(engine_clean, "window_means_cl", lambda *a, **k: launches.append(1) or real(*a, **k))
    rng = np.random.default_rng(4)
    n = 70_000  # above the chunk floor
    t = np.arange(n) / 100.0
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    on_device = rotcli.moving_mean(t, q, "mean", 5, converter=conv)
    assert launches
    monkeypatch.setattr(type(ctx), "computes_width", lambda self, width: width < engine_clean.MEANS_LANES)
    launches.clear()
    assert means._context(None, conv) is None
    fallback = rotcli.moving_mean(t, q, "mean", 5, converter=conv)
    assert launches == []
    assert np.array_equal(fallback, rotcli.moving_mean(t, q, "mean", 5))  # NumPy's, bitwise
    assert np.array_equal(fallback, on_device)  # the box means are the same bits on both paths

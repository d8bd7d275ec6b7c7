"""rotcli's cache of compiled program binaries (engine/program.py): the first build stores
the binary with its checksum, later ones load it; a damaged or unusable entry is rebuilt from
source, and an unwritable cache only costs speed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rotcli.conversion.arrays import Converter
from rotcli.engine import context as context_mod
from rotcli.engine import program as program_mod
from rotcli.engine.device import list_devices
from rotcli.specs import parse_spec

Q = Rotation.random(1000, random_state=7).as_quat(scalar_first=True)
WANT = Rotation.from_quat(Q, scalar_first=True).as_matrix().reshape(-1, 9)


@pytest.fixture
def opencl(monkeypatch, tmp_path):
    devs = list_devices()
    if not devs:
        pytest.skip("no OpenCL device on this machine")
    monkeypatch.setenv("ROTCLI_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("ROTCLI_DEVICE", raising=False)
    return next(d for d in devs if d.default)


class Spy:
    def __init__(self, monkeypatch):
        self.loaded = []
        real = program_mod._from_binary_cache

        def spy(*args):
            prog = real(*args)
            self.loaded.append(prog is not None)
            return prog

        monkeypatch.setattr(program_mod, "_from_binary_cache", spy)


def fresh_process_convert(monkeypatch, device):
    """Convert as a new process would: no context or program kept from before."""
    monkeypatch.setattr(context_mod, "_contexts", {})
    monkeypatch.setattr(program_mod, "_programs", {})
    conv = Converter(device.index, "double")
    assert conv.device_label != "numpy"
    return conv.convert_array(Q, parse_spec("quat"), parse_spec("matrix")).values


def entries(tmp_path):
    folder = tmp_path / "cache" / "programs"
    return sorted(folder.glob("*.bin")) if folder.exists() else []


def test_binary_stored_at_first_build_then_loaded(monkeypatch, tmp_path, opencl):
    """Issue 33: one cold run leaves the cache warm.  Planted bug caught: storing only an
    empty marker at the first build (rotcli 0.1.0) fails the size check below."""
    spy = Spy(monkeypatch)
    got = fresh_process_convert(monkeypatch, opencl)
    assert np.abs(got - WANT).max() < 1e-14
    (entry,) = entries(tmp_path)
    assert entry.stat().st_size > 0  # first build: the binary itself, not a marker

    got = fresh_process_convert(monkeypatch, opencl)
    assert np.abs(got - WANT).max() < 1e-14
    assert entries(tmp_path) == [entry]
    assert spy.loaded == [False, True]  # the second process loads, no compile
    assert not list((tmp_path / "cache" / "programs").glob(".tmp-*"))


def test_old_empty_marker_is_replaced_by_the_binary(monkeypatch, tmp_path, opencl):
    fresh_process_convert(monkeypatch, opencl)
    (entry,) = entries(tmp_path)
    entry.write_bytes(b"")  # what rotcli 0.1.0 left after a first build
    spy = Spy(monkeypatch)
    got = fresh_process_convert(monkeypatch, opencl)
    assert np.abs(got - WANT).max() < 1e-14
    assert spy.loaded == [False]
    (again,) = entries(tmp_path)
    assert again == entry and again.stat().st_size > 0


def test_damaged_entry_is_rebuilt_from_source(monkeypatch, tmp_path, opencl):
    fresh_process_convert(monkeypatch, opencl)
    (entry,) = entries(tmp_path)
    entry.write_bytes(b"\x7fELF not a program binary at all" * 100)
    spy = Spy(monkeypatch)
    got = fresh_process_convert(monkeypatch, opencl)
    assert np.abs(got - WANT).max() < 1e-14
    assert spy.loaded == [False]
    (again,) = entries(tmp_path)  # the damaged entry is gone: the build stored a good one
    assert again == entry and again.stat().st_size > 0
    assert fresh_process_convert(monkeypatch, opencl) is not None and spy.loaded == [False, True]


def test_entry_is_per_build_options(monkeypatch, tmp_path, opencl):
    fresh_process_convert(monkeypatch, opencl)
    monkeypatch.setattr(context_mod, "_contexts", {})
    monkeypatch.setattr(program_mod, "_programs", {})
    conv = Converter(opencl.index, "double")
    conv.convert_array(Q, parse_spec("quat"), parse_spec("rotvec"))
    if conv.precision == "double":
        conv1 = Converter(opencl.index, "single")
        if conv1.precision == "single":
            conv1.convert_array(Q, parse_spec("quat"), parse_spec("matrix"))
            assert len(entries(tmp_path)) == 3
            return
    assert len(entries(tmp_path)) == 2


def test_unwritable_cache_still_converts(monkeypatch, tmp_path, opencl):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("ROTCLI_CACHE_DIR", str(blocker / "cache"))
    for _ in range(3):
        got = fresh_process_convert(monkeypatch, opencl)
        assert np.abs(got - WANT).max() < 1e-14

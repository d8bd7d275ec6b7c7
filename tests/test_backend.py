"""rotcli.Backend (issue 23): the one place that decides the device, the precision, the NumPy
fallback and the small-job rule; Converter and the resampler take one."""

from __future__ import annotations

import os
import pickle
import re

import numpy as np
import pytest

import rotcli
from rotcli.engine.backend import SMALL_JOB_ROWS, Backend, small_job_rows

ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "rotcli")


def test_backend_is_exported_frozen_and_picklable():
    assert rotcli.Backend is Backend
    b = Backend("numpy", "double")
    assert pickle.loads(pickle.dumps(b)) == b
    with pytest.raises(Exception):
        b.device = "0:0"
    assert rotcli.ConvertJob(device="numpy", precision="single").backend == Backend("numpy", "single")


def test_named_reads_the_option_then_the_environment(monkeypatch):
    monkeypatch.delenv("ROTCLI_DEVICE", raising=False)
    assert not Backend().named and not Backend("  ").named and Backend("numpy").named
    monkeypatch.setenv("ROTCLI_DEVICE", "numpy")
    assert Backend().named
    assert Backend().key == ("numpy", "auto")


def test_small_job_rule(monkeypatch):
    """Planted bug: for_rows comparing with `>` instead of `>=` fails the threshold case."""
    monkeypatch.delenv("ROTCLI_DEVICE", raising=False)
    monkeypatch.delenv("ROTCLI_SMALL_JOB_ROWS", raising=False)
    assert small_job_rows() == SMALL_JOB_ROWS == 20_000
    b = Backend(None, "double")
    assert b.for_rows(None) and b.for_rows(20_000) and not b.for_rows(19_999)
    assert b.sized(100) == Backend("numpy", "double") and b.sized(None) is b
    assert Backend("0:0").sized(5) == Backend("0:0")  # a named device is always used
    monkeypatch.setenv("ROTCLI_SMALL_JOB_ROWS", "0")
    assert b.for_rows(0)
    monkeypatch.setenv("ROTCLI_SMALL_JOB_ROWS", "lots")
    with pytest.raises(rotcli.RotcliError, match=r"^ROTCLI_SMALL_JOB_ROWS='lots'"):
        b.for_rows(5)


class _Src:
    num_rows = None


class _Batch:
    def __init__(self, n):
        self.num_rows = n


def test_input_rows_reads_ahead_only_to_the_threshold(monkeypatch):
    monkeypatch.setenv("ROTCLI_SMALL_JOB_ROWS", "10")
    rows, batches = Backend().input_rows(_Src(), iter([_Batch(3), _Batch(3)]))
    assert rows == 6 and [b.num_rows for b in batches] == [3, 3]
    rows, batches = Backend().input_rows(_Src(), iter([_Batch(7), _Batch(7), _Batch(1)]))
    assert rows is None and [b.num_rows for b in batches] == [7, 7, 1]


def test_converter_takes_a_backend_or_the_old_arguments():
    a = rotcli.Converter(Backend("numpy", "single"))
    b = rotcli.Converter("numpy", "single")
    assert a.backend == b.backend == Backend("numpy", "single")
    assert a.precision == b.precision == "single" and a.explicit and a.choice.is_numpy
    q = np.array([[0.9, 0.1, -0.3, 0.2]] * 3)
    assert np.array_equal(a.convert_array(q, "quat", "matrix").values, b.convert_array(q, "quat", "matrix").values)


def test_resample_takes_a_backend():
    t = np.arange(5.0)
    q = np.tile([1.0, 0, 0, 0], (5, 1))
    q[:, 1] = np.linspace(0, 0.5, 5)
    got = rotcli.resample(t, q, [0.5, 2.5], device=Backend("numpy", "double"))
    want = rotcli.resample(t, q, [0.5, 2.5], device="numpy", precision="double")
    assert np.array_equal(got, want)


def test_no_other_module_decides():
    """The environment variables of the rule are read in engine/ only (backend.py; device.py
    resolves ROTCLI_DEVICE to a device).  Planted bug: conversion/arrays.py reading
    ROTCLI_SMALL_JOB_ROWS again fails this."""
    bad = []
    for dirpath, _, files in os.walk(ROOT):
        for f in files:
            if f.endswith(".py"):
                path = os.path.join(dirpath, f)
                rel = os.path.relpath(path, ROOT).replace(os.sep, "/")
                text = open(path, encoding="utf-8").read()
                if re.search(r"environ(?:\.get)?\(?\[?[\"']ROTCLI_(?:DEVICE|SMALL_JOB_ROWS)", text) and \
                        rel not in ("engine/backend.py", "engine/device.py"):
                    bad.append(rel)
                if re.search(r"\bdevice_named\(|\bsmall_job_rows\(", text) and not rel.startswith("engine/") \
                        and rel != "skeleton/files.py":
                    bad.append(rel)
    assert bad == []


def test_the_numpy_fallback_is_the_backends(monkeypatch):
    """A failed device falls back to NumPy with a note, unless it was named (then an error).
    Planted bug: fallback_note testing `self.device` instead of `named` lets ROTCLI_DEVICE's
    device fall back silently and fails the last case."""
    monkeypatch.delenv("ROTCLI_DEVICE", raising=False)
    assert Backend().fallback_note("0:0 X", "boom") == "note: 0:0 X: boom; using the NumPy reference path instead"
    with pytest.raises(rotcli.RotcliError, match=r"^0:0 X: boom; use --device numpy for the NumPy reference path$"):
        Backend("0:0").fallback_note("0:0 X", "boom")
    monkeypatch.setenv("ROTCLI_DEVICE", "0:0")
    with pytest.raises(rotcli.RotcliError):
        Backend().fallback_note("0:0 X", "boom")


def test_is_numpy(monkeypatch):
    monkeypatch.delenv("ROTCLI_DEVICE", raising=False)
    assert Backend("numpy").is_numpy and Backend(" NumPy ").is_numpy
    assert not Backend().is_numpy and not Backend("0:0").is_numpy
    monkeypatch.setenv("ROTCLI_DEVICE", "numpy")
    assert Backend().is_numpy and not Backend("0:0").is_numpy

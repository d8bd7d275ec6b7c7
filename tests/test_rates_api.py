"""rotcli.rates' public API: exported names, runnable docstring examples, a cheap import."""

from __future__ import annotations

import doctest
import subprocess
import sys

import pytest

import rotcli


@pytest.mark.parametrize("name", ["rotcli.rates.arrays", "rotcli.rates.integration", "rotcli.rates.samples"])
def test_docstring_examples_run(name):
    import importlib

    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0 and res.failed == 0


def test_exported_from_rotcli():
    for name in ("angular_velocity", "angular_acceleration", "integrate", "RateStream"):
        assert name in rotcli.__all__ and callable(getattr(rotcli, name))
        assert getattr(rotcli, name).__doc__


def test_import_stays_cheap():
    """Importing rotcli and touching the rates API loads neither pyopencl nor pandas."""
    code = ("import sys, rotcli; rotcli.angular_velocity; rotcli.integrate; "
            "print('pyopencl' in sys.modules, 'pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]

"""One pick_time (issue 23): rotcli/io/timecols.py holds the rule that resample, rates, clean,
mean, compare, guess, plot and `rotcli info` use to find the time column and its unit."""

from __future__ import annotations

import os
import re

import numpy as np
import pyarrow as pa
import pytest

import rotcli
from rotcli.io.timecols import ColumnView, pick_time

ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "rotcli")


def _table():
    # 'stamp' (whole seconds, repeating) beside 'time_ns' (increasing): the increasing one wins
    n = 300
    t_ns = (np.arange(n, dtype=np.int64) * 10_000_000) + 1_600_000_000_000_000_000
    return pa.table({"stamp": pa.array(t_ns // 10**9), "time_ns": pa.array(t_ns),
                     "v": pa.array(np.linspace(0, 1, n))})


def test_one_function():
    from rotcli.resampling import files

    assert files.pick_time is pick_time


def test_the_rule_and_its_view():
    """A table and a ColumnView over its columns give the same answer (plot and info read
    through the view).  Planted bug: choose() ranking by name before the increasing share picks
    'stamp' and fails this."""
    table = _table()
    heard = []
    label, unit, tv = pick_time(table, None, "f.csv", None, None, heard.append)
    assert (label, unit, tv.kind) == ("time_ns", "ns", "number")
    assert heard == ["f.csv: time column time_ns (ns: unit from the name)"]
    view = ColumnView(table.column_names, table.column)
    assert pick_time(view, None, "f.csv")[:2] == ("time_ns", "ns")
    assert pick_time(table, None, "f.csv", "us")[1] == "us"  # --time-unit first
    assert pick_time(table, "v", "f.csv", None, "ms")[1] == "ms"  # then the format's own
    with pytest.raises(rotcli.RotcliError, match=r"^f.csv: no time column recognised \(see `rotcli info`\); "
                                                 r"give --time COL$"):
        pick_time(pa.table({"v": [1.0, 2.0]}), None, "f.csv")


def test_nothing_else_chooses():
    """`choose(` (the values' ranking) is called by pick_time only, and by `--times FILE`'s
    column default (resampling/files.py read_times) which falls back to the first column
    (engine/backend.py has a method of that name)."""
    bad = []
    for dirpath, _, files in os.walk(ROOT):
        for f in files:
            if f.endswith(".py"):
                rel = os.path.relpath(os.path.join(dirpath, f), ROOT).replace(os.sep, "/")
                text = open(os.path.join(dirpath, f), encoding="utf-8").read()
                n = len(re.findall(r"(?<![\w.])choose\(", text))
                allowed = {"io/timecols.py": 2, "resampling/files.py": 1, "engine/backend.py": 1}.get(rel, 0)
                if n > allowed:
                    bad.append((rel, n))
    assert bad == []

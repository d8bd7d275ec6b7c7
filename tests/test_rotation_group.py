"""rotcli.io.RotationGroup (issue 23): the one named type for a rotation group (columns, spec,
prefix, output spec and names), and io/columns.py find_groups the one group finder."""

from __future__ import annotations

import os
import pickle
import re

import numpy as np
import pyarrow as pa
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.io import RotationGroup, find_groups
from rotcli.io.columns import TableColumns
from rotcli.resampling.groupplan import plan_groups
from rotcli.specs import parse_spec

ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "rotcli")
QUAT = parse_spec("quat")


def test_group_is_frozen_picklable_and_planned():
    g = RotationGroup(["qw", "qx", "qy", "qz"], QUAT, "")
    assert g.columns == ("qw", "qx", "qy", "qz") and g.out_names is None
    assert pickle.loads(pickle.dumps(g)) == g
    with pytest.raises(Exception):
        g.prefix = "x"
    p = g.planned(parse_spec("euler:ZYX:deg"), ["y", "p", "r"])
    assert p.out_names == ("y", "p", "r") and p.columns == g.columns and g.out_spec is None
    assert RotationGroup(("a", None, "c"), parse_spec("euler:ZYX"), "").label == "a,c"


def test_resample_plans_are_groups_from_tuples_or_groups():
    names = ["t", "qw", "qx", "qy", "qz"]
    by_tuple = plan_groups(names, [(["qw", "qx", "qy", "qz"], "quat")], parse_spec("rotvec"), None, "t")
    by_group = plan_groups(names, [RotationGroup(("qw", "qx", "qy", "qz"), QUAT, "q")], parse_spec("rotvec"),
                           None, "t")
    found = plan_groups(names, None, parse_spec("rotvec"), None, "t")
    for plans in (by_tuple, by_group, found):
        (g,) = plans.groups
        assert isinstance(g, RotationGroup) and g.out_spec == parse_spec("rotvec")
        assert g.columns == ("qw", "qx", "qy", "qz") and len(g.out_names) == 3
    assert by_group.groups[0].out_names == tuple("q" + s for s in parse_spec("rotvec").default_suffixes())


def test_table_api_goes_through_find_groups():
    """convert_table and resample_table find their groups with find_groups: the same groups and
    the same messages as before (the explicit columns' 'table: ...', discovery's 'input: ...'),
    and the numbers against scipy."""
    q = Rotation.random(6, random_state=4).as_quat(scalar_first=True)
    table = pa.Table.from_arrays([pa.array(np.arange(6.0))] + [pa.array(q[:, i]) for i in range(4)],
                                 names=["t", "qw", "qx", "qy", "qz"])
    out = rotcli.convert_table(table, to="matrix", device="numpy")
    want = Rotation.from_quat(q, scalar_first=True).as_matrix().reshape(6, 9)
    got = np.column_stack([out.column(c).to_numpy() for c in out.column_names[1:]])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    with pytest.raises(rotcli.RotcliError, match=r"^table: no column 'w'; did you mean"):
        rotcli.convert_table(table, from_="quat", to="matrix", columns=[["w", "qx", "qy", "qz"]], device="numpy")
    bare = table.rename_columns(["t", "a", "b", "c", "d"])
    with pytest.raises(rotcli.RotcliError, match=r"^input: no rotation columns recognised among t, a, b"):
        rotcli.convert_table(bare, to="matrix", device="numpy")
    with pytest.raises(rotcli.RotcliError, match=r"^input: no rotation columns recognised among a, b"):
        rotcli.resample_table(bare, "t", rate=2, device="numpy")


def test_table_columns_is_a_source_for_find_groups():
    src = TableColumns(["t", "w", "x", "y", "z"], "table")
    (g,) = find_groups(src, [["w", "x", "y", "z"]], QUAT, tell=False)
    assert g == RotationGroup(("w", "x", "y", "z"), QUAT, g.prefix)
    with pytest.raises(rotcli.RotcliError, match=r"^table: no column 'v'"):
        find_groups(src, [["v", "x", "y", "z"]], QUAT)


def test_one_group_finder():
    """discover_groups is called by find_groups only (and by `rotcli info`, which reports
    what discovery sees); no module builds group tuples indexed g[0]..g[4]."""
    bad = []
    for dirpath, _, files in os.walk(ROOT):
        for f in files:
            if not f.endswith(".py"):
                continue
            rel = os.path.relpath(os.path.join(dirpath, f), ROOT).replace(os.sep, "/")
            text = open(os.path.join(dirpath, f), encoding="utf-8").read()
            if re.search(r"\bdiscover_groups\(", text) and rel not in ("io/discover.py", "io/columns.py",
                                                                        "io/inspect.py"):
                bad.append(rel)
    assert bad == []

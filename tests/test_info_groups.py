"""`rotcli info` finds rotation groups through the one `find_groups` (issue 23), so it says what
convert will do with them."""

from __future__ import annotations

from clirun import run


def test_info_reports_the_repeated_name_convert_refuses(tmp_path):
    """A rotation column whose name the header holds twice: convert refuses it (exit 1), and info
    says so in its groups line instead of listing a group convert would not compute.  Planted
    bug: inspect_table calling discover_groups again (no uniqueness check) fails this."""
    f = tmp_path / "dup.csv"
    f.write_text("t,qw,qx,qy,qz,qw\n0,1,0,0,0,5\n1,1,0,0,0,6\n")
    conv = run(["convert", str(f), "--to", "matrix", "-o", str(tmp_path / "o.csv")])
    assert conv.code == 1
    why = "column name 'qw' appears 2 times in the header (columns 2, 6)"
    assert why in conv.err
    info = run(["info", str(f)])
    assert info.code == 0
    lines = info.text.splitlines()
    assert [ln for ln in lines if ln.startswith("rotation groups")] == [
        f"rotation groups: none ({f}: {why}, so it is not clear which one holds the rotation; "
        "rename the columns in the file so that each is unique)"]
    assert "  also found: quat:wxyz [qw, qx, qy, qz]" in lines


def test_info_keeps_groups_found_by_position(tmp_path):
    """x,y,z,w twice is found by place (convert computes both), so info lists both groups."""
    f = tmp_path / "two.csv"
    f.write_text("x,y,z,w,x,y,z,w\n0,0,0,1,0,0,0,1\n1,0,0,0,0,0,0,1\n")
    info = run(["info", str(f)])
    assert info.code == 0
    assert "rotation groups (2):" in info.text and "quat:xyzw: x.1, y.1, z.1, w.1" in info.text

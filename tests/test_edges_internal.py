"""The last internal errors of issue 30: a header-only file to resample, a quoted cell longer
than a read block.  (CR-only line ends: tests/test_hostile_cli.py; BVH Frame Time:
tests/test_edges_values.py.)"""

from __future__ import annotations

import pytest

from clirun import run


@pytest.mark.parametrize("extra", [["--time", "t"], [], ["--time", "t", "--by", "s"]])
def test_resample_of_a_header_only_file_says_no_rows(tmp_path, extra):
    """Planted bug: without require_rows, IndexError at the first track's first time (internal error)."""
    f = tmp_path / "h.csv"
    f.write_text("t,s,qw,qx,qy,qz\n")
    out = tmp_path / "o.csv"
    r = run(["resample", f, *extra, "--rate", "10", "-o", out, "-q"])
    assert r.code == 1, r.err
    assert r.error_lines == [f"Error: {f}: no data rows to resample (the input holds a header only)"], r.err
    assert not out.exists()


def test_api_resample_table_of_no_rows_is_the_same_error():
    import pyarrow as pa

    from rotcli import resample_table
    from rotcli.errors import RotcliError

    t = pa.table({"t": pa.array([], pa.float64()), **{c: pa.array([], pa.float64()) for c in ("qw", "qx", "qy", "qz")}})
    with pytest.raises(RotcliError, match="no data rows to resample"):
        resample_table(t, "t", rate=10, groups=[(["qw", "qx", "qy", "qz"], "quat")])


@pytest.mark.parametrize("verb", [["convert", "--to", "matrix"], ["resample", "--time", "t", "--rate", "1"], ["info"]])
def test_a_quoted_cell_longer_than_a_read_block_names_the_row_and_the_limit(tmp_path, verb):
    """Planted bug: without the 'straddl' case of _parse_error, pyarrow's hint 'try to increase
    block size?' was the message."""
    rows = "".join(f"{i},n,1,0,0,0\n" for i in range(5000))
    big = "line\n" * 300_000  # 1.5 MB with line breaks, in quotes, after 5,000 short rows
    f = tmp_path / "q.csv"
    f.write_text("t,note,qw,qx,qy,qz\n" + rows + f'5000,"{big}",1,0,0,0\n5001,short,0,1,0,0\n')
    out = tmp_path / "o.csv"
    r = run([verb[0], f, *verb[1:], *([] if verb[0] == "info" else ["-o", out, "-q"])])
    assert r.code == 1, r.err
    assert len(r.error_lines) == 1 and "data row 5001" in r.err and "bytes" in r.err, r.err
    assert "block size?" not in r.err and "straddl" not in r.err
    assert not out.exists()


def test_a_bad_row_that_is_not_utf8_is_one_error_line(tmp_path):
    """Found by the fuzz: pyarrow decodes a bad row's text before calling rotcli's handler and
    printed 'Exception ignored in ... UnicodeDecodeError' (planted bug: no streams unraisablehook)."""
    rows = "".join(f"{i},1,0,0,0\n" for i in range(1500))
    f = tmp_path / "u.csv"
    f.write_bytes(b"t,qw,qx,qy,qz\n" + rows.encode() + b"1500,\xc3(,0,0,0,9\n")
    import subprocess
    import sys

    from clirun import ROOT

    p = subprocess.run([sys.executable, "-m", "rotcli", "convert", str(f), "--to", "matrix", "-q",
                        "-o", str(tmp_path / "o.csv")], capture_output=True, cwd=ROOT, timeout=120)
    err = p.stderr.decode()
    assert p.returncode == 1 and err.count("\n") == 1 and err.startswith(f"Error: {f}:"), err
    assert "not UTF-8" in err and "Exception ignored" not in err
    assert not (tmp_path / "o.csv").exists()


def test_a_pose_file_not_in_its_layout_leaves_no_file_open(tmp_path):
    """Found by the fuzz: a TUM file of 2 fields a line was refused with a ResourceWarning on
    stderr (planted bug: PoseSource without its close on failure)."""
    f = tmp_path / "p.tum"
    f.write_text("# timestamp tx ty tz qx qy qz qw\n" + "".join(f"{i} 1\n" for i in range(1500)))
    r = run(["convert", f, "--to", "matrix", "-q"])
    assert r.code == 1 and "a TUM file has 8 numbers a line" in r.err, r.err
    assert "ResourceWarning" not in r.err and len(r.err.strip().splitlines()) == 1, r.err


def test_an_empty_times_file_is_a_clear_error(tmp_path):
    """Found by the fuzz: --times FILE with a header and no rows onto ISO-8601 times was an
    internal error (numpy's 'zero-size array to reduction'); planted bug: no check in _read_times."""
    f = tmp_path / "in.csv"
    f.write_text("stamp,qw,qx,qy,qz\n" + "".join(f"2019-02-13T15:43:{i // 100:02d}.{i % 100:02d}0,1,0,0,0\n"
                                                 for i in range(1500)))
    times = tmp_path / "times.csv"
    times.write_text("t\n")
    r = run(["resample", f, "--times", times, "-q", "-o", tmp_path / "o.csv"])
    assert r.code == 1 and r.error_lines == [f"Error: --times {times}: {times} holds no times (a header and no rows)"], r.err
    assert not (tmp_path / "o.csv").exists()


def test_a_text_time_that_is_no_number_is_not_written_to_tum(tmp_path):
    """Found by the fuzz: a TUM time cell '1403715##524.93' passed through as text into the TUM
    output at exit 0; planted bug: seconds_text without _numbers_only."""
    lines = [f"{1403715524 + i // 100}.{i % 100:02d}0000000 1 2 3 0 0 0 1" for i in range(1500)]
    lines[1200] = "1403715##524.932143168 1 2 3 0 0 0 1"
    f = tmp_path / "in.tum"
    f.write_text("# timestamp tx ty tz qx qy qz qw\n" + "\n".join(lines) + "\n")
    out = tmp_path / "o.tum"
    r = run(["convert", f, "-o", out, "-q"])
    assert r.code == 1 and "row 1201: time '1403715##524.932143168'" in r.err and "not a number" in r.err, r.err
    assert not out.exists()
    r = run(["convert", f, "-o", tmp_path / "o.kitti", "--times-output", tmp_path / "t.txt", "-q"])
    assert r.code == 1 and "not a number" in r.err, r.err

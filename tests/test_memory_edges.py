"""Memory at the edges (issue 30): resample and plot read a file whole; one that would not fit
is refused with one line naming the file, its estimated size and the memory available, under
a real address-space limit (RLIMIT_AS) in a subprocess."""

from __future__ import annotations

import gzip
import os
import subprocess
import sys

import pytest

from clirun import ROOT

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS and /proc: Linux")

LIMIT = 1_200_000_000  # the process's address space; python + pyarrow take about 0.35 GB of it


@pytest.fixture(scope="module")
def bomb(tmp_path_factory):
    """A 0.9 MB gzip file that expands to 480 MB of CSV (40 million rows)."""
    p = tmp_path_factory.mktemp("bomb") / "bomb.csv.gz"
    block = b"0.0,1,0,0,0\n" * 100_000
    with gzip.open(p, "wb", compresslevel=1) as f:
        f.write(b"t,qw,qx,qy,qz\n")
        for _ in range(400):
            f.write(block)
    return p


def _limited(args, stdin=None, limit=LIMIT):
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (%d, %d)); "
            "from rotcli.cli.main import main; main(sys.argv[1:])" % (limit, limit))
    env = {k: v for k, v in os.environ.items() if k != "ROTCLI_MEMORY_AVAILABLE"}
    p = subprocess.run([sys.executable, "-c", code, *map(str, args)], stdin=stdin, capture_output=True,
                       cwd=ROOT, env=env, timeout=300)
    return p.returncode, p.stdout, p.stderr.decode("utf-8", "replace")


@pytest.mark.parametrize("verb", [["resample", "--time", "t", "--rate", "1"], ["plot"]])
def test_a_gzip_bomb_is_refused_before_it_is_read(tmp_path, bomb, verb):
    """Planted bug: without the WholeFile check, 'out of memory; try a smaller --chunk-rows' after
    reading hundreds of MB (no file, no size; without a limit, swap or the OOM killer)."""
    out = tmp_path / ("o.png" if verb[0] == "plot" else "o.csv")
    code, _, err = _limited([verb[0], bomb, *verb[1:], "-q", "-o", out])
    assert code == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"Error: {bomb}: {verb[0]} reads the whole file"), err
    assert "480 MB from its gzip size field" in err and "of memory is available" in err
    assert "Traceback" not in err and "internal error" not in err
    assert not out.exists()


def test_stdin_is_refused_from_the_bytes_read_so_far(tmp_path):
    """No size to estimate from a pipe: the chunks read so far are counted (planted bug: no
    running count in read_all: 'out of memory; try a smaller --chunk-rows')."""
    out = tmp_path / "o.csv"
    r, w = os.pipe()
    import threading

    def feed():  # 480 MB of rows, written as the reader takes them
        block = b"0.0,1,0,0,0\n" * 100_000
        with os.fdopen(w, "wb") as f:
            try:
                f.write(b"t,qw,qx,qy,qz\n")
                for _ in range(400):
                    f.write(block)
            except BrokenPipeError:
                pass

    t = threading.Thread(target=feed, daemon=True)
    t.start()
    with os.fdopen(r, "rb") as rf:
        code, _, err = _limited(["resample", "-", "--time", "t", "--rate", "1", "-q", "-o", out], stdin=rf,
                                )
    assert code == 1, err
    assert "Error: <stdin>: resample reads the whole file, over " in err and "read so far" in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_a_file_that_fits_is_read(tmp_path):
    f = tmp_path / "small.csv"
    f.write_text("t,qw,qx,qy,qz\n" + "".join(f"{i},1,0,0,0\n" for i in range(3000)))
    code, out, err = _limited(["resample", f, "--time", "t", "--rate", "0.5", "-q"])
    assert code == 0, err
    assert len(out.decode().splitlines()) == 1 + 1500


def test_an_output_grid_that_would_not_fit_is_refused_before_it_is_made(tmp_path):
    """1e9 output rows of a small file passed the default --max-samples bound (1e9) and the
    fuzz's run was OOM-killed at 22 GB.  Planted bug: without io.budget.output_bound, under
    RLIMIT_AS: 'out of memory; try a smaller --chunk-rows' after allocating."""
    f = tmp_path / "small.csv"
    f.write_text("t,qw,qx,qy,qz\n" + "".join(f"{i * 0.5!r},1,0,0,0\n" for i in range(1500)))
    out = tmp_path / "o.csv"
    code, _, err = _limited(["resample", f, "--time", "t", "--rate", "1000", "--end", "1e5", "-q", "-o", out])
    assert code == 2, err
    assert err.startswith("Error: --rate 1000 Hz from 0.0 to 1e5 s would give 100,000,001 output samples; at about ") \
        and "of memory available (at most " in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()
    # --max-samples given: the user's bound, as before (here a clear refusal at 1000)
    code, _, err = _limited(["resample", f, "--time", "t", "--rate", "1000", "--end", "1e5", "-q",
                             "--max-samples", "1000", "-o", out])
    assert code == 2 and "more than the bound of 1,000" in err, err


def test_plot_of_values_near_floats_limit_prints_no_warning(tmp_path):
    """Found by the fuzz: a quaternion component of 1e308 made matplotlib's tick locator print
    'RuntimeWarning: overflow encountered in multiply' (planted bug: render without errstate)."""
    from clirun import run

    rows = [f"{i * 0.01!r},0.9,0.1,0.2,0.3" for i in range(1500)]
    rows[700] = "7.0,0.9,1e308,0.2,0.3"
    f = tmp_path / "q.csv"
    f.write_text("t,qw,qx,qy,qz\n" + "\n".join(rows) + "\n")
    r = run(["plot", f, "-o", tmp_path / "p.png", "-q"])
    assert r.code == 0, r.err
    assert "Warning" not in r.err and r.err == "", r.err
    assert (tmp_path / "p.png").read_bytes().startswith(b"\x89PNG")

"""Every shell example of the README runs as written from the repository's root (issue 33).

The README's ```sh blocks are read here, each command joined over its backslash lines; a
block runs top to bottom in one temporary folder holding a copy of the files the examples
read (sample_data/, tests/data/), so a later command may read what an earlier one wrote.
Each command must exit 0 and leave the files its -o / --times-output name.  The CLI runs
in-process (tests/clirun.py); a pipeline `cat FILE | rotcli ... | head` is run as rotcli with
FILE on stdin.  Not run: the two set-up commands, the Development block (pip, pytest and
benchmarks), and what needs a machine the suite has not (NOT_RUN).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil

import pytest
from clirun import ROOT, run

README = os.path.join(ROOT, "README.md")
SKIP_SECTIONS = ("Development",)
NOT_RUN = {"--scheduler tcp://": "needs a running Dask cluster and its shared folder"}
COPIED = ("sample_data", os.path.join("tests", "data"))


def blocks() -> list[tuple[str, list[str]]]:
    """(the heading above it, its commands) for every ```sh block but the set-up one."""
    text = open(README, encoding="utf-8").read()
    out, heading = [], ""
    for m in re.finditer(r"^(#{2,3} [^\n]*)$|^```sh\n(.*?)^```", text, re.M | re.S):
        if m.group(1):
            heading = m.group(1).lstrip("# ").strip()
            continue
        if (not out and not heading) or heading.startswith(SKIP_SECTIONS):
            out.append((heading or "set-up", None))
            continue
        body = m.group(2).replace("\\\n", " ")
        cmds = [ln.strip() for ln in body.splitlines() if ln.strip() and not ln.strip().startswith("#")]
        out.append((heading, cmds))
    return [(h, c) for h, c in out if c is not None]


def _outputs(argv) -> list[str]:
    outs = []
    for flag in ("-o", "--output", "--times-output"):
        for i, a in enumerate(argv[:-1]):
            if a == flag and argv[i + 1] != "-":
                outs.append(argv[i + 1])
    return outs


def run_command(line: str):
    """Run one README command in the current folder; returns (result, its output paths)."""
    words = shlex.split(line, comments=True)
    env = {}
    while words and re.fullmatch(r"[A-Z_][A-Z0-9_]*=.*", words[0]):
        k, v = words.pop(0).split("=", 1)
        env[k] = v
    stages, cur = [], []
    for w in words:
        if w == "|":
            stages.append(cur)
            cur = []
        else:
            cur.append(w)
    stages.append(cur)
    stdin = b""
    if stages[0][0] == "cat":
        stdin = open(stages[0][1], "rb").read()
        stages = stages[1:]
    main, rest = stages[0], stages[1:]
    assert main[0] == "rotcli", f"not a rotcli command: {line}"
    assert all(s[0] == "head" for s in rest), f"a pipeline stage this test cannot run: {line}"
    return run(main[1:], stdin=stdin, env=env), _outputs(main)


BLOCKS = blocks()


def test_the_readme_has_its_examples():
    names = [h for h, _ in BLOCKS]
    assert len(BLOCKS) >= 6 and "Convert a file" in names and "Mocap and trajectory files" in names
    assert sum(len(c) for _, c in BLOCKS) >= 35


@pytest.mark.parametrize("heading,commands", BLOCKS, ids=[h for h, _ in BLOCKS])
def test_readme_block_runs_as_written(heading, commands, tmp_path, monkeypatch):
    """Planted bug caught: the plot example's `-o docs/plot_example.png`, which exists (exit 2)."""
    if any(c.startswith("rotcli plot ") for c in commands):
        pytest.importorskip("matplotlib")
    for rel in COPIED:
        shutil.copytree(os.path.join(ROOT, rel), tmp_path / rel)
    shutil.copytree(os.path.join(ROOT, "docs"), tmp_path / "docs", ignore=shutil.ignore_patterns("*.md"))
    monkeypatch.chdir(tmp_path)
    ran = 0
    for line in commands:
        why = next((r for k, r in NOT_RUN.items() if k in line), None)
        if why:
            continue
        res, outs = run_command(line)
        assert res.code == 0, f"{line}\n{res.err}"
        assert res.error_lines == [], f"{line}\n{res.err}"
        for o in outs:
            assert os.path.exists(o), f"{line}: no {o}"
            if os.path.isdir(o):
                assert os.listdir(o), f"{line}: {o} is empty"
            else:
                assert os.path.getsize(o) > 0, f"{line}: {o} is empty"
        ran += 1
    assert ran


def test_the_example_files_are_what_their_generator_writes(tmp_path, monkeypatch):
    """sample_data/make_example_files.py (seeded) writes the committed files again."""
    import sys

    import pyarrow.parquet as pq

    monkeypatch.syspath_prepend(os.path.join(ROOT, "sample_data"))
    import make_example_files as gen

    monkeypatch.setattr(gen, "HERE", tmp_path)
    gen.main()
    sample = os.path.join(ROOT, "sample_data")
    for name in ("poses.csv", "imu.csv", "trials.csv", "euroc.csv"):
        assert (tmp_path / name).read_bytes() == open(os.path.join(sample, name), "rb").read(), name
    parts = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*.parquet"))
    assert len(parts) == 4
    for p in parts:
        assert pq.read_table(tmp_path / p).equals(pq.read_table(os.path.join(sample, p))), p
    sys.modules.pop("make_example_files", None)

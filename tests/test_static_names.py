"""Names a rarely-run path uses but nothing defines (a NameError traceback at run time).

The streamed resample of an integer angle column called ``_circular``, which no module
defines: every other test passed, because only a file over 128 MiB (or ``stream=True``)
with a whole-degree column took that line.  pyflakes reads every module of the package
and reports such names without running them.  Planted: ``_circular`` back in
``rotcli/resampling/streaming.py`` fails this test (and test_resample_streaming)."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "rotcli"


def test_no_module_uses_a_name_nothing_defines():
    checker = pytest.importorskip("pyflakes.checker")
    messages = pytest.importorskip("pyflakes.messages")
    import ast

    bad = (messages.UndefinedName, messages.UndefinedLocal, messages.UndefinedExport)
    found = []
    for path in sorted(ROOT.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for m in checker.Checker(tree, filename=str(path)).messages:
            if isinstance(m, bad):
                found.append(f"{path.relative_to(ROOT.parent)}:{m.lineno}: {m.message % m.message_args}")
    assert not found, "\n".join(found)

"""The public API's docstrings (issue 23): every name of ``rotcli._WHERE`` has a numpydoc
docstring (a summary line; Parameters and Returns for a function, Parameters or Attributes
for a class; Examples, none skipped) and its examples run as doctests, from the repository root (the
file-level examples read sample_data/ and write into a temporary folder).

Planted bug caught: deleting the Examples section of ``rotcli.convert`` (rotcli/conversion/
tables.py) fails ``test_public_name_has_numpydoc_sections[convert]``; changing an example's
expected output (``rotcli.parse_spec``'s ``'euler:ZYX:deg'``) fails ``test_examples_run``.
"""

from __future__ import annotations

import doctest
import inspect
import os
import re

import pytest

import rotcli

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAMES = sorted(rotcli._WHERE)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _sections(doc: str) -> set[str]:
    """The numpydoc section titles of ``doc`` (a title line underlined with dashes)."""
    return set(re.findall(r"^(\w[\w ]*)\n-{3,}\s*$", doc, re.M))


def _runnable(doc: str) -> list[str]:
    """The example lines that run (not skipped)."""
    return [ln for ln in doc.splitlines() if ln.strip().startswith(">>>") and "+SKIP" not in ln]


@pytest.mark.parametrize("name", NAMES)
def test_public_name_has_numpydoc_sections(name):
    obj = getattr(rotcli, name)
    doc = inspect.getdoc(obj) or ""
    assert doc and not doc.startswith(("\n", " ")), f"rotcli.{name}: no docstring"
    assert doc.splitlines()[0].strip(), f"rotcli.{name}: no summary line"
    have = _sections(doc)
    if inspect.isclass(obj):
        want = ["Examples"] + ([] if have & {"Parameters", "Attributes"} else ["Parameters or Attributes"])
    else:
        takes = inspect.signature(obj).parameters
        want = (["Parameters"] if takes else []) + ["Returns", "Examples"]
    missing = [s for s in want if s not in have]
    assert not missing, f"rotcli.{name}: numpydoc sections missing: {missing}"
    assert _runnable(doc), f"rotcli.{name}: its Examples section has no example that runs"
    assert "+SKIP" not in doc, f"rotcli.{name}: a skipped example (make it run: sample_data/, tempfile)"


def test_examples_run(monkeypatch):
    """Every public name's examples, as doctests (one test: the imports are shared), as a user
    runs them: from the repository root, with the default small-job rule (the suite's
    ROTCLI_SMALL_JOB_ROWS=0 would start OpenCL for each tiny example)."""
    monkeypatch.chdir(ROOT)
    monkeypatch.delenv("ROTCLI_SMALL_JOB_ROWS", raising=False)
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    failed, ran = [], 0
    for name in NAMES:
        obj = getattr(rotcli, name)
        for test in finder.find(obj, f"rotcli.{name}", globs={}):
            res = runner.run(test, out=lambda text: None)
            ran += res.attempted
            if res.failed:
                failed.append(name)
    if failed:  # again, with the report, for the names that failed
        for name in failed:
            for test in finder.find(getattr(rotcli, name), f"rotcli.{name}", globs={}):
                doctest.DocTestRunner(optionflags=FLAGS).run(test)
    assert failed == [], f"doctests failed: {failed}"
    assert ran >= 3 * len(NAMES)

"""INPUT... -> the files of a run, and the output path of each.

An input is a file, a directory (walked recursively for the formats rotcli reads; names
starting with ``.`` or ``_`` are skipped, as Hive/Spark/pyarrow writers use them for
metadata and temporary files) or a glob (quoted, so that rotcli expands it; ``**`` spans
folders).  Each file's output path mirrors its path below its root:

- a directory: the path below that directory;
- a glob: the path below the glob's leading folders that hold no wildcard;
- a file: its name.

Folders named ``key=value`` between a root and a file are Hive partitions: their keys and
values are kept with the file (:attr:`Item.partitions`) and, since the path is mirrored, in
the output's layout.
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass, field
from urllib.parse import unquote

from ..errors import RotcliUsageError
from ..io.options import format_from_path, normalise_format, split_gz

_MAGIC = set("*?[")
# the extension an output of each --output-format gets (TUM and KITTI are text, EuRoC a CSV)
_EXT = {"csv": ".csv", "tsv": ".tsv", "txt": ".txt", "parquet": ".parquet", "bvh": ".bvh",
        "tum": ".txt", "kitti": ".txt", "euroc": ".csv"}


@dataclass(frozen=True)
class Item:
    """One input file of a run."""

    path: str  # as it can be opened from the current folder
    rel: str  # its path below its root: what the output mirrors
    partitions: tuple = field(default=())  # ((key, value), ...) from key=value folders

    @property
    def format(self) -> str | None:
        return format_from_path(self.path)


def _has_magic(s: str) -> bool:
    return any(c in _MAGIC for c in s)


def is_dataset_call(inputs, output) -> bool:
    """True unless this is the single-file call of before: one file (or '-') and a file -o."""
    if len(inputs) != 1:
        return True
    src = inputs[0]
    if src != "-" and (os.path.isdir(src) or (_has_magic(src) and not os.path.exists(src))):
        return True
    if output not in (None, "-") and (os.path.isdir(output) or output.endswith(("/", os.sep))):
        return True
    return False


def partitions_of(rel: str) -> tuple:
    """('subject=S1/trial=2/part-0.parquet') -> (('subject', 'S1'), ('trial', '2'))."""
    parts = []
    for seg in rel.replace(os.sep, "/").split("/")[:-1]:
        if "=" in seg and not seg.startswith("="):
            k, v = seg.split("=", 1)
            parts.append((unquote(k), None if v == "__HIVE_DEFAULT_PARTITION__" else unquote(v)))
    return tuple(parts)


def _readable(name: str) -> bool:
    return not name.startswith((".", "_")) and format_from_path(name) is not None


def _walk(root: str, skip: str | None):
    """Files below ``root`` that rotcli reads, in sorted order, not entering ``skip``."""
    found = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(
            d for d in dirs
            if not d.startswith((".", "_")) and (skip is None or os.path.abspath(os.path.join(folder, d)) != skip)
        )
        for f in sorted(files):
            if _readable(f):
                found.append(os.path.join(folder, f))
    return sorted(found)


def _glob_root(pattern: str) -> str:
    parts = pattern.replace(os.sep, "/").split("/")
    lead = []
    for p in parts[:-1]:
        if _has_magic(p):
            break
        lead.append(p)
    if not lead:
        return "."
    return "/".join(lead) or "/"


def expand_inputs(inputs, outdir: str | None = None) -> list[Item]:
    """The files of ``inputs`` (see the module's docstring), each once, in a stable order."""
    skip = os.path.abspath(outdir) if outdir else None
    items: list[Item] = []
    seen: set = set()

    def add(path, root):
        key = os.path.realpath(path)
        if key in seen:
            return
        seen.add(key)
        rel = os.path.relpath(path, root) if root is not None else os.path.basename(path)
        items.append(Item(path, rel, partitions_of(rel)))

    for src in inputs:
        if src == "-":
            raise RotcliUsageError(
                "'-' (stdin) is one stream: it cannot be one of several inputs or go to an output folder",
                option="INPUT",
            )
        if os.path.isdir(src):
            files = _walk(src, skip)
            if not files:
                raise RotcliUsageError(f"{src}: the folder holds no file that rotcli reads "
                                       "(.csv, .tsv, .txt, .parquet, .bvh, ...)", option="INPUT")
            for f in files:
                add(f, src)
        elif os.path.exists(src):
            add(src, None)
        elif _has_magic(src):
            root = _glob_root(src)
            matches = sorted(glob.glob(src, recursive=True))
            files = []
            for m in matches:
                if os.path.isdir(m):
                    files.extend(_walk(m, skip))
                elif os.path.isfile(m) and not os.path.basename(m).startswith((".", "_")):
                    files.append(m)
            if skip is not None:
                files = [f for f in files if not os.path.abspath(f).startswith(skip + os.sep)]
            if not files:
                raise RotcliUsageError(f"{src}: no file matches", option="INPUT")
            for f in files:
                add(f, root)
        else:
            raise RotcliUsageError(f"{src}: no such file or folder", option="INPUT")
    return items


def output_name(rel: str, in_format: str | None, output_format: str | None) -> str:
    """The output path below OUTDIR for an input's ``rel``: the same, unless the format changes.

    ``--output-format`` replaces the extension when it names another one; a text output
    keeps a ``.gz``.
    """
    fmt = normalise_format(output_format, "--output-format")
    if fmt is None or fmt == in_format or _EXT[fmt] == _EXT.get(in_format or ""):
        return rel
    base, gz = split_gz(rel)
    stem = os.path.splitext(base)[0] if format_from_path(base) else base
    return stem + _EXT[fmt] + (".gz" if gz and fmt not in ("parquet", "bvh") else "")


def plan_outputs(items, outdir: str, output_format: str | None) -> list[str]:
    """One output path per item, below ``outdir``; two inputs that would share one are an error."""
    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise RotcliUsageError(
            f"output {outdir} is a file; several inputs (or a folder or a glob) need an output folder",
            option="--output",
        )
    outs = []
    by_out: dict = {}
    for it in items:
        rel = output_name(it.rel, it.format, output_format)
        out = os.path.join(outdir, rel)
        key = os.path.normcase(os.path.normpath(out))
        if key in by_out:
            raise RotcliUsageError(
                f"{by_out[key]} and {it.path} would both be written to {out}; give their parent "
                "folder as the input so that the output mirrors their paths",
                option="INPUT",
            )
        by_out[key] = it.path
        outs.append(out)
    return outs

"""Packed columns: one cell holding several comma-joined numbers ("w,x,y,z").

OpenSim/OpenSense .sto files store each IMU's orientation as ``0.527,0.438,-0.671,0.279``
in one tab-separated cell.  Such a column is read as k separate numeric columns, named
``<name>_qw, _qx, _qy, _qz`` when the OpenSim header says ``DataType=Quaternion`` (and
k = 4), else ``<name>_1 .. <name>_k``.  The split cells keep their text, so passthrough
stays exact, and each batch is split on its own (streaming).

A column counts as packed when every non-empty cell of the sampled rows splits at ',' into
the same number k >= 2 of numbers.  Outside an OpenSim file (whose header declares the
packing) every position must also hold a decimal point or exponent somewhere in the sample,
so a decimal-comma number such as ``0,25`` is never taken for two columns.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import RotcliError
from .numeric import NA_TOKENS
from .textscan import unique_names

INNER = ","
_SAMPLE_ROWS = 200
_NUM = re.compile(r"^\s*[+-]?(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|nan|inf|infinity)\s*$", re.I)
_DECIMAL = re.compile(r"[.eE]|nan|inf", re.I)
_DATATYPE = re.compile(r"^\s*datatype\s*=\s*(\S+)\s*$", re.I)
_SUFFIXES = {("quaternion", 4): ("qw", "qx", "qy", "qz")}


def _missing_set():
    import pyarrow as pa

    return pa.array(sorted(set(NA_TOKENS) | {"nan", "NaN", "NAN"}))


@dataclass(frozen=True)
class Packed:
    """One packed input column and the names of its parts."""

    name: str
    parts: tuple[str, ...]

    @property
    def k(self) -> int:
        return len(self.parts)


def header_datatype(preamble: str) -> str | None:
    """``DataType=...`` from an OpenSim header (the text before 'endheader'), lower-case."""
    for line in preamble.splitlines():
        if line.strip().lower() == "endheader":
            break
        m = _DATATYPE.match(line)
        if m:
            return m.group(1).lower()
    return None


def _is_missing(cell: str) -> bool:
    c = cell.strip()
    return c == "" or c in NA_TOKENS or c.lower() == "nan"


def packed_width(cells: Sequence[str], declared: bool) -> int | None:
    """k when every non-missing cell is k >= 2 comma-joined numbers, else None."""
    k = None
    decimal: list[bool] = []
    seen = 0
    for cell in cells:
        if INNER not in cell:
            if _is_missing(cell):
                continue
            return None
        parts = cell.split(INNER)
        if k is None:
            k = len(parts)
            decimal = [False] * k
        if len(parts) != k or not all(_NUM.match(p) for p in parts):
            return None
        for j, p in enumerate(parts):
            decimal[j] = decimal[j] or bool(_DECIMAL.search(p))
        seen += 1
    if k is None or k < 2 or not seen:
        return None
    if not declared and not all(decimal):
        return None
    return k


def part_names(name: str, k: int, datatype: str | None) -> tuple[str, ...]:
    suffixes = _SUFFIXES.get((datatype or "", k))
    if suffixes is None:
        suffixes = tuple(str(j) for j in range(1, k + 1))
    return tuple(f"{name}_{s}" for s in suffixes)


def detect(names: Sequence[str], rows: Sequence[Sequence[str]], *, datatype: str | None = None,
           declared: bool = False) -> list[Packed]:
    """The packed columns of a table, from the split fields of its first data rows.

    ``declared``: the file's header says it packs values (OpenSim), so integer parts such as
    ``1,0,0,0`` count as well.  Names of parts that would clash with another column get the
    usual '.1' de-duplication later (``expand_names``).
    """
    rows = [r for r in rows if len(r) >= len(names)][:_SAMPLE_ROWS]
    if not rows:
        return []
    out = []
    for j, name in enumerate(names):
        k = packed_width([r[j] for r in rows], declared)
        if k is not None:
            out.append(Packed(name, part_names(name, k, datatype)))
    return out


def expand_names(names: Sequence[str], packed: Sequence[Packed]) -> list[str]:
    """The table's column names with each packed column replaced, in place, by its parts."""
    by = {p.name: p for p in packed}
    out: list[str] = []
    for n in names:
        out.extend(by[n].parts if n in by else (n,))
    return unique_names(out)


class Splitter:
    """Splits the packed columns of each raw-text batch, in place; keeps a row count for errors."""

    def __init__(self, names: Sequence[str], packed: Sequence[Packed], source: str):
        self.packed = {p.name: p for p in packed}
        self.out_names = expand_names(names, packed)
        self.source = source
        self.rows = 0

    def __call__(self, batch):
        import pyarrow as pa

        arrays = []
        for name, col in zip(batch.schema.names, batch.columns):
            p = self.packed.get(name)
            if p is None:
                arrays.append(col)
            else:
                arrays.extend(self._split(col, p))
        self.rows += batch.num_rows
        return pa.RecordBatch.from_arrays(arrays, names=self.out_names)

    def _split(self, col, p: Packed):
        import pyarrow as pa
        import pyarrow.compute as pc

        n = len(col)
        if n == 0:
            return [pa.array([], pa.string()) for _ in range(p.k)]
        if col.null_count:
            col = pc.fill_null(col, "")
        lists = pc.split_pattern(col, INNER)
        lengths = pc.list_value_length(lists).to_numpy(zero_copy_only=False)
        bad = lengths != p.k
        if bad.any():
            # A lone missing value (empty, NA, nan) fills every part; anything else is an error.
            trimmed = pc.utf8_trim_whitespace(col)
            missing = pc.or_(pc.equal(trimmed, ""), pc.is_in(trimmed, value_set=_missing_set()))
            wrong = bad & ~((lengths == 1) & np.asarray(missing))
            if wrong.any():
                r = int(np.flatnonzero(wrong)[0])
                raise RotcliError(
                    f"{self.source}: row {self.rows + r + 1}, column {p.name!r}: {col[r].as_py()!r} holds "
                    f"{int(lengths[r])} comma-separated value(s) where the packed column holds {p.k}; "
                    "every cell of a packed column needs the same number of values"
                )
            repeated = pc.binary_join_element_wise(*([col] * p.k), INNER)
            col = pc.if_else(pa.array(bad), repeated, col)
            lists = pc.split_pattern(col, INNER)
        flat = pc.list_flatten(lists)
        return [flat.take(pa.array(np.arange(j, n * p.k, p.k))) for j in range(p.k)]

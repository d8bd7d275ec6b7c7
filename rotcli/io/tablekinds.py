"""Tables from any Arrow library in, the same kind out (issue 23).

The table-level API (`convert_table`, `convert`, `resample_table`) works on pyarrow Tables.
`arrow_table(data)` takes what users hold and returns the table with a function that turns a
result back into the kind it was given:

- a pandas DataFrame: through `pa.Table.from_pandas`, back as a DataFrame pandas may write to;
- a pyarrow Table: as it is; a RecordBatch becomes a one-batch Table and comes back a Table;
- a polars DataFrame: through the Arrow PyCapsule stream, back with `polars.from_arrow`;
- any other object that exports the Arrow PyCapsule stream interface (`__arrow_c_stream__`:
  DuckDB, nanoarrow, ...): read through it, returned as a pyarrow Table (there is no cheap
  way back to a kind rotcli does not know).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import RotcliUsageError


def is_table(data) -> bool:
    """True for what `arrow_table` takes (a DataFrame or an Arrow table of any library)."""
    mod = type(data).__module__
    return ((mod.startswith("pandas") and hasattr(data, "columns"))
            or (mod.startswith("pyarrow") and hasattr(data, "column_names"))
            or hasattr(data, "__arrow_c_stream__"))


def arrow_table(data, what: str = "data") -> tuple[object, Callable]:
    """(pyarrow Table, back) for a table of any kind; ``back(table)`` is the kind given."""
    import pyarrow as pa

    mod = type(data).__module__
    if mod.startswith("pandas") and hasattr(data, "columns"):
        return pa.Table.from_pandas(data, preserve_index=False), writable_pandas
    if isinstance(data, pa.Table):
        return data, _same
    if isinstance(data, pa.RecordBatch):
        return pa.Table.from_batches([data]), _same
    if hasattr(data, "__arrow_c_stream__"):
        try:
            table = pa.table(data)
        except TypeError as e:  # pyarrow < 14 reads no PyCapsule
            raise RotcliUsageError(f"{what}: reading a {type(data).__name__} through the Arrow PyCapsule "
                                   f"interface needs pyarrow >= 14 ({e}); pass a pyarrow Table") from None
        if mod.startswith("polars"):
            return table, _to_polars
        return table, _same
    raise RotcliUsageError(f"{what}: a pandas DataFrame, a pyarrow Table or an object with the Arrow "
                           f"PyCapsule stream interface (polars, DuckDB) is needed, not {type(data).__name__}")


def _same(table):
    return table


def _to_polars(table):
    import polars as pl

    return pl.from_arrow(table)


def writable_pandas(table):
    """``table.to_pandas()`` whose arrays pandas owns and may write: pyarrow's zero-copy
    arrays are read-only, which pandas < 3 exposes (pandas 3 copies on write anyway)."""
    import pandas as pd

    df = table.to_pandas()
    if int(pd.__version__.split(".")[0]) < 3 and any(
            isinstance(v := df[c].values, np.ndarray) and not v.flags.writeable for c in df.columns):
        df = df.copy(deep=True)
    return df

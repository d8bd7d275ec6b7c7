"""Reading and writing tables (CSV, TSV, whitespace text, Parquet; files, .gz, stdin/stdout),
finding rotation columns, and atomic output.  pyarrow is imported only when a file is opened."""

from .columns import (describe_groups, find_groups, group_from_columns, name_conflict, resolve_names, resolve_time,
                      split_columns)
from .discover import derive_prefix, discover_groups
from .groups import Group, RotationGroup
from .numeric import infer_types
from .options import ReadOptions, WriteOptions
from .inputs import open_table
from .reader import TableSource
from .writer import TableSink, open_output

__all__ = [
    "Group",
    "RotationGroup",
    "ReadOptions",
    "TableSink",
    "TableSource",
    "WriteOptions",
    "derive_prefix",
    "describe_groups",
    "discover_groups",
    "find_groups",
    "group_from_columns",
    "name_conflict",
    "infer_types",
    "open_output",
    "open_table",
    "resolve_names",
    "resolve_time",
]

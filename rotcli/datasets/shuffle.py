"""``rotcli resample DATASET --by KEYS``: every track resampled once, whole, wherever its rows lie.

An explicit gather by key, in two rounds of jobs on the same workers:

1. **split** (one job per input file): read the file as the single-file command reads it
   (with its ``key=value`` partition folders as columns), cut its rows by the ``--by``
   values and write one Parquet piece per track into a scratch folder below OUTDIR
   (``.rotcli-shuffle-*``, which must be visible to every worker, as the inputs are).
2. **resample** (one job per track): concatenate the track's pieces in input order (file
   order, then row order), and run the single-file ``rotcli resample --by KEYS`` on them;
   the result goes to ``OUTDIR/KEY=VALUE/.../part-0.parquet``, Hive style: the ``--by``
   columns are in the folder names, not in the files.

Memory: a split job holds one input file (as ``resample`` of that file does), a resample
job one track.  Bytes moved: every row is written once to the scratch folder and read once
back; that is the cost of tracks split across files, and the scratch folder is removed at
the end.  A file that cannot be read stops the run before any track is written, since any
track could have rows in it.
"""

from __future__ import annotations

import hashlib
import os
import time
from urllib.parse import quote

import numpy as np

from ..io import infer_types, open_output, open_table
from .jobs import call_verb, describe_error

DEFAULT_PARTITION = "__HIVE_DEFAULT_PARTITION__"


def key_label(by_cols, key) -> str:
    return ", ".join(f"{c}={v!r}" for c, v in zip(by_cols, key))


def key_path(by_cols, key) -> str:
    """(('subject', 'S 1'), ...) -> 'subject=S%201/...' (URI-encoded, as pyarrow's hive reader expects)."""
    return os.path.join(*[
        f"{quote(c, safe='')}={DEFAULT_PARTITION if v is None else quote(v, safe='')}"
        for c, v in zip(by_cols, key)
    ])


def _key_dir(key) -> str:
    return "k" + hashlib.sha1(repr(key).encode("utf-8")).hexdigest()[:20]


def _with_partitions(table, partitions):
    import pyarrow as pa

    for k, v in partitions:
        if k not in table.column_names:
            table = table.append_column(k, pa.array([v] * table.num_rows, type=pa.string()))
    return table


def _key_strings(arr) -> list:
    """The --by values of a column as text (None for null), after the usual type inference."""
    import pyarrow as pa

    arr = infer_types(pa.table({"k": arr})).column(0)
    return [None if v is None else str(v) for v in arr.to_pylist()]


def split_file(task: dict) -> dict:
    """Round 1 for one file: its rows cut by key into ``scratch/<key dir>/f<index>.parquet``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    t0 = time.monotonic()
    path, by_cols = task["input"], task["by"]
    try:
        with open_table(path, task["ropts"]) as src:
            table = _with_partitions(src.read_all(), task["partitions"])
        for c in by_cols:
            if c not in table.column_names:
                raise _Fail(f"{path}: --by column {c!r} is not a column (nor a key=value folder)")
        n = table.num_rows
        keys = list(zip(*[_key_strings(table.column(c)) for c in by_cols])) if n else []
        index: dict = {}
        codes = np.empty(n, dtype=np.int64)
        for i, k in enumerate(keys):
            codes[i] = index.setdefault(k, len(index))
        order = np.argsort(codes, kind="stable")
        bounds = np.searchsorted(codes[order], np.arange(len(index) + 1))
        out = []
        for k, code in index.items():
            rows = order[bounds[code]:bounds[code + 1]]
            folder = os.path.join(task["scratch"], _key_dir(k))
            os.makedirs(folder, exist_ok=True)
            piece = os.path.join(folder, f"f{task['index']:07d}.parquet")
            pq.write_table(table.take(pa.array(rows)), piece)
            out.append((k, piece, int(len(rows))))
        return {"ok": True, "error": None, "notes": [], "seconds": time.monotonic() - t0, "keys": out, "rows": n}
    except _Fail as exc:
        err = str(exc)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - reported per file
        err = describe_error(exc)
        if path not in err:
            err = f"{path}: {err}"
    return {"ok": False, "error": err, "notes": [], "seconds": time.monotonic() - t0}


class _Fail(Exception):
    pass


def _concat(tables):
    """Pieces of one track -> one table; a column typed differently by two files becomes text."""
    import pyarrow as pa

    try:
        return pa.concat_tables(tables, promote_options="permissive")
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        pass
    names = []
    for t in tables:
        names += [c for c in t.column_names if c not in names]
    clash = {c for c in names if len({str(t.schema.field(c).type) for t in tables if c in t.column_names}) > 1}
    fixed = []
    for t in tables:
        for c in clash & set(t.column_names):
            i = t.schema.get_field_index(c)
            t = t.set_column(i, c, t.column(i).cast(pa.string()))
        fixed.append(t)
    return pa.concat_tables(fixed, promote_options="permissive")


def resample_track(task: dict) -> dict:
    """Round 2 for one track: its pieces, in input order, through ``rotcli resample --by``."""
    import pyarrow.parquet as pq

    t0 = time.monotonic()
    label, by_cols = task["label"], task["by"]
    folder = os.path.dirname(task["pieces"][0])
    track_in = os.path.join(folder, "track.parquet")
    track_out = os.path.join(folder, "resampled.parquet")
    try:
        pq.write_table(_concat([pq.read_table(p) for p in task["pieces"]]), track_in)
        res = call_verb("resample", task["job"], track_in, track_out, label=label)
        if not res["ok"]:
            return res
        table = pq.read_table(track_out)
        table = table.drop_columns([c for c in by_cols if c in table.column_names])
        os.makedirs(os.path.dirname(task["output"]), exist_ok=True)
        with open_output(task["output"], task["write"]) as sink:
            sink.write(table)
        return {"ok": True, "error": None, "notes": res["notes"], "seconds": time.monotonic() - t0}
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - reported per track
        return {"ok": False, "error": f"{label}: {describe_error(exc)}", "notes": [],
                "seconds": time.monotonic() - t0}
    finally:
        for f in (track_in, track_out):
            try:
                os.unlink(f)
            except OSError:
                pass


def gather(split_results, by_cols) -> list:
    """[(key, [pieces in input order], rows)] from the split results (in input order)."""
    tracks: dict = {}
    for res in split_results:
        for k, piece, rows in res["keys"]:
            entry = tracks.setdefault(k, [[], 0])
            entry[0].append(piece)
            entry[1] += rows
    return [(k, pieces, rows) for k, (pieces, rows) in tracks.items()]

"""Many files and partitioned datasets: one conversion or resampling per file, on local
worker processes or on a Dask cluster.

- :mod:`.inputs`   INPUT... (files, directories, globs, hive ``key=value`` partitions) ->
  a list of :class:`~.inputs.Item` and the output path planned for each.
- :mod:`.jobs`     what a worker runs: ``rotcli.convert_file`` / ``rotcli.resample_file`` with
  the run's job (as the single-file command does), so a file of a dataset is byte-identical
  to what ``rotcli convert FILE -o OUT`` writes.
- :mod:`.runner`   where jobs run: in-process (``--jobs 1``), spawned processes (``--jobs N``;
  a dask.distributed ``LocalCluster`` with ROTCLI_LOCAL_WORKERS=dask), an existing scheduler
  (``--scheduler ADDRESS``).
- :mod:`.shuffle`  ``resample --by`` over a dataset: a gather of every track's rows by key,
  then one resampling per track.
- :mod:`.driver`   plans, runs, reports failures per file (with :mod:`.common`, shared with
  :mod:`.shuffle_run`, the two rounds of ``--by``) and shows progress (:mod:`.progress`).

The CLI hands over the verb's name and its job (a picklable ConvertJob or ResampleJob), so this
package imports neither click nor any part of rotcli.cli (tests/test_layout.py).

Nothing here imports Dask unless ``--jobs`` > 1 or a scheduler is asked for.
"""

from .inputs import Item, expand_inputs, is_dataset_call, plan_outputs

__all__ = ["Item", "expand_inputs", "is_dataset_call", "plan_outputs"]

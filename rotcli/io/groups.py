"""A rotation group: the one named type for the columns that hold one rotation, wherever a
verb carries them (found by :func:`rotcli.io.find_groups`, planned by convert and resample,
handed to the clean stage and the rates)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional, Sequence

from ..specs import Spec


@dataclass(frozen=True)
class RotationGroup:
    """One rotation group of a table.

    ``columns``: in the order of ``spec``'s columns (None: an angle the input does not have,
    a BVH joint with one or two rotation channels); ``prefix``: their common prefix, for
    default output names (prefix + spec.default_suffixes()); ``by_position``: a bare x,y,z,w
    block, found by its place in the file.  Once planned (:meth:`planned`): ``out_spec``, the
    output spec, and ``out_names``, the output column names (None: not planned yet)."""

    columns: tuple
    spec: Spec
    prefix: str = ""
    by_position: bool = False
    out_spec: Optional[Spec] = None
    out_names: Optional[tuple] = None

    def __post_init__(self):
        object.__setattr__(self, "columns", tuple(self.columns))
        if self.out_names is not None:
            object.__setattr__(self, "out_names", tuple(self.out_names))

    def planned(self, out_spec: Spec, out_names: Sequence[str]) -> "RotationGroup":
        """This group with its output spec and names."""
        return replace(self, out_spec=out_spec, out_names=tuple(out_names))

    @property
    def label(self) -> str:
        """Its columns as the messages name them ('qw,qx,qy,qz'; absent angles left out)."""
        return ",".join(c for c in self.columns if c)


Group = RotationGroup  # its name in rotcli.io before issue 23

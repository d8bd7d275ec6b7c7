"""The candidate conventions of a rotation group, by its column count (docs/guess.md).

A :class:`Candidate` is what ``rotcli convert`` would be told: the columns in their order,
``--from SPEC``, and ``--invert`` / ``--axes PRESET`` where needed.  Its quaternions are what
that convert writes (:func:`candidate_quats`, through :func:`rotcli.comparison.sync.to_quat`
and :class:`rotcli.frames.Frame`), so a guessed answer is exactly the options to use.

Equivalent candidates (the same rotations on every row, such as ``euler:xyz`` on X,Y,Z and
``euler:ZYX`` on Z,Y,X) are one answer: :func:`merge_equivalent` groups them by the
quaternions themselves, so any equivalence is found, not only the ones listed here.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np

from ..comparison.sync import to_quat
from ..errors import RotcliUsageError
from ..frames import Frame

AXES = "xyz"
# The 12 sequences: no two neighbours equal; Tait-Bryan (three axes) first, then proper Euler
SEQUENCES = tuple("".join(s) for s in product(AXES, repeat=3) if s[0] != s[1] and s[1] != s[2])
SEQUENCES = tuple(sorted(SEQUENCES, key=lambda s: (len(set(s)) != 3, s)))
EQUAL_TOL = 1e-9  # quaternion distance under which two candidates' rotations are the same


@dataclass(frozen=True)
class Candidate:
    """One convention: ``columns`` in ``spec``'s order, then ``invert`` and ``axes``."""

    columns: tuple
    spec: str
    invert: bool = False
    axes: str | None = None

    @property
    def label(self) -> str:
        """'quat:xyzw --invert' (the spec and frame options; columns in :attr:`options`)."""
        return " ".join([self.spec] + (["--invert"] if self.invert else [])
                        + ([f"--axes {self.axes}"] if self.axes else []))

    @property
    def options(self) -> list[str]:
        """The argv for ``rotcli convert``: -c COLS --from SPEC [--invert] [--axes A]."""
        return (["-c", ",".join(self.columns), "--from", self.spec] + (["--invert"] if self.invert else [])
                + (["--axes", self.axes] if self.axes else []))


def candidates_for(columns, *, axes_presets=(), given=None) -> list[Candidate]:
    """Every candidate for ``columns`` (4: quaternion orders and conjugates; 3: the 12 Euler
    sequences intrinsic and extrinsic in rad and deg, on the columns and on them reversed,
    and rotation vectors in rad and deg; 9: row- or column-major matrices), each also under
    every preset of ``axes_presets``.  ``given``: one Candidate to check on its own."""
    cols = tuple(columns)
    if given is not None:
        return [given]
    n = len(cols)
    if n == 4:
        base = [Candidate(cols, spec, inv) for spec in ("quat:wxyz", "quat:xyzw") for inv in (False, True)]
    elif n == 3:
        base = [Candidate(c, f"euler:{s}{unit}")
                for unit in ("", ":deg") for c in (cols, cols[::-1])
                for seq in SEQUENCES for s in (seq.upper(), seq)]
        base += [Candidate(cols, f"rotvec{unit}") for unit in ("", ":deg")]
    elif n == 9:
        base = [Candidate(cols, "matrix:row"), Candidate(cols, "matrix:col")]
    else:
        raise RotcliUsageError(f"-c/--columns: {n} columns; guess knows conventions for 3 (Euler angles, "
                               "rotation vectors), 4 (quaternions) and 9 (matrices)", option="--columns")
    out = list(base)
    for preset in axes_presets:
        out += [Candidate(c.columns, c.spec, c.invert, preset) for c in base]
    return out


def candidate_quats(values: dict, cand: Candidate) -> tuple[np.ndarray, np.ndarray]:
    """((n, 4) unit quaternions wxyz as ``rotcli convert`` with ``cand.options`` writes them,
    NaN where a row is not a rotation; valid mask).  ``values``: column name -> (n,) floats."""
    vals = np.stack([values[c] for c in cand.columns], axis=1)
    q, valid = to_quat(vals, cand.spec, "guess")
    if cand.invert or cand.axes:
        q = Frame.build(axes=cand.axes, invert=cand.invert).apply(q)
    return q, valid


def _canonical(q: np.ndarray) -> np.ndarray:
    """q or -q, whichever has its largest-magnitude component positive (sign-free rows)."""
    k = np.argmax(np.abs(np.nan_to_num(q)), axis=1)
    s = np.sign(q[np.arange(q.shape[0]), k])
    return q * np.where(s == 0, 1.0, s)[:, None]


def merge_equivalent(quats: list[np.ndarray]) -> list[list[int]]:
    """Groups of indices into ``quats`` whose rotations agree on every row (q and -q being one
    rotation; NaN rows must be NaN in both), in first-seen order.  A fingerprint of 64 rows
    picks the possible pairs; the whole arrays confirm them."""
    if not quats:
        return []
    n = quats[0].shape[0]
    pick = np.unique(np.linspace(0, n - 1, min(n, 64)).astype(np.int64)) if n else np.zeros(0, np.int64)
    prints = [np.nan_to_num(_canonical(q[pick]), nan=9.0) for q in quats]
    groups: list[list[int]] = []
    for i, fp in enumerate(prints):
        for g in groups:
            j = g[0]
            if np.max(np.abs(prints[j] - fp), initial=0.0) < 1e-6 and _same(quats[j], quats[i]):
                g.append(i)
                break
        else:
            groups.append([i])
    return groups


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    na, nb = np.isnan(a).any(axis=1), np.isnan(b).any(axis=1)
    if not np.array_equal(na, nb):
        return False
    ok = ~na
    d = np.minimum(np.abs(a[ok] - b[ok]).max(axis=1, initial=0.0), np.abs(a[ok] + b[ok]).max(axis=1, initial=0.0))
    return bool(np.all(d < EQUAL_TOL))

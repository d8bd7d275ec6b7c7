"""Spec strings (``quat:xyzw``, ``euler:ZYX:deg``, ...) parsed into :class:`Spec`.

A spec names a rotation representation, how its columns are laid out and in which
unit its angles are.  See SPEC.md section 1; the table below is the single source of
truth for kinds, column counts and default output column names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import RotcliUsageError

# kind -> (number of columns, default layout, valid layouts, takes :deg)
_KINDS = {
    "quat": (4, "wxyz", ("wxyz", "xyzw"), False),
    "matrix": (9, "row", ("row", "col"), False),
    "euler": (3, None, None, True),
    "axisangle": (4, None, (), True),
    "rotvec": (3, None, (), True),
    "mrp": (3, None, (), False),
    "gibbs": (3, None, (), False),
    "6d": (6, None, (), False),
}

# Integer codes shared with kernels/convert.cl (keep in step with KIND_* there).
KIND_CODES = {name: i for i, name in enumerate(_KINDS)}

_AXES = "xyz"

VALID_FORMS = (
    "quat[:wxyz|:xyzw], matrix[:row|:col], euler:SEQ[:deg] (SEQ e.g. ZYX intrinsic, xyz extrinsic), "
    "axisangle[:deg], rotvec[:deg], mrp, gibbs, 6d"
)

EULER_SEQUENCES = tuple(
    a + b + c
    for a in _AXES
    for b in _AXES
    for c in _AXES
    if a != b and b != c
)


@dataclass(frozen=True)
class Spec:
    """A parsed rotation representation."""

    kind: str
    layout: str | None = None  # quat: wxyz/xyzw; matrix: row/col; euler: the sequence
    degrees: bool = False

    @property
    def ncols(self) -> int:
        return _KINDS[self.kind][0]

    @property
    def code(self) -> int:
        return KIND_CODES[self.kind]

    @property
    def is_quat(self) -> bool:
        return self.kind == "quat"

    @property
    def angle_scale(self) -> float:
        """Factor from this spec's angle unit to radians."""
        return math.pi / 180.0 if self.degrees else 1.0

    @property
    def euler_axes(self) -> tuple[int, int, int]:
        """Axis indices (0=x) of an Euler sequence, in the order written."""
        return tuple(_AXES.index(ch) for ch in self.layout.lower())

    @property
    def extrinsic(self) -> bool:
        return self.kind == "euler" and self.layout.islower()

    @property
    def text(self) -> str:
        parts = [self.kind]
        if self.layout is not None:
            parts.append(self.layout)
        if self.degrees:
            parts.append("deg")
        return ":".join(parts)

    def __str__(self) -> str:  # pragma: no cover - trivial
        return self.text

    def default_suffixes(self) -> tuple[str, ...]:
        """Standard output column names (appended to a group's prefix)."""
        k = self.kind
        if k == "quat":
            return tuple("q" + c for c in self.layout)
        if k == "matrix":
            if self.layout == "row":
                return tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
            return tuple(f"r{i}{j}" for j in (1, 2, 3) for i in (1, 2, 3))
        if k == "euler":
            unit = "_deg" if self.degrees else ""
            return tuple(f"{ch}{i + 1}{unit}" for i, ch in enumerate(self.layout))
        if k == "axisangle":
            return ("ax", "ay", "az", "angle_deg" if self.degrees else "angle")
        if k == "rotvec":
            unit = "_deg" if self.degrees else ""
            return tuple(f"rv{c}{unit}" for c in "xyz")
        if k == "mrp":
            return ("mrpx", "mrpy", "mrpz")
        if k == "gibbs":
            return ("gx", "gy", "gz")
        return ("r11", "r21", "r31", "r12", "r22", "r32")  # 6d


def parse_spec(text: str, option: str | None = None) -> Spec:
    """Parse a spec string (``'quat:xyzw'``, ``'euler:ZYX:deg'``, ``'matrix'``, ...).

    Parameters
    ----------
    text : str or Spec
        One of the forms of ``VALID_FORMS`` (a Spec is returned as it is).
    option : str, optional
        The option named in the error message (``'--from'``).

    Returns
    -------
    Spec
        Its ``kind``, ``layout``, ``degrees`` and ``ncols``; ``str()`` gives the full form.

    Raises
    ------
    rotcli.errors.RotcliUsageError
        A text that is no spec; the message lists the valid forms.

    Examples
    --------
    >>> import rotcli
    >>> s = rotcli.parse_spec("euler:ZYX:deg")
    >>> s.kind, s.layout, s.degrees, s.ncols, str(s)
    ('euler', 'ZYX', True, 3, 'euler:ZYX:deg')
    >>> str(rotcli.parse_spec("quat"))
    'quat:wxyz'
    """
    if isinstance(text, Spec):
        return text
    where = f"{option}: " if option else ""
    raw = str(text).strip()

    def bad(why: str) -> RotcliUsageError:
        return RotcliUsageError(
            f"{where}invalid rotation spec {raw!r} ({why}); valid forms: {VALID_FORMS}",
            option=option,
        )

    parts = raw.split(":")
    kind = parts[0].lower()
    if kind in ("quaternion", "q"):
        kind = "quat"
    elif kind in ("rotmat", "mat", "dcm"):
        kind = "matrix"
    elif kind in ("axis-angle", "axis_angle"):
        kind = "axisangle"
    elif kind in ("rotationvector", "rotation_vector", "rotvector"):
        kind = "rotvec"
    elif kind in ("rodrigues",):
        kind = "gibbs"
    if kind not in _KINDS:
        raise bad(f"unknown representation {parts[0]!r}")
    ncols, default_layout, layouts, takes_deg = _KINDS[kind]
    rest = parts[1:]
    degrees = False
    if rest and rest[-1].lower() in ("deg", "degrees"):
        if not takes_deg:
            raise bad(f"{kind} has no angles, so ':deg' does not apply")
        degrees = True
        rest = rest[:-1]
    elif rest and rest[-1].lower() in ("rad", "radians"):
        if not takes_deg:
            raise bad(f"{kind} has no angles, so ':rad' does not apply")
        rest = rest[:-1]

    if kind == "euler":
        if len(rest) != 1:
            raise bad("euler needs a sequence such as euler:ZYX or euler:xyz:deg")
        seq = rest[0]
        if len(seq) != 3 or not (seq.isupper() or seq.islower()) or any(
            ch not in _AXES for ch in seq.lower()
        ):
            raise bad("the sequence is three letters of x, y, z, all upper or all lower case")
        low = seq.lower()
        if low[0] == low[1] or low[1] == low[2]:
            raise bad("neighbouring axes of an Euler sequence must differ")
        return Spec("euler", seq, degrees)

    if len(rest) > 1:
        raise bad("too many ':' parts")
    if rest:
        layout = rest[0].lower()
        if layout not in (layouts or ()):
            raise bad(f"{kind} has no layout {rest[0]!r}")
    else:
        layout = default_layout
    return Spec(kind, layout, degrees)


def all_specs() -> list[Spec]:
    """Every distinct spec (59 of them): the set the tests run over."""
    out = [Spec("quat", "wxyz"), Spec("quat", "xyzw"), Spec("matrix", "row"), Spec("matrix", "col")]
    for seq in EULER_SEQUENCES:
        for s in (seq.upper(), seq):
            out.append(Spec("euler", s, False))
            out.append(Spec("euler", s, True))
    for kind in ("axisangle", "rotvec"):
        out.append(Spec(kind, None, False))
        out.append(Spec(kind, None, True))
    out += [Spec("mrp"), Spec("gibbs"), Spec("6d")]
    return out

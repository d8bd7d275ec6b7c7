"""Gyro columns found by name, for `rotcli guess` without ``--gyro``.

A triple of columns whose names differ only in the axis (x, y, z, or [0], [1], [2]) after a
gyro-like word: ``gx gy gz``, ``gyro_x``, ``Gyr_X`` (Xsens), ``scaledGyroX`` (MicroStrain),
``angular_velocity.x`` (ROS), ``w_RS_S_x [rad s^-1]`` (EuRoC's IMU), ``gyro_rad[0]`` (PX4).
After the axis only a unit may follow (``[rad s^-1]``, ``(deg/s)``, ``_deg_per_s``, ``_dps``),
so ``gyro_x_bias`` is not a gyro.  Names with "gyro" in them rank above "angular velocity/rate" and "omega", which rank above a
bare ``w``/``g``; a triple is used only when it is the one triple of the best rank found
(otherwise the note lists them and ``--gyro`` chooses).
"""

from __future__ import annotations

import re

_NAME = re.compile(
    r"^(?P<pre>.*?)(?P<base>gyroscope|gyro|gyr|angular[ _.]?velocity|angular[ _.]?rate|ang[ _]?vel|omega|w|g)"
    r"(?P<mid>(?:_(?-i:[A-Z]{1,3})|_rad|_deg)*)(?P<sep>[ _.]?)(?P<ax>[xyz]|\[[012]\])(?P<suf>(?:\s*[\[(][^\])]*[\])]|_(?:deg|rad)_per_s|_(?:dps|rps))?)$",
    re.I)
_RANK = {"gyroscope": 0, "gyro": 0, "gyr": 0, "w": 2, "g": 2}
_AXIS = {"x": 0, "y": 1, "z": 2, "[0]": 0, "[1]": 1, "[2]": 2}


def _rank(base: str) -> int:
    return _RANK.get(base.lower(), 1)


def find_gyro(columns, exclude=()) -> tuple[tuple | None, str | None]:
    """(the gyro triple in x, y, z order or None, a note for the user or None)."""
    exclude = set(exclude)
    triples: dict = {}
    for c in columns:
        if c in exclude or not isinstance(c, str):
            continue
        m = _NAME.match(c.strip())
        if m is None:
            continue
        base, pre = m.group("base"), m.group("pre")
        if base.lower() in ("w", "g") and pre and pre[-1] not in "_. ":
            continue  # 'lag_x' is not a gyro: a bare letter must start the name or follow a separator
        ax = m.group("ax").lower()
        key = (pre, base, m.group("mid"), m.group("sep"), ax.startswith("["), m.group("suf"))
        triples.setdefault(key, [None, None, None])[_AXIS[ax]] = c
    whole = [(k, tuple(v)) for k, v in triples.items() if None not in v]
    if not whole:
        return None, None
    best = min(_rank(k[1]) for k, _ in whole)
    top = [t for k, t in whole if _rank(k[1]) == best]
    if len(top) == 1:
        others = [t for _, t in whole if t != top[0]]
        more = f" (also {'; '.join(','.join(t) for t in others)})" if others else ""
        return top[0], f"gyro columns found by name: {','.join(top[0])}{more}; --gyro GX,GY,GZ chooses others"
    return None, ("several gyro-like column triples (" + "; ".join(",".join(t) for t in top)
                  + "): give --gyro GX,GY,GZ to use one")

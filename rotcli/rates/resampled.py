"""``resample --angvel/--angacc``: the analytic rates of the curve resample draws (docs/rates.md).

:class:`CurveRates` is handed to :func:`rotcli.resampling.tables.resample_table` (``rates=``),
which calls :meth:`CurveRates.track` for each track with its sorted keys and output times,
and :meth:`CurveRates.layout` for the output columns.  The keys are taken in the output's
frame first (``--axes/--pre/--post/--invert`` are constant maps, which commute with slerp and
squad), so the rates are those of the rotations written, in that frame.
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliUsageError
from ..specs import parse_spec
from .arrays import _curve_rates
from .options import place, rate_names

QUAT = parse_spec("quat")


class CurveRates:
    """The rate columns of resample: ``rates`` (RateOption each), the names from --out-columns
    (``given``: per group, or None)."""

    def __init__(self, rates, given=None):
        self.rates = tuple(rates)
        self.given = given
        self.names = {}
        self.scale = 1.0  # seconds per unit of the time column (set by resample_table)

    def check(self, plans) -> None:
        if plans.reference is not None:
            raise RotcliUsageError(
                f"resample {self.rates[0].option} with --relative-to: the relative rotation is not one of the "
                "curves resample draws; resample first, then `rotcli convert --angvel ... --relative-to`",
                option=self.rates[0].option)

    def _bind(self, plans) -> None:
        if self.names:
            return
        self.check(plans)
        for gi, g in enumerate(plans.groups):
            if plans.drop_reference and gi == plans.reference:
                continue
            given = self.given[gi] if self.given else None
            self.names[gi] = rate_names(g.prefix, self.rates, given)
            if len(self.names[gi]) != 3 * len(self.rates):
                raise RotcliUsageError(f"--out-columns: the rate columns of {g.label} need "
                                       f"{3 * len(self.rates)} names", option="--out-columns")

    def layout(self, out_names, plans) -> list:
        """The output columns with each group's rate columns after its own."""
        self._bind(plans)
        after = {[n for n in plans.groups[gi].out_names if n is not None][-1]: names for gi, names in self.names.items()}
        return place(out_names, after)

    def track(self, tt, nt, inputs, plans, conv, method, extrapolate, gap, where) -> dict:
        """{rate column: (m,) values} of one track: ``tt`` its sorted key times, ``nt`` the
        output times, ``inputs`` each group's key values in its own spec."""
        self._bind(plans)
        out = {}
        nt = np.asarray(nt)
        for gi, (group, vals) in enumerate(zip(plans.groups, inputs)):
            if gi not in self.names:
                continue
            res = conv.convert_array(vals, group.spec, QUAT, frame=plans.frame)
            q = np.asarray(res.values, dtype=np.float64)
            gw = where + (f"group {group.label}: " if len(plans.groups) > 1 else "")
            for r, opt in enumerate(self.rates):
                v = _curve_rates(opt.order, tt, self.scale, q, QUAT, opt.frame, gap, nt, method, extrapolate,
                                 False, None, conv, gw)
                if opt.unit == "deg":
                    v = v * (180.0 / np.pi)
                for j in range(3):
                    out[self.names[gi][3 * r + j]] = np.ascontiguousarray(v[:, j], dtype=np.float64)
        return out

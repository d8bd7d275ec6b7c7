"""Alignment for compare: constant rotations between REF and EST, and Umeyama for positions.

Rotations (quaternions wxyz, Hamilton; R rotates vectors, docs/frames.md)
    The chordal distance of two rotations is ``|R1 - R2|_F^2 = 8 (1 - (q1 . q2)^2)``, so the
    chordal least-squares constant maximises a sum of squared quaternion dot products, a
    quadratic form ``a^T M a`` on unit 4-vectors: its optimum is the eigenvector of M's
    largest eigenvalue, whatever the signs of the data (each term is ``v v^T``).

    - ``world``: REF ~ A . EST.  ``q_ref . (a q_est) = (q_ref q_est^-1) . a``, so
      ``M = sum v v^T`` with ``v = q_ref q_est^-1``.
    - ``body``: REF ~ EST . B.  ``v = q_est^-1 q_ref``.
    - ``yaw``: A about the unit axis u only, ``a = (cos(psi/2), sin(psi/2) u)``: the same M
      restricted to the plane spanned by (1, 0, 0, 0) and (0, u): the top eigenvector of a
      2x2 matrix (optimal within that family).
    - ``both``: REF ~ A . EST . B (robot-world/hand-eye).  Started from B0, the Kabsch
      (Wahba) rotation of the hand-eye relation ``axis(EST_i^-1 EST_i+k) = B axis(REF_i^-1
      REF_i+k)`` of rotation vectors of the relative motions, and then alternating
      minimisation: A optimal for the current B (world on EST . B), then B optimal for that
      A (body on A . EST).  Each step is the exact optimum of the cost in one unknown, so
      the cost never increases.  It stops when both A and B change by less than ``tol``
      (1e-13 rad) in one round, or after ``max_iter`` (1000) rounds, with ``converged``
      saying which.

    The solution is given back as rotcli's own ``--pre``/``--post`` spec strings
    (``quat=w,x,y,z`` with every digit of the float64 values): converting EST with
    ``Frame.build(pre=..., post=...)`` (or ``rotcli convert --pre ... --post ...``) gives
    A . EST . B.

Positions
    Umeyama (1991): the rotation R, translation t and, for ``sim3``, scale s minimising
    ``sum |p_ref - (s R p_est + t)|^2`` (SVD of the cross-covariance, with the reflection
    guard), as evo's ``-a`` / ``-as`` define it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..reference.convert import quat_from_rotmat, quat_multiply
from ..reference.resample import quat_conj, quat_log, rotation_angle

ALIGN = ("none", "world", "body", "both", "yaw")
ALIGN_POSITIONS = ("none", "se3", "sim3")
UP = {"x": 1, "y": 2, "z": 3}
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _top_eigenvector(m: np.ndarray) -> np.ndarray:
    w, v = np.linalg.eigh(m)
    a = v[:, -1]
    return a if a[0] >= 0 else -a


def _moment(v: np.ndarray) -> np.ndarray:
    return v.T @ v


def solve_world(ref_q: np.ndarray, est_q: np.ndarray) -> np.ndarray:
    """A (wxyz) minimising the chordal cost of REF ~ A . EST."""
    return _top_eigenvector(_moment(quat_multiply(ref_q, quat_conj(est_q))))


def solve_body(ref_q: np.ndarray, est_q: np.ndarray) -> np.ndarray:
    """B (wxyz) minimising the chordal cost of REF ~ EST . B."""
    return _top_eigenvector(_moment(quat_multiply(quat_conj(est_q), ref_q)))


def solve_yaw(ref_q: np.ndarray, est_q: np.ndarray, up: str = "z") -> np.ndarray:
    """A about the ``up`` axis (x, y or z) minimising the chordal cost of REF ~ A . EST."""
    if up not in UP:
        raise RotcliUsageError(f"up {up!r}: use one of x, y, z", option="--up")
    m = _moment(quat_multiply(ref_q, quat_conj(est_q)))
    k = UP[up]
    sub = m[np.ix_([0, k], [0, k])]
    c, s = _top_eigenvector(sub)
    a = np.zeros(4)
    a[0], a[k] = c, s
    return a / np.linalg.norm(a)


def chordal_cost(ref_q, est_q, a=IDENTITY, b=IDENTITY) -> float:
    """Mean chordal distance squared, 8 (1 - (q_ref . a q_est b)^2), over the rows."""
    q = quat_multiply(quat_multiply(a, est_q), b)
    dot = np.einsum("ij,ij->i", ref_q, q)
    return float(np.mean(8.0 * (1.0 - dot * dot)))


def _rotvec(q: np.ndarray) -> np.ndarray:
    """Half-angle vectors of the short way round (q or -q with w >= 0)."""
    return quat_log(np.where(q[:, :1] < 0, -q, q))


def _hand_eye_start(ref_q: np.ndarray, est_q: np.ndarray) -> np.ndarray:
    """B0 from the rotation vectors of relative motions: r_est = B r_ref (Kabsch)."""
    n = ref_q.shape[0]
    k = max(1, n // 20)
    r_ref = _rotvec(quat_multiply(quat_conj(ref_q[:-k]), ref_q[k:]))
    r_est = _rotvec(quat_multiply(quat_conj(est_q[:-k]), est_q[k:]))
    h = r_ref.T @ r_est  # sum r_ref r_est^T
    u, s, vt = np.linalg.svd(h)
    if s[1] <= 1e-12 * max(s[0], 1e-300):
        return solve_body(ref_q, est_q)  # motions about one axis: no hand-eye start
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return quat_from_rotmat(r[None])[0]


@dataclass(frozen=True)
class RotationAlignment:
    """REF ~ A . EST . B; ``pre``/``post``: the same as rotcli ``--pre``/``--post`` specs."""

    method: str
    a: np.ndarray = field(default_factory=lambda: IDENTITY.copy())
    b: np.ndarray = field(default_factory=lambda: IDENTITY.copy())
    iterations: int = 0
    converged: bool = True
    cost: float = 0.0

    @property
    def pre(self) -> list:
        return [] if self.method in ("none", "body") else [quat_spec(self.a)]

    @property
    def post(self) -> list:
        return [quat_spec(self.b)] if self.method in ("body", "both") else []

    @property
    def options(self) -> str:
        """The solution as command-line options, e.g. ``--pre quat=... --post quat=...``."""
        return " ".join([f"--pre {s}" for s in self.pre] + [f"--post {s}" for s in self.post])

    def apply(self, q: np.ndarray) -> np.ndarray:
        """A . q . B for (n, 4) quaternions (wxyz)."""
        return quat_multiply(quat_multiply(self.a, q), self.b)


def quat_spec(q) -> str:
    """``quat=w,x,y,z`` with each float64 written to round-trip exactly."""
    return "quat=" + ",".join(repr(float(v)) for v in q)


def solve_both(ref_q, est_q, tol: float = 1e-13, max_iter: int = 1000):
    """(A, B, rounds, converged) for REF ~ A . EST . B by alternating minimisation."""
    b = _hand_eye_start(ref_q, est_q)
    a = solve_world(ref_q, quat_multiply(est_q, b))
    for it in range(1, max_iter + 1):
        b_new = solve_body(ref_q, quat_multiply(a, est_q))
        a_new = solve_world(ref_q, quat_multiply(est_q, b_new))
        moved = max(float(rotation_angle(a, a_new)), float(rotation_angle(b, b_new)))
        a, b = a_new, b_new
        if moved < tol:
            return a, b, it, True
    return a, b, max_iter, False


def align_rotations(ref_q: np.ndarray, est_q: np.ndarray, method: str = "world", up: str = "z",
                    tol: float = 1e-13, max_iter: int = 1000) -> RotationAlignment:
    """The constant rotation(s) REF ~ A . EST . B of ``method``, optimal in the chordal metric.

    Parameters
    ----------
    ref_q, est_q : ndarray, shape (n, 4)
        Matched unit quaternions (w, x, y, z), n >= 3; either sign of each row.
    method : {"world", "body", "both", "yaw", "none"}
        A only, B only, A and B (alternating minimisation from a hand-eye start), A about
        the ``up`` axis only (``"x"``, ``"y"`` or ``"z"``), or nothing.
    tol, max_iter
        ``both``: stop when A and B move less than ``tol`` rad in a round, or after
        ``max_iter`` rounds (``converged`` says which).

    Returns
    -------
    RotationAlignment
        ``a``, ``b`` (wxyz), ``pre``/``post`` (rotcli spec strings), ``options``
        (``--pre ... --post ...``), ``cost`` (mean chordal distance squared), ``apply``.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> from scipy.spatial.transform import Rotation
    >>> est = Rotation.random(2000, random_state=0).as_quat(scalar_first=True)
    >>> a = Rotation.from_euler("z", 30, degrees=True).as_quat(scalar_first=True)
    >>> ref = rotcli.Frame.build(pre=[a]).apply(est)                  # REF = A . EST
    >>> sol = rotcli.align_rotations(ref, est, "yaw", up="z")
    >>> round(float(np.degrees(2 * np.arctan2(sol.a[3], sol.a[0]))), 9)
    30.0
    >>> sol.options.startswith("--pre quat=0.96592582628906")
    True
    """
    if method not in ALIGN:
        raise RotcliUsageError(f"align {method!r}: use one of {', '.join(ALIGN)}", option="--align")
    if method == "none":
        return RotationAlignment("none")
    n = ref_q.shape[0]
    if n < 3:
        raise RotcliError(f"alignment needs at least 3 matched rows, got {n}; widen the align window "
                          "or give a longer overlap")
    a = b = IDENTITY
    rounds, converged = 0, True
    if method == "world":
        a = solve_world(ref_q, est_q)
    elif method == "body":
        b = solve_body(ref_q, est_q)
    elif method == "yaw":
        a = solve_yaw(ref_q, est_q, up)
    else:
        a, b, rounds, converged = solve_both(ref_q, est_q, tol, max_iter)
    return RotationAlignment(method, a, b, rounds, converged, chordal_cost(ref_q, est_q, a, b))


@dataclass(frozen=True)
class PositionAlignment:
    """p_ref ~ scale * R p_est + t."""

    method: str
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    scale: float = 1.0

    def apply(self, p: np.ndarray) -> np.ndarray:
        return self.scale * (p @ self.rotation.T) + self.translation


def umeyama(ref_p: np.ndarray, est_p: np.ndarray, method: str = "se3") -> PositionAlignment:
    """Umeyama's least-squares SE(3) (``se3``) or Sim(3) (``sim3``) of EST's points onto REF's.

    Parameters
    ----------
    ref_p, est_p : ndarray, shape (n, 3)
        Matched points, n >= 3, not all on one line.
    method : {"se3", "sim3", "none"}

    Returns
    -------
    PositionAlignment
        ``rotation`` (3x3), ``translation``, ``scale`` (1 for se3) with
        ``ref_p ~ scale * rotation @ est_p + translation``; ``apply(points)``.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> p = np.random.default_rng(0).normal(size=(100, 3))
    >>> sol = rotcli.align_positions(2.5 * p + [1.0, 2.0, 3.0], p, "sim3")
    >>> round(sol.scale, 12), np.round(sol.translation, 12).tolist()
    (2.5, [1.0, 2.0, 3.0])
    """
    if method not in ALIGN_POSITIONS:
        raise RotcliUsageError(f"align_positions {method!r}: use one of {', '.join(ALIGN_POSITIONS)}",
                               option="--align-positions")
    if method == "none":
        return PositionAlignment("none")
    n = ref_p.shape[0]
    if n < 3:
        raise RotcliError(f"position alignment needs at least 3 matched rows, got {n}")
    mx, my = est_p.mean(axis=0), ref_p.mean(axis=0)
    x, y = est_p - mx, ref_p - my
    var_x = float(np.sum(x * x)) / n
    cov = (y.T @ x) / n
    u, d, vt = np.linalg.svd(cov)
    if np.count_nonzero(d > np.finfo(float).eps) < 2:
        raise RotcliError("position alignment: the points lie on a line (or one point); "
                          "Umeyama's rotation is not defined")
    s = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2] = -1.0
    r = (u * s) @ vt
    c = float(np.sum(d * s)) / var_x if method == "sim3" else 1.0
    return PositionAlignment(method, r, my - c * (r @ mx), c)

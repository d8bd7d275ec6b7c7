"""Angular velocity and acceleration of rotation tracks, and orientation from a gyro (issue 24).

Array level (docs/rates.md)::

    w = rotcli.angular_velocity(t, quats, frame="body")           # (n, 3) rad/s
    a = rotcli.angular_acceleration(t, quats, frame="world")      # (n, 3) rad/s^2
    w2 = rotcli.angular_velocity(t, quats, new_times=t2, method="squad")   # of resample's curve
    q = rotcli.integrate(t, gyro, frame="body", method="midpoint")          # (n, 4)

The command-line options (``--angvel``, ``--angacc``, ``rotcli integrate``) come with
issue 23's file-level functions.
"""

from .arrays import angular_acceleration, angular_velocity
from .integration import IntegrateInfo, integrate
from .samples import RateStream

__all__ = ["angular_velocity", "angular_acceleration", "integrate", "IntegrateInfo", "RateStream"]

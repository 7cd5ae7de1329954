"""Passive joint moments of the muscle-driven joints (hip, knee, ankle), NumPy or CasADi alike.

The moments of the tissues other than the nine muscle-tendon units, stiff near the limits of
each joint's range and a small viscous damping, as PredSim models them:

``tau = K1 exp(K2 (q - theta2)) + K3 exp(K4 (q - theta1)) - d qd``

with the coefficients of Anderson (1999, PhD thesis, The University of Texas at Austin; PredSim's
``PreProcessing/default_coord_lim_torq_coeff.csv``, commit a50fb31d) in OpenSim's coordinate signs
(those of :class:`~walkassist.model.HumanModel`) and ``d = 0.1 N m s/rad`` (PredSim's
``S.subject.damping_coefficient_all_dofs``). The first term resists the upper end of the range
(flexion of hip, extension of knee, dorsiflexion of ankle), the second the lower one. They are not
scaled with body size (PredSim does not either). Lumbar and neck stay torque-driven and get none.
"""

from __future__ import annotations

from ...core import backend as bk

#: ``(K1 N m, K2 1/rad, K3 N m, K4 1/rad, theta1 rad, theta2 rad)`` per coordinate kind.
LIMIT_COEFFICIENTS = {
    "hip_flexion": (-2.44, 5.05, 1.51, -21.88, -0.6981, 1.81),
    "knee_angle": (-6.09, 33.94, 11.03, -11.33, -2.4, 0.13),
    "ankle_angle": (-2.03, 38.11, 0.18, -12.12, -0.74, 0.52),
}


def limit_moment(kind: str, angle):
    """Passive moment at the range limits of a coordinate kind (``"knee_angle"``...), N m."""
    k1, k2, k3, k4, theta1, theta2 = LIMIT_COEFFICIENTS[kind]
    return k1 * bk.exp(k2 * (angle - theta2)) + k3 * bk.exp(k4 * (angle - theta1))


def passive_moment(kind: str, angle, rate, damping: float):
    """``limit_moment(kind, angle) - damping * rate``, N m (``rate`` in rad/s, ``damping`` N m s/rad)."""
    return limit_moment(kind, angle) - damping * rate

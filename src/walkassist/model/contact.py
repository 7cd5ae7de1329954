"""Foot-ground contact: smooth point forces at points on each foot sole.

The law is written once with :mod:`walkassist.core.backend` and serves NumPy and CasADi alike.

Notes
-----
For a contact point at height ``y`` (ground at ``y = 0``) moving at ``(v_x, v_y)``, penetration
``x = -y`` and its rate ``xdot = -v_y``:

* smoothed penetration ``x_s = (x + sqrt(x^2 + delta^2)) / 2`` (> 0 everywhere, so the force and
  its gradient never vanish exactly in the air; at ``x = 0`` it is ``delta / 2``);
* elastic part ``F_k = k x_s^e`` (Hertz exponent ``e``);
* damping ``F_c = c(x) xdot`` with ``c(x) = c_max S(x / d_max)``, ``S`` the quintic smoothstep (C2), so
  damping rises from 0 at first touch to ``c_max`` at penetration ``d_max`` (the IMPACT law of
  multibody codes, MSC ADAMS' ``IMPACT`` function);
* normal force ``F_N = smax(F_k + F_c, eps S(x / d_max))`` with ``smax(z, eps) =
  (z + sqrt(z^2 + eps^2)) / 2``: the ground can push but never pull. The smoothing width is zero in
  the air (where ``F_N = F_k`` exactly) and ``eps`` once in contact;
* friction ``F_T = -mu F_N tanh(v_x / v_s)`` (Coulomb, smoothed around zero slip speed).

Default values and their sources: ``e = 1.5`` (Hertz contact of a curved sole), ``k = 1e6
N/m^1.5`` and ``c_max = 1000 N s/m`` at ``d_max = 1 mm`` (orders used for shoe-floor contact in
multibody gait models: static penetration of a few millimetres under body weight, close to
critical damping; e.g. Millard & Kubica, Multibody Syst Dyn 2019, and OpenSim's 2D walking
example, whose Hertz spheres have k ~ 3e6 N/m^1.5), ``mu = 0.8`` (rubber sole on a floor),
``v_s = 0.05 m/s`` (slip-speed smoothing: gait2d uses 0.01-0.05 m/s), ``delta = 0.5 mm``,
``eps = 10 N`` (a narrower clamp made IPOPT's Hessian ill-conditioned).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..core import backend as B
from ..errors import InputError

#: Vertical contact force above which a foot, or a contact point, counts as on the ground, N (the
#: gait events of prediction, lab data and the devices' clutches).
CONTACT_THRESHOLD_N = 20.0


@dataclass(frozen=True)
class ContactParameters:
    """Parameters of the foot-ground contact law (SI units; see module Notes).

    Attributes
    ----------
    stiffness : float
        ``k``, N / m^e.
    exponent : float
        ``e``, dimensionless.
    damping : float
        ``c_max``, N s / m.
    damping_depth : float
        ``d_max``, penetration at which damping is full, m.
    friction : float
        Coulomb coefficient ``mu``.
    slip_velocity : float
        ``v_s``, m/s.
    penetration_smoothing : float
        ``delta``, m.
    force_smoothing : float
        ``eps``, N.
    points : tuple of (str, float)
        Contact points on each sole: a name and the position along the sole as a fraction of foot
        length from the heel (0 = heel, 1 = toe tip). The forefoot point sits at 0.7, under the
        metatarsal heads (OpenSim's gait models put the metatarsophalangeal joint at about 0.68 of
        our foot length), where the rigid foot rolls off (docs/kinetics_experiments.md: with the
        pelvis and trunk geometry of :class:`~walkassist.model.HumanModel`, 0.7 instead of 0.8
        raised the design transfer at 1.3 m/s from 74 to 97 %).
    """

    stiffness: float = 1.0e6
    exponent: float = 1.5
    damping: float = 1000.0
    damping_depth: float = 1.0e-3
    friction: float = 0.8
    slip_velocity: float = 0.05
    penetration_smoothing: float = 5.0e-4
    force_smoothing: float = 10.0
    points: tuple[tuple[str, float], ...] = (("heel", 0.0), ("toe", 0.7))

    def __post_init__(self):
        positive = ("stiffness", "exponent", "damping_depth", "slip_velocity",
                    "penetration_smoothing", "force_smoothing")
        for name in positive:
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 < value < float("inf")):
                raise InputError(f"contact.{name}", value, "a finite number > 0")
        for name in ("damping", "friction"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 <= value < float("inf")):
                raise InputError(f"contact.{name}", value, "a finite number >= 0")
        if not self.points:
            raise InputError("contact.points", self.points, "at least one (name, fraction) pair")
        names = [p[0] for p in self.points]
        if len(set(names)) != len(names):
            raise InputError("contact.points", names, "distinct point names")
        for name, fraction in self.points:
            if isinstance(fraction, bool) or not (isinstance(fraction, (int, float)) and 0.0 <= fraction <= 1.0):
                raise InputError(f"contact.points[{name!r}]", fraction, "a fraction of foot length in [0, 1]")

    def with_(self, **changes) -> "ContactParameters":
        """A copy with some fields changed (for continuation from soft to stiff contact)."""
        return replace(self, **changes)


def contact_force(params: ContactParameters, height, vx, vy):
    """Ground reaction force on one contact point (N), as ``(F_x, F_y)`` columns.

    Parameters
    ----------
    params : ContactParameters
    height : column
        Height of the point above the ground, m.
    vx, vy : columns
        Velocity of the point, m/s.
    """
    x = -height
    xs = B.smooth_max0(x, params.penetration_smoothing)
    elastic = params.stiffness * B.power(xs, params.exponent)
    ramp = B.smoothstep(x / params.damping_depth)
    normal = B.smooth_max0(elastic - params.damping * ramp * vy, params.force_smoothing * ramp)
    tangential = -params.friction * normal * B.tanh(vx / params.slip_velocity)
    return tangential, normal

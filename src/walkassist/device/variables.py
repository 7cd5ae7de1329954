"""The device in the gait NLP: which devices a half-cycle prediction can carry, their numbers as
NLP parameters or as affine functions of design variables, and their records in a gait's files.

Notes
-----
The half-cycle problem (:mod:`walkassist.gait.nlp`) mirrors the first half of the cycle into the
second, so the devices must be a mirror-symmetric set: every device's mirror (right and left leg
bodies or joints exchanged, :meth:`~walkassist.device.protocol.Device.mirror`) is in the set with
the same numbers, its free length, lock or clutch window within
:data:`MIRROR_FREE_LENGTH_TOLERANCE_M` (m, rad, fraction of the cycle) (a spring between shared
bodies, pelvis to trunk, is its own mirror). Each device enters the dynamics with its own layout
(:mod:`.protocol`) and numbers: a band's six (:data:`~walkassist.device.spring.SPRING_PARAMETERS`),
a rotary spring's two (five clutched), a clutched band's nine.

Design variables of the band spring (one set; both legs' springs share them, mirror images):
within the u bands of a placement (an end stays on its body) ``s_i = (u_i - u_b) / 0.2`` in [0, 1]
and ``w_i = v_i / 0.05 m`` in [-1, 1]; the stiffness ``k = 10^4 N/m x kappa`` within the stiffness
bounds; the free length ``l_s = l_0 lambda`` with ``lambda`` in [0.9, 1.1] (paper Eq. 4's range),
``l_0`` a reference length (the spring length at initial contact on the unassisted gait). The
body-frame point is affine in ``(s, w)`` within a band (:mod:`.design_space`), so the springs'
numbers are ``theta = M d + c`` (:class:`SpringDesignVariables`, :func:`design_map`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model import HumanModel
from .clutched import ClutchedBand  # noqa: F401 (defines the kind: DEVICE_KINDS)
from .design import FREE_LENGTH_SCALE
from .design_space import BAND_WIDTH, DesignSpace, band_of, body_name
from .protocol import DEVICE_KINDS, Device, Layout
from .rotary import RotarySpring  # noqa: F401 (defines the kind: DEVICE_KINDS)
from .spring import SPRING_PARAMETERS, BandLayout, Spring

#: Design variables of the band spring in the NLP (module Notes).
DESIGN_VARIABLES = ("s1", "w1", "s2", "w2", "kappa", "lambda")
#: Scale of the stiffness variable, N/m; of the offset variables, m.
STIFFNESS_SCALE_N_PER_M = 1e4
V_SCALE_M = 0.05
#: Range of ``lambda = l_s / l_0`` (paper Eq. 4: ``l_s = l_0 (1 + 0.1 d_s)``, ``|d_s| <= 1``).
FREE_LENGTH_RATIO = (1.0 - FREE_LENGTH_SCALE, 1.0 + FREE_LENGTH_SCALE)


@dataclass(frozen=True)
class SpringDesignVariables:
    """Spring numbers that are decision variables of the NLP: ``theta = matrix d + offset``.

    Attributes
    ----------
    names : tuple of str
        One per design variable ``d`` (dimensionless, chosen by the caller to be of order 1).
    matrix : tuple of tuple of float
        ``(6 n_springs) x len(names)``: rows in the order of the springs and, per spring,
        :data:`~walkassist.device.spring.SPRING_PARAMETERS` (m, N/m per unit ``d``).
    offset : tuple of float
        ``6 n_springs`` numbers, m and N/m.
    lower, upper : tuple of float
        Bounds of ``d``.
    """

    names: tuple
    matrix: tuple
    offset: tuple
    lower: tuple
    upper: tuple

    def __post_init__(self):
        matrix = np.asarray(self.matrix, dtype=float)
        m = len(self.names)
        if matrix.ndim != 2 or matrix.shape[1] != m or matrix.shape[0] % len(SPRING_PARAMETERS):
            raise InputError("design.matrix", f"shape {matrix.shape}",
                             f"(6 per spring) x {m} numbers, one column per design variable")
        for name in ("offset", "lower", "upper"):
            size = matrix.shape[0] if name == "offset" else m
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (size,) or np.any(np.isnan(value)):
                raise InputError(f"design.{name}", getattr(self, name), f"{size} numbers")
            object.__setattr__(self, name, tuple(value.tolist()))
        if np.any(np.array(self.lower) > np.array(self.upper)):
            raise InputError("design.lower", self.lower, "bounds not above design.upper")
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "matrix", tuple(tuple(row) for row in matrix.tolist()))

    def values(self, d) -> np.ndarray:
        """``theta = matrix d + offset`` (m, N/m)."""
        return np.asarray(self.matrix) @ np.asarray(d, dtype=float) + np.asarray(self.offset)


#: Largest difference of the free lengths of a spring and its mirror, m. The free lengths of the
#: paper's rule (Eq. 4) are each leg's spring length at its own initial contact; on a gait
#: predicted with left/right symmetry they agree to the solver's tolerance, far below this.
MIRROR_FREE_LENGTH_TOLERANCE_M = 1e-6


def as_layouts(entries) -> tuple[Layout, ...]:
    """Device layouts, a plain ``(body1, body2)`` pair read as a band's (:class:`BandLayout`)."""
    return tuple(e if isinstance(e, Layout) else BandLayout(*e) for e in entries)


def _tolerances(layout: Layout) -> np.ndarray:
    """Per number, how far a device's and its mirror's may differ (module Notes): 0, except the
    free length or lock and the clutch window (resolved on each leg's own motion)."""
    names = layout.parameter_names
    loose = {"free_length", "lock_length", "rest_angle", "engage", "release"} if layout.lock_index is not None \
        else {"free_length"}
    return np.array([MIRROR_FREE_LENGTH_TOLERANCE_M if n in loose else 0.0 for n in names])


def spring_layout(model: HumanModel, springs) -> tuple[tuple, np.ndarray]:
    """The layouts and numbers of a mirror-symmetric set of devices (module Notes).

    Parameters
    ----------
    model : HumanModel
    springs : sequence of Device or None
        Bands (:class:`~walkassist.device.spring.Spring`), clutched bands, rotary springs, each with
        its numbers known (a clutched device worn on a motion, :meth:`Device.on`). None or empty:
        no devices.

    Returns
    -------
    layouts : tuple
        One per device (:mod:`.protocol`; a band's is its ``(body1, body2)``).
    numbers : ndarray
        The devices' numbers, concatenated in order (m, N/m, N m/rad, rad, fractions of the cycle).

    Raises
    ------
    InputError
        If an element is not a device, names a body or joint the model lacks, has an unresolved
        clutch, or the set is not mirror-symmetric.
    """
    springs = check_devices(model, springs)
    numbers = [np.asarray(d.parameters, dtype=float) for d in springs]
    for i, device in enumerate(springs):
        mirror, tolerance = device.layout.mirror(), _tolerances(device.layout)
        if not any(other.layout == mirror and np.all(np.abs(values - numbers[i]) <= tolerance)
                   for other, values in zip(springs, numbers)):
            raise InputError(f"device[{i}]", device.name,
                             "a device whose mirror (the other leg's bodies or joint, same numbers, free length, lock "
                             f"and clutch window within {MIRROR_FREE_LENGTH_TOLERANCE_M:g}) is in the device: the "
                             "half-cycle prediction is left/right symmetric")
    layouts = tuple(d.layout for d in springs)
    return layouts, (np.concatenate(numbers) if springs else np.zeros(0))


def check_devices(model: HumanModel, devices) -> tuple[Device, ...]:
    """``devices`` as a tuple, checked: each a :class:`Device` whose bodies and joint the model has.

    Raises
    ------
    InputError
        Naming ``device[i]``, ``device[i].body1``, ``device[i].body2`` or ``device[i].joint``.
    """
    devices = () if devices is None else tuple(devices)
    for i, device in enumerate(devices):
        if not isinstance(device, Device):
            raise InputError(f"device[{i}]", device, "a walkassist.device device (Spring, ClutchedBand, RotarySpring)")
        _check_on_model(model, device, f"device[{i}]")
    return devices


def _check_on_model(model: HumanModel, device: Device, field: str) -> None:
    """Raise :class:`InputError` naming ``field.body1``/``field.body2``/``field.joint`` if the model lacks it."""
    for attr in ("body1", "body2"):
        body = getattr(device, attr, None)
        if body is not None and body not in model.body_names:
            raise InputError(f"{field}.{attr}", body, f"one of {', '.join(model.body_names)}")
    coordinate = getattr(device, "coordinate", None)
    if coordinate is not None and coordinate not in model.coordinate_names[3:]:
        raise InputError(f"{field}.joint", coordinate, f"one of {', '.join(model.coordinate_names[3:])}")


def device_share(model: HumanModel, layouts, numbers, q, qd=None, phase=None, smooth: bool = True) -> list:
    """``sum_d share_d``: what the devices take off the generalized forces of a motion
    (``tau_human = tau + device_share(...)``, :mod:`.protocol`), per coordinate.

    Parameters
    ----------
    model : HumanModel
    layouts : sequence
        The devices' layouts (:func:`spring_layout`; plain body pairs are bands).
    numbers : sequence
        Their numbers concatenated in order (NumPy values or CasADi expressions).
    q, qd : sequence of columns
        Coordinates (m, rad) and rates.
    phase : column, optional
        The right leg's phase of the cycle (fraction), for clutched devices.
    smooth : bool
        The smooth laws of the gait NLP (bands: softplus width ``SMOOTH_WIDTH_M``).

    Notes
    -----
    For bands only this is :func:`~walkassist.device.spring.spring_share` operation for operation.
    """
    total = [0.0] * len(q)
    start = 0
    for layout in as_layouts(layouts):
        count = len(layout.parameter_names)
        share = layout.share(model, [numbers[start + i] for i in range(count)], q, qd, phase, smooth)
        total = [t + x for t, x in zip(total, share)]
        start += count
    return total


def device_record(springs) -> list[dict]:
    """The devices as JSON-ready records (SI units in the keys), for ``Gait.solver["device"]``."""
    return [s.record() for s in springs]


def device_from_record(record: dict, field: str = "device") -> Device:
    """The device of a :meth:`Device.record` (a band's record without ``kind`` is a band's), read by
    its kind's class (:data:`~walkassist.device.protocol.DEVICE_KINDS`)."""
    kind = record.get("kind", "band")
    if kind not in DEVICE_KINDS:
        raise InputError(f"{field}.kind", kind, f"one of {', '.join(sorted(DEVICE_KINDS))}")
    return DEVICE_KINDS[kind].from_record(record, field)


def springs_from_record(record) -> tuple[Device, ...]:
    """The devices of :func:`device_record`'s records."""
    return tuple(device_from_record(r, f"device[{i}]") for i, r in enumerate(record))


def springs_at(names, spring_bodies, numbers) -> tuple[Spring, ...]:
    """The springs of the numbers ``theta`` (six per spring, m and N/m), named ``names``."""
    n = len(SPRING_PARAMETERS)
    springs = []
    for s, (name, (body1, body2)) in enumerate(zip(names, spring_bodies)):
        p1x, p1y, p2x, p2y, stiffness, free_length = (float(x) for x in numbers[n * s:n * (s + 1)])
        # IPOPT may end a bound's relaxation (1e-8) below k = 0
        springs.append(Spring(name, body1, (p1x, p1y), body2, (p2x, p2y), max(stiffness, 0.0), free_length))
    return tuple(springs)


def design_map(model: HumanModel, placement, stiffness_bounds, free_length_0: float,
               free_length_ratio=FREE_LENGTH_RATIO) -> SpringDesignVariables:
    """The springs' numbers of both legs as an affine function of :data:`DESIGN_VARIABLES`.

    Parameters
    ----------
    model : HumanModel
    placement : Design, PlacementResult or any object with ``u1``, ``v1`` (m), ``u2``, ``v2`` (m)
        Fixes the two bands.
    stiffness_bounds : pair of float
        N/m.
    free_length_0 : float
        ``l_0``, m (module Notes).
    free_length_ratio : pair of float
        Bounds of ``lambda = l_s / l_0``; default :data:`FREE_LENGTH_RATIO`.
    """
    space = DesignSpace(model)
    bands = [int(band_of(placement.u1)), int(band_of(placement.u2))]
    columns = len(DESIGN_VARIABLES)
    block = np.zeros((6, columns))
    offset = np.zeros(6)
    for end, band in enumerate(bands):
        rows = slice(2 * end, 2 * end + 2)
        offset[rows] = space.start[band]
        block[rows, 2 * end] = space.end[band] - space.start[band]
        block[rows, 2 * end + 1] = V_SCALE_M * space.normal[band]
    block[4, 4] = STIFFNESS_SCALE_N_PER_M
    block[5, 5] = free_length_0
    low, high = stiffness_bounds
    lower = (0.0, -1.0, 0.0, -1.0, low / STIFFNESS_SCALE_N_PER_M, free_length_ratio[0])
    upper = (1.0, 1.0, 1.0, 1.0, high / STIFFNESS_SCALE_N_PER_M, free_length_ratio[1])
    return SpringDesignVariables(DESIGN_VARIABLES, np.vstack([block, block]), np.concatenate([offset, offset]),
                                 lower, upper)


def design_values(placement, stiffness: float, free_length: float, free_length_0: float) -> np.ndarray:
    """:data:`DESIGN_VARIABLES` of a placement (``u1, v1, u2, v2`` attributes, v in m) with a stiffness
    (N/m) and free length (m)."""
    d = []
    for u, v in ((placement.u1, placement.v1), (placement.u2, placement.v2)):
        band = int(band_of(u))
        d += [(u - band * BAND_WIDTH) / BAND_WIDTH, v / V_SCALE_M]
    return np.array(d + [stiffness / STIFFNESS_SCALE_N_PER_M, free_length / free_length_0])


def design_of(d, placement, free_length_0: float, model: HumanModel) -> dict:
    """The paper's variables of co-design variables ``d``: u1, v1_m, u2, v2_m, stiffness, free length,
    and each end's right-leg body and body-frame point (m).

    An end at the upper end of its band (``s = 1``) has the next band's ``u`` (e.g. 0.4, the knee,
    for the shank), which the design space maps to the proximal body; ``body`` and ``point_m`` name
    the point the co-design found.
    """
    space = DesignSpace(model)
    out = {}
    for end, u in enumerate((placement.u1, placement.u2)):
        band = int(band_of(u))
        s, w = float(d[2 * end]), float(d[2 * end + 1])
        out[f"u{end + 1}"] = float(band * BAND_WIDTH + BAND_WIDTH * s)
        out[f"v{end + 1}_m"] = V_SCALE_M * w
        out[f"body{end + 1}"] = body_name(band, "r")
        point = space.start[band] + s * (space.end[band] - space.start[band]) + V_SCALE_M * w * space.normal[band]
        out[f"point{end + 1}_m"] = [float(x) for x in point]
    # IPOPT may end a bound's relaxation (1e-8) below k = 0
    out["stiffness_N_per_m"] = max(float(STIFFNESS_SCALE_N_PER_M * d[4]), 0.0)
    out["free_length_m"] = float(free_length_0 * d[5])
    return out



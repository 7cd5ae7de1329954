"""The u-v design space of the paper (Fig. 3): where a spring end sits on the body.

Notes
-----
``u`` in [0, 1] runs along the body from distal to proximal and picks the body and a point on
its long axis; ``v`` in [-0.05, 0.05] m is the offset perpendicular to that axis:

==========  ========  ========================  =====================
band        body      landmark at band start     landmark at band end
==========  ========  ========================  =====================
[0.0, 0.2)  foot      toe (u = 0)               heel (u = 0.2)
[0.2, 0.4)  shank     ankle                     knee
[0.4, 0.6)  thigh     knee                      hip
[0.6, 0.8)  pelvis    hip                       lumbar
[0.8, 1.0]  trunk     lumbar                    neck
==========  ========  ========================  =====================

Within band ``b`` starting at ``u_b`` with landmarks ``A`` (distal) and ``B`` (proximal), in the
body's frame,

    p(u, v) = A + (u - u_b) / 0.2 (B - A) + v n,    n = R_cw (B - A) / |B - A|,

where ``R_cw (x, y) = (y, -x)`` rotates 90 degrees clockwise in the sagittal view (x forward,
y up): ``n`` points anterior for the upright segments and dorsal (up) for the foot, whose axis
runs from the toe backwards to the heel.

Band boundaries belong to the proximal band (half-open bands ``[u_b, u_b + 0.2)``; ``u = 1``
belongs to the trunk). At 0.4, 0.6 and 0.8 with ``v = 0`` the two candidate points coincide
physically (knee, hip and lumbar joint centres), so the choice only names the body; with
``v != 0`` the point jumps by ``|v| |n_a - n_b|`` because the offset turns with the body. At
``u = 0.2`` the map always jumps: the foot band ends at the heel, the shank band starts at the ankle.

The right leg uses ``foot_r, shank_r, thigh_r``, the left leg the same ``(u, v)`` on
``foot_l, shank_l, thigh_l``; pelvis and trunk are shared. On the toe model
(``HumanModel(toes=True)``) the foot band still spans the whole foot, toe tip to heel, and all its
points ride on the rear foot (``foot_r``): a spring end in front of the metatarsophalangeal joint
(``u`` below about 0.06) does not follow the toes.
"""

from __future__ import annotations


import numpy as np

from ..errors import InputError

#: Width of one u band.
BAND_WIDTH = 0.2
#: (body stem, distal landmark, proximal landmark) per band, distal to proximal.
BANDS = (
    ("foot", "toe", "heel"),
    ("shank", "ankle", "knee"),
    ("thigh", "knee", "hip"),
    ("pelvis", "hip", "lumbar"),
    ("trunk", "lumbar", "neck"),
)
#: Joint between band ``b`` and band ``b + 1``, as a coordinate stem (``_r``/``_l`` added for legs).
JOINTS_BETWEEN_BANDS = ("ankle_angle", "knee_angle", "hip_flexion", "lumbar_extension")
U_RANGE = (0.0, 1.0)
#: Perpendicular offset range, m.
V_RANGE = (-0.05, 0.05)
SIDES = ("r", "l")
_SHARED = ("pelvis", "trunk")


def body_name(band: int, side: str) -> str:
    """Model body of u band ``band`` (0-4) for leg ``side`` (``"r"`` or ``"l"``)."""
    stem = BANDS[band][0]
    return stem if stem in _SHARED else f"{stem}_{side}"


def joint_name(index: int, side: str) -> str:
    """Coordinate of the joint between bands ``index`` and ``index + 1`` for leg ``side``."""
    stem = JOINTS_BETWEEN_BANDS[index]
    return stem if stem == "lumbar_extension" else f"{stem}_{side}"


def check_uv(u, v, field_u: str = "u", field_v: str = "v") -> tuple[np.ndarray, np.ndarray]:
    """Validate design-space coordinates (any shape) and return them as float arrays.

    Raises
    ------
    InputError
        If any ``u`` is outside [0, 1] or any ``v`` outside [-0.05, 0.05] m, or either is not finite.
    """
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    for name, x, (lo, hi), unit in ((field_u, u, U_RANGE, ""), (field_v, v, V_RANGE, " m")):
        bad = ~(np.isfinite(x) & (x >= lo) & (x <= hi))
        if np.any(bad):
            value = x[bad].flat[0] if x.ndim else float(x)
            raise InputError(name, float(value), f"a finite number in [{lo}, {hi}]{unit}")
    return u, v


def band_of(u) -> np.ndarray:
    """Band index 0-4 of ``u`` (boundaries belong to the proximal band, ``u = 1`` to the trunk)."""
    return np.minimum(np.floor(np.asarray(u, dtype=float) / BAND_WIDTH + 1e-12).astype(int), len(BANDS) - 1)


class DesignSpace:
    """The u-v map of one model: landmarks per band, in body frames.

    Parameters
    ----------
    model : HumanModel
        Supplies ``landmarks`` (m, body frames). Both legs have the same landmark coordinates, so
        one table serves both sides.

    Attributes
    ----------
    start, end : ndarray, shape (5, 2)
        Distal and proximal landmark of each band in its body frame, m.
    normal : ndarray, shape (5, 2)
        Unit offset direction ``n`` of each band (axis rotated 90 degrees clockwise).
    """

    def __init__(self, model):
        start, end = [], []
        for band, (stem, a, b) in enumerate(BANDS):
            marks = model.landmarks[body_name(band, "r")]
            start.append(marks[a])
            end.append(marks[b])
        self.start = np.array(start, dtype=float)
        self.end = np.array(end, dtype=float)
        axis = self.end - self.start
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        self.normal = np.column_stack([axis[:, 1], -axis[:, 0]])

    def map(self, u, v):
        """Band and body-frame point of design coordinates (no validation; see :meth:`point`).

        Parameters
        ----------
        u : array_like
            Design coordinate along the body, in [0, 1].
        v : array_like
            Perpendicular offset, m.

        Returns
        -------
        band : ndarray of int, shape of ``u``
        point : ndarray, shape ``u.shape + (2,)``
            In the band's body frame, m.
        dpoint_du, dpoint_dv : ndarray, shape ``u.shape + (2,)``
            Derivatives of the point, m per unit u and m/m.
        """
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        band = band_of(u)
        a = self.start[band]
        span = self.end[band] - a
        s = (u - band * BAND_WIDTH) / BAND_WIDTH
        n = self.normal[band]
        point = a + s[..., None] * span + v[..., None] * n
        return band, point, span / BAND_WIDTH, n

    def point(self, u: float, v: float, side: str = "r") -> tuple[str, tuple[float, float]]:
        """Body name and body-frame point (m) of one design-space point.

        Parameters
        ----------
        u : float
            In [0, 1].
        v : float
            In [-0.05, 0.05] m.
        side : str
            ``"r"`` or ``"l"``: the leg whose foot, shank and thigh are meant.
        """
        if side not in SIDES:
            raise InputError("side", side, "'r' or 'l'")
        u, v = check_uv(u, v)
        band, p, _, _ = self.map(u, v)
        return body_name(int(band), side), (float(p[0]), float(p[1]))

    def uv(self, body: str, point) -> tuple[float, float]:
        """Inverse map: design coordinates of a body-frame point (projected onto the band).

        Parameters
        ----------
        body : str
            A body of the design space (``foot_r`` ... ``trunk``; head is not in it).
        point : array_like, shape (2,)
            In the body frame, m.

        Returns
        -------
        u, v : float
            ``v`` in m. Points beyond the band's landmarks give ``u`` outside the band.
        """
        stem = body[:-2] if body.endswith(("_r", "_l")) else body
        stems = [b[0] for b in BANDS]
        if stem not in stems:
            raise InputError("body", body, "one of foot, shank, thigh (_r/_l), pelvis, trunk")
        band = stems.index(stem)
        p = np.asarray(point, dtype=float) - self.start[band]
        span = self.end[band] - self.start[band]
        s = float(p @ span / (span @ span))
        return band * BAND_WIDTH + BAND_WIDTH * s, float(p @ self.normal[band])

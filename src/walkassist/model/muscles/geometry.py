"""Muscle-tendon lengths, lengthening velocities and moment arms as polynomials of joint angles.

The field's way (PredSim fits polynomials to OpenSim's MuscleAnalysis; Falisse et al. 2019): for
each unit a polynomial ``l(q)`` in the angles of the joints it crosses, of total degree ``n``,
fitted by least squares to OpenSim's muscle-tendon lengths and moment arms on our exported
skeleton (``tools/fit_muscle_geometry.py``; coefficients, fit ranges and errors in
``walkassist/data/muscles/geometry_polynomials.json``). Moment arms are ``r_j = -dl/dq_j`` of the
polynomial, lengthening velocities ``v = sum_j (dl/dq_j) qd_j``, so the three are consistent by
construction.

Our segment lengths are proportional to height, so is every path point (:mod:`.paths`), hence
``l(q; h) = (h / h_ref) l(q; h_ref)`` exactly, and moment arms alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .parameters import CROSSED_COORDINATES, MUSCLE_NAMES, read_data

GEOMETRY_FILE = "geometry_polynomials.json"


@dataclass(frozen=True)
class Polynomial:
    """``sum_k c_k prod_j x_j^(e_kj)``.

    Attributes
    ----------
    exponents : tuple of tuple of int
        One row per term.
    coefficients : tuple of float
    """

    exponents: tuple[tuple[int, ...], ...]
    coefficients: tuple[float, ...]

    def __call__(self, variables: Sequence):
        """The polynomial of ``variables`` (NumPy arrays or CasADi expressions of one shape)."""
        powers = []
        for j, x in enumerate(variables):
            top = max((e[j] for e in self.exponents), default=0)
            column = [1.0, x]
            for _ in range(2, top + 1):
                column.append(column[-1] * x)
            powers.append(column)
        total = 0.0
        for c, e in zip(self.coefficients, self.exponents):
            term = c
            for j, k in enumerate(e):
                if k:
                    term = term * powers[j][k]
            total = total + term
        return total

    def derivative(self, j: int) -> "Polynomial":
        """``d/dx_j`` of the polynomial."""
        exps, coefs = [], []
        for c, e in zip(self.coefficients, self.exponents):
            if e[j]:
                exps.append(tuple(k - 1 if i == j else k for i, k in enumerate(e)))
                coefs.append(c * e[j])
        if not exps:
            return Polynomial((tuple(0 for _ in range(len(self.exponents[0]))),), (0.0,))
        return Polynomial(tuple(exps), tuple(coefs))

    def scaled(self, factor: float) -> "Polynomial":
        return Polynomial(self.exponents, tuple(factor * c for c in self.coefficients))


@dataclass(frozen=True)
class UnitGeometry:
    """One unit kind's geometry at a given height.

    Attributes
    ----------
    kind : str
        ``"soleus"`` etc.
    coordinates : tuple of str
        Coordinate kinds it crosses (``"knee_angle"``, ``"ankle_angle"``), the polynomial's variables.
    length : Polynomial
        Muscle-tendon length, m, of the angles in rad.
    moment_arms : tuple of Polynomial
        ``-dl/dq_j`` for each crossed coordinate, m.
    """

    kind: str
    coordinates: tuple[str, ...]
    length: Polynomial
    moment_arms: tuple[Polynomial, ...]


@dataclass(frozen=True)
class MuscleGeometry:
    """The nine unit kinds' geometry for a body of ``height``, with the fit's provenance.

    Attributes
    ----------
    height : float
        m.
    reference_height : float
        m, the height the polynomials were fitted at.
    units : dict of str to UnitGeometry
    default_pose_lengths : dict of str to float
        OpenSim's muscle-tendon lengths at the default pose at ``reference_height`` (m), for the
        parameter scaling of :mod:`.parameters`.
    fit : dict
        The data file's record of the fit (ranges, samples, errors, date, tool).
    """

    height: float
    reference_height: float
    units: dict
    default_pose_lengths: dict
    fit: dict


def muscle_geometry(height: float) -> MuscleGeometry:
    """The fitted geometry scaled to ``height`` (m)."""
    data = read_data(GEOMETRY_FILE)
    reference = data["reference_height_m"]
    scale = height / reference
    units = {}
    for kind in MUSCLE_NAMES:
        entry = data["muscles"][kind]
        coordinates = tuple(entry["coordinates"])
        if coordinates != CROSSED_COORDINATES[kind]:
            raise RuntimeError(f"{GEOMETRY_FILE}: {kind} crosses {coordinates}, expected {CROSSED_COORDINATES[kind]}")
        length = Polynomial(tuple(tuple(e) for e in entry["exponents"]), tuple(entry["coefficients_m"])).scaled(scale)
        arms = tuple(length.derivative(j).scaled(-1.0) for j in range(len(coordinates)))
        units[kind] = UnitGeometry(kind, coordinates, length, arms)
    return MuscleGeometry(height, reference, units,
                          {k: data["muscles"][k]["length_at_default_pose_m"] for k in MUSCLE_NAMES}, data["fit"])

"""A smooth, periodic, left/right-symmetric walking-like motion, for tests and benchmarks.

This is not a gait prediction (that is :mod:`walkassist.gait`): it is a Fourier series of joint
angles with walking-like means and amplitudes plus seeded random harmonics, with the pelvis
moving forward at constant speed, so that device code can be exercised on any realistic-looking
:class:`~walkassist.gait.Gait` with exact velocities and accelerations.
"""

from __future__ import annotations

import numpy as np

from .result import Gait

#: (mean, cos 1, sin 1, cos 2, sin 2) of each right-leg / trunk angle, rad: hip flexed at heel
#: strike, knee (negative in flexion) flexing in swing, ankle plantarflexing at push-off.
_HARMONICS = {
    "pelvis_tilt": (0.0, 0.0, 0.0, 0.02, 0.01),
    "lumbar_extension": (0.0, 0.0, 0.0, 0.03, -0.01),
    "neck_flexion": (0.0, 0.0, 0.0, -0.02, 0.01),
    "hip_flexion_r": (0.12, 0.33, -0.08, 0.02, 0.03),
    "knee_angle_r": (-0.45, -0.10, 0.40, 0.20, -0.10),
    "ankle_angle_r": (0.0, 0.08, 0.05, -0.10, -0.08),
}


def synthetic_gait(model, speed: float = 1.3, frames: int = 101, seed: int = 0,
                   stride_time: float | None = None, noise: float = 0.02) -> Gait:
    """A seeded Fourier-series gait cycle (see module notes).

    Parameters
    ----------
    model : HumanModel
    speed : float
        Forward pelvis speed, m/s.
    frames : int
        Samples over one cycle, including t = 0 and t = T.
    seed : int
        Seed of the random harmonic perturbations.
    stride_time : float, optional
        Cycle duration T, s; default ``1.2 / speed**0.3`` (about 1.1 s at 1.3 m/s).
    noise : float
        Amplitude (rad) of the random perturbation of each harmonic coefficient.

    Returns
    -------
    Gait
        Built by ``Gait.from_motion`` (inverse dynamics with the contact model).
    """
    rng = np.random.default_rng(seed)
    period = stride_time if stride_time is not None else 1.2 / speed**0.3
    w = 2.0 * np.pi / period
    t = np.linspace(0.0, period, frames)
    names = model.coordinate_names
    q = np.zeros((frames, len(names)))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)

    def series(coef, shift):
        a0, c1, s1, c2, s2 = coef
        x = np.zeros(frames)
        xd = np.zeros(frames)
        xdd = np.zeros(frames)
        x += a0
        for n, (c, s) in ((1, (c1, s1)), (2, (c2, s2))):
            ph = n * w * (t + shift)
            x += c * np.cos(ph) + s * np.sin(ph)
            xd += n * w * (-c * np.sin(ph) + s * np.cos(ph))
            xdd += -(n * w) ** 2 * (c * np.cos(ph) + s * np.sin(ph))
        return x, xd, xdd

    for name, coef in _HARMONICS.items():
        coef = np.asarray(coef) + noise * rng.standard_normal(5) * (np.asarray(coef) != 0.0)
        columns = [(name, 0.0)]
        if name.endswith("_r"):
            columns.append((name[:-2] + "_l", 0.5 * period))
        for col, shift in columns:
            j = names.index(col)
            q[:, j], qd[:, j], qdd[:, j] = series(coef, shift)
    j = names.index("pelvis_tx")
    q[:, j], qd[:, j] = speed * t, speed
    # Pelvis height: a 4-harmonic least-squares fit of the height that keeps the lowest sole
    # point 2 mm below ground, so that the contact model carries the body without huge forces.
    j = names.index("pelvis_ty")
    sole = [m for side in ("r", "l") for m in (("foot_" + side, "heel"), ("foot_" + side, "toe"))]
    lowest = np.min([model.point_kinematics(body, model.landmarks[body][mark], q)[0][:, 1]
                     for body, mark in sole], axis=0)
    basis = [np.ones(frames)] + [f(n * w * t) for n in range(1, 5) for f in (np.cos, np.sin)]
    coef, *_ = np.linalg.lstsq(np.column_stack(basis)[:-1], (0.002 - lowest)[:-1], rcond=None)
    q[:, j] = coef[0]
    for n in range(1, 5):
        c, s = coef[2 * n - 1], coef[2 * n]
        ph = n * w * t
        q[:, j] += c * np.cos(ph) + s * np.sin(ph)
        qd[:, j] += n * w * (-c * np.sin(ph) + s * np.cos(ph))
        qdd[:, j] += -(n * w) ** 2 * (c * np.cos(ph) + s * np.sin(ph))
    return Gait.from_motion(model, speed, t, q, qd, qdd, solver={"method": "synthetic Fourier series", "seed": seed})

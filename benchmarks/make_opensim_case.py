"""Write a gait directory with a known, smooth test motion for checking against OpenSim.

Run in the main environment (walkassist installed), then run ``check_opensim.py`` on the output
in the separate OpenSim virtual environment::

    python benchmarks/make_opensim_case.py --out /tmp/osim_case --frames 1001
    /work/osim-venv/bin/python benchmarks/check_opensim.py /tmp/osim_case

The motion: ``q_j(t) = c_j + v_j t + sum_k A_jk sin(2 pi k t / T + phi_jk)`` (k = 1, 2, 3) with
seeded random amplitudes and phases; ``qd`` and ``qdd`` are its exact derivatives. The pelvis
moves forward at ``speed`` and stays low enough that the feet touch the ground and carry contact
forces of the order of body weight, so the ground reaction files are exercised.

With ``--spring`` it also writes ``model_spring.osim`` (the model plus one ``PathSpring`` from the
pelvis to the right shank) and ``moments_spring.csv`` (our inverse dynamics with the spring's
tension ``K max(0, l - l0)`` applied as an equal and opposite pair of point forces);
``check_opensim.py`` then compares those too.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from walkassist import HumanModel, PointForce
from walkassist.device import Spring
from walkassist.formats import write_table
from walkassist.gait import Gait
from walkassist.gait.data.storage import save_gait
from walkassist.model.opensim import write_osim


def test_motion(model: HumanModel, frames: int, stride_time: float = 1.1, speed: float = 1.3, seed: int = 0):
    """Seeded smooth motion: time (s) and q, qd, qdd (frames x 11, SI) with exact derivatives."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, stride_time, frames)
    n = len(model.coordinate_names)
    w = 2 * np.pi * np.arange(1, 4) / stride_time
    amp = rng.uniform(-0.25, 0.25, (n, 3)) / np.arange(1, 4)
    amp[:2] *= 0.02  # pelvis translations: millimetres
    phase = rng.uniform(0, 2 * np.pi, (n, 3))
    arg = w * t[:, None, None] + phase
    q = np.einsum("jk,tjk->tj", amp, np.sin(arg))
    qd = np.einsum("jk,tjk->tj", amp * w, np.cos(arg))
    qdd = np.einsum("jk,tjk->tj", -amp * w**2, np.sin(arg))
    q[:, 0] += speed * t
    qd[:, 0] += speed
    q[:, 1] += model.standing_hip_height - 0.003
    return t, q, qd, qdd


def spring_case(model: HumanModel, gait: Gait, directory: str) -> None:
    """Write model_spring.osim and moments_spring.csv (see the module docstring)."""
    body1, point1, body2, point2 = "pelvis", (0.06, 0.05), "shank_r", (0.05, -0.12)
    p1 = model.point_kinematics(body1, point1, gait.q)[0]
    p2 = model.point_kinematics(body2, point2, gait.q)[0]
    length = np.linalg.norm(p2 - p1, axis=1)
    spring = Spring("spring_r", body1, point1, body2, point2, 3000.0, float(np.median(length)))
    tension = spring.stiffness * np.maximum(0.0, length - spring.resting_length)
    pull = tension[:, None] * (p2 - p1) / length[:, None]  # on body1, towards body2
    tau = model.inverse_dynamics(gait.q, gait.qd, gait.qdd, ground_contact=True,
                                 external_forces=[PointForce(body1, point1, pull), PointForce(body2, point2, -pull)])
    write_osim(model, os.path.join(directory, "model_spring.osim"), devices=[spring])
    names = model.coordinate_names
    write_table(os.path.join(directory, "moments_spring.csv"), gait.time, dict(zip(names, tau.T)),
                {n: "N" if n in ("pelvis_tx", "pelvis_ty") else "N m" for n in names},
                "generalized forces with spring_r")
    print(f"spring_r: rest length {spring.resting_length:.4f} m, tension up to {tension.max():.1f} N")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="gait directory to write")
    parser.add_argument("--frames", type=int, default=1001)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--spring", action="store_true", help="also write the PathSpring case")
    args = parser.parse_args()
    model = HumanModel()
    t, q, qd, qdd = test_motion(model, args.frames, seed=args.seed)
    gait = Gait.from_motion(model, 1.3, t, q, qd, qdd, solver={"method": "test motion (sum of sines)"})
    save_gait(gait, args.out)
    fy = gait.foot_force("r")[:, 1] + gait.foot_force("l")[:, 1]
    print(f"wrote {args.out}: {args.frames} frames over {t[-1]} s; total vertical contact force "
          f"{fy.min():.1f}..{fy.max():.1f} N; max |generalized force| {np.abs(gait.moments).max():.1f}")
    if args.spring:
        spring_case(model, gait, args.out)


if __name__ == "__main__":
    main()

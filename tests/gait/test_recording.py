"""A real recording through ``from_data``: OpenSim's gait10dof18musc walking example.

The trial (2.5 s of treadmill walking: OpenSim IK at 60 Hz, two force-plate channels at 600 Hz
with their ExternalLoads file, and OpenSim's inverse dynamics of the scaled subject model) is not
redistributed by walkassist and no PyPI package ships it, so these tests run only where
``WALKASSIST_GAIT10DOF18MUSC`` names a folder holding it (docs/lab_data.md says where to get it);
elsewhere they are skipped with that reason. They load it as ``examples/lab_data_device.py``
does and check physical invariants of the result; every tolerance states its reason, and the
measured values (2026-12-17) are in docs/lab_data.md.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.gait import from_data, hip_in_pelvis_of_osim

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "lab_data_device.py"
DATA = os.environ.get("WALKASSIST_GAIT10DOF18MUSC")


def _example():
    spec = importlib.util.spec_from_file_location("lab_data_device", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _files():
    if not DATA:
        pytest.skip("WALKASSIST_GAIT10DOF18MUSC is not set: it names a folder with OpenSim's gait10dof18musc "
                    "walking example (subject01_walk_IK.mot, _grf.mot, _grf.xml, _ID.sto, subject01.osim), which "
                    "no PyPI package ships; see docs/lab_data.md")
    try:
        return _example().find_trial(DATA)
    except FileNotFoundError as missing:
        pytest.skip(f"WALKASSIST_GAIT10DOF18MUSC={DATA}: {missing}")


@pytest.fixture(scope="module")
def trial():
    """``(example module, files, model, gait with our inverse dynamics, gait with OpenSim's moments)``."""
    files = _files()
    example = _example()
    model = HumanModel(height=example.CONFIG["height_m"], mass=example.CONFIG["mass_kg"])
    measured, opensim = example.load_trial(model, files)
    return example, files, model, measured, opensim


def _raw_table(path: Path) -> tuple[list[str], np.ndarray]:
    lines = path.read_text(encoding="utf-8").splitlines()
    end = next(k for k, line in enumerate(lines) if line.strip().lower() == "endheader")
    labels = [s.strip() for s in lines[end + 1].split("\t")]
    return labels, np.array([line.split() for line in lines[end + 2:] if line.strip()], dtype=float)


def _impulses(gait) -> tuple[float, float]:
    """Measured horizontal and vertical ground impulse over the cycle, as fractions of m g T."""
    force = gait.foot_force("r") + gait.foot_force("l")
    scale = gait.model.mass * gait.model.gravity * gait.stride_time
    return tuple(float(np.trapezoid(force[:, k], gait.time) / scale) for k in (0, 1))


def test_one_cycle_between_right_foot_contacts(trial):
    """The cycle runs between the raw file's first two right-foot contacts and is periodic."""
    _, files, _, gait, _ = trial
    labels, grf = _raw_table(files["grf"])
    fy = grf[:, labels.index("ground_force_vy")]  # the ExternalForce on calcn_r
    rising = np.flatnonzero((fy[:-1] < 20.0) & (fy[1:] >= 20.0)) + 1
    cycle = gait.solver["cycle"]
    sample = float(np.median(np.diff(grf[:, 0])))
    # One force sample (1/600 s): from_data interpolates the crossing between two samples.
    assert abs(cycle["start_s"] - grf[rising[0], 0]) <= sample
    assert abs(cycle["end_s"] - grf[rising[1], 0]) <= sample
    assert gait.time[0] == 0.0 and gait.time[-1] == pytest.approx(cycle["end_s"] - cycle["start_s"], abs=1e-12)
    # An adult's stride at 1.1 m/s lasts about 1.1-1.3 s (Bovi 2011: cadence 100-110 steps/min).
    assert 0.9 < gait.stride_time < 1.5
    # Periodic by construction (the device objective integrates over one cycle); round-off only.
    np.testing.assert_allclose(gait.q[-1, 1:], gait.q[0, 1:], atol=1e-9)


def test_vertical_impulse_is_body_weight_times_stride_time(trial):
    """Over a cycle whose end state is its start state, the ground carries the weight: int Fy = m g T.

    2 %: the mass is the scaled OpenSim model's (an estimate, not a weighing) and the recorded
    centre of mass does not return exactly to its starting vertical velocity; 2 % is a 1.5 kg mass
    error. Measured 2026-12-17: 1.0035 (the raw 600 Hz force over the same interval, its ends
    interpolated: 1.0035).
    """
    _, vertical = _impulses(trial[3])
    assert vertical == pytest.approx(1.0, abs=0.02)


def test_horizontal_impulse_vanishes_on_a_treadmill_at_constant_speed(trial):
    """Steady treadmill walking neither gains nor loses fore-aft momentum over a stride.

    2 % of m g T: braking and propulsion impulses are each about 3-4 % of it, so a 2 % net would be a
    clearly accelerating subject. Measured 2026-12-17: 0.78 %.
    """
    horizontal, _ = _impulses(trial[3])
    assert abs(horizontal) < 0.02


def test_pelvis_residuals_are_reported_finite_and_like_opensims(trial):
    """Our 9-body model explains the measured loads about as well as the subject's own OpenSim model.

    Residuals are the model's and the data's disagreement and must be there, finite, and of a
    plausible size: peak residual force under 10 % of body weight (Hicks et al. 2015, J Biomech Eng
    137:020905, consider peaks up to 5-10 % acceptable for unadjusted kinematics), and the RMS of each
    residual within 1.5 x that of OpenSim's inverse dynamics of its scaled subject model on the same
    kinematics and loads (different segment masses and inertias: de Leva scaled to height vs
    gait2392 scaled to markers). Measured 2026-12-17, ours / OpenSim's RMS: 17.5 / 13.8 N,
    14.1 / 18.8 N, 9.5 / 11.5 N m.
    """
    _, _, model, ours, opensim = trial
    assert ours.has_pelvis_residuals
    assert "measured ground reactions" in ours.solver["pelvis_residuals"]
    residuals = ours.moments[:, :3]
    assert np.all(np.isfinite(residuals))
    weight = model.mass * model.gravity
    assert np.abs(residuals[:, :2]).max() < 0.10 * weight
    rms = np.sqrt(np.mean(residuals ** 2, axis=0))
    theirs = np.sqrt(np.mean(opensim.moments[:, :3] ** 2, axis=0))
    assert np.all(rms > 0.0)  # measured data never balance exactly
    assert np.all(rms < 1.5 * theirs)


def test_leg_moments_match_opensims_inverse_dynamics(trial):
    """Same motion and loads, another body: the right leg's moments agree with OpenSim's.

    In stance the joint moments are dominated by the ground force's lever arms, which both models
    take from the same centre of pressure; the segments' inertia differs only in second order.
    0.1 N m/kg RMS (7 N m, 5-10 % of the peaks) and r > 0.95. Measured 2026-12-17: hip / knee / ankle
    0.061 / 0.074 / 0.036 N m/kg, r 0.986 / 0.993 / 0.999.
    """
    _, _, model, ours, opensim = trial
    names = model.coordinate_names
    for joint in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r"):
        a, b = ours.moments[:, names.index(joint)], opensim.moments[:, names.index(joint)]
        assert np.sqrt(np.mean((a - b) ** 2)) / model.mass < 0.1, joint
        assert np.corrcoef(a, b)[0, 1] > 0.95, joint


def test_hip_in_pelvis_of_osim_reads_the_trials_model(trial):
    """The subject model's right hip centre in its pelvis frame, as its ``hip_r`` joint states it
    (the translation ``-0.0724378 -0.0677247 0.0855524`` of its ``pelvis_offset`` frame, m, to the
    printed digits), and the gait records what it was read with."""
    _, files, _, ours, _ = trial
    hip = hip_in_pelvis_of_osim(files["osim"])
    assert hip == pytest.approx((-0.0724378, -0.0677247), abs=1e-12)
    assert ours.solver["hip_in_pelvis_m"] == pytest.approx(list(hip), abs=0.0)


def test_hip_in_pelvis_is_what_makes_the_loads_fit(trial):
    """Read with OpenSim's pelvis origin (7 cm from the hips) as our mid-hip point, the feet miss
    the measured centres of pressure and the pelvis moment residual is several times larger.

    Factor 3: measured 2026-12-17, 51.8 vs 9.5 N m RMS.
    """
    _, files, model, ours, _ = trial
    raw = from_data(model, files["kinematics"], grf=files["grf"], external_loads=files["external_loads"],
                    speed=ours.speed)
    j = model.coordinate_names.index("pelvis_tilt")
    assert np.sqrt(np.mean(raw.moments[:, j] ** 2)) > 3.0 * np.sqrt(np.mean(ours.moments[:, j] ** 2))


def test_treadmill_speed_from_the_stance_ankle(trial):
    """The stance foot rides the belt: its ankle moves back at the belt speed.

    The stance-foot markers of the trial move back at 1.10-1.16 m/s; 1.0-1.2 m/s allows for our
    segment lengths differing from the subject's. Measured 2026-12-17: 1.09 m/s (1.0924 unrounded).
    ``from_data`` moves the trial into the frame of the ground walked over: the stride is the belt's
    travel plus the pelvis's own drift on the belt, within 1 cm (measured 1.3418 m against
    v T = 1.3451 m), and the stance foot is at rest, median ankle speed in single support under
    0.05 m/s (the rounding of the speed and the foot's roll; measured -0.002 m/s).
    """
    example, _, _, gait, _ = trial
    assert 1.0 < gait.speed < 1.2
    assert "treadmill" in gait.solver
    assert gait.stride_length == pytest.approx(gait.speed * gait.stride_time, abs=0.01)
    speeds = []
    for side, other in (("r", "l"), ("l", "r")):
        _, velocity, _ = gait.model.point_kinematics(f"foot_{side}", (0.0, 0.0), gait.q, gait.qd)
        single = (gait.foot_force(side)[:, 1] > example.SINGLE_SUPPORT_N) & (gait.foot_force(other)[:, 1] < 20.0)
        speeds.append(velocity[single, 0])
    assert abs(np.median(np.concatenate(speeds))) < 0.05

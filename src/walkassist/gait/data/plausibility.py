"""Plausibility of a gait from a lab's files: one line for each thing that looks wrong, and what to do.

A measured gait whose plates missed a foot, whose body mass is not the subject's, or whose
kinematics put the hips where the model does not have them still gives numbers, and wrong ones.
These checks do not stop the analysis (an individual can fall outside any rule); they say what
looks wrong and how to check it.

Notes
-----
- **Pelvis residuals.** RMS residual force above :data:`RESIDUAL_FORCE_FRACTION` of body weight
  ``m g``, or RMS residual moment above :data:`RESIDUAL_MOMENT_FRACTION` of ``m g h`` (``h`` the
  standing height). Hicks et al. (2015, J Biomech Eng 137:020905) judge residuals against the
  peak external force (a few per cent for forces) and against the centre-of-mass height times it
  (about 1 % for moments); the thresholds here are wider, because a 6 Hz filter of a trial's
  heel-strike transients alone leaves residuals: measured 2026-12-23 on a two-plate trial made
  from the default predicted gait at 1.3 m/s, 0.019 / 0.056 ``m g`` and 0.0022 ``m g h`` RMS; on a
  real overground adult's files read with the subject's hip centre, 0.025 / 0.020 ``m g`` and
  0.0073 ``m g h`` (docs/lab_data.md); with a foot's push-off off the plates, about 0.2 ``m g``.
- **Body mass.** Over a cycle that ends in the state it started from, the ground carries the
  weight: ``(1/T) integral (F_y,r + F_y,l) dt = m g``. A mean vertical force off by more than
  :data:`MASS_MISMATCH_FRACTION` says the mass is not the subject's (or the plates' calibration is
  off); the mass the plates imply is ``mean F_y / g``.
- **Hip centre.** Where the kinematics' ``pelvis_tx, pelvis_ty`` are the pelvis origin of an
  OpenSim gait model rather than the hip centres (our pelvis origin), our feet stand several
  centimetres off the measured centres of pressure and the pelvis moment residual is large. When
  it exceeds its threshold without ``hip_in_pelvis``, the gait is computed again with the hip
  centre of OpenSim's gait2392 model, (-0.0707, -0.0661) m in its pelvis frame at 1.80 m, scaled
  to the body's height; if that cuts the RMS residual moment to under a quarter
  (:data:`HIP_CENTRE_GAIN`), the line says to give the subject's ``.osim``.
"""

from __future__ import annotations

import numpy as np

from .result import Gait

#: RMS pelvis residual force over the cycle, fraction of body weight, above which a warning is given.
RESIDUAL_FORCE_FRACTION = 0.10
#: RMS pelvis residual moment, fraction of body weight times height, above which a warning is given.
RESIDUAL_MOMENT_FRACTION = 0.01
#: Mean vertical ground reaction over the cycle off body weight by more than this fraction: a warning.
MASS_MISMATCH_FRACTION = 0.05
#: The right hip joint centre in the pelvis frame of OpenSim's gait2392 model (height 1.80 m), m.
OPENSIM_HIP_IN_PELVIS_M = (-0.0707, -0.0661)
OPENSIM_MODEL_HEIGHT_M = 1.80
#: The hip-centre check warns when the gait2392 hip centre cuts the RMS residual moment to below this
#: share: on a real trial read without its model's hip centre, 51.8 N m RMS against 9.5 with it
#: (docs/lab_data.md), a share of 0.18; the normative adult's synthetic recording of tests/gait/test_data.py,
#: whose constructed centre of pressure the motion does not quite fit, 0.31.
HIP_CENTRE_GAIN = 0.25


def typical_hip_in_pelvis(height: float) -> tuple[float, float]:
    """The gait2392 hip centre in its pelvis frame scaled to ``height`` (m), m."""
    scale = height / OPENSIM_MODEL_HEIGHT_M
    return OPENSIM_HIP_IN_PELVIS_M[0] * scale, OPENSIM_HIP_IN_PELVIS_M[1] * scale


def residual_warnings(gait: Gait) -> list[str]:
    """Pelvis residuals above their thresholds (module Notes), one line each."""
    if not gait.has_pelvis_residuals:
        return []
    model = gait.model
    weight = model.mass * model.gravity
    lines = []
    forces = [_rms(gait.moments[:, k]) for k in (0, 1)]
    if max(forces) > RESIDUAL_FORCE_FRACTION * weight:
        k = int(np.argmax(np.max(np.abs(gait.moments[:, :2]), axis=1)))
        lines.append(f"pelvis residual forces {forces[0]:.0f} / {forces[1]:.0f} N RMS (x / y; above "
                     f"{RESIDUAL_FORCE_FRACTION:g} body weight, {RESIDUAL_FORCE_FRACTION * weight:.0f} N), largest at "
                     f"{100.0 * gait.time[k] / gait.stride_time:.0f} % of the cycle: check that every foot on the "
                     "ground is on a plate, the body mass, and that kinematics and forces share one clock and one "
                     "lab frame")
    moment = _rms(gait.moments[:, 2])
    limit = RESIDUAL_MOMENT_FRACTION * weight * model.height
    if moment > limit:
        lines.append(f"pelvis residual moment {moment:.1f} N m RMS (above {RESIDUAL_MOMENT_FRACTION:g} m g h = "
                     f"{limit:.1f} N m): check the hip centre (--osim), the centre of pressure columns and the height")
    return lines


def mass_warning(gait: Gait) -> str | None:
    """The body mass against the mean vertical ground reaction (module Notes); None when they agree."""
    if not gait.has_ground_forces:
        return None
    model = gait.model
    vertical = gait.foot_force("r")[:, 1] + gait.foot_force("l")[:, 1]
    mean = float(np.trapezoid(vertical, gait.time) / gait.stride_time)
    ratio = mean / (model.mass * model.gravity)
    if abs(ratio - 1.0) <= MASS_MISMATCH_FRACTION:
        return None
    implied = mean / model.gravity
    return (f"the plates carry {ratio:.3f} body weights on average over the cycle (mean vertical force {mean:.0f} N "
            f"against m g = {model.mass * model.gravity:.0f} N): the subject's mass is about {implied:.1f} kg, not "
            f"{model.mass:g} kg; give --mass {implied:.1f} (mass=) or check the plates' calibration")


def hip_centre_warning(gait: Gait, with_typical_hip: Gait) -> str | None:
    """The hip-centre hint (module Notes): ``gait`` as read, ``with_typical_hip`` the same files
    read with :func:`typical_hip_in_pelvis`; None when the typical hip centre does not help."""
    ours = _rms(gait.moments[:, 2])
    theirs = _rms(with_typical_hip.moments[:, 2])
    if theirs >= HIP_CENTRE_GAIN * ours:
        return None
    x, y = typical_hip_in_pelvis(gait.model.height)
    return (f"pelvis moment residual {ours:.1f} N m RMS with pelvis_tx/ty taken as the hip centres; with the hip "
            f"centre of an OpenSim gait model ({x:+.3f}, {y:+.3f}) m in the pelvis frame it is {theirs:.1f} N m: if "
            "the kinematics come from an OpenSim model (its pelvis origin is not at the hips), give --osim "
            "SUBJECT.osim (hip_in_pelvis=hip_in_pelvis_of_osim(...))")


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.asarray(values) ** 2)))

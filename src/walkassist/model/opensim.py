"""OpenSim 4.x export of the human model as a ``.osim`` file (written with ``xml.etree``; OpenSim
itself is never imported: its bundled CasADi clashes with the ``casadi`` wheel in one process).

Notes
-----
The export reproduces :class:`walkassist.model.HumanModel` exactly, so that OpenSim's inverse
dynamics on it gives our generalized forces:

* 9 ``Body`` elements with our masses (kg), centres of mass (body frame, m) and moments of inertia
  about the centre of mass (kg m^2). ``Izz`` (about the medio-lateral axis, the only one a planar
  motion excites) is ours; we set ``Ixx = Iyy = Izz``. For a motion whose angular velocity is
  always along ``z`` and a diagonal inertia, Euler's equations ``M = I alpha + omega x (I omega)``
  do not involve ``Ixx`` or ``Iyy``; equal values satisfy the triangle inequalities
  ``Ixx + Iyy >= Izz`` etc. that Simbody requires of a physical inertia.
* The pelvis hangs from ground by a ``PlanarJoint`` whose coordinates are, in OpenSim's order,
  ``pelvis_tilt`` (rotation about the shared z axis, rad), ``pelvis_tx`` and ``pelvis_ty``
  (translation of the pelvis origin, the hip joint centre, along ground x and y, m). Simbody's
  planar mobilizer translates along the *parent* (ground) axes, as our model does.
* Every other body hangs from its parent by one revolute joint whose parent frame is offset to
  ``joint_in_parent`` (parent body frame, m) and whose child frame is the child body's origin.
  Joints about +z are ``PinJoint``; ``neck_flexion`` turns about -z and is a ``CustomJoint`` with
  rotation axis ``0 0 -1`` (so the generalized force is the moment about -z, as ours).
* Gravity ``0 -g 0`` (ground y up); no contact geometry: ground reaction forces come in through
  an ``ExternalLoads`` file (:mod:`walkassist.formats.loads`).
* Optional devices add their own OpenSim forces: each object's ``opensim_force(model, field)``
  returns the element (the tension spring of :mod:`walkassist.device.spring` a ``PathSpring``,
  tension ``K max(0, l - l0)``, dissipation 0, along a two-point ``GeometryPath``).
* Optional muscles (a :class:`walkassist.model.muscles.MuscleActuation`) become
  ``DeGrooteFregly2016Muscle`` forces with our parameters and gait10dof18musc's paths mapped onto
  our bodies (fixed, conditional and moving path points; see :mod:`walkassist.model.muscles.paths`).

Floats are written with ``repr`` (the shortest string that reads back to the same double).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from typing import Sequence

from ..errors import InputError

#: The OpenSimDocument version written (4.0 format; read by every OpenSim 4.x).
OSIM_DOCUMENT_VERSION = "40000"
#: Name of the joint of each non-root body.
JOINT_NAME = {"trunk": "lumbar", "head": "neck", "thigh_r": "hip_r", "shank_r": "knee_r",
              "foot_r": "ankle_r", "thigh_l": "hip_l", "shank_l": "knee_l", "foot_l": "ankle_l",
              "toes_r": "mtp_r", "toes_l": "mtp_l"}
PELVIS_JOINT_NAME = "ground_pelvis"
#: Default coordinate ranges (not clamped; informative only): rad for rotations, m for translations.
ROTATION_RANGE = (-math.pi, math.pi)
TRANSLATION_RANGE = {"pelvis_tx": (-100.0, 100.0), "pelvis_ty": (-5.0, 5.0)}


def fmt(value: float) -> str:
    """Shortest round-trip text of a float."""
    return repr(float(value))


def vec(*values: float) -> str:
    """Space-separated floats, as OpenSim writes ``Vec3``/``Vec6`` properties."""
    return " ".join(fmt(v) for v in values)


def write_osim(model, path, devices: Sequence = (), muscles=None) -> None:
    """Write ``model`` (and optional devices and muscles) as an OpenSim 4.x ``.osim`` model.

    Parameters
    ----------
    model : HumanModel
    path : str or path-like
        Output file (conventionally ``model.osim``).
    devices : sequence
        Objects with a method ``opensim_force(model, field)`` returning their OpenSim force
        element (e.g. :class:`walkassist.device.Spring`, a ``PathSpring``) and a ``name`` unique
        among them.
    muscles : walkassist.model.muscles.MuscleActuation, optional
        Muscle-tendon units, each written as a ``DeGrooteFregly2016Muscle``.

    Raises
    ------
    InputError
        Naming ``devices[i]``, if an element has no ``opensim_force`` or repeats a name.

    Notes
    -----
    See the module docstring for frames, joints and the inertia choice.
    """
    root = osim_tree(model, devices, muscles)
    ET.indent(root, space="\t")
    tmp = f"{os.fspath(path)}.tmp"
    ET.ElementTree(root).write(tmp, encoding="UTF-8", xml_declaration=True)
    os.replace(tmp, path)


def osim_tree(model, devices: Sequence = (), muscles=None) -> ET.Element:
    """The ``OpenSimDocument`` element of :func:`write_osim`."""
    devices = list(devices)
    doc = ET.Element("OpenSimDocument", Version=OSIM_DOCUMENT_VERSION)
    m = ET.SubElement(doc, "Model", name="walkassist_9body")
    ET.SubElement(m, "credits").text = (
        f"walkassist HumanModel(height={model.height!r}, mass={model.mass!r}); segment parameters "
        "de Leva 1996 (see walkassist.model.anthropometry)")
    ET.SubElement(m, "length_units").text = "meters"
    ET.SubElement(m, "force_units").text = "N"
    ET.SubElement(m, "Ground", name="ground")
    ET.SubElement(m, "gravity").text = vec(0.0, -model.gravity, 0.0)

    bodyset = ET.SubElement(m, "BodySet", name="bodyset")
    objects = ET.SubElement(bodyset, "objects")
    for b in model.tree.bodies:
        body = ET.SubElement(objects, "Body", name=b.name)
        ET.SubElement(body, "mass").text = fmt(b.mass)
        ET.SubElement(body, "mass_center").text = vec(b.com[0], b.com[1], 0.0)
        ET.SubElement(body, "inertia").text = vec(b.inertia, b.inertia, b.inertia, 0.0, 0.0, 0.0)
    ET.SubElement(bodyset, "groups")

    jointset = ET.SubElement(m, "JointSet", name="jointset")
    objects = ET.SubElement(jointset, "objects")
    names = model.coordinate_names
    for b in model.tree.bodies:
        if b.parent < 0:
            _planar_joint(objects, b, names)
        else:
            parent = model.tree.bodies[b.parent].name
            _revolute_joint(objects, b, parent, names[b.coordinate])
    ET.SubElement(jointset, "groups")

    forceset = ET.SubElement(m, "ForceSet", name="forceset")
    objects = ET.SubElement(forceset, "objects")
    seen = set()
    for i, device in enumerate(devices):
        field = f"devices[{i}]"
        if not callable(getattr(device, "opensim_force", None)):
            raise InputError(field, device, "a device with an opensim_force(model, field) method "
                             "(e.g. walkassist.device.Spring)")
        name = getattr(device, "name", None)
        if not isinstance(name, str) or not name or name in seen:
            raise InputError(f"{field}.name", name, "a non-empty string, unique among the devices")
        seen.add(name)
        objects.append(device.opensim_force(model, field))
    for coordinate in model.passive_coordinate_names:
        _passive_joint_spring(objects, coordinate, model.mtp_stiffness, model.mtp_damping)
    if muscles is not None:
        for attr in ("parameters", "paths", "settings"):
            if not hasattr(muscles, attr):
                raise InputError("muscles", muscles, "a walkassist.model.muscles.MuscleActuation")
        joints = {names[b.coordinate]: JOINT_NAME[b.name] for b in model.tree.bodies if b.parent >= 0}
        for p in muscles.parameters:
            _muscle(objects, p, muscles.paths[p.name], muscles.settings, joints)
    ET.SubElement(forceset, "groups")
    return doc


def _passive_joint_spring(objects: ET.Element, coordinate: str, stiffness: float, damping: float) -> None:
    """A ``SpringGeneralizedForce`` ``-k q - d qd`` on ``coordinate`` (N m/rad, N m s/rad)."""
    force = ET.SubElement(objects, "SpringGeneralizedForce", name=f"passive_{coordinate}")
    ET.SubElement(force, "coordinate").text = coordinate
    ET.SubElement(force, "stiffness").text = fmt(stiffness)
    ET.SubElement(force, "rest_length").text = fmt(0.0)
    ET.SubElement(force, "viscosity").text = fmt(damping)


def _coordinate(parent: ET.Element, name: str, rotational: bool) -> None:
    c = ET.SubElement(parent, "Coordinate", name=name)
    ET.SubElement(c, "default_value").text = "0"
    ET.SubElement(c, "default_speed_value").text = "0"
    ET.SubElement(c, "range").text = vec(*(ROTATION_RANGE if rotational else TRANSLATION_RANGE[name]))
    ET.SubElement(c, "clamped").text = "false"
    ET.SubElement(c, "locked").text = "false"


def _offset_frame(frames: ET.Element, name: str, parent_path: str, translation) -> None:
    f = ET.SubElement(frames, "PhysicalOffsetFrame", name=name)
    ET.SubElement(f, "socket_parent").text = parent_path
    ET.SubElement(f, "translation").text = vec(translation[0], translation[1], 0.0)
    ET.SubElement(f, "orientation").text = "0 0 0"


def _joint_frames(joint: ET.Element, parent: str, child: str) -> None:
    ET.SubElement(joint, "socket_parent_frame").text = f"{parent}_offset"
    ET.SubElement(joint, "socket_child_frame").text = f"{child}_offset"


def _planar_joint(objects: ET.Element, body, names) -> None:
    j = ET.SubElement(objects, "PlanarJoint", name=PELVIS_JOINT_NAME)
    _joint_frames(j, "ground", body.name)
    coords = ET.SubElement(j, "coordinates")
    # OpenSim's PlanarJoint order: rotation about z, then translation along parent x and y.
    for name, rotational in (("pelvis_tilt", True), ("pelvis_tx", False), ("pelvis_ty", False)):
        _coordinate(coords, name, rotational)
    frames = ET.SubElement(j, "frames")
    _offset_frame(frames, "ground_offset", "/ground", (0.0, 0.0))
    _offset_frame(frames, f"{body.name}_offset", f"/bodyset/{body.name}", (0.0, 0.0))


def _revolute_joint(objects: ET.Element, body, parent: str, coordinate: str) -> None:
    kind = "PinJoint" if body.axis_sign > 0 else "CustomJoint"
    j = ET.SubElement(objects, kind, name=JOINT_NAME[body.name])
    _joint_frames(j, parent, body.name)
    _coordinate(ET.SubElement(j, "coordinates"), coordinate, True)
    frames = ET.SubElement(j, "frames")
    _offset_frame(frames, f"{parent}_offset", f"/bodyset/{parent}", body.joint_in_parent)
    _offset_frame(frames, f"{body.name}_offset", f"/bodyset/{body.name}", (0.0, 0.0))
    if kind == "CustomJoint":
        _spatial_transform(j, coordinate, body.axis_sign)


def _spatial_transform(joint: ET.Element, coordinate: str, sign: float) -> None:
    st = ET.SubElement(joint, "SpatialTransform")
    # One driven rotation about (0, 0, sign); the other two rotation axes only need to be
    # independent of it, and every translation is constant zero.
    axes = [("rotation1", (0.0, 0.0, sign), True), ("rotation2", (1.0, 0.0, 0.0), False),
            ("rotation3", (0.0, 1.0, 0.0), False), ("translation1", (1.0, 0.0, 0.0), False),
            ("translation2", (0.0, 1.0, 0.0), False), ("translation3", (0.0, 0.0, 1.0), False)]
    for name, axis, driven in axes:
        ta = ET.SubElement(st, "TransformAxis", name=name)
        ET.SubElement(ta, "coordinates").text = coordinate if driven else ""
        ET.SubElement(ta, "axis").text = vec(*axis)
        if driven:
            fn = ET.SubElement(ta, "LinearFunction", name="function")
            ET.SubElement(fn, "coefficients").text = "1 0"
        else:
            fn = ET.SubElement(ta, "Constant", name="function")
            ET.SubElement(fn, "value").text = "0"


def _muscle(objects: ET.Element, p, path_points, settings, joints: dict) -> None:
    """A ``DeGrooteFregly2016Muscle`` with the parameters ``p`` along ``path_points``.

    The tendon law's ``kT`` is written as OpenSim's ``tendon_strain_at_one_norm_force``,
    ``ln((1 + c3) / c1) / kT = ln(6) / kT`` (the same curve).
    """
    muscle = ET.SubElement(objects, "DeGrooteFregly2016Muscle", name=p.name)
    path = ET.SubElement(muscle, "GeometryPath", name="path")
    pps = ET.SubElement(path, "PathPointSet")
    pobjects = ET.SubElement(pps, "objects")
    for point in path_points:
        tag = {"fixed": "PathPoint", "conditional": "ConditionalPathPoint", "moving": "MovingPathPoint"}[point.kind]
        pp = ET.SubElement(pobjects, tag, name=point.name)
        ET.SubElement(pp, "socket_parent_frame").text = f"/bodyset/{point.body}"
        coordinate = None if point.coordinate is None else f"/jointset/{joints[point.coordinate]}/{point.coordinate}"
        if point.kind == "moving":
            for axis in "xyz":
                ET.SubElement(pp, f"socket_{axis}_coordinate").text = coordinate
            for axis, (knots, values) in zip("xyz", point.splines):
                spline = ET.SubElement(ET.SubElement(pp, f"{axis}_location"), "SimmSpline", name="function")
                ET.SubElement(spline, "x").text = vec(*knots)
                ET.SubElement(spline, "y").text = vec(*values)
        else:
            ET.SubElement(pp, "location").text = vec(*point.location)
            if point.kind == "conditional":
                ET.SubElement(pp, "socket_coordinate").text = coordinate
                ET.SubElement(pp, "range").text = vec(*point.range)
    ET.SubElement(pps, "groups")
    values = {
        "max_isometric_force": p.max_isometric_force, "optimal_fiber_length": p.optimal_fiber_length,
        "tendon_slack_length": p.tendon_slack_length, "pennation_angle_at_optimal": p.pennation_angle,
        "max_contraction_velocity": p.max_contraction_velocity / p.optimal_fiber_length,
        "activation_time_constant": settings.activation_time_constant,
        "deactivation_time_constant": settings.deactivation_time_constant,
        "activation_dynamics_smoothing": settings.activation_smoothing,
        "fiber_damping": settings.fiber_damping,
        "tendon_strain_at_one_norm_force": math.log(6.0) / p.tendon_stiffness,
    }
    for name, value in values.items():
        ET.SubElement(muscle, name).text = fmt(value)

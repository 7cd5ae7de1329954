"""The .osim export: structure, mass properties to full precision, and kinematics re-derived
from the XML alone (OpenSim joint semantics) against the model's own forward kinematics."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.device import Spring
from walkassist.errors import InputError
from walkassist.model.opensim import write_osim


def _floats(text):
    return [float(v) for v in text.split()]


@pytest.fixture
def osim(model, tmp_path):
    path = tmp_path / "model.osim"
    model.to_opensim(path)
    return ET.parse(path).getroot()


def _joints(root):
    """name -> (kind, parent body, child body, parent offset (x, y, z), coordinates, axis z sign)."""
    out = {}
    for joint in root.find("Model/JointSet/objects"):
        frames = {f.get("name"): f for f in joint.find("frames")}
        parent = frames[joint.findtext("socket_parent_frame")]
        child = frames[joint.findtext("socket_child_frame")]
        coords = [c.get("name") for c in joint.find("coordinates")]
        sign = 1.0
        if joint.tag == "CustomJoint":
            axis = next(a for a in joint.iter("TransformAxis") if a.get("name") == "rotation1")
            assert axis.findtext("coordinates") == coords[0]
            sign = _floats(axis.findtext("axis"))[2]
        assert _floats(child.findtext("translation")) == [0.0, 0.0, 0.0]
        assert _floats(parent.findtext("orientation")) == [0.0, 0.0, 0.0]
        assert _floats(child.findtext("orientation")) == [0.0, 0.0, 0.0]
        out[joint.get("name")] = (joint.tag, parent.findtext("socket_parent").rsplit("/", 1)[-1],
                                  child.findtext("socket_parent").rsplit("/", 1)[-1],
                                  _floats(parent.findtext("translation")), coords, sign)
    return out


def test_bodies_have_our_mass_properties_to_full_precision(model, osim):
    assert osim.tag == "OpenSimDocument"
    bodies = osim.findall("Model/BodySet/objects/Body")
    assert [b.get("name") for b in bodies] == list(model.body_names)
    for b in bodies:
        ours = model.body(b.get("name"))
        assert float(b.findtext("mass")) == ours.mass
        assert _floats(b.findtext("mass_center")) == [ours.com[0], ours.com[1], 0.0]
        ixx, iyy, izz, *products = _floats(b.findtext("inertia"))
        assert izz == ours.inertia
        # Out-of-plane moments: a physical inertia (triangle inequalities), no products.
        assert ixx + iyy >= izz and iyy + izz >= ixx and ixx + izz >= iyy
        assert products == [0.0, 0.0, 0.0]
    assert math.isclose(sum(float(b.findtext("mass")) for b in bodies), model.mass, rel_tol=1e-14)
    assert _floats(osim.findtext("Model/gravity")) == [0.0, -model.gravity, 0.0]


def test_joint_hierarchy_and_coordinates(model, osim):
    joints = _joints(osim)
    coords = [c for j in joints.values() for c in j[4]]
    assert sorted(coords) == sorted(model.coordinate_names) and len(coords) == 11
    kind, parent, child, offset, names, _ = joints["ground_pelvis"]
    # OpenSim's PlanarJoint order is (rotation z, translation x, translation y).
    assert (kind, parent, child, names) == ("PlanarJoint", "ground", "pelvis",
                                            ["pelvis_tilt", "pelvis_tx", "pelvis_ty"])
    by_child = {j[2]: j for j in joints.values()}
    for b in model.tree.bodies[1:]:
        kind, parent, child, offset, names, sign = by_child[b.name]
        assert parent == model.tree.bodies[b.parent].name
        assert names == [model.coordinate_names[b.coordinate]]
        assert offset == [b.joint_in_parent[0], b.joint_in_parent[1], 0.0]
        assert sign == b.axis_sign
        assert kind == ("PinJoint" if b.axis_sign > 0 else "CustomJoint")
    assert by_child["head"][0] == "CustomJoint"  # neck_flexion turns about -z


def test_xml_kinematics_match_model_forward_kinematics(model, osim, rng):
    """Body poses computed from the exported XML with OpenSim's joint semantics (PlanarJoint:
    translation along ground axes then rotation about z; PinJoint/CustomJoint: rotation about
    the axis at the parent offset) equal ``model.body_poses``."""
    joints = {j[2]: j for j in _joints(osim).values()}
    q = rng.uniform(-1.0, 1.0, (20, 11))
    col = {n: q[:, k] for k, n in enumerate(model.coordinate_names)}
    pose = {"pelvis": (col["pelvis_tx"], col["pelvis_ty"], col["pelvis_tilt"])}
    pending = [b for b in model.body_names if b != "pelvis"]
    while pending:
        for child in list(pending):
            _, parent, _, offset, names, sign = joints[child]
            if parent in pose:
                x, y, th = pose[parent]
                ox = x + np.cos(th) * offset[0] - np.sin(th) * offset[1]
                oy = y + np.sin(th) * offset[0] + np.cos(th) * offset[1]
                pose[child] = (ox, oy, th + sign * col[names[0]])
                pending.remove(child)
    ours = model.body_poses(q)
    for name in model.body_names:
        np.testing.assert_allclose(np.column_stack(pose[name]), ours[name], rtol=0, atol=1e-13)


def test_springs_become_path_springs(model, tmp_path):
    spring = Spring("spring_r", "pelvis", (0.05, 0.1), "shank_r", (0.04, -0.1), 1234.5, 0.321)
    write_osim(model, tmp_path / "m.osim", devices=[spring])
    s = ET.parse(tmp_path / "m.osim").getroot().find("Model/ForceSet/objects/PathSpring")
    assert s.get("name") == "spring_r"
    assert float(s.findtext("stiffness")) == 1234.5 and float(s.findtext("resting_length")) == 0.321
    assert float(s.findtext("dissipation")) == 0.0
    points = s.findall("GeometryPath/PathPointSet/objects/PathPoint")
    assert [p.findtext("socket_parent_frame") for p in points] == ["/bodyset/pelvis", "/bodyset/shank_r"]
    assert [_floats(p.findtext("location")) for p in points] == [[0.05, 0.1, 0.0], [0.04, -0.1, 0.0]]


@pytest.mark.parametrize("change, field", [
    ({"body2": "arm_r"}, "devices[0].body2"),
    ({"stiffness": -1.0}, "s.stiffness"),
    ({"resting_length": 0.0}, "devices[0].resting_length"),
    ({"point1": (0.0, float("nan"))}, "s.point1"),
])
def test_bad_springs_are_rejected(model, tmp_path, change, field):
    args = dict(name="s", body1="pelvis", point1=(0.0, 0.1), body2="shank_r", point2=(0.0, -0.1),
                stiffness=100.0, resting_length=0.3)
    args.update(change)
    with pytest.raises(InputError) as err:
        write_osim(model, tmp_path / "m.osim", devices=[Spring(**args)])
    assert err.value.field == field


def test_devices_need_an_opensim_force_and_distinct_names(model, tmp_path):
    spring = Spring("s", "pelvis", (0.0, 0.1), "shank_r", (0.0, -0.1), 100.0, 0.3)
    with pytest.raises(InputError) as err:
        write_osim(model, tmp_path / "m.osim", devices=[spring, "a band"])
    assert err.value.field == "devices[1]"
    with pytest.raises(InputError) as err:
        write_osim(model, tmp_path / "m.osim", devices=[spring, spring])
    assert err.value.field == "devices[1].name"
    assert not (tmp_path / "m.osim").exists()


def test_other_body_sizes_export_their_own_parameters(tmp_path):
    big = HumanModel(height=1.92, mass=95.0)
    big.to_opensim(tmp_path / "big.osim")
    masses = {b.get("name"): float(b.findtext("mass"))
              for b in ET.parse(tmp_path / "big.osim").getroot().iter("Body")}
    assert masses == big.body_masses

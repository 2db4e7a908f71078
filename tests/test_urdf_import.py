"""hicgen.urdf_import on the vendor Panda and UR5 of example-robot-data: the imported text is the
reduced vendor model (Pinocchio, MuJoCo), the sensor/tool split is right (Newton-Euler), errors name
file and joint/link/field. References are built here from the vendor files (pin.buildReducedModel,
an independent ElementTree read of the inertials), never from the code under test."""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from hicgen.urdf_import import (ImportSpec, Inertial, R_to_rpy, SensorSpec, ToolSpec, URDFImportError, import_urdf,
                                parse_import_tables, resolve_urdf)

ROOT = Path(__file__).resolve().parents[1]
FAKE_CONFIG = ROOT / "hicgen/robots/robot.toml"  # only its folder matters to resolve_urdf
PANDA, PANDA_SOURCE = resolve_urdf({"package": "example-robot-data",
                                    "path": "robots/panda_description/urdf/panda.urdf"}, FAKE_CONFIG)
UR5, UR5_SOURCE = resolve_urdf({"package": "example-robot-data",
                                "path": "robots/ur_description/urdf/ur5_robot.urdf"}, FAKE_CONFIG)
FINGERS = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
TOL = 1e-12

# test-owned sensor and tool (ATI Mini45-like sensor, a small tool with an off-axis CoM and a tilted E)
SENSOR_BODY = Inertial(0.092, (0.001, -0.002, 0.0079), (1.4e-5, 1.3e-5, 2.3e-5, 1e-7, -2e-7, 3e-7))
S_XYZ, S_RPY = (0.001, 0.002, 0.0157), (0.01, -0.02, 0.3)
TOOL_BODY = Inertial(0.21, (0.003, 0.004, 0.05), (2.0e-4, 2.2e-4, 5e-5, 1e-6, 2e-6, -3e-6))


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(1.0, np.linalg.norm(b)))


def reduced_vendor(path: Path, lock: dict[str, float]) -> pin.Model:
    """The vendor model with the locked joints frozen by Pinocchio itself."""
    full = pin.buildModelFromUrdf(str(path))
    q0 = pin.neutral(full)
    for name, value in lock.items():
        q0[full.joints[full.getJointId(name)].idx_q] = value
    return pin.buildReducedModel(full, [full.getJointId(n) for n in lock], q0)


def random_states(model: pin.Model, n=20, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(model.lowerPositionLimit, model.upperPositionLimit) for _ in range(n)]


def assert_same_model(imported: pin.Model, reference: pin.Model, mount=pin.SE3.Identity(), gravity=True):
    """M(q), g(q) and every common frame's placement (reference = mount * imported) at 20 random q."""
    assert list(imported.names) [1:] == list(reference.names)[1:]
    common = [f.name for f in imported.frames if f.name != "universe" and reference.existFrame(f.name)]
    assert len(common) >= imported.nv
    di, dr = imported.createData(), reference.createData()
    worst = 0.0
    for q in random_states(imported):
        worst = max(worst, rel(pin.crba(imported, di, q), pin.crba(reference, dr, q)))
        if gravity:
            worst = max(worst, rel(pin.computeGeneralizedGravity(imported, di, q),
                                   pin.computeGeneralizedGravity(reference, dr, q)))
        pin.framesForwardKinematics(imported, di, q)
        pin.framesForwardKinematics(reference, dr, q)
        for name in common:
            T_i = mount * di.oMf[imported.getFrameId(name)]
            worst = max(worst, rel(T_i.homogeneous, dr.oMf[reference.getFrameId(name)].homogeneous))
    assert worst <= TOL, worst


def mujoco_model(text: str) -> mujoco.MjModel:
    """The text loaded as hicgen/sim/twin.py loads a URDF."""
    spec = mujoco.MjSpec.from_string(text)
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    return spec.compile()


def panda_with_sensor_and_tool(**lock):
    return import_urdf(PANDA, ImportSpec(lock={**FINGERS, **lock}),
                       SensorSpec("panda_link8", "ft_sensor", S_XYZ, S_RPY, SENSOR_BODY),
                       ToolSpec("contact_point", "panda_hand_tcp", (0.0, 0.01, 0.0), (math.pi, 0.0, 0.2), TOOL_BODY),
                       "ft_sensor")


def ur5_with_sensor_and_tool():
    return import_urdf(UR5, ImportSpec(), SensorSpec("tool0", "ft_sensor", S_XYZ, S_RPY, SENSOR_BODY),
                       ToolSpec("contact_point", None, (0.0, 0.0, 0.1), (math.pi, 0.0, 0.0), TOOL_BODY), "ft_sensor")


# --------------------------------------------------------------------------- the vendor models

@pytest.mark.parametrize("lock", [FINGERS, {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03},
                                  {**FINGERS, "panda_joint7": 0.3}, {**FINGERS, "panda_joint4": -1.2}])
def test_panda_equals_the_reduced_vendor_model(lock):
    out = import_urdf(PANDA, ImportSpec(lock=lock), sensor_link="panda_hand_tcp")
    assert_same_model(pin.buildModelFromXML(out.text), reduced_vendor(PANDA, lock))
    assert out.locked == lock


def test_a_mimic_finger_follows_its_locked_leader():
    out = import_urdf(PANDA, ImportSpec(lock={"panda_finger_joint1": 0.03}), sensor_link="panda_hand_tcp")
    assert out.locked == {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03}  # multiplier 1, offset 0
    both = {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03}
    assert_same_model(pin.buildModelFromXML(out.text), reduced_vendor(PANDA, both))
    assert any("panda_finger_joint2" in n and "mimics" in n for n in out.notes)


# shoulder_lift's origin has pitch 1.57079632679: locked near 0 its fixed origin sits at the rpy singularity
@pytest.mark.parametrize("lock", [{}, {"wrist_3_joint": 0.3}, {"elbow_joint": -0.5}, {"shoulder_lift_joint": 1e-7},
                                  {"shoulder_lift_joint": 2.0510e-12}])
def test_ur5_equals_the_vendor_model_without_its_world_root(lock):
    out = import_urdf(UR5, ImportSpec(lock=lock), sensor_link="tool0")
    assert_same_model(pin.buildModelFromXML(out.text), reduced_vendor(UR5, lock))
    assert out.root == "base_link" and out.mount == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert '"world"' not in out.text


def test_a_world_root_becomes_the_mount_pose(tmp_path):
    xyz, rpy = (0.1, -0.2, 0.75), (0.3, -0.4, 2.0)  # a tilted wall mount
    vendor = UR5.read_text().replace('<origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0"/>\n  </joint>\n</robot>',
                                     f'<origin rpy="{rpy[0]} {rpy[1]} {rpy[2]}" xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/>'
                                     "\n  </joint>\n</robot>")
    assert vendor != UR5.read_text()
    (tmp_path / "ur5_mounted.urdf").write_text(vendor)
    out = import_urdf(tmp_path / "ur5_mounted.urdf", sensor_link="tool0")
    assert out.mount == (xyz, rpy)
    mount = pin.SE3(pin.rpy.rpyToMatrix(np.array(rpy)), np.array(xyz))
    assert_same_model(pin.buildModelFromXML(out.text), pin.buildModelFromUrdf(str(tmp_path / "ur5_mounted.urdf")),
                      mount=mount, gravity=False)


@pytest.mark.parametrize("make", [panda_with_sensor_and_tool, ur5_with_sensor_and_tool,
                                  lambda: import_urdf(UR5, sensor_link="tool0")])
def test_mujoco_loads_the_text_with_pinocchio_dynamics(make):
    out = make()
    model = pin.buildModelFromXML(out.text)
    data = model.createData()
    mj = mujoco_model(out.text)
    mjd = mujoco.MjData(mj)
    links = [l.get("name") for l in ET.fromstring(out.text).findall("link")]
    bodies = [mj.body(i).name for i in range(mj.nbody)]
    assert sorted(bodies) == sorted(["world"] + links)  # no link merged into the world body or dropped
    root = mj.body(out.root)
    assert root.parentid[0] == 0 and np.all(root.pos == 0.0) and np.all(root.quat == (1.0, 0.0, 0.0, 0.0))
    assert [mj.joint(i).name for i in range(mj.njnt)] == list(out.joints)
    worst = 0.0
    for q in random_states(model):
        mjd.qpos[:] = q
        mjd.qvel[:] = 0.0
        mujoco.mj_forward(mj, mjd)
        M = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, mjd, M)
        worst = max(worst, rel(M, pin.crba(model, data, q)),
                    rel(mjd.qfrc_bias, pin.computeGeneralizedGravity(model, data, q)))
    assert worst <= 1e-10, worst


def test_transmissions_and_gazebo_tags_are_not_the_model(tmp_path):
    out = import_urdf(UR5, sensor_link="tool0")
    vendor = ET.parse(UR5).getroot()
    top_joints = [j.get("name") for j in vendor.findall("joint")]
    assert vendor.findall("transmission") and vendor.findall("gazebo")
    text = ET.fromstring(out.text)
    assert [c.tag for c in text if c.tag not in ("link", "joint")] == []
    assert sorted(j.get("name") for j in text.findall("joint")) == sorted(n for n in top_joints if n != "world_joint")
    # a <transmission> naming a joint that does not exist must not become one
    ghost = UR5.read_text().replace('<joint name="wrist_3_joint">\n      <hardwareInterface>',
                                    '<joint name="ghost_joint">\n      <hardwareInterface>')
    assert "ghost_joint" in ghost
    (tmp_path / "ghost.urdf").write_text(ghost)
    out = import_urdf(tmp_path / "ghost.urdf", sensor_link="tool0")
    assert "ghost_joint" not in out.text and len(out.joints) == 6


def test_visuals_collisions_and_meshes_are_dropped():
    out = import_urdf(PANDA, ImportSpec(lock=FINGERS), sensor_link="panda_hand_tcp")
    for word in ("visual", "collision", "mesh", "package://", "mimic", "dynamics", "safety_controller"):
        assert word not in out.text


def test_panda_needs_its_fingers_locked():
    with pytest.raises(URDFImportError) as exc:
        import_urdf(PANDA, ImportSpec(), sensor_link="panda_hand_tcp")
    msg = str(exc.value)
    assert "panda.urdf" in msg and "'panda_finger_joint1'" in msg and "[import] lock = { panda_finger_joint1 =" in msg
    with pytest.raises(URDFImportError, match=r"panda\.urdf.*'panda_finger_joint2' mimics 'panda_finger_joint1'"):
        import_urdf(PANDA, ImportSpec(lock={"panda_finger_joint2": 0.0}), sensor_link="panda_hand_tcp")
    with pytest.raises(URDFImportError, match=r"panda\.urdf.*panda_finger_joint2.*mimics"):
        import_urdf(PANDA, ImportSpec(lock={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.02}),
                    sensor_link="panda_hand_tcp")


def test_limits_and_dynamics_are_the_vendor_values():
    out = import_urdf(PANDA, ImportSpec(lock=FINGERS), sensor_link="panda_hand_tcp")
    full = pin.buildModelFromUrdf(str(PANDA))  # pinocchio reads <limit> and <dynamics> itself
    for name in out.joints:
        i = full.joints[full.getJointId(name)].idx_v
        assert out.limits[name] == (full.lowerPositionLimit[i], full.upperPositionLimit[i], full.velocityLimit[i],
                                    full.effortLimit[i])
        assert out.dynamics[name] == (full.damping[i], full.friction[i])
    assert len(out.joints) == 7
    assert any("0.003" in n and "ImportedURDF.dynamics" in n for n in out.notes)
    ur5 = import_urdf(UR5, sensor_link="tool0")
    assert set(ur5.dynamics.values()) == {(0.0, 0.0)}


# --------------------------------------------------------------------------- sensor and tool

def vendor_inertials(path: Path) -> dict[str, pin.Inertia]:
    """Each link's <inertial> as a pin.Inertia in link axes, read here with ElementTree."""
    out = {}
    for link in ET.parse(path).getroot().findall("link"):
        e = link.find("inertial")
        if e is None:
            continue
        o = e.find("origin")
        xyz = np.array([float(v) for v in o.get("xyz").split()])
        R = pin.rpy.rpyToMatrix(np.array([float(v) for v in o.get("rpy", "0 0 0").split()]))
        a = {k: float(v) for k, v in e.find("inertia").attrib.items()}
        I = np.array([[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]])
        out[link.get("name")] = pin.Inertia(float(e.find("mass").get("value")), xyz, R @ I @ R.T)
    return out


def spec_inertia(body: Inertial) -> pin.Inertia:
    ixx, iyy, izz, ixy, ixz, iyz = body.inertia
    return pin.Inertia(body.mass, np.array(body.com), np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))


def without_inertia(text: str, links: set[str]) -> str:
    root = ET.fromstring(text)
    for link in root.findall("link"):
        if link.get("name") in links:
            for e in link.findall("inertial"):
                link.remove(e)
    return ET.tostring(root, encoding="unicode")


def subtree(text: str, top: str) -> set[str]:
    joints = ET.fromstring(text).findall("joint")
    out, stack = set(), [top]
    while stack:
        link = stack.pop()
        out.add(link)
        stack += [j.find("child").get("link") for j in joints if j.find("parent").get("link") == link]
    return out


def body_wrench(model, data, frame: str, I: pin.Inertia) -> np.ndarray:
    """Newton-Euler: the wrench (frame axes) that moves rigid body I fixed to `frame`, with gravity."""
    fid = model.getFrameId(frame)
    v = pin.getFrameVelocity(model, data, fid, pin.LOCAL)
    a = pin.getFrameAcceleration(model, data, fid, pin.LOCAL)
    g = pin.Motion(data.oMf[fid].rotation.T @ model.gravity.linear, np.zeros(3))
    return (I * (a - g) + v.cross(I * v)).vector


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_payload_is_tool_plus_vendor_hand_and_sensor_body_is_arm_side(robot):
    if robot == "panda":
        out, vendor, flange, lock = panda_with_sensor_and_tool(), PANDA, "panda_link8", FINGERS
    else:
        out, vendor, flange, lock = ur5_with_sensor_and_tool(), UR5, "tool0", {}
    ref = reduced_vendor(vendor, lock)           # vendor kinematics: where the hand sits on the flange
    ref_data = ref.createData()
    pin.framesForwardKinematics(ref, ref_data, pin.neutral(ref))
    flange_M = ref_data.oMf[ref.getFrameId(flange)]
    hand = vendor_inertials(vendor)
    hand_links = sorted(subtree(ET.tostring(ET.parse(vendor).getroot(), encoding="unicode"), flange) - {flange})
    hand_links = [l for l in hand_links if l in hand and hand[l].mass > 0.0]
    assert (len(hand_links) == 3) if robot == "panda" else (hand_links == [])  # hand + 2 fingers
    # expected payload at S: the configured tool, plus each vendor hand link at its vendor pose on the
    # flange, now taken on S (the hand sits on the sensor's tool face)
    payload = spec_inertia(TOOL_BODY)
    for link in hand_links:
        flange_M_link = flange_M.actInv(ref_data.oMf[ref.getFrameId(link)])
        payload += flange_M_link.act(hand[link])
    assert payload.mass == pytest.approx(TOOL_BODY.mass + sum(hand[l].mass for l in hand_links), rel=1e-15)

    whole = pin.buildModelFromXML(out.text)
    arm_text = without_inertia(out.text, subtree(out.text, "ft_sensor"))
    arm = pin.buildModelFromXML(arm_text)
    vendor_text = Path(vendor).read_text()
    vendor_arm = reduced_vendor_text(without_inertia(vendor_text, subtree(vendor_text, flange) - {flange}), lock)
    rng = np.random.default_rng(1)
    worst = 0.0
    for q in random_states(whole, n=20, seed=2):
        v, a = rng.normal(size=whole.nv), rng.normal(size=whole.nv)
        tau = {}
        for key, m in (("whole", whole), ("arm", arm), ("vendor_arm", vendor_arm)):
            d = m.createData()
            tau[key] = pin.rnea(m, d, q, v, a).copy()
            pin.forwardKinematics(m, d, q, v, a)
            pin.updateFramePlacements(m, d)
            if key == "whole":
                w_payload = body_wrench(m, d, "ft_sensor", payload)
                J_S = pin.computeFrameJacobian(m, d, q, m.getFrameId("ft_sensor"), pin.LOCAL)
            if key == "arm":
                w_sensor = body_wrench(m, d, flange, spec_inertia(SENSOR_BODY))
                J_F = pin.computeFrameJacobian(m, d, q, m.getFrameId(flange), pin.LOCAL)
        worst = max(worst, rel(tau["whole"] - tau["arm"], J_S.T @ w_payload),
                    rel(tau["arm"] - tau["vendor_arm"], J_F.T @ w_sensor))
    assert worst <= TOL, worst


def reduced_vendor_text(text: str, lock: dict[str, float]) -> pin.Model:
    full = pin.buildModelFromXML(text)
    q0 = pin.neutral(full)
    for name, value in lock.items():
        q0[full.joints[full.getJointId(name)].idx_q] = value
    return pin.buildReducedModel(full, [full.getJointId(n) for n in lock], q0)


def test_sensor_and_contact_frames_sit_where_configured():
    out = panda_with_sensor_and_tool()
    model, ref = pin.buildModelFromXML(out.text), reduced_vendor(PANDA, FINGERS)
    d, dr = model.createData(), ref.createData()
    S_in_flange = pin.SE3(pin.rpy.rpyToMatrix(np.array(S_RPY)), np.array(S_XYZ))
    E_in_tcp = pin.SE3(pin.rpy.rpyToMatrix(np.array([math.pi, 0.0, 0.2])), np.array([0.0, 0.01, 0.0]))
    worst = 0.0
    for q in random_states(model, n=5):
        pin.framesForwardKinematics(model, d, q)
        pin.framesForwardKinematics(ref, dr, q)
        flange = dr.oMf[ref.getFrameId("panda_link8")]
        flange_M_tcp = flange.actInv(dr.oMf[ref.getFrameId("panda_hand_tcp")])
        S = flange * S_in_flange
        for name, expected in (("ft_sensor", S), ("panda_hand_tcp", S * flange_M_tcp),
                               ("contact_point", S * flange_M_tcp * E_in_tcp), ("panda_link8", flange)):
            worst = max(worst, rel(d.oMf[model.getFrameId(name)].homogeneous, expected.homogeneous))
    assert worst <= TOL, worst
    assert any("re-attached 'panda_hand_joint'" in n for n in out.notes)


def test_contact_frame_must_be_rigid_to_the_sensor():
    with pytest.raises(URDFImportError, match=r"panda\.urdf.*contact_parent 'panda_link3'"):
        import_urdf(PANDA, ImportSpec(lock=FINGERS), SensorSpec("panda_link8", "ft_sensor"),
                    ToolSpec("contact_point", "panda_link3"), "ft_sensor")


# --------------------------------------------------------------------------- synthetic URDFs

def two_link(joint_type="continuous", extra_joint="", extra_link="", limit="", root_link="base"):
    return f"""<?xml version="1.0"?>
<robot name="two">
  <link name="{root_link}"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0" rpy="0.2 0.3 0.4"/><mass value="1.5"/>
    <inertia ixx="0.01" iyy="0.02" izz="0.025" ixy="0.001" ixz="0" iyz="0.002"/></inertial></link>
  <link name="tip"/>
  {extra_link}
  <joint name="j1" type="{joint_type}"><parent link="{root_link}"/><child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 1 1"/>{limit}</joint>
  <joint name="tip_joint" type="fixed"><parent link="l1"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
  {extra_joint}
</robot>"""


def test_continuous_becomes_revolute_with_the_configured_limits(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(two_link(limit='<limit effort="5" velocity="2"/>'))
    vendor = pin.buildModelFromUrdf(str(path))
    assert vendor.nq == 2 and vendor.nv == 1  # pinocchio's continuous joint: (cos, sin)
    for limits in ((-2 * math.pi, 2 * math.pi), (-3.0, 1.0)):
        spec = ImportSpec() if limits[0] == -2 * math.pi else ImportSpec(continuous_limits=limits)
        out = import_urdf(path, spec, sensor_link="tip")
        model = pin.buildModelFromXML(out.text)
        assert model.nq == model.nv == 1
        assert out.limits["j1"] == (*limits, 2.0, 5.0)
        assert (model.lowerPositionLimit[0], model.upperPositionLimit[0]) == limits
        d, dv = model.createData(), vendor.createData()
        for q in (-0.7, 0.4, 2.5):
            qv = np.array([math.cos(q), math.sin(q)])
            assert rel(pin.crba(model, d, np.array([q])), pin.crba(vendor, dv, qv)) <= TOL
            pin.framesForwardKinematics(model, d, np.array([q]))
            pin.framesForwardKinematics(vendor, dv, qv)
            assert rel(d.oMf[model.getFrameId("tip")].homogeneous, dv.oMf[vendor.getFrameId("tip")].homogeneous) <= TOL
        assert mujoco_model(out.text).jnt_range[0].tolist() == list(limits)


def test_the_same_input_gives_the_same_bytes():
    texts = {panda_with_sensor_and_tool().text for _ in range(2)}
    assert len(texts) == 1
    code = ("import sys, hashlib; sys.path.insert(0, sys.argv[1]); import test_urdf_import as t; "
            "print(hashlib.sha256(t.panda_with_sensor_and_tool().text.encode()).hexdigest())")
    digests = {subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent)], check=True, text=True,
                              capture_output=True, env={"PYTHONHASHSEED": seed}).stdout.strip()
               for seed in ("1", "2")}
    assert digests == {hashlib.sha256(texts.pop().encode()).hexdigest()}


@pytest.mark.parametrize("text, words", [
    (two_link("planar"), ["'j1'", "planar"]),
    (two_link("floating"), ["'j1'", "floating"]),
    (two_link("ball"), ["'j1'", "'ball'"]),
    (two_link("revolute"), ["'j1'", "<limit>"]),
    (two_link("revolute", limit='<limit lower="1" upper="-1" effort="1" velocity="1"/>'), ["'j1'", "lower"]),
    (two_link(extra_link='<link name="world"/>',
              extra_joint='<joint name="w" type="fixed"><parent link="tip"/><child link="world"/></joint>'),
     ["'world'", "not the root"]),
    (two_link(root_link="world", extra_link='<link name="base"/>',
              extra_joint='<joint name="wb" type="revolute"><parent link="world"/><child link="base"/>'
                          '<limit lower="0" upper="1" effort="1" velocity="1"/></joint>'),
     ["'world'", "'wb' (revolute)"]),
    (two_link().replace('<mass value="1.5"/>', '<mass value="-1.5"/>'), ["link 'l1'", "mass"]),
    (two_link().replace('izz="0.025"', 'izz="-0.025"'), ["link 'l1'", "positive semi-definite"]),
    (two_link().replace('izz="0.025"', 'izz="0.05"'), ["link 'l1'", "triangle"]),
    (two_link().replace('<mass value="1.5"/>', '<mass value="heavy"/>'), ["link 'l1'", "<mass>", "'value'"]),
    (two_link().replace('<origin xyz="0 0 0.2" rpy="0 0 0"/>', '<origin xyz="0 0.2" rpy="0 0 0"/>'),
     ["joint 'j1'", "<origin xyz>"]),
    (two_link(extra_link='<link name="l1"/>'), ["link 'l1'", "twice"]),
    (two_link(extra_link='<link name="loose"/>'), ["root", "loose"]),
    (two_link(extra_joint='<joint name="j2" type="fixed"><parent link="tip"/><child link="nowhere"/></joint>'),
     ["joint 'j2'", "'nowhere'"]),
    (two_link(extra_joint='<joint name="j2" type="fixed"><parent link="base"/><child link="tip"/></joint>'),
     ["'tip'", "two joints"]),
    (two_link(extra_link='<link name="finger"/>',
              extra_joint='<joint name="f" type="prismatic"><parent link="tip"/><child link="finger"/>'
                          '<limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>'),
     ["'f'", "not on the chain", "lock = { f = 0.0 }"]),
    ("<robot><link name='a'></robot>", ["not valid XML"]),
])
def test_errors_name_the_file_and_the_joint_or_link(tmp_path, text, words):
    path = tmp_path / "bad_arm.urdf"
    path.write_text(text)
    with pytest.raises(URDFImportError) as exc:
        import_urdf(path, sensor_link="l1")
    for word in ["bad_arm.urdf"] + words:
        assert word in str(exc.value), (word, str(exc.value))


@pytest.mark.parametrize("spec, sensor, tool, words", [
    (ImportSpec(lock={"nope": 0.0}), None, None, ["'nope'"]),
    (ImportSpec(lock={"panda_joint8": 0.0}), None, None, ["'panda_joint8'", "fixed"]),
    (ImportSpec(lock={**FINGERS, "panda_joint4": 0.0}), None, None, ["import.lock.panda_joint4", "-0.0698"]),
    (ImportSpec(lock=FINGERS), SensorSpec("panda_link99", "ft_sensor"), None, ["[sensor] parent", "'panda_link99'"]),
    (ImportSpec(lock=FINGERS), SensorSpec("panda_link8", "panda_hand"), None, ["[sensor] link", "'panda_hand'"]),
    (ImportSpec(lock=FINGERS), None, ToolSpec("panda_hand"), ["[tool] contact_link", "'panda_hand'"]),
    (ImportSpec(lock=FINGERS), None, ToolSpec("tip", "nowhere"), ["[tool] contact_parent", "'nowhere'"]),
])
def test_spec_errors_name_the_file_and_the_field(spec, sensor, tool, words):
    with pytest.raises(URDFImportError) as exc:
        import_urdf(PANDA, spec, sensor, tool, "panda_hand_tcp" if sensor is None else sensor.link)
    for word in ["panda.urdf"] + words:
        assert word in str(exc.value), (word, str(exc.value))


# --------------------------------------------------------------------------- robot.toml tables

def test_import_tables_parse():
    data = tomllib.loads("""
[import]
lock = { a = 0.04, b = -1 }
continuous_limits = [-3.0, 3.0]
[sensor]
parent = "flange"
link = "ft"
position = [0, 0, 0.0157]
body = { mass = 0.092, com = [0, 0, 0.0079], inertia = [1e-5, 1e-5, 2e-5, 0, 0, 0] }
[tool]
contact_link = "E"
rpy = [3.141592653589793, 0, 0]
""")
    spec, sensor, tool = parse_import_tables(data, Path("robot.toml"))
    assert spec == ImportSpec(lock={"a": 0.04, "b": -1.0}, continuous_limits=(-3.0, 3.0))
    assert sensor == SensorSpec("flange", "ft", (0.0, 0.0, 0.0157), (0.0, 0.0, 0.0),
                                Inertial(0.092, (0.0, 0.0, 0.0079), (1e-5, 1e-5, 2e-5, 0.0, 0.0, 0.0)))
    assert tool == ToolSpec("E", None, (0.0, 0.0, 0.0), (3.141592653589793, 0.0, 0.0), None)
    assert parse_import_tables({}, Path("robot.toml")) == (ImportSpec(), None, None)


@pytest.mark.parametrize("toml, field", [
    ('[sensor]\nparent = "a"\nlink = "b"\nrpy = [0, 0]', "'sensor.rpy' must have 3 numbers"),
    ('[sensor]\nparent = "a"\nlink = "b"\nmass = 1.0', "sensor.mass"),
    ('[sensor]\nlink = "b"', "'sensor.parent'"),
    ('[sensor]\nparent = "a"\nlink = "b"\nbody = { mass = -1 }', "'sensor.body'"),
    ('[sensor]\nparent = "a"\nlink = "b"\nbody = { mass = 1, inertia = [1, 1, 3, 0, 0, 0] }', "'sensor.body'"),
    ('[sensor]\nparent = "a"\nlink = "b"\nbody = { mass = 1, com = [0, 0, "x"] }', "'sensor.body.com[2]'"),
    ('[tool]\nposition = [0, 0, 0]', "'tool.contact_link'"),
    ('[tool]\ncontact_link = "E"\nbody = { mass = 1, inertia = [1, 1, 1] }', "'tool.body.inertia'"),
    ('[tool]\ncontact_link = "world"', "'tool.contact_link'"),
    ('[import]\nlock = { j = "open" }', "'import.lock.j'"),
    ('[import]\nlock = { j = true }', "'import.lock.j'"),
    ('[import]\nlocks = { j = 0 }', "import.locks"),
    ('[import]\ncontinuous_limits = [1, -1]', "'import.continuous_limits'"),
    ('import = 3', "[import]"),
])
def test_table_errors_name_the_file_and_the_dotted_field(toml, field):
    with pytest.raises(URDFImportError) as exc:
        parse_import_tables(tomllib.loads(toml), Path("cfg/robot.toml"))
    assert str(exc.value).startswith("cfg/robot.toml: ") and field in str(exc.value), str(exc.value)


def test_resolve_urdf_from_a_package_or_a_file(tmp_path):
    import importlib.metadata

    assert PANDA.is_file() and PANDA.as_posix().endswith("share/example-robot-data/robots/panda_description/urdf/panda.urdf")
    assert PANDA_SOURCE == {"package": "example-robot-data", "version": importlib.metadata.version("example-robot-data"),
                            "path": "robots/panda_description/urdf/panda.urdf"}
    (tmp_path / "arm.urdf").write_text(two_link())
    assert resolve_urdf("arm.urdf", tmp_path / "robot.toml") == ((tmp_path / "arm.urdf").resolve(),
                                                                 {"package": None, "version": None, "path": "arm.urdf"})
    for value, words in (("missing.urdf", ["'robot.urdf'", "missing.urdf"]),
                         ({"package": "hicgen-no-such-package", "path": "a.urdf"}, ["'robot.urdf.package'", "not installed"]),
                         ({"package": "example-robot-data", "path": "robots/nope.urdf"}, ["'robot.urdf.path'", "nope.urdf"]),
                         ({"package": "example-robot-data", "path": "../x.urdf"}, ["'robot.urdf.path'"]),
                         ({"package": "example-robot-data", "file": "x"}, ["robot.urdf.file"]),
                         (3, ["'robot.urdf'"])):
        with pytest.raises(URDFImportError) as exc:
            resolve_urdf(value, tmp_path / "robot.toml")
        for word in [str(tmp_path / "robot.toml")] + words:
            assert word in str(exc.value), (word, str(exc.value))


# --------------------------------------------------------------------------- the shipped drafts

@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_shipped_config_imports_and_q_home_is_tool_down_inside_the_limits(robot):
    config = ROOT / "hicgen/robots" / robot / "robot.toml"
    data = tomllib.loads(config.read_text())
    urdf, source = resolve_urdf(data["robot"]["urdf"], config)
    assert source["package"] == "example-robot-data"
    out = import_urdf(urdf, *parse_import_tables(data, config), data["frames"]["sensor"])
    model = pin.buildModelFromXML(out.text)
    frames = data["frames"]
    assert out.root == frames["base"]
    for key in ("sensor", "end_effector"):
        assert model.existFrame(frames[key]), key
    q_home, tau_max = np.array(data["robot"]["q_home"]), np.array(data["robot"]["torque_limits"])
    assert len(q_home) == len(tau_max) == model.nv == len(out.joints)
    assert np.all(tau_max <= [out.limits[j][3] for j in out.joints])  # data sheet within the URDF's effort
    margin = 0.1  # rad
    assert np.all(q_home >= model.lowerPositionLimit + margin) and np.all(q_home <= model.upperPositionLimit - margin)
    d = model.createData()
    pin.framesForwardKinematics(model, d, q_home)
    E = d.oMf[model.getFrameId(frames["end_effector"])]
    b_R_ws = pin.rpy.rpyToMatrix(np.array(frames["ws"]["rpy"]))
    ws_p_E = b_R_ws.T @ (E.translation - np.array(frames["ws"]["position"]))
    ws_R_E = b_R_ws.T @ E.rotation
    assert np.linalg.norm(pin.log3(ws_R_E)) < 1e-3  # Euler ZYX (0, 0, 0): tool down, z_E up the tool
    assert np.linalg.norm(ws_p_E[:2]) < 1e-3 and 0.1 < ws_p_E[2] < 0.2  # above the table's origin
    mj = mujoco_model(out.text)
    assert mj.nv == model.nv


def test_a_locked_prismatic_joint_moves_along_its_axis_in_the_joint_frame(tmp_path):
    finger = ('<link name="finger"><inertial><origin xyz="0.01 0 0.02"/><mass value="0.2"/>'
              '<inertia ixx="1e-4" iyy="2e-4" izz="3e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>')
    slide = ('<joint name="slide" type="prismatic"><parent link="tip"/><child link="finger"/>'
             '<origin xyz="0.05 0 0" rpy="0.4 -0.7 1.1"/><axis xyz="1 2 0"/>'
             '<limit lower="-0.1" upper="0.1" effort="10" velocity="1"/></joint>')
    path = tmp_path / "slide.urdf"
    path.write_text(two_link("revolute", slide, finger, '<limit lower="-2" upper="2" effort="5" velocity="2"/>'))
    lock = {"slide": 0.07}
    out = import_urdf(path, ImportSpec(lock=lock), sensor_link="l1")
    assert_same_model(pin.buildModelFromXML(out.text), reduced_vendor(path, lock))


@pytest.mark.parametrize("pitch_gap", [0.0, 1e-14, 1e-12, 1e-9, 1e-6, 1e-3, 0.5])
def test_rpy_of_a_composed_rotation_is_exact_even_near_pitch_90_degrees(pitch_gap):
    """A fixed origin computed as a product of rotations, written as rpy, must give back the product."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(200):
        roll, yaw = rng.uniform(-math.pi, math.pi, 2)
        target = pin.rpy.rpyToMatrix(roll, rng.choice([-1.0, 1.0]) * (math.pi / 2 - pitch_gap), yaw)
        A = pin.rpy.rpyToMatrix(*rng.uniform(-3.0, 3.0, 3))
        R = A @ (A.T @ target)  # a rotation carrying the rounding of a product
        worst = max(worst, float(np.abs(pin.rpy.rpyToMatrix(*R_to_rpy(R)) - R).max()))
    assert worst <= 1e-14, worst  # the old atan2(R21, R22) roll gave 3e-4 at a gap of 1e-12

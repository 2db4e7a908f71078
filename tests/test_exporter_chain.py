"""Both primitive sources on a chain with everything the LWR4+ lacks: rotated joint placements (exact and
non-special rpy), a -y axis, an unaligned axis, a prismatic joint, a 7.6e-13 m offset (the UR5 kind) and
rotated frames. Each equals numeric Pinocchio to 1e-14; the offset is kept; only rotation entries within a
few ulps of 0 or +-1 are snapped (issue 9, "Constants snapped only where provably zero")."""

import subprocess

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from conftest import EXPORTER, rel_err
from hicgen.exporter import chain

OFFSET = 7.6e-13
HALF_PI = "1.5707963267948966"  # the double nearest pi/2: cos of it is 6.1e-17, a rounding artefact

URDF = f"""<?xml version="1.0"?>
<robot name="chain5">
  <link name="base"/>
  {{links}}
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0.05 {OFFSET} 0.2" rpy="{HALF_PI} 0 0"/><axis xyz="0 -1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="link2"/><child link="link3"/>
    <origin xyz="0.01 0.02 0.3" rpy="0.3 -0.2 0.1"/><axis xyz="0.6 0 0.8"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j4" type="prismatic"><parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0.1" rpy="0 {HALF_PI} 0"/><axis xyz="1 0 0"/><limit lower="-0.2" upper="0.2" effort="1" velocity="1"/></joint>
  <joint name="j5" type="revolute"><parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.05" rpy="3.141592653589793 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="link5"/><child link="tool"/>
    <origin xyz="3e-13 0 0.1" rpy="0 3.14159265358979 0.7"/></joint>
  <link name="tool"/>
</robot>
"""


def _link(name, i):
    m, c = 1.0 + 0.3 * i, (0.01 * i, -0.02, 0.05 + 0.01 * i)
    return (f'<link name="{name}"><inertial><origin xyz="{c[0]} {c[1]} {c[2]}" rpy="0.1 0.2 0.3"/>'
            f'<mass value="{m}"/><inertia ixx="{0.02 + 0.001 * i}" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" '
            f'izz="{0.015 + 0.002 * i}"/></inertial></link>')


FRAMES = ("link2", "link4", "tool")


def _vec(x):
    return np.array(x, dtype=float).ravel()


@pytest.fixture(scope="module")
def urdf(tmp_path_factory):
    path = tmp_path_factory.mktemp("chain5") / "chain5.urdf"
    path.write_text(URDF.replace("{links}", "\n  ".join(_link(f"link{i}", i) for i in range(1, 6))))
    return path


@pytest.fixture(scope="module")
def model(urdf):
    return pin.buildModelFromUrdf(str(urdf))


@pytest.fixture(scope="module", params=["chain", "pinocchio"])
def primitives(request, urdf, tmp_path_factory):
    """{name: Function} from the chain recursions, or from the exporter binary (export.cpp)."""
    if request.param == "chain":
        return {f.name()[len(chain.PREFIX):]: f for f in chain.chain_functions(urdf, FRAMES)}
    out = tmp_path_factory.mktemp("chain5_export")
    subprocess.run([str(EXPORTER), str(urdf), str(out), *FRAMES], check=True)
    return {p.stem: ca.Function.load(str(p)) for p in out.glob("*.casadi")}


def test_model_has_the_joint_kinds_under_test(model):
    kinds = [j.shortname() for j in model.joints[1:]]
    assert kinds == ["JointModelRZ", "JointModelRevoluteUnaligned", "JointModelRevoluteUnaligned", "JointModelPX",
                     "JointModelRZ"]


def test_primitives_equal_numeric_pinocchio(model, primitives):
    data = model.createData()
    rng = np.random.default_rng(5)
    n = model.nv
    for _ in range(30):
        q, v = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit), rng.normal(0, 1.5, n)
        M = pin.crba(model, data, q)
        assert rel_err(primitives["M"](q), np.triu(M) + np.triu(M, 1).T) < 1e-14
        g = pin.computeGeneralizedGravity(model, data, q)
        assert rel_err(_vec(primitives["g"](q)), g) < 1e-14
        assert rel_err(_vec(primitives["C_qdot"](q, v)), pin.rnea(model, data, q, v, np.zeros(n)) - g) < 1e-14
        pin.forwardKinematics(model, data, q, v, np.zeros(n))
        pin.updateFramePlacements(model, data)
        for name in FRAMES:
            fid = model.getFrameId(name)
            p, R = primitives[f"pose_{name}"](q)
            assert rel_err(_vec(p), data.oMf[fid].translation) < 1e-14, name
            assert rel_err(R, data.oMf[fid].rotation) < 1e-14, name
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            assert rel_err(primitives[f"J_{name}"](q), J) < 1e-14, name
            a = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
            assert rel_err(_vec(primitives[f"Jdot_qdot_{name}"](q, v)), a) < 1e-14, name


def test_sub_picometre_offset_is_kept(model, primitives):
    """j2's 7.6e-13 m is a length the URDF states: at q = 0 link2's origin has y = 7.6e-13 m exactly
    (the old exporter snapped every constant under 1e-12, this one to 0)."""
    p, _ = primitives["pose_link2"](np.zeros(model.nv))
    assert float(p[1]) == OFFSET
    p_tool, _ = primitives["pose_tool"](np.zeros(model.nv))
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nv))
    assert np.abs(_vec(p_tool) - data.oMf[model.getFrameId("tool")].translation).max() < 1e-16


def test_rotation_rounding_is_snapped(model, primitives):
    """rpy = 1.5707963267948966 about x: numeric Pinocchio's rotation of link2 has 2.2e-16 where the
    rotation by pi/2 has 0; the primitives have the exact 0 (and the exact 1s)."""
    q = np.zeros(model.nv)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    R_pin = data.oMf[model.getFrameId("link2")].rotation
    assert 0 < abs(R_pin[1, 1]) <= 4 * np.finfo(float).eps  # the artefact the snap removes
    _, R = primitives["pose_link2"](q)
    assert np.array_equal(np.array(R), [[1, 0, 0], [0, 0, -1], [0, 1, 0]])


def test_chain_rejects_a_tree(tmp_path):
    tree = URDF.replace('<parent link="link4"/><child link="link5"/>', '<parent link="link3"/><child link="link5"/>')
    path = tmp_path / "tree.urdf"
    path.write_text(tree.replace("{links}", "\n  ".join(_link(f"link{i}", i) for i in range(1, 6))))
    with pytest.raises(ValueError, match="tree.urdf: not a serial chain"):
        chain.chain_functions(path, FRAMES)


def test_the_vectorized_joint_sincos_is_exact_on_every_joint_kind(model, primitives):
    """hicgen/codegen/vtrig.py on this chain: the sin and cos of the flushed joint angles move to the vector
    prelude (elementary.lower(hoist=True)) where the graph takes them of flush_tiny(q_k) itself; whatever else
    (the prismatic joint, an angle the graph negates or scales) stays scalar; core(q, sincos) equals the whole
    lowered graph bit for bit."""
    from hicgen.symbolic import elementary as el

    n = model.nv
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    qf, vf = el.flush_tiny(q), el.flush_tiny(v)
    outs = [primitives["M"](qf), primitives["C_qdot"](qf, vf), *primitives["pose_tool"](qf), primitives["J_tool"](qf)]
    f = ca.Function("f", [q, v], outs)
    full = el.lower(f)
    core, hoisted = el.lower(f, hoist=True)
    revolute = [k for k, j in enumerate(model.joints[1:]) if j.shortname() != "JointModelPX"]
    assert hoisted and {k for _, k in hoisted} <= set(revolute) and all(i == 0 for i, _ in hoisted), hoisted
    sincos = ca.Function("sc", [x := ca.SX.sym("x")], list(el.sincos(el.flush_tiny(x))))
    rng = np.random.default_rng(7)
    for trial in range(100):
        qq, vv = rng.uniform(-3, 3, n), rng.normal(0, 1.5, n)
        if trial % 4 == 0:
            qq[rng.integers(n)] = [np.nan, 1e-310, 2e6, -0.0][trial // 4 % 4]
        s, c = zip(*[[float(t) for t in sincos(qq[k])] for _, k in hoisted])
        for a, b in zip(full(qq, vv), core(qq, vv, np.array(s), np.array(c))):
            assert np.array_equal(np.array(a), np.array(b), equal_nan=True), trial

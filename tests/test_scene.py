"""The written scene.xml is what a user opens in MuJoCo's viewer: it stands still, lit, at q_home."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from hicgen.config import load_robot_config
from hicgen.scene import EDGE_CAMERA, FLOOR_GEOM, HOME_KEY, SceneParams, build_spec, write_scene
from tests.conftest import CONFIG


@pytest.fixture(scope="module")
def scene_xml(tmp_path_factory):
    cfg = load_robot_config(CONFIG)
    return cfg, mujoco.MjModel.from_xml_path(str(write_scene(cfg, tmp_path_factory.mktemp("scene") / "scene.xml")))


def test_scene_file_stands_still_at_q_home_with_zero_control(scene_xml):
    """Robot-side gravity compensation is in the file: from the home keyframe, 2 s of mj_step with
    zero torque (what MuJoCo's viewer does) leave the arm where it was."""
    cfg, model = scene_xml
    assert cfg.gravity_compensated_by_robot
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HOME_KEY).id)
    n = len(cfg.q_home)
    np.testing.assert_array_equal(data.qpos[:n], cfg.q_home)
    for _ in range(2000):
        mujoco.mj_step(model, data)
    assert np.abs(data.qpos[:n] - cfg.q_home).max() < 1e-6
    assert np.abs(data.qvel).max() < 1e-6


def test_without_gravcomp_the_same_arm_falls(scene_xml):
    """The check above can fail: the same file with gravcomp removed sags within 0.5 s."""
    cfg, model = scene_xml
    model.body_gravcomp[:] = 0.0
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HOME_KEY).id)
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert np.abs(data.qpos[: len(cfg.q_home)] - cfg.q_home).max() > 1e-2


def test_scene_file_has_lights_floor_sky_and_cameras(scene_xml):
    cfg, model = scene_xml
    assert model.nlight >= 2 and np.any(model.light_castshadow)
    assert model.geom(FLOOR_GEOM).type == mujoco.mjtGeom.mjGEOM_PLANE
    assert model.geom_contype[model.geom(FLOOR_GEOM).id] == 0 and model.geom_conaffinity[model.geom(FLOOR_GEOM).id] == 0
    assert mujoco.mjtTexture.mjTEXTURE_SKYBOX in list(model.tex_type)
    assert model.camera(EDGE_CAMERA).id >= 0
    # the default free camera looks at the table: stat.center within 0.5 m of the ws origin
    assert np.linalg.norm(model.stat.center - np.array(cfg.frames.b_p_ws)) < 0.5


def test_scene_file_is_byte_reproducible_and_depends_on_the_true_plant(tmp_path):
    cfg = load_robot_config(CONFIG)
    a = write_scene(cfg, tmp_path / "a.xml").read_bytes()
    b = write_scene(cfg, tmp_path / "b.xml").read_bytes()
    c = write_scene(cfg, tmp_path / "c.xml", SceneParams(table_height_offset=0.01)).read_bytes()
    assert a == b and a != c
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.xml", "b.xml", "c.xml"]


def test_gravcomp_follows_the_config(tmp_path):
    cfg = load_robot_config(CONFIG)
    off = dataclasses.replace(cfg, gravity_compensated_by_robot=False)
    m_on = mujoco.MjModel.from_xml_path(str(write_scene(cfg, tmp_path / "on.xml")))
    m_off = mujoco.MjModel.from_xml_path(str(write_scene(off, tmp_path / "off.xml")))
    robot = [b for b in range(1, m_on.nbody) if m_on.body(b).name != "object"]
    assert np.all(m_on.body_gravcomp[robot] == 1.0) and np.all(m_off.body_gravcomp == 0.0)
    assert build_spec(cfg).compile().body_gravcomp.max() == 0.0  # build_spec's default: no gravcomp

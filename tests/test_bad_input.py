"""Bad input gives a non-zero exit and an error naming the file, field or frame; no half-written output."""

import shutil
import subprocess
import sys

import pytest

from conftest import CONFIG, EXPORTER, ROOT
from hicgen.config import ConfigError, load_robot_config
from hicgen.robot import Robot

URDF = CONFIG.parent / "lwr4plus.urdf"


def write_config(tmp_path, text_edit):
    shutil.copy(URDF, tmp_path / "lwr4plus.urdf")
    path = tmp_path / "robot.toml"
    path.write_text(text_edit(CONFIG.read_text()))
    return path


def run_cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "hicgen.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_exporter_rejects_unknown_frame(tmp_path):
    proc = subprocess.run([str(EXPORTER), str(URDF), str(tmp_path), "no_such_frame"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "frame 'no_such_frame' not found" in proc.stderr and str(URDF) in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_exporter_rejects_malformed_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text(URDF.read_text()[:2000])  # truncated XML
    out = tmp_path / "out"
    out.mkdir()
    proc = subprocess.run([str(EXPORTER), str(bad), str(out), "lwr_link_4"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert str(bad) in proc.stderr and "not a valid URDF" in proc.stderr
    assert list(out.iterdir()) == []


def test_cli_generate_names_the_config_field_of_a_missing_frame(tmp_path):
    cfg_path = write_config(tmp_path, lambda t: t.replace('sensor = "ft_sensor_tool"', 'sensor = "ft_sensr"'))
    out = tmp_path / "gen"
    proc = run_cli("generate", "--config", str(cfg_path), "--out", str(out))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "frames.sensor" in proc.stderr and "'ft_sensr' not found" in proc.stderr and str(cfg_path) in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


REPLACE = [
    ("gravity_compensated_by_robot = true", 'gravity_compensated_by_robot = "yes"', "robot.gravity_compensated_by_robot"),
    ('euler = "ZYX"', 'euler = "ZYZ"', "robot.euler"),
    ("position = [0.55, 0.0, 0.05]", "position = [0.55, 0.0]", "frames.ws.position"),
    ("176.0, 176.0", "-176.0, 176.0", "robot.torque_limits"),
    ('urdf = "lwr4plus.urdf"', 'urdf = "missing.urdf"', "robot.urdf"),
    ("[frames.ws]", "[frames.table]", "frames.ws"),
    ("velocity_cutoff_hz = 60.0", "velocity_cutoff_hz = 0.0", "controller.velocity_cutoff_hz"),
    ("velocity_cutoff_hz = 60.0", "velocity_cutoff_hz = 400.0", "controller.velocity_cutoff_hz"),  # > 0.3 rate
    ("dt = 0.001", "dt = -0.001", "controller.dt"),
    ("dt = 0.001", "dt = 1e-310", "controller.dt"),
    ("s_rate = 2.0", "s_rate = 2.0\ngain = 1.0", "unknown field(s) in [controller]: gain"),
    ("q_home = [", "q_hom = [", "unknown field(s) in [robot]: q_hom"),
    ("[null_space]", "[null_space]\nweight = 2", "unknown field(s) in [null_space]: weight"),
    ("[frames.ws]", "[frames.ws]\nyaw = 1.0", "unknown field(s) in [frames.ws]: yaw"),
    ("null_k_att = 3.0", "null_k_att = -3.0", "controller.null_k_att"),
    ("null_k_d = 10.0", "null_k_d = 10.0\nnull_K = 2.0", "controller.null_K"),  # the posture task's gain
    ("tau_rate_max = 1000.0", "tau_rate_max = 1e-300", "controller.tau_rate_max"),
    ("safe_damping = 20.0", "safe_damping = 0.0", "controller.safe_damping"),
    ("K = [1200.0, 1200.0, 1200.0, 1200.0, 1200.0, 1200.0]", "K = [1200.0, 1200.0]", "controller.K"),
    ("ft_range = [290.0, 290.0, 580.0, 10.0, 10.0, 10.0]", "ft_range = [290.0, 1e300, 580.0, 10.0, 10.0, 10.0]",
     "controller.ft_range"),
    ('name = "lwr4plus"', 'name = "lwr-4"', "robot.name"),
    ('name = "lwr4plus"', 'name = "int"', "robot.name"),
    ("[null_space]", "[nullspace]", "unknown field(s) in the top level: nullspace"),
    ("F_des = 5.0", "F_des = 5.0\nF_dess = 4.0", "unknown field(s) in [task.contact]: F_dess"),
    ("touch_speed = 0.006", 'touch_speed = "slow"', "task.contact.touch_speed"),
    ("[task.drag]", "[task.dragg]", "unknown field(s) in [task]: dragg"),
    ("object_size = [0.15, 0.10, 0.003]", "object_size = [0.15, 0.10]", "task.geometry.object_size"),
    ("overhang = 0.05", "overhang = 0.05\npath = \"line\"", "unknown field(s) in [task.drag]: path"),
]


@pytest.mark.parametrize("old, new, field", REPLACE, ids=[r[2] for r in REPLACE])
def test_config_errors_name_file_and_field(tmp_path, old, new, field):
    """Each malformed field is reported with the file's path and the field's dotted name."""
    text = CONFIG.read_text()
    assert old in text, old
    path = write_config(tmp_path, lambda t: t.replace(old, new, 1))
    with pytest.raises(ConfigError) as info:
        Robot.load(path)
    assert str(path) in str(info.value) and field in str(info.value), str(info.value)


def test_not_valid_toml_names_the_file(tmp_path):
    path = write_config(tmp_path, lambda t: t + "\n[broken")
    with pytest.raises(ConfigError, match="not valid TOML") as info:
        load_robot_config(path)
    assert str(path) in str(info.value)


def drop_last_joint(text):
    return text.replace("38.0, 38.0]", "38.0]")


def test_a_length_error_blames_the_wrong_field(tmp_path):
    """A missing torque limit is blamed on robot.torque_limits, with the joint count and names."""
    path = write_config(tmp_path, drop_last_joint)
    with pytest.raises(ConfigError, match=r"robot\.torque_limits' must have 7 numbers \(one per joint: a1, .*a6\), got 6"):
        Robot.load(path)
    path = write_config(tmp_path, lambda t: t.replace("approach_K_p = 700.0", "approach_K_p = [700.0, 700.0]"))
    with pytest.raises(ConfigError, match=r"controller\.approach_K_p' must have 7 numbers"):
        Robot.load(path)


def test_a_joint_where_a_link_is_needed_is_an_error(tmp_path):
    path = write_config(tmp_path, lambda t: t.replace('position_frame = "lwr_link_4"', 'position_frame = "a3"'))
    with pytest.raises(ConfigError, match=r"null_space\.position_frame': 'a3' is a joint"):
        Robot.load(path)


def test_base_frame_must_be_the_urdf_root(tmp_path):
    path = write_config(tmp_path, lambda t: t.replace('base = "lwr_base"', 'base = "lwr_link_1"'))
    with pytest.raises(ConfigError, match=r"frames\.base.*root link"):
        Robot.load(path)


def test_cli_errors_are_one_line_for_every_command(tmp_path):
    path = write_config(tmp_path, lambda t: t.replace("q_home = [", "q_hom = ["))
    for cmd in ("generate", "export", "demo", "scenarios", "inspect"):
        proc = run_cli(cmd, "--config", str(path), cwd=tmp_path)
        assert proc.returncode == 2, (cmd, proc.stderr)
        assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert "q_hom" in proc.stderr and str(path) in proc.stderr


def test_default_paths_are_relative_to_the_repository(tmp_path, monkeypatch):
    """From another directory, `hicgen demo --config ...` loads the repository's generated/<robot>."""
    import argparse

    from hicgen import cli

    monkeypatch.chdir(tmp_path)
    ctrl = cli._controller(argparse.Namespace(config=str(CONFIG), generated=None))
    assert ctrl.gen_dir == ROOT / "generated/lwr4plus"


@pytest.mark.parametrize("limit", ['lower="-2e6"', 'lower="-1.5e5"'])
def test_a_revolute_joint_limit_outside_the_exact_range_of_the_generated_sin_cos_is_an_error(tmp_path, limit):
    """The generated sin/cos reduce exactly below 1e6 rad (hicgen/symbolic/elementary.py): a revolute joint
    whose limits reach beyond 1e5 rad would let the runtime accept angles the law mis-reads."""
    path = write_config(tmp_path, lambda t: t)
    urdf = tmp_path / "lwr4plus.urdf"
    text = urdf.read_text()
    first = text.index("<limit")
    lo = text.index("lower=", first)
    end = text.index('"', text.index('"', lo) + 1) + 1
    urdf.write_text(text[:lo] + limit + text[end:])
    with pytest.raises(ConfigError, match=r"lwr4plus\.urdf: revolute joint 'a1' has limits .* within \+-100000 rad"):
        Robot.load(path)
    urdf.write_text(text[:lo] + 'lower="-1e5"' + text[end:])
    assert Robot.load(path).q_lower[0] == -1e5  # the bound itself is accepted

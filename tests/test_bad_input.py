"""Bad input gives a non-zero exit and an error naming the file, field or frame; no half-written output."""

import shutil
import subprocess
import sys

import pytest

from conftest import CONFIG, EXPORTER, ROOT
from hicgen.config import ConfigError, load_robot_config
from hicgen.model import load_model

URDF = CONFIG.parent / "lwr4plus.urdf"


def write_config(tmp_path, text_edit):
    shutil.copy(URDF, tmp_path / "lwr4plus.urdf")
    path = tmp_path / "robot.toml"
    path.write_text(text_edit(CONFIG.read_text()))
    return path


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "hicgen.cli", *args], capture_output=True, text=True, cwd=ROOT)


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


def test_cli_export_names_the_config_field_of_a_missing_frame(tmp_path):
    cfg_path = write_config(tmp_path, lambda t: t.replace('sensor = "ft_sensor_tool"', 'sensor = "ft_sensr"'))
    out = tmp_path / "prims"
    proc = run_cli("export", "--config", str(cfg_path), "--out", str(out), "--exporter", str(EXPORTER))
    assert proc.returncode == 2
    assert "frames.sensor" in proc.stderr and "'ft_sensr' not found" in proc.stderr and str(cfg_path) in proc.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda t: t.replace("gravity_compensated_by_robot = true", 'gravity_compensated_by_robot = "yes"'),
         "robot.gravity_compensated_by_robot"),
        (lambda t: t.replace('euler = "ZYX"', 'euler = "ZYZ"'), "robot.euler"),
        (lambda t: t.replace("position = [0.55, 0.0, 0.05]", "position = [0.55, 0.0]"), "frames.ws.position"),
        (lambda t: t.replace("176.0, 176.0", "-176.0, 176.0"), "robot.torque_limits"),
        (lambda t: t.replace('urdf = "lwr4plus.urdf"', 'urdf = "missing.urdf"'), "robot.urdf"),
        (lambda t: t.replace("[frames.ws]", "[frames.table]"), "frames.ws"),
        (lambda t: t + "\n[broken", "not valid TOML"),
        (lambda t: t.replace("approach_K_d = [30.0,", "approach_K_d = [30.0, 30.0,"), "controller.approach_K_d"),
        (lambda t: t.replace("velocity_alpha = 0.2", "velocity_alpha = 0.0"), "controller.velocity_alpha"),
        (lambda t: t.replace("dt = 0.001", "dt = -0.001"), "controller.dt"),
        (lambda t: t.replace("s_rate = 2.0", "s_rate = 2.0\ngain = 1.0"), "unknown field(s) in [controller]: gain"),
    ],
)
def test_config_errors_name_file_and_field(tmp_path, edit, field):
    """Each malformed field is reported with the file's path and the field's dotted name."""
    path = write_config(tmp_path, edit)
    with pytest.raises(ConfigError) as info:
        load_robot_config(path)
    assert str(path) in str(info.value) and field in str(info.value)


def drop_last_joint(text):
    """A config self-consistent for 6 joints (torque limits and approach gains), for a 7-joint URDF."""
    text = text.replace("38.0, 38.0]", "38.0]")
    text = text.replace("-0.74, 0.0]", "-0.74]")  # q_home
    return text.replace("700.0, 700.0]", "700.0]").replace("30.0, 30.0]", "30.0]")


def test_torque_limit_count_must_match_the_model(tmp_path):
    path = write_config(tmp_path, drop_last_joint)
    with pytest.raises(ConfigError, match=r"robot\.torque_limits.*6 entries.*7 joints"):
        load_model(load_robot_config(path))


def test_base_frame_must_be_the_urdf_root(tmp_path):
    path = write_config(tmp_path, lambda t: t.replace('base = "lwr_base"', 'base = "lwr_link_1"'))
    with pytest.raises(ConfigError, match=r"frames\.base.*root link"):
        load_model(load_robot_config(path))

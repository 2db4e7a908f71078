"""What runs is what was verified: every artifact is keyed by its inputs, and drift is an error.

Regression tests of issue 8's silent wrong results: two generated folders of one robot name, an
out-of-tree URDF edited after generation, a gain edited in robot.toml, a hand-edited generated file, a
stale library. Each fails on 4ba75ee (see the closing note) and passes now."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import CONFIG, EXPORTER, GEN, ROOT, null_inputs, rel_err
from hicgen import load_controller
from hicgen.artifacts import ensure_primitives, primitives_key
from hicgen.codegen.generate import generate
from hicgen.controller import ProvenanceError
from hicgen.reference import ReferenceLaw
from hicgen.robot import Robot

URDF = CONFIG.parent / "lwr4plus.urdf"


def copy_config(dst, edit=lambda t: t, urdf_edit=lambda t: t):
    dst.mkdir(parents=True, exist_ok=True)
    (dst / "lwr4plus.urdf").write_text(urdf_edit(URDF.read_text()))
    (dst / "robot.toml").write_text(edit(CONFIG.read_text()))
    return dst / "robot.toml"


def gen(config, out):
    robot = Robot.load(config)
    prims, key = ensure_primitives(robot, EXPORTER)
    generate(robot, prims, out, key)
    return robot


def law_kw(robot, rng):
    q = rng.uniform(robot.q_lower + 0.2, robot.q_upper - 0.2)
    return dict(q=q, qd=rng.normal(0, 0.5, robot.n), w_S=rng.normal(0, 5, 6), x_des=rng.normal(0, 0.2, 6),
                xd_des=np.zeros(6), xdd_des=np.zeros(6), F_des=np.r_[0, 0, -5.0], s=np.r_[0, 0, 1.0],
                K=np.full(6, 400.0), D=np.full(6, 40.0), c=np.ones(3), K_f=np.full(3, 0.1), B_f=np.full(3, 40.0),
                **null_inputs(robot.cfg.null_space.task, robot.n, rng), pivot_bound=1e-12, mu_fallback=1e-3,
                cos_min=0.05)


def test_two_folders_of_one_robot_name_each_run_their_own_law(tmp_path):
    """Same robot.name, tables 5 cm apart, loaded in one process: each library is its own."""
    a = gen(copy_config(tmp_path / "a"), tmp_path / "gen_a")
    b = gen(copy_config(tmp_path / "b", lambda t: t.replace("position = [0.55, 0.0, 0.05]",
                                                            "position = [0.60, 0.0, 0.05]")), tmp_path / "gen_b")
    ctrl_a, ctrl_b = load_controller(tmp_path / "gen_a"), load_controller(tmp_path / "gen_b")
    assert ctrl_a.prefix == ctrl_b.prefix == "lwr4plus"
    assert ctrl_a.provenance["library"] != ctrl_b.provenance["library"]
    q = np.array(a.q_home)
    x_a, x_b = (c.law.forward_kinematics(q=q)["x"] for c in (ctrl_a, ctrl_b))
    assert x_a[0] - x_b[0] == pytest.approx(0.05, abs=1e-12)
    rng = np.random.default_rng(0)
    for robot, ctrl in ((a, ctrl_a), (b, ctrl_b)):
        ref = ReferenceLaw(robot)
        for _ in range(20):
            kw = law_kw(robot, rng)
            assert rel_err(ctrl.law.hic_tau(**kw)["tau"], ref.hic_tau(**kw)["tau"]) < 1e-9
        # the runtime of each library too (its own table in its own x)
        rt = ctrl.runtime()
        rt.step_hic(q, np.ones(6), np.zeros(6))
        assert np.allclose(rt.diagnostics().x, ctrl.law.forward_kinematics(q=q)["x"])


def test_an_edited_out_of_tree_urdf_is_exported_again(tmp_path):
    """`make generate CONFIG=<elsewhere>` after the URDF named there changed: new primitives (content
    key), never the old ones; the approach law equals the new model's reference."""
    config = copy_config(tmp_path / "cfg")
    out = tmp_path / "gen"
    env_make = ["make", "-s", "generate", f"CONFIG={config}", f"GEN={out}"]
    subprocess.run(env_make, cwd=ROOT, check=True, capture_output=True)
    heavier = lambda t: t.replace('<mass value="2.30344"/>', '<mass value="3.1"/>', 1)  # noqa: E731
    (tmp_path / "cfg" / "lwr4plus.urdf").write_text(heavier(URDF.read_text()))
    subprocess.run(env_make, cwd=ROOT, check=True, capture_output=True)
    robot = Robot.load(config)
    ctrl = load_controller(out)
    ref = ReferenceLaw(robot)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        kw = dict(q=q, qd=rng.normal(0, 1, 7), q_d=q + 0.1, qd_d=np.zeros(7), qdd_d=np.ones(7), K_p=np.full(7, 100.0),
                  K_d=np.full(7, 10.0))
        assert rel_err(ctrl.law.approach_tau(**kw)["tau"], ref.approach_tau(**kw)) < 1e-10


def test_primitives_are_keyed_by_content_not_by_name(tmp_path):
    base = Robot.load(CONFIG)
    moved = Robot.load(copy_config(tmp_path / "m", urdf_edit=lambda t: t.replace(
        '<origin xyz="0 0 0.2085" rpy="0 0 0"/>', '<origin xyz="0 0 0.2086" rpy="0 0 0"/>', 1)))
    gains = Robot.load(copy_config(tmp_path / "g", lambda t: t.replace("K_f = [0.07, 0.07, 0.07]", "K_f = [0.05, 0.05, 0.05]")))
    assert base.cfg.name == moved.cfg.name
    assert primitives_key(moved) != primitives_key(base)
    assert primitives_key(gains) == primitives_key(base)  # a runtime gain does not touch the model


def test_a_gain_edited_in_robot_toml_is_used_without_regenerating(tmp_path):
    """Runtime parameters come from the config when a run starts: the committed folder (generated
    with K_f = 0.07) is checked against the edited config and accepted; its runtime gets the new gain."""
    config = copy_config(tmp_path / "cfg", lambda t: t.replace("K_f = [0.07, 0.07, 0.07]", "K_f = [0.05, 0.06, 0.04]"))
    gen_dir = tmp_path / "gen"
    shutil.copytree(GEN, gen_dir)
    ctrl = load_controller(gen_dir, config=config)
    rt = ctrl.runtime(ctrl.config_params())
    assert np.allclose(rt.params["K_f"], [0.05, 0.06, 0.04])
    assert np.allclose(ctrl.default_params()["K_f"], 0.07)


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace("position = [0.55, 0.0, 0.05]", "position = [0.55, 0.0, 0.056]"), "frames.ws.position"),
    (lambda t: t.replace("gravity_compensated_by_robot = true", "gravity_compensated_by_robot = false"),
     "gravity_compensated_by_robot"),
    (lambda t: t.replace('attitude_frame = "lwr_link_5"', 'attitude_frame = "lwr_link_6"'), "null_space.attitude_frame"),
])
def test_a_compile_time_edit_is_refused_with_the_field_and_the_fix(tmp_path, edit, words):
    config = copy_config(tmp_path / "cfg", edit)
    with pytest.raises(ProvenanceError) as info:
        load_controller(GEN, config=config)
    assert words in str(info.value) and "make generate" in str(info.value)


def test_an_edited_urdf_is_refused(tmp_path):
    config = copy_config(tmp_path / "cfg", urdf_edit=lambda t: t.replace('<mass value="2.30344"/>', '<mass value="3.1"/>', 1))
    with pytest.raises(ProvenanceError, match="URDF changed"):
        load_controller(GEN, config=config)


def test_a_hand_edited_generated_file_is_refused(tmp_path):
    gen_dir = tmp_path / "gen"
    shutil.copytree(GEN, gen_dir)
    src = gen_dir / "lwr4plus.c"
    text = src.read_text()
    assert "p->s_rate = 2.0;" in text
    src.write_text(text.replace("p->s_rate = 2.0;", "p->s_rate = 4.0;", 1))
    with pytest.raises(ProvenanceError, match="lwr4plus.c: differs from what was generated"):
        load_controller(gen_dir)


def test_a_library_whose_build_id_differs_is_refused(tmp_path, monkeypatch):
    """The manifest's build id against the one compiled into the library it loads."""
    gen_dir = tmp_path / "gen"
    shutil.copytree(GEN, gen_dir)
    m = json.loads((gen_dir / "manifest.json").read_text())
    m["build_id"] = "0" * 32
    (gen_dir / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(ProvenanceError, match="build id"):
        load_controller(gen_dir)


def test_generation_is_byte_reproducible_and_checks_pass_on_the_committed_folders():
    proc = subprocess.run(["make", "-s", "check-generated"], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_cli_demo_refuses_a_stale_folder_in_one_line(tmp_path):
    config = copy_config(tmp_path / "cfg", lambda t: t.replace("rpy = [0.0, 0.0, 0.0]", "rpy = [0.0, 0.0, 0.1]", 1))
    proc = subprocess.run([sys.executable, "-m", "hicgen.cli", "demo", "--config", str(config), "--seeds", "1",
                           "--generated", str(GEN)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "frames.ws.rpy" in proc.stderr and "make generate" in proc.stderr

"""The examples for C and C++ users (issue 12): examples/c runs the whole task as a plain-C closed loop
on MuJoCo's C API and the generated runtime (calibration in C, approach, guarded touch, press, drag,
unload, lift) and its printed result passes the task's gates, with the payload it calibrated checked
against the twin from Python; a run made to fail exits 1. examples/cpp (ros2_control/FRI-shaped
lifecycle against a stub robot) builds with -Wall -Wextra -Wpedantic -Werror, runs its lifecycle with
the fault path, and refuses a bad parameter file naming the parameter."""

import re
import subprocess
import sys

import mujoco
import pytest

from conftest import ROOT

ROBOT = "lwr4plus"
SCENE = ROOT / "generated" / ROBOT / "scene.xml"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("examples")
    subprocess.run(["make", "--no-print-directory", "lib", f"ROBOT={ROBOT}"], cwd=ROOT, check=True, capture_output=True)
    for sub, var in (("c", f"OUT={out / 'c'}"), ("cpp", f"OUT={out / 'cpp'}")):
        r = subprocess.run(["make", "--no-print-directory", "-C", str(ROOT / "examples" / sub), var,
                            f"ROBOT={ROBOT}", f"PYTHON={sys.executable}"], capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
    return dict(c=out / "c" / "hicgen_task", cpp=out / "cpp" / "fri_example")


def _gates(stdout: str) -> dict:
    rows = re.findall(r"^  (\w+)\s+(\S+) (<=|>=|>) (\S+)\s+(PASS|FAIL)$", stdout, re.M)
    return {name: (float(v), rel, float(lim), res == "PASS") for name, v, rel, lim, res in rows}


def test_plain_c_loop_runs_the_task_and_passes_its_gates(built):
    r = subprocess.run([str(built["c"]), "--scene", str(SCENE), "--seed", "0"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    out = r.stdout
    assert out.rstrip().endswith("RESULT PASS")
    gates = _gates(out)
    for name in ("calibration_mass_error_pct", "approach_position_error_mm", "touch_detected", "force_error_median_pct",
                 "force_error_max_pct", "force_min_N", "drag_compliance_deviation_mm", "attitude_error_rad",
                 "overhang_m", "faults"):
        assert name in gates, name
    for name, (value, rel, limit, passed) in gates.items():  # the printed verdict follows the printed numbers
        assert passed == {"<=": value <= limit, ">=": value >= limit, ">": value > limit}[rel], name
        assert passed, (name, value, rel, limit)
    assert gates["overhang_m"][0] >= 0.05 and gates["force_error_median_pct"][0] <= 2.0
    # the calibrated mass against the twin's payload, read here from MuJoCo (not from the program)
    m = mujoco.MjModel.from_xml_path(str(SCENE))
    mass_true = float(m.body_subtreemass[m.site("ft_site").bodyid[0]])
    mass, mass_printed = map(float, re.search(r"mass (\S+) kg \(true (\S+)\)", out).groups())
    assert abs(mass_printed - mass_true) < 1e-4 and abs(mass - mass_true) <= 0.01 * mass_true
    # the phases ran in the order of the task
    order = re.search(r"^phases: (.*)$", out, re.M)[1]
    names = [p.split(" ")[0] for p in order.split(", ")]
    assert names == ["calibration", "approach", "hic", "descend", "touch", "press", "press", "drag", "unload", "lift"]
    # step-time percentiles of the controller step alone and the real-time factor are printed, ordered
    for step in ("step_hic", "step_approach"):
        p = re.search(step + r"\s+alone \((\d+) steps\): p50 (\S+) us, p99 (\S+) us, p99.9 (\S+) us, max (\S+) us", out)
        assert p, step
        n, *q = p.groups()
        assert int(n) > 1000 and 0 < float(q[0]) <= float(q[1]) <= float(q[2]) <= float(q[3])
    rtf = re.search(r"simulated seconds per wall second: (\S+)", out)
    assert rtf and float(rtf[1]) > 0


def test_plain_c_loop_exits_1_when_the_task_fails(built):
    """Sensor noise x100 (5 N std): the calibration and the force regulation miss their gates."""
    r = subprocess.run([str(built["c"]), "--scene", str(SCENE), "--noise", "100"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "RESULT FAIL" in r.stdout
    assert not all(g[3] for g in _gates(r.stdout).values())


def test_plain_c_loop_names_a_missing_scene(built, tmp_path):
    r = subprocess.run([str(built["c"]), "--scene", str(tmp_path / "nope.xml")], capture_output=True, text=True)
    assert r.returncode == 2 and "nope.xml" in r.stderr


def test_cpp_example_runs_its_lifecycle_and_the_fault_path(built):
    r = subprocess.run([str(built["cpp"]), str(ROOT / "examples/cpp/params.txt")], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    expected = [r"on_configure\(.*params.txt\): SUCCESS", r"on_activate: SUCCESS", r"fault: Q_INVALID -> reaction BRAKE",
                r"write: ERROR at HIC cycle 500: braked to rest after Q_INVALID",
                r"on_deactivate: SUCCESS \(the robot holds itself: yes\)", r"on_activate: SUCCESS",
                r"on_deactivate: SUCCESS", r"\d+ commands sent, 1 fault\(s\) reported"]
    i = 0
    for line in lines:  # in this order (warnings may come between)
        if i < len(expected) and re.match(expected[i], line):
            i += 1
    assert i == len(expected), r.stdout


@pytest.mark.parametrize("text, message", [
    ("K_f = 50 0.07 0.07\n", "bad.txt: K_f[0] = 50 is outside [0, 10]"),
    ("# gains\nK_ff = 1\n", "bad.txt:2: unknown parameter 'K_ff'"),
    ("K = 1 2\n", "bad.txt:1: 'K' takes 6 values (or 1 for all), got 2"),
    ("dt = fast\n", "bad.txt:1: 'fast' is not a number (dt)"),
])
def test_cpp_example_refuses_a_bad_params_file(built, tmp_path, text, message):
    (tmp_path / "bad.txt").write_text(text)
    r = subprocess.run([str(built["cpp"]), str(tmp_path / "bad.txt")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "FAILURE" in r.stdout and message in r.stdout, r.stdout

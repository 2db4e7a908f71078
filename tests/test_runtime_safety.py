"""Each guard of the generated runtime trips when provoked, and the torque stays finite and bounded."""

import ctypes as ct
import subprocess

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.codegen.build import WARNINGS, sources

GEN = ROOT / "generated/lwr4plus"
Q_TASK = np.array([0.0, -0.717, 0.0, 1.597, 0.0, -0.827, 0.0])  # E 5 cm above the table, tool down
# A pose whose tool is almost horizontal: cos(theta) of ws_R_E = 0.004 (found by sampling the joint box).
Q_EULER = np.array([-0.84595949, 1.02416889, -2.13978197, -1.94482059, -0.824477, 1.90361642, -1.82976173])


@pytest.fixture(scope="module")
def ctrl():
    return load_controller(GEN)


def bits(ctrl, status):
    return set(ctrl.decode_status(status))


def settle(rt, q, steps=3, **ref):
    """A few steps at rest so the velocity estimate and the rate limiter settle."""
    out = None
    for _ in range(steps):
        out = rt.step_hic(q, np.zeros(6), **ref)
    return out


def x_of(ctrl, q):
    return ctrl.law.forward_kinematics(q=q)["x"]


def test_nominal_step_reports_no_fault(ctrl):
    rt = ctrl.runtime()
    assert rt.status == 0
    tau, st = settle(rt, Q_TASK, steps=300, x_des=x_of(ctrl, Q_TASK))  # rate limiter ramps up from 0
    assert st == 0 and np.all(np.isfinite(tau))


@pytest.mark.parametrize("where", ["q", "w_meas", "ref"])
def test_non_finite_input_is_a_latched_fault_with_finite_torque(ctrl, where):
    rt = ctrl.runtime()
    x = x_of(ctrl, Q_TASK)
    settle(rt, Q_TASK, x_des=x)
    q, w, xd = Q_TASK.copy(), np.zeros(6), x.copy()
    {"q": q, "w_meas": w, "ref": xd}[where][1] = np.nan if where != "w_meas" else np.inf
    tau, st = rt.step_hic(q, w, x_des=xd)
    assert {"NONFINITE_INPUT", "FAULT_LATCHED"} <= bits(ctrl, st)
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= ctrl.default_params()["tau_max"])
    tau, st = rt.step_hic(Q_TASK, np.zeros(6), x_des=x)          # good input again: still braking
    assert "FAULT_LATCHED" in bits(ctrl, st) and "NONFINITE_INPUT" not in bits(ctrl, st)
    rt.clear_faults()
    tau, st = rt.step_hic(Q_TASK, np.zeros(6), x_des=x)
    assert "FAULT_LATCHED" not in bits(ctrl, st)


def test_braking_torque_opposes_motion(ctrl):
    """After a fault the runtime brakes: tau = C qd - B k qd (gravity left to the robot), so qd^T (tau - C qd) < 0."""
    rt = ctrl.runtime({"tau_rate_max": [0.0]})
    x = x_of(ctrl, Q_TASK)
    qd = np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.3, 0.2])
    dt = rt.params["dt"][0]
    for k in range(50):
        rt.step_hic(Q_TASK + k * dt * qd, np.zeros(6), x_des=x)
    q = Q_TASK + 50 * dt * qd
    tau, st = rt.step_hic(q, np.zeros(6), x_des=x * np.nan)
    qd_est = rt.diagnostics()["qd"]
    approach = ctrl.law.approach_tau(q=q, qd=qd_est, q_d=q, qd_d=np.zeros(7), qdd_d=np.zeros(7), K_p=np.zeros(7),
                                     K_d=np.zeros(7))["tau"]
    assert "NONFINITE_INPUT" in bits(ctrl, st)
    assert qd_est @ (tau - approach) < 0


def test_euler_singularity_is_a_fault(ctrl):
    cos_theta = ctrl.law.hic_tau(q=Q_EULER, qd=np.zeros(7), w_S=np.zeros(6), x_des=np.zeros(6), xd_des=np.zeros(6),
                                 xdd_des=np.zeros(6), F_des=np.zeros(3), s=np.zeros(3), K=np.ones(6), D=np.ones(6),
                                 c=np.ones(3), K_f=np.ones(3), B_f=np.ones(3), null_gains=np.ones(5), mu=0.0,
                                 cos_min=0.05)["cos_theta"]
    assert cos_theta < 0.05
    rt = ctrl.runtime()
    tau, st = rt.step_hic(Q_EULER, np.zeros(6), x_des=np.zeros(6))
    assert "EULER_SINGULAR" in bits(ctrl, st) and np.all(np.isfinite(tau))


def test_singular_arm_uses_the_damped_fallback_not_nan(ctrl):
    q_straight = np.zeros(7)  # arm stretched up: J_S loses rank, the exact law divides by a zero pivot
    exact = ctrl.law.hic_tau(q=q_straight, qd=np.zeros(7), w_S=np.zeros(6), x_des=np.zeros(6), xd_des=np.zeros(6),
                             xdd_des=np.zeros(6), F_des=np.zeros(3), s=np.zeros(3), K=np.ones(6), D=np.ones(6),
                             c=np.ones(3), K_f=np.ones(3), B_f=np.ones(3), null_gains=np.ones(5), mu=0.0, cos_min=0.05)
    assert exact["pivot_min"] < 1e-6
    rt = ctrl.runtime()
    x = x_of(ctrl, q_straight) + np.r_[0.01, 0.0, 0.0, 0.0, 0.0, 0.0]
    tau, st = rt.step_hic(q_straight, np.zeros(6), x_des=x)
    b = bits(ctrl, st)
    assert "DAMPED_FALLBACK" in b and not (b & {"NONFINITE_OUTPUT", "FAULT_LATCHED"})
    assert np.all(np.isfinite(tau)) and np.any(tau != 0.0)


def test_torque_saturates_at_the_joint_limits(ctrl):
    rt = ctrl.runtime({"tau_rate_max": [0.0], "K": np.full(6, 1e7)})
    x = x_of(ctrl, Q_TASK) + np.r_[0.2, -0.2, 0.1, 0.3, 0.2, -0.3]
    tau, st = rt.step_hic(Q_TASK, np.zeros(6), x_des=x)
    tau_max = rt.params["tau_max"]
    assert "TORQUE_SATURATED" in bits(ctrl, st)
    assert np.all(np.abs(tau) <= tau_max) and np.any(np.isclose(np.abs(tau), tau_max))


def test_torque_rate_is_limited(ctrl):
    rt = ctrl.runtime({"tau_rate_max": [1000.0]})
    x = x_of(ctrl, Q_TASK) + np.r_[0.05, 0.0, 0.0, 0.0, 0.0, 0.0]
    tau, st = rt.step_hic(Q_TASK, np.zeros(6), x_des=x)        # from tau_prev = 0
    assert "TORQUE_RATE_LIMITED" in bits(ctrl, st)
    assert np.max(np.abs(tau)) <= 1000.0 * rt.params["dt"][0] + 1e-12


@pytest.mark.parametrize("name, value", [("dt", 0.0), ("velocity_alpha", 1.5), ("K", np.nan), ("tau_max", -1.0)])
def test_bad_params_are_refused_at_init(ctrl, name, value):
    p = ctrl.default_params()
    p[name] = np.full_like(p[name], value)
    rt = ctrl.runtime(p)
    assert "BAD_PARAMS" in bits(ctrl, rt.status)
    tau, st = rt.step_hic(Q_TASK, np.zeros(6), x_des=np.zeros(6))
    assert st != 0 and np.all(tau == 0.0)


def test_approach_without_trajectory_is_a_fault(ctrl):
    rt = ctrl.runtime()
    tau, st = rt.step_approach(Q_TASK)
    assert "NO_TRAJECTORY" in bits(ctrl, st) and np.all(np.isfinite(tau))


def test_selection_switch_is_ramped_so_torque_does_not_jump(ctrl):
    """Switching z from position to force control: the torque changes by O(s_rate dt) per step, not at once."""
    rt = ctrl.runtime({"tau_rate_max": [0.0]})
    x = x_of(ctrl, Q_TASK)
    ref = dict(x_des=x + np.r_[0, 0, 0.02, 0, 0, 0], F_des=np.r_[0.0, 0.0, -20.0])
    tau0, _ = settle(rt, Q_TASK, steps=5, **ref)
    tau1, _ = rt.step_hic(Q_TASK, np.zeros(6), s=[0, 0, 1], **ref)
    s = rt.diagnostics()["s"]
    assert np.isclose(s[2], rt.params["s_rate"][0] * rt.params["dt"][0])
    instant = ctrl.law.hic_tau(q=Q_TASK, qd=np.zeros(7), w_S=np.zeros(6), xd_des=np.zeros(6), xdd_des=np.zeros(6),
                               s=np.r_[0, 0, 1.0], K=rt.params["K"], D=rt.params["D"], c=rt.params["c"],
                               K_f=rt.params["K_f"], B_f=rt.params["B_f"], null_gains=rt.params["null_gains"], mu=0.0,
                               cos_min=rt.params["cos_min"], **ref)["tau"]
    assert np.linalg.norm(tau1 - tau0) < 0.01 * np.linalg.norm(instant - tau0)


def test_quintic_time_scaling(ctrl):
    f = ctrl.lib[f"{ctrl.prefix}_quintic"]
    f.restype = None
    s, sd, sdd = ct.c_double(), ct.c_double(), ct.c_double()
    for t, expect in [(0.0, (0, 0, 0)), (1.0, (0.5, 1.875 / 2, 0)), (2.0, (1, 0, 0)), (3.0, (1, 0, 0))]:
        f(ct.c_double(t), ct.c_double(2.0), ct.byref(s), ct.byref(sd), ct.byref(sdd))
        assert np.allclose([s.value, sd.value, sdd.value], expect, atol=1e-15)


def test_generated_c_is_warning_free_c99_without_heap(tmp_path):
    for src in sources(GEN):
        subprocess.run(["gcc", *WARNINGS, "-pedantic", "-O2", "-c", str(src), "-o", str(tmp_path / "x.o")], check=True)
        text = src.read_text()
        assert not any(word in text for word in ("malloc(", "calloc(", "realloc(", "free("))

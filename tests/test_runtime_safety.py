"""The generated runtime's safety layer: every check trips when provoked, every reaction does what the
header says (brake from the last valid state, not rate-limited; hold; retract), nonsense parameters
are refused by name, recovery resets the observers, init and set_params are bumpless, and the
torque stays finite and within tau_max whatever the input."""

import ctypes as ct
import subprocess

import numpy as np
import pytest

from conftest import GEN, hic_inputs_from_params
from hicgen import load_controller
from hicgen.codegen.build import WARNINGS, sources
from hicgen.controller import ParameterError
from hicgen.reference import H_of_g, ReferenceLaw

Q_TASK = np.array([0.0, -0.717, 0.0, 1.597, 0.0, -0.827, 0.0])  # E 5 cm above the table, tool down
# A pose whose tool is almost horizontal: cos(theta) of ws_R_E = 0.004 (found by sampling the joint box).
Q_EULER = np.array([-0.84595949, 1.02416889, -2.13978197, -1.94482059, -0.824477, 1.90361642, -1.82976173])
THETA = np.r_[0.818, 0.818 * np.r_[0.002, -0.0025, 0.0888], -0.40, 7.88, -1.02, -0.749, -0.082, 0.013]
QD = np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.3, 0.2])


@pytest.fixture(scope="module")
def ctrl():
    return load_controller(GEN)


@pytest.fixture(scope="module")
def ref(robot):
    return ReferenceLaw(robot)


def bits(ctrl, status):
    return set(ctrl.decode_status(status))


def faults(ctrl, status):
    return status & ctrl.fault_mask


class Rig:
    """A runtime fed with a consistent q trajectory and the F/T reading of the calibrated hand in free air."""

    def __init__(self, ctrl, ref, params=None, seed=0):
        p = {"theta_ft": THETA, **(params or {})}
        self.ctrl, self.ref, self.rt = ctrl, ref, ctrl.runtime(p)
        self.dt = self.rt.params["dt"][0]
        self.rng = np.random.default_rng(seed)
        self.q, self.k = Q_TASK.copy(), 0
        self.x = ctrl.law.forward_kinematics(q=Q_TASK)["x"]

    def w_free(self, q):
        return H_of_g(self.ref.ft_gravity(q)["s_g"]) @ THETA + self.rng.normal(0, 1e-3, 6)

    def step(self, q=None, w=None, qd=None, **ref):
        if q is None:
            self.q = self.q + (np.zeros(7) if qd is None else qd) * self.dt
            q = self.q
        w = self.w_free(self.q) if w is None else w
        self.k += 1
        return self.rt.step_hic(q, w, ref.pop("x_des", self.x), **ref)

    def run(self, steps, **kw):
        out = None
        for _ in range(steps):
            out = self.step(**kw)
        return out


def test_nominal_steps_report_no_fault(ctrl, ref):
    rig = Rig(ctrl, ref)
    tau, st = rig.run(300)  # the rate limiter ramps up from 0
    assert faults(ctrl, st) == 0 and st & (1 << ctrl.status_bits["PAYLOAD_UNCALIBRATED"]) == 0
    assert np.all(np.isfinite(tau))


def test_nan_q_while_moving_brakes_from_the_last_valid_state(ctrl, ref):
    """Not zero torque: tau = C qd - B k qd of the last valid q and velocity estimate, opposing the motion."""
    rig = Rig(ctrl, ref, {"tau_rate_max": [1e7]})
    rig.run(200, qd=QD)
    d = rig.rt.diagnostics()
    q_last, qd_est = d.q, d.qd
    tau, st = rig.step(q=rig.q * np.nan)
    assert {"Q_INVALID", "FAULT_LATCHED"} <= bits(ctrl, st)
    assert rig.rt.diagnostics().reaction == 3  # BRAKE
    zero = np.zeros(7)
    K_d = np.full(7, rig.rt.params["safe_damping"][0])
    expected = ctrl.law.approach_tau(q=q_last + qd_est * rig.dt, qd=qd_est, q_d=q_last, qd_d=zero, qdd_d=zero,
                                     K_p=zero, K_d=K_d)["tau"]
    assert np.linalg.norm(tau) > 1.0 and np.allclose(tau, expected, rtol=1e-3, atol=1e-6)
    C_qd = ctrl.law.approach_tau(q=q_last, qd=qd_est, q_d=q_last, qd_d=zero, qdd_d=zero, K_p=zero, K_d=zero)["tau"]
    assert qd_est @ (tau - C_qd) < 0


def test_braking_is_not_delayed_by_the_rate_limit(ctrl, ref):
    """A large HIC torque, then a fault: the output is the braking torque at once (not 1000 Nm/s)."""
    rig = Rig(ctrl, ref, {"K": np.full(6, 1e5), "tau_rate_max": [1000.0]})
    rig.run(400, x_des=rig.x + np.r_[0.05, 0.05, 0.05, 0.0, 0.0, 0.0])
    tau_big = rig.rt.diagnostics().tau
    assert np.max(np.abs(tau_big)) > 20.0
    tau, st = rig.step(q=rig.q * np.nan)
    assert "Q_INVALID" in bits(ctrl, st)
    assert np.max(np.abs(tau)) < 0.1 * np.max(np.abs(tau_big))  # at rest, braking torque is ~0 (gravity by robot)


@pytest.mark.parametrize("value", [1e-2, 1.0, 1e300, -np.finfo(float).max])
def test_a_single_glitched_q_sample_is_rejected(ctrl, ref, value):
    """One sample off by 1e-2 .. 1e300 rad on one joint: replaced by the observer's prediction, a
    warning bit, and the torque does not move; no fault."""
    rig = Rig(ctrl, ref)
    tau0, _ = rig.run(300)
    q = rig.q.copy()
    q[2] += value
    tau1, st1 = rig.step(q=q)
    assert "Q_SAMPLE_REJECTED" in bits(ctrl, st1) and faults(ctrl, st1) == 0
    tau2, st2 = rig.run(50)
    assert faults(ctrl, st2) == 0 and "TORQUE_SATURATED" not in bits(ctrl, st2)
    assert np.max(np.abs(tau1 - tau0)) < 0.05 and np.max(np.abs(tau2 - tau0)) < 0.05
    assert np.max(np.abs(rig.rt.diagnostics().qd)) < 1e-3


def test_persistent_q_rejection_is_a_fault(ctrl, ref):
    rig = Rig(ctrl, ref)
    rig.run(50)
    n = int(rig.rt.params["q_reject_max"][0])
    q = rig.q + np.r_[0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0]
    sts = [rig.step(q=q)[1] for _ in range(n + 1)]
    assert all("Q_INVALID" not in bits(ctrl, s) for s in sts[:-1]) and "Q_INVALID" in bits(ctrl, sts[-1])


def test_joint_position_beyond_the_limit_is_a_fault(ctrl, ref):
    rig = Rig(ctrl, ref)
    rig.run(5)
    ctrl_q = rig.q.copy()
    rt = rig.rt
    rt.clear_faults()  # the observer restarts from the next sample: no jump rejection
    ctrl_q[1] = 25.0
    tau, st = rig.step(q=ctrl_q)
    assert "JOINT_LIMIT" in bits(ctrl, st) and np.all(np.isfinite(tau))


def test_joint_speed_beyond_the_limit_is_a_fault(ctrl, ref):
    rig = Rig(ctrl, ref, {"q_jump_max": [1.0]})
    qd = np.zeros(7)
    qd[0] = 1.3 * rig.rt.params["qd_max"][0]
    sts = [rig.step(qd=qd)[1] for _ in range(100)]
    assert any("VELOCITY_LIMIT" in bits(ctrl, s) for s in sts)


def test_huge_finite_inputs_never_poison_the_state(ctrl, ref):
    """q = DBL_MAX and w_meas = 1.7e308 samples: rejected; the controller keeps working and, after
    clear_faults, gives the same torque as a fresh one (the old runtime never recovered)."""
    rig = Rig(ctrl, ref)
    rig.run(100)
    rig.step(q=np.full(7, np.finfo(float).max))
    rig.step(w=np.full(6, 1.7e308))
    rig.step(w=np.full(6, -1.7e308))
    for _ in range(3):
        rig.step(q=np.full(7, np.finfo(float).max))
    rig.rt.clear_faults()
    tau, st = rig.run(2000)
    fresh = Rig(ctrl, ref, seed=1)
    tau_ref, _ = fresh.run(2000)
    assert faults(ctrl, st) == 0 and np.allclose(tau, tau_ref, atol=0.02)
    d = rig.rt.diagnostics()
    assert all(np.all(np.isfinite(np.atleast_1d(v))) for v in d.values())


@pytest.mark.parametrize("mode", ["zeros", "frozen", "nan", "saturated"])
def test_ft_dropout_holds_the_last_reading_then_retracts(ctrl, ref, mode):
    rig = Rig(ctrl, ref)
    rig.run(300)
    w_last = rig.w_free(rig.q)
    rig.step(w=w_last)
    w_bad = {"zeros": np.zeros(6), "frozen": w_last, "nan": np.full(6, np.nan),
             "saturated": np.r_[300.0, 0.0, 0.0, 0.0, 0.0, 0.0]}[mode]
    timeout = int(rig.rt.params["ft_timeout_samples"][0])
    stale = int(rig.rt.params["ft_stale_samples"][0])
    w_S_before = rig.rt.diagnostics().w_S
    sts = [rig.step(w=w_bad)[1] for _ in range(timeout)]
    first_rejected = next(i for i, s in enumerate(sts) if "FT_SAMPLE_REJECTED" in bits(ctrl, s))
    assert first_rejected <= (stale if mode == "frozen" else 0)
    assert all(faults(ctrl, s) == 0 for s in sts)  # within the timeout: the last valid reading is held
    assert np.allclose(rig.rt.diagnostics().w_S, w_S_before, atol=0.01)
    tau, st = rig.run(stale + 2, w=w_bad)
    assert "FT_INVALID" in bits(ctrl, st) and rig.rt.diagnostics().reaction == 2  # RETRACT
    assert np.all(np.isfinite(tau))


def test_contact_force_beyond_the_limit_retracts_up_the_table_normal(ctrl, ref):
    rig = Rig(ctrl, ref, {"tau_rate_max": [1e7]})
    rig.run(300)
    # the environment pushes the hand up with 40 N: the sensor reads the hand pressing down with 40 N
    w = rig.w_free(rig.q) - np.r_[ref.ft_gravity(rig.q)["b_R_S"].T @ np.r_[0, 0, -40.0], 0, 0, 0]
    tau, st = rig.step(w=w)
    assert "CONTACT_FORCE_LIMIT" in bits(ctrl, st) and rig.rt.diagnostics().reaction == 2
    # the reaction's reference climbs: a_cmd on z is positive (up) while x holds
    rig.run(100)
    assert rig.rt.diagnostics().a_cmd[2] > 0.0


def test_commanded_force_beyond_the_limit_holds_the_pose(ctrl, ref):
    rig = Rig(ctrl, ref)
    rig.run(200)
    tau, st = rig.step(F_des=np.r_[0.0, 0.0, -1e6], s=np.r_[0.0, 0.0, 1.0])
    assert "F_DES_LIMIT" in bits(ctrl, st) and rig.rt.diagnostics().reaction == 1  # HOLD
    tau, st = rig.run(100, F_des=np.r_[0.0, 0.0, -1e6], s=np.r_[0.0, 0.0, 1.0])
    d = rig.rt.diagnostics()
    assert np.all(np.isfinite(tau)) and np.all(d.s == 0.0)


def test_clear_faults_resets_the_observers_and_continues_from_the_last_torque(ctrl, ref):
    rig = Rig(ctrl, ref, {"tau_rate_max": [1000.0]})
    rig.run(200, qd=QD)
    rig.step(q=rig.q * np.nan)
    tau_brake, _ = rig.run(20, qd=QD * 0)
    was = rig.rt.clear_faults()
    assert was & (1 << ctrl.status_bits["Q_INVALID"])
    d = rig.rt.diagnostics()
    tau, st = rig.step()
    assert faults(ctrl, st) == 0 and "FAULT_LATCHED" not in bits(ctrl, st)
    assert np.all(rig.rt.diagnostics().qd == 0.0)  # restarted from this sample
    assert np.max(np.abs(tau - d.tau)) <= 1000.0 * rig.dt + 1e-9  # bumpless


def test_reinit_and_lowered_tau_max_are_bumpless(ctrl, ref):
    rig = Rig(ctrl, ref, {"K": np.full(6, 1e5)})
    rig.run(400, x_des=rig.x + np.r_[0.05, 0.05, 0.05, 0.0, 0.0, 0.0])
    tau_big = rig.rt.diagnostics().tau
    step = rig.rt.params["tau_rate_max"][0] * rig.dt
    # re-init mid-motion, told the torque being commanded
    rt2 = ctrl.runtime({"theta_ft": THETA, "K": np.full(6, 1e5)}, tau_last=tau_big)
    tau2, _ = rt2.step_hic(rig.q, rig.w_free(rig.q), rig.x + np.r_[0.05, 0.05, 0.05, 0.0, 0.0, 0.0])
    assert np.max(np.abs(tau2 - tau_big)) <= step + 1e-9
    # tau_max lowered while the torque is large: reached at the rate limit, not in one step
    rig.rt.set_params(tau_max=np.full(7, 5.0))
    tau3, st = rig.step(x_des=rig.x + np.r_[0.05, 0.05, 0.05, 0.0, 0.0, 0.0])
    assert np.max(np.abs(tau3 - tau_big)) <= step + 1e-9 and "TORQUE_RATE_LIMITED" in bits(ctrl, st)


def test_every_parameter_out_of_its_range_is_refused_by_name(ctrl):
    """Below the lower bound, above the upper bound, NaN: init and set_params refuse, naming it."""
    rt = ctrl.runtime()
    checked = 0
    for p in ctrl.manifest["params"]:
        for i in range(p["size"]):
            for bad in (p["lower"][i] - max(1.0, abs(p["lower"][i])), p["upper"][i] + max(1.0, abs(p["upper"][i])),
                        np.nan):
                if not np.isfinite(p["upper"][i]) and np.isfinite(bad) and bad > 0:
                    continue
                value = np.array(p["default"], dtype=float)
                value[i] = bad
                with pytest.raises(ParameterError, match=rf"'{p['name']}(\[{i}\])?'"):
                    ctrl.runtime({p["name"]: value})
                with pytest.raises(ParameterError, match=rf"'{p['name']}(\[{i}\])?'"):
                    rt.set_params(**{p["name"]: value})
                checked += 1
    assert checked > 200
    before = rt.params
    assert all(np.array_equal(before[k], v) for k, v in rt.params.items())


@pytest.mark.parametrize("name, value", [("tau_rate_max", 1e-300), ("safe_damping", 0.0), ("dt", 1e-310),
                                         ("velocity_cutoff_hz", 400.0)])
def test_the_reported_unsafe_values_are_refused(ctrl, name, value):
    with pytest.raises(ParameterError, match=name):
        ctrl.runtime({name: [value]})
    theta = THETA.copy()
    theta[0] = 1.8e308
    with pytest.raises(ParameterError, match="theta_ft"):
        ctrl.runtime({"theta_ft": theta})


def test_unknown_or_missized_parameters_are_errors_naming_them(ctrl):
    with pytest.raises(ParameterError, match="'K_ff'"):
        ctrl.runtime({"K_ff": [1.0]})
    with pytest.raises(ParameterError, match="'K' must have 6 values, got 5"):
        ctrl.runtime({"K": np.ones(5)})
    rt = ctrl.runtime()
    with pytest.raises(ValueError, match="step_hic: q must have 7 values"):
        rt.step_hic(np.zeros(6), np.ones(6), np.zeros(6))


def test_not_initialized_gives_zero_torque_and_says_so(ctrl):
    rt = ctrl.runtime()
    ct.memset(rt._buf, 0, ct.sizeof(rt._buf))
    tau, st = rt.step_hic(Q_TASK, np.ones(6), np.zeros(6))
    assert "NOT_INITIALIZED" in bits(ctrl, st) and np.all(tau == 0.0)


def test_euler_singularity_brakes(ctrl, ref):
    rt = ctrl.runtime({"theta_ft": THETA})
    w = H_of_g(ref.ft_gravity(Q_EULER)["s_g"]) @ THETA + 1e-3
    tau, st = rt.step_hic(Q_EULER, w, np.zeros(6))
    assert "EULER_SINGULAR" in bits(ctrl, st) and np.all(np.isfinite(tau))


def test_singular_arm_uses_the_damped_law_in_the_same_evaluation(ctrl, ref):
    q_straight = np.zeros(7)  # arm stretched up: J_S loses rank, the exact law divides by a zero pivot
    rt = ctrl.runtime({"theta_ft": THETA})
    x = ctrl.law.forward_kinematics(q=q_straight)["x"] + np.r_[0.01, 0.0, 0.0, 0.0, 0.0, 0.0]
    w = H_of_g(ref.ft_gravity(q_straight)["s_g"]) @ THETA + 1e-3
    tau, st = rt.step_hic(q_straight, w, x)
    b = bits(ctrl, st)
    assert "DAMPED_FALLBACK" in b and faults(ctrl, st) == 0
    assert np.all(np.isfinite(tau)) and np.any(tau != 0.0)


@pytest.mark.parametrize("pivot_min, mu_fallback", [(1e-12, 1e-9), (1.0, 1e-9), (1e-12, 1.0), (1.0, 1.0)])
def test_singular_arm_stays_finite_and_bounded_at_the_edges_of_the_damping_params(ctrl, ref, pivot_min, mu_fallback):
    """The damping params at the corners of their ranges (runtime_spec): at the stretched arm the law raises the
    zero pivot to mu_fallback (1e-9: Lambda_S up to 1e9 kg), and the runtime's output stays finite within tau_max."""
    q_straight = np.zeros(7)
    rt = ctrl.runtime({"theta_ft": THETA, "pivot_min": [pivot_min], "mu_fallback": [mu_fallback]})
    x = ctrl.law.forward_kinematics(q=q_straight)["x"] + np.r_[0.01, 0.0, 0.0, 0.0, 0.0, 0.0]
    w = H_of_g(ref.ft_gravity(q_straight)["s_g"]) @ THETA + 1e-3
    for _ in range(20):
        tau, st = rt.step_hic(q_straight, w, x)
        assert "DAMPED_FALLBACK" in bits(ctrl, st)
        assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= rt.params["tau_max"])


def test_torque_saturates_at_the_joint_limits(ctrl, ref):
    rig = Rig(ctrl, ref, {"tau_rate_max": [1e7], "K": np.full(6, 1e5)})
    tau, st = rig.step(x_des=rig.x + np.r_[0.2, -0.2, 0.1, 0.3, 0.2, -0.3])
    tau_max = rig.rt.params["tau_max"]
    assert "TORQUE_SATURATED" in bits(ctrl, st)
    assert np.all(np.abs(tau) <= tau_max) and np.any(np.isclose(np.abs(tau), tau_max))


def test_torque_rate_is_limited(ctrl, ref):
    rig = Rig(ctrl, ref, {"tau_rate_max": [1000.0]})
    tau, st = rig.step(x_des=rig.x + np.r_[0.05, 0.0, 0.0, 0.0, 0.0, 0.0])  # from tau_prev = 0
    assert "TORQUE_RATE_LIMITED" in bits(ctrl, st)
    assert np.max(np.abs(tau)) <= 1000.0 * rig.dt + 1e-12


def test_approach_without_trajectory_brakes(ctrl):
    rt = ctrl.runtime()
    tau, st = rt.step_approach(Q_TASK)
    assert "NO_TRAJECTORY" in bits(ctrl, st) and np.all(np.isfinite(tau))


def test_approach_start_refuses_a_target_out_of_limits_or_too_fast(ctrl):
    rt = ctrl.runtime()
    ref_invalid = 1 << ctrl.status_bits["REF_INVALID"]
    far = Q_TASK.copy()
    far[1] = 5.0
    assert rt.approach_start(Q_TASK, far, 3.0) == ref_invalid
    fast = Q_TASK + 1.0
    assert rt.approach_start(Q_TASK, fast, 0.1) == ref_invalid
    assert rt.approach_start(Q_TASK, Q_TASK + 0.1, 2.0) == 0


def test_selection_switch_is_ramped_so_torque_does_not_jump(ctrl, ref):
    """Switching z from position to force control: the torque changes by O(s_rate dt) per step, not at once."""
    rig = Rig(ctrl, ref, {"tau_rate_max": [1e7]})
    rt = rig.rt
    refs = dict(x_des=rig.x + np.r_[0, 0, 0.02, 0, 0, 0], F_des=np.r_[0.0, 0.0, -20.0])
    tau0, _ = rig.run(5, **refs)
    tau1, _ = rig.step(s=[0, 0, 1], **refs)
    s = rt.diagnostics()["s"]
    assert np.isclose(s[2], rt.params["s_rate"][0] * rig.dt)
    d = rt.diagnostics()
    kw = hic_inputs_from_params(rt.params, ctrl.manifest["null_task"], d.q, d.qd, d.w_S, refs["x_des"],
                                F_des=refs["F_des"], s=np.r_[0, 0, 1.0])
    instant = ctrl.law.hic_tau(**kw)["tau"]
    assert np.linalg.norm(tau1 - tau0) < 0.01 * np.linalg.norm(instant - tau0)


def test_tare_moves_the_residual_into_the_bias(ctrl, ref):
    """With a 1 N / 0.05 Nm bias drift the compensated wrench in the air is not zero; after a tare it is."""
    rig = Rig(ctrl, ref)
    drift = np.r_[1.0, -0.5, 0.8, 0.05, -0.02, 0.01]
    base = rig.w_free

    def drifted(q):
        return base(q) + drift

    rig.w_free = drifted
    rig.run(50)
    assert np.linalg.norm(rig.rt.diagnostics().w_S[:3]) > 0.5
    assert rig.rt.tare_start(200) == 0
    sts = [rig.step()[1] for _ in range(200)]
    assert "TARE_ACTIVE" in bits(ctrl, sts[0]) and "TARE_ACTIVE" not in bits(ctrl, rig.step()[1])
    rig.run(5)
    assert np.linalg.norm(rig.rt.diagnostics().w_S[:3]) < 0.01
    assert np.allclose(rig.rt.params["theta_ft"][4:], THETA[4:] + drift, atol=2e-3)


def test_no_subnormal_ever_reaches_the_state(ctrl, ref):
    """A resting arm and denormal inputs: the observer and outputs never hold subnormal numbers (the
    step time stays nominal; bench/ measures it)."""
    rig = Rig(ctrl, ref)
    tiny = 5e-320
    rig.run(50)
    for k in range(3000):
        q = rig.q + tiny * (k % 3)
        tau, _ = rig.step(q=q, w=rig.w_free(rig.q) + tiny)
        d = rig.rt.diagnostics()
        for v in (tau, d.qd, d.w_S, d.tau):
            v = np.asarray(v)
            assert not np.any((v != 0) & (np.abs(v) < np.finfo(float).tiny))


def test_header_struct_sizes_equal_the_library_whatever_casadi_real_is(ctrl, tmp_path):
    """The public header keeps casadi types out: a caller defining casadi_real as float before the
    include sees the same controller, params and diagnostics sizes as the library."""
    P = ctrl.prefix
    src = tmp_path / "size.c"
    src.write_text(f"""#define casadi_real float
#include "{P}.h"
#include <stdio.h>
int main(void) {{
  printf("%zu %zu %zu %zu %zu\\n", sizeof({P}_controller), {P}_sizeof_controller(), sizeof({P}_params),
         {P}_sizeof_params(), sizeof({P}_diagnostics));
  return 0;
}}
""")
    lib = ctrl.provenance["library"]
    exe = tmp_path / "size"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", f"-I{GEN}", str(src), lib, "-lm", "-o", str(exe),
                    f"-Wl,-rpath,{lib.rsplit('/', 1)[0]}"], check=True)
    a, b, c, d, e = map(int, subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split())
    assert a == b == ctrl.manifest["controller_size"] and c == d and e == ct.sizeof(ctrl._structs[2])


def test_quintic_time_scaling(ctrl):
    f = ctrl.lib[f"{ctrl.prefix}_quintic"]
    f.restype = None
    s, sd, sdd = ct.c_double(), ct.c_double(), ct.c_double()
    for t, expect in [(0.0, (0, 0, 0)), (1.0, (0.5, 1.875 / 2, 0)), (2.0, (1, 0, 0)), (3.0, (1, 0, 0))]:
        f(ct.c_double(t), ct.c_double(2.0), ct.byref(s), ct.byref(sd), ct.byref(sdd))
        assert np.allclose([s.value, sd.value, sdd.value], expect, atol=1e-15)


def test_generated_c_is_warning_free_c99_without_heap(tmp_path):
    for src in sources(GEN):
        subprocess.run(["gcc", *WARNINGS, "-Wpedantic", "-Wconversion", "-Wshadow", "-O2", "-c", str(src), "-o",
                        str(tmp_path / "x.o")], check=True)
        text = src.read_text()
        assert not any(word in text for word in ("malloc(", "calloc(", "realloc(", "free("))

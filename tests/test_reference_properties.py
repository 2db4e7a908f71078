"""Properties of the reference law (hicgen/reference) checked through forward dynamics with the contact wrench.

Plant: B q'' + C q' + G = tau_plant - J_S^T w_S (seed, "Inverse dynamics controller"), integrated here by
Pinocchio's ABA with an external force (the environment applies -w_S on the hand at S), which never builds B.
When gravity is not in the law (the robot compensates it) the plant gets tau + G. Operational accelerations are
measured from Pinocchio's frame classical acceleration and Pinocchio's own rpy maps, not from the reference's
Euler module. Measured maxima are printed (pytest -s).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hicgen.config import Pose
from hicgen.reference import ReferenceLaw, ft_estimate, ldlt_unpivoted
from hicgen.robot import Robot

CONFIG = Path(__file__).resolve().parents[1] / "hicgen/robots/lwr4plus/robot.toml"
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
N_STATES = 60
COS_MIN = 0.05


def _tilted(robot):
    """The same robot with a rotated, shifted table: makes every ws_R_b mistake visible."""
    frames = dataclasses.replace(robot.cfg.frames, ws=Pose((0.4, -0.2, 0.1), (0.15, -0.25, 0.8)))
    return Robot(dataclasses.replace(robot.cfg, frames=frames))


@pytest.fixture(scope="module", params=["config", "tilted_ws"])
def ref(request):
    robot = Robot.load(CONFIG)
    return ReferenceLaw(robot if request.param == "config" else _tilted(robot))


@pytest.fixture(scope="module", params=[False, True], ids=["G_by_robot", "G_in_law"])
def ref_g(request):
    return ReferenceLaw(_tilted(Robot.load(CONFIG)), gravity_in_law=request.param)


NULL_OFF = dict(null_k_z=0.0, null_k_att=0.0, null_k_d=0.0)


def report(name, value):
    print(f"\n[reference] {name}: {value:.3e}")


# ------------------------------------------------------------------------------------------------ plant
def plant_qdd(ref, q, qd, tau, w_S, arm=True):
    """q'' of the plant by pin.aba, the environment applying -w_S (base axes, at S) at S; + G if robot-side.

    arm=True: the arm up to S, everything past the sensor being environment (HIC's definition; w_S is
    then what the F/T sensor measures: contact plus the payload's own wrench, see
    test_primitives.test_arm_model_is_the_whole_robot_minus_the_sensed_payload). arm=False: the whole
    robot (the approach law, which has no F/T feedback)."""
    m = ref.arm_model if arm else ref.model
    d = m.createData()
    pin.forwardKinematics(m, d, q)
    pin.updateFramePlacements(m, d)
    b_p_S = d.oMf[ref.id_S].translation
    f, tau_S = -w_S[:3], -w_S[3:]
    F_world = pin.Force(f, tau_S + np.cross(b_p_S, f))  # reduced to the base origin, base axes
    jid = m.frames[ref.id_S].parentJoint
    fext = [pin.Force.Zero() for _ in range(m.njoints)]
    fext[jid] = d.oMi[jid].actInv(F_world)  # aba wants it in the joint's local frame
    # G of the whole robot is compensated (by the robot, or by the law). On the arm plant the hand's
    # weight reaches the arm through the sensor, and w_S (compensated with theta) no longer holds it:
    # the hand's share G_whole - G_arm is the part the arm plant's own gravity does not see.
    G_whole = pin.computeGeneralizedGravity(ref.model, ref.model.createData(), q)
    tau_plant = tau if ref.gravity_in_law else tau + G_whole
    if arm:
        tau_plant = tau_plant - (G_whole - pin.computeGeneralizedGravity(m, d, q))
    return np.array(pin.aba(m, d, q, qd, tau_plant, fext))


def plant_qdd_numeric(ref, q, qd, tau, w_S):
    """The same arm plant written as q'' = B^-1 (tau_plant - nle - J_S^T w_S), pieces straight from Pinocchio."""
    m, d = ref.arm_model, ref.arm_model.createData()
    B = pin.crba(m, d, q)
    B = np.triu(B) + np.triu(B, 1).T
    J_S = pin.computeFrameJacobian(m, d, q, ref.id_S, LWA)
    G_arm = pin.computeGeneralizedGravity(m, d, q)
    G_whole = pin.computeGeneralizedGravity(ref.model, ref.model.createData(), q)
    tau_plant = tau - G_whole + G_arm if ref.gravity_in_law else tau + G_arm
    return np.linalg.solve(B, tau_plant - pin.nonLinearEffects(m, d, q, qd) - J_S.T @ w_S)


def measured_xdd(ref, q, qd, qdd):
    """ws x'' = [ws_R_b p''_E; Phi''] with Phi'' from omega_dot = J_rpy rpy'' + J_rpy_dot rpy' (Pinocchio rpy, WORLD)."""
    m, d = ref.model, ref.model.createData()
    pin.forwardKinematics(m, d, q, qd, qdd)
    pin.updateFramePlacements(m, d)
    acc = pin.getFrameClassicalAcceleration(m, d, ref.id_E, LWA).vector
    vel = pin.getFrameVelocity(m, d, ref.id_E, LWA).vector
    ws_R_b = pin.rpy.rpyToMatrix(np.array(ref.cfg.frames.b_rpy_ws)).T
    rpy = pin.rpy.matrixToRpy(ws_R_b @ d.oMf[ref.id_E].rotation)
    J = pin.rpy.computeRpyJacobian(rpy, pin.WORLD)
    rpy_d = np.linalg.solve(J, ws_R_b @ vel[3:])
    J_d = pin.rpy.computeRpyJacobianTimeDerivative(rpy, rpy_d, pin.WORLD)
    rpy_dd = np.linalg.solve(J, ws_R_b @ acc[3:] - J_d @ rpy_d)
    return np.concatenate([ws_R_b @ acc[:3], rpy_dd[::-1]])


# ------------------------------------------------------------------------------------------------ inputs
def random_q(ref, rng):
    """q uniform in the joint limits, away from the Euler singularities of E and L5 (cos theta > 0.2) and
    from J_S rank loss: the literal inverses of the reference lose digits in proportion to the conditioning."""
    m, d = ref.model, ref.model.createData()
    while True:
        q = rng.uniform(m.lowerPositionLimit, m.upperPositionLimit)
        x = ref.forward_kinematics(q)["x"]
        J_S = pin.computeFrameJacobian(m, d, q, ref.id_S, LWA)
        pin.framesForwardKinematics(m, d, q)
        R5 = d.oMf[ref.id_L5].rotation
        B = pin.crba(ref.arm_model, ref.arm_model.createData(), q)  # the law's B: the arm up to S
        B = np.triu(B) + np.triu(B, 1).T
        Lambda_S_inv = J_S @ np.linalg.solve(B, J_S.T)
        if np.cos(x[4]) > 0.2 and np.hypot(R5[0, 0], R5[1, 0]) > 0.2 and np.linalg.cond(Lambda_S_inv) < 1e6:
            return q


def random_inputs(ref, rng, q=None):
    n = ref.n
    q = random_q(ref, rng) if q is None else q
    x0 = ref.forward_kinematics(q)["x"]
    return dict(
        q=q,
        qd=rng.normal(0, 0.5, n),
        w_S=rng.normal(0, 1, 6) * np.r_[15, 15, 30, 2, 2, 1],
        x_des=x0 + rng.normal(0, 0.05, 6),
        xd_des=rng.normal(0, 0.2, 6),
        xdd_des=rng.normal(0, 0.5, 6),
        F_des=rng.normal(0, 10, 3),
        s=rng.uniform(0, 1, 3),
        K=rng.uniform(20, 400, 6),
        D=rng.uniform(5, 40, 6),
        c=rng.uniform(0, 1, 3),
        K_f=rng.uniform(0.5, 5, 3),
        B_f=rng.uniform(5, 50, 3),
        null_k_z=rng.uniform(5, 50), null_k_att=rng.uniform(1, 20), null_k_d=rng.uniform(0.5, 5),
        null_z_offset=rng.uniform(0.05, 0.3), null_phi_des=rng.uniform(-np.pi, np.pi),
        mu=0.0,
        cos_min=COS_MIN,
    )


def rel_xdd(xdd, out, qdd):
    """|x'' - a_cmd| relative to the size of what was summed: the null-space task can drive the light
    wrist (no hand: it is environment) to |q''| ~ 1e3 rad/s^2 that J_A annihilates, and x'' = J_A q'' +
    Jdot_A q' then carries eps |J_A| |q''| of rounding whatever the law."""
    scale = max(1.0, np.linalg.norm(out["a_cmd"]), np.linalg.norm(out["J_A"], 2) * np.linalg.norm(qdd))
    return float(np.linalg.norm(xdd - out["a_cmd"]) / scale)


def rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(1.0, np.linalg.norm(b)))


# ------------------------------------------------------------------------------------------------ tests
def test_plant_fext_convention_matches_numeric_dynamics(ref_g):
    rng = np.random.default_rng(1)
    err = 0.0
    for _ in range(20):
        inp = random_inputs(ref_g, rng)
        tau = rng.normal(0, 20, ref_g.n)
        a = plant_qdd(ref_g, inp["q"], inp["qd"], tau, inp["w_S"])
        b = plant_qdd_numeric(ref_g, inp["q"], inp["qd"], tau, inp["w_S"])
        err = max(err, rel(a, b))
    report("aba+fext vs B^-1(tau - h - J_S^T w_S)", err)
    assert err < 1e-10


def worst_xdd_error(ref, seed):
    """max over random states of |x'' - a_cmd| (relative), x'' through the plant under the HIC torque."""
    rng = np.random.default_rng(seed)
    err = 0.0
    for _ in range(N_STATES):
        inp = random_inputs(ref, rng)
        out = ref.law(**inp)
        qdd = plant_qdd(ref, inp["q"], inp["qd"], out["tau"], inp["w_S"])
        err = max(err, rel_xdd(measured_xdd(ref, inp["q"], inp["qd"], qdd), out, qdd))
    return err


def test_hic_torque_gives_commanded_acceleration(ref_g):
    err = worst_xdd_error(ref_g, 2)
    report(f"x'' = a_cmd (gravity_in_law={ref_g.gravity_in_law})", err)
    assert err < 1e-9


def test_hic_on_both_ws_poses(ref):
    err = worst_xdd_error(ref, 3)
    report("x'' = a_cmd (config and tilted ws)", err)
    assert err < 1e-9


def test_hic_torque_fails_without_the_drift_term(ref):
    # The property is not vacuous: dropping Lambda_A Jdot_A qd (or w_S) breaks x'' = a_cmd.
    rng = np.random.default_rng(4)
    inp = random_inputs(ref, rng)
    out = ref.law(**inp)
    tau_bad = out["tau"] + out["b_J_S"].T @ (out["Lambda_A"] @ out["Jdot_A_qdot"])
    qdd = plant_qdd(ref, inp["q"], inp["qd"], tau_bad, inp["w_S"])
    assert rel(measured_xdd(ref, inp["q"], inp["qd"], qdd), out["a_cmd"]) > 1e-3
    qdd = plant_qdd(ref, inp["q"], inp["qd"], out["tau"], 0.0 * inp["w_S"])
    assert rel(measured_xdd(ref, inp["q"], inp["qd"], qdd), out["a_cmd"]) > 1e-3


def test_operational_state_and_jacobians_by_finite_differences(ref):
    # x' = J_A q' and x'' = Jdot_A q' along q(t) = q + t q' (q'' = 0), by central differences of forward_kinematics.
    rng = np.random.default_rng(5)
    h, err_v, err_a = 1e-5, 0.0, 0.0
    for _ in range(20):
        inp = random_inputs(ref, rng)
        out = ref.law(**inp)
        q, qd = inp["q"], inp["qd"]
        xp, x0, xm = (ref.forward_kinematics(q + t * qd)["x"] for t in (h, 0.0, -h))
        assert np.array_equal(x0, out["x"])
        dp, dm = xp - x0, xm - x0
        dp[3:] = (dp[3:] + np.pi) % (2 * np.pi) - np.pi
        dm[3:] = (dm[3:] + np.pi) % (2 * np.pi) - np.pi
        err_v = max(err_v, rel(out["xd"], (dp - dm) / (2 * h)))
        err_a = max(err_a, rel(out["Jdot_A_qdot"], (dp + dm) / h**2))
    report("J_A q' vs finite difference", err_v)
    report("Jdot_A q' vs second difference", err_a)
    assert err_v < 1e-8 and err_a < 1e-4


def test_null_space_torque_does_not_accelerate_the_hand(ref):
    rng = np.random.default_rng(6)
    m, d = ref.model, ref.model.createData()
    err_S, err_x, err_split = 0.0, 0.0, 0.0
    for _ in range(N_STATES):
        inp = random_inputs(ref, rng)
        q, qd = inp["q"], inp["qd"]
        out = ref.law(**inp)
        tau_N = out["tau"] - ref.law(**{**inp, **NULL_OFF})["tau"]
        err_split = max(err_split, rel(tau_N, out["null_projector"] @ out["gamma_0"]))
        # applied alone, no contact, Coriolis and gravity cancelled: q'' = B^-1 N gamma_0
        qdd_N = np.array(pin.aba(m, d, q, qd, tau_N + pin.nonLinearEffects(m, d, q, qd)))
        J_S = pin.computeFrameJacobian(m, d, q, ref.id_S, LWA)
        scale = np.linalg.norm(J_S @ np.array(pin.aba(m, d, q, qd, out["gamma_0"] + pin.nonLinearEffects(m, d, q, qd))))
        assert scale > 1e-3  # gamma_0 alone would move the hand: the projection is doing the work
        err_S = max(err_S, np.linalg.norm(J_S @ qdd_N) / scale)
        err_x = max(err_x, np.linalg.norm(out["J_A"] @ qdd_N) / scale)
        assert np.linalg.norm(qdd_N) > 1e-6  # and it does move the arm
    report("tau_N = null_projector gamma_0 (split)", err_split)
    report("J_S B^-1 N gamma_0 / |J_S B^-1 gamma_0|", err_S)
    report("J_A B^-1 N gamma_0 / |J_S B^-1 gamma_0|", err_x)
    assert err_split < 1e-12 and err_S < 1e-9 and err_x < 1e-9


def test_null_space_state_by_pinocchio(ref):
    # x_im = [b_p_L4; ZYX(b_R_L5)] and x_im' = J_im q' (central differences, Pinocchio placements and rpy).
    rng = np.random.default_rng(7)
    m, d = ref.model, ref.model.createData()

    def x_im(q):
        pin.framesForwardKinematics(m, d, q)
        return np.r_[d.oMf[ref.id_L4].translation, pin.rpy.matrixToRpy(d.oMf[ref.id_L5].rotation)[::-1]]

    h, err = 1e-6, 0.0
    for _ in range(20):
        inp = random_inputs(ref, rng)
        out = ref.law(**inp)
        if out["cos_theta_null"] < 0.2:
            continue
        q, qd = inp["q"], inp["qd"]
        assert np.allclose(out["x_im"], x_im(q), atol=1e-12)
        dx = x_im(q + h * qd) - x_im(q - h * qd)
        dx[3:] = (dx[3:] + np.pi) % (2 * np.pi) - np.pi
        err = max(err, rel(out["J_im"] @ qd, dx / (2 * h)))
        fk = ref.forward_kinematics(q)
        assert out["e_im"][2] == pytest.approx(fk["b_p_E"][2] + inp["null_z_offset"] - x_im(q)[2], abs=1e-12)
    report("J_im q' vs finite difference", err)
    assert err < 1e-8


def test_gamma_0_by_virtual_work(ref):
    # gamma_0 = J_im^T (K_p e_im - k_d x_im'): for any dq, dq^T gamma_0 = (d x_im)^T (K_p e_im) - k_d (d x_im)^T x_im',
    # with d x_im, x_im' by central differences of Pinocchio placements (seed, "Design of ... gamma_0").
    rng = np.random.default_rng(20)
    m, d = ref.model, ref.model.createData()

    def x_im(q):
        pin.framesForwardKinematics(m, d, q)
        return np.r_[d.oMf[ref.id_L4].translation, pin.rpy.matrixToRpy(d.oMf[ref.id_L5].rotation)[::-1]]

    def rate(q, v, h=1e-6):
        dx = x_im(q + h * v) - x_im(q - h * v)
        dx[3:] = (dx[3:] + np.pi) % (2 * np.pi) - np.pi
        return dx / (2 * h)

    err = 0.0
    for _ in range(20):
        inp = random_inputs(ref, rng)
        q, qd = inp["q"], inp["qd"]
        out = ref.law(**inp)
        if out["cos_theta_null"] < 0.2:
            continue
        k_z, k_att, k_d, z_off = (inp[k] for k in ("null_k_z", "null_k_att", "null_k_d", "null_z_offset"))
        fk = ref.forward_kinematics(q)
        e_z = fk["b_p_E"][2] + z_off - x_im(q)[2]
        e_phi = np.angle(np.exp(1j * (inp["null_phi_des"] - x_im(q)[5])))
        xd_im = rate(q, qd)
        for _ in range(3):
            dq = rng.normal(size=ref.n)
            dx = rate(q, dq)
            expected = k_z * e_z * dx[2] + k_att * e_phi * dx[5] - k_d * dx @ xd_im
            err = max(err, abs(dq @ out["gamma_0"] - expected) / max(1.0, abs(expected)))
    report("dq^T gamma_0 vs virtual work", err)
    assert err < 1e-7


def test_approach_law_gives_joint_acceleration(ref_g):
    rng = np.random.default_rng(8)
    n, err = ref_g.n, 0.0
    for _ in range(N_STATES):
        q, qd = random_q(ref_g, rng), rng.normal(0, 0.5, n)
        q_d, qd_d, qdd_d = q + rng.normal(0, 0.1, n), rng.normal(0, 0.5, n), rng.normal(0, 1, n)
        K_p, K_d = rng.uniform(10, 400, n), rng.uniform(5, 40, n)
        tau = ref_g.approach_tau(q, qd, q_d, qd_d, qdd_d, K_p, K_d)
        qdd = plant_qdd(ref_g, q, qd, tau, np.zeros(6), arm=False)
        err = max(err, rel(qdd, qdd_d + K_d * (qd_d - qd) + K_p * (q_d - q)))
    report(f"approach q'' (gravity_in_law={ref_g.gravity_in_law})", err)
    assert err < 1e-9


def test_outer_loop_is_the_seed_controller(ref):
    # s = (0, 0, 1), c = 1: the seed's slide "Resulting HIC based controller", component by component.
    rng = np.random.default_rng(9)
    for _ in range(20):
        inp = {**random_inputs(ref, rng), "s": np.array([0.0, 0.0, 1.0]), "c": np.ones(3)}
        out = ref.law(**inp)
        x, xd = out["x"], out["xd"]
        F = pin.rpy.rpyToMatrix(np.array(ref.cfg.frames.b_rpy_ws)).T @ inp["w_S"][:3]
        assert np.allclose(out["ws_F"], F, atol=1e-12)
        K, D, xr, xdr, xddr = inp["K"], inp["D"], inp["x_des"], inp["xd_des"], inp["xdd_des"]
        a = out["a_cmd"]
        for i in (0, 1):
            assert a[i] == pytest.approx(xddr[i] + D[i] * (xdr[i] - xd[i]) + K[i] * (xr[i] - x[i]) - F[i], abs=1e-10)
        assert a[2] == pytest.approx(-inp["B_f"][2] * xd[2] + inp["K_f"][2] * (inp["F_des"][2] - F[2]), abs=1e-10)
        for i in (3, 4, 5):
            e = np.angle(np.exp(1j * (xr[i] - x[i])))
            assert a[i] == pytest.approx(xddr[i] + D[i] * (xdr[i] - xd[i]) + K[i] * e, abs=1e-10)


def test_attitude_error_is_wrapped(ref):
    # Phi_des and Phi_des + 2 pi k are the same attitude: same a_cmd (law.md, e_i = wrap(x_des,i - x_i), i >= 3).
    rng = np.random.default_rng(19)
    for _ in range(10):
        inp = random_inputs(ref, rng)
        shifted = inp["x_des"].copy()
        shifted[3:] += 2 * np.pi * rng.choice([-2, -1, 1, 2], size=3)
        a = ref.law(**inp)["a_cmd"]
        b = ref.law(**{**inp, "x_des": shifted})["a_cmd"]
        assert np.allclose(a, b, rtol=0, atol=1e-9)


def test_switching_z_is_continuous_when_the_laws_agree(ref):
    rng = np.random.default_rng(10)
    err, gap = 0.0, np.inf
    for _ in range(N_STATES):
        inp = random_inputs(ref, rng)
        probe = ref.law(**inp)
        x, xd, F, a_pos = probe["x"], probe["xd"], probe["ws_F"], probe["a_pos"]
        # F_z,des for which the force law's z acceleration equals the position law's: -B_f z' + K_f (F_des - F) = a_pos,z
        F_des = inp["F_des"].copy()
        F_des[2] = F[2] + (a_pos[2] + inp["B_f"][2] * xd[2]) / inp["K_f"][2]
        taus = [ref.law(**{**inp, "F_des": F_des, "s": np.r_[inp["s"][:2], s_z]})["tau"] for s_z in (0.0, 0.5, 1.0)]
        err = max(err, rel(taus[0], taus[2]), rel(taus[0], taus[1]))
        # when the laws do not agree the switch is a jump: the property is not vacuous
        t0 = ref.law(**{**inp, "s": np.r_[inp["s"][:2], 0.0]})["tau"]
        t1 = ref.law(**{**inp, "s": np.r_[inp["s"][:2], 1.0]})["tau"]
        gap = min(gap, rel(t0, t1))
    report("tau(s_z=0) vs tau(s_z=1) when the laws agree", err)
    assert err < 1e-10 and gap > 1e-6


def test_damping_mu_tends_to_the_exact_law(ref):
    # tau(mu) -> tau(0) linearly: |tau(mu) - tau(0)| / mu converges (its slope ~ 1/lambda_min(J_S B^-1 J_S^T)).
    rng = np.random.default_rng(11)
    worst, worst_slope_change = 0.0, 0.0
    mus = (1e-2, 1e-4, 1e-6, 1e-8)
    for _ in range(20):
        inp = random_inputs(ref, rng)
        tau0 = ref.law(**inp)["tau"]
        errs = []
        for mu in mus:
            out = ref.law(**{**inp, "mu": mu})
            assert np.all(np.isfinite(out["tau"]))
            assert out["pivot_min"] >= mu * (1 - 1e-9)  # every pivot of M + mu I is >= mu
            # literal (J_A B^-1 J_S^T + mu A)^-1 is Lambda_S A^-1 (law.md)
            assert np.allclose(out["Lambda_A"], out["Lambda_S"] @ np.linalg.inv(out["A"]), rtol=1e-8, atol=1e-8)
            errs.append(rel(out["tau"], tau0))
        assert errs[0] > errs[1] > errs[2] > errs[3] > 0.0
        slopes = np.array(errs) / np.array(mus)
        worst_slope_change = max(worst_slope_change, abs(slopes[3] / slopes[2] - 1.0))
        worst = max(worst, errs[3])
    report("|tau(mu=1e-8) - tau(0)| / |tau(0)|", worst)
    report("slope change err/mu between mu=1e-6 and 1e-8", worst_slope_change)
    assert worst_slope_change < 0.05 and worst < 1e-4


def test_damping_keeps_the_torque_finite_at_a_singularity():
    ref = ReferenceLaw(Robot.load(CONFIG))
    rng = np.random.default_rng(12)
    q = np.zeros(ref.n)  # arm straight up: J_S loses rank
    inp = random_inputs(ref, rng, q=q)
    exact = ref.law(**inp)
    assert exact["pivot_min"] < 1e-10  # the runtime's detector sees it
    assert not np.all(np.isfinite(exact["tau"]))  # the exact law is undefined there (reference returns NaN)
    for mu in (1e-1, 1e-3):
        out = ref.law(**{**inp, "mu": mu})
        assert np.all(np.isfinite(out["tau"])) and out["pivot_min"] >= mu * (1 - 1e-9)
        assert np.max(np.abs(out["tau"])) < 1e6


def test_unpivoted_ldlt(ref):
    rng = np.random.default_rng(13)
    err_rec, err_minor = 0.0, 0.0
    for _ in range(20):
        inp = random_inputs(ref, rng)
        for mu in (0.0, 1e-3):
            out = ref.law(**{**inp, "mu": mu})
            M = np.linalg.inv(out["Lambda_S"])
            L, D = ldlt_unpivoted(M)
            assert np.allclose(np.triu(L, 1), 0.0) and np.allclose(np.diag(L), 1.0)
            err_rec = max(err_rec, np.max(np.abs(L @ np.diag(D) @ L.T - M)) / np.max(np.abs(M)))
            # D_k = det(M_1..k) / det(M_1..k-1): independent of the factorization
            minors = [1.0] + [np.linalg.det(M[:k, :k]) for k in range(1, 7)]
            D_minor = np.array([minors[k + 1] / minors[k] for k in range(6)])
            err_minor = max(err_minor, np.max(np.abs(D - D_minor) / np.abs(D_minor)))
            assert out["pivot_min"] == pytest.approx(np.min(D_minor), rel=1e-6)
    report("LDL^T reconstruction", err_rec)
    report("LDL^T pivots vs leading-minor ratios", err_minor)
    assert err_rec < 1e-12 and err_minor < 1e-6


def test_structure_J_A_is_A_J_S(ref):
    # The generated code's shortcut (law.md, "Structure"): J_A = A J_S with r = b_p_E - b_p_S.
    rng = np.random.default_rng(14)
    err = 0.0
    for _ in range(20):
        out = ref.law(**random_inputs(ref, rng))
        err = max(err, np.max(np.abs(out["A"] @ out["b_J_S"] - out["J_A"])))
    report("A J_S - J_A", err)
    assert err < 1e-12


# ------------------------------------------------------------------------------------------------ F/T sensor
def hand_reading(ref, q, theta, w_h_b):
    """Raw F/T reading built with Pinocchio spatial algebra: hand weight + bias - (hand on environment), S axes.

    theta = [m, m c, b_f, b_tau]; w_h_b = [f; tau] of the hand on the environment, at S, base axes.
    """
    m_, d = ref.model, ref.model.createData()
    pin.framesForwardKinematics(m_, d, q)
    oMs = d.oMf[ref.id_S]
    mass, com = theta[0], theta[1:4] / theta[0]
    Y = pin.Inertia(mass, com, np.eye(3) * 1e-3)
    s_g = oMs.rotation.T @ np.array(m_.gravity.linear)
    weight = Y * pin.Motion(s_g, np.zeros(3))  # = wrench of m g at c, reduced to S, S axes (static)
    w_h_S = pin.SE3(oMs.rotation, np.zeros(3)).actInv(pin.Force(w_h_b[:3], w_h_b[3:]))
    return weight.vector + np.r_[theta[4:7], theta[7:10]] - w_h_S.vector


def random_theta(rng):
    m = rng.uniform(0.5, 1.5)
    return np.r_[m, m * rng.normal(0, 0.05, 3), rng.normal(0, 5, 3), rng.normal(0, 0.5, 3)]


def test_ft_wrench_recovers_a_contact_wrench(ref):
    rng = np.random.default_rng(15)
    m, d = ref.model, ref.model.createData()
    err = 0.0
    for _ in range(N_STATES):
        q, theta = random_q(ref, rng), random_theta(rng)
        pin.framesForwardKinematics(m, d, q)
        # a force f of the hand on the object at the contact point E, plus a small couple: reduce to S
        f, couple = rng.normal(0, 20, 3), rng.normal(0, 0.5, 3)
        r = d.oMf[ref.id_E].translation - d.oMf[ref.id_S].translation
        w_h_b = np.r_[f, couple + np.cross(r, f)]
        w_S = ref.ft_wrench(q, hand_reading(ref, q, theta, w_h_b), theta)
        err = max(err, rel(w_S, w_h_b))
    report("ft_wrench vs known contact wrench", err)
    assert err < 1e-12


def test_ft_wrench_sees_no_contact_when_free(ref):
    rng = np.random.default_rng(16)
    q, theta = random_q(ref, rng), random_theta(rng)
    w_S = ref.ft_wrench(q, hand_reading(ref, q, theta, np.zeros(6)), theta)
    assert np.max(np.abs(w_S)) < 1e-12
    # and a wrong payload does show up: the test can fail
    wrong = theta.copy()
    wrong[0] *= 1.1
    assert np.max(np.abs(ref.ft_wrench(q, hand_reading(ref, q, theta, np.zeros(6)), wrong))) > 0.1


def test_ft_estimate_noise_free(ref):
    rng = np.random.default_rng(17)
    theta = random_theta(rng)
    qs = [random_q(ref, rng) for _ in range(12)]
    H = [ref.ft_regressor(q) for q in qs]
    w = [hand_reading(ref, q, theta, np.zeros(6)) for q in qs]
    theta_hat = ft_estimate(H, w)
    err = float(np.max(np.abs(theta_hat - theta)))
    report("ft_estimate noise-free max |theta_hat - theta|", err)
    assert err < 1e-10


def test_ft_estimate_with_noise(ref):
    # sigma_f = 0.05 N, sigma_tau = 0.005 Nm, 40 poses: each component within 5 sigma of its least-squares
    # standard deviation sqrt(diag(sigma^2 (H^T H)^-1)) (per-axis noise weighted), and m within 5 g.
    rng = np.random.default_rng(18)
    sigma = np.r_[0.05, 0.05, 0.05, 0.005, 0.005, 0.005]
    theta = random_theta(rng)
    qs = [random_q(ref, rng) for _ in range(40)]
    H = [ref.ft_regressor(q) for q in qs]
    w = [hand_reading(ref, q, theta, np.zeros(6)) + rng.normal(0, sigma) for q in qs]
    theta_hat = ft_estimate(H, w)
    H_n = np.vstack(H)
    W = np.diag(np.tile(sigma, len(qs)) ** 2)
    HtH_inv = np.linalg.inv(H_n.T @ H_n)
    cov = HtH_inv @ H_n.T @ W @ H_n @ HtH_inv
    z = np.abs(theta_hat - theta) / np.sqrt(np.diag(cov))
    report("ft_estimate noisy: max |error| / std", float(np.max(z)))
    report("ft_estimate noisy: |m_hat - m| (kg)", float(abs(theta_hat[0] - theta[0])))
    report("ft_estimate noisy: max |mc_hat - mc| (kg m)", float(np.max(np.abs(theta_hat[1:4] - theta[1:4]))))
    assert np.max(z) < 5.0
    assert abs(theta_hat[0] - theta[0]) < 5e-3


def test_reference_is_independent_of_the_symbolic_pipeline():
    # DESIGN.md: reference/ never imports symbolic/ or codegen/ (or casadi), else the comparison proves nothing.
    import ast
    import subprocess
    import sys

    import hicgen.reference

    forbidden = ("casadi", "hicgen.symbolic", "hicgen.codegen")
    for path in Path(hicgen.reference.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            names += [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            assert not any(n.startswith(forbidden) for n in names), (path, names)
    # and at run time: what importing hicgen.reference adds on top of `import hicgen` (whose __init__ is not ours)
    code = (
        "import sys, hicgen; base = set(sys.modules); import hicgen.reference;"
        f"bad = [m for m in set(sys.modules) - base if m.startswith({forbidden!r})];"
        "bad += [m for m in sys.modules if m.startswith('casadi')];"
        "print(bad); sys.exit(1 if bad else 0)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


def test_posture_null_space_moves_the_joints_but_not_the_hand():
    """The joint-centring task of a 7-joint vendor arm (Panda): gamma_0 = B (K (q_null - q) - D qd)
    projected by I - J_S^T Jbar_S^T gives q'' = (I - Jbar_S J_S)(K (q_null - q) - D qd) on the arm the
    law inverts, so J_S q'' = 0 while the joints move."""
    robot = Robot.load(CONFIG.parents[1] / "panda/robot.toml")
    ref = ReferenceLaw(robot)
    m, d = ref.arm_model, ref.arm_model.createData()
    rng = np.random.default_rng(12)
    worst, n = 0.0, robot.n
    for _ in range(30):
        q = rng.uniform(robot.q_lower + 0.3, robot.q_upper - 0.3)
        qd = rng.normal(0, 0.3, n)
        null = dict(null_q=robot.q_home, null_K=rng.uniform(5, 20, n), null_D=rng.uniform(1, 5, n))
        kw = dict(q=q, qd=qd, w_S=np.zeros(6), x_des=np.zeros(6), xd_des=np.zeros(6), xdd_des=np.zeros(6),
                  F_des=np.zeros(3), s=np.zeros(3), K=np.full(6, 100.0), D=np.full(6, 20.0), c=np.zeros(3),
                  K_f=np.zeros(3), B_f=np.zeros(3), mu=0.0, cos_min=COS_MIN)
        out = ref.law(**kw, **null)
        off = ref.law(**kw, null_q=robot.q_home, null_K=np.zeros(n), null_D=np.zeros(n))
        tau_N = out["tau"] - off["tau"]
        B = np.triu(pin.crba(m, d, q)) + np.triu(pin.crba(m, d, q), 1).T
        assert np.allclose(out["gamma_0"], B @ (null["null_K"] * (robot.q_home - q) - null["null_D"] * qd))
        qdd = np.array(pin.aba(m, d, q, qd, tau_N + pin.nonLinearEffects(m, d, q, qd)))  # = B^-1 tau_N
        J_S = pin.computeFrameJacobian(m, d, q, ref.id_S, LWA)
        assert np.linalg.norm(qdd) > 1e-2
        worst = max(worst, np.linalg.norm(J_S @ qdd) / np.linalg.norm(qdd))
    report("posture: |J_S q''| / |q''|", worst)
    assert worst < 1e-9

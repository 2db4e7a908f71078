"""The generated C law equals the independent numeric reference (Pinocchio numeric + numpy)."""

import numpy as np
import pytest

from conftest import GEN, null_inputs, random_q, rel_err
from hicgen import load_controller
from hicgen.reference import ReferenceLaw

N_STATES = 600
TOL = 1e-10


@pytest.fixture(scope="module")
def ctrl():
    return load_controller(GEN)


@pytest.fixture(scope="module")
def ref(robot, ctrl):
    return ReferenceLaw(robot, gravity_in_law=ctrl.manifest["gravity_in_law"])


def random_hic_inputs(model, rng, cos_theta=None, null_task="elbow"):
    """Random law inputs; pivot_bound either tiny (the exact law) or huge (every pivot under it: those under
    mu_fallback are raised, the damped law)."""
    n = model.nv
    kw = dict(
        q=random_q(model, rng), qd=rng.normal(0, 1.0, n), w_S=rng.normal(0, 10.0, 6),
        x_des=np.r_[rng.uniform(-0.5, 0.5, 3), rng.uniform(-3.0, 3.0, 3)], xd_des=rng.normal(0, 0.5, 6),
        xdd_des=rng.normal(0, 1.0, 6), F_des=rng.normal(0, 10.0, 3), s=rng.uniform(0, 1, 3),
        K=rng.uniform(0, 2000, 6), D=rng.uniform(0, 100, 6), c=rng.uniform(0, 2, 3), K_f=rng.uniform(0, 5, 3),
        B_f=rng.uniform(0, 60, 3), **null_inputs(null_task, n, rng),
        pivot_bound=float(rng.choice([1e-12, 1e-12, 1e3])), mu_fallback=float(10.0 ** rng.uniform(-6.0, 0.5)),
        cos_min=float(rng.uniform(0.01, 0.2)),
    )
    if cos_theta is not None:  # put the Euler guard right at its bound: active or just inactive
        kw["cos_min"] = float(np.clip(cos_theta * rng.choice([0.9, 0.999, 1.001, 1.1]), 1e-3, 0.999))
    return kw


def test_hic_tau_equals_reference_over_random_states(shipped):
    """Every shipped robot: <= 1e-10 wherever J_S B^-1 J_S^T is not near-singular (cond <= 1e7); near the
    pivot guard both sides lose digits in proportion to the conditioning, so there the bound is cond * eps
    (backward stability)."""
    robot, ctrl = shipped
    model, ref = robot.model, ReferenceLaw(robot, gravity_in_law=ctrl.manifest["gravity_in_law"])
    null_task = robot.cfg.null_space.task
    rng = np.random.default_rng(42)
    worst, worst_scaled, n_ill = {}, 0.0, 0
    for k in range(N_STATES):
        kw = random_hic_inputs(model, rng, null_task=null_task)
        if k % 5 == 0:
            kw = random_hic_inputs(model, rng, cos_theta=ctrl.law.hic_tau(**kw)["cos_theta"], null_task=null_task)
        out, exp = ctrl.law.hic_tau(**kw), ref.hic_tau(**kw)
        cond = np.linalg.cond(np.linalg.inv(exp["Lambda_S"]))
        worst_scaled = max(worst_scaled, rel_err(out["tau"], exp["tau"]) / (cond * np.finfo(float).eps))
        if cond > 1e7:
            n_ill += 1
            continue
        for key in ("tau", "x", "xd", "a_cmd", "ws_F", "pivot_min", "cos_theta", "cos_theta_null"):
            worst[key] = max(worst.get(key, 0.0), rel_err(out[key], exp[key]))
    print(f"\nworst relative errors {worst}; ill-conditioned states {n_ill}; worst err/(cond eps) {worst_scaled:.3f}")
    assert n_ill < N_STATES // 20
    assert all(v < TOL for v in worst.values()), worst
    assert worst_scaled < 1.0


def test_approach_tau_equals_reference(shipped):
    robot, ctrl = shipped
    model, ref = robot.model, ReferenceLaw(robot, gravity_in_law=ctrl.manifest["gravity_in_law"])
    rng = np.random.default_rng(3)
    n = model.nv
    for _ in range(200):
        kw = dict(q=random_q(model, rng), qd=rng.normal(0, 1, n), q_d=random_q(model, rng), qd_d=rng.normal(0, 1, n),
                  qdd_d=rng.normal(0, 2, n), K_p=rng.uniform(0, 1000, n), K_d=rng.uniform(0, 60, n))
        assert rel_err(ctrl.law.approach_tau(**kw)["tau"], ref.approach_tau(**kw)) < TOL


def test_ft_wrench_and_forward_kinematics_equal_reference(shipped):
    robot, ctrl = shipped
    model, ref = robot.model, ReferenceLaw(robot)
    rng = np.random.default_rng(4)
    for _ in range(200):
        q, w_meas, theta = random_q(model, rng), rng.normal(0, 10, 6), rng.normal(0, 1, 10)
        assert rel_err(ctrl.law.ft_wrench(q=q, w_meas=w_meas, theta=theta)["w_S"], ref.ft_wrench(q, w_meas, theta)) < TOL
        fk, fk_ref = ctrl.law.forward_kinematics(q=q), ref.forward_kinematics(q)
        for key in ("x", "b_p_E"):
            assert rel_err(fk[key], fk_ref[key]) < TOL
        g, g_ref = ctrl.law.ft_gravity(q=q), ref.ft_gravity(q)
        for key in ("b_R_S", "s_g"):
            assert rel_err(g[key], g_ref[key]) < TOL


def test_casadi_backend_gives_the_same_law(model, ctrl):
    debug = load_controller(GEN, backend="casadi")
    rng = np.random.default_rng(5)
    for _ in range(20):
        kw = random_hic_inputs(model, rng)
        assert rel_err(ctrl.law.hic_tau(**kw)["tau"], debug.law.hic_tau(**kw)["tau"]) < 1e-13


def generate_variant(cfg, tmp_path, edit):
    """A config variant, generated and compiled in tmp_path: (robot, controller)."""
    import shutil

    from conftest import EXPORTER
    from hicgen.artifacts import ensure_primitives
    from hicgen.codegen.generate import generate
    from hicgen.robot import Robot

    shutil.copy(cfg.urdf, tmp_path / cfg.urdf.name)
    (tmp_path / "robot.toml").write_text(edit(cfg.path.read_text()))
    variant = Robot.load(tmp_path / "robot.toml")
    prims, key = ensure_primitives(variant, EXPORTER)
    generate(variant, prims, tmp_path / "gen", key)
    return variant, load_controller(tmp_path / "gen")


def test_tilted_and_shifted_table_equals_reference(cfg, model, tmp_path):
    """The configured table is level: a rotated, shifted ws catches any ws_R_b / b_R_ws mix-up."""
    cfg_t, ctrl_t = generate_variant(cfg, tmp_path, lambda t: t.replace(
        "position = [0.55, 0.0, 0.05]", "position = [0.45, -0.1, 0.12]").replace(
        "rpy = [0.0, 0.0, 0.0]", "rpy = [0.15, -0.25, 0.8]"))
    ref_t = ReferenceLaw(cfg_t, gravity_in_law=False)
    rng = np.random.default_rng(8)
    checked = 0
    for _ in range(150):
        kw = random_hic_inputs(model, rng)
        exp = ref_t.hic_tau(**kw)
        if np.linalg.cond(np.linalg.inv(exp["Lambda_S"])) > 1e7:
            continue
        out = ctrl_t.law.hic_tau(**kw)
        for key in ("tau", "x", "xd", "a_cmd", "ws_F"):
            assert rel_err(out[key], exp[key]) < TOL, key
        checked += 1
    assert checked > 100


def test_gravity_in_law_variant_equals_reference(cfg, model, tmp_path):
    """The config's switch: a robot that does not compensate gravity gets G(q) in the generated law."""
    cfg_g, ctrl_g = generate_variant(cfg, tmp_path, lambda t: t.replace(
        "gravity_compensated_by_robot = true", "gravity_compensated_by_robot = false"))
    assert ctrl_g.manifest["gravity_in_law"]
    ref_g = ReferenceLaw(cfg_g, gravity_in_law=True)
    rng = np.random.default_rng(6)
    for _ in range(100):
        kw = random_hic_inputs(model, rng)
        if np.linalg.cond(np.linalg.inv(ref_g.hic_tau(**kw)["Lambda_S"])) > 1e7:
            continue
        assert rel_err(ctrl_g.law.hic_tau(**kw)["tau"], ref_g.hic_tau(**kw)["tau"]) < TOL
        q, qd = kw["q"], kw["qd"]
        zero = np.zeros(model.nv)
        a_kw = dict(q=q, qd=qd, q_d=q, qd_d=zero, qdd_d=zero, K_p=zero, K_d=zero)
        assert rel_err(ctrl_g.law.approach_tau(**a_kw)["tau"], ref_g.approach_tau(**a_kw)) < TOL


def test_the_damped_law_equals_the_reference_into_a_singularity(shipped):
    """Every shipped robot, the config's pivot_min and mu_fallback, from q_home into the stretched arm
    (q = 0: J_S loses rank, the exact law divides by a zero pivot): the generated law stays finite,
    raises the short pivots (pivot_min < pivot_bound is seen) and equals the reference's contract."""
    robot, ctrl = shipped
    ref = ReferenceLaw(robot, gravity_in_law=ctrl.manifest["gravity_in_law"])
    params = ctrl.config_params()
    rng = np.random.default_rng(7)
    n, damped, worst = robot.n, 0, 0.0
    for k in range(13):
        t = 1.0 - (0.5 ** k if k < 12 else 0.0)      # ... geometric approach, then q = 0 exactly
        q = (1.0 - t) * np.asarray(robot.q_home)
        kw = random_hic_inputs(robot.model, rng, null_task=robot.cfg.null_space.task)
        kw.update(q=q, pivot_bound=params["pivot_min"][0], mu_fallback=params["mu_fallback"][0])
        out, exp = ctrl.law.hic_tau(**kw), ref.hic_tau(**kw)
        assert np.all(np.isfinite(out["tau"])), (k, out["tau"])
        if out["pivot_min"] < kw["pivot_bound"]:
            damped += 1
            assert exp["pivot_min"] < kw["pivot_bound"]
        worst = max(worst, rel_err(out["tau"], exp["tau"]))
    print(f"\n{ctrl.manifest['robot']}: damped states {damped} of 13, worst relative error {worst:.1e}")
    assert damped >= 1 and worst < 1e-6

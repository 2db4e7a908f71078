"""The force-loop gain design (hicgen.tasks.gain_design, docs/gain_design.md): the rule places the
model's poles at the target, respects its bounds, low-pass filters only a high payload-loop gain; at
the touch the identified k_e is within 20 % of the twin's independent measurement, the designed gains
give the target damping ratio on the twin's true stiffness and payload, and the force step response is
no less damped than the target (on the pad and on the seed's foam, every shipped robot); the seed's
gains on the pad fail the same check; every shipped robot's compliance c keeps c Lambda <= 1."""

import dataclasses

import numpy as np
import pytest

from conftest import ROOT, SHIPPED
from hicgen.ik import IKSolver
from hicgen.robot import Robot
from hicgen.sim import twin
from hicgen.sim.plant import PlantParams
from hicgen.tasks import gain_design as gd
from hicgen.tasks.drag_to_edge import drag_distance
from hicgen.tasks.experiment import RunSpec, run_one
from hicgen.tasks.geometry import Rz, scene_of_geometry
from hicgen.tasks.params import CalibrationParams
from hicgen.tasks.seed_scenarios import step_response
from hicgen.tasks.setup import Setup


def poles_of(K_f, B_f, k_e, m):
    """(w_n, zeta) from the roots of (1 + K_f m) s^2 + B_f s + K_f k_e (docs/law.md force loop + payload)."""
    s = np.roots([1.0 + K_f * m, B_f, K_f * k_e])[0]
    return abs(s), -s.real / abs(s)


def overshoot_pct(zeta):
    """Step overshoot of a second-order system of damping ratio zeta < 1 (%)."""
    return 100.0 * np.exp(-np.pi * zeta / np.sqrt(1.0 - zeta * zeta))


def test_rule_places_the_model_poles_and_respects_its_bounds():
    rng = np.random.default_rng(3)
    rule = gd.DesignRule()
    seen = set()
    for _ in range(300):
        k_e, m, Lam = 10 ** rng.uniform(2, 5), rng.uniform(0, 2), rng.uniform(0.5, 15)
        dt = rng.choice([1e-3, 1 / 300, 2e-3])
        d = gd.design(k_e, m, Lam, dt, rule)
        w, z = poles_of(d.K_f, d.B_f, k_e, m)
        assert abs(w - d.omega_n) <= 1e-9 * w and abs(z - rule.zeta) <= 1e-9
        assert d.omega_n <= rule.omega_max * (1 + 1e-12) and d.omega_n * dt <= rule.omega_dt * (1 + 1e-12)
        assert d.K_f * Lam <= rule.transmission * (1 + 1e-9)
        assert d.omega_n == pytest.approx(min(d.omega_bounds.values()))
        assert d.omega_n < np.sqrt(k_e / m) if m > 0 else True  # below the payload's own frequency on the contact
        assert (d.ft_cutoff_hz is not None) == (d.K_f * m >= rule.payload_loop)
        seen.add(d.binding)
    assert seen == {"max", "rate", "transmission"}


def test_a_high_payload_loop_gain_gets_the_filter():
    """A hand heavier than the arm's apparent mass: the design's K_f m reaches the bound, so the F/T
    reading is low-passed at the rule's cut-off; a light one keeps the configured filter (None)."""
    rule = gd.DesignRule(transmission=1.9)
    heavy = gd.design(500.0, 4.0, 1.0, 1e-3, rule)
    assert heavy.K_f_m >= rule.payload_loop and heavy.ft_cutoff_hz == rule.ft_cutoff_hz
    assert gd.design(500.0, 0.2, 5.0, 1e-3, rule).ft_cutoff_hz is None


def test_rule_refuses_bad_inputs_by_name():
    for kwargs, name in ((dict(k_e=0.0), "k_e"), (dict(k_e=np.nan), "k_e"), (dict(m=-1.0), "m"),
                         (dict(Lambda_n=0.0), "Lambda_n"), (dict(dt=0.0), "dt")):
        args = dict(k_e=1e4, m=0.5, Lambda_n=5.0, dt=1e-3) | kwargs
        with pytest.raises(ValueError, match=name):
            gd.design(**args)
    with pytest.raises(ValueError, match="design_zeta"):
        gd.DesignRule(zeta=0.0)
    from hicgen.tasks.params import DragToEdgeParams
    with pytest.raises(ValueError, match="identify_force"):  # both levels must stay below the pressing force
        gd.identification_phases(DragToEdgeParams(gain_design=True, F_des=3.0), None)


def test_level_stiffness_is_unbiased_under_encoder_noise_and_says_when_unresolved():
    """Two static levels 0.1 mm apart (1.5 N on a 1.5e4 N/m pad). With z noise of 1e-7 m both the
    fit through every sample and the levels' means find k_e. With 1e-4 m (the LWR4+'s z under 1e-4 rad
    of joint noise) the per-sample regression is biased toward zero by the noise in its regressor
    (it was how a q-noise campaign run came to k_e = -242 N/m and an exception); the means stay
    unbiased, and a press too short for the noise is reported unresolved instead of designed on."""
    k, n = 1.5e4, 150

    def press(sz, seed, n=n):
        rng = np.random.default_rng(seed)
        z0 = np.r_[np.full(n, 3.0e-3), np.full(n, 3.0e-3 - 1.5 / k)]
        F = 2.0 - k * (z0 - 3.0e-3) + rng.normal(0, 0.05, 2 * n)
        return z0 + rng.normal(0, sz, 2 * n), F

    z, F = press(1e-7, 0)
    fit = gd.level_stiffness(z[:n], F[:n], z[n:], F[n:])
    assert fit.resolved and fit.k_e == pytest.approx(k, rel=0.02) and fit.rel_se < 0.02
    ks, per_sample, resolved = [], [], 0
    for seed in range(200):
        z, F = press(1e-4, seed, n=3000)
        fit = gd.level_stiffness(z[:3000], F[:3000], z[3000:], F[3000:])
        ks.append(fit.k_e)
        resolved += fit.resolved
        per_sample.append(-np.polyfit(z, F, 1)[0])
    assert np.median(ks) == pytest.approx(k, rel=0.03) and resolved >= 190
    assert np.median(per_sample) < 0.5 * k  # the regression the design used before: attenuated
    z, F = press(4e-4, 1)
    fit = gd.level_stiffness(z[:n], F[:n], z[n:], F[n:])
    assert not fit.resolved and "unresolved" in fit.note and fit.rel_se > 0.2
    with pytest.raises(ValueError, match=">= 5"):
        gd.level_stiffness(z[:3], F[:3], z[n:], F[n:])


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_compliance_keeps_the_impedance_mass_above_the_arm(name):
    """c Lambda <= 1 on each axis over the task's contact poses (docs/gain_design.md): the impedance's
    apparent mass 1/c at least the hand's own (the seed's c = 1 put the UR5 at c Lambda = 5.4 and its
    normal force into a limit cycle)."""
    robot = Robot.load(ROOT / "hicgen/robots" / name / "robot.toml")
    g, p = robot.cfg.task.geometry, robot.cfg.task.drag
    c = np.asarray(robot.params["c"], float)
    ik = IKSolver(robot.model, robot.cfg.frames.end_effector, robot.ws)
    x0, y0, z = *g.object_xy_ws, g.object_top_z
    targets = [(x0 + u * drag_distance(g, p), y0, z) for u in np.linspace(0, 1, 4)]
    targets += [(x0 + g.wipe_radius * np.cos(a), y0 - g.wipe_radius + g.wipe_radius * np.sin(a), z)
                for a in np.linspace(0.0, 2 * np.pi, 6, endpoint=False)]
    for t in targets:
        q = ik.solve(t, Rz(g.tool_yaw), robot.q_home, np.random.default_rng(0))
        L = gd.apparent_mass(robot.model, robot.cfg.frames.end_effector, q, robot.ws.ws_R_b)
        assert c[:2].max() * np.linalg.eigvalsh(L[:2, :2]).max() <= 1.0, f"{name}: tangential c Lambda at ws {t}"
        assert c[2] * L[2, 2] <= 1.0, f"{name}: normal c Lambda = {c[2] * L[2, 2]:.2f} at ws {t}"


# --- on the twin ------------------------------------------------------------------------------------
_SETUPS: dict = {}


def step_run(name, env, design=True, controller=None):
    """drag_to_edge with a force set-point step 5 -> 8 -> 5 N, shortened, payload from the twin."""
    from hicgen import load_controller

    if name not in _SETUPS:
        cfg = Robot.load(ROOT / "hicgen/robots" / name / "robot.toml").cfg
        _SETUPS[name] = Setup.build(cfg, load_controller(ROOT / "generated" / name, config=cfg.path))
    setup = _SETUPS[name]
    g = setup.cfg.task.geometry
    scene = scene_of_geometry(g)
    if env == "foam":
        scene = dataclasses.replace(scene, foam_thickness=twin.FOAM.foam_thickness, contact_solref=twin.FOAM.contact_solref)
        setup = setup.with_geometry(dataclasses.replace(g, surface_layer=scene.foam_thickness))
    # press_time 0.8: on the foam the designed loop has w_n ~ 8 rad/s, settling 4 / (zeta w_n) ~ 0.7 s; at
    # 0.6 the steady window began 5.05 % short of F_des (the k_e of the level means, 0.1 % off the twin's)
    p = dataclasses.replace(setup.cfg.task.drag, gain_design=design, approach_time=2.0, descend_time=0.6,
                            press_time=0.8, hold_time=0.5, drag_time=2.0, F_step=8.0, step_time=1.5,
                            calibration=CalibrationParams(enabled=False))
    return setup, scene, p, run_one(setup, RunSpec("drag_to_edge", p, PlantParams(scene=scene), controller or {}, 0))


@pytest.mark.parametrize("env", ["pad", "foam"])
@pytest.mark.parametrize("name", SHIPPED)
def test_gains_designed_at_the_touch(name, env):
    setup, scene, p, o = step_run(name, env)
    assert o.passed, f"{name} on the {env}: failed {[(k, o.gates[k]['value']) for k in o.failed_gates]}"
    d = o.result.results["gain_design"]
    k_true = twin.measure_contact_stiffness(setup.cfg, scene, forces=(2.0, 4.0, 6.0, 8.0), settle_time=3.0)[0]
    assert d["k_e"] == pytest.approx(k_true, rel=0.2), f"{name} on the {env}: k_e {d['k_e']:.0f} vs {k_true:.0f}"
    m_true = o.view.static["payload_mass"]
    _, zeta = poles_of(d["K_f"], d["B_f"], k_true, m_true)
    assert zeta == pytest.approx(p.design_zeta, abs=0.05), f"{name} on the {env}: zeta {zeta:.3f} on the true k_e"
    # the twin's force step: no less damped than the target minus the tolerance, and settled in the step
    rec = [dataclasses.asdict(r) for r in o.result.records]
    resp = step_response(o.view.log, {"phases": rec}, "step up", p.F_step, p.F_des)
    assert resp["overshoot_pct"] <= overshoot_pct(p.design_zeta - 0.1), f"{name} on the {env}: {resp}"
    assert resp["settling_2pct_s"] is not None, f"{name} on the {env}: the force step never settles: {resp}"


def test_the_step_check_fails_the_seed_gains_on_the_pad():
    """The seed's K_f = 3, B_f = 45 (zeta 0.11 on the pad, K_f Lambda_n = 15): the same step check and
    the force gates fail, so the checks above can."""
    _, _, p, o = step_run("lwr4plus", "pad", design=False, controller={"K_f": [3.0] * 3, "B_f": [45.0] * 3})
    rec = [dataclasses.asdict(r) for r in o.result.records]
    resp = step_response(o.view.log, {"phases": rec}, "step up", p.F_step, p.F_des)
    assert resp["overshoot_pct"] > overshoot_pct(p.design_zeta - 0.1)
    assert not o.gates["force_error_max_pct"]["pass"]


def test_the_identification_press_guards_ignore_one_noisy_sample():
    """The two identification levels are reached on the mean of touch_samples readings, as the touch:
    under encoder noise a single spike ended 'identify press a' 1 ms after it began, so both levels
    were ~0.1 N apart and k_e unresolved. A sustained force fires within touch_samples."""
    from hicgen.tasks.params import DragToEdgeParams

    p = DragToEdgeParams(gain_design=True)
    press = next(ph for ph in gd.identification_phases(p, None) if ph.name == "identify press a")
    (guard,) = press.guards

    class Ctx:
        N = 0.0

        def normal_force(self):
            return self.N

    def first_fire(forces):
        ctx = Ctx()
        pred = guard.make(ctx)
        for k, n in enumerate(forces):
            ctx.N = n
            if pred(k * 1e-3, None, ctx):
                return k
        return None

    spike = [0.8] * 20 + [p.identify_force + 1.5] + [0.8] * 20
    assert first_fire(spike) is None
    held = [0.8] * 20 + [p.identify_force + 0.2] * 10
    assert first_fire(held) == 20 + p.touch_samples - 1


def test_an_identification_cut_short_keeps_the_gains_instead_of_raising():
    """A fault's reaction can end 'identify hold b' before it collected a sample (a Panda campaign run at
    1.9e-4 rad: KeyError 'identify_b', an exception the campaign counts as UNSAFE). The design then
    keeps the configured gains and says why; the second level's guard never fires on a missing level."""
    from hicgen.tasks.params import DragToEdgeParams

    phases = gd.identification_phases(DragToEdgeParams(gain_design=True), None)
    hold_b = next(ph for ph in phases if ph.name == "identify hold b")
    press_b = next(ph for ph in phases if ph.name == "identify press b")

    class Ctx:
        def __init__(self):
            self.vars, self.results, self.setup, self.rt = {"identify_a": [(0.003, 1.5)] * 50}, {}, None, None

        def normal_force(self):
            return 9.0

    ctx = Ctx()
    for hook in hold_b.on_exit:
        hook(ctx)
    d = ctx.results["gain_design"]
    assert d["resolved"] is False and "cut short" in d["note"] and ctx.vars["N_contact"] == 9.0
    empty = Ctx()
    empty.vars = {}
    (guard,) = press_b.guards
    pred = guard.make(empty)
    assert not any(pred(k * 1e-3, None, empty) for k in range(10))

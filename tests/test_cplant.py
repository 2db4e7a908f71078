"""The twin's C plumbing (hicgen/sim/cplant.c) gives the bits of the Python it replaces (hicgen/sim/twin.py):
the truth's head and the table normal on every contact class (the pad on the object, the pad on the table, link
capsules on the table, either geom order, no contact), both ways of reading contact forces (efc_force and
mj_contactForce), the physics steps, and a whole pressing run's log rows and states; the path is chosen by
HICGEN_PLANT and the library is content-addressed."""

import copy
import dataclasses

import mujoco
import numpy as np
import pytest

from conftest import GEN
from hicgen import load_controller
from hicgen.sim import cplant, twin
from hicgen.sim.perturb import Perturbation
from hicgen.sim.plant import TRUTH_SCALARS, PlantParams, TwinPlant
from hicgen.tasks.geometry import scene_of_geometry
from hicgen.tasks.runlog import RunLog
from hicgen.tasks.stepper import Stepper


def _plant(cfg, monkeypatch=None, path="c"):
    if monkeypatch is not None:
        monkeypatch.setenv("HICGEN_PLANT", path)
    return TwinPlant(cfg, PlantParams(scene=scene_of_geometry(cfg.task.geometry)))


def _python_head(plant, ids):
    """The head as the Python path computes it (TwinPlant.truth_parts with the given ids)."""
    ho, ht, ot, lt, ws_ho, ws_ht, normal = twin.contact_sums(plant.model, plant.data, ids)
    return np.array((plant.t, ho, ht, ot, lt) + ws_ho + ws_ht + plant._object_ws_tuple(*plant._obj_views)), normal


def _c_head(c):
    out = np.full(TRUTH_SCALARS, np.nan)
    normal = c.truth_head(0.0, out.ctypes.data)
    return out, normal


def _scramble(data, rng):
    """Random contact frames and constraint forces (negative ones too) in place: both paths read these arrays,
    and the scene's own frames are axis-aligned (a sum of products in another order would give the same bits)."""
    data.contact.frame[:] = rng.normal(size=data.contact.frame.shape)
    data.efc_force[:] = rng.normal(0.0, 5.0, data.efc_force.shape)


def _same_head(plant, model, data, ids, c, ws=None):
    """The C's head equals the Python's; ws: (ws_R_b, b_p_ws) the C was given, if not the plant's."""
    probe = copy.copy(plant)
    probe.model, probe.data = model, data
    if ws is not None:
        probe._ws_R_b, probe._b_p_ws = ws[0].tolist(), ws[1].tolist()
    probe._obj_views = (data.xpos[plant.obj], data.xmat[plant.obj])
    want, normal = _python_head(probe, ids)
    want[0] = 0.0
    got, got_normal = _c_head(c)
    assert got.tobytes() == want.tobytes(), got - want
    assert got_normal == normal and c.table_normal() == twin.table_normal_force(model, data, ids)


def _flipped(ids):
    """ids with every contact class's sign reversed: the branches of the other geom order (the frame's normal
    pointing at geom1), which the scene's geom ids do not produce."""
    flip = [[(-k if isinstance(k, float) else k) for k in row] for row in ids.pair_kind]
    return dataclasses.replace(ids, pair_kind=flip)


@pytest.fixture(scope="module")
def random_states(robot):
    """Arm configurations around home, each solved by mj_forward (contact forces from the constraint solve):
    link capsules and the pad on the table."""
    plant = TwinPlant(robot.cfg, PlantParams(scene=scene_of_geometry(robot.cfg.task.geometry)))
    rng = np.random.default_rng(0)
    return plant, [robot.q_home + rng.normal(0.0, 0.8, len(plant.qadr)) for _ in range(200)]


@pytest.mark.parametrize("cone", ["elliptic", "pyramidal"])
@pytest.mark.parametrize("flip", [False, True])
def test_the_truth_head_and_table_normal_equal_the_python_on_random_contacts(random_states, cone, flip):
    plant, qs = random_states
    model = copy.copy(plant.model)
    if cone == "pyramidal":  # contact forces through mj_contactForce (twin._Ids.efc_direct is False)
        model.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    data = mujoco.MjData(model)
    ids = twin._ids(model)
    assert ids.efc_direct == (cone == "elliptic")
    ids = _flipped(ids) if flip else ids
    # a ws frame of no shipped config (the shipped ones have zeros in their rotation: products that vanish)
    ws = (np.linalg.qr(np.random.default_rng(2).normal(size=(3, 3)))[0], np.array([0.3, -0.2, 0.1]))
    c = cplant.CPlant(model, data, ids, plant.obj, *ws)
    kinds, rng = set(), np.random.default_rng(1)
    for i, q in enumerate(qs):
        data.qpos[:] = plant.model.qpos0
        data.qpos[plant.qadr] = q
        a = model.jnt_qposadr[model.body_jntadr[plant.obj]]  # the object's x, y, yaw: moved and turned
        data.qpos[a:a + 3] += (*rng.normal(0.0, 0.05, 2), rng.uniform(-np.pi, np.pi))
        mujoco.mj_forward(model, data)
        for g1, g2 in data.contact.geom.tolist():
            k = ids.pair_kind[g1][g2]
            kinds.add("link" if isinstance(k, int) else k)
        _same_head(plant, model, data, ids, c, ws)
        if i % 2 and cone == "elliptic":  # (mj_contactForce recomputes the pyramid's forces from efc_force)
            _scramble(data, rng)
            _same_head(plant, model, data, ids, c, ws)
        if i % 7 == 0:  # a non-finite object pose: the yaw is math.atan2's NaN (+NaN), not libm's
            data.xmat[plant.obj, 3] = -np.nan  # a negative NaN: libm keeps its sign, math.atan2 does not
            _same_head(plant, model, data, ids, c, ws)
    assert "link" in kinds and ({-2.0} if flip else {2.0}) <= kinds  # the classes were exercised


@pytest.fixture(scope="module")
def pressing_pair(robot):
    """Two twins, the C path and the Python one, and one runtime pressing 5 N on the object from 2 mm above it:
    tick(plant) runs one control tick on either."""
    ctrl = load_controller(GEN)
    cfg = robot.cfg
    geo = cfg.task.geometry
    mp = pytest.MonkeyPatch()
    c_plant = _plant(cfg, mp, "c")
    py_plant = _plant(cfg, mp, "python")
    mp.undo()  # the path is decided at construction: the resets below keep it
    from hicgen.ik import IKSolver

    q0 = IKSolver(robot.model, cfg.frames.end_effector, robot.ws).solve(
        (*geo.object_xy_ws, geo.object_size[2] + geo.surface_layer + 0.002), np.eye(3), robot.q_home,
        np.random.default_rng(0))
    st = c_plant.static_truth()
    theta = np.r_[st["payload_mass"], st["payload_mass"] * st["payload_com"], st["sensor_bias"]]
    ref = np.r_[ctrl.law.forward_kinematics(q=q0)["x"], np.zeros(12), [0.0, 0.0, -5.0], [0.0, 0.0, 1.0]]
    steppers = {}
    for p in (c_plant, py_plant):
        p.reset(q0)
        steppers[id(p)] = Stepper(ctrl.runtime({**ctrl.config_params(), "theta_ft": theta}))
        steppers[id(p)].ref[:] = ref
    assert c_plant.c_truth and not py_plant.c_truth and py_plant._c is None
    return c_plant, py_plant, steppers


def test_a_pressing_run_logs_and_steps_the_same_bits_on_both_paths(pressing_pair):
    """1500 ticks down onto the object and pressing, through RunLog.record_plant_c and record_plant: the same
    rows, and the same MjData after every physics step."""
    c_plant, py_plant, steppers = pressing_pair
    n = len(c_plant.qadr)
    logs = {id(p): RunLog(n, tuple(p.bodies), capacity=64) for p in (c_plant, py_plant)}  # grows: re-based
    for k in range(1500):
        for p, rec in ((c_plant, "record_plant_c"), (py_plant, "record_plant")):
            s = steppers[id(p)]
            m = p.read()
            tau, st = s.hic(m.q, m.w_meas, s.ref)
            d = s.read()
            p.apply(tau)
            getattr(logs[id(p)], rec)(1, m, tau, st, d.latched, d.ws_F, d.x, s.ref, p)
            p.step()
        assert c_plant.data.qpos.tobytes() == py_plant.data.qpos.tobytes(), k
        assert c_plant.data.qvel.tobytes() == py_plant.data.qvel.tobytes(), k
        assert c_plant.model.dof_frictionloss.tobytes() == py_plant.model.dof_frictionloss.tobytes(), k
        if k % 100 == 99:  # the pad on the object, with scrambled frames and forces, on copies
            for flip in (False, True):
                m, d = copy.copy(c_plant.model), copy.copy(c_plant.data)
                _scramble(d, np.random.default_rng(k))
                ids = _flipped(twin._ids(m)) if flip else twin._ids(m)
                _same_head(c_plant, m, d, ids, cplant.CPlant(m, d, ids, c_plant.obj, c_plant.ws_R_b, c_plant.b_p_ws))
    a, b = logs[id(c_plant)], logs[id(py_plant)]
    assert a.rows[:a.k].tobytes() == b.rows[:b.k].tobytes()
    assert a.arrays().F_hand_object[-500:].min() > 1.0  # the pad-object terms were exercised


def test_physics_steps_in_c_equal_the_python_with_and_without_a_known_normal(pressing_pair):
    c_plant, _, _ = pressing_pair
    for normal in (None, twin.contact_forces(c_plant.model, c_plant.data).table_normal, float("nan"), -3.0):
        m1, m2 = copy.copy(c_plant.model), copy.copy(c_plant.model)
        d1, d2 = copy.copy(c_plant.data), copy.copy(c_plant.data)
        c = cplant.CPlant(m1, d1, twin._ids(m1), c_plant.obj, c_plant.ws_R_b, c_plant.b_p_ws)
        c.physics_steps(10, normal)
        twin.physics_steps(m2, d2, 10, normal)
        assert d1.ncon > 0 and d1.qpos.tobytes() == d2.qpos.tobytes() and d1.qvel.tobytes() == d2.qvel.tobytes()
        assert m1.dof_frictionloss.tobytes() == m2.dof_frictionloss.tobytes()


def test_the_path_is_chosen_by_hicgen_plant_and_a_typo_is_an_error(robot, monkeypatch):
    monkeypatch.setenv("HICGEN_PLANT", "C")
    with pytest.raises(ValueError, match="HICGEN_PLANT='C'"):
        _plant(robot.cfg)
    monkeypatch.delenv("HICGEN_PLANT")
    assert _plant(robot.cfg).c_truth


def test_a_tilted_table_is_refused_by_the_c_and_runs_the_python(robot, monkeypatch):
    plant = _plant(robot.cfg)
    ids = dataclasses.replace(twin._ids(plant.model), table_axes_world=False)
    with pytest.raises(ValueError, match="table's axes"):
        cplant.CPlant(plant.model, plant.data, ids, plant.obj, plant.ws_R_b, plant.b_p_ws)
    monkeypatch.setitem(twin._IDS, plant.model, ids)
    monkeypatch.setattr(twin, "_ids", lambda model: ids)
    plant.reset(robot.q_home)
    assert not plant.c_truth


def test_the_library_is_content_addressed(tmp_path, monkeypatch):
    """Another source (one comment more) is another key and its own library; the same source, the same key."""
    assert cplant.key() == cplant.key()
    src = tmp_path / "cplant.c"
    src.write_text(cplant.SOURCE.read_text() + "/* edited */\n")
    before = cplant.key()
    monkeypatch.setattr(cplant, "SOURCE", src)
    assert cplant.key() != before
    so = cplant.build(out_root=tmp_path)
    assert so.is_file() and so.parent.name == cplant.key()


def _run(cfg, monkeypatch, path, plant=None):
    from hicgen.tasks.experiment import RunSpec, run_one
    from hicgen.tasks.params import CalibrationParams, DragToEdgeParams
    from hicgen.tasks.setup import Setup

    quick = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.3, drag_time=1.5,
                             calibration=CalibrationParams(enabled=False))
    monkeypatch.setenv("HICGEN_PLANT", path)
    spec = RunSpec(params=quick, seed=2, plant=plant or PlantParams(scene=scene_of_geometry(cfg.task.geometry)))
    calls = {"fused": 0}
    original = TwinPlant.fused_tick

    def counted(self, stepper, log):
        f = original(self, stepper, log)
        calls["fused"] += f is not None
        return f

    monkeypatch.setattr(TwinPlant, "fused_tick", counted)
    armed = [h for h in spec.plant.perturbations if hasattr(h, "arm")]  # AfterPhase hooks, armed as campaign.py does

    def progress(rec):
        for h in armed:
            h.arm(rec)

    o = run_one(Setup.build(cfg, load_controller(GEN)), spec, progress)
    monkeypatch.undo()
    return o, calls["fused"]


def _same_run(a, b):
    la, lb = a.result.log, b.result.log
    assert la.k == lb.k and la.rows[:la.k].tobytes() == lb.rows[:lb.k].tobytes()
    assert [dataclasses.astuple(r) for r in a.result.records] == [dataclasses.astuple(r) for r in b.result.records]
    assert a.result.status == b.result.status and a.gates == b.gates
    assert a.plant.data.qpos.tobytes() == b.plant.data.qpos.tobytes()


def test_a_task_run_through_the_fused_tick_is_the_python_run_bit_for_bit(robot, monkeypatch):
    """The runner's fused tick (TwinPlant.fused_tick: the controller step to the physics steps in one C call) on
    a whole task, approach to drag, against the same run on the Python path: the same log rows, phase records,
    gates and final state."""
    c, n_fused = _run(robot.cfg, monkeypatch, "c")
    py, n_py = _run(robot.cfg, monkeypatch, "python")
    assert n_fused == len(c.result.records) and n_py == 0  # every phase of the one, none of the other fused
    _same_run(c, py)
    assert c.result.status == "completed" and c.result.log.arrays().F_hand_object.max() > 1.0


class _TorqueScale:
    """A perturbation on the torque (duck-typed, without the base class: it cannot say it acts on the torque)."""

    def on_reset(self, plant):
        pass

    def on_measure(self, plant, m):
        return m

    def on_apply(self, plant, tau):
        return 0.9 * np.asarray(tau)


@pytest.mark.parametrize("kind", ["measurement", "torque", "after_phase_torque", "after_phase_duck_torque"])
def test_a_perturbed_run_is_the_python_run_and_torque_hooks_are_not_fused(robot, monkeypatch, kind):
    """Hooks on the measurement run in plant.read, as on the Python path: those runs keep the fused tick (an
    armed F/T dropout included). A hook on the torque (on_apply) is Python inside the tick: those runs take the
    Python tick, also behind AfterPhase and when the hook does not say (duck-typed). Either way the run is the
    Python path's, bit for bit, and a torque hook changes the run (it acted)."""
    from hicgen.sim.perturb import FTBiasDrift, FTDropout, QGlitch
    from hicgen.tasks.faults import AfterPhase

    hooks = {"measurement": (QGlitch(t=2.5, joint=3, value=0.01), FTBiasDrift(rate=(0.5, 0, 0, 0, 0, 0)),
                             AfterPhase(FTDropout(t=0.0, duration=0.2, mode="frozen"), "touch", 0.3)),
             "torque": (QGlitch(t=2.5, joint=3, value=0.01), _TorqueScale()),
             "after_phase_torque": (AfterPhase(_ArmedScale(), "approach", 0.5),),
             "after_phase_duck_torque": (AfterPhase(_TorqueScale(), "approach", 0.5),)}[kind]
    plant = PlantParams(scene=scene_of_geometry(robot.cfg.task.geometry), perturbations=hooks)
    c, n_fused = _run(robot.cfg, monkeypatch, "c", plant)
    py, _ = _run(robot.cfg, monkeypatch, "python", plant)
    assert (n_fused == len(c.result.records)) if kind == "measurement" else n_fused == 0
    _same_run(c, py)
    if kind != "measurement":
        plain, _ = _run(robot.cfg, monkeypatch, "c")
        assert plain.result.log.rows[:plain.result.log.k].tobytes() != c.result.log.rows[:c.result.log.k].tobytes()
    if kind == "measurement":
        assert hooks[2].armed_at is not None  # the dropout was armed, so it acted in the run


class _ArmedScale(Perturbation):
    """A torque hook of the base class, armed by AfterPhase (its t): acts_on_torque from the base class."""

    t = float("inf")

    def on_apply(self, plant, tau):
        return np.asarray(tau) * (0.9 if plant.t >= self.t else 1.0)


def test_the_fused_tick_equals_the_python_tick_with_the_torque_clamped(pressing_pair):
    """TwinPlant.fused_tick against Stepper + apply + record_plant + step by hand, on approach and HIC ticks, with
    torque limits tight enough that the clamp acts (the log keeps the controller's torque, the plant gets the
    clamped one)."""
    c_plant, py_plant, steppers = pressing_pair
    n = len(c_plant.qadr)
    logs = {id(p): RunLog(n, tuple(p.bodies), capacity=16) for p in (c_plant, py_plant)}
    q_start = c_plant.data.qpos[c_plant.qadr].copy()
    for p in (c_plant, py_plant):  # joint 6 held at zero by a -0.0 / +0.0 pair: numpy's ties are the C's
        p.tau_lo, p.tau_hi = np.r_[np.full(n - 1, -4.0), -0.0], np.r_[np.full(n - 1, 4.0), 0.0]
        assert steppers[id(p)].rt.approach_start(q_start, q_start + 0.05, 0.5) == 0
    fused = c_plant.fused_tick(steppers[id(c_plant)], logs[id(c_plant)])
    clamped = 0
    for k in range(600):
        hic = k >= 300
        m = c_plant.read()
        s = steppers[id(c_plant)]
        if hic:
            s.fast.w[:] = m.w_meas
        s.fast.q[:] = m.q
        fused(hic, 3)
        p, s = py_plant, steppers[id(py_plant)]
        m = p.read()
        tau, st = s.hic(m.q, m.w_meas, s.ref) if hic else s.approach(m.q)
        d = s.read()
        p.apply(tau)
        logs[id(p)].record_plant(3, m, tau, st, d.latched, d.ws_F, d.x, s.ref, p)
        p.step()
        clamped += not np.array_equal(tau, p.tau)
        assert c_plant.data.qpos.tobytes() == py_plant.data.qpos.tobytes(), k
        assert c_plant.tau.tobytes() == py_plant.tau.tobytes() and c_plant.t == py_plant.t, k
    a, b = logs[id(c_plant)], logs[id(py_plant)]
    assert a.rows[:a.k].tobytes() == b.rows[:b.k].tobytes()
    assert clamped > 50


def test_the_fused_tick_refuses_a_log_of_another_layout_and_a_stale_tick(pressing_pair, monkeypatch):
    c_plant, _, steppers = pressing_pair
    with pytest.raises(AssertionError, match="log row"):
        c_plant.fused_tick(steppers[id(c_plant)], RunLog(len(c_plant.qadr), (), capacity=4))
    log = RunLog(len(c_plant.qadr), tuple(c_plant.bodies), capacity=4)
    swapped = dict(log.offsets)  # the same width, two columns of the same size in the other order
    swapped["ws_F"], swapped["F_hand_object_ws"] = log.offsets["F_hand_object_ws"], log.offsets["ws_F"]
    monkeypatch.setattr(log, "offsets", dict(sorted(swapped.items(), key=lambda kv: kv[1])))
    with pytest.raises(AssertionError, match="log row"):
        c_plant.fused_tick(steppers[id(c_plant)], log)
    monkeypatch.undo()
    plant = _plant(c_plant.cfg)
    tick = plant.fused_tick(Stepper(load_controller(GEN).runtime()), RunLog(len(plant.qadr), tuple(plant.bodies)))
    plant.reset(plant.data.qpos[plant.qadr].copy())
    with pytest.raises(RuntimeError, match="reset after"):
        tick(False, 0)


def test_the_fused_tick_refuses_a_runtime_of_another_abi(pressing_pair, monkeypatch):
    """hicgen_tick calls the runtime's step functions by their ABI-4 signatures: another ABI is an error, not a
    call with the wrong arguments."""
    c_plant, _, steppers = pressing_pair
    fast = steppers[id(c_plant)].fast
    monkeypatch.setitem(fast.handles, "abi", cplant.RUNTIME_ABI + 1)
    with pytest.raises(ValueError, match="runtime ABI"):
        c_plant.fused_tick(steppers[id(c_plant)], RunLog(len(c_plant.qadr), tuple(c_plant.bodies), capacity=4))


def test_a_mujoco_error_in_the_c_raises_as_the_bindings_do_and_the_process_lives(robot):
    """An arena too small for the contacts: mujoco.mj_step raises mujoco.FatalError on the Python path; the C
    path raises the same (MuJoCo's default handler would end the process), with MuJoCo's message, and restores
    MuJoCo's error handler. Through TwinPlant.step on both paths."""
    import ctypes

    scene = scene_of_geometry(robot.cfg.task.geometry)
    spec = twin.build_spec(robot.cfg, scene, robot.cfg.gravity_compensated_by_robot)
    spec.memory = 4000
    small = spec.compile()
    mujoco_lib = ctypes.CDLL(str(cplant.mujoco_lib()))
    handler = ctypes.c_void_p.in_dll(mujoco_lib, "mju_user_error")
    before = handler.value
    errors = {}
    for path in ("c", "python"):
        mp = pytest.MonkeyPatch()
        mp.setenv("HICGEN_PLANT", path)
        plant = TwinPlant(robot.cfg, PlantParams(scene=scene))
        mp.undo()
        plant._model0 = small
        plant.reset(robot.q_home)
        assert plant.c_truth == (path == "c")
        plant.data.qpos[plant.qadr] = robot.q_home + np.random.default_rng(0).normal(0.0, 0.8, len(plant.qadr))
        with pytest.raises(mujoco.FatalError, match="mj_stackAlloc") as e:
            for _ in range(20):
                plant.step()
        errors[path] = (plant.k, str(e.value).splitlines()[0])
    assert errors["c"][0] == errors["python"][0] and errors["python"][1] in errors["c"][1]
    assert handler.value == before


def test_models_the_c_would_read_otherwise_are_refused(robot):
    """cplant.refusal names why the C does not apply (TwinPlant then runs the Python path): geom gaps (contacts
    outside the constraint set), a tilted table, another object body."""
    plant = _plant(robot.cfg)
    ids = twin._ids(plant.model)
    assert cplant.refusal(plant.model, ids, plant.obj) is None
    gap = copy.copy(plant.model)
    gap.geom_gap[0] = 0.01
    assert "gap" in cplant.refusal(gap, twin._ids(gap), plant.obj)
    assert "axes" in cplant.refusal(plant.model, dataclasses.replace(ids, table_axes_world=False), plant.obj)
    assert "body" in cplant.refusal(plant.model, ids, plant.obj + 1)


@pytest.mark.parametrize("name", ["lwr4plus", "panda", "ur5"])
def test_the_runtime_functions_hicgen_tick_calls_have_the_signatures_it_calls_them_with(name):
    """hicgen_tick calls <P>_step_hic(c, q, w, ref, tau), <P>_step_approach(c, q, w or NULL, tau) and
    <P>_get_diagnostics(c, d) through pointers (cplant.c's typedefs): the generated headers declare exactly those,
    at the ABI cplant.py checks, so a changed signature fails here before a run calls it wrongly."""
    import json
    import re

    from conftest import ROOT

    gen = ROOT / "generated" / name
    header = " ".join((gen / f"{name}.h").read_text().split())
    q, P = r"\[\d+\]", re.escape(name)
    assert re.search(rf"uint32_t {P}_step_hic\({P}_controller \*c, const double q{q}, const double w_meas\[6\], "
                     rf"const {P}_hic_ref \*ref, double tau{q}\);", header)
    assert re.search(rf"uint32_t {P}_step_approach\({P}_controller \*c, const double q{q}, const double \*w_meas, "
                     rf"double tau{q}\);", header)
    assert re.search(rf"void {P}_get_diagnostics\(const {P}_controller \*c, {P}_diagnostics \*d\);", header)
    assert json.loads((gen / "manifest.json").read_text())["abi_version"] == cplant.RUNTIME_ABI


def test_the_tick_refuses_joint_counts_that_disagree(pressing_pair):
    """hicgen_tick copies n values from the runtime's buffers and reads n limits: a count that is not the runtime's,
    the model's actuators' and the limits' is an error before any copy."""
    c_plant, _, steppers = pressing_pair
    n, fast = len(c_plant.qadr), steppers[id(c_plant)].fast
    args = (c_plant.decimation, c_plant.e_body, list(c_plant.bodies.values()))
    with pytest.raises(ValueError, match="joints"):
        c_plant._c.tick_function(fast, n - 1, c_plant.qadr[:-1], c_plant.tau_lo[:-1], c_plant.tau_hi[:-1], *args)
    with pytest.raises(ValueError, match="joints"):
        c_plant._c.tick_function(fast, n, c_plant.qadr, c_plant.tau_lo[:-1], c_plant.tau_hi, *args)
    tick, ta = c_plant._c.tick_function(fast, n, c_plant.qadr, c_plant.tau_lo, c_plant.tau_hi, *args)
    assert len(ta) == n


@pytest.mark.parametrize("which", ["physics_steps", "truth_head", "table_normal", "tick"])
def test_the_c_functions_hold_their_plant(robot, which):
    """The functions a CPlant hands out pass raw addresses of its model, data and tables: each holds the CPlant,
    so those stay alive as long as the function does (a reset of the TwinPlant drops its own reference)."""
    import gc
    import weakref

    plant = _plant(robot.cfg)
    c = plant._c
    if which == "tick":
        fn, _ = c.tick_function(Stepper(load_controller(GEN).runtime()).fast, len(plant.qadr), plant.qadr,
                                plant.tau_lo, plant.tau_hi, plant.decimation, plant.e_body, list(plant.bodies.values()))
    else:
        fn = getattr(c, which)
    alive, data = weakref.ref(c), weakref.ref(c.data)
    del c  # from here only fn holds the CPlant (its own attributes hold it in a cycle, which gc collects)
    plant.reset(robot.q_home)
    gc.collect()
    assert alive() is not None and data() is not None
    if which == "physics_steps":
        fn(2)
    elif which == "truth_head":
        out = np.zeros(TRUTH_SCALARS)
        fn(0.0, out.ctypes.data)
        assert np.isfinite(out).all()
    elif which == "table_normal":
        assert np.isfinite(fn())
    del fn
    gc.collect()
    assert alive() is None

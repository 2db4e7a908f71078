"""The plant a task runs on (docs/architecture.md, plant contract): what a robot gives its controller
(Measurement), what only a simulator knows (Truth), the Plant protocol, and TwinPlant, the MuJoCo twin
as one Plant: FRI joint-impedance emulation (K_j = 0, the robot adds G itself when the config says so),
the F/T sensor model, perturbation hooks, and a zero-order hold of the torque between control ticks."""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Protocol, Sequence

import mujoco
import numpy as np

from hicgen.config import ConfigError, RobotConfig
from hicgen.sim import cplant, perturb, twin
from hicgen.sim.sensor import FTSensor, SensorParams


@dataclasses.dataclass(frozen=True)
class Measurement:
    """What the robot's controller receives each control tick."""

    t: float              # s
    q: np.ndarray         # (n) joint positions (rad), as the encoders report them
    w_meas: np.ndarray    # (6) raw F/T reading, S axes, hand on sensor, with bias (N, Nm)


@dataclasses.dataclass(frozen=True)
class Truth:
    """Ground truth of the plant at a control tick (gates and plots use only this)."""

    t: float
    q: np.ndarray                   # (n) true joint positions
    qd: np.ndarray                  # (n) true joint velocities
    tau_applied: np.ndarray         # (n) torque applied over the next hold (after hooks and limits)
    b_p_E: np.ndarray               # (3) E in the base
    b_R_E: np.ndarray               # (3, 3)
    b_p_bodies: dict[str, np.ndarray]  # config field (e.g. "null_space_position") -> body origin in b
    contact: twin.ContactForces
    object_ws: np.ndarray           # (4) object centre x, y, z in ws and its yaw about z_ws
    w_true: np.ndarray              # (6) noise- and bias-free hand-on-sensor wrench, S axes


class Plant(Protocol):
    control_dt: float

    def reset(self, q0) -> None: ...
    def read(self) -> Measurement: ...
    def apply(self, tau) -> None: ...
    def step(self) -> None: ...
    def truth(self) -> Truth: ...


@dataclasses.dataclass(frozen=True)
class PlantParams:
    """The twin's true plant: rate, scene, sensor, noise seed and the perturbations it suffers."""

    control_hz: float = 1000.0
    scene: twin.SceneParams = twin.SceneParams()
    sensor: SensorParams = SensorParams()
    seed: int = 0
    perturbations: Sequence = ()


# Links the truth tracks besides E, {log key: config field}: the elbow task's position frame, for the
# link clearance gate (docs/law.md: its altitude is held above the hand); absent from the config, not tracked.
TRACKED_FRAMES = {"null_space_position": "null_space.position_frame"}


def truth_columns(n: int, bodies: Sequence[str]) -> dict[str, tuple[int, ...]]:
    """A Truth as flat log columns, name -> per-tick shape in row order (hicgen.tasks.runlog): first what is
    computed per tick (t, the contact forces F_*, the ws force vectors, object_ws), then what MjData holds
    (q_true, b_p_E, b_R_E row-major, b_p_<tracked link>): TwinPlant.truth_parts gives each part in one go.
    (Truth's qd, tau_applied and w_true are not logged: no gate or plot reads them.)"""
    cols = {"t": (), "F_hand_object": (), "F_hand_table": (), "F_object_table": (), "F_links_table": (),
            "F_hand_object_ws": (3,), "F_hand_table_ws": (3,), "object_ws": (4,),
            "q_true": (n,), "b_p_E": (3,), "b_R_E": (3, 3)}
    cols.update({f"b_p_{b}": (3,) for b in bodies})
    return cols


TRUTH_SCALARS = 15  # t, 4 normal forces, 2 x 3 ws force components, object_ws: the per-tick computed head


_NAN3 = np.full(3, np.nan)


def flatten_truth(truth: Truth, bodies: Sequence[str], out: np.ndarray) -> None:
    """Write a Truth into out (truth_columns order), for any Plant's Truth."""
    c = truth.contact
    out[0:5] = (truth.t, c.hand_object, c.hand_table, c.object_table, c.links_table)
    parts = [c.hand_object_ws, getattr(c, "hand_table_ws", _NAN3), truth.object_ws, truth.q, truth.b_p_E,
             np.asarray(truth.b_R_E).ravel(), *(truth.b_p_bodies[b] for b in bodies)]
    np.concatenate(parts, out=out[5:])


def config_field(cfg: RobotConfig, field: str):
    """The value of a dotted config field ("frames.end_effector", "null_space.position_frame")."""
    obj = cfg
    for part in field.split("."):
        obj = getattr(obj, part)
    return obj


def tracked_fields(cfg: RobotConfig, tracked=TRACKED_FRAMES) -> dict[str, str]:
    return {k: f for k, f in tracked.items() if config_field(cfg, f)}


def resolve_body(model: mujoco.MjModel, cfg: RobotConfig, field: str) -> int:
    """Body id of the link named by the dotted config field; ConfigError naming the field if the
    name is a joint or no link (a joint name used to give id -1 and a gate measured the object)."""
    name = config_field(cfg, field)
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if bid < 0:
        what = "a joint, not a link" if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0 \
            else "not a link (MuJoCo body)"
        raise ConfigError(f"{cfg.path}: field '{field}' is {name!r}, which is {what} of "
                          f"{cfg.urdf.name}; the plant's truth and the gates need a link there")
    return bid


class TwinPlant:
    """The MuJoCo twin as a Plant; every id it reads is resolved once here, every MjData array it reads is
    bound once per reset (a view: mj_step updates it in place)."""

    def __init__(self, cfg: RobotConfig, params: PlantParams = PlantParams(),
                 tracked: dict[str, str] = TRACKED_FRAMES):
        self.cfg, self.p = cfg, params
        self._model0 = twin.build_model(cfg, params.scene, robot_gravcomp=cfg.gravity_compensated_by_robot)
        self.model = self._model0
        ratio = 1.0 / (params.control_hz * self.model.opt.timestep)
        self.decimation = int(round(ratio))
        if self.decimation < 1 or abs(ratio - self.decimation) > 1e-9:
            raise ValueError(f"control period 1/{params.control_hz} s is not a multiple of the physics step "
                             f"{self.model.opt.timestep} s (SceneParams.timestep)")
        self.control_dt = 1.0 / params.control_hz
        self.data = mujoco.MjData(self.model)
        self.qadr, self.dofadr = twin.joint_qpos_adr(self.model), twin.joint_dof_adr(self.model)
        self.f_adr, self.t_adr = twin.ft_sensor_adr(self.model)
        self.obj = twin.object_body_id(self.model)
        self.e_body = resolve_body(self.model, cfg, "frames.end_effector")
        self.bodies = {key: resolve_body(self.model, cfg, f) for key, f in tracked_fields(cfg, tracked).items()}
        self._gather = np.array([self.e_body, self.obj, *self.bodies.values()])
        self.ws_R_b = twin.b_R_ws(cfg).T
        self.b_p_ws = np.asarray(cfg.frames.b_p_ws, float)
        self.tau_lo, self.tau_hi = self.model.actuator_ctrlrange[:, 0].copy(), self.model.actuator_ctrlrange[:, 1].copy()
        self._ft = slice(self.f_adr.start, self.t_adr.stop) if self.t_adr.start == self.f_adr.stop else None
        self._ws_R_b, self._b_p_ws = self.ws_R_b.tolist(), self.b_p_ws.tolist()
        n = len(self.qadr)  # the robot's joints are the model's first qpos/dof entries: slices, not gathers
        self._qs = slice(int(self.qadr[0]), int(self.qadr[0]) + n) if np.array_equal(
            self.qadr, np.arange(self.qadr[0], self.qadr[0] + n)) else self.qadr
        self._vs = slice(int(self.dofadr[0]), int(self.dofadr[0]) + n) if np.array_equal(
            self.dofadr, np.arange(self.dofadr[0], self.dofadr[0] + n)) else self.dofadr
        self.perturbations = tuple(params.perturbations)
        self._use_c = cplant.enabled()  # decided once per plant (HICGEN_PLANT), applied at each reset
        self.reset(np.zeros(len(self.qadr)))

    # --- Plant ---------------------------------------------------------------------------------
    def reset(self, q0) -> None:
        """A fresh copy of the compiled model (perturbations may change the true plant in on_reset),
        the robot at rest at q0, the sensor and the noise seed restarted."""
        self.model = copy.copy(self._model0)
        self.data = mujoco.MjData(self.model)
        d = self.data
        self._qpos, self._qvel, self._ctrl, self._sens = d.qpos, d.qvel, d.ctrl, d.sensordata
        self._xpos, self._xmat = d.xpos, d.xmat
        # live views (rows; mj_step updates them in place): the object's pose (object_ws), the F/T reading, q
        self._obj_views = (d.xpos[self.obj], d.xmat[self.obj])
        self._ft_view = None if self._ft is None else d.sensordata[self._ft]  # force and torque adjacent
        self._q_view = d.qpos[self._qs] if isinstance(self._qs, slice) else None
        # the MjData part of truth_parts, after its computed head: q (a view when the joints are a slice), E's
        # position and rotation, the tracked links
        self._truth_views = ((d.qpos[self._qs],) if isinstance(self._qs, slice) else ()) + (
            d.xpos[self.e_body], d.xmat[self.e_body], *(d.xpos[bid] for bid in self.bodies.values()))
        self._ids = twin._ids(self.model)
        # the physics steps and the truth's head in C (hicgen/sim/cplant.c, the same bits as the Python below)
        # where it applies (cplant.refusal: e.g. a table whose axes are the world's); HICGEN_PLANT=python at the
        # plant's construction: the Python throughout
        self._c = cplant.CPlant(self.model, d, self._ids, self.obj, self.ws_R_b, self.b_p_ws) \
            if self._use_c and cplant.refusal(self.model, self._ids, self.obj) is None else None
        self.c_truth = self._c is not None
        self.data.qpos[self.qadr] = q0
        mujoco.mj_forward(self.model, self.data)
        self.k = 0
        self.t = 0.0
        self._table_normal: float | None = None  # of the current state, when a truth was taken
        self.rng = np.random.default_rng(self.p.seed)
        self.sensor = FTSensor(self.p.sensor, self.rng, self.control_dt)
        self.tau = np.zeros(len(self.qadr))
        self.w_true = self._w_true()
        for pert in self.perturbations:
            pert.on_reset(self)
        mujoco.mj_forward(self.model, self.data)

    def read(self) -> Measurement:
        self.w_true = self._w_true()
        q = self._q_view.copy() if self._q_view is not None else self._qpos[self._qs]
        m = Measurement(self.t, q, self.sensor.read(self.w_true))
        for pert in self.perturbations:
            m = pert.on_measure(self, m)
        return m

    def apply(self, tau) -> None:
        for pert in self.perturbations:
            tau = pert.on_apply(self, tau)
        self.tau = np.minimum(np.maximum(tau, self.tau_lo), self.tau_hi)
        self._ctrl[:] = self.tau

    def fused_tick(self, stepper, log):
        """tick(hic, phase) for hicgen.tasks.runner: the controller step of stepper (its runtime's buffers hold the
        measurement and the reference), the torque applied, log's next row (RunLog.record_plant_c's) and step(),
        in one call of C (hicgen/sim/cplant.c's hicgen_tick), the same bits; None where that does not apply (the
        Python path, or a perturbation acting on the torque: its on_apply hook is Python; those on the measurement
        run in read(), as on the Python path)."""
        if self._c is None or any(perturb.acts_on_torque(p) for p in self.perturbations):
            return None
        n = len(self.qadr)
        # the row hicgen_tick writes: [phase, status, latched, the truth's head, q, tau, ws_F, x, ref, q_true, b_p_E,
        # b_R_E, b_p_<tracked>...]: the log's columns must be these, in this order, of these sizes
        sizes = dict(phase=1, status=1, latched=1, t=1, F_hand_object=1, F_hand_table=1, F_object_table=1,
                     F_links_table=1, F_hand_object_ws=3, F_hand_table_ws=3, object_ws=4, q=n, tau=n, ws_F=3, x=6,
                     ref=24, q_true=n, b_p_E=3, b_R_E=9, **{f"b_p_{b}": 3 for b in self.bodies})
        got = [(name, b - a) for name, (a, b) in log.offsets.items()]
        if got != list(sizes.items()) or log.width != sum(sizes.values()):
            raise AssertionError(f"fused_tick: the log row {got} is not the one hicgen_tick writes {list(sizes.items())}")
        c = self._c
        fn, ta = c.tick_function(stepper.fast, n, self.qadr, self.tau_lo, self.tau_hi, self.decimation, self.e_body,
                                 list(self.bodies.values()))
        row = log.row_address

        def tick(hic: bool, phase: int) -> None:
            if self._c is not c:  # a reset made a new model and data: this tick's addresses are the old ones
                raise RuntimeError("TwinPlant.fused_tick: the plant was reset after this tick was made")
            fn(hic, phase, self.t, row())
            self.tau, self._table_normal = ta, None  # tau: the array the C writes (Truth takes a copy)
            self.k += 1
            self.t = self.k * self.control_dt
        return tick

    def step(self) -> None:
        # the first physics step reuses the table's normal force of the truth taken at this state, if any
        normal, self._table_normal = self._table_normal, None
        if self._c is not None:
            self._c.physics_steps(self.decimation, normal)
        else:
            twin.physics_steps(self.model, self.data, self.decimation, normal, self._ids)
        self.k += 1
        self.t = self.k * self.control_dt

    def truth(self) -> Truth:
        d = self.data
        P = self._xpos[self._gather]  # one copy: E, the object, the tracked links
        R_E = self._xmat[self.e_body].reshape(3, 3).copy()
        c = twin.contact_forces(self.model, d)
        self._table_normal = c.table_normal
        return Truth(self.t, self._qpos[self._qs].copy(), self._qvel[self._vs].copy(), self.tau.copy(), P[0], R_E,
                     {f: P[2 + i] for i, f in enumerate(self.bodies)}, c,
                     self._object_ws(P[1], self._xmat[self.obj]), self.w_true)

    # --- twin extras (not in the protocol: what a simulator also knows) --------------------------
    def truth_parts(self) -> tuple[tuple, tuple]:
        """The truth as a log row takes it (truth_columns order), without building the Truth: its computed head
        (TRUTH_SCALARS floats: t, the contact forces, object_ws) and the MjData views bound at reset (q, E's
        pose, the tracked links) it continues with; takes the contact forces' table normal for the next step."""
        ho, ht, ot, lt, ws_ho, ws_ht, self._table_normal = twin.contact_sums(self.model, self.data, self._ids)
        head = (self.t, ho, ht, ot, lt) + ws_ho + ws_ht + self._object_ws_tuple(*self._obj_views)
        return head, self._truth_views if isinstance(self._qs, slice) else (self._qpos[self._qs], *self._truth_views)

    def write_truth_head(self, address: int) -> tuple:
        """truth_parts() with its computed head written by the C (c_truth: hicgen/sim/cplant.c) to the
        TRUTH_SCALARS float64s at address (a log row's); returns the MjData views that follow it."""
        self._table_normal = self._c.truth_head(self.t, address)
        return self._truth_views if isinstance(self._qs, slice) else (self._qpos[self._qs], *self._truth_views)

    def write_truth(self, out: np.ndarray) -> None:
        """flatten_truth(self.truth(), ...) without building the Truth, from truth_parts();
        tests/test_plant_fast_path.py checks the two agree bit for bit."""
        head, views = self.truth_parts()
        out[0:TRUTH_SCALARS] = head
        np.concatenate(views, out=out[TRUTH_SCALARS:])

    def _w_true(self) -> np.ndarray:
        if self._ft_view is not None:  # force and torque adjacent in sensordata: one negated view
            return np.negative(self._ft_view)
        s = self._sens
        return twin.ft_reading_to_w_meas(s[self.f_adr], s[self.t_adr])

    def object_ws(self) -> np.ndarray:
        """Object centre in ws and its yaw about z_ws."""
        return self._object_ws(self.data.xpos[self.obj], self.data.xmat[self.obj])

    def _object_ws(self, b_p, b_R_flat) -> np.ndarray:
        return np.array(self._object_ws_tuple(b_p, b_R_flat))

    def _object_ws_tuple(self, b_p, b_R_flat) -> tuple:
        """ws position and yaw from a base position and a row-major rotation (plain floats: numpy costs
        more than the arithmetic on 3-vectors)."""
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = self._ws_R_b
        px, py, pz = b_p.tolist()
        bx, by, bz = self._b_p_ws
        px, py, pz = px - bx, py - by, pz - bz
        m = b_R_flat.tolist()  # row-major: the object's x axis is (m[0], m[3], m[6])
        cx, cy = r00 * m[0] + r01 * m[3] + r02 * m[6], r10 * m[0] + r11 * m[3] + r12 * m[6]
        return (r00 * px + r01 * py + r02 * pz, r10 * px + r11 * py + r12 * pz, r20 * px + r21 * py + r22 * pz,
                math.atan2(cy, cx))

    def snapshot(self) -> np.ndarray:
        """The full MuJoCo qpos (pictures)."""
        return self.data.qpos.copy()

    def static_truth(self) -> dict:
        """What the gates need beyond Truth: the true payload past S (mass, CoM in S axes), the true
        table top and edge in ws, the object size and the sensor's true bias."""
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        site = m.site(twin.FT_SITE)
        body = int(site.bodyid[0])
        R = d.site_xmat[site.id].reshape(3, 3)
        table = m.geom(twin.TABLE_GEOM)
        centre = self.ws_R_b @ (d.geom_xpos[table.id] - self.b_p_ws)
        obj = m.geom(twin.OBJECT_GEOM)
        return dict(payload_mass=float(m.body_subtreemass[body]),
                    payload_com=R.T @ (d.subtree_com[body] - d.site_xpos[site.id]),
                    table_top_z_ws=float(centre[2] + table.size[2]), table_edge_x_ws=float(centre[0] + table.size[0]),
                    object_size=2.0 * np.array(obj.size), sensor_bias=np.asarray(self.p.sensor.bias, float))

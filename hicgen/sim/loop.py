"""The closed loop: MuJoCo physics, FRI joint-impedance emulation (K_j = 0, the robot adds G itself),
and the generated controller called through its compiled library at the control rate with a
zero-order hold in between. The controller sees only q and the F/T reading, like on the robot."""

from __future__ import annotations

import dataclasses
from collections import defaultdict

import mujoco
import numpy as np

from hicgen.config import RobotConfig
from hicgen.controller import Controller
from hicgen.sim import twin
from hicgen.sim.sensor import FTSensor, SensorParams


@dataclasses.dataclass(frozen=True)
class LoopParams:
    control_hz: float = 1000.0
    scene: twin.SceneParams = twin.SceneParams()
    sensor: SensorParams = SensorParams()
    seed: int = 0
    controller: dict = dataclasses.field(default_factory=dict)  # runtime parameter overrides
    base_params: dict | None = None  # the runtime parameters before overrides (default: the config's now)


def _config_params(ctrl: Controller) -> dict:
    try:
        return ctrl.config_params()
    except FileNotFoundError:
        return ctrl.default_params()


class Simulation:
    """One robot + scene + controller runtime; `run(duration, policy)` steps it and logs every tick."""

    def __init__(self, cfg: RobotConfig, ctrl: Controller, params: LoopParams = LoopParams()):
        self.cfg, self.ctrl, self.p = cfg, ctrl, params
        # FRI emulation: the robot compensates the gravity of the whole arm and hand itself.
        self.model = twin.build_model(cfg, params.scene, robot_gravcomp=cfg.gravity_compensated_by_robot)
        self.data = mujoco.MjData(self.model)
        self.qadr, self.dofadr = twin.joint_qpos_adr(self.model), twin.joint_dof_adr(self.model)
        self.f_adr, self.t_adr = twin.ft_sensor_adr(self.model)
        ratio = 1.0 / (params.control_hz * self.model.opt.timestep)
        self.decimation = int(round(ratio))
        if self.decimation < 1 or abs(ratio - self.decimation) > 1e-9:
            raise ValueError(f"control period 1/{params.control_hz} s is not a multiple of the physics step "
                             f"{self.model.opt.timestep} s")
        self.rng = np.random.default_rng(params.seed)
        self.sensor = FTSensor(params.sensor, self.rng, 1.0 / params.control_hz)
        base = params.base_params if params.base_params is not None else _config_params(ctrl)
        self.runtime = ctrl.runtime({**base, **params.controller, "dt": [1.0 / params.control_hz]})
        self.obj = twin.object_body_id(self.model)
        gid = lambda g: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, g)  # noqa: E731
        self.pad = {gid(g) for g in twin.PAD_CONTACT_GEOMS}
        self.obj_geom, self.table_geom = gid(twin.OBJECT_GEOM), gid(twin.TABLE_GEOM)
        self.l4 = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY,
                                    cfg.null_space.position_frame or cfg.frames.sensor)
        self.log: dict[str, list] = defaultdict(list)
        self.t = 0.0
        self.phase = ""
        self.phases: list[dict] = []
        self.snapshots: dict[str, np.ndarray] = {}  # qpos at the end of each phase (pictures)

    # --- state ---------------------------------------------------------------------------------
    def set_q(self, q) -> None:
        self.data.qpos[self.qadr] = q
        self.data.qvel[self.dofadr] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def q(self) -> np.ndarray:
        return self.data.qpos[self.qadr].copy()

    def w_meas(self) -> np.ndarray:
        """The sensor's reading: MuJoCo's hand-on-sensor wrench + bias + noise (+ low-pass)."""
        true = twin.ft_reading_to_w_meas(self.data.sensordata[self.f_adr], self.data.sensordata[self.t_adr])
        return self.sensor.read(true)

    def contact_normal_force(self) -> float:
        """True normal force between the hand pad and the object (N, >= 0), from MuJoCo's contacts."""
        total, f = 0.0, np.zeros(6)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if (c.geom1 in self.pad and c.geom2 == self.obj_geom) or (c.geom2 in self.pad and c.geom1 == self.obj_geom):
                mujoco.mj_contactForce(self.model, self.data, i, f)
                total += f[0]
        return total

    def object_pose_ws(self) -> np.ndarray:
        """Object centre in ws and its yaw."""
        R = twin.b_R_ws(self.cfg)
        p = R.T @ (self.data.xpos[self.obj] - np.asarray(self.cfg.frames.b_p_ws))
        m = (R.T @ self.data.xmat[self.obj].reshape(3, 3))
        return np.r_[p, np.arctan2(m[1, 0], m[0, 0])]

    # --- loop ----------------------------------------------------------------------------------
    def run(self, duration: float, policy, phase: str) -> None:
        """Step `duration` seconds; policy(sim, t_phase, q, w_meas) -> (tau, status, ref) at each tick."""
        dt = 1.0 / self.p.control_hz
        n = int(round(duration / dt))
        start = self.t
        self.phases.append(dict(name=phase, t_start=start, t_end=start + n * dt))
        for k in range(n):
            q, w = self.q(), self.w_meas()
            tau, status, ref = policy(self, k * dt, q, w)
            self.data.ctrl[:] = tau
            self._record(phase, q, w, tau, status, ref)
            for _ in range(self.decimation):
                twin.physics_step(self.model, self.data)  # table friction from the actual normal force
            self.t = start + (k + 1) * dt
        self.snapshots[phase] = self.data.qpos.copy()

    def _record(self, phase, q, w, tau, status, ref) -> None:
        d = self.runtime.diagnostics()
        log = self.log
        log["t"].append(self.t)
        log["phase"].append(phase)
        log["q"].append(q)
        log["tau"].append(np.array(tau))
        log["status"].append(status)
        log["latched"].append(d["latched"])
        log["w_meas"].append(w)
        log["x"].append(self.ctrl.law.forward_kinematics(q=q)["x"])
        log["ws_F"].append(d["ws_F"])
        log["s"].append(d["s"])
        log["F_contact"].append(self.contact_normal_force())
        log["object"].append(self.object_pose_ws())
        log["b_p_L4"].append(self.data.xpos[self.l4].copy())
        ref = ref or {}
        log["x_des"].append(np.asarray(ref.get("x_des", np.full(6, np.nan)), float))
        log["F_des"].append(np.asarray(ref.get("F_des", np.full(3, np.nan)), float))

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: (np.array(v) if k != "phase" else np.array(v, dtype=object)) for k, v in self.log.items()}

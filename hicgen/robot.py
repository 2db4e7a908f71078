"""One Robot: the validated config, the imported serial-chain URDF, the Pinocchio models of the whole
robot and of the arm up to the sensor, frame ids, limits, and the table frame ws. Built once and
passed down; every check that needs the model is made here (errors name the file and the field)."""

from __future__ import annotations

import dataclasses
import hashlib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from hicgen import runtime_spec, urdf_import
from hicgen.config import ConfigError, RobotConfig, check_bounds, load_robot_config

G0 = 9.81  # m/s^2, the world's gravity along -z_world
_BUILT: dict[int, tuple] = {}  # Robot.of: id(cfg) -> (cfg, Robot)


def rpy_to_R(rpy) -> np.ndarray:
    """URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return np.array(pin.rpy.rpyToMatrix(np.asarray(rpy, dtype=float)))


@dataclasses.dataclass(frozen=True)
class Workspace:
    """The table frame ws: z up the table normal, origin on the table top, constant pose in the base:
    b_p = b_p_ws + b_R_ws ws_p. The one implementation (law, reference, tasks and gates use it)."""

    b_R_ws: np.ndarray
    b_p_ws: np.ndarray

    @classmethod
    def from_config(cls, cfg: RobotConfig) -> "Workspace":
        return cls(rpy_to_R(cfg.frames.ws.rpy), np.array(cfg.frames.ws.position, dtype=float))

    @property
    def ws_R_b(self) -> np.ndarray:
        return self.b_R_ws.T

    def to_b(self, ws_p) -> np.ndarray:
        """Base coordinates of ws points (3) or (N, 3)."""
        return self.b_p_ws + np.asarray(ws_p, float) @ self.b_R_ws.T

    def from_b(self, b_p) -> np.ndarray:
        """ws coordinates of base points (3) or (N, 3)."""
        return (np.asarray(b_p, float) - self.b_p_ws) @ self.b_R_ws

    def pose_to_b(self, ws_p, ws_R) -> pin.SE3:
        return pin.SE3(self.b_R_ws @ np.asarray(ws_R, dtype=float), self.to_b(ws_p))


class Robot:
    """The configured robot. `Robot.load(path)` or `Robot(cfg)`."""

    def __init__(self, cfg: RobotConfig):
        self.cfg = cfg
        if cfg.sensor_spec is None:  # S must then be a link of the vendor file: say which field names it
            try:
                links = {link.get("name") for link in ET.parse(cfg.urdf).getroot().findall("link")}
            except ET.ParseError as exc:
                raise ConfigError(f"{cfg.urdf}: not a valid URDF: {exc}") from None
            if cfg.frames.sensor not in links:
                raise ConfigError(f"{cfg.path}: field 'frames.sensor': frame {cfg.frames.sensor!r} not found in "
                                  f"{cfg.urdf.name} (or add a [sensor] table to create it)")
        try:
            self.imported = urdf_import.import_urdf(cfg.urdf, cfg.import_spec, cfg.sensor_spec, cfg.tool_spec,
                                                    cfg.frames.sensor)
        except urdf_import.URDFImportError as exc:
            raise ConfigError(f"{cfg.path}: {exc}") from None
        self.urdf_text = self.imported.text
        self.model = self._build(self.urdf_text, cfg.urdf)
        self.data = self.model.createData()
        self.n = self.model.nv
        self.joint_names = tuple(self.model.names[1:])
        self._check_frames()
        self.payload_links = self._payload_links()
        self.arm_urdf_text = self._arm_urdf()
        self.arm_model = self._build(self.arm_urdf_text, cfg.urdf)
        for m in (self.model, self.arm_model):
            m.gravity.linear = self.gravity_b
        self.q_lower = np.array(self.model.lowerPositionLimit)
        self.q_upper = np.array(self.model.upperPositionLimit)
        self._check_revolute_limits()
        self.qd_limit = np.array(self.model.velocityLimit)
        self.torque_limits = self._torque_limits()
        self.q_home = self._vector(cfg.q_home, "robot.q_home", default=0.5 * (self.q_lower + self.q_upper))
        self.ws = Workspace.from_config(cfg)
        self.frame_id = {name: self.model.getFrameId(name) for name in cfg.exported_frames()}
        self.params = self._params()

    @classmethod
    def load(cls, path: str | Path) -> "Robot":
        return cls(load_robot_config(path))

    @classmethod
    def of(cls, cfg: RobotConfig) -> "Robot":
        """The Robot of a config object, built once per object (the scene and the IK take a config)."""
        hit = _BUILT.get(id(cfg))
        if hit is None or hit[0] is not cfg:
            hit = _BUILT[id(cfg)] = (cfg, cls(cfg))
        return hit[1]

    # ---------------------------------------------------------------------------- model
    @staticmethod
    def _build(text: str, where: Path) -> pin.Model:
        try:
            model = pin.buildModelFromXML(text)
        except Exception as exc:  # pinocchio raises ValueError/RuntimeError depending on the failure
            raise ConfigError(f"{where}: not a valid URDF: {exc}") from None
        bad = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nq != 1 or model.joints[j].nv != 1]
        if bad or model.nv == 0:
            raise ConfigError(f"{where}: hicgen needs a serial chain of revolute/prismatic joints; "
                              + (f"joint(s) {', '.join(bad)} are not 1-DoF" if bad else "the model has no moving joint"))
        return model

    @property
    def gravity_b(self) -> np.ndarray:
        """World gravity in base axes: b_R_world (0, 0, -g0), from the configured mount."""
        return rpy_to_R(self.cfg.mount.rpy).T @ np.array([0.0, 0.0, -G0])

    def _check_frames(self) -> None:
        cfg, m = self.cfg, self.model
        root = m.frames[1].name if len(m.frames) > 1 else ""
        if cfg.frames.base != root:
            raise ConfigError(f"{cfg.path}: field 'frames.base' is {cfg.frames.base!r}, but the root link of "
                              f"{cfg.urdf.name} is {root!r}")
        fields = {"frames.sensor": cfg.frames.sensor, "frames.end_effector": cfg.frames.end_effector}
        if cfg.null_space.task == "elbow":
            fields.update({"null_space.position_frame": cfg.null_space.position_frame,
                           "null_space.attitude_frame": cfg.null_space.attitude_frame})
        links = {f.name for f in m.frames if f.type == pin.FrameType.BODY}
        for field, name in fields.items():
            if not m.existFrame(name):
                raise ConfigError(f"{cfg.path}: field '{field}': frame {name!r} not found in {cfg.urdf.name}")
            if name not in links:
                raise ConfigError(f"{cfg.path}: field '{field}': {name!r} is a joint of {cfg.urdf.name}, "
                                  f"a link is needed")
        # the sensor and E must move with the last joint (E rigidly attached to S's body)
        jS = m.frames[m.getFrameId(cfg.frames.sensor)].parentJoint
        jE = m.frames[m.getFrameId(cfg.frames.end_effector)].parentJoint
        if jS != m.njoints - 1 or jE != jS:
            raise ConfigError(f"{cfg.path}: fields 'frames.sensor' and 'frames.end_effector' must be links "
                              f"rigidly attached past the last joint {m.names[m.njoints - 1]!r}")

    def _payload_links(self) -> list[str]:
        """The S link and its descendants: the payload the F/T sensor senses (environment, in HIC terms)."""
        root = ET.fromstring(self.urdf_text)
        children: dict[str, list[str]] = {}
        for joint in root.findall("joint"):
            children.setdefault(joint.find("parent").get("link"), []).append(joint.find("child").get("link"))
        out, stack = [], [self.cfg.frames.sensor]
        while stack:
            link = stack.pop()
            out.append(link)
            stack += children.get(link, [])
        return out

    def _arm_urdf(self) -> str:
        """The URDF with the inertias past S removed: the arm up to the sensor, whose dynamics the HIC
        law inverts (the payload's weight and inertia reach the arm through the measured wrench)."""
        root = ET.fromstring(self.urdf_text)
        payload = set(self.payload_links)
        for link in root.findall("link"):
            if link.get("name") in payload:
                for inertial in link.findall("inertial"):
                    link.remove(inertial)
        return ET.tostring(root, encoding="unicode")

    def model_hash(self) -> str:
        """sha256 of what determines the exported primitives: both URDF texts and the gravity vector."""
        h = hashlib.sha256()
        for part in (self.urdf_text, self.arm_urdf_text, repr(tuple(float(g) for g in self.gravity_b))):
            h.update(part.encode())
            h.update(b"\0")
        return h.hexdigest()

    # ---------------------------------------------------------------------------- limits, params
    # The generated sin and cos reduce their argument exactly up to 1e6 rad and take it as 0 beyond
    # (hicgen/symbolic/elementary.py); the runtime brakes beyond the limits (JOINT_LIMIT), so a revolute
    # joint's limits must be finite and well inside that range.
    REVOLUTE_LIMIT_MAX = 1.0e5

    def _check_revolute_limits(self) -> None:
        for j in range(1, self.model.njoints):
            kind = self.model.joints[j].shortname()
            if not kind.startswith("JointModelR"):
                continue
            i = self.model.joints[j].idx_q
            lo, hi = self.q_lower[i], self.q_upper[i]
            if not (np.isfinite(lo) and np.isfinite(hi) and max(abs(lo), abs(hi)) <= self.REVOLUTE_LIMIT_MAX):
                raise ConfigError(f"{self.cfg.urdf}: revolute joint {self.model.names[j]!r} has limits [{lo:g}, {hi:g}] rad; "
                                  f"they must be finite and within +-{self.REVOLUTE_LIMIT_MAX:g} rad (the generated "
                                  f"sin/cos are exact below 1e6 rad, and the runtime brakes beyond the limits)")

    def _vector(self, value, field: str, default=None) -> np.ndarray:
        if value is None:
            return np.asarray(default, dtype=float)
        if len(value) != self.n:
            raise ConfigError(f"{self.cfg.path}: field '{field}' must have {self.n} numbers (one per joint: "
                              f"{', '.join(self.joint_names)}), got {len(value)}")
        return np.asarray(value, dtype=float)

    def _torque_limits(self) -> np.ndarray:
        if self.cfg.torque_limits is not None:
            return self._vector(self.cfg.torque_limits, "robot.torque_limits")
        effort = np.array(self.model.effortLimit)
        bad = [self.joint_names[i] for i in range(self.n) if not effort[i] > 0.0]
        if bad:
            raise ConfigError(f"{self.cfg.path}: field 'robot.torque_limits' is not set and the URDF gives no "
                              f"effort limit for joint(s) {', '.join(bad)}")
        return effort

    def model_bound(self, name: str) -> np.ndarray:
        """A per-joint bound named in hicgen.runtime_spec (q_lower, q_upper, qd_limit, torque_limits)."""
        return {"q_lower": self.q_lower, "q_upper": self.q_upper, "qd_limit": self.qd_limit,
                "torque_limits": self.torque_limits}[name]

    def _robot_default(self, name: str) -> np.ndarray:
        if name == "joint_viscous":
            return self.viscous_compensation()
        if name == "c":
            return self.compliance_default()
        return {"tau_max": self.torque_limits, "q_min": self.q_lower, "q_max": self.q_upper, "qd_max": self.qd_limit,
                "null_q": self.q_home}[name]

    def apparent_mass_ws(self, q) -> np.ndarray:
        """Lambda_v = (J_v B^-1 J_v^T)^-1 of E's translation at q (whole robot), in ws axes (kg)."""
        m, d = self.model, self.model.createData()
        fid = m.getFrameId(self.cfg.frames.end_effector)
        J = pin.computeFrameJacobian(m, d, np.asarray(q, float), fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        B = pin.crba(m, d, np.asarray(q, float))
        B = np.triu(B) + np.triu(B, 1).T
        R = self.ws.ws_R_b
        return R @ np.linalg.inv(J @ np.linalg.solve(B, J.T)) @ R.T

    def compliance_default(self, kappa: float = 0.7) -> np.ndarray:
        """c = min(1, kappa / Lambda) per axis at q_home (x, y: the largest apparent mass in the table
        plane): on a stuck contact each sample corrects a force error by c Lambda, stable below 2, no
        ringing below 1; kappa = 0.7 leaves room for the task's other poses (docs/gain_design.md)."""
        L = self.apparent_mass_ws(self.q_home)
        t = kappa / float(np.linalg.eigvalsh(L[:2, :2]).max())
        return np.minimum(1.0, np.array([t, t, kappa / L[2, 2]]))

    def viscous_compensation(self, kappa: float = 0.5) -> np.ndarray:
        """The URDF's joint damping b, compensated where a one-sample-old velocity can do it stably:
        b dt <= kappa M_ii(q_home) (the discrete loop's gain per sample); elsewhere 0 (the damping stays
        passive in the plant, which is safe). Which joints are left out is in self.notes."""
        b = np.array([self.imported.dynamics.get(j, (0.0, 0.0))[0] for j in self.joint_names])
        dt = float(self.cfg.controller.get("dt", (1e-3,))[0])
        M = pin.crba(self.model, self.model.createData(), self.q_home)
        out = np.where(b * dt <= kappa * np.diag(M), b, 0.0)
        self.notes = tuple(getattr(self, "notes", ())) + tuple(
            f"joint {j!r}: URDF damping {b[i]:g} Nms/rad is not compensated (b dt / M_ii = {b[i] * dt / M[i, i]:.2g} > "
            f"{kappa}: a one-sample-old velocity would make it unstable); the plant keeps it as passive damping"
            for i, j in enumerate(self.joint_names) if out[i] != b[i])
        return out

    def _params(self) -> dict[str, np.ndarray]:
        """Every runtime parameter of this robot's controller: the config's [controller] values (a single
        number for a per-joint parameter applies to every joint), the model's limits where the config is
        silent, theta_ft = 0 (uncalibrated). Checked against the spec's bounds, model bounds included."""
        out = {}
        for p in runtime_spec.params_for(self.cfg.null_space.task):
            field = f"controller.{p.name}"
            if p.origin == "calibration":
                value = np.zeros(p.length(self.n))
            elif p.name in self.cfg.controller:
                value = np.asarray(self.cfg.controller[p.name], dtype=float)
                if p.size == "n":
                    value = np.full(self.n, value[0]) if value.size == 1 else self._vector(value, field)
            else:
                value = np.asarray(self._robot_default(p.name), dtype=float)
            check_bounds(p, value, lambda msg, f=field: ConfigError(f"{self.cfg.path}: field '{f}' {msg}"),
                         self.model_bound)
            out[p.name] = value
        for c in runtime_spec.CONSTRAINTS:
            if c.param in out and not c.check(out):
                raise ConfigError(f"{self.cfg.path}: field 'controller.{c.param}' violates a constraint: {c.doc}")
        return out

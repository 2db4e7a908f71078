"""The seed's task in simulation: F/T calibration -> approach -> touch -> press -> drag until the thin
object overhangs the table edge -> lift, with the metrics and gates that say whether it worked."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from hicgen.config import RobotConfig
from hicgen.controller import Controller
from hicgen.ft_calibration import PayloadCalibration
from hicgen.model import load_model
from hicgen.sim import twin
from hicgen.sim.ik import solve_ik
from hicgen.sim.loop import LoopParams, Simulation


def smooth5(r):
    """Quintic time scaling 10 r^3 - 15 r^4 + 6 r^5 and its derivatives in r (seed: pose trajectories)."""
    r = np.clip(r, 0.0, 1.0)
    return r**3 * (10 - 15 * r + 6 * r**2), 30 * r**2 * (1 - r) ** 2, 60 * r * (1 - 3 * r + 2 * r**2)


def smooth3(r):
    """Cubic smooth step 3 r^2 - 2 r^3 (seed: force trajectories)."""
    r = np.clip(r, 0.0, 1.0)
    return r**2 * (3 - 2 * r)


@dataclasses.dataclass(frozen=True)
class TaskParams:
    F_des: float = 5.0               # normal force magnitude pressed on the object (N)
    damage_factor: float = 1.5       # the force must never exceed damage_factor * F_des after the first transient
    overhang: float = 0.05           # how far the object must stick out of the table edge (m)
    drag_time: float = 5.0           # quintic drag duration (s), as the seed's pose trajectories
    drag_margin: float = 0.005       # extra drag distance for slip under the pad (m)
    hover: float = 0.03              # approach target above the object top (m)
    approach_time: float = 3.0
    descend_time: float = 1.0        # position-controlled descent from the hover pose (s)
    touch_clearance: float = 0.004   # height above the object top where z switches to force control (m)
    press_time: float = 1.0          # cubic force ramp, after the selection ramp (s)
    settle_time: float = 0.5         # after the expected contact time, before the press hold (s)
    hold_time: float = 1.0
    lift: float = 0.05
    calibration_poses: int = 8
    calibration_height: float = 0.25  # E above the table during calibration (m)
    calibration_move: float = 1.0
    calibration_settle: float = 0.4
    calibration_samples: int = 101   # readings averaged per pose (seed: 101)
    F_step: float | None = None      # optional force set-point step (N) after the press hold, and back
    step_time: float = 1.5


# Offsets of the last three (wrist) joints from the calibration centre pose: tilts of S in several directions.
_CAL_OFFSETS = [(0, 0, 0), (0, 0.6, 0), (0, -0.6, 0), (0.8, 0.5, 1.2), (-0.8, 0.5, -1.2), (1.2, -0.5, 0.6),
                (-1.2, -0.5, 2.0), (0, 0.9, -1.5), (0.5, -0.9, -0.8), (-0.4, 0.3, 2.6)]


class Task:
    """Runs the whole task on one Simulation and collects the phase results."""

    def __init__(self, cfg: RobotConfig, ctrl: Controller, task: TaskParams = TaskParams(),
                 loop: LoopParams = LoopParams()):
        self.cfg, self.ctrl, self.tp = cfg, ctrl, task
        self.sim = Simulation(cfg, ctrl, loop)
        self.scene = loop.scene
        self.model = load_model(cfg)
        self.rng = np.random.default_rng(10_000 + loop.seed)
        self.results: dict = {}
        self.obj_xy = np.asarray(self.scene.object_xy_ws, float)
        self.z_top = self.scene.object_size[2] + self.scene.foam_thickness  # contact surface, ws

    # --- helpers ---------------------------------------------------------------------------------
    def _x(self, q) -> np.ndarray:
        return self.ctrl.law.forward_kinematics(q=q)["x"]

    def _joint_move(self, q_f, T: float, hold: float, phase: str, on_tick=None) -> None:
        rt = self.sim.runtime
        q0 = self.sim.q()
        T = self._move_time(q0, q_f, T)
        st = rt.approach_start(q0, q_f, T)
        if st:
            raise RuntimeError(f"approach_start refused: {self.ctrl.decode_status(st)}")

        def policy(sim, t, q, w):
            tau, status = rt.step_approach(q)
            if on_tick:
                on_tick(t, q, w)
            return tau, status, None

        self.sim.run(T + hold, policy, phase)

    def _move_time(self, q0, q_f, T: float) -> float:
        """T, or longer so that the quintic's peak speed 1.875 |dq| / T stays under 80 % of qd_max."""
        qd_max = self.sim.runtime.params["qd_max"]
        return max(T, float(np.max(1.875 * np.abs(np.asarray(q_f) - np.asarray(q0)) / (0.8 * qd_max))))

    def _hic(self, duration: float, ref_of_t, phase: str) -> None:
        rt = self.sim.runtime

        def policy(sim, t, q, w):
            ref = ref_of_t(t)
            tau, status = rt.step_hic(q, w, **ref)
            return tau, status, ref

        self.sim.run(duration, policy, phase)

    # --- phases ----------------------------------------------------------------------------------
    def calibrate(self) -> None:
        """n static poses by joint moves, readings averaged per pose, 10-parameter least squares."""
        tp = self.tp
        centre = np.r_[self.obj_xy, tp.calibration_height]
        q_c = solve_ik(self.cfg, centre, np.eye(3), self.sim.q(), self.rng)
        cal = PayloadCalibration(self.cfg)
        data = self.model.createData()
        table_z = self.cfg.frames.b_p_ws[2]
        poses = []
        for d4, d5, d6 in _CAL_OFFSETS[: tp.calibration_poses]:
            q = q_c.copy()
            q[-3:] += (d4, d5, d6)  # the wrist: the last three joints
            q = np.clip(q, self.model.lowerPositionLimit + 0.05, self.model.upperPositionLimit - 0.05)
            pin.framesForwardKinematics(self.model, data, q)
            if min(data.oMf[self.model.getFrameId(f)].translation[2] for f in
                   (self.cfg.frames.end_effector, self.cfg.frames.sensor)) < table_z + 0.08:
                continue
            poses.append(q)
        for i, q in enumerate(poses):
            samples = []
            n = tp.calibration_samples
            dt = 1.0 / self.sim.p.control_hz
            hold = tp.calibration_settle + n * dt

            T = self._move_time(self.sim.q(), q, tp.calibration_move)

            def on_tick(t, q_meas, w, samples=samples, T=T):
                if t >= T + tp.calibration_settle - 1e-9 and len(samples) < n:
                    samples.append((q_meas, w))

            self._joint_move(q, T, hold, f"calibration {i}", on_tick)
            qs, ws = zip(*samples)
            cal.add(np.mean(qs, axis=0), np.mean(ws, axis=0))
        est = cal.solve()
        m_true, c_true = self.payload_truth()
        self.results["calibration"] = dict(
            poses=len(poses), mass=est.mass, mass_true=m_true, mass_error_rel=abs(est.mass - m_true) / m_true,
            com=est.com.tolist(), com_true=c_true.tolist(), com_error=float(np.linalg.norm(est.com - c_true)),
            bias=est.bias.tolist(), bias_true=list(self.sim.p.sensor.bias),
            residual_rms=est.residual_rms.tolist(), condition=est.condition)
        st = self.sim.runtime.set_params(theta_ft=est.theta)
        if st:
            raise RuntimeError(f"payload estimate refused by the controller: {self.ctrl.decode_status(st)}")

    def payload_truth(self) -> tuple[float, np.ndarray]:
        """Mass and CoM (S axes) of the hand subtree of the twin: what the calibration should find."""
        m = self.sim.model
        site = m.site(twin.FT_SITE)
        body = site.bodyid[0]
        mass = float(m.body_subtreemass[body])
        d = self.sim.data
        com_world = d.subtree_com[body]
        R = d.site_xmat[site.id].reshape(3, 3)
        return mass, R.T @ (com_world - d.site_xpos[site.id])

    def approach(self) -> None:
        """IK above the object (seeds, joint limits), quintic joint trajectory, joint-space inverse dynamics."""
        tp = self.tp
        target = np.r_[self.obj_xy, self.z_top + tp.hover]
        q_f = solve_ik(self.cfg, target, np.eye(3), self.sim.q(), self.rng)
        self._joint_move(q_f, tp.approach_time, 0.5, "approach")
        x = self._x(self.sim.q())
        self.results["approach"] = dict(target=target.tolist(), position_error=float(np.linalg.norm(x[:3] - target)),
                                        attitude_error=float(np.max(np.abs(np.angle(np.exp(1j * x[3:]))))))

    def contact_and_drag(self) -> None:
        tp, rt = self.tp, self.sim.runtime
        x0 = self._x(self.sim.q())
        x_hold = np.r_[x0[:3], 0.0, 0.0, 0.0]
        still = dict(xd_des=np.zeros(6), xdd_des=np.zeros(6))
        pos = np.zeros(3)
        self._hic(0.3, lambda t: dict(x_des=x_hold, F_des=np.zeros(3), s=pos, **still), "hic hold")

        # descend: position control down to a small clearance above the object top.
        z0, z1 = x_hold[2], self.z_top + tp.touch_clearance

        def descend(t):
            sc, sd, sdd = smooth5(t / tp.descend_time)
            x, xd, xdd = x_hold.copy(), np.zeros(6), np.zeros(6)
            x[2] = z0 + (z1 - z0) * sc
            xd[2], xdd[2] = (z1 - z0) * sd / tp.descend_time, (z1 - z0) * sdd / tp.descend_time**2
            return dict(x_des=x, xd_des=xd, xdd_des=xdd, F_des=np.zeros(3), s=pos)

        self._hic(tp.descend_time + 0.2, descend, "descend")

        # touch (the seed's contact phase): z switches to direct force control (s ramps, so the torque
        # does not jump) and F_des rises with a cubic smooth step; the hand closes the clearance at
        # K_f |F_des| / B_f and meets the object under force control, never under a stiff position loop.
        x_touch = descend(tp.descend_time)["x_des"]
        F_end = -tp.F_des
        force = np.r_[0.0, 0.0, 1.0]
        s_ramp = 1.0 / rt.params["s_rate"][0]
        v_close = rt.params["K_f"][2] * tp.F_des / rt.params["B_f"][2]
        t_touch = s_ramp + tp.press_time + tp.touch_clearance / v_close + tp.settle_time

        def touch(t):
            F = F_end * smooth3(t / (s_ramp + tp.press_time))
            return dict(x_des=x_touch, F_des=np.r_[0.0, 0.0, F], s=force, **still)

        self._hic(t_touch, touch, "touch")
        self._hic(tp.hold_time, lambda t: dict(x_des=x_touch, F_des=np.r_[0.0, 0.0, F_end], s=force, **still),
                  "press")
        if tp.F_step is not None:  # the seed's force set-point scenario: a step up and back
            for name, F in (("step up", -tp.F_step), ("step back", F_end)):
                self._hic(tp.step_time, lambda t, F=F: dict(x_des=x_touch, F_des=np.r_[0.0, 0.0, F], s=force, **still),
                          name)

        # drag along +x_ws until the object's far edge is past the table edge by `overhang`.
        obj0 = self.sim.object_pose_ws()
        far_edge = obj0[0] + self.scene.object_size[0] / 2
        distance = twin.table_edge_x_ws(self.scene) + tp.overhang - far_edge + tp.drag_margin
        x_start = np.r_[x_touch[:2], x_touch[2], 0.0, 0.0, 0.0]

        def drag(t):
            sc, sd, sdd = smooth5(t / tp.drag_time)
            x, xd, xdd = x_start.copy(), np.zeros(6), np.zeros(6)
            x[0] += distance * sc
            xd[0], xdd[0] = distance * sd / tp.drag_time, distance * sdd / tp.drag_time**2
            return dict(x_des=x, xd_des=xd, xdd_des=xdd, F_des=np.r_[0.0, 0.0, F_end], s=force)

        self._hic(tp.drag_time + tp.hold_time, drag, "drag")
        x_end = drag(tp.drag_time)["x_des"]
        self.results["drag"] = dict(distance=distance, object_start=obj0.tolist())

        # release: force down to a light touch, back to position control at the current height, lift.
        F_light = -0.5

        def unload(t):
            F = F_end + (F_light - F_end) * smooth3(t / 0.5)
            return dict(x_des=x_end, F_des=np.r_[0.0, 0.0, F], s=force, **still)

        self._hic(0.6, unload, "unload")
        z_now = float(rt.diagnostics()["x"][2])
        x_lift0 = np.r_[x_end[:2], z_now, 0.0, 0.0, 0.0]

        def lift(t):
            t_up = t - s_ramp
            sc, sd, sdd = smooth5(t_up / 1.0)
            x, xd, xdd = x_lift0.copy(), np.zeros(6), np.zeros(6)
            if t_up > 0:
                x[2] += tp.lift * sc
                xd[2], xdd[2] = tp.lift * sd, tp.lift * sdd
            return dict(x_des=x, xd_des=xd, xdd_des=xdd, F_des=np.r_[0.0, 0.0, F_light], s=pos)

        self._hic(s_ramp + 1.5, lift, "lift")

    def run(self, calibrate: bool = True) -> dict:
        """All phases; an exception ends the run but the log so far is kept in self.sim."""
        q_home = solve_ik(self.cfg, np.r_[self.obj_xy, self.tp.calibration_height], np.eye(3),
                          np.array(self.cfg.q_home), self.rng)
        self.sim.set_q(q_home)
        if calibrate:
            self.calibrate()
        else:  # shortened runs: the payload the calibration would find (the twin's truth and the sensor bias)
            m, c = self.payload_truth()
            self.sim.runtime.set_params(theta_ft=np.r_[m, m * c, self.sim.p.sensor.bias])
        self.approach()
        self.contact_and_drag()
        return self.results

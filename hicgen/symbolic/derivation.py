"""The whole controller as casadi Functions: hic_tau, approach_tau, ft_wrench, forward_kinematics.

Inputs and outputs are those of docs/law.md, in that order. The gravity term is in the law iff the
robot does not compensate gravity itself (config robot.gravity_compensated_by_robot)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from hicgen.config import RobotConfig
from hicgen.model import b_R_ws, load_model
from hicgen.symbolic import approach, ft_sensor, hic_law, null_space, operational_space
from hicgen.symbolic.euler import zyx_from_R
from hicgen.symbolic.primitives import Primitives

# (name, size) of every input, in order; n = number of joints.
HIC_INPUTS = [
    ("q", "n"), ("qd", "n"), ("w_S", 6), ("x_des", 6), ("xd_des", 6), ("xdd_des", 6), ("F_des", 3),
    ("s", 3), ("K", 6), ("D", 6), ("c", 3), ("K_f", 3), ("B_f", 3), ("null_gains", 5), ("mu", 1),
    ("cos_min", 1),
]
HIC_OUTPUTS = [
    ("tau", "n"), ("x", 6), ("xd", 6), ("a_cmd", 6), ("ws_F", 3), ("pivot_min", 1), ("cos_theta", 1),
    ("cos_theta_L5", 1),
]
APPROACH_INPUTS = [("q", "n"), ("qd", "n"), ("q_d", "n"), ("qd_d", "n"), ("qdd_d", "n"), ("K_p", "n"), ("K_d", "n")]
FT_INPUTS = [("q", "n"), ("w_meas", 6), ("theta", 10)]
FK_OUTPUTS = [("x", 6), ("b_p_E", 3), ("b_p_L4", 3)]


def _symbols(spec, n):
    return {name: ca.SX.sym(name, n if size == "n" else size) for name, size in spec}


def _function(name, inputs, outputs, cse=True):
    return ca.Function(name, list(inputs.values()), list(outputs.values()), list(inputs), list(outputs),
                       {"cse": cse})


class Derivation:
    """Builds the law's SX graphs once from the primitives; `functions()` returns them by name."""

    def __init__(self, cfg: RobotConfig, primitives_dir, prefix: str = "", cse: bool = True):
        self.cfg, self.prefix, self.cse = cfg, prefix, cse
        self.prims = Primitives(cfg, primitives_dir)
        self.n = self.prims.nv
        model = load_model(cfg)
        self.gravity_in_law = not cfg.gravity_compensated_by_robot
        self.g_b = ca.DM(np.asarray(model.gravity.linear))
        self.ws_R_b = ca.DM(b_R_ws(cfg).T)
        self.b_p_ws = ca.DM(np.asarray(cfg.frames.b_p_ws))

    def _function(self, name, inputs, outputs):
        return _function(self.prefix + name, inputs, outputs, self.cse)

    def _h(self, q, qd, arm: bool = False):
        """C(q, qd) qd [+ G(q)]; C of the arm up to S for the HIC law (the payload is sensed), G whole."""
        h = self.prims.C_qdot_arm(q, qd) if arm else self.prims.C_qdot(q, qd)
        return h + self.prims.g(q) if self.gravity_in_law else h

    def hic_graph(self):
        """(inputs, outputs, blocks) of the HIC law; blocks are the seed's named intermediates."""
        i = _symbols(HIC_INPUTS, self.n)
        q, qd, frames = i["q"], i["qd"], self.cfg.frames
        op = operational_space.operational_state(self.prims, frames, self.ws_R_b, self.b_p_ws, q, qd, i["cos_min"])
        ws_F = self.ws_R_b @ i["w_S"][0:3]
        a = hic_law.a_cmd(op.x, op.xd, ws_F, i["x_des"], i["xd_des"], i["xdd_des"], i["F_des"], i["s"],
                          i["K"], i["D"], i["c"], i["K_f"], i["B_f"])
        b_p_E, _ = self.prims.pose(frames.end_effector, q)
        gamma_0, cos_theta_L5 = null_space.gamma_0(self.prims, frames, q, qd, b_p_E, i["null_gains"], i["cos_min"])
        B_factor = hic_law.joint_space_factor(self.prims.M_arm(q))
        tau, pivot_min = hic_law.inner_loop_tau(self._h(q, qd, arm=True), self.prims.J(frames.sensor, q), B_factor, i["w_S"],
                                                op, a, gamma_0, i["mu"])
        out = dict(tau=tau, x=op.x, xd=op.xd, a_cmd=a, ws_F=ws_F, pivot_min=pivot_min, cos_theta=op.cos_theta,
                   cos_theta_L5=cos_theta_L5)
        blocks = dict(Phi=op.x[3:6], T=op.rates.T(), J_A=op.A @ self.prims.J(frames.sensor, q),
                      Jdot_A_qdot=op.Jdot_A_qdot, a_cmd=a, gamma_0=gamma_0, tau=tau,
                      **hic_law.inner_loop_blocks(self.prims.J(frames.sensor, q), B_factor, op, i["mu"]))
        return i, out, blocks

    def hic_tau(self) -> ca.Function:
        i, out, _ = self.hic_graph()
        return self._function("hic_tau", i, out)

    def approach_tau(self) -> ca.Function:
        i = _symbols(APPROACH_INPUTS, self.n)
        tau = approach.approach_tau(self.prims.M(i["q"]), self._h(i["q"], i["qd"]), i["qd"], i["q_d"], i["qd_d"],
                                    i["qdd_d"], i["q"], i["K_p"], i["K_d"])
        return self._function("approach_tau", i, {"tau": tau})

    def ft_wrench(self) -> ca.Function:
        i = _symbols(FT_INPUTS, self.n)
        _, b_R_S = self.prims.pose(self.cfg.frames.sensor, i["q"])
        return self._function("ft_wrench", i, {"w_S": ft_sensor.contact_wrench(b_R_S, self.g_b, i["w_meas"], i["theta"])})

    def forward_kinematics(self) -> ca.Function:
        q = ca.SX.sym("q", self.n)
        frames = self.cfg.frames
        b_p_E, b_R_E = self.prims.pose(frames.end_effector, q)
        Phi, _ = zyx_from_R(self.ws_R_b @ b_R_E)
        x = ca.vertcat(self.ws_R_b @ (b_p_E - self.b_p_ws), Phi)
        b_p_L4, _ = self.prims.pose(frames.null_space_position, q)
        return self._function("forward_kinematics", {"q": q}, dict(x=x, b_p_E=b_p_E, b_p_L4=b_p_L4))

    def functions(self) -> dict[str, ca.Function]:
        """{short name: Function}; the Function's own name carries the prefix."""
        fs = (self.hic_tau(), self.approach_tau(), self.ft_wrench(), self.forward_kinematics())
        return {f.name()[len(self.prefix):]: f for f in fs}

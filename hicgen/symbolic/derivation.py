"""The whole controller as casadi Functions: hic_tau, approach_tau, ft_wrench, forward_kinematics.

Inputs and outputs are those of docs/law.md, in that order. The gravity term is in the law iff the
robot does not compensate gravity itself (config robot.gravity_compensated_by_robot); the null-space
task (config [null_space]) decides the null-space inputs."""

from __future__ import annotations

import casadi as ca

from hicgen.robot import Robot
from hicgen.symbolic import approach, elementary, ft_sensor, hic_law, null_space, operational_space
from hicgen.symbolic.elementary import flush_tiny  # joint inputs below 1e-60 taken as 0 (no denormals)
from hicgen.symbolic.euler import zyx_from_R
from hicgen.symbolic.linalg import min_of
from hicgen.symbolic.primitives import Primitives

NULL_INPUTS = {
    "posture": [("null_q", "n"), ("null_K", "n"), ("null_D", "n")],
    "elbow": [("null_k_z", 1), ("null_k_att", 1), ("null_k_d", 1), ("null_z_offset", 1), ("null_phi_des", 1)],
}
HIC_OUTPUTS = [
    ("tau", "n"), ("x", 6), ("xd", 6), ("a_cmd", 6), ("ws_F", 3), ("pivot_min", 1), ("cos_theta", 1),
    ("cos_theta_null", 1),
]
APPROACH_INPUTS = [("q", "n"), ("qd", "n"), ("q_d", "n"), ("qd_d", "n"), ("qdd_d", "n"), ("K_p", "n"), ("K_d", "n")]
FT_INPUTS = [("q", "n"), ("w_meas", 6), ("theta", 10)]
FK_OUTPUTS = [("x", 6), ("b_p_E", 3)]


def hic_inputs(null_task: str) -> list[tuple[str, int | str]]:
    """(name, size) of hic_tau's inputs, in order; size "n" = number of joints."""
    return [("q", "n"), ("qd", "n"), ("w_S", 6), ("x_des", 6), ("xd_des", 6), ("xdd_des", 6), ("F_des", 3),
            ("s", 3), ("K", 6), ("D", 6), ("c", 3), ("K_f", 3), ("B_f", 3), *NULL_INPUTS[null_task],
            ("pivot_bound", 1), ("mu_fallback", 1), ("cos_min", 1)]


def _symbols(spec, n):
    return {name: ca.SX.sym(name, n if size == "n" else size) for name, size in spec}


def _function(name, inputs, outputs, cse=True, inline_trig=True):
    """inline_trig: sin, cos and atan2 written out in SX arithmetic (hicgen/symbolic/elementary.py), not libm calls."""
    f = ca.Function(name, list(inputs.values()), list(outputs.values()), list(inputs), list(outputs), {"cse": cse})
    return elementary.lower(f, cse) if inline_trig else f


class Derivation:
    """Builds the law's SX graphs once from the primitives; `functions()` returns them by name."""

    def __init__(self, robot: Robot, primitives_dir, prefix: str = "", cse: bool = True, inline_trig: bool = True):
        self.robot, self.cfg, self.prefix, self.cse = robot, robot.cfg, prefix, cse
        self.inline_trig = inline_trig
        self.raw: dict[str, ca.Function] = {}  # short name -> the function with casadi's sin, cos, atan2
        self.prims = Primitives(primitives_dir)
        self.n = self.prims.nv
        if self.n != robot.n:
            raise ValueError(f"{primitives_dir}: primitives of {self.n} joints for a robot of {robot.n}")
        self.null_task = self.cfg.null_space.task
        self.gravity_in_law = not self.cfg.gravity_compensated_by_robot
        self.g_b = ca.DM(robot.gravity_b)
        self.ws_R_b = ca.DM(robot.ws.ws_R_b)
        self.b_p_ws = ca.DM(robot.ws.b_p_ws)

    def _function(self, name, inputs, outputs):
        self.raw[name] = _function(self.prefix + name, inputs, outputs, self.cse, inline_trig=False)
        return elementary.lower(self.raw[name], self.cse) if self.inline_trig else self.raw[name]

    def core(self, name: str):
        """(core, hoisted) of a function built before: elementary.lower(..., hoist=True, keep_atan2=True), the
        law with the sin and cos of its joint inputs as extra inputs and its atan2 kept as such (what the
        generated C computes: hicgen/codegen/vtrig.py, emit.py)."""
        if not self.inline_trig:
            raise ValueError("Derivation.core: the core is the written-out law's (inline_trig=True); this derivation keeps libm's trig")
        return elementary.lower(self.raw[name], self.cse, hoist=True, keep_atan2=True)

    def _h(self, q, qd, arm: bool = False):
        """C(q, qd) qd [+ G(q)]; C of the arm up to S for the HIC law (the payload is sensed), G whole."""
        h = self.prims.C_qdot_arm(q, qd) if arm else self.prims.C_qdot(q, qd)
        return h + self.prims.g(q) if self.gravity_in_law else h

    def _gamma_0(self, i, q, qd, B, b_p_E):
        if self.null_task == "posture":
            return null_space.gamma_0_posture(B, q, qd, i["null_q"], i["null_K"], i["null_D"])
        return null_space.gamma_0_elbow(self.prims, self.cfg.null_space.frames(), q, qd, b_p_E, i["null_k_z"],
                                        i["null_k_att"], i["null_k_d"], i["null_z_offset"], i["null_phi_des"],
                                        i["cos_min"])

    def hic_graph(self):
        """(inputs, outputs, blocks) of the HIC law; blocks are the seed's named intermediates.

        Damping inside the graph (constant time): the LDL^T of Lambda_S^-1 = J_S B^-1 J_S^T replaces each
        pivot under the pivot_bound input (the runtime's pivot_min) by mu_fallback as it factors, i.e. it
        factors J_S B^-1 J_S^T + E, E >= 0 diagonal on the short pivots only (docs/law.md, "Damping");
        pivot_min is the smallest pivot as computed."""
        i, out, blocks, _ = self._hic()
        return i, out, blocks

    def _hic(self):
        """hic_graph's (inputs, outputs, blocks), and the ports of the law's front (see hic_front)."""
        i = _symbols(hic_inputs(self.null_task), self.n)
        q, qd, frames = flush_tiny(i["q"]), flush_tiny(i["qd"]), self.cfg.frames
        op = operational_space.operational_state(self.prims, frames, self.ws_R_b, self.b_p_ws, q, qd, i["cos_min"])
        ws_F = self.ws_R_b @ i["w_S"][0:3]
        a = hic_law.a_cmd(op.x, op.xd, ws_F, i["x_des"], i["xd_des"], i["xdd_des"], i["F_des"], i["s"],
                          i["K"], i["D"], i["c"], i["K_f"], i["B_f"])
        b_p_E, _ = self.prims.pose(frames.end_effector, q)
        B = self.prims.M_arm(q)
        gamma_0, cos_theta_null, Binv_gamma_0 = self._gamma_0(i, q, qd, B, b_p_E)
        b_J_S = self.prims.J(frames.sensor, q)
        ports = hic_law.dense_ports(B, b_J_S, self._h(q, qd, arm=True), op, a, gamma_0, Binv_gamma_0)
        tau, B_factor, Lambda_factor, d_raw = hic_law.dense_end(ports, i["w_S"], i["pivot_bound"], i["mu_fallback"])
        pivot_min = min_of(d_raw)
        out = dict(tau=tau, x=op.x, xd=op.xd, a_cmd=a, ws_F=ws_F, pivot_min=pivot_min, cos_theta=op.cos_theta,
                   cos_theta_null=cos_theta_null)
        blocks = dict(Phi=op.x[3:6], T=op.rates.T(), J_A=op.A @ b_J_S, Jdot_A_qdot=op.Jdot_A_qdot, a_cmd=a,
                      gamma_0=gamma_0, tau=tau, **hic_law.inner_loop_blocks(b_J_S, B_factor, op, Lambda_factor))
        ports["dense_A"] = ca.tril(ports["dense_A"])  # the front writes the lower triangle (the factor reads it)
        return i, out, blocks, ports

    def hic_front(self):
        """(front core, hoisted): hic_tau up to its dense end, for the generated C (hicgen/codegen/dense.py):
        its outputs but tau and pivot_min, then the dense kernel's inputs: dense_A = the lower triangle of
        P B P^T, dense_J = b_J_S, dense_hg = h + gamma_0, dense_rhs = the right-hand side of the 6x6 solve
        (elbow task: before J_S B^-1 gamma_0 is subtracted) and, elbow task only, dense_g = P gamma_0. Lowered
        as `core` lowers hic_tau (hoisted sin and cos, atan2 kept)."""
        if not self.inline_trig:
            raise ValueError("Derivation.hic_front: the front is the written-out law's (inline_trig=True)")
        i, out, _, ports = self._hic()
        # the schedule (emit.schedule) walks the last output first: the public outputs' operations come first,
        # then the ports' in the order the kernel reads them (P B P^T, J_S, then the right-hand side, h + gamma_0)
        order = ["dense_hg", "dense_g", "dense_rhs", "dense_J", "dense_A"]
        outs = {k: ports[k] for k in order if k in ports} | {k: v for k, v in out.items() if k not in ("tau", "pivot_min")}
        raw = _function(self.prefix + "hic_front", i, outs, self.cse, inline_trig=False)
        return elementary.lower(raw, self.cse, hoist=True, keep_atan2=True)

    def hic_tau(self) -> ca.Function:
        i, out, _ = self.hic_graph()
        return self._function("hic_tau", i, out)

    def approach_tau(self) -> ca.Function:
        i = _symbols(APPROACH_INPUTS, self.n)
        q, qd = flush_tiny(i["q"]), flush_tiny(i["qd"])
        tau = approach.approach_tau(self.prims.M(q), self._h(q, qd), qd, i["q_d"], i["qd_d"], i["qdd_d"], q,
                                    i["K_p"], i["K_d"])
        return self._function("approach_tau", i, {"tau": tau})

    def ft_wrench(self) -> ca.Function:
        i = _symbols(FT_INPUTS, self.n)
        _, b_R_S = self.prims.pose(self.cfg.frames.sensor, flush_tiny(i["q"]))
        return self._function("ft_wrench", i, {"w_S": ft_sensor.contact_wrench(b_R_S, self.g_b, i["w_meas"], i["theta"])})

    def ft_gravity(self) -> ca.Function:
        """b_R_S and gravity in S axes, s_g = S_R_b g_b: the regressor's input (seed, F/T calibration)."""
        q = ca.SX.sym("q", self.n)
        _, b_R_S = self.prims.pose(self.cfg.frames.sensor, flush_tiny(q))
        return self._function("ft_gravity", {"q": q}, dict(b_R_S=b_R_S, s_g=b_R_S.T @ self.g_b))

    def forward_kinematics(self) -> ca.Function:
        q = ca.SX.sym("q", self.n)
        b_p_E, b_R_E = self.prims.pose(self.cfg.frames.end_effector, flush_tiny(q))
        Phi, _ = zyx_from_R(self.ws_R_b @ b_R_E)
        x = ca.vertcat(self.ws_R_b @ (b_p_E - self.b_p_ws), Phi)
        return self._function("forward_kinematics", {"q": q}, dict(x=x, b_p_E=b_p_E))

    def functions(self) -> dict[str, ca.Function]:
        """{short name: Function}; the Function's own name carries the prefix."""
        fs = (self.hic_tau(), self.approach_tau(), self.ft_wrench(), self.ft_gravity(), self.forward_kinematics())
        return {f.name()[len(self.prefix):]: f for f in fs}


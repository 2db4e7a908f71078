"""The independent numeric reference of the control law (docs/law.md), numeric Pinocchio + numpy.

Written straight from the seed's formulas (docs/law.md, "Sources") with
explicit inverses, for clarity over speed. Imports nothing of hicgen.symbolic / hicgen.codegen.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hicgen.robot import Robot
from hicgen.reference.euler import T, T_dot, T_inv, c_bar, wrap, zyx_from_R
from hicgen.reference.ft_sensor import H_of_g, skew
from hicgen.reference.ldlt import ldlt_raised, ldlt_unpivoted

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def blkdiag(A, B) -> np.ndarray:
    """blkdiag(A, B)."""
    A, B = np.atleast_2d(A), np.atleast_2d(B)
    out = np.zeros((A.shape[0] + B.shape[0], A.shape[1] + B.shape[1]))
    out[: A.shape[0], : A.shape[1]] = A
    out[A.shape[0] :, A.shape[1] :] = B
    return out


def _inv(M) -> np.ndarray:
    """np.linalg.inv, or all-NaN where the exact law is undefined (singular M, e.g. mu = 0 at a J_S rank loss)."""
    try:
        return np.linalg.inv(M)
    except np.linalg.LinAlgError:
        return np.full_like(M, np.nan)


def _vec(x, n: int, name: str) -> np.ndarray:
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.shape != (n,):
        raise ValueError(f"{name} must have {n} entries, got {x.shape[0]}")
    return x


class ReferenceLaw:
    """The law of docs/law.md for one configured robot: Pinocchio model, data and config constants."""

    def __init__(self, robot: Robot, gravity_in_law: bool | None = None):
        """gravity_in_law defaults to `not cfg.gravity_compensated_by_robot` (law.md, "[G(q)]")."""
        cfg = robot.cfg
        self.robot, self.cfg = robot, cfg
        self.model = robot.model
        self.data = self.model.createData()
        # B and C of the arm up to S: the payload past the sensor is environment (HIC), its inertia
        # reaches the arm through the measured wrench; G of the whole robot (docs/law.md).
        self.arm_model = robot.arm_model
        self.arm_data = self.arm_model.createData()
        self.n = self.model.nv
        self.gravity_in_law = (not cfg.gravity_compensated_by_robot) if gravity_in_law is None else bool(gravity_in_law)
        self.b_R_ws = np.array(robot.ws.b_R_ws)
        self.ws_R_b = self.b_R_ws.T
        self.b_p_ws = np.array(robot.ws.b_p_ws, dtype=float)
        self.g_b = np.array(self.model.gravity.linear)  # model gravity, base axes
        self.null_task = cfg.null_space.task
        fr = cfg.frames
        self.ids = {"S": self.model.getFrameId(fr.sensor), "E": self.model.getFrameId(fr.end_effector)}
        self.id_S, self.id_E = self.ids["S"], self.ids["E"]
        if self.null_task == "elbow":
            self.ids["L4"] = self.model.getFrameId(cfg.null_space.position_frame)
            self.ids["L5"] = self.model.getFrameId(cfg.null_space.attitude_frame)
            self.id_L4, self.id_L5 = self.ids["L4"], self.ids["L5"]

    # ---------------------------------------------------------------- numeric Pinocchio pieces
    def dynamics(self, q, qd, arm: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """B(q) (crba, symmetrized) and C(q, qd) qd = nle - G of the arm up to S (arm=True, the HIC law:
        the payload past S is environment, seed "HIC - Type of impedances") or of the whole robot
        (the approach law); G(q) always of the whole robot."""
        m, d = (self.arm_model, self.arm_data) if arm else (self.model, self.data)
        B = pin.crba(m, d, q).copy()
        B = np.triu(B) + np.triu(B, 1).T
        C_qd = pin.nonLinearEffects(m, d, q, qd).copy() - pin.computeGeneralizedGravity(m, d, q)
        G = pin.computeGeneralizedGravity(self.model, self.data, q).copy()
        return B, C_qd, G

    def _kinematics(self, q, qd=None) -> dict:
        """Frame placements, LWA Jacobians and the drift J_dot q_dot (classical acceleration, q'' = 0)."""
        m, d = self.model, self.data
        qd = np.zeros(self.n) if qd is None else qd
        pin.computeJointJacobians(m, d, q)
        pin.forwardKinematics(m, d, q, qd, np.zeros(self.n))
        pin.updateFramePlacements(m, d)
        out = {}
        for key, fid in self.ids.items():
            oMf = d.oMf[fid]
            out[f"b_p_{key}"] = np.array(oMf.translation)
            out[f"b_R_{key}"] = np.array(oMf.rotation)
            out[f"b_J_{key}"] = np.array(pin.getFrameJacobian(m, d, fid, LWA))
        out["b_Jdot_E_qdot"] = np.array(pin.getFrameClassicalAcceleration(m, d, self.ids["E"], LWA).vector)
        return out

    # ---------------------------------------------------------------- operational state
    def _operational_state(self, k: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """ws_p_E = ws_R_b (b_p_E - b_p_ws), ws_R_E = ws_R_b b_R_E, x = [ws_p_E; Phi] (law.md)."""
        ws_p_E = self.ws_R_b @ (k["b_p_E"] - self.b_p_ws)
        ws_R_E = self.ws_R_b @ k["b_R_E"]
        Phi = zyx_from_R(ws_R_E)
        ws_J_E = blkdiag(self.ws_R_b, self.ws_R_b) @ k["b_J_E"]
        return np.concatenate([ws_p_E, Phi]), Phi, ws_R_E, ws_J_E

    def forward_kinematics(self, q) -> dict:
        """x (6) of E in ws, b_p_E (3) (law.md, "forward_kinematics")."""
        q = _vec(q, self.n, "q")
        k = self._kinematics(q)
        x, *_ = self._operational_state(k)
        return {"x": x, "b_p_E": k["b_p_E"]}

    # ---------------------------------------------------------------- the law
    def hic_tau(self, q, qd, w_S, x_des, xd_des, xdd_des, F_des, s, K, D, c, K_f, B_f, pivot_bound, mu_fallback,
                cos_min, **null) -> dict:
        """The generated hic_tau's contract (law.md "Damping"): the exact law when every LDL pivot of
        J_S B^-1 J_S^T is at or above pivot_bound; else the law with J_S B^-1 J_S^T + E, E the diagonal that
        raises each short pivot to mu_fallback as the factorization goes (ldlt_raised). pivot_min: the smallest
        pivot as computed, before it is raised."""
        exact = self.law(q, qd, w_S, x_des, xd_des, xdd_des, F_des, s, K, D, c, K_f, B_f, 0.0, cos_min, **null)
        _, D_used, D_raw = ldlt_raised(exact["Lambda_S_inv"], float(pivot_bound), float(mu_fallback))
        if np.all(D_raw >= float(pivot_bound)):
            return exact
        out = self.law(q, qd, w_S, x_des, xd_des, xdd_des, F_des, s, K, D, c, K_f, B_f, D_used - D_raw, cos_min,
                       **null)
        out["pivot_min"] = float(np.nanmin(D_raw))
        return out

    def law(self, q, qd, w_S, x_des, xd_des, xdd_des, F_des, s, K, D, c, K_f, B_f, mu, cos_min, **null) -> dict:
        """tau = C qd + [G] + J_S^T (Lambda_A a_cmd - Lambda_A Jdot_A qd + w_S) + (I - J_S^T Jbar_S^T) gamma_0
        (seed, final law), with J_S B^-1 J_S^T + diag(mu) in place of Lambda_S^-1 (law.md "Damping"); mu a
        scalar (mu I) or 6 values (a diagonal), 0 the exact law.
        null: the null-space task's inputs (null_q, null_K, null_D or null_k_z, ..., null_phi_des)."""
        n = self.n
        q, qd = _vec(q, n, "q"), _vec(qd, n, "qd")
        w_S = _vec(w_S, 6, "w_S")
        x_des, xd_des, xdd_des = _vec(x_des, 6, "x_des"), _vec(xd_des, 6, "xd_des"), _vec(xdd_des, 6, "xdd_des")
        F_des, s = _vec(F_des, 3, "F_des"), _vec(s, 3, "s")
        K, D = _vec(K, 6, "K"), _vec(D, 6, "D")
        c, K_f, B_f = _vec(c, 3, "c"), _vec(K_f, 3, "K_f"), _vec(B_f, 3, "B_f")
        mu, cos_min = np.broadcast_to(np.asarray(mu, dtype=float), (6,)), float(cos_min)
        expected = {"posture": {"null_q", "null_K", "null_D"},
                    "elbow": {"null_k_z", "null_k_att", "null_k_d", "null_z_offset", "null_phi_des"}}[self.null_task]
        if set(null) != expected:
            raise TypeError(f"hic_tau: the {self.null_task!r} null-space task takes {sorted(expected)}, got {sorted(null)}")

        k = self._kinematics(q, qd)
        B, C_qd, G = self.dynamics(q, qd)

        # operational state and analytic Jacobian (seed, "Inverse dynamics controller")
        x, Phi, ws_R_E, ws_J_E = self._operational_state(k)
        cos_theta = float(np.cos(Phi[1]))
        Tm = T(Phi, cos_min)
        Ti = T_inv(Phi, cos_min)
        J_A = blkdiag(np.eye(3), Ti) @ ws_J_E
        xd = J_A @ qd
        Phi_dot = xd[3:]
        Td = T_dot(Phi, Phi_dot, cos_min)
        ws_V_E = ws_J_E @ qd
        Jdot_A_qdot = blkdiag(np.zeros((3, 3)), -Ti @ Td @ Ti) @ ws_V_E + blkdiag(np.eye(3), Ti) @ blkdiag(
            self.ws_R_b, self.ws_R_b
        ) @ k["b_Jdot_E_qdot"]

        # contact force in ws, outer loop (seed, "Resulting HIC based controller")
        ws_F = self.ws_R_b @ w_S[0:3]
        e = x_des - x
        e[3:] = wrap(e[3:])
        a_pos = xdd_des + D * (xd_des - xd) + K * e
        a_pos[0:3] -= c * ws_F
        a_force = -B_f * xd[0:3] + K_f * (F_des - ws_F)
        a_cmd = a_pos.copy()
        a_cmd[0:3] = (1.0 - s) * a_pos[0:3] + s * a_force

        # null space (seed, "Design of the null operational wrench command gamma_0")
        if self.null_task == "elbow":
            k_z, k_att, k_d = (float(np.asarray(null[k]).reshape(-1)[0]) for k in ("null_k_z", "null_k_att", "null_k_d"))
            z_offset, phi_L5_des = (float(np.asarray(null[k]).reshape(-1)[0]) for k in ("null_z_offset", "null_phi_des"))
            Phi_L5 = zyx_from_R(k["b_R_L5"])
            cos_theta_null = float(np.cos(Phi_L5[1]))
            J_im = np.vstack([k["b_J_L4"][0:3], T_inv(Phi_L5, cos_min) @ k["b_J_L5"][3:6]])
            x_im = np.concatenate([k["b_p_L4"], Phi_L5])
            z_des = k["b_p_E"][2] + z_offset
            e_im = np.array([0.0, 0.0, z_des - k["b_p_L4"][2], 0.0, 0.0, float(wrap(phi_L5_des - Phi_L5[2]))])
            K_p_im = np.diag([0.0, 0.0, k_z, 0.0, 0.0, k_att])
            gamma_0 = J_im.T @ (K_p_im @ e_im - k_d * (J_im @ qd))
        else:  # joint posture: gamma_0 = B (K (q_null - q) - D qd) (law.md "Null space")
            q_null, K_null, D_null = (_vec(null[k], n, k) for k in ("null_q", "null_K", "null_D"))
            cos_theta_null, x_im, J_im, e_im = 1.0, q, np.eye(n), q_null - q
            gamma_0 = B @ (K_null * (q_null - q) - D_null * qd)

        # inner loop (seed, Khatib's dynamically consistent inverse); damping per law.md "mu"
        b_J_S = k["b_J_S"]
        B_inv = np.linalg.inv(B)  # B is positive definite
        Lambda_S_inv = b_J_S @ B_inv @ b_J_S.T + np.diag(mu)
        Lambda_S = _inv(Lambda_S_inv)
        r = k["b_p_E"] - k["b_p_S"]
        A = (
            blkdiag(np.eye(3), Ti)
            @ blkdiag(self.ws_R_b, self.ws_R_b)
            @ np.block([[np.eye(3), -skew(r)], [np.zeros((3, 3)), np.eye(3)]])
        )
        if not np.any(mu):
            Lambda_A = _inv(J_A @ B_inv @ b_J_S.T)  # the seed's literal Lambda_A^-1 = J_A B^-1 J_S^T
        else:
            Lambda_A = _inv(J_A @ B_inv @ b_J_S.T + A @ np.diag(mu))  # = (A Lambda_S^-1)^-1 = Lambda_S A^-1
        Jbar_S = B_inv @ b_J_S.T @ Lambda_S
        null_projector = np.eye(n) - b_J_S.T @ Jbar_S.T
        gamma = Lambda_A @ a_cmd - Lambda_A @ Jdot_A_qdot
        tau = C_qd + b_J_S.T @ (gamma + w_S) + null_projector @ gamma_0
        if self.gravity_in_law:
            tau = tau + G

        _, D_piv = ldlt_unpivoted(Lambda_S_inv)
        # a zero pivot breaks the factorization (later pivots inf/NaN): the smallest finite one is the report
        pivot_min = float(np.nanmin(D_piv))
        return {
            "tau": tau,
            "x": x,
            "xd": xd,
            "a_cmd": a_cmd,
            "ws_F": ws_F,
            "pivot_min": pivot_min,
            "cos_theta": cos_theta,
            "cos_theta_null": cos_theta_null,
            # intermediate blocks, for a derivation report
            "Phi": Phi,
            "T": Tm,
            "T_inv": Ti,
            "T_dot": Td,
            "c_bar": c_bar(Phi[1], cos_min),
            "ws_R_E": ws_R_E,
            "ws_J_E": ws_J_E,
            "J_A": J_A,
            "Jdot_A_qdot": Jdot_A_qdot,
            "A": A,
            "B": B,
            "C_qd": C_qd,
            "G": G,
            "b_J_S": b_J_S,
            "Lambda_S": Lambda_S,
            "Lambda_S_inv": Lambda_S_inv,
            "Lambda_A": Lambda_A,
            "Jbar_S": Jbar_S,
            "null_projector": null_projector,
            "x_im": x_im,
            "J_im": J_im,
            "e_im": e_im,
            "gamma_0": gamma_0,
            "a_pos": a_pos,
            "a_force": a_force,
            "ldlt_D": D_piv,
        }

    def approach_tau(self, q, qd, q_d, qd_d, qdd_d, K_p, K_d) -> np.ndarray:
        """tau = C qd + [G] + B (qdd_d + K_d (qd_d - qd) + K_p (q_d - q)) (seed, "Approaching phase")."""
        n = self.n
        q, qd = _vec(q, n, "q"), _vec(qd, n, "qd")
        q_d, qd_d, qdd_d = _vec(q_d, n, "q_d"), _vec(qd_d, n, "qd_d"), _vec(qdd_d, n, "qdd_d")
        K_p, K_d = _vec(K_p, n, "K_p"), _vec(K_d, n, "K_d")
        B, C_qd, G = self.dynamics(q, qd, arm=False)  # no F/T feedback here: the whole robot's dynamics
        a_p2p = qdd_d + K_d * (qd_d - qd) + K_p * (q_d - q)
        tau = C_qd + B @ a_p2p
        return tau + G if self.gravity_in_law else tau

    # ---------------------------------------------------------------- F/T sensor
    def ft_regressor(self, q) -> np.ndarray:
        """H(s_g(q)), s_g = s_R_b g_b (seed, "Estimation of unknowns quantities")."""
        k = self._kinematics(_vec(q, self.n, "q"))
        s_g = k["b_R_S"].T @ self.g_b
        return H_of_g(s_g)

    def ft_wrench(self, q, w_meas, theta) -> np.ndarray:
        """w_S = blkdiag(b_R_S, b_R_S) (H(s_g) theta - w_meas), base axes, at S (law.md, "Compensation")."""
        q = _vec(q, self.n, "q")
        w_meas, theta = _vec(w_meas, 6, "w_meas"), _vec(theta, 10, "theta")
        k = self._kinematics(q)
        s_g = k["b_R_S"].T @ self.g_b
        return blkdiag(k["b_R_S"], k["b_R_S"]) @ (H_of_g(s_g) @ theta - w_meas)

    def ft_gravity(self, q) -> dict:
        """b_R_S and gravity in S axes s_g = S_R_b g_b (law.md, "F/T payload compensation")."""
        k = self._kinematics(_vec(q, self.n, "q"))
        return {"b_R_S": k["b_R_S"], "s_g": k["b_R_S"].T @ self.g_b}

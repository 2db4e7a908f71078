"""Rigid-body recursions written for a serial chain of 1-DoF joints with constant placements, on SX.

The approach of RobCoGen (Frigerio et al., JSER 2016): the recursions are specialized to the robot
at generation time, so the constant joint placements, axes and inertias enter the graph as numbers
and casadi drops every product with an exact 0 or +-1. Conventions are Pinocchio's (the primitives
equal pin's numeric ones, tests/test_exporter_chain.py): joint i's frame is its child link's frame,
i_M_parent = placement_i * M_joint(q_i), spatial vectors [linear; angular] at the frame origin in
the frame's axes. Algorithms (Featherstone, RBDA 2008): forward kinematics; one forward pass of
velocities and bias accelerations (qddot = 0) shared by C(q, v) v (RNEA, link forces written at
the centre of mass: f = m a_c, n_c = I_c alpha + w x I_c w) and every frame's classical drift; CRBA
for M with composite inertias transformed by their symmetric upper triangles; Jacobians from the
world axes and origins of the forward kinematics. Where this differs from Pinocchio's generic
algorithms on SX is the cost: one shared pass, no generic joint (Pinocchio's unaligned-axis joint
used for -y axes computes c + (1 - c) for the entry that is 1), symmetric inertia updates.

Rotations are snapped like export.cpp does: an entry within ROTATION_SNAP_ULPS of 0 or +-1 is that
number (the rounding of cos/sin at multiples of pi/2); translations are kept as the URDF states them.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

ROTATION_SNAP_ULPS = 4.0  # the same rule as export.cpp
PREFIX = "chain_"


def snap_rotation(R) -> np.ndarray:
    """Entries within ROTATION_SNAP_ULPS units of 1.0 of 0 or +-1 set to that value."""
    R = np.array(R, dtype=float)
    tol = ROTATION_SNAP_ULPS * np.finfo(float).eps
    for exact in (0.0, 1.0, -1.0):
        R[np.abs(R - exact) <= tol] = exact
    return R


# ------------------------------------------------------------------ 3-vectors and 3x3 matrices on SX
def cross(a, b):
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _term(r, x):
    """r x with r an SX entry, exact 0 / +-1 skipped (None for 0)."""
    if r.is_zero():
        return None
    if r.is_one():
        return x
    if r.is_minus_one():
        return -x
    return r * x


def _sum(terms):
    terms = [t for t in terms if t is not None]
    if not terms:
        return ca.SX(0)
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out


def matvec(R, x):
    """R x, skipping the exact zeros and ones of R."""
    return ca.vertcat(*[_sum(_term(R[i, j], x[j]) for j in range(3)) for i in range(3)])


def matTvec(R, x):
    """R^T x."""
    return ca.vertcat(*[_sum(_term(R[j, i], x[j]) for j in range(3)) for i in range(3)])


def matmul(A, B):
    return ca.horzcat(*[matvec(A, B[:, j]) for j in range(3)])


def axis_rotation(axis, c, s):
    """Rotation about a unit axis by the angle whose cosine is c and sine s (Rodrigues); exact
    sparsity for a signed coordinate axis."""
    a = [float(x) for x in axis]
    nz = [k for k in range(3) if a[k] != 0.0]
    R = ca.SX.zeros(3, 3)
    if len(nz) == 1 and abs(a[nz[0]]) == 1.0:
        k = nz[0]
        s = s if a[k] > 0 else -s
        i, j = (k + 1) % 3, (k + 2) % 3
        R[k, k], R[i, i], R[j, j], R[i, j], R[j, i] = 1, c, c, -s, s
        return R
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    for i in range(3):
        for j in range(3):
            R[i, j] = (1 - c) * (a[i] * a[j]) + (c if i == j else 0) + (s * K[i, j] if K[i, j] else 0)
    return R


# ------------------------------------------------------------------ model data
class Joint:
    """A 1-DoF joint of the chain: kind 'R' (revolute) or 'P' (prismatic), unit axis in its own frame,
    constant placement (R0, p0) in the parent joint's frame."""

    KINDS = {"JointModelRX": ("R", 0), "JointModelRY": ("R", 1), "JointModelRZ": ("R", 2),
             "JointModelPX": ("P", 0), "JointModelPY": ("P", 1), "JointModelPZ": ("P", 2),
             "JointModelRevoluteUnaligned": ("R", None), "JointModelPrismaticUnaligned": ("P", None)}

    def __init__(self, model: pin.Model, i: int, where: str):
        jm = model.joints[i]
        kind = self.KINDS.get(jm.shortname())
        if kind is None:
            raise ValueError(f"{where}: joint '{model.names[i]}' is a {jm.shortname()}; hicgen supports serial "
                             "chains of revolute/prismatic joints with nq == nv == 1")
        self.kind = kind[0]
        axis = np.eye(3)[kind[1]] if kind[1] is not None else np.array(jm.extract().axis, dtype=float)
        self.axis = snap_rotation(axis.reshape(1, 3)).ravel()
        self.R0 = snap_rotation(model.jointPlacements[i].rotation)
        self.p0 = np.array(model.jointPlacements[i].translation, dtype=float)


class LinkInertia:
    """Mass m, centre of mass c and rotational inertia I_c about it, in the joint's frame (constants)."""

    def __init__(self, Y: pin.Inertia):
        self.m = float(Y.mass)
        self.c = np.array(Y.lever, dtype=float)
        self.I_c = np.array(Y.inertia, dtype=float)

    def about_origin(self):
        """(m, h = m c, I_O upper triangle) as SX: the inertia about the frame origin."""
        c = [float(x) for x in self.c]
        cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]  # not numpy's dot: its BLAS kernel (summation order) varies by CPU
        I_O = self.I_c + self.m * (cc * np.eye(3) - np.outer(self.c, self.c))
        return _Composite(ca.SX(self.m), ca.SX(self.m * self.c),
                          {(i, j): ca.SX(I_O[i, j]) for i in range(3) for j in range(i, 3)})


class _Composite:
    """A spatial inertia about a frame origin (m, h = m c, I_O) with I_O kept as its upper triangle."""

    def __init__(self, m, h, I):
        self.m, self.h, self.I = m, h, I

    def I_full(self):
        return ca.vertcat(*[ca.horzcat(*[self.I[(min(i, j), max(i, j))] for j in range(3)]) for i in range(3)])

    def times(self, lin, ang):
        """The momentum (m lin - h x ang, h x lin + I_O ang) of a spatial motion."""
        return self.m * lin - cross(self.h, ang), cross(self.h, lin) + matvec(self.I_full(), ang)

    def plus(self, other):
        return _Composite(self.m + other.m, self.h + other.h, {k: self.I[k] + other.I[k] for k in self.I})

    def to_parent(self, R, p):
        """This inertia expressed in the parent frame, where this frame sits at (R, p):
        h' = R h + m p, I' = R I R^T + m (p.p 1 - p p^T) + 2 (Rh.p) 1 - p (Rh)^T - (Rh) p^T."""
        Rh = matvec(R, self.h)
        RI = matmul(R, self.I_full())
        I2 = {}
        pp, hp = dot3(p, p), dot3(Rh, p)
        for i in range(3):
            for j in range(i, 3):
                rot = _sum(_term(R[j, k], RI[i, k]) for k in range(3))
                shift = -self.m * p[i] * p[j] - p[i] * Rh[j] - Rh[i] * p[j]
                if i == j:
                    shift = shift + self.m * pp + 2 * hp
                I2[(i, j)] = rot + shift
        return _Composite(self.m, Rh + self.m * p, I2)


# ------------------------------------------------------------------ recursions
class Chain:
    """The recursions of one model at the symbols q (and v): poses, Jacobians, drifts, C(q, v) v, g, M."""

    def __init__(self, model: pin.Model, q, v=None, where: str = "model"):
        n = model.nv
        if model.nq != n or model.njoints != n + 1 or any(model.parents[i] != i - 1 for i in range(1, n + 1)):
            raise ValueError(f"{where}: not a serial chain of 1-DoF joints (nq = {model.nq}, nv = {n})")
        self.model, self.n, self.q, self.v = model, n, q, v
        self.joints = [None] + [Joint(model, i, where) for i in range(1, n + 1)]
        self.inertias = [None] + [LinkInertia(model.inertias[i]) for i in range(1, n + 1)]
        self.R, self.p = [None] * (n + 1), [None] * (n + 1)      # parent_M_i
        self.oR, self.op = [None] * (n + 1), [None] * (n + 1)    # 0_M_i (base frame)
        for i in range(1, n + 1):
            J = self.joints[i]
            if J.kind == "R":
                self.R[i] = matmul(ca.SX(J.R0), axis_rotation(J.axis, ca.cos(q[i - 1]), ca.sin(q[i - 1])))
                self.p[i] = ca.SX(J.p0)
            else:
                self.R[i] = ca.SX(J.R0)
                self.p[i] = ca.SX(J.p0) + matvec(ca.SX(J.R0), ca.SX(J.axis)) * q[i - 1]
            if i == 1:
                self.oR[i], self.op[i] = self.R[i], self.p[i]
            else:
                self.oR[i] = matmul(self.oR[i - 1], self.R[i])
                self.op[i] = self.op[i - 1] + matvec(self.oR[i - 1], self.p[i])
        self._motion = None

    # spatial algebra of the joint transforms
    def S(self, i):
        a = ca.SX(self.joints[i].axis)
        return (ca.SX.zeros(3), a) if self.joints[i].kind == "R" else (a, ca.SX.zeros(3))

    def _motion_to_child(self, i, lin, ang):
        return matTvec(self.R[i], lin + cross(ang, self.p[i])), matTvec(self.R[i], ang)

    def _force_to_parent(self, i, lin, ang):
        f = matvec(self.R[i], lin)
        return f, matvec(self.R[i], ang) + cross(self.p[i], f)

    def motion(self):
        """Velocities v_i and bias accelerations a_i (qddot = 0, no gravity) of every joint frame."""
        if self._motion is None:
            n, v = self.n, self.v
            vel, acc = [None] * (n + 1), [None] * (n + 1)
            for i in range(1, n + 1):
                Sl, Sa = self.S(i)
                jl, ja = Sl * v[i - 1], Sa * v[i - 1]
                if i == 1:
                    vel[i], acc[i] = (jl, ja), (ca.SX.zeros(3), ca.SX.zeros(3))
                    continue
                pl, pa = self._motion_to_child(i, *vel[i - 1])
                vel[i] = (pl + jl, pa + ja)
                al, aa = self._motion_to_child(i, *acc[i - 1])
                vl, w = vel[i]
                acc[i] = (al + cross(w, jl) + cross(vl, ja), aa + cross(w, ja))  # + v_i x S_i qd_i
            self._motion = (vel, acc)
        return self._motion

    def _tau(self, f):
        """Backward pass: joint torques of the link forces f (accumulated towards the base)."""
        tau = [None] * self.n
        f = list(f)
        for i in range(self.n, 0, -1):
            Sl, Sa = self.S(i)
            tau[i - 1] = dot3(Sl, f[i][0]) + dot3(Sa, f[i][1])
            if i > 1:
                fl, fa = self._force_to_parent(i, *f[i])
                f[i - 1] = (f[i - 1][0] + fl, f[i - 1][1] + fa)
        return ca.vertcat(*tau)

    def C_qdot(self):
        """C(q, v) v: RNEA at qddot = 0 without gravity, link forces written at the centre of mass."""
        vel, acc = self.motion()
        f = [None] * (self.n + 1)
        for i in range(1, self.n + 1):
            Y = self.inertias[i]
            c, I_c = ca.SX(Y.c), ca.SX(Y.I_c)
            vl, w = vel[i]
            al, aa = acc[i]
            f_lin = Y.m * (al + cross(aa, c) + cross(w, vl + cross(w, c)))    # m a_c (classical)
            f_ang = matvec(I_c, aa) + cross(w, matvec(I_c, w)) + cross(c, f_lin)
            f[i] = (f_lin, f_ang)
        return self._tau(f)

    def g(self):
        """g(q): RNEA at v = 0, qddot = 0 with the model's gravity (base acceleration -gravity)."""
        a = [None] * (self.n + 1)
        f = [None] * (self.n + 1)
        a0 = (ca.SX(-np.array(self.model.gravity.linear)), ca.SX.zeros(3))
        for i in range(1, self.n + 1):
            a[i] = self._motion_to_child(i, *(a0 if i == 1 else a[i - 1]))
            Y = self.inertias[i]
            f_lin = Y.m * a[i][0]
            f[i] = (f_lin, cross(ca.SX(Y.c), f_lin))  # a[i] angular part is zero at v = 0
        return self._tau(f)

    def M(self):
        """CRBA: composite inertias from the tip, F = Ic_i S_i carried towards the base."""
        n = self.n
        Ic = [None] + [self.inertias[i].about_origin() for i in range(1, n + 1)]
        M = ca.SX.zeros(n, n)
        for i in range(n, 0, -1):
            Sl, Sa = self.S(i)
            F = Ic[i].times(Sl, Sa)
            M[i - 1, i - 1] = dot3(Sl, F[0]) + dot3(Sa, F[1])
            for j in range(i, 1, -1):
                F = self._force_to_parent(j, *F)
                Sl, Sa = self.S(j - 1)
                M[i - 1, j - 2] = dot3(Sl, F[0]) + dot3(Sa, F[1])
                M[j - 2, i - 1] = M[i - 1, j - 2]
            if i > 1:
                Ic[i - 1] = Ic[i - 1].plus(Ic[i].to_parent(self.R[i], self.p[i]))
        return M

    # frames
    def _frame(self, name: str):
        fid = self.model.getFrameId(name)
        if fid >= len(self.model.frames):
            raise ValueError(f"frame '{name}' not found in the model")
        fr = self.model.frames[fid]
        return fr.parentJoint, snap_rotation(fr.placement.rotation), np.array(fr.placement.translation, dtype=float)

    def pose(self, name: str):
        """(b_p_F, b_R_F) of a frame."""
        i, Rf, pf = self._frame(name)
        if i == 0:
            return ca.SX(pf), ca.SX(Rf)
        return self.op[i] + matvec(self.oR[i], ca.SX(pf)), matmul(self.oR[i], ca.SX(Rf))

    def jacobian(self, name: str):
        """J (6 x n) of a frame, LOCAL_WORLD_ALIGNED, rows [v; w]."""
        i, _, pf = self._frame(name)
        p_F, _ = self.pose(name)
        J = ca.SX.zeros(6, self.n)
        for j in range(1, i + 1):
            axis = self.joints[j].axis
            z = matvec(self.oR[j], ca.SX(axis))
            if self.joints[j].kind == "R":
                # z x (p_F - p_j); for the frame's own joint p_F - p_j = oR_j pf, so the product is oR_j (axis x pf):
                # a constant cross product, exactly 0 for a frame on the joint's axis (a flange, an F/T sensor)
                J[0:3, j - 1] = matvec(self.oR[j], ca.SX(np.cross(axis, pf))) if j == i else cross(z, p_F - self.op[j])
                J[3:6, j - 1] = z
            else:
                J[0:3, j - 1] = z
        return J

    def drift(self, name: str):
        """Jdot v of a frame: its classical acceleration at qddot = 0, LOCAL_WORLD_ALIGNED."""
        i, _, pf = self._frame(name)
        if i == 0:
            return ca.SX.zeros(6)
        vel, acc = self.motion()
        vl, w = vel[i]
        al, aa = acc[i]
        pf = ca.SX(pf)
        a_F = al + cross(aa, pf) + cross(w, vl + cross(w, pf))  # spatial -> classical, at the frame's origin
        return ca.vertcat(matvec(self.oR[i], a_F), matvec(self.oR[i], aa))


# ------------------------------------------------------------------ export
def chain_functions(urdf: Path, frames, suffix: str = "", with_frames: bool = True,
                    gravity=None) -> list[ca.Function]:
    """The primitives of export.cpp (but Minv) from the chain recursions, named PREFIX + name + suffix;
    gravity: in base axes (default the URDF convention's (0, 0, -9.81))."""
    urdf = Path(urdf)
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except Exception as exc:  # pinocchio raises ValueError/RuntimeError depending on the failure
        raise ValueError(f"{urdf}: not a valid URDF: {exc}") from None
    if gravity is not None:
        model.gravity.linear = np.asarray(gravity, dtype=float)
    n = model.nv
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    ch = Chain(model, q, v, where=str(urdf))
    P = PREFIX
    out = [ca.Function(f"{P}M{suffix}", [q], [ch.M()], ["q"], ["M"]),
           ca.Function(f"{P}C_qdot{suffix}", [q, v], [ch.C_qdot()], ["q", "v"], ["C_qdot"]),
           ca.Function(f"{P}g{suffix}", [q], [ch.g()], ["q"], ["g"])]
    if with_frames:
        for name in frames:
            if not model.existFrame(name):
                raise ValueError(f"{urdf}: frame '{name}' not found in the model")
            p, R = ch.pose(name)
            out += [ca.Function(f"{P}pose_{name}", [q], [p, R], ["q"], ["p", "R"]),
                    ca.Function(f"{P}J_{name}", [q], [ch.jacobian(name)], ["q"], ["J"]),
                    ca.Function(f"{P}Jdot_qdot_{name}", [q, v], [ch.drift(name)], ["q", "v"], ["Jdot_qdot"])]
    return out

"""The MuJoCo twin: the scene of hicgen.scene compiled, stepped and measured.

The scene (robot from the same URDF as Pinocchio, table, thin object, hand pad, link capsules, F/T
site) is built by hicgen.scene; its names and SceneParams are re-exported here. Mass matrix, bias
forces, frame poses and Jacobians equal Pinocchio's to machine precision (tests/test_twin.py).

physics_step: the object-table Coulomb friction follows the actual normal force. The object is held
on the table by planar joints (x, y, yaw in ws), whose frictionloss is set before each mj_step to
mu N (x, y) and mu N r (yaw), N = -(m g + f_hand->object) . z_table from the contact forces of the
previous physics step (one step, 1 ms, old: the constraint solve that gives N also uses the friction).

contact_forces: normal forces (N, >= 0) hand-object, hand-table, object-table (N above) and the
largest per-link normal force of a robot link capsule on the table, plus the force vector the hand
exerts on the object in ws axes (contact-frame forces as mj_contactForce gives them, read from
efc_force for elliptic cones; the frame's normal points from geom1 to geom2 and the force acts on
geom2 along it). Ids, mu and r are resolved once per model (a weak-keyed cache).
Cost on this machine with 4 pad contacts: physics_step ~ mj_step + 7 us (+ 2 us with the table normal of a
contact_forces taken at the same state, as TwinPlant does), contact_forces ~ 15 us. TwinPlant runs the same
arithmetic in C (hicgen/sim/cplant.c: physics_steps, table_normal_force, contact_sums, bit for bit); these
functions are its reference (tests/test_cplant.py) and the path of the cases the C refuses.

Contact stiffness (measure_contact_stiffness, hand pressing the object with known forces 5..20 N, E
height at rest): k_e = 1.47e4 N/m, linear to 1e-4, the same at dt = 1 ms and 0.5 ms (a stiff rubber
finger pad on a plastic plate); E sinks 0.07 mm/N. impratio = 10 (elliptic cones) keeps the
soft-contact creep of the object under the pad small.

F/T sign (checked numerically in tests/test_twin.py): MuJoCo's `force`/`torque` sensors on the
site S of the hand body report the wrench the PARENT (sensor body) exerts on the CHILD subtree
(the hand), in S axes, torque about S's origin: a hand at rest, no contact, reads
f = −m s_g (pointing up), τ = −c × m s_g. The law's w_meas (docs/law.md, F/T payload
compensation) is the wrench the hand applies to the sensor, hence w_meas = −[force; torque]
(`ft_reading_to_w_meas`).
"""

from __future__ import annotations

import dataclasses
import weakref

import mujoco
import numpy as np

from hicgen.config import RobotConfig
from hicgen.robot import Robot
from hicgen.scene import (  # noqa: F401  (re-exported: the twin's public names)
    EDGE_CAMERA, FLOOR_GEOM, FOAM, FT_FORCE_SENSOR, FT_SITE, FT_TORQUE_SENSOR, HOME_KEY, LINK_BIT,
    LINK_COLLISION_PREFIX, OBJECT_BODY, OBJECT_FRICTION_NUMERIC, OBJECT_GEOM, PAD_CONTACT_GEOMS, PAD_GEOM,
    TABLE_GEOM, WS_SITE, SceneParams, b_R_ws, build_spec, quat, write_scene, ws_to_b)

_quat, _ws_to_b = quat, ws_to_b


def build_model(cfg: RobotConfig, scene: SceneParams | None = None, robot_gravcomp: bool = False) -> mujoco.MjModel:
    """Compiled twin (build_spec(cfg, scene, robot_gravcomp).compile())."""
    return build_spec(cfg, scene, robot_gravcomp).compile()


@dataclasses.dataclass(frozen=True)
class ContactForces:
    """Contact forces of the twin (N). Normal forces are >= 0; links_table is the largest per-link
    normal force of any robot link capsule on the table; hand_object_ws is the force the hand exerts on
    the object, ws axes (x, y: the drag friction; z < 0 when pressing)."""

    hand_object: float
    hand_table: float
    object_table: float
    links_table: float
    hand_object_ws: np.ndarray
    hand_table_ws: np.ndarray  # (3) the force the hand exerts on the table, ws axes (the wipe's friction)
    table_normal: float = 0.0  # N under the object as physics_step takes it: m g + the pad-object normal forces


@dataclasses.dataclass(frozen=True)
class _Ids:
    pad: frozenset
    obj_geom: int
    table_geom: int
    link_geoms: frozenset
    obj_body: int
    obj_dof: int            # first of x, y, yaw
    mu: float
    r_yaw: float
    ws_R_table: np.ndarray  # table axes in world (= ws axes)
    g_n: float              # gravity along -z_table (m/s^2)
    frictionloss: np.ndarray  # view of model.dof_frictionloss
    efc_direct: bool        # elliptic cones, condim 3 everywhere: contact forces read from efc_force
    table_axes_world: bool  # ws_R_table is exactly I: the ws force vectors are the world ones (no product)
    body_mass: np.ndarray   # view of model.body_mass (a perturbation may change a mass at reset)
    pair_kind: list         # [g1][g2] -> the class of a contact of geoms g1, g2 (_pair_kind)
    pad_object: list        # [g1][g2] -> True for a pad-object contact (either order)


_IDS: "weakref.WeakKeyDictionary[mujoco.MjModel, _Ids]" = weakref.WeakKeyDictionary()
_FN_F1_F2 = np.arange(3)  # the three efc rows of an elliptic condim-3 contact: normal, two frictional
_ZERO3 = (0.0, 0.0, 0.0)


def _pair_kind(model: mujoco.MjModel, pad, obj: int, table: int, links) -> list:
    """[g1][g2] -> what contact_sums does with a contact of geom1 g1, geom2 g2: +-1.0 pad on the object,
    +-2.0 pad on the table (the sign: + when geom2 is the object / table, the frame's normal pointing at
    it), the robot body id (int) of a link capsule on the table, None for a contact it ignores."""
    def kind(g1, g2):
        if g1 in pad or g2 in pad:
            if g2 == obj or g1 == obj:
                return 1.0 if g2 == obj else -1.0
            if g1 == table or g2 == table:
                return 2.0 if g2 == table else -2.0
            return None
        if g1 == table or g2 == table:
            link = g1 if g2 == table else g2
            if link in links:
                return int(model.geom_bodyid[link])
        return None
    return [[kind(g1, g2) for g2 in range(model.ngeom)] for g1 in range(model.ngeom)]


def _ids(model: mujoco.MjModel) -> _Ids:
    """Geom, body and dof ids the per-step functions need, resolved once per model."""
    ids = _IDS.get(model)
    if ids is None:
        gid = lambda g: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g)  # noqa: E731
        links = frozenset(i for i in range(model.ngeom) if (model.geom(i).name or "").startswith(LINK_COLLISION_PREFIX))
        obj = model.body(OBJECT_BODY).id
        if model.body_dofnum[obj] != 3:
            raise ValueError(f"body {OBJECT_BODY!r}: expected 3 planar dofs (x, y, yaw), has {model.body_dofnum[obj]}")
        mu, r_yaw = model.numeric(OBJECT_FRICTION_NUMERIC).data
        pads = frozenset(gid(g) for g in PAD_CONTACT_GEOMS)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, model.geom_quat[gid(TABLE_GEOM)])
        R = R.reshape(3, 3)
        og, tg, ng = gid(OBJECT_GEOM), gid(TABLE_GEOM), model.ngeom
        ids = _Ids(pad=pads, obj_geom=og,
                   table_geom=tg, link_geoms=links, obj_body=obj,
                   obj_dof=int(model.body_dofadr[obj]), mu=float(mu), r_yaw=float(r_yaw), ws_R_table=R,
                   g_n=-float(model.opt.gravity @ R[:, 2]), frictionloss=model.dof_frictionloss,
                   efc_direct=bool(model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and np.all(model.pair_dim == 3)
                                   and np.all(model.geom_condim[model.geom_contype != 0] == 3)
                                   and np.all(model.geom_condim[model.geom_conaffinity != 0] == 3)),
                   table_axes_world=bool(np.array_equal(R, np.eye(3))), body_mass=model.body_mass,
                   pair_kind=_pair_kind(model, pads, og, tg, links),
                   pad_object=[[(g1 == og and g2 in pads) or (g2 == og and g1 in pads) for g2 in range(ng)]
                               for g1 in range(ng)])
        _IDS[model] = ids
    return ids


def _frame_forces(model: mujoco.MjModel, data: mujoco.MjData, ids: "_Ids", rows: list[int]) -> list[list[float]]:
    """[fn, f1, f2] of those contacts in their frames, as mj_contactForce gives them; read straight
    from efc_force when the cone is elliptic and every contact has condim 3 (stored in that order)."""
    if ids.efc_direct:
        if data.nefc <= 256:  # a few contacts' worth: the whole efc_force as floats, sliced (no gather)
            efc, adr = data.efc_force.tolist(), data.contact.efc_address.tolist()
            return [efc[adr[i]:adr[i] + 3] for i in rows]
        return data.efc_force[data.contact.efc_address[rows][:, None] + _FN_F1_F2].tolist()
    f6, out = np.zeros(6), []
    for i in rows:
        mujoco.mj_contactForce(model, data, i, f6)
        out.append(f6[:3].tolist())
    return out


def contact_sums(model: mujoco.MjModel, data: mujoco.MjData, ids: "_Ids | None" = None) -> tuple:
    """The contact forces as plain floats: (hand_object, hand_table, object_table, links_table, hand_object_ws
    (3-tuple), hand_table_ws (3-tuple), table_normal); contact_forces() is this as a ContactForces. Each
    contact's class comes from a geom-pair table built once per model (_Ids.pair_kind); no contact: the
    constant sums of an empty set."""
    ids = ids or _ids(model)
    weight = ids.body_mass.item(ids.obj_body) * ids.g_n
    if not data.ncon:  # the sums of the loop below over no contact, as the same float expressions
        return 0.0, 0.0, max(0.0, weight - 0.0), 0.0, _ZERO3, _ZERO3, weight + 0.0
    hand_object = hand_table = 0.0
    f_ho, f_ht = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]  # world axes
    per_link: dict[int, float] = {}
    con, kind_of = data.contact, ids.pair_kind
    rows, kinds = [], []
    for i, (g1, g2) in enumerate(con.geom.tolist()):
        kind = kind_of[g1][g2]
        if kind is not None:
            rows.append(i)
            kinds.append(kind)
    if rows:
        frames = con.frame.tolist()
        for i, kind, (fn, f1, f2) in zip(rows, kinds, _frame_forces(model, data, ids, rows)):
            if isinstance(kind, float):  # +-1: pad on the object, +-2: pad on the table (sign: geom2 is it)
                f, sign = (f_ho, kind) if abs(kind) == 1.0 else (f_ht, kind / 2.0)
                if abs(kind) == 1.0:
                    hand_object += fn
                else:
                    hand_table += fn
                n0, n1, n2, t0, t1, t2, u0, u1, u2 = frames[i]
                f[0] += sign * (fn * n0 + f1 * t0 + f2 * u0)
                f[1] += sign * (fn * n1 + f1 * t1 + f2 * u1)
                f[2] += sign * (fn * n2 + f1 * t2 + f2 * u2)
            else:
                per_link[kind] = per_link.get(kind, 0.0) + fn
    if ids.table_axes_world:  # R = I exactly: R^T f = f and f . R[:, 2] = f_z, bit for bit (no product)
        object_table, ws_ho, ws_ht = max(0.0, weight - f_ho[2]), tuple(f_ho), tuple(f_ht)
    else:
        a_ho, a_ht = np.array(f_ho), np.array(f_ht)
        object_table = max(0.0, weight - float(a_ho @ ids.ws_R_table[:, 2]))
        ws_ho, ws_ht = tuple((ids.ws_R_table.T @ a_ho).tolist()), tuple((ids.ws_R_table.T @ a_ht).tolist())
    return (max(0.0, hand_object), max(0.0, hand_table), object_table, max(per_link.values(), default=0.0),
            ws_ho, ws_ht, weight + hand_object)


def contact_forces(model: mujoco.MjModel, data: mujoco.MjData) -> ContactForces:
    """Contact forces of the current contact set (those of the last mj_forward / mj_step)."""
    ho, ht, ot, lt, ws_ho, ws_ht, normal = contact_sums(model, data)
    return ContactForces(hand_object=ho, hand_table=ht, object_table=ot, links_table=lt,
                         hand_object_ws=np.array(ws_ho), hand_table_ws=np.array(ws_ht), table_normal=normal)


def table_normal_force(model: mujoco.MjModel, data: mujoco.MjData, ids: "_Ids | None" = None) -> float:
    """N on the table under the object: m g + the pad-object normal forces (the object's top face is
    parallel to the table, so the contact normals are the table normal; = contact_forces().object_table
    up to the friction forces' projection on a tilted contact)."""
    ids = ids or _ids(model)
    n = ids.body_mass.item(ids.obj_body) * ids.g_n
    if data.ncon:
        pad_object = ids.pad_object
        rows = [i for i, (g1, g2) in enumerate(data.contact.geom.tolist()) if pad_object[g1][g2]]
        if rows:
            n += sum(f[0] for f in _frame_forces(model, data, ids, rows))
    return n


def set_table_friction(model: mujoco.MjModel, normal_force: float, ids: "_Ids | None" = None) -> None:
    """Object planar-joint frictionloss for a normal force N on the table: mu N (x, y), mu N r (yaw)."""
    ids = ids or _ids(model)
    f, fl, a = ids.mu * max(0.0, float(normal_force)), ids.frictionloss, ids.obj_dof
    fl[a] = fl[a + 1] = f
    fl[a + 2] = f * ids.r_yaw


def physics_step(model: mujoco.MjModel, data: mujoco.MjData, table_normal: float | None = None,
                 ids: "_Ids | None" = None) -> None:
    """One mj_step with the table friction set from the last step's actual normal force (Coulomb);
    table_normal: that force when already known for this state (contact_forces(model, data).table_normal);
    ids: _ids(model) when the caller holds it."""
    ids = ids or _ids(model)
    set_table_friction(model, table_normal_force(model, data, ids) if table_normal is None else table_normal, ids)
    mujoco.mj_step(model, data)


def physics_steps(model: mujoco.MjModel, data: mujoco.MjData, n: int, table_normal: float | None = None,
                  ids: "_Ids | None" = None) -> None:
    """n physics_step calls in turn (table_normal for the first one only), what they look up bound once:
    the same friction values, the same mj_step calls (a control period of n physics steps)."""
    ids = ids or _ids(model)
    fl, a, mu, r_yaw, step = ids.frictionloss, ids.obj_dof, ids.mu, ids.r_yaw, mujoco.mj_step
    for _ in range(n):
        normal = table_normal_force(model, data, ids) if table_normal is None else table_normal
        table_normal = None
        f = mu * max(0.0, float(normal))  # = set_table_friction(model, normal, ids)
        fl[a] = fl[a + 1] = f
        fl[a + 2] = f * r_yaw
        step(model, data)


def robot_joint_ids(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the robot's joints (every joint not on the object), in URDF order."""
    obj = model.body(OBJECT_BODY).id
    return np.array([j for j in range(model.njnt) if model.jnt_bodyid[j] != obj])


def joint_qpos_adr(model: mujoco.MjModel) -> np.ndarray:
    """qpos addresses of the robot joints (q = data.qpos[joint_qpos_adr(model)])."""
    return model.jnt_qposadr[robot_joint_ids(model)]


def joint_dof_adr(model: mujoco.MjModel) -> np.ndarray:
    """dof addresses of the robot joints (qdot = data.qvel[adr], B = full M[np.ix_(adr, adr)])."""
    return model.jnt_dofadr[robot_joint_ids(model)]


def ft_sensor_adr(model: mujoco.MjModel) -> tuple[slice, slice]:
    """sensordata slices of the F/T force and torque readings (S axes, parent-on-child)."""
    out = []
    for name in (FT_FORCE_SENSOR, FT_TORQUE_SENSOR):
        adr = model.sensor_adr[model.sensor(name).id]
        out.append(slice(int(adr), int(adr) + 3))
    return out[0], out[1]


def ft_reading_to_w_meas(force: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """MuJoCo's parent-on-hand reading -> law's w_meas = wrench hand-on-sensor, S axes (docs/law.md)."""
    return -np.concatenate([force, torque])


def payload_body_ids(model: mujoco.MjModel) -> np.ndarray:
    """Bodies past the F/T sensor (the body of FT_SITE and its subtree): the payload the sensor weighs."""
    root = int(model.site_bodyid[model.site(FT_SITE).id])
    out = []
    for b in range(model.nbody):
        a = b
        while a not in (0, root):
            a = int(model.body_parentid[a])
        if a == root:
            out.append(b)
    return np.array(out, dtype=int)


def object_body_id(model: mujoco.MjModel) -> int:
    """Body id of the thin object."""
    return model.body(OBJECT_BODY).id


def table_edge_x_ws(scene: SceneParams | None = None) -> float:
    """x_ws of the table border the object is dragged over (table top spans x_ws <= this)."""
    return (scene or SceneParams()).table_edge_x_ws


def _orientation_error(R_des: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector of R_des Rᵀ (world axes)."""
    q_des, q, q_err, w = _quat(R_des), _quat(R), np.zeros(4), np.zeros(3)
    mujoco.mju_negQuat(q, q)
    mujoco.mju_mulQuat(q_err, q_des, q)
    mujoco.mju_quat2Vel(w, q_err, 1.0)
    return w


class PressController:
    """Test controller (not the generated law) for scene checks: tool down, E held at p_des in x, y
    (PD), pressing with a known force F along −z_ws: τ = C q̇ + G + J_Eᵀ w − d q̇, written to
    qfrc_applied. Gains for these checks only."""

    kp, dp, ko, do, dq = 2000.0, 60.0, 20.0, 0.3, 0.2

    def __init__(self, cfg: RobotConfig, model: mujoco.MjModel):
        self.model, self.R = model, b_R_ws(cfg)
        self.dadr = joint_dof_adr(model)
        self.body = model.body(cfg.frames.end_effector).id
        self.jacp, self.jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))

    def __call__(self, data: mujoco.MjData, p_des: np.ndarray, F: float, v_des=(0.0, 0.0)) -> None:
        """Sets data.qfrc_applied (needs mj_forward first); p_des in the base, v_des (x, y) in ws (m/s)."""
        R, dadr = self.R, self.dadr
        mujoco.mj_jacBody(self.model, data, self.jacp, self.jacr, self.body)
        Jp, Jr = self.jacp[:, dadr], self.jacr[:, dadr]
        v, w = R.T @ (Jp @ data.qvel[dadr]), Jr @ data.qvel[dadr]
        e = R.T @ (p_des - data.xpos[self.body])
        f_ws = np.array([self.kp * e[0] + self.dp * (v_des[0] - v[0]), self.kp * e[1] + self.dp * (v_des[1] - v[1]),
                         -F - self.dp * v[2]])
        t = self.ko * _orientation_error(R, data.xmat[self.body].reshape(3, 3)) - self.do * w
        data.qfrc_applied[dadr] = data.qfrc_bias[dadr] + Jp.T @ (R @ f_ws) + Jr.T @ t - self.dq * data.qvel[dadr]


def press_start_q(cfg: RobotConfig, scene: SceneParams, q0=None) -> np.ndarray:
    """IK pose with the pad 1 mm above the object's centre, tool down."""
    from hicgen.ik import solve_ik

    z = scene.table_height_offset + scene.object_size[2] + scene.foam_thickness + 1e-3
    return solve_ik(cfg, (*scene.object_xy_ws, z), np.eye(3), np.array(Robot.of(cfg).q_home if q0 is None else q0),
                    np.random.default_rng(0))


def measure_contact_stiffness(cfg: RobotConfig, scene: SceneParams | None = None, q0=None,
                              forces=(5.0, 10.0, 15.0, 20.0), settle_time: float = 1.5):
    """k_e (N/m) seen by E pressing the object on the table: slope of press force vs E height.

    The hand, tool down over the object's centre, presses along −z_ws with a known force F under
    PressController for settle_time; at rest, F = k_e (z_0 − ws_z_E). Returns (k_e, forces, ws_z_E)
    with k_e the least-squares slope −dF/dz of the pad-object contact (the object's planar joints
    hold it rigidly on the table).
    """
    scene = scene or SceneParams()
    model = build_model(cfg, scene)
    data = mujoco.MjData(model)
    qadr = joint_qpos_adr(model)
    ctrl = PressController(cfg, model)
    R = b_R_ws(cfg)
    p_des = _ws_to_b(cfg, (*scene.object_xy_ws, scene.table_height_offset + scene.object_size[2]))
    q = press_start_q(cfg, scene, q0)
    heights = []
    for F in forces:
        mujoco.mj_resetData(model, data)
        data.qpos[qadr] = q
        for _ in range(round(settle_time / model.opt.timestep)):
            mujoco.mj_forward(model, data)
            ctrl(data, p_des, F)
            physics_step(model, data)
        mujoco.mj_forward(model, data)
        heights.append((R.T @ (data.xpos[ctrl.body] - np.array(cfg.frames.b_p_ws)))[2])
    forces, heights = np.array(forces), np.array(heights)
    k_e = -np.polyfit(heights, forces, 1)[0]
    return k_e, forces, heights

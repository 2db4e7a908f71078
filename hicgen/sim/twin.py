"""The MuJoCo twin: the configured robot, from the same URDF as Pinocchio, plus the table scene.

Robot: `mujoco.MjSpec` loads cfg.urdf with `fusestatic` off, so every URDF link (sensor plate,
sensor, hand, contact point) stays a body, `discardvisual` off (keeps the visual capsules), and
`inertiafromgeom` off, so the URDF inertials are the only masses (geoms added here never change the
dynamics). The root link sits at the world origin with identity orientation (b = world). Joint
damping, friction and armature are zero, as in the URDF; no gravcomp. Each joint gets a `motor`
(gear 1, ctrlrange = ±cfg.torque_limits); MuJoCo's URDF loader also turns each joint's effort limit
into its actuatorfrcrange. Mass matrix, bias forces, frame poses and Jacobians equal Pinocchio's to
machine precision (tests/test_twin.py).

Scene (SceneParams): a table box whose top face is the ws plane (z_ws up, pose b_p_ws, b_rpy_ws
from cfg.frames), a thin box object on it with a free joint (its dofs come after the robot's), and
a flat square pad on the end-effector body E whose bottom face contains E's origin (z_E points back
up the tool). Only explicit contact pairs collide: pad-object, object-table, pad-table; every geom
has contype = conaffinity = 0 (robot link capsules are visual only, group 1).

Contact model (pad spheres-object, pad spheres-table): solref = (timeconst 0.02 s, dampratio 1),
the positive form, so MuJoCo scales spring and damper to the effective mass; solimp d = dmin =
dmax = 0.9, so the impedance does not depend on depth and the contact is a linear spring.
Measured by `measure_contact_stiffness` (hand pressing the object with known forces 5..20 N, E
height at rest): k_e = 1.47e4 N/m, linear to 1e-4, the same at dt = 1 ms and 0.5 ms (a stiff
rubber finger pad on a plastic plate); E sinks 0.07 mm/N. impratio = 10 (elliptic cones) keeps
the soft-contact creep of the object under the pad small. The table friction acts on the object's
planar joints as dry friction with a near-rigid impedance (solimp_friction 0.999).

F/T sign (checked numerically in tests/test_twin.py): MuJoCo's `force`/`torque` sensors on the
site S of the hand body report the wrench the PARENT (sensor body) exerts on the CHILD subtree
(the hand), in S axes, torque about S's origin: a hand at rest, no contact, reads
f = −m s_g (pointing up), τ = −c × m s_g. The law's w_meas (docs/law.md, F/T payload
compensation) is the wrench the hand applies to the sensor, hence w_meas = −[force; torque]
(`ft_reading_to_w_meas`).

Scene file: `write_scene` writes spec.to_xml(), which MuJoCo rounds to 6 significant digits; a model
loaded from it differs from build_model's at ~1e-7 relative (M). Simulate with build_model.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from hicgen.config import RobotConfig

TABLE_GEOM = "table"
OBJECT_BODY = "object"
OBJECT_GEOM = "object"
PAD_GEOM = "hand_pad"          # visual pad; it collides through its corner spheres
PAD_CONTACT_GEOMS = tuple(f"hand_pad_{i}" for i in range(4))
FT_SITE = "ft_site"
FT_FORCE_SENSOR = "ft_force"
FT_TORQUE_SENSOR = "ft_torque"
WS_SITE = "ws"


@dataclasses.dataclass(frozen=True)
class SceneParams:
    """Scene values not in the robot config (SI units; positions in ws, z_ws up)."""

    timestep: float = 1e-3  # physics step (s); the control loop runs at 1 kHz
    integrator: str = "implicitfast"  # mjtIntegrator name without the mjINT_ prefix
    cone: str = "elliptic"  # friction cone: "elliptic" or "pyramidal"
    impratio: float = 10.0  # friction/normal impedance ratio: holds the object with ~1 % creep
    table_size: tuple[float, float, float] = (0.6, 0.8, 0.04)  # along x_ws, y_ws, thickness
    table_edge_x_ws: float = 0.15  # x_ws of the table border the object is dragged over (+x side)
    table_center_y_ws: float = 0.0
    object_size: tuple[float, float, float] = (0.150, 0.100, 0.003)  # thin box, x, y, z
    object_mass: float = 0.1
    object_xy_ws: tuple[float, float] = (0.0, 0.0)  # initial centre; it starts resting on the top
    pad_size: tuple[float, float, float] = (0.05, 0.05, 0.005)  # flat box on E, x, y, thickness
    # The object slides on the table top through planar joints (x, y, yaw in ws) with Coulomb friction
    # at the design normal load: MuJoCo's soft contacts between a 0.1 kg plate and the table chatter
    # while sliding (the active contact set flickers at ~200 Hz and the normal force jumps 0..2x), which
    # no solver setting removed; a planar joint keeps the table rigid and the friction smooth.
    object_friction_load: float = 5.0  # normal load (N) of the hand at which the table friction is set
    foam_thickness: float = 0.0  # > 0: a virtual foam layer on the object top (contact margin), as the
    # seed's simulation had; pair it with a soft contact_solref (see FOAM below)
    pad_contact_radius: float = 0.004  # four spheres under the pad's corners touch: stable contact points
    # (box-box contacts flicker between 1 and 4 points while sliding, which makes the force jump)
    contact_solref: tuple[float, float] = (0.02, 1.0)  # (timeconst s, dampratio)
    contact_solimp: tuple[float, float, float, float, float] = (0.9, 0.9, 0.001, 0.5, 2.0)
    friction_hand_object: float = 1.0  # must exceed friction_object_table or the object stays
    friction_object_table: float = 0.3
    friction_hand_table: float = 1.0
    link_radius: float = 0.03  # visual capsules between joint origins


# The seed's Gazebo setup: a soft foam layer (k_e ~ 5e2 N/m measured by measure_contact_stiffness),
# on which its gains K_f = 2..3, B_f = 25..45 are well damped.
FOAM = SceneParams(foam_thickness=0.02, contact_solref=(0.11, 1.0))


def b_R_ws(cfg: RobotConfig) -> np.ndarray:
    """Table rotation in the base, URDF rpy convention Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = cfg.frames.b_rpy_ws
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return Rz @ Ry @ Rx


def _quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return q


def _ws_to_b(cfg: RobotConfig, ws_p) -> np.ndarray:
    return np.array(cfg.frames.b_p_ws) + b_R_ws(cfg) @ np.asarray(ws_p, dtype=float)


def _robot_spec(cfg: RobotConfig) -> mujoco.MjSpec:
    """The URDF as an MjSpec: no body fusion, URDF inertials only, base at the world origin."""
    spec = mujoco.MjSpec.from_file(str(cfg.urdf))
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = False  # the URDF loader's default would drop the link capsules
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    base = _body(spec, cfg.frames.base, "base")
    if base.parent.name != "world":
        raise ValueError(f"{cfg.urdf}: frames.base {cfg.frames.base!r} is not the root link")
    if np.any(base.pos != 0.0) or np.any(base.quat != (1.0, 0.0, 0.0, 0.0)):
        raise ValueError(f"{cfg.urdf}: root link {cfg.frames.base!r} must be at the world origin")
    return spec


def _body(spec: mujoco.MjSpec, name: str, field: str) -> mujoco.MjsBody:
    """The body of URDF link `name`; ValueError naming the config field if there is none."""
    body = spec.body(name)
    if body is None:
        raise ValueError(f"frames.{field}: {name!r} is not a link (MuJoCo body) of the URDF")
    return body


def _add_link_visuals(base: mujoco.MjsBody, radius: float) -> None:
    """A capsule from each body's origin to each child's origin (cylinder into a leaf body)."""
    for child in base.bodies:
        offset = np.array(child.pos)
        if np.linalg.norm(offset) > 1e-9:
            kind = mujoco.mjtGeom.mjGEOM_CAPSULE if child.bodies else mujoco.mjtGeom.mjGEOM_CYLINDER
            base.add_geom(name=f"visual_{child.name}", type=kind, size=[radius, 0.0, 0.0],
                          fromto=[0.0, 0.0, 0.0, *offset], contype=0, conaffinity=0, group=1,
                          rgba=[0.9, 0.5, 0.1, 1.0])
        _add_link_visuals(child, radius)


def build_spec(cfg: RobotConfig, scene: SceneParams | None = None, robot_gravcomp: bool = False) -> mujoco.MjSpec:
    """Robot from cfg.urdf + table, thin object, hand pad, F/T site and sensors, joint motors.

    robot_gravcomp: the robot compensates its own gravity (FRI joint-impedance mode, K_j = 0): every
    robot body gets gravcomp = 1 (MuJoCo counts gravcomp bodies at compile time, so set it here)."""
    scene = scene or SceneParams()
    spec = _robot_spec(cfg)
    if robot_gravcomp:
        for body in spec.bodies:
            if body.name != "world":
                body.gravcomp = 1.0
    spec.modelname = f"{cfg.name}_twin"
    spec.option.timestep = scene.timestep
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{scene.integrator.upper()}")
    spec.option.cone = getattr(mujoco.mjtCone, f"mjCONE_{scene.cone.upper()}")
    spec.option.impratio = scene.impratio
    joints = [j.name for j in spec.joints]  # only the URDF's joints exist at this point

    _add_link_visuals(_body(spec, cfg.frames.base, "base"), scene.link_radius)

    world, R = spec.worldbody, b_R_ws(cfg)
    q_ws = _quat(R)
    world.add_site(name=WS_SITE, pos=list(cfg.frames.b_p_ws), quat=q_ws, size=[0.01, 0, 0], group=2)
    tx, ty, tz = scene.table_size
    world.add_geom(name=TABLE_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX, size=[tx / 2, ty / 2, tz / 2],
                   pos=_ws_to_b(cfg, (scene.table_edge_x_ws - tx / 2, scene.table_center_y_ws, -tz / 2)),
                   quat=q_ws, contype=0, conaffinity=0, rgba=[0.6, 0.6, 0.6, 1.0])

    ox, oy, oz = scene.object_size
    obj = world.add_body(name=OBJECT_BODY, pos=_ws_to_b(cfg, (*scene.object_xy_ws, oz / 2)), quat=q_ws,
                         mass=scene.object_mass, explicitinertial=True, ipos=[0.0, 0.0, 0.0],
                         inertia=[scene.object_mass / 12 * (b * b + c * c)
                                  for b, c in ((oy, oz), (ox, oz), (ox, oy))])
    # planar joints in ws axes (the body frame is ws-aligned): dry friction mu (N_load + m g) on x, y,
    # and mu (N_load + m g) r on yaw with r = a quarter of the object's diagonal.
    f_t = scene.friction_object_table * (scene.object_friction_load + scene.object_mass * 9.81)
    r_yaw = 0.25 * float(np.hypot(ox, oy))
    for name, kind, axis, loss in ((f"{OBJECT_BODY}_x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0], f_t),
                                   (f"{OBJECT_BODY}_y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0], f_t),
                                   (f"{OBJECT_BODY}_yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1], f_t * r_yaw)):
        obj.add_joint(name=name, type=kind, axis=axis, frictionloss=loss, solimp_friction=[0.999, 0.999, 0.001, 0.5, 2.0])
    obj.add_geom(name=OBJECT_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX, size=[ox / 2, oy / 2, oz / 2],
                 contype=0, conaffinity=0, rgba=[0.2, 0.4, 0.9, 1.0])

    px, py, pz = scene.pad_size
    ee = _body(spec, cfg.frames.end_effector, "end_effector")
    ee.add_geom(name=PAD_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX, size=[px / 2, py / 2, pz / 2],
                pos=[0.0, 0.0, pz / 2], contype=0, conaffinity=0, rgba=[0.2, 0.8, 0.2, 1.0])
    r = scene.pad_contact_radius
    for name, (sx, sy) in zip(PAD_CONTACT_GEOMS, ((1, 1), (-1, 1), (-1, -1), (1, -1))):
        ee.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0],
                    pos=[sx * (px / 2 - r), sy * (py / 2 - r), r], contype=0, conaffinity=0,
                    rgba=[0.1, 0.5, 0.1, 1.0])
    pairs = [(g, OBJECT_GEOM, scene.friction_hand_object) for g in PAD_CONTACT_GEOMS]
    pairs += [(g, TABLE_GEOM, scene.friction_hand_table) for g in PAD_CONTACT_GEOMS]
    for g1, g2, mu in pairs:
        spec.add_pair(name=f"{g1}-{g2}", geomname1=g1, geomname2=g2, condim=3,
                      friction=[mu, mu, 0.0, 0.0, 0.0], solref=list(scene.contact_solref),
                      solimp=list(scene.contact_solimp), margin=scene.foam_thickness if g2 == OBJECT_GEOM else 0.0)

    _body(spec, cfg.frames.sensor, "sensor").add_site(name=FT_SITE, size=[0.005, 0, 0], group=2)
    for name, kind in ((FT_FORCE_SENSOR, mujoco.mjtSensor.mjSENS_FORCE),
                       (FT_TORQUE_SENSOR, mujoco.mjtSensor.mjSENS_TORQUE)):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=FT_SITE)

    if len(cfg.torque_limits) != len(joints):
        raise ValueError(f"{cfg.path}: {len(cfg.torque_limits)} torque limits for {len(joints)} joints")
    for name, limit in zip(joints, cfg.torque_limits):
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.gear[0] = 1.0
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-limit, limit]
    return spec


def build_model(cfg: RobotConfig, scene: SceneParams | None = None, robot_gravcomp: bool = False) -> mujoco.MjModel:
    """Compiled twin (build_spec(cfg, scene, robot_gravcomp).compile())."""
    return build_spec(cfg, scene, robot_gravcomp).compile()


def write_scene(cfg: RobotConfig, path: str | Path, scene: SceneParams | None = None) -> Path:
    """Write the twin's MJCF (spec.to_xml()) atomically; identical inputs give identical bytes."""
    spec = build_spec(cfg, scene)
    spec.compile()  # validates the spec; to_xml writes the compiled (canonical) form
    text = spec.to_xml().encode()
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "wb") as f:
        f.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)
    return path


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


def measure_contact_stiffness(cfg: RobotConfig, scene: SceneParams | None = None, q0=None,
                              forces=(5.0, 10.0, 15.0, 20.0), settle_time: float = 1.5):
    """k_e (N/m) seen by E pressing the object on the table: slope of press force vs E height.

    The hand, tool down over the object's centre, presses along −z_ws with a known force F under a
    test controller τ = C q̇ + G + J_Eᵀ w (w: −F along z_ws, PD on x, y and attitude, joint damping;
    gains for this check only) for settle_time; at rest, F = k_e (z_0 − ws_z_E). Returns
    (k_e, forces, ws_z_E) with k_e the least-squares slope −dF/dz: pad-object and object-table
    contacts in series.
    """
    scene = scene or SceneParams()
    model = build_model(cfg, scene)
    data = mujoco.MjData(model)
    qadr, dadr = joint_qpos_adr(model), joint_dof_adr(model)
    body = model.body(cfg.frames.end_effector).id
    R = b_R_ws(cfg)
    p_des = _ws_to_b(cfg, (*scene.object_xy_ws, scene.object_size[2]))
    from hicgen.sim.ik import solve_ik

    q = solve_ik(cfg, (*scene.object_xy_ws, scene.object_size[2] + scene.foam_thickness + 1e-3), np.eye(3),
                 np.array(cfg.q_home if q0 is None else q0), np.random.default_rng(0))
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    kp, dp, ko, do, dq = 2000.0, 60.0, 20.0, 0.3, 0.2
    heights = []
    for F in forces:
        mujoco.mj_resetData(model, data)
        data.qpos[qadr] = q
        for _ in range(round(settle_time / model.opt.timestep)):
            mujoco.mj_forward(model, data)
            mujoco.mj_jacBody(model, data, jacp, jacr, body)
            Jp, Jr = jacp[:, dadr], jacr[:, dadr]
            v, w = Jp @ data.qvel[dadr], Jr @ data.qvel[dadr]
            f = R @ (np.array([1.0, 1.0, 0.0]) * (kp * (R.T @ (p_des - data.xpos[body])) - dp * (R.T @ v))
                     - np.array([0.0, 0.0, F + dp * (R.T @ v)[2]]))
            t = ko * _orientation_error(R, data.xmat[body].reshape(3, 3)) - do * w
            data.qfrc_applied[dadr] = data.qfrc_bias[dadr] + Jp.T @ f + Jr.T @ t - dq * data.qvel[dadr]
            mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        heights.append((R.T @ (data.xpos[body] - np.array(cfg.frames.b_p_ws)))[2])
    forces, heights = np.array(forces), np.array(heights)
    k_e = -np.polyfit(heights, forces, 1)[0]
    return k_e, forces, heights


# --- STAND-IN (engineer T, until engineer P's twin branch is merged; the lead keeps P's versions) ---
@dataclasses.dataclass(frozen=True)
class ContactForces:
    """Contact forces of one physics state (N, normal forces >= 0; plant contract)."""

    hand_object: float
    hand_table: float
    object_table: float
    links_table: float
    hand_object_ws: np.ndarray  # (3) force the hand exerts on the object, ws axes
    hand_table_ws: np.ndarray   # (3) force the hand exerts on the table, ws axes (beyond the contract: wipe gate)


def physics_step(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """STAND-IN: one mj_step (P's version adds the twin's per-step physics)."""
    mujoco.mj_step(model, data)


def contact_forces(model: mujoco.MjModel, data: mujoco.MjData) -> ContactForces:
    """STAND-IN: contact forces from data.cfrc_ext, which MuJoCo fills during the step for the F/T
    sensors (mj_rnePostConstraint): only the pad touches the object (planar joints, no table contact),
    so the object's external force is the hand's on it; the hand's on the table is minus E's external
    force minus that. Normals are z_ws (flat object, table top). Links never touch (visual).
    (A Python loop over the contacts costs ~13 us a tick; this ~3 us.)"""
    obj, E, ws_R_b, weight, none = _contact_ids(model)
    if data.ncon == 0:
        return none
    f_obj = data.cfrc_ext[obj, 3:6].copy()
    f_tab = -data.cfrc_ext[E, 3:6] - f_obj
    if ws_R_b is not None:
        f_obj, f_tab = ws_R_b @ f_obj, ws_R_b @ f_tab
    n_obj, n_tab = -float(f_obj[2]), -float(f_tab[2])
    return ContactForces(n_obj, n_tab, n_obj + weight, 0.0, f_obj, f_tab)


_CONTACT_IDS: dict[int, tuple] = {}  # one entry: the last model seen


def _contact_ids(model: mujoco.MjModel) -> tuple:
    """STAND-IN helper: object and hand (E) body ids, ws_R_b (None when ws axes are the world's; the
    ws site sits in the world body), the object weight, and the no-contact value."""
    hit = _CONTACT_IDS.get(id(model))
    if hit is None or hit[0] is not model:
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, model.site_quat[model.site(WS_SITE).id])
        weight = float(model.body_mass[model.body(OBJECT_BODY).id]) * float(-model.opt.gravity[2])
        zero = np.zeros(3)
        zero.flags.writeable = False
        ws_R_b = None if np.allclose(R, np.eye(3).ravel(), rtol=0.0, atol=1e-15) else R.reshape(3, 3).T
        hand = int(model.geom_bodyid[model.geom(PAD_CONTACT_GEOMS[0]).id])
        hit = (model, model.body(OBJECT_BODY).id, hand, ws_R_b, weight, ContactForces(0.0, 0.0, weight, 0.0, zero, zero))
        _CONTACT_IDS.clear()
        _CONTACT_IDS[id(model)] = hit
    return hit[1:]

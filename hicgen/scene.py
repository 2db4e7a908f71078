"""The MuJoCo scene of the twin as an MjSpec: the configured robot from its URDF, the table, the thin
object, the hand pad, the F/T sensor, joint motors, and what a viewer needs (lights, floor, sky,
camera, keyframe). Used by codegen (generated/<robot>/scene.xml) and by the simulation (hicgen.sim.twin).

Robot: `mujoco.MjSpec` loads cfg.urdf with `fusestatic` off, so every URDF link (sensor plate,
sensor, hand, contact point) stays a body, `discardvisual` off, and `inertiafromgeom` off, so the
URDF inertials are the only masses (geoms added here never change the dynamics). The root link sits
at the world origin with identity orientation (b = world). Joint damping is the URDF's (the runtime
compensates it: joint_viscous), Coulomb friction and armature are zero. Each joint gets a `motor` (gear 1, ctrlrange = ±cfg.torque_limits).
robot_gravcomp (the robot compensates its own gravity, FRI joint-impedance mode with K_j = 0): every
robot body gets gravcomp = 1.

Links: a visual capsule (group 1) from each body's origin to each child's origin, and a collision
capsule along the same segment (group 3, hidden by default) that collides with the table only
(contype LINK_BIT against the table's conaffinity; no link has a conaffinity, so no self-collision).
The hand's capsules (bodies rigidly attached to E) are clipped to stay above the pad's top face: the
pad's corner spheres are the hand's bottom.

Scene (SceneParams): a table box whose top face is the ws plane (z_ws up, pose b_p_ws, b_rpy_ws
from cfg.frames) shifted by the true-plant `table_height_offset`, a thin box object on it held by
planar joints (x, y, yaw in ws; its dofs come after the robot's), and a flat square pad on the
end-effector body E whose bottom face contains E's origin (z_E points back up the tool). Explicit
contact pairs: pad spheres-object, pad spheres-table; plus link capsules-table by contype.

Contact model: solref = (timeconst, dampratio 1) in the positive form, so MuJoCo scales spring and
damper to the effective mass; solimp d = dmin = dmax = 0.9, so the contact is a linear spring
(k_e = 1.47e4 N/m hand on object, measured by hicgen.sim.twin.measure_contact_stiffness).
stiffness_scale s divides the timeconst by sqrt(s): k ~ 1/timeconst^2, so k_e scales by s.
Table friction: Coulomb dry friction on the object's planar joints (frictionloss mu N on x, y and
mu N r on yaw), with N the actual normal force set each physics step by hicgen.sim.twin.physics_step;
the compiled value is the object's own weight (N = m g, at rest). mu and r are stored in the model
as the numeric OBJECT_FRICTION_NUMERIC = (mu, r).

Scene file: `write_scene` writes spec.to_xml() (6 significant digits; simulate with build_model).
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
FLOOR_GEOM = "floor"
OBJECT_BODY = "object"
OBJECT_GEOM = "object"
PAD_GEOM = "hand_pad"          # visual pad; it collides through its corner spheres
PAD_CONTACT_GEOMS = tuple(f"hand_pad_{i}" for i in range(4))
LINK_COLLISION_PREFIX = "collision_"  # + child body name: capsule on the parent body
LINK_BIT = 2                   # contype of the link capsules = conaffinity of the table
FT_SITE = "ft_site"
FT_FORCE_SENSOR = "ft_force"
FT_TORQUE_SENSOR = "ft_torque"
WS_SITE = "ws"
HOME_KEY = "home"
EDGE_CAMERA = "edge"           # looks along the table border the object is dragged over
OBJECT_FRICTION_NUMERIC = "object_table_friction"  # (mu, r_yaw)
G = 9.81                       # only for the design values below; the physics uses model.opt.gravity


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
    # mu N from the actual normal force (physics_step): MuJoCo's soft contacts between a 0.1 kg plate and
    # the table chatter while sliding (the active contact set flickers at ~200 Hz and the normal force
    # jumps 0..2x), which no solver setting removed; a planar joint keeps the table rigid.
    foam_thickness: float = 0.0  # > 0: a virtual foam layer on the object top (contact margin), as the
    # seed's simulation had; pair it with a soft contact_solref (see FOAM below)
    pad_contact_radius: float = 0.004  # four spheres under the pad's corners touch: stable contact points
    # (box-box contacts flicker between 1 and 4 points while sliding, which makes the force jump)
    contact_solref: tuple[float, float] = (0.02, 1.0)  # (timeconst s, dampratio), before stiffness_scale
    contact_solimp: tuple[float, float, float, float, float] = (0.9, 0.9, 0.001, 0.5, 2.0)
    friction_hand_object: float = 1.0  # must exceed friction_object_table or the object stays
    friction_object_table: float = 0.3
    friction_hand_table: float = 1.0
    friction_link_table: float = 0.5
    link_radius: float = 0.03  # capsules between joint origins (visual and collision)
    # True plant: how the real scene differs from the configuration the controller knows.
    table_height_offset: float = 0.0  # real table top minus the configured ws plane, along z_ws (m)
    stiffness_scale: float = 1.0      # x contact stiffness of every contact (timeconst / sqrt(scale))
    friction_scale: float = 1.0       # x object-table friction coefficient
    object_mass_scale: float = 1.0    # x object mass (and inertia)

    def __post_init__(self):
        for name in ("stiffness_scale", "friction_scale", "object_mass_scale", "timestep", "object_mass"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"SceneParams.{name} = {v!r}: expected a finite value > 0")
        if not np.isfinite(self.table_height_offset):
            raise ValueError(f"SceneParams.table_height_offset = {self.table_height_offset!r}: expected finite (m)")

    @property
    def contact_timeconst(self) -> float:
        """Contact time constant of the true plant (s): contact_solref[0] / sqrt(stiffness_scale)."""
        return self.contact_solref[0] / float(np.sqrt(self.stiffness_scale))

    @property
    def mu_object_table(self) -> float:
        """Object-table Coulomb friction coefficient of the true plant."""
        return self.friction_object_table * self.friction_scale

    @property
    def object_mass_true(self) -> float:
        return self.object_mass * self.object_mass_scale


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


def quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def ws_to_b(cfg: RobotConfig, ws_p) -> np.ndarray:
    """b_p = b_p_ws + b_R_ws ws_p."""
    return np.array(cfg.frames.b_p_ws) + b_R_ws(cfg) @ np.asarray(ws_p, dtype=float)


def _robot_spec(cfg: RobotConfig) -> mujoco.MjSpec:
    """The URDF as an MjSpec: no body fusion, URDF inertials only, base at the world origin."""
    from hicgen.robot import Robot

    spec = mujoco.MjSpec.from_string(Robot.of(cfg).urdf_text)  # the imported text the law is derived from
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


def _rigid_with(spec: mujoco.MjSpec, name: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Bodies rigidly attached to body `name` (no joint between them and it: up to the body of the
    last joint, then down every joint-free branch), each with its pose in that body's frame (R, p)."""
    def local(b):
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, np.asarray(b.quat, float) / np.linalg.norm(b.quat))
        return R.reshape(3, 3), np.asarray(b.pos, float)

    root = spec.body(name)
    while not root.joints and root.parent is not None and root.parent.name != "world":
        root = root.parent
    poses, stack = {root.name: (np.eye(3), np.zeros(3))}, [root]
    while stack:
        b = stack.pop()
        R0, p0 = poses[b.name]
        for c in b.bodies:
            if not c.joints:
                R, p = local(c)
                poses[c.name] = (R0 @ R, p0 + R0 @ p)
                stack.append(c)
    R_E, p_E = poses[name]
    return {k: (R_E.T @ R, R_E.T @ (p - p_E)) for k, (R, p) in poses.items()}


def _clip_above(a: np.ndarray, b: np.ndarray, z_min: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The part of segment a-b (E's frame) with z >= z_min, or None if there is none (or a point)."""
    if a[2] < z_min and b[2] < z_min:
        return None
    if a[2] < z_min or b[2] < z_min:
        lo, hi = (a, b) if a[2] < z_min else (b, a)
        lo = lo + (z_min - lo[2]) / (hi[2] - lo[2]) * (hi - lo)
        a, b = (lo, hi) if a[2] < z_min else (hi, lo)
    return (a, b) if np.linalg.norm(b - a) > 1e-9 else None


def _add_links(base: mujoco.MjsBody, scene: SceneParams, solref: list, at_E: dict) -> None:
    """Per body and child: a visual capsule (cylinder into a leaf) origin to origin, and a collision
    capsule on the same segment. The hand's collision capsules (on bodies rigidly attached to E, `at_E`:
    body -> its pose in E) keep clear of the pad: each segment is clipped to z_E >= pad thickness +
    radius, so no capsule reaches below the pad's top face (the pad's corner spheres are the hand's
    bottom; the Panda's hand-to-TCP capsule used to reach 3 cm below E and hit the table on the descent)."""
    r = scene.link_radius
    for child in base.bodies:
        offset = np.array(child.pos)
        length = float(np.linalg.norm(offset))
        if length > 1e-9:
            kind = mujoco.mjtGeom.mjGEOM_CAPSULE if child.bodies else mujoco.mjtGeom.mjGEOM_CYLINDER
            base.add_geom(name=f"visual_{child.name}", type=kind, size=[r, 0.0, 0.0],
                          fromto=[0.0, 0.0, 0.0, *offset], contype=0, conaffinity=0, group=1,
                          material="link")
            seg = (np.zeros(3), offset)
            if base.name in at_E:  # clip in E's frame, back to the body's frame
                R, p = at_E[base.name]
                seg = _clip_above(p, p + R @ offset, scene.pad_size[2] + r)
                seg = None if seg is None else tuple(R.T @ (x - p) for x in seg)
            if seg is not None:
                base.add_geom(name=f"{LINK_COLLISION_PREFIX}{child.name}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                              size=[r, 0.0, 0.0], fromto=[*seg[0], *seg[1]], contype=LINK_BIT, conaffinity=0,
                              condim=3, friction=[scene.friction_link_table, 0.005, 0.0001], solref=solref,
                              solimp=list(scene.contact_solimp), group=3, rgba=[0.9, 0.2, 0.2, 0.3])
        _add_links(child, scene, solref, at_E)


def _add_looks(spec: mujoco.MjSpec, cfg: RobotConfig, scene: SceneParams, floor_z: float) -> None:
    """Sky, floor, lights, a free camera aimed at the table and the EDGE_CAMERA (visual only)."""
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     rgb1=[0.55, 0.7, 0.9], rgb2=[0.05, 0.07, 0.12], width=256, height=1536)
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.32, 0.34, 0.37], rgb2=[0.26, 0.28, 0.31], mark=mujoco.mjtMark.mjMARK_EDGE,
                     markrgb=[0.5, 0.5, 0.5], width=300, height=300)
    floor_mat = spec.add_material(name="floor", texrepeat=[8.0, 8.0], texuniform=True, reflectance=0.0)
    floor_mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    spec.add_material(name="table", rgba=[0.72, 0.62, 0.48, 1.0], specular=0.2, shininess=0.2)
    spec.add_material(name="object", rgba=[0.15, 0.35, 0.85, 1.0], specular=0.5, shininess=0.5)
    spec.add_material(name="link", rgba=[0.95, 0.55, 0.15, 1.0], specular=0.4, shininess=0.4)
    world = spec.worldbody
    world.add_geom(name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2.0, 2.0, 0.05],
                   pos=[0.0, 0.0, floor_z], contype=0, conaffinity=0, material="floor")
    centre = ws_to_b(cfg, (scene.table_edge_x_ws - scene.table_size[0] / 2, scene.table_center_y_ws, 0.0))
    world.add_light(name="key", pos=[*(centre[:2] + [-0.6, -0.8]), centre[2] + 2.5], dir=[0.25, 0.35, -1.0],
                    diffuse=[0.7, 0.7, 0.7], specular=[0.2, 0.2, 0.2], castshadow=True)
    world.add_light(name="fill", pos=[*(centre[:2] + [0.8, 1.0]), centre[2] + 2.0], dir=[-0.35, -0.45, -1.0],
                    diffuse=[0.35, 0.35, 0.35], specular=[0.0, 0.0, 0.0], castshadow=False)
    spec.visual.headlight.ambient = [0.25, 0.25, 0.25]
    spec.visual.headlight.diffuse = [0.35, 0.35, 0.35]
    spec.visual.global_.azimuth, spec.visual.global_.elevation = 135.0, -25.0
    spec.visual.global_.offwidth, spec.visual.global_.offheight = 1280, 960
    spec.visual.quality.shadowsize = 2048
    spec.stat.center = ws_to_b(cfg, (0.0, 0.0, 0.25)).tolist()
    spec.stat.extent = 0.8
    # EDGE_CAMERA: beside the table, a little above it, looking along the border (+y_ws) slightly down
    edge = (scene.table_edge_x_ws, scene.table_center_y_ws, scene.table_height_offset)
    R = b_R_ws(cfg)
    eye = ws_to_b(cfg, (edge[0] + 0.10, edge[1] - 0.70, edge[2] + 0.20))
    target = ws_to_b(cfg, (edge[0] - 0.04, edge[1], edge[2] + 0.08))
    fwd = (target - eye) / np.linalg.norm(target - eye)
    x_cam = np.cross(fwd, R[:, 2])
    x_cam /= np.linalg.norm(x_cam)
    y_cam = np.cross(x_cam, fwd)
    world.add_camera(name=EDGE_CAMERA, pos=eye.tolist(), quat=quat(np.column_stack([x_cam, y_cam, -fwd])).tolist(),
                     fovy=45.0)


def build_spec(cfg: RobotConfig, scene: SceneParams | None = None, robot_gravcomp: bool = False) -> mujoco.MjSpec:
    """Robot from cfg.urdf + table, thin object, hand pad, F/T site and sensors, joint motors, looks.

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
    from hicgen.robot import Robot

    spec.option.gravity = [float(g) for g in Robot.of(cfg).gravity_b]  # the scene is built in base axes
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{scene.integrator.upper()}")
    spec.option.cone = getattr(mujoco.mjtCone, f"mjCONE_{scene.cone.upper()}")
    spec.option.impratio = scene.impratio
    joints = [j.name for j in spec.joints]  # only the URDF's joints exist at this point
    solref = [scene.contact_timeconst, scene.contact_solref[1]]

    _body(spec, cfg.frames.end_effector, "end_effector")
    _add_links(_body(spec, cfg.frames.base, "base"), scene, solref, _rigid_with(spec, cfg.frames.end_effector))

    world, R = spec.worldbody, b_R_ws(cfg)
    q_ws = quat(R)
    world.add_site(name=WS_SITE, pos=list(cfg.frames.b_p_ws), quat=q_ws, size=[0.01, 0, 0], group=2)
    tx, ty, tz = scene.table_size
    dz = scene.table_height_offset
    table_centre = ws_to_b(cfg, (scene.table_edge_x_ws - tx / 2, scene.table_center_y_ws, dz - tz / 2))
    world.add_geom(name=TABLE_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX, size=[tx / 2, ty / 2, tz / 2],
                   pos=table_centre, quat=q_ws, contype=0, conaffinity=LINK_BIT, condim=3,
                   friction=[scene.friction_link_table, 0.005, 0.0001], solref=solref,
                   solimp=list(scene.contact_solimp), material="table")

    ox, oy, oz = scene.object_size
    m_obj = scene.object_mass_true
    obj = world.add_body(name=OBJECT_BODY, pos=ws_to_b(cfg, (*scene.object_xy_ws, dz + oz / 2)), quat=q_ws,
                         mass=m_obj, explicitinertial=True, ipos=[0.0, 0.0, 0.0],
                         inertia=[m_obj / 12 * (b * b + c * c) for b, c in ((oy, oz), (ox, oz), (ox, oy))])
    # planar joints in ws axes (the body frame is ws-aligned): dry friction mu N on x, y and mu N r on yaw
    # (r = a quarter of the object's diagonal); compiled at rest (N = m g), physics_step keeps N current.
    mu, r_yaw = scene.mu_object_table, 0.25 * float(np.hypot(ox, oy))
    f_t = mu * m_obj * G
    for name, kind, axis, loss in ((f"{OBJECT_BODY}_x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0], f_t),
                                   (f"{OBJECT_BODY}_y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0], f_t),
                                   (f"{OBJECT_BODY}_yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1], f_t * r_yaw)):
        obj.add_joint(name=name, type=kind, axis=axis, frictionloss=loss, solimp_friction=[0.999, 0.999, 0.001, 0.5, 2.0])
    obj.add_geom(name=OBJECT_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX, size=[ox / 2, oy / 2, oz / 2],
                 contype=0, conaffinity=0, material="object")
    spec.add_numeric(name=OBJECT_FRICTION_NUMERIC, data=[mu, r_yaw], size=2)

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
    for g1, g2, mu_pair in pairs:
        spec.add_pair(name=f"{g1}-{g2}", geomname1=g1, geomname2=g2, condim=3,
                      friction=[mu_pair, mu_pair, 0.0, 0.0, 0.0], solref=solref,
                      solimp=list(scene.contact_solimp), margin=scene.foam_thickness if g2 == OBJECT_GEOM else 0.0)

    _body(spec, cfg.frames.sensor, "sensor").add_site(name=FT_SITE, size=[0.005, 0, 0], group=2)
    for name, kind in ((FT_FORCE_SENSOR, mujoco.mjtSensor.mjSENS_FORCE),
                       (FT_TORQUE_SENSOR, mujoco.mjtSensor.mjSENS_TORQUE)):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=FT_SITE)

    from hicgen.robot import Robot

    robot = Robot.of(cfg)
    if list(robot.joint_names) != joints:
        raise ValueError(f"{cfg.path}: MuJoCo's joints {joints} are not the model's {list(robot.joint_names)}")
    # the URDF's viscous damping, applied by the plant and compensated by the runtime (joint_viscous);
    # its Coulomb friction is left out of both (hicgen.urdf_import notes it)
    for name in joints:
        spec.joint(name).damping = [float(robot.imported.dynamics.get(name, (0.0, 0.0))[0]), 0.0, 0.0]
    for name, limit in zip(joints, robot.torque_limits):
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.gear[0] = 1.0
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-limit, limit]
    spec.add_key(name=HOME_KEY, qpos=[*map(float, robot.q_home), 0.0, 0.0, 0.0], ctrl=[0.0] * len(joints))

    floor_z = min(0.0, float(table_centre[2] - tz / 2)) - 0.002  # under the robot base and the table
    _add_looks(spec, cfg, scene, floor_z)
    return spec


def write_scene(cfg: RobotConfig, path: str | Path, scene: SceneParams | None = None) -> Path:
    """Write the viewer-ready MJCF atomically: gravcomp as the robot does it (cfg.gravity_compensated_by_robot),
    keyframe HOME_KEY at q_home, lights, floor, sky, camera; identical inputs give identical bytes."""
    spec = build_spec(cfg, scene, robot_gravcomp=cfg.gravity_compensated_by_robot)
    spec.compile()  # validates the spec; to_xml writes the compiled (canonical) form
    text = spec.to_xml().encode()
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "wb") as f:
        f.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)
    return path

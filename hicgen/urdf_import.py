"""Vendor URDF -> the serial-chain URDF text hicgen reads (issue 9, "URDF import", "Sensor and tool
from config"): visuals, transmissions and a dummy `world` root dropped, named joints locked, the F/T
sensor and the tool attached from robot.toml; joint <dynamics> reported, not written (one model for
Pinocchio and MuJoCo). Pure XML; imports nothing of hicgen (config.py calls it).

Rotations follow the URDF convention R(rpy) = Rz(yaw) Ry(pitch) Rx(roll); a joint's child frame is
parent_T_child = T(origin) * motion(q) (revolute: rotation q about the axis, prismatic: translation
q along it), so a joint locked at q_lock is the fixed joint with origin T(origin) * motion(q_lock).
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import math
import xml.etree.ElementTree as ET
from pathlib import Path, PurePosixPath

import numpy as np

MOVABLE = ("revolute", "continuous", "prismatic")
UNSUPPORTED = ("planar", "floating")
DEFAULT_CONTINUOUS_LIMITS = (-2.0 * math.pi, 2.0 * math.pi)


class URDFImportError(ValueError):
    """A vendor URDF or an [import]/[sensor]/[tool] table hicgen cannot use; names the file and the
    joint, link or field."""


@dataclasses.dataclass(frozen=True)
class Inertial:
    """A rigid body's mass (kg), centre of mass (m) and inertia about the CoM in link axes (kg m^2),
    ordered ixx iyy izz ixy ixz iyz."""

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6

    def matrix(self) -> np.ndarray:
        """The 3x3 inertia tensor about the CoM."""
        ixx, iyy, izz, ixy, ixz, iyz = self.inertia
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


@dataclasses.dataclass(frozen=True)
class SensorSpec:
    """An F/T sensor added on the flange link `parent`: its body on a link `<link>_body` (arm side),
    the measurement frame S = `link` (massless) at (position, rpy) in `parent`; the existing children
    of `parent` (a vendor hand) are re-attached to S with their origins unchanged (the payload)."""

    parent: str
    link: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body: Inertial | None = None


@dataclasses.dataclass(frozen=True)
class ToolSpec:
    """A rigid tool on S (`body` in S axes, on a link `<S>_tool`) and the contact frame E = a massless
    link `contact_link` at (position, rpy) in `contact_parent` (None: the sensor link S)."""

    contact_link: str
    contact_parent: str | None = None
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body: Inertial | None = None


@dataclasses.dataclass(frozen=True)
class ImportSpec:
    """[import]: joints locked at a position (rad or m), and the limits given to continuous joints."""

    lock: dict[str, float] = dataclasses.field(default_factory=dict)
    continuous_limits: tuple[float, float] = DEFAULT_CONTINUOUS_LIMITS


@dataclasses.dataclass(frozen=True)
class ImportedURDF:
    """The serial-chain URDF text (canonical: same input, same bytes) and what the import found."""

    text: str
    root: str                                           # base link b
    mount: tuple[tuple[float, float, float], tuple[float, float, float]]  # dropped world root: (xyz, rpy)
    joints: tuple[str, ...]                             # movable joints, root to S
    locked: dict[str, float]                            # every locked joint (mimic followers included)
    limits: dict[str, tuple[float, float, float, float]]  # joint -> (lower, upper, velocity, effort)
    dynamics: dict[str, tuple[float, float]]            # joint -> (damping, friction) of <dynamics>
    notes: tuple[str, ...]                              # what was changed and why


# ----------------------------------------------------------------------------------------------
# rotations (URDF rpy convention)

def rpy_to_R(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def R_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll), pitch in [-pi/2, pi/2]. Roll is read off
    Ry(pitch)^T Rz(yaw)^T R, which absorbs the yaw's rounding near pitch = +-pi/2 (there yaw is
    ill-defined and its error becomes a roll about nearly the same axis): round trip ~1e-16."""
    p = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    y = math.atan2(R[1, 0], R[0, 0])
    X = rpy_to_R((0.0, p, y)).T @ R
    return (math.atan2(X[2, 1], X[2, 2]), p, y)


def _axis_R(axis: np.ndarray, q: float) -> np.ndarray:
    """Rotation by q about the unit axis (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(q) * k + (1.0 - math.cos(q)) * (k @ k)


# ----------------------------------------------------------------------------------------------
# the URDF as plain records

@dataclasses.dataclass
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    limit: tuple[float, float, float, float] | None  # lower, upper, effort, velocity as written
    dynamics: tuple[float, float]
    mimic: tuple[str, float, float] | None            # leader, multiplier, offset


def _floats(text: str | None, n: int, where: str, path: Path, default=None) -> tuple[float, ...]:
    if text is None:
        if default is None:
            raise URDFImportError(f"{path}: {where} is missing")
        return default
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        values = ()
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise URDFImportError(f"{path}: {where} must be {n} finite number(s), got {text!r}")
    return values


def _attr_float(elem: ET.Element, name: str, where: str, path: Path, default: float | None = None) -> float:
    return _floats(elem.get(name), 1, f"{where} attribute '{name}'", path,
                   None if default is None else (default,))[0]


def _origin(elem: ET.Element | None, where: str, path: Path) -> tuple[tuple, tuple]:
    if elem is None:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    return (_floats(elem.get("xyz"), 3, f"{where} <origin xyz>", path, (0.0, 0.0, 0.0)),
            _floats(elem.get("rpy"), 3, f"{where} <origin rpy>", path, (0.0, 0.0, 0.0)))


def check_inertial(inertial: Inertial, where: str, path: Path) -> None:
    """Mass >= 0 and an inertia tensor a rigid body can have: positive semi-definite, principal
    moments obeying the triangle inequality (A + B >= C)."""
    if not (math.isfinite(inertial.mass) and inertial.mass >= 0.0):
        raise URDFImportError(f"{path}: {where}: mass must be a finite number >= 0, got {inertial.mass!r}")
    I = inertial.matrix()
    if not np.all(np.isfinite(I)):
        raise URDFImportError(f"{path}: {where}: inertia must be finite, got {inertial.inertia}")
    eig = np.linalg.eigvalsh(I)
    tol = 1e-12 * max(float(np.max(np.abs(eig))), 1e-300)
    if eig[0] < -tol:
        raise URDFImportError(f"{path}: {where}: inertia (ixx iyy izz ixy ixz iyz) {inertial.inertia} is not "
                              f"positive semi-definite (eigenvalues {tuple(float(e) for e in eig)})")
    if eig[0] + eig[1] < eig[2] - tol:
        raise URDFImportError(f"{path}: {where}: inertia {inertial.inertia} has principal moments "
                              f"{tuple(float(e) for e in eig)} breaking the triangle inequality A + B >= C "
                              "(no rigid body has it)")


def _parse_inertial(link: ET.Element, path: Path) -> Inertial | None:
    name = link.get("name")
    elem = link.find("inertial")
    if elem is None:
        return None
    where = f"link {name!r} <inertial>"
    xyz, rpy = _origin(elem.find("origin"), where, path)
    mass_elem, inertia_elem = elem.find("mass"), elem.find("inertia")
    if mass_elem is None:
        raise URDFImportError(f"{path}: {where} has no <mass>")
    mass = _attr_float(mass_elem, "value", f"{where} <mass>", path)
    if inertia_elem is None:
        raise URDFImportError(f"{path}: {where} has no <inertia>")
    ixx, iyy, izz, ixy, ixz, iyz = (_attr_float(inertia_elem, k, f"{where} <inertia>", path)
                                    for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
    raw = Inertial(mass, xyz, (ixx, iyy, izz, ixy, ixz, iyz))
    check_inertial(raw, f"link {name!r}", path)
    if any(rpy):  # the inertia is given in the rotated <inertial><origin> frame: bring it to link axes
        R = rpy_to_R(rpy)
        I = R @ raw.matrix() @ R.T
        raw = Inertial(mass, xyz, (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))
    return raw


def _parse_joint(elem: ET.Element, path: Path) -> _Joint:
    name = elem.get("name")
    if not name:
        raise URDFImportError(f"{path}: a <joint> has no name")
    where = f"joint {name!r}"
    kind = elem.get("type")
    if kind not in MOVABLE + UNSUPPORTED + ("fixed",):
        raise URDFImportError(f"{path}: {where} has type {kind!r}; URDF joint types are revolute, continuous, "
                              "prismatic, fixed, floating, planar")
    links = []
    for tag in ("parent", "child"):
        sub = elem.find(tag)
        if sub is None or not sub.get("link"):
            raise URDFImportError(f"{path}: {where} has no <{tag} link=...>")
        links.append(sub.get("link"))
    xyz, rpy = _origin(elem.find("origin"), where, path)
    axis_elem = elem.find("axis")
    axis = _floats(None if axis_elem is None else axis_elem.get("xyz"), 3, f"{where} <axis xyz>", path,
                   (1.0, 0.0, 0.0))
    limit = None
    lim = elem.find("limit")
    if lim is not None:
        w = f"{where} <limit>"
        limit = (_attr_float(lim, "lower", w, path, 0.0), _attr_float(lim, "upper", w, path, 0.0),
                 _attr_float(lim, "effort", w, path, 0.0), _attr_float(lim, "velocity", w, path, 0.0))
    dyn = elem.find("dynamics")
    dynamics = (0.0, 0.0) if dyn is None else (_attr_float(dyn, "damping", f"{where} <dynamics>", path, 0.0),
                                                 _attr_float(dyn, "friction", f"{where} <dynamics>", path, 0.0))
    mim = elem.find("mimic")
    mimic = None
    if mim is not None:
        if not mim.get("joint"):
            raise URDFImportError(f"{path}: {where} <mimic> has no joint attribute")
        mimic = (mim.get("joint"), _attr_float(mim, "multiplier", f"{where} <mimic>", path, 1.0),
                 _attr_float(mim, "offset", f"{where} <mimic>", path, 0.0))
    return _Joint(name, kind, links[0], links[1], xyz, rpy, axis, limit, dynamics, mimic)


def _fixed(name: str, parent: str, child: str, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> _Joint:
    return _Joint(name, "fixed", parent, child, tuple(float(v) for v in xyz), tuple(float(v) for v in rpy),
                  (1.0, 0.0, 0.0), None, (0.0, 0.0), None)


# ----------------------------------------------------------------------------------------------
# import

def import_urdf(path: Path, spec: ImportSpec | None = None, sensor: SensorSpec | None = None,
                tool: ToolSpec | None = None, sensor_link: str | None = None) -> ImportedURDF:
    """The serial chain root -> S of the vendor URDF at `path`, with spec's locks, the sensor and the
    tool added. sensor_link: the F/T measurement frame S (config frames.sensor); None: sensor.link."""
    path = Path(path)
    spec = spec or ImportSpec()
    try:
        robot = ET.parse(path).getroot()
    except FileNotFoundError:
        raise URDFImportError(f"{path}: URDF file not found") from None
    except ET.ParseError as exc:
        raise URDFImportError(f"{path}: not valid XML: {exc}") from None
    if robot.tag != "robot":
        raise URDFImportError(f"{path}: the root element is <{robot.tag}>, a URDF's is <robot>")
    notes: list[str] = []

    # only top-level <link> and <joint> are the model (a <joint> inside <transmission> is not a joint)
    dropped: dict[str, int] = {}
    for elem in robot:
        if isinstance(elem.tag, str) and elem.tag not in ("link", "joint"):
            dropped[elem.tag] = dropped.get(elem.tag, 0) + 1
    if dropped:
        notes.append("dropped top-level " + ", ".join(f"<{t}> x{k}" for t, k in dropped.items())
                     + " (not part of the kinematics or dynamics)")

    links: dict[str, Inertial | None] = {}
    visuals = collisions = 0
    for elem in robot.findall("link"):
        name = elem.get("name")
        if not name:
            raise URDFImportError(f"{path}: a <link> has no name")
        if name in links:
            raise URDFImportError(f"{path}: link {name!r} is defined twice")
        links[name] = _parse_inertial(elem, path)
        visuals += len(elem.findall("visual"))
        collisions += len(elem.findall("collision"))
    if visuals or collisions:
        notes.append(f"dropped {visuals} <visual> and {collisions} <collision> elements (meshes are never opened)")

    joints: list[_Joint] = []
    for elem in robot.findall("joint"):
        joint = _parse_joint(elem, path)
        if any(j.name == joint.name for j in joints):
            raise URDFImportError(f"{path}: joint {joint.name!r} is defined twice")
        joints.append(joint)
    by_name = {j.name: j for j in joints}
    for j in joints:
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in links:
                raise URDFImportError(f"{path}: joint {j.name!r}: {role} link {link!r} is not a <link> of the URDF")
        if j.type in UNSUPPORTED:
            raise URDFImportError(f"{path}: joint {j.name!r} is {j.type}: hicgen models serial chains of revolute, "
                                  "continuous and prismatic joints (fixed joints are fine); remove it or make it fixed")

    root = _tree_root(links, joints, path)
    mount = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    if "world" in links:
        root, mount = _drop_world_root(root, links, joints, path)
        notes.append(f"dropped the dummy root link 'world' and its fixed joint (MuJoCo merges a link named world "
                     f"into its world body); base = {root!r}, mount = xyz {mount[0]}, rpy {mount[1]}")
        by_name = {j.name: j for j in joints}

    locked = _lock(spec, joints, by_name, path, notes)
    _movable_joints(spec, joints, path, notes)

    if sensor is not None:
        if sensor_link is None:
            sensor_link = sensor.link
        elif sensor_link != sensor.link:
            raise URDFImportError(f"{path}: the sensor frame S is {sensor_link!r} but the [sensor] table adds "
                                  f"link {sensor.link!r}; S must be the sensor's link")
        _add_sensor(sensor, links, joints, path, notes)
    if sensor_link is None:
        raise URDFImportError(f"{path}: no sensor frame S given (frames.sensor or a [sensor] table)")
    if sensor_link not in links:
        raise URDFImportError(f"{path}: the sensor frame S {sensor_link!r} is not a link of the URDF "
                              "(add a [sensor] table to create it)")
    if tool is not None:
        _add_tool(tool, sensor_link, links, joints, path, notes)

    parent_of = {j.child: j for j in joints}
    chain = _path(root, sensor_link, parent_of)
    chain_movable = [j.name for j in chain if j.type in MOVABLE]
    stray = [j for j in joints if j.type in MOVABLE and j.name not in chain_movable]
    if stray:
        first = stray[0]
        lo = "" if first.limit is None else f" (a position in its limits [{first.limit[0]!r}, {first.limit[1]!r}])"
        raise URDFImportError(
            f"{path}: joint(s) {', '.join(repr(j.name) for j in stray)} move but are not on the chain "
            f"{root!r} -> {sensor_link!r} (the sensor frame S): hicgen needs a serial chain; lock them in robot.toml, "
            f"e.g. `[import] lock = {{ {first.name} = {_lock_example(first)} }}`{lo}")
    if not chain_movable:
        raise URDFImportError(f"{path}: no movable joint between {root!r} and the sensor frame {sensor_link!r}")
    if tool is not None:
        e_chain = _path(root, tool.contact_link, parent_of)
        if [j.name for j in e_chain if j.type in MOVABLE] != chain_movable:
            raise URDFImportError(f"{path}: [tool] contact_parent {tool.contact_parent or sensor_link!r} is not rigidly attached to "
                                  f"the sensor frame {sensor_link!r} (E and S must sit on one body)")

    limits, dynamics = {}, {}
    for name in chain_movable:
        j = next(j for j in joints if j.name == name)
        lower, upper, effort, velocity = j.limit
        limits[name] = (lower, upper, velocity, effort)
        dynamics[name] = j.dynamics
    nonzero = [n for n in chain_movable if any(dynamics[n])]
    if nonzero:
        values = sorted({dynamics[n] for n in nonzero})
        notes.append(f"joint <dynamics> (damping, friction) {', '.join(map(str, values))} on {', '.join(nonzero)}: "
                     "left out of the model text (MuJoCo would apply them, Pinocchio would not); "
                     "they are in ImportedURDF.dynamics, to be modelled or removed explicitly")
    extra = _extra_dynamics_attributes(robot, chain_movable)
    if extra:
        notes.append(f"<dynamics> attributes {', '.join(extra)} are not URDF and are ignored")

    text = _write(robot.get("name") or path.stem, root, links, joints)
    ordered_locks = {j.name: locked[j.name] for j in _dfs(root, joints) if j.name in locked}
    return ImportedURDF(text=text, root=root, mount=mount, joints=tuple(chain_movable), locked=ordered_locks,
                        limits=limits, dynamics=dynamics, notes=tuple(notes))


def _tree_root(links: dict, joints: list[_Joint], path: Path) -> str:
    children = {}
    for j in joints:
        if j.child in children:
            raise URDFImportError(f"{path}: link {j.child!r} is the child of two joints "
                                  f"({children[j.child]!r}, {j.name!r}); a URDF is a tree")
        children[j.child] = j.name
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise URDFImportError(f"{path}: the URDF must have exactly one root link, found {roots or 'none (a cycle)'}")
    reached = {l for l in _reachable(roots[0], joints)}
    unreached = [name for name in links if name not in reached]
    if unreached:
        raise URDFImportError(f"{path}: links {unreached} are not connected to the root {roots[0]!r} (a cycle)")
    return roots[0]


def _reachable(root: str, joints: list[_Joint]):
    yield root
    for j in joints:
        if j.parent == root:
            yield from _reachable(j.child, joints)


def _drop_world_root(root: str, links: dict, joints: list[_Joint], path: Path):
    """Remove a massless root link 'world' fixed to the real base; its joint origin is the mount pose."""
    if root != "world":
        raise URDFImportError(f"{path}: link 'world' is not the root link: MuJoCo merges a link named world into "
                              "its world body; rename it")
    inertial = links["world"]
    out = [j for j in joints if j.parent == "world"]
    if inertial is not None and (inertial.mass != 0.0 or any(inertial.inertia)):
        raise URDFImportError(f"{path}: the root link 'world' has mass {inertial.mass!r}: MuJoCo merges a link "
                              "named world into its world body; give it no <inertial> or rename it")
    if len(out) != 1 or out[0].type != "fixed":
        kinds = [f"{j.name!r} ({j.type})" for j in out]
        raise URDFImportError(f"{path}: the root link 'world' must have one fixed joint to the base, it has "
                              f"{', '.join(kinds) or 'none'}")
    joint = out[0]
    joints.remove(joint)
    del links["world"]
    return joint.child, (joint.xyz, joint.rpy)


def _lock_example(j: _Joint) -> str:
    if j.limit is not None and j.type != "continuous":
        lo, hi = j.limit[0], j.limit[1]
        return repr(0.0 if lo <= 0.0 <= hi else lo)
    return "0.0"


def _lock(spec: ImportSpec, joints: list[_Joint], by_name: dict, path: Path, notes: list[str]) -> dict[str, float]:
    """Resolve the locks (explicit and mimic followers) and turn each locked joint into a fixed one."""
    for name, value in spec.lock.items():
        j = by_name.get(name)
        if j is None:
            raise URDFImportError(f"{path}: [import] lock names joint {name!r}, which is not a joint of the URDF")
        if j.type not in MOVABLE:
            raise URDFImportError(f"{path}: [import] lock names joint {name!r}, which is {j.type}, not movable")
    locked = {name: float(v) for name, v in spec.lock.items()}

    def leader_value(j: _Joint, seen=()) -> float | None:
        leader = by_name.get(j.mimic[0])
        if leader is None:
            raise URDFImportError(f"{path}: joint {j.name!r} <mimic joint={j.mimic[0]!r}> names no joint of the URDF")
        if leader.name in seen:
            raise URDFImportError(f"{path}: joint {j.name!r}: the <mimic> relations form a cycle")
        if leader.name in locked:
            return locked[leader.name]
        if leader.mimic is not None:
            v = leader_value(leader, seen + (j.name,))
            return None if v is None else leader.mimic[1] * v + leader.mimic[2]
        return None

    for j in joints:
        if j.mimic is None or j.type not in MOVABLE:
            continue
        v = leader_value(j)
        if v is None:
            raise URDFImportError(
                f"{path}: joint {j.name!r} mimics {j.mimic[0]!r}, which is not locked: hicgen models no coupled "
                f"joints; lock the leader, e.g. `[import] lock = {{ {j.mimic[0]} = ... }}`")
        follow = j.mimic[1] * v + j.mimic[2]
        if j.name in locked:
            if abs(locked[j.name] - follow) > 1e-12 * max(1.0, abs(follow)):
                raise URDFImportError(
                    f"{path}: [import] lock puts joint {j.name!r} at {locked[j.name]!r}, but it mimics "
                    f"{j.mimic[0]!r}: {j.mimic[1]!r} * q + {j.mimic[2]!r} = {follow!r}")
        else:
            locked[j.name] = follow
            notes.append(f"joint {j.name!r} mimics the locked {j.mimic[0]!r}: locked at {follow!r}")

    for j in joints:
        if j.name not in locked:
            continue
        q = locked[j.name]
        if j.type != "continuous" and j.limit is not None and not (j.limit[0] <= q <= j.limit[1]):
            raise URDFImportError(f"{path}: field 'import.lock.{j.name}' = {q!r} is outside the joint's limits "
                                  f"[{j.limit[0]!r}, {j.limit[1]!r}]")
        axis = np.array(j.axis) / _axis_norm(j, path)
        xyz, rpy = j.xyz, j.rpy
        if q != 0.0:
            R0 = rpy_to_R(j.rpy)
            if j.type == "prismatic":
                xyz = tuple(float(v) for v in np.array(j.xyz) + R0 @ (q * axis))
            else:
                rpy = R_to_rpy(R0 @ _axis_R(axis, q))
        unit = "m" if j.type == "prismatic" else "rad"
        notes.append(f"locked {j.type} joint {j.name!r} at {q!r} {unit}: now a fixed joint")
        j.type, j.xyz, j.rpy, j.axis, j.limit, j.dynamics, j.mimic = "fixed", xyz, rpy, (1.0, 0.0, 0.0), None, (0.0, 0.0), None
    return locked


def _axis_norm(j: _Joint, path: Path) -> float:
    norm = math.sqrt(sum(a * a for a in j.axis))
    if not norm > 1e-9:
        raise URDFImportError(f"{path}: joint {j.name!r} <axis xyz> {j.axis} is not a direction")
    return norm


def _movable_joints(spec: ImportSpec, joints: list[_Joint], path: Path, notes: list[str]) -> None:
    """Unit axes; continuous joints become revolute with spec.continuous_limits (effort, velocity kept,
    0 = not stated); revolute and prismatic joints must have a <limit> with lower <= upper."""
    lo, hi = spec.continuous_limits
    for j in joints:
        if j.type in MOVABLE:
            norm = _axis_norm(j, path)
            j.axis = tuple(float(a / norm) for a in j.axis)
        if j.type == "continuous":
            effort, velocity = (0.0, 0.0) if j.limit is None else j.limit[2:]
            j.type, j.limit = "revolute", (lo, hi, effort, velocity)
            notes.append(f"continuous joint {j.name!r}: now revolute with limits [{lo!r}, {hi!r}] "
                         "([import] continuous_limits)")
        elif j.type in ("revolute", "prismatic"):
            if j.limit is None:
                raise URDFImportError(f"{path}: {j.type} joint {j.name!r} has no <limit> (the URDF format requires "
                                      "lower, upper, effort, velocity)")
            if not j.limit[0] <= j.limit[1]:
                raise URDFImportError(f"{path}: joint {j.name!r} <limit> lower {j.limit[0]!r} > upper {j.limit[1]!r}")


def _add_sensor(sensor: SensorSpec, links: dict, joints: list[_Joint], path: Path, notes: list[str]) -> None:
    if sensor.parent not in links:
        raise URDFImportError(f"{path}: [sensor] parent {sensor.parent!r} is not a link of the URDF")
    body = f"{sensor.link}_body"
    new_links = [sensor.link] + ([body] if sensor.body is not None else [])
    new_joints = [f"{sensor.link}_joint"] + ([f"{body}_joint"] if sensor.body is not None else [])
    _check_new(new_links, new_joints, links, joints, "[sensor] link", path)
    moved = [j for j in joints if j.parent == sensor.parent]
    for j in moved:
        j.parent = sensor.link
    if sensor.body is not None:
        check_inertial(sensor.body, "[sensor] body", path)
        links[body] = sensor.body
        joints.append(_fixed(f"{body}_joint", sensor.parent, body))
        s_parent = body
    else:
        s_parent = sensor.parent
    links[sensor.link] = None
    joints.append(_fixed(f"{sensor.link}_joint", s_parent, sensor.link, sensor.position, sensor.rpy))
    mass = "" if sensor.body is None else f", body {sensor.body.mass!r} kg on {body!r}"
    notes.append(f"sensor: S = {sensor.link!r} at xyz {sensor.position}, rpy {sensor.rpy} on {sensor.parent!r}{mass}"
                 + (f"; re-attached {', '.join(f'{j.name!r} ({j.child})' for j in moved)} to S" if moved else ""))


def _add_tool(tool: ToolSpec, sensor_link: str, links: dict, joints: list[_Joint], path: Path,
              notes: list[str]) -> None:
    parent = tool.contact_parent or sensor_link
    if parent not in links:
        raise URDFImportError(f"{path}: [tool] contact_parent {parent!r} is not a link of the URDF")
    tool_link = f"{sensor_link}_tool"
    new_links = [tool.contact_link] + ([tool_link] if tool.body is not None else [])
    new_joints = [f"{tool.contact_link}_joint"] + ([f"{tool_link}_joint"] if tool.body is not None else [])
    _check_new(new_links, new_joints, links, joints, "[tool] contact_link", path)
    if tool.body is not None:
        check_inertial(tool.body, "[tool] body", path)
        links[tool_link] = tool.body
        joints.append(_fixed(f"{tool_link}_joint", sensor_link, tool_link))
    links[tool.contact_link] = None
    joints.append(_fixed(f"{tool.contact_link}_joint", parent, tool.contact_link, tool.position, tool.rpy))
    mass = "" if tool.body is None else f"; tool body {tool.body.mass!r} kg on {tool_link!r}"
    notes.append(f"tool: E = {tool.contact_link!r} at xyz {tool.position}, rpy {tool.rpy} on {parent!r}{mass}")


def _check_new(new_links, new_joints, links: dict, joints: list[_Joint], field: str, path: Path) -> None:
    for name in new_links:
        if name in links:
            raise URDFImportError(f"{path}: {field}: link {name!r} already exists in the URDF; choose another name")
    for name in new_joints:
        if any(j.name == name for j in joints):
            raise URDFImportError(f"{path}: {field}: joint {name!r} already exists in the URDF; choose another name")


def _path(root: str, link: str, parent_of: dict[str, _Joint]) -> list[_Joint]:
    """The joints from root to link, in chain order."""
    out = []
    while link != root:
        j = parent_of[link]
        out.append(j)
        link = j.parent
        if len(out) > len(parent_of):
            raise AssertionError(f"cycle through link {link!r}")  # the tree was checked before additions
    return out[::-1]


def _dfs(root: str, joints: list[_Joint]):
    for j in joints:
        if j.parent == root:
            yield j
            yield from _dfs(j.child, joints)


def _extra_dynamics_attributes(robot: ET.Element, names: list[str]) -> list[str]:
    extra = set()
    for elem in robot.findall("joint"):
        if elem.get("name") in names and elem.find("dynamics") is not None:
            extra |= set(elem.find("dynamics").attrib) - {"damping", "friction"}
    return sorted(extra)


# ----------------------------------------------------------------------------------------------
# canonical text

def _num(x: float) -> str:
    x = float(x)
    return repr(x if x != 0.0 else 0.0)  # no "-0.0"; repr is the shortest text that reads back exactly


def _nums(values) -> str:
    return " ".join(_num(v) for v in values)


def _q(s: str) -> str:
    return '"' + s.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;") + '"'


def _write(name: str, root: str, links: dict, joints: list[_Joint]) -> str:
    order = [root] + [j.child for j in _dfs(root, joints)]
    out = ['<?xml version="1.0"?>', f"<robot name={_q(name)}>"]
    for link in order:
        inertial = links[link]
        if inertial is None or (inertial.mass == 0.0 and not any(inertial.inertia)):
            out.append(f"  <link name={_q(link)}/>")
            continue
        ixx, iyy, izz, ixy, ixz, iyz = inertial.inertia
        out += [f"  <link name={_q(link)}>",
                "    <inertial>",
                f'      <origin xyz="{_nums(inertial.com)}" rpy="0.0 0.0 0.0"/>',
                f'      <mass value="{_num(inertial.mass)}"/>',
                f'      <inertia ixx="{_num(ixx)}" ixy="{_num(ixy)}" ixz="{_num(ixz)}" iyy="{_num(iyy)}" '
                f'iyz="{_num(iyz)}" izz="{_num(izz)}"/>',
                "    </inertial>",
                "  </link>"]
    for j in _dfs(root, joints):
        out += [f"  <joint name={_q(j.name)} type={_q(j.type)}>",
                f'    <origin xyz="{_nums(j.xyz)}" rpy="{_nums(j.rpy)}"/>',
                f"    <parent link={_q(j.parent)}/>",
                f"    <child link={_q(j.child)}/>"]
        if j.type != "fixed":
            lower, upper, effort, velocity = j.limit
            out += [f'    <axis xyz="{_nums(j.axis)}"/>',
                    f'    <limit lower="{_num(lower)}" upper="{_num(upper)}" effort="{_num(effort)}" '
                    f'velocity="{_num(velocity)}"/>']
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------------------------
# robot.toml tables and the URDF source

def parse_import_tables(data: dict, path: Path) -> tuple[ImportSpec, SensorSpec | None, ToolSpec | None]:
    """[import], [sensor], [tool] of a parsed robot.toml (each optional); unknown keys rejected, errors
    name the file and the dotted field."""
    path = Path(path)
    imp = _table(data, "import", path)
    spec = ImportSpec()
    if imp is not None:
        _known(imp, ("lock", "continuous_limits"), "import", path)
        lock = {}
        raw = imp.get("lock", {})
        if not isinstance(raw, dict):
            raise URDFImportError(f"{path}: field 'import.lock' must be a table joint = position, got {raw!r}")
        for joint, value in raw.items():
            lock[joint] = _number(value, f"import.lock.{joint}", path)
        limits = DEFAULT_CONTINUOUS_LIMITS
        if "continuous_limits" in imp:
            limits = _vector(imp["continuous_limits"], 2, "import.continuous_limits", path)
            if not limits[0] < limits[1]:
                raise URDFImportError(f"{path}: field 'import.continuous_limits' must be [lower, upper] with "
                                      f"lower < upper, got {list(limits)}")
        spec = ImportSpec(lock=lock, continuous_limits=limits)

    sensor = None
    tab = _table(data, "sensor", path)
    if tab is not None:
        _known(tab, ("parent", "link", "position", "rpy", "body"), "sensor", path)
        sensor = SensorSpec(parent=_name(tab, "parent", "sensor", path), link=_name(tab, "link", "sensor", path),
                            position=_vector(tab.get("position", [0, 0, 0]), 3, "sensor.position", path),
                            rpy=_vector(tab.get("rpy", [0, 0, 0]), 3, "sensor.rpy", path),
                            body=_body(tab, "sensor", path))

    tool = None
    tab = _table(data, "tool", path)
    if tab is not None:
        _known(tab, ("contact_link", "contact_parent", "position", "rpy", "body"), "tool", path)
        tool = ToolSpec(contact_link=_name(tab, "contact_link", "tool", path),
                        contact_parent=_name(tab, "contact_parent", "tool", path) if "contact_parent" in tab else None,
                        position=_vector(tab.get("position", [0, 0, 0]), 3, "tool.position", path),
                        rpy=_vector(tab.get("rpy", [0, 0, 0]), 3, "tool.rpy", path),
                        body=_body(tab, "tool", path))
    if sensor is not None and tool is not None and tool.contact_link == sensor.link:
        raise URDFImportError(f"{path}: field 'tool.contact_link' {tool.contact_link!r} is the sensor's link")
    return spec, sensor, tool


def _table(data: dict, key: str, path: Path) -> dict | None:
    if key not in data:
        return None
    if not isinstance(data[key], dict):
        raise URDFImportError(f"{path}: [{key}] must be a table, got {data[key]!r}")
    return data[key]


def _known(table: dict, keys: tuple[str, ...], where: str, path: Path) -> None:
    unknown = [k for k in table if k not in keys]
    if unknown:
        raise URDFImportError(f"{path}: unknown field(s) {', '.join(f'{where}.{k}' for k in unknown)} "
                              f"(known: {', '.join(keys)})")


def _number(value, field: str, path: Path) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise URDFImportError(f"{path}: field '{field}' must be a finite number, got {value!r}")
    return float(value)


def _vector(value, n: int, field: str, path: Path) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != n:
        raise URDFImportError(f"{path}: field '{field}' must have {n} numbers, got {value!r}")
    return tuple(_number(v, f"{field}[{i}]", path) for i, v in enumerate(value))


def _name(table: dict, key: str, where: str, path: Path) -> str:
    value = table.get(key)
    if not isinstance(value, str) or not value:
        raise URDFImportError(f"{path}: field '{where}.{key}' must be a link name (string), got {value!r}")
    if value == "world":
        raise URDFImportError(f"{path}: field '{where}.{key}': 'world' is MuJoCo's world body, not a link name")
    return value


def _body(table: dict, where: str, path: Path) -> Inertial | None:
    if "body" not in table:
        return None
    body = table["body"]
    field = f"{where}.body"
    if not isinstance(body, dict):
        raise URDFImportError(f"{path}: field '{field}' must be a table {{ mass, com, inertia }}, got {body!r}")
    _known(body, ("mass", "com", "inertia"), field, path)
    if "mass" not in body:
        raise URDFImportError(f"{path}: missing field '{field}.mass'")
    inertial = Inertial(mass=_number(body["mass"], f"{field}.mass", path),
                        com=_vector(body.get("com", [0, 0, 0]), 3, f"{field}.com", path),
                        inertia=_vector(body.get("inertia", [0] * 6), 6, f"{field}.inertia", path))
    try:
        check_inertial(inertial, f"field '{field}'", path)
    except URDFImportError as exc:
        raise URDFImportError(f"{exc} (order: ixx iyy izz ixy ixz iyz)") from None
    return inertial


def resolve_urdf(value, config_path: Path) -> tuple[Path, dict]:
    """robot.urdf: a file relative to the config, or {package, path} inside an installed distribution
    (e.g. example-robot-data's cmeel.prefix/share/...); returns the path and its provenance."""
    config_path = Path(config_path)
    if isinstance(value, str):
        urdf = (config_path.parent / value).resolve()
        if not urdf.is_file():
            raise URDFImportError(f"{config_path}: field 'robot.urdf' names {urdf}, which does not exist")
        return urdf, {"package": None, "version": None, "path": value}
    if not isinstance(value, dict):
        raise URDFImportError(f"{config_path}: field 'robot.urdf' must be a file name or "
                              f"{{package = ..., path = ...}}, got {value!r}")
    _known(value, ("package", "path"), "robot.urdf", config_path)
    for key in ("package", "path"):
        if not isinstance(value.get(key), str) or not value[key]:
            raise URDFImportError(f"{config_path}: field 'robot.urdf.{key}' must be a non-empty string")
    package, rel = value["package"], PurePosixPath(value["path"])
    if rel.is_absolute() or ".." in rel.parts:
        raise URDFImportError(f"{config_path}: field 'robot.urdf.path' must be relative inside the package, got {rel}")
    try:
        dist = importlib.metadata.distribution(package)
    except importlib.metadata.PackageNotFoundError:
        raise URDFImportError(f"{config_path}: field 'robot.urdf.package': {package!r} is not installed "
                              f"(pip install {package})") from None
    name = dist.metadata["Name"]
    found = [f for f in (dist.files or ()) if PurePosixPath(f.as_posix()) == rel
             or PurePosixPath(f.as_posix()).parts[-len(rel.parts):] == rel.parts]
    preferred = PurePosixPath("cmeel.prefix/share", name) / rel
    found.sort(key=lambda f: (PurePosixPath(f.as_posix()) != preferred, f.as_posix()))
    if not found:
        raise URDFImportError(f"{config_path}: field 'robot.urdf.path': {str(rel)!r} is not a file of "
                              f"{name} {dist.version}")
    urdf = Path(dist.locate_file(found[0])).resolve()
    if not urdf.is_file():
        raise URDFImportError(f"{config_path}: field 'robot.urdf.path': {urdf} is listed by {name} but missing")
    return urdf, {"package": name, "version": dist.version, "path": str(rel)}

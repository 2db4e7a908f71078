"""Vendor URDF import (stand-in: the full import lands from the `import` branch).

This stand-in resolves the URDF path and accepts no [import], [sensor] or [tool] table.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path


class URDFImportError(ValueError):
    """A URDF or an import table is malformed; the message names the file and the joint, link or field."""


@dataclasses.dataclass(frozen=True)
class ImportSpec:
    lock: tuple = ()


@dataclasses.dataclass(frozen=True)
class SensorSpec:
    parent: str


@dataclasses.dataclass(frozen=True)
class ToolSpec:
    contact_link: str


def resolve_urdf(value, config_path: Path) -> tuple[Path, dict]:
    if not isinstance(value, str):
        raise URDFImportError(f"must be a path relative to {config_path.name}, got {value!r}")
    return (config_path.parent / value).resolve(), {"file": value}


def parse_import_tables(data: dict, path: Path):
    for key in ("import", "sensor", "tool"):
        if key in data:
            raise URDFImportError(f"{path}: table [{key}] is not supported by this version")
    return ImportSpec(), None, None


@dataclasses.dataclass(frozen=True)
class ImportedURDF:
    text: str
    root: str
    mount: tuple
    joints: tuple
    locked: dict
    limits: dict
    dynamics: dict
    notes: tuple


def import_urdf(path: Path, spec: ImportSpec, sensor, tool, sensor_link: str) -> ImportedURDF:
    import xml.etree.ElementTree as ET

    text = Path(path).read_text()
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise URDFImportError(f"{path}: not a valid URDF: {exc}") from None
    limits, dynamics, joints = {}, {}, []
    for j in root.findall("joint"):
        if j.get("type") in ("revolute", "prismatic"):
            joints.append(j.get("name"))
            lim, dyn = j.find("limit"), j.find("dynamics")
            limits[j.get("name")] = tuple(float(lim.get(k, 0.0)) for k in ("lower", "upper", "velocity", "effort"))
            dynamics[j.get("name")] = (0.0, 0.0) if dyn is None else (float(dyn.get("damping", 0.0)),
                                                                        float(dyn.get("friction", 0.0)))
    children = {j.find("child").get("link") for j in root.findall("joint")}
    roots = [l.get("name") for l in root.findall("link") if l.get("name") not in children]
    return ImportedURDF(text, roots[0] if roots else "", ((0.0,) * 3, (0.0,) * 3), tuple(joints), {}, limits,
                        dynamics, ())

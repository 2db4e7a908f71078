"""Content-addressed build artifacts: a folder is named by a hash of everything that determines it
(the way ccache, Bazel and Nix key their outputs), never by a robot's name or by file times.

- primitives: build/primitives/<key>/, key = hash(imported URDF texts + gravity, exported frames,
  exporter sources, pinocchio and casadi versions); `key.json` records the inputs.
- compiled libraries: build/lib/<key>/, key = hash(the generated sources' bytes, compiler version,
  flags) (hicgen.codegen.build).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import casadi as ca
import pinocchio as pin

from hicgen.config import ConfigError

PACKAGE = Path(__file__).resolve().parent
ROOT = PACKAGE.parent
BUILD = Path(os.environ.get("HICGEN_BUILD_DIR", ROOT / "build"))
PRIMITIVES_FORMAT = 1


def exporter_sources_hash() -> str:
    """The exporter's sources: the C++ (and its build rule) and the chain recursions (Python)."""
    h = hashlib.sha256()
    for p in sorted((PACKAGE / "exporter").iterdir()):
        if p.suffix in (".cpp", ".hpp", ".h", ".mk", ".py"):
            h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def primitives_inputs(robot) -> dict:
    return dict(format=PRIMITIVES_FORMAT, model_sha256=robot.model_hash(), frames=list(robot.cfg.exported_frames()),
                exporter_sources=exporter_sources_hash(), pinocchio=pin.__version__, casadi=ca.__version__)


def primitives_key(robot) -> str:
    return hashlib.sha256(json.dumps(primitives_inputs(robot), sort_keys=True).encode()).hexdigest()[:24]


def ensure_primitives(robot, exporter: Path, build: Path | None = None, log=print) -> tuple[Path, str]:
    """The primitives of `robot`, exported once per content key and reused after: (folder, key)."""
    key = primitives_key(robot)
    out = Path(build or BUILD) / "primitives" / key
    stamp = out / "key.json"
    inputs = primitives_inputs(robot)
    if stamp.is_file() and json.loads(stamp.read_text()) == inputs:
        return out, key
    from hicgen.exporter import export_primitives

    log(f"exporting the primitives of {robot.cfg.name} (content key {key})")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{key}-", dir=out.parent))
    try:
        export_primitives(robot, tmp / "p", exporter)
        (tmp / "p" / "key.json").write_text(json.dumps(inputs, indent=2, sort_keys=True) + "\n")
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp / "p", out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out, key

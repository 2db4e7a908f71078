"""`make generate`: derivation -> casadi C + serialized law -> runtime from templates -> manifest.

Output is byte-identical for identical inputs: no timestamps, sorted keys, files written to a
temporary folder that replaces the output folder whole."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import casadi as ca
import jinja2

from hicgen.codegen.cfix import internalize_helpers, mark_unused_parameters
from hicgen.config import CONTROLLER_FIELDS, RobotConfig
from hicgen.model import load_model
from hicgen.sim.twin import write_scene
from hicgen.symbolic import derivation
from hicgen.symbolic.derivation import Derivation

ROOT = Path(__file__).resolve().parents[2]
TEMPLATES = ROOT / "templates"

# (name, bit, doc); bits 0..7 are faults (latched, answered by braking), the rest warnings.
STATUS_BITS = (
    ("NONFINITE_INPUT", 0, "fault: NaN/Inf in q, the F/T reading or the references"),
    ("EULER_SINGULAR", 1, "fault: cos(theta) of E under cos_min (ZYX singularity)"),
    ("NONFINITE_OUTPUT", 2, "fault: the law produced a non-finite torque"),
    ("NOT_INITIALIZED", 3, "fault: step before a successful init"),
    ("BAD_PARAMS", 4, "fault: a parameter is non-finite or out of range"),
    ("WORK_SIZE", 5, "fault: casadi work arrays larger than generated"),
    ("NO_TRAJECTORY", 6, "fault: approach step without approach_start"),
    ("DAMPED_FALLBACK", 8, "warning: LDL pivot under pivot_min, damped law used"),
    ("NULL_EULER_SINGULAR", 9, "warning: link-5 Euler angles near singular (guarded)"),
    ("TORQUE_SATURATED", 10, "warning: torque clipped at tau_max"),
    ("TORQUE_RATE_LIMITED", 11, "warning: torque change clipped at tau_rate_max * dt"),
    ("FAULT_LATCHED", 12, "braking because of a fault since the last clear"),
)


def runtime_params(cfg: RobotConfig) -> list[dict]:
    """The C params struct, in order: the config's [controller] fields, the F/T payload, tau_max."""
    fields = []
    for name, size, lower, strict, doc in CONTROLLER_FIELDS:
        fields.append(dict(name=name, size=cfg.n if size == "n" else size, lower=lower, strict=strict, doc=doc,
                           default=list(cfg.controller[name])))
    fields.append(dict(name="theta_ft", size=10, lower=None, strict=False, default=[0.0] * 10,
                       doc="F/T payload [m, m c, b_f, b_tau] (estimate)"))
    fields.append(dict(name="tau_max", size=cfg.n, lower=0.0, strict=True, default=list(cfg.torque_limits),
                       doc="joint torque limits (Nm)"))
    for f in fields:
        f["default"] = [repr(float(v)) for v in f["default"]]
        f["lower"] = None if f["lower"] is None else repr(float(f["lower"]))
        f["decl_len"] = len(f["name"]) + (len(f"[{f['size']}]") if f["size"] > 1 else 0)
    return fields


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _io(f: ca.Function, kind: str) -> list[dict]:
    n = f.n_in() if kind == "in" else f.n_out()
    name = f.name_in if kind == "in" else f.name_out
    sp = f.sparsity_in if kind == "in" else f.sparsity_out
    return [dict(name=name(i), rows=sp(i).size1(), cols=sp(i).size2()) for i in range(n)]


def _check_order(f: ca.Function, spec, prefix: str) -> None:
    """The runtime template binds inputs by position: fail loudly if the derivation reorders them."""
    names = [f.name_in(i) for i in range(f.n_in())]
    if names != [n for n, _ in spec]:
        raise RuntimeError(f"{prefix}: input order {names} differs from the runtime's {[n for n, _ in spec]}")


def generate(cfg: RobotConfig, primitives_dir: Path, out_dir: Path) -> dict:
    """Write generated/<robot>/ from the config and the exported primitives; returns the manifest."""
    model = load_model(cfg)
    P = cfg.name
    law = f"{P}_law"
    deriv = Derivation(cfg, primitives_dir, prefix=f"{P}_")
    named = deriv.functions()
    before_cse = {k: f.n_instructions() for k, f in Derivation(cfg, primitives_dir, cse=False).functions().items()}
    _check_order(named["hic_tau"], derivation.HIC_INPUTS, P)
    _check_order(named["approach_tau"], derivation.APPROACH_INPUTS, P)

    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}-", dir=out_dir.parent))
    try:
        cg = ca.CodeGenerator(f"{law}.c", {"with_header": True, "casadi_int": "long long int"})
        for f in named.values():
            cg.add(f)
        cg.generate(str(tmp) + os.sep)
        (tmp / f"{law}.c").write_text(internalize_helpers(mark_unused_parameters((tmp / f"{law}.c").read_text())))
        (tmp / "law").mkdir()
        for name, f in named.items():
            f.save(str(tmp / "law" / f"{name}.casadi"))

        sz = dict(arg=max(f.sz_arg() for f in named.values()), res=max(f.sz_res() for f in named.values()),
                  iw=max(1, max(f.sz_iw() for f in named.values())), w=max(f.sz_w() for f in named.values()))
        env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), keep_trailing_newline=True,
                                 undefined=jinja2.StrictUndefined, trim_blocks=False)
        ctx = dict(P=P, robot=cfg.name, law=law, n=cfg.n, joints=list(model.names)[1:], frames=cfg.frames,
                   gravity_in_law=deriv.gravity_in_law, status_bits=STATUS_BITS, params=runtime_params(cfg), sz=sz,
                   functions=[f.name() for f in named.values()], fn={k: f.name() for k, f in named.items()})
        for tpl, target in (("runtime.h.j2", f"{P}.h"), ("runtime.c.j2", f"{P}.c")):
            (tmp / target).write_text(env.get_template(tpl).render(**ctx))

        inputs = {str(Path(p).relative_to(ROOT)) if Path(p).is_relative_to(ROOT) else Path(p).name: _sha256(p)
                  for p in [cfg.path, cfg.urdf, *sorted(TEMPLATES.glob("*.j2")),
                            *sorted((ROOT / "hicgen/symbolic").glob("*.py")), *sorted(Path(__file__).parent.glob("*.py"))]}
        inputs.update({f"primitives/{p.name}": _sha256(p) for p in sorted(Path(primitives_dir).glob("*.casadi"))})
        manifest = dict(
            robot=cfg.name, n=cfg.n, joints=ctx["joints"], prefix=P, law=law, casadi=ca.__version__,
            gravity_in_law=deriv.gravity_in_law,
            frames=dict(base=cfg.frames.base, sensor=cfg.frames.sensor, end_effector=cfg.frames.end_effector,
                        null_space_position=cfg.frames.null_space_position,
                        null_space_attitude=cfg.frames.null_space_attitude,
                        b_p_ws=list(cfg.frames.b_p_ws), b_rpy_ws=list(cfg.frames.b_rpy_ws)),
            functions={k: dict(c_name=f.name(), inputs=_io(f, "in"), outputs=_io(f, "out"),
                               n_instructions=f.n_instructions(), n_instructions_before_cse=before_cse[k],
                               sz_arg=f.sz_arg(), sz_res=f.sz_res(), sz_iw=f.sz_iw(), sz_w=f.sz_w())
                       for k, f in named.items()},
            work=sz,
            params=[dict(name=f["name"], size=f["size"], default=[float(v) for v in f["default"]], doc=f["doc"])
                    for f in ctx["params"]],
            status_bits={name: bit for name, bit, _ in STATUS_BITS},
            primitives_n_instructions=deriv.prims.instruction_counts(),
            inputs=inputs,
        )
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        write_scene(cfg, tmp / "scene.xml")  # the MuJoCo twin, for a user's viewer (the sim rebuilds it exactly)
        manifest["files"] = sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*") if p.is_file())
        os.chmod(tmp, 0o755)
        if out_dir.exists():
            shutil.rmtree(out_dir)
        os.replace(tmp, out_dir)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return manifest

"""`make generate`: derivation -> casadi C + serialized law -> runtime from templates -> manifest.

Output is byte-identical for identical inputs: no timestamps, sorted keys, files written to a
temporary folder that replaces the output folder whole. The manifest records every input that
determines the output (compile-time config values, URDF and model hashes, the primitives' content
key, the hashes of the sources that generate code, package versions), the hash of every file
written, the runtime spec (parameters with units and bounds, reference and diagnostics layouts,
status bits and reactions) and the build id = hash of the inputs, which the C library reports."""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import casadi as ca
import jinja2
import numpy as np
import pinocchio as pin

from hicgen import __version__, runtime_spec
from hicgen.codegen import dense, install, vtrig
from hicgen.codegen.cfix import clone_for_cpus, guard_arithmetic, internalize_helpers, mark_unused_parameters
from hicgen.robot import Robot
from hicgen.scene import write_scene
from hicgen.symbolic import derivation
from hicgen.symbolic.derivation import Derivation

PACKAGE = Path(__file__).resolve().parents[1]
ROOT = PACKAGE.parent
TEMPLATES = PACKAGE / "templates"
MANIFEST_FORMAT = 2

# The sources whose content determines the generated files (besides the config, URDF and primitives).
SOURCE_GLOBS = ("symbolic/*.py", "codegen/*.py", "runtime_spec.py", "templates/*.j2")


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: Path) -> str:
    return sha256_bytes(Path(path).read_bytes())


def source_hashes() -> dict[str, str]:
    """{path relative to the package: sha256} of the code-generating sources."""
    out = {}
    for pattern in SOURCE_GLOBS:
        for p in sorted(PACKAGE.glob(pattern)):
            out[str(p.relative_to(PACKAGE))] = sha256_file(p)
    return out


def _io(f: ca.Function, kind: str) -> list[dict]:
    n = f.n_in() if kind == "in" else f.n_out()
    name = f.name_in if kind == "in" else f.name_out
    sp = f.sparsity_in if kind == "in" else f.sparsity_out
    return [dict(name=name(i), rows=sp(i).size1(), cols=sp(i).size2()) for i in range(n)]


def _c(x: float) -> str:
    """A C double literal, exact (repr round-trips) and HUGE_VAL for infinite bounds."""
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "-HUGE_VAL"
    return repr(float(x))


def param_spec(robot: Robot) -> list[dict]:
    """The params struct of this robot: every spec parameter with its size, resolved bounds and default."""
    out = []
    for p in runtime_spec.params_for(robot.cfg.null_space.task):
        size = p.length(robot.n)
        bounds = []
        for b in (p.lower, p.upper):
            vals = []
            for i in range(size):
                bi = b[i] if isinstance(b, tuple) else b
                vals.append(float(robot.model_bound(bi)[i]) if isinstance(bi, str) else float(bi))
            bounds.append(vals)
        out.append(dict(name=p.name, size=size, unit=p.unit, doc=p.doc, origin=p.origin,
                        lower=bounds[0], upper=bounds[1], default=[float(v) for v in robot.params[p.name]]))
    return out


def _layout(fields, n) -> list[dict]:
    return [dict(name=f.name, size=f.length(n), ctype=f.ctype, doc=f.doc) for f in fields]


def hic_bindings(null_task: str, n_out: list[str]) -> tuple[list[str], list[str]]:
    """C expressions bound to hic_tau's inputs and outputs, in the derivation's order (see eval_hic)."""
    args = {"q": "s->q_used", "qd": "s->qd_hat", "w_S": "s->d.w_S", "s": "sel", "pivot_bound": "&p->pivot_min",
            **{f.name: f"ref->{f.name}" for f in runtime_spec.HIC_REF if f.name != "s"}}
    params = {p.name: p for p in runtime_spec.params_for(null_task)}
    out = []
    for name, _ in derivation.hic_inputs(null_task):
        if name in args:
            out.append(args[name])
        elif name in params:
            out.append(f"{'&' if params[name].size == 1 else ''}p->{name}")
        else:
            raise RuntimeError(f"hic_tau input {name!r} has no binding in the runtime (codegen/generate.py)")
    res = {"tau": "tau", "x": "s->d.x", "xd": "s->d.xd", "a_cmd": "s->d.a_cmd", "ws_F": "s->d.ws_F",
           "pivot_min": "&s->d.pivot_min", "cos_theta": "&s->d.cos_theta", "cos_theta_null": "&s->d.cos_theta_null"}
    missing = [o for o in n_out if o not in res]
    if missing:
        raise RuntimeError(f"hic_tau outputs {missing} have no binding in the runtime (codegen/generate.py)")
    return out, [res[o] for o in n_out]


def _check_io(f: ca.Function, inputs: list[str], outputs: list[str]) -> None:
    """The runtime template binds by position: fail loudly if a Function's signature differs."""
    got = ([f.name_in(i) for i in range(f.n_in())], [f.name_out(i) for i in range(f.n_out())])
    if got != (inputs, outputs):
        raise RuntimeError(f"{f.name()}: inputs/outputs {got} differ from the runtime's {(inputs, outputs)}")


def controller_size(n: int, n_params: int, sz: dict) -> int:
    """An upper bound of sizeof(state_t) (every member at most 8 bytes), rounded up to 64 bytes."""
    n_diag = sum(f.length(n) for f in runtime_spec.DIAGNOSTICS)
    slots = (n_params + n_diag + 7 * n + 3 * 6 + 3 + n + 1 + 2 * n + 2 + 2 + 6 + 1 + 3 + 6 + 32
             + sz["arg"] + sz["res"] + sz["iw"] + sz["w"])
    return -(-8 * slots // 64) * 64


def generate(robot: Robot, primitives_dir: Path, out_dir: Path, primitives_key: str) -> dict:
    """Write generated/<robot>/ from the robot and its exported primitives; returns the manifest."""
    cfg = robot.cfg
    P = cfg.name
    law = f"{P}_law"
    deriv = Derivation(robot, primitives_dir, prefix=f"{P}_")
    named = deriv.functions()
    before_cse = {k: f.n_instructions() for k, f in Derivation(robot, primitives_dir, cse=False).functions().items()}
    null_task = cfg.null_space.task
    hic_in = [nm for nm, _ in derivation.hic_inputs(null_task)]
    hic_out = [nm for nm, _ in derivation.HIC_OUTPUTS]
    _check_io(named["hic_tau"], hic_in, hic_out)
    _check_io(named["approach_tau"], [nm for nm, _ in derivation.APPROACH_INPUTS], ["tau"])
    _check_io(named["ft_wrench"], [nm for nm, _ in derivation.FT_INPUTS], ["w_S"])
    _check_io(named["ft_gravity"], ["q"], ["b_R_S", "s_g"])
    _check_io(named["forward_kinematics"], ["q"], [nm for nm, _ in derivation.FK_OUTPUTS])
    hic_args, hic_res = hic_bindings(null_task, hic_out)

    params = param_spec(robot)
    inputs = dict(
        config_path=_relative(cfg.path), hicgen=__version__, casadi=ca.__version__, pinocchio=pin.__version__, manifest_format=MANIFEST_FORMAT,
        abi_version=runtime_spec.ABI_VERSION, compile_time=cfg.compile_time(),
        urdf_sha256=sha256_file(cfg.urdf), model_sha256=robot.model_hash(), primitives_key=primitives_key,
        primitives={p.name: sha256_file(p) for p in sorted(Path(primitives_dir).glob("*.casadi"))},
        sources=source_hashes(),
        runtime_defaults={p["name"]: p["default"] for p in params},
    )
    build_id = sha256_bytes(json.dumps(inputs, sort_keys=True).encode())[:32]

    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}-", dir=out_dir.parent))
    try:
        cg = ca.CodeGenerator(f"{law}.c", {"with_header": True, "casadi_int": "long long int"})
        for f in named.values():
            cg.add(f)
        cores, dense_kernel, folded = {}, False, []
        for k, f in named.items():  # the bodies that the public functions call, after their vectorized sincos
            # hic_tau: its front, then the dense kernel (hicgen/codegen/dense.py)
            # (the bodies without AVX run hic_tau's whole core: vtrig._dense_wrapper)
            # (the kernel only where casadi folds none of its inputs into the graph: dense.folds)
            core, hoisted = deriv.core(k)
            front, front_hoisted = deriv.hic_front() if k == "hic_tau" else (None, None)
            if front is not None:
                folded = dense.folds(front, robot.n, 6, null_task == "elbow")
            if front is not None and not folded:
                tail = dense.tail(f, front, robot.n, 6, null_task == "elbow")
                cores[f.name()] = vtrig.core_spec(f, front, front_hoisted, tail, scalar=(core, hoisted))
                cg.add(front)
                cg.add(core)
                dense_kernel = True
            elif hoisted:
                cores[f.name()] = vtrig.core_spec(f, core, hoisted)
                cg.add(core)
        if folded:
            print(f"[hicgen] {cfg.name}: hic_tau without the dense kernel (constants casadi would fold into it: "
                  f"{', '.join(folded[:4])}{' ...' if len(folded) > 4 else ''}); the scalar law in every body")
        cg.generate(str(tmp) + os.sep)
        law_c, law_h = vtrig.wrap((tmp / f"{law}.c").read_text(), (tmp / f"{law}.h").read_text(), cores)
        law_c = guard_arithmetic(internalize_helpers(mark_unused_parameters(law_c)))
        (tmp / f"{law}.c").write_text(clone_for_cpus(law_c))
        (tmp / f"{law}.h").write_text(law_h)
        (tmp / "law").mkdir()
        for name, f in named.items():
            f.save(str(tmp / "law" / f"{name}.casadi"))

        sz = dict(arg=max(f.sz_arg() for f in named.values()), res=max(f.sz_res() for f in named.values()),
                  iw=max(1, max(f.sz_iw() for f in named.values())), w=max(f.sz_w() for f in named.values()))
        size = controller_size(robot.n, sum(p["size"] for p in params), sz)
        env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), keep_trailing_newline=True,
                                 undefined=jinja2.StrictUndefined, trim_blocks=False)
        ctx = dict(
            P=P, robot=cfg.name, law=law, n=robot.n, joints=list(robot.joint_names), frames=cfg.frames,
            gravity_in_law=deriv.gravity_in_law, null_doc=_null_doc(cfg), abi_version=runtime_spec.ABI_VERSION,
            build_id=build_id, controller_size=size, sz=sz, hic_args=hic_args, hic_res=hic_res,
            params=[dict(p, decl=p["name"] + (f"[{p['size']}]" if p["size"] > 1 else ""),
                         default=[_c(v) for v in p["default"]], lower=[_c(v) for v in p["lower"]],
                         upper=[_c(v) for v in p["upper"]], range=_range(p)) for p in params],
            constraints=runtime_spec.CONSTRAINTS,
            ref_fields=[dict(f, decl=f["name"] + (f"[{f['size']}]" if f["size"] > 1 else ""))
                        for f in _layout(runtime_spec.HIC_REF, robot.n)],
            diag_fields=[dict(f, decl=f["name"] + (f"[{f['size']}]" if f["size"] > 1 else ""))
                         for f in _layout(runtime_spec.DIAGNOSTICS, robot.n)],
            status_bits=runtime_spec.STATUS_BITS, fault_mask=runtime_spec.FAULT_MASK,
            reactions=[dict(name=r, index=i, doc=runtime_spec.REACTION_DOC[r]) for i, r in enumerate(runtime_spec.REACTIONS)],
            fault_reactions=_fault_reactions(),
            functions=[f.name() for f in named.values()], fn={k: f.name() for k, f in named.items()},
            selftest=selftest_cases(named), selftest_tol=_c(runtime_spec.SELFTEST_TOL),
        )
        ctx["selftest_max_out"] = max(t["n_out"] for t in ctx["selftest"])
        ctx.update(install.context(P, __version__))  # clib: F/T calibration, build.mk, pkg-config, CMake
        for tpl, target in (("runtime.h.j2", f"{P}.h"), ("runtime.c.j2", f"{P}.c"), *install.templates(P)):
            (tmp / target).write_text(env.get_template(tpl).render(**ctx))
        # the MuJoCo twin, for a user's viewer (the sim rebuilds it exactly)
        write_scene(cfg, tmp / "scene.xml")

        manifest = dict(
            robot=cfg.name, n=robot.n, joints=list(robot.joint_names), prefix=P, law=law,
            abi_version=runtime_spec.ABI_VERSION, build_id=build_id, gravity_in_law=deriv.gravity_in_law,
            null_task=null_task, controller_size=size, inputs=inputs,
            functions={k: dict(c_name=f.name(), inputs=_io(f, "in"), outputs=_io(f, "out"),
                               n_instructions=f.n_instructions(), n_instructions_before_cse=before_cse[k],
                               vector_sincos=[f"{f.name_in(i)}[{e}]" for i, e in cores.get(f.name(), {}).get("hoisted", [])],
                               **({"dense_kernel": dense_kernel} if k == "hic_tau" else {}),
                               sz_arg=f.sz_arg(), sz_res=f.sz_res(), sz_iw=f.sz_iw(), sz_w=f.sz_w())
                       for k, f in named.items()},
            work=sz, params=params,
            hic_ref=_layout(runtime_spec.HIC_REF, robot.n), diagnostics=_layout(runtime_spec.DIAGNOSTICS, robot.n),
            status_bits=[dict(name=b.name, bit=b.bit, reaction=b.reaction, doc=b.doc) for b in runtime_spec.STATUS_BITS],
            fault_mask=runtime_spec.FAULT_MASK, reactions=list(runtime_spec.REACTIONS),
            primitives_n_instructions=deriv.prims.instruction_counts(),
        )
        manifest["files"] = {str(p.relative_to(tmp)): sha256_file(p) for p in sorted(tmp.rglob("*")) if p.is_file()}
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        os.chmod(tmp, 0o755)
        if out_dir.exists():
            shutil.rmtree(out_dir)
        os.replace(tmp, out_dir)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return manifest


def _relative(path: Path) -> str:
    """A path relative to the repository when inside it (the committed manifests stay portable)."""
    path = Path(path).resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def _range(p: dict) -> str:
    lo, hi = min(p["lower"]), max(p["upper"])
    per = len(set(p["lower"])) > 1 or len(set(p["upper"])) > 1
    return f"{lo:g}, {hi:g}" + (" per element" if per else "")


SELFTEST_FIXED = {"pivot_bound": 1e-6, "mu_fallback": 1e-3, "cos_min": 0.05}


def selftest_cases(named: dict) -> list[dict]:
    """The law's self-test data (<P>_law_selftest in the runtime): for each law function one set of inputs,
    drawn from runtime_spec.SELFTEST_SEED (joint angles in [-1, 1] rad, everything else N(0, 0.5), the damping
    and singularity bounds at typical values), and its outputs from the graph itself (casadi's VM, which the
    generated C equals bit for bit: tests/test_vtrig.py), as exact C99 hex literals."""
    rng = np.random.default_rng(runtime_spec.SELFTEST_SEED)
    cases = []
    for key, f in named.items():
        for _ in range(100):
            ins = [np.full(f.nnz_in(i), SELFTEST_FIXED[f.name_in(i)]) if f.name_in(i) in SELFTEST_FIXED
                   else rng.uniform(-1.0, 1.0, f.nnz_in(i)) if f.name_in(i) == "q" else rng.normal(0.0, 0.5, f.nnz_in(i))
                   for i in range(f.n_in())]
            outs = f.call([ca.DM(f.sparsity_in(i), ins[i]) for i in range(f.n_in())])
            outs = [np.array(o.nonzeros(), dtype=float) for o in outs]
            if all(np.all(np.isfinite(o)) for o in outs):
                break
        else:
            raise RuntimeError(f"selftest: {f.name()} gave a non-finite output on 100 input draws")
        cases.append(dict(name=key, c_name=f.name(), inputs=[float(v).hex() for x in ins for v in x],
                          outputs=[float(v).hex() for o in outs for v in o],
                          arg_offsets=list(np.cumsum([0] + [len(x) for x in ins[:-1]]).astype(int)),
                          res_offsets=list(np.cumsum([0] + [len(o) for o in outs[:-1]]).astype(int)),
                          n_out=sum(len(o) for o in outs)))
    return cases


def _fault_reactions() -> list[str]:
    out = ["R_NONE"] * 16
    for b in runtime_spec.STATUS_BITS:
        if b.reaction is not None:
            out[b.bit] = f"R_{b.reaction}"
    return out


def _null_doc(cfg) -> str:
    ns = cfg.null_space
    if ns.task == "elbow":
        return (f"the seed's elbow task: \"{ns.position_frame}\" altitude held null_z_offset above E, "
                f"\"{ns.attitude_frame}\" third ZYX angle held at null_phi_des")
    return "joint posture task gamma_0 = B (null_K (null_q - q) - null_D qd)"

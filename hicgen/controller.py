"""Load a generated controller: check that it is the one its sources generate, build (or reuse) its
content-addressed C library, and wrap it with ctypes; or, for debugging, the serialized casadi
functions of the same law. numpy in and out.

    ctrl = load_controller("generated/lwr4plus")        # refuses a stale or edited folder
    out = ctrl.law.hic_tau(q=..., qd=..., ...)          # the pure law, dict of numpy arrays
    rt = ctrl.runtime(ctrl.config_params())             # the real-time runtime with the config's gains
    tau, status = rt.step_hic(q, w_meas, x_des, F_des=..., s=...)

The library's C API is the real API (see the generated header); this wrapper is built from the
runtime spec recorded in the manifest (parameters, reference, diagnostics, status bits), never
written by hand. Never imports hicgen.symbolic: loading a controller needs no casadi graph.
"""

from __future__ import annotations

import ctypes as ct
import hashlib
import json
import operator
from pathlib import Path

import numpy as np

from hicgen import runtime_spec
from hicgen.codegen.build import DEFAULT_OPT, build_library

ROOT = Path(__file__).resolve().parents[1]
_DBL_P = ct.POINTER(ct.c_double)
_CTYPES = {"double": ct.c_double, "uint32_t": ct.c_uint32}


class ProvenanceError(RuntimeError):
    """A generated folder does not match its sources, its files or its library; says what and how to fix."""


class ParameterError(ValueError):
    """A runtime parameter is unknown, of the wrong size or out of range; names the parameter."""


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _diff(a, b, where="") -> list[str]:
    """Dotted paths at which two JSON-like values differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += _diff(a.get(k), b.get(k), f"{where}.{k}" if where else str(k))
        return out
    return [] if a == b else [f"{where}: {a!r} -> {b!r}"]


# ---------------------------------------------------------------------------------------- the law
class _Law:
    """The generated functions by name: call with keyword arrays, get a dict of numpy arrays."""

    def __init__(self, manifest: dict):
        self.manifest = manifest
        self.functions = manifest["functions"]

    def _prepare(self, name, kwargs):
        spec = self.functions[name]
        missing = [i["name"] for i in spec["inputs"] if i["name"] not in kwargs]
        extra = sorted(set(kwargs) - {i["name"] for i in spec["inputs"]})
        if missing or extra:
            raise TypeError(f"{name}: missing inputs {missing}, unknown inputs {extra}")
        args = []
        for i in spec["inputs"]:
            a = np.ascontiguousarray(np.asarray(kwargs[i["name"]], dtype=float).reshape(-1))
            if a.size != i["rows"] * i["cols"]:
                raise ValueError(f"{name}: input '{i['name']}' must have {i['rows'] * i['cols']} values, got {a.size}")
            args.append(a)
        return spec, args

    def input_names(self, name: str) -> list[str]:
        return [i["name"] for i in self.functions[name]["inputs"]]

    def __getattr__(self, name):
        if name.startswith("_") or name not in self.__dict__.get("functions", {}):
            raise AttributeError(name)
        return lambda **kwargs: self.call(name, **kwargs)

    @staticmethod
    def _shape(values, o):
        a = np.asarray(values, dtype=float).reshape((o["cols"], o["rows"])).T  # casadi is column-major
        return float(a[0, 0]) if a.size == 1 else (a.ravel() if o["cols"] == 1 else a)


class CLaw(_Law):
    """The law functions of the compiled library (casadi's C calling convention)."""

    def __init__(self, manifest: dict, lib: ct.CDLL):
        super().__init__(manifest)
        self.lib = lib
        w = manifest["work"]
        self._iw = (ct.c_longlong * max(1, w["iw"]))()
        self._w = (ct.c_double * max(1, w["w"]))()
        self._c = {}
        for name, spec in self.functions.items():
            f = getattr(lib, spec["c_name"])
            f.restype = ct.c_int
            f.argtypes = [ct.POINTER(_DBL_P), ct.POINTER(_DBL_P), ct.c_void_p, ct.c_void_p, ct.c_int]
            self._c[name] = f

    def call(self, name, **kwargs):
        spec, args = self._prepare(name, kwargs)
        outs = [np.zeros(o["rows"] * o["cols"]) for o in spec["outputs"]]
        arg = (_DBL_P * max(1, spec["sz_arg"]))(*[a.ctypes.data_as(_DBL_P) for a in args])
        res = (_DBL_P * max(1, spec["sz_res"]))(*[o.ctypes.data_as(_DBL_P) for o in outs])
        if self._c[name](arg, res, self._iw, self._w, 0) != 0:
            raise RuntimeError(f"{spec['c_name']} returned an error")
        return {o["name"]: self._shape(v, o) for o, v in zip(spec["outputs"], outs)}


class CasadiLaw(_Law):
    """The same functions, evaluated by casadi's virtual machine from law/*.casadi (debugging)."""

    def __init__(self, manifest: dict, gen_dir: Path):
        super().__init__(manifest)
        import casadi as ca

        self._f = {name: ca.Function.load(str(gen_dir / "law" / f"{name}.casadi")) for name in self.functions}

    def call(self, name, **kwargs):
        spec, args = self._prepare(name, kwargs)
        res = self._f[name].call(args)
        return {o["name"]: self._shape(np.array(v).ravel(order="F"), o) for o, v in zip(spec["outputs"], res)}


# ---------------------------------------------------------------------------------------- runtime
def _struct(name: str, fields: list[dict]) -> type[ct.Structure]:
    return type(name, (ct.Structure,), {"_fields_": [
        (f["name"], _CTYPES.get(f.get("ctype", "double")) * f["size"] if f["size"] > 1 else
         _CTYPES.get(f.get("ctype", "double"))) for f in fields]})


class Diagnostics(dict):
    """The runtime's diagnostics record (fields of runtime_spec.DIAGNOSTICS): d.ws_F or d["ws_F"]."""

    __getattr__ = dict.__getitem__


class DiagnosticsView:
    """Live numpy views into one diagnostics struct (refreshed by FastStep.read): vector fields are
    arrays, scalar fields read as numbers; d.ws_F or d["ws_F"]. The views are instance attributes and the
    scalars properties reading the struct's field (ctypes gives the same int / float as the view's element),
    so per-tick reads go through no __getattr__."""

    _classes: dict = {}  # struct type -> its DiagnosticsView subclass with one property per scalar field

    def __new__(cls, struct: ct.Structure):
        sub = cls._classes.get(type(struct))
        if sub is None:
            scalars = [name for name, ctype in type(struct)._fields_ if not issubclass(ctype, ct.Array)]
            sub = cls._classes[type(struct)] = type(cls.__name__, (cls,), {
                name: property(operator.attrgetter(f"_struct.{name}")) for name in scalars})
        return object.__new__(sub)

    def __init__(self, struct: ct.Structure):
        self._struct, self._views, self._scalar = struct, {}, {}
        for name, ctype in type(struct)._fields_:
            is_array = issubclass(ctype, ct.Array)
            base = ctype._type_ if is_array else ctype
            dtype = np.uint32 if base is ct.c_uint32 else np.float64
            count = ctype._length_ if is_array else 1
            view = np.frombuffer(struct, dtype=dtype, count=count, offset=getattr(type(struct), name).offset)
            self._views[name] = view
            self._scalar[name] = not is_array
            if is_array:
                self.__dict__[name] = view

    def __getattr__(self, name):
        try:
            view, scalar = self.__dict__["_views"][name], self.__dict__["_scalar"][name]
        except KeyError:
            raise AttributeError(name) from None
        return (int(view[0]) if view.dtype == np.uint32 else float(view[0])) if scalar else view

    __getitem__ = __getattr__

    def names(self) -> list[str]:
        return list(self._views)


class FastStep:
    """A runtime stepped from preallocated buffers bound once, without per-call marshalling (the shape
    of a real-time loop: write q, w, ref in place, call, read tau and the diagnostics views).
    ref is the HIC reference struct as 24 doubles: x_des, xd_des, xdd_des (6 each), F_des, s (3 each)."""

    def __init__(self, rt: "Runtime"):
        n, c, buf = rt.n, rt._c, rt._buf
        self.q, self.w, self.tau = np.zeros(n), np.zeros(6), np.zeros(n)
        self._ref = rt._Ref()
        self.ref = np.frombuffer(self._ref, dtype=float)
        self._diag = rt._Diag()
        self.diag = DiagnosticsView(self._diag)
        ptr = lambda a: a.ctypes.data_as(_DBL_P)  # noqa: E731
        q, w, tau, ref, diag = ptr(self.q), ptr(self.w), ptr(self.tau), ct.byref(self._ref), ct.byref(self._diag)
        f_hic, f_app, f_diag = c["step_hic"], c["step_approach"], c["get_diagnostics"]
        self.hic = lambda: int(f_hic(buf, q, w, ref, tau))
        self.approach = lambda with_ft=False: int(f_app(buf, q, w if with_ft else None, tau))
        self.read = lambda: f_diag(buf, diag)
        # the same storage, buffers and functions as addresses, for C that steps this runtime itself
        # (hicgen/sim/cplant.c's tick); the diagnostics fields it reads by their offsets
        addr = lambda f: ct.cast(f, ct.c_void_p).value  # noqa: E731
        D = type(self._diag)
        self.handles = dict(ctrl=ct.addressof(buf), hic=addr(f_hic), approach=addr(f_app), get_diag=addr(f_diag),
                            q=self.q.ctypes.data, w=self.w.ctypes.data, ref=ct.addressof(self._ref),
                            tau=self.tau.ctypes.data, diag=ct.addressof(self._diag), latched_at=D.latched.offset,
                            ws_F_at=D.ws_F.offset, x_at=D.x.offset, abi=rt.ctrl.manifest["abi_version"])
        if not (D.latched.size == 4 and D.ws_F.size == 24 and D.x.size == 48 and ct.sizeof(self._ref) == 24 * 8):
            raise AssertionError("FastStep.handles: the diagnostics or reference layout is not the one cplant.c reads")


class Runtime:
    """One controller instance of the C runtime: init with params, then step per control period."""

    def __init__(self, ctrl: "Controller", params: dict | None = None, tau_last=None):
        self.ctrl, self.lib, self.n = ctrl, ctrl.lib, ctrl.n
        m = ctrl.manifest
        self._spec = {p["name"]: p for p in m["params"]}
        self._Params, self._Ref, self._Diag = ctrl._structs
        self._c = ctrl._runtime_functions
        self._buf = (ct.c_double * (m["controller_size"] // 8))()
        self._p = self._Params()
        self._pv = np.frombuffer(self._p, dtype=float)
        self._ref = self._Ref()
        self._refv = np.frombuffer(self._ref, dtype=float)
        self._ref_slices = self._slices(self._Ref, m["hic_ref"])
        self._diag = self._Diag()
        self._tau = np.zeros(self.n)
        self._tau_p = self._tau.ctypes.data_as(_DBL_P)
        values = ctrl.default_params()
        values.update(self._checked(params or {}))
        self._write_params(values)
        tau0 = None if tau_last is None else self._vec(tau_last, self.n, "tau_last")
        self.status = int(self._c["init"](self._buf, ct.byref(self._p),
                                          None if tau0 is None else tau0.ctypes.data_as(_DBL_P)))
        if self.status and "LAW_SELFTEST" in ctrl.decode_status(self.status):
            code, err = ctrl.law_selftest()
            raise ProvenanceError(f"{ctrl.prefix}_init refused: the law's self-test gives outputs {err:.3g} off the "
                                  f"verified graph's (relative; the tolerance is {ctrl.selftest_tol:g}): a law object "
                                  "of another generation, or a build that reorders or approximates its arithmetic; "
                                  f"{ctrl._fix()}")
        if self.status:
            raise ParameterError(f"{ctrl.prefix}_init refused: {self._bad_param_message()} "
                                 f"({', '.join(ctrl.decode_status(self.status))})")

    # --------------------------------------------------------------------- params
    @staticmethod
    def _slices(struct, fields) -> dict[str, slice]:
        out = {}
        for f in fields:
            off = getattr(struct, f["name"]).offset // 8
            out[f["name"]] = slice(off, off + f["size"])
        return out

    def _checked(self, params: dict) -> dict[str, np.ndarray]:
        """Names and sizes checked here (ParameterError naming the parameter); ranges by the C library."""
        out = {}
        for name, v in params.items():
            if name not in self._spec:
                raise ParameterError(f"unknown controller parameter {name!r} (known: {', '.join(self._spec)})")
            a = np.asarray(v, dtype=float).reshape(-1)
            size = self._spec[name]["size"]
            if a.size != size:
                raise ParameterError(f"controller parameter {name!r} must have {size} values, got {a.size}")
            out[name] = a
        return out

    def _write_params(self, values: dict) -> None:
        for name, spec in self._spec.items():
            off = getattr(self._Params, name).offset // 8
            self._pv[off:off + spec["size"]] = values[name]

    def _bad_param_message(self) -> str:
        idx = ct.c_int(0)
        name = self._c["bad_param"](ct.byref(self._p), ct.byref(idx))
        if not name:
            return "parameters in range"
        name = name.decode()
        spec = self._spec.get(name)
        if spec is None:
            return f"parameter {name!r} violates a constraint"
        i = idx.value
        value = float(self.params_of(self._pv)[name][i])
        c = next((c for c in runtime_spec.CONSTRAINTS if c.param == name), None)
        where = f"[{i}]" if spec["size"] > 1 else ""
        lo, hi = spec["lower"][i], spec["upper"][i]
        if lo <= value <= hi and c is not None:
            return f"parameter '{name}{where}' = {value!r} violates a constraint: {c.doc}"
        return f"parameter '{name}{where}' = {value!r} ({spec['doc']}) is outside [{lo:g}, {hi:g}] {spec['unit']}"

    def params_of(self, flat) -> dict[str, np.ndarray]:
        out = {}
        for name, spec in self._spec.items():
            off = getattr(self._Params, name).offset // 8
            out[name] = np.array(flat[off:off + spec["size"]])
        return out

    @property
    def params(self) -> dict[str, np.ndarray]:
        """The parameters in use, read back from the library (a re-tare changes theta_ft)."""
        p = self._Params()
        self._c["get_params"](self._buf, ct.byref(p))
        return self.params_of(np.frombuffer(p, dtype=float))

    def set_params(self, **changes) -> int:
        """Change parameters without resetting the runtime's state. Returns 0; raises ParameterError
        (nothing changed) naming the first bad parameter."""
        current = self.params
        current.update(self._checked(changes))
        saved = self._pv.copy()
        self._write_params(current)
        st = int(self._c["set_params"](self._buf, ct.byref(self._p)))
        if st:
            msg = self._bad_param_message()
            self._pv[:] = saved
            raise ParameterError(f"{self.ctrl.prefix}_set_params refused: {msg}")
        return 0

    # --------------------------------------------------------------------- steps
    @staticmethod
    def _vec(v, n, what):
        a = np.ascontiguousarray(np.asarray(v, dtype=float).reshape(-1))
        if a.size != n:
            raise ValueError(f"{what} must have {n} values, got {a.size}")
        return a

    def approach_start(self, q0, q_f, T: float) -> int:
        q0, q_f = self._vec(q0, self.n, "approach_start: q0"), self._vec(q_f, self.n, "approach_start: q_f")
        return int(self._c["approach_start"](self._buf, q0.ctypes.data_as(_DBL_P), q_f.ctypes.data_as(_DBL_P),
                                              ct.c_double(T)))

    def step_approach(self, q, w_meas=None):
        """(tau, status); w_meas (the raw F/T reading) enables the contact reflexes in this phase."""
        q = self._vec(q, self.n, "step_approach: q")
        w = None if w_meas is None else self._vec(w_meas, 6, "step_approach: w_meas")
        st = self._c["step_approach"](self._buf, q.ctypes.data_as(_DBL_P),
                                      None if w is None else w.ctypes.data_as(_DBL_P), self._tau_p)
        return self._tau.copy(), int(st)

    def step_hic(self, q, w_meas, x_des, xd_des=None, xdd_des=None, F_des=None, s=None):
        """One HIC step; omitted reference fields are zero. Returns (tau, status)."""
        r, sl = self._refv, self._ref_slices
        r[:] = 0.0
        r[sl["x_des"]] = self._vec(x_des, 6, "step_hic: x_des")
        for name, v in (("xd_des", xd_des), ("xdd_des", xdd_des), ("F_des", F_des), ("s", s)):
            if v is not None:
                r[sl[name]] = self._vec(v, sl[name].stop - sl[name].start, f"step_hic: {name}")
        q = self._vec(q, self.n, "step_hic: q")
        w = self._vec(w_meas, 6, "step_hic: w_meas")
        st = self._c["step_hic"](self._buf, q.ctypes.data_as(_DBL_P), w.ctypes.data_as(_DBL_P), ct.byref(self._ref),
                                  self._tau_p)
        return self._tau.copy(), int(st)

    def fast(self) -> FastStep:
        """Buffers and bound calls for a tight loop (see FastStep)."""
        return FastStep(self)

    def tare_start(self, samples: int) -> int:
        return int(self._c["tare_start"](self._buf, ct.c_uint32(int(samples))))

    def clear_faults(self) -> int:
        """End the reaction; returns the faults that were latched."""
        return int(self._c["clear_faults"](self._buf))

    def diagnostics(self) -> Diagnostics:
        self._c["get_diagnostics"](self._buf, ct.byref(self._diag))
        out = Diagnostics()
        for name, ctype in self._Diag._fields_:
            v = getattr(self._diag, name)
            out[name] = np.array(v[:]) if isinstance(v, ct.Array) else (int(v) if ctype is ct.c_uint32 else float(v))
        return out


# ---------------------------------------------------------------------------------------- folder
class Controller:
    """A generated controller folder: its manifest, the law and a factory of runtimes."""

    def __init__(self, gen_dir: Path, backend: str = "c", opt=DEFAULT_OPT, config=None, check_sources: bool = True,
                 build: Path | None = None):
        self.gen_dir = Path(gen_dir).resolve()
        manifest_path = self.gen_dir / "manifest.json"
        if not manifest_path.is_file():
            raise FileNotFoundError(f"{manifest_path}: not a generated controller folder (run `make generate`)")
        self.manifest = m = json.loads(manifest_path.read_text())
        self.prefix, self.n = m["prefix"], m["n"]
        self.status_bits = {b["name"]: b["bit"] for b in m["status_bits"]}
        self.fault_mask = m["fault_mask"]
        self.provenance: dict = {"folder": str(self.gen_dir), "build_id": m.get("build_id")}
        self._check_files()
        self.config_path = self._config_path(config)
        self.robot = None
        if check_sources:
            self._check_sources()
        self.lib = None
        if backend == "c":
            so = build_library(self.gen_dir, f"hicgen_{self.prefix}", tuple(opt), build=build,
                               log=lambda msg: print(f"[hicgen] {msg} (once per content key)", flush=True))
            self.lib = ct.CDLL(str(so))
            self.provenance["library"] = str(so)
            self._check_library()
            self._structs = (_struct("Params", m["params"]), _struct("HicRef", m["hic_ref"]),
                             _struct("Diagnostics", m["diagnostics"]))
            self._runtime_functions = self._bind_runtime()
            self.law = CLaw(m, self.lib)
        elif backend == "casadi":
            self.law = CasadiLaw(m, self.gen_dir)
        else:
            raise ValueError(f"backend must be 'c' or 'casadi', got {backend!r}")

    # --------------------------------------------------------------------- provenance
    def _fix(self) -> str:
        cfg = self.manifest["inputs"].get("config_path") or f"hicgen/robots/{self.manifest['robot']}/robot.toml"
        return f"run `make generate ROBOT={self.manifest['robot']} CONFIG={cfg}` (or hicgen generate --config ...)"

    def _check_files(self) -> None:
        if self.manifest.get("abi_version") != runtime_spec.ABI_VERSION:
            raise ProvenanceError(f"{self.gen_dir}: generated for runtime ABI {self.manifest.get('abi_version')}, "
                                  f"this hicgen has ABI {runtime_spec.ABI_VERSION}; {self._fix()}")
        files = self.manifest.get("files", {})
        for rel, digest in files.items():
            p = self.gen_dir / rel
            if not p.is_file():
                raise ProvenanceError(f"{p}: listed in the manifest but missing; {self._fix()}")
            if _sha256(p) != digest:
                raise ProvenanceError(f"{p}: differs from what was generated (edited by hand?); {self._fix()}")
        extra = sorted(str(p.relative_to(self.gen_dir)) for p in self.gen_dir.glob("*.[ch]") if
                       str(p.relative_to(self.gen_dir)) not in files)
        if extra:
            raise ProvenanceError(f"{self.gen_dir}: source files not in the manifest: {', '.join(extra)}; {self._fix()}")

    def _config_path(self, config) -> Path | None:
        if config is not None:
            return Path(config).resolve()
        rec = self.manifest["inputs"].get("config_path")
        if rec is None:
            return None
        p = Path(rec)
        return p if p.is_absolute() else ROOT / p

    def _check_sources(self) -> None:
        """The recorded compile-time inputs against the config, URDF and hicgen sources as they are now."""
        from hicgen.codegen.generate import source_hashes
        from hicgen.robot import Robot

        rec = self.manifest["inputs"]
        changed = [f"hicgen/{k}" for k, v in sorted(source_hashes().items()) if rec["sources"].get(k) != v]
        changed += [f"hicgen/{k} (removed)" for k in sorted(set(rec["sources"]) - set(source_hashes()))]
        if changed:
            raise ProvenanceError(f"{self.gen_dir}: the code generator changed since it was generated "
                                  f"({', '.join(changed)}); {self._fix()}")
        if self.config_path is None or not self.config_path.is_file():
            self.provenance["sources"] = f"not checked: config {self.config_path} not found"
            return
        robot = Robot.load(self.config_path)
        diffs = _diff(rec["compile_time"], robot.cfg.compile_time())
        if diffs:
            raise ProvenanceError(f"{self.config_path}: compile-time field(s) changed since {self.gen_dir} was "
                                  f"generated: {'; '.join(diffs)}; {self._fix()}")
        if _sha256(robot.cfg.urdf) != rec["urdf_sha256"]:
            raise ProvenanceError(f"{robot.cfg.urdf}: the URDF changed since {self.gen_dir} was generated; "
                                  f"{self._fix()}")
        if robot.model_hash() != rec["model_sha256"]:
            raise ProvenanceError(f"{self.config_path}: the imported model changed since {self.gen_dir} was "
                                  f"generated; {self._fix()}")
        self.robot = robot
        self.provenance["sources"] = f"checked against {self.config_path}"

    def _check_library(self) -> None:
        P, lib = self.prefix, self.lib
        build_id, abi, size = (getattr(lib, f"{P}_{n}") for n in ("build_id", "abi_version", "sizeof_controller"))
        build_id.restype, abi.restype, size.restype = ct.c_char_p, ct.c_uint32, ct.c_size_t
        got = build_id().decode()
        if got != self.manifest["build_id"] or abi() != self.manifest["abi_version"]:
            raise ProvenanceError(f"{self.provenance['library']}: build id {got} is not the manifest's "
                                  f"{self.manifest['build_id']}; {self._fix()}")
        if size() != self.manifest["controller_size"]:
            raise ProvenanceError(f"{self.provenance['library']}: controller size differs from the manifest")

    def _bind_runtime(self) -> dict:
        P, lib, c = self.prefix, self.lib, {}
        sig = {"init": ct.c_uint32, "set_params": ct.c_uint32, "approach_start": ct.c_uint32,
               "step_approach": ct.c_uint32, "step_hic": ct.c_uint32, "tare_start": ct.c_uint32,
               "clear_faults": ct.c_uint32, "get_diagnostics": None, "get_params": None, "bad_param": ct.c_char_p,
               "law_selftest": ct.c_uint32}
        for name, restype in sig.items():
            f = getattr(lib, f"{P}_{name}")
            f.restype = restype
            c[name] = f
        return c

    # --------------------------------------------------------------------- params, runtimes
    def default_params(self) -> dict[str, np.ndarray]:
        """The parameters recorded at generation (the config's values then)."""
        return {p["name"]: np.array(p["default"], dtype=float) for p in self.manifest["params"]}

    def config_params(self) -> dict[str, np.ndarray]:
        """The runtime parameters of the config as it is now ([controller] is read at run time)."""
        if self.robot is None:
            if self.config_path is None or not self.config_path.is_file():
                raise FileNotFoundError(f"{self.gen_dir}: its config {self.config_path} is not available")
            from hicgen.robot import Robot

            self.robot = Robot.load(self.config_path)
        return {k: np.array(v) for k, v in self.robot.params.items()}

    def runtime(self, params: dict | None = None, tau_last=None) -> Runtime:
        if self.lib is None:
            raise RuntimeError("the runtime needs the compiled library (backend='c')")
        return Runtime(self, params, tau_last)

    selftest_tol = runtime_spec.SELFTEST_TOL

    def law_selftest(self) -> tuple[int, float]:
        """(code, max_err) of <P>_law_selftest: 0 the library's law equals the graph bit for bit on its built-in
        inputs, 1 within SELFTEST_TOL, 2 beyond (init refuses it)."""
        if self.lib is None:
            raise RuntimeError("the self-test needs the compiled library (backend='c')")
        err = ct.c_double(0.0)
        return int(self._runtime_functions["law_selftest"](ct.byref(err))), float(err.value)

    def decode_status(self, status: int) -> list[str]:
        return [name for name, bit in sorted(self.status_bits.items(), key=lambda kv: kv[1]) if status & (1 << bit)]


def load_controller(gen_dir, backend: str = "c", **kwargs) -> Controller:
    """The generated controller in gen_dir, through its compiled library (backend 'c') or casadi;
    refuses (ProvenanceError) a folder whose files, sources or library do not match its manifest."""
    return Controller(Path(gen_dir), backend, **kwargs)

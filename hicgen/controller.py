"""Load a generated controller: the compiled C library through ctypes (or, for debugging, the
serialized casadi functions of the same law), numpy in and out.

    ctrl = load_controller("generated/lwr4plus")        # compiles build/lwr4plus/lib if needed
    out = ctrl.law.hic_tau(q=..., qd=..., ...)          # the pure law, dict of numpy arrays
    rt = ctrl.runtime()                                 # the real-time runtime (state, safety)
    tau, status = rt.step_hic(q, w_meas, ref)

The library's C API is the real API (see the generated header); this wrapper only marshals arrays.
Never imports hicgen.symbolic: loading a controller needs no casadi graph.
"""

from __future__ import annotations

import ctypes as ct
import json
from pathlib import Path

import numpy as np

from hicgen.codegen.build import build_library

ROOT = Path(__file__).resolve().parents[1]
_DBL_P = ct.POINTER(ct.c_double)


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


class Runtime:
    """One controller instance of the C runtime: init with params, then step per control period."""

    _SIGNATURES = {"init": ct.c_uint32, "set_params": ct.c_uint32, "approach_start": ct.c_uint32,
                   "step_approach": ct.c_uint32, "step_hic": ct.c_uint32, "clear_faults": None, "diagnostics": None}

    def __init__(self, ctrl: "Controller", params: dict | None = None):
        self.ctrl, self.lib, P = ctrl, ctrl.lib, ctrl.prefix
        self.n = ctrl.n
        self._c = {}
        for name, restype in self._SIGNATURES.items():
            f = self.lib[f"{P}_{name}"]
            f.restype = restype
            self._c[name] = f
        self._buf = ct.create_string_buffer(self.lib[f"{P}_sizeof_controller"]())
        self.params = ctrl.default_params()
        if params:
            self.params.update({k: np.asarray(v, dtype=float) for k, v in params.items()})
        self.status = self.init()

    def _params_array(self) -> np.ndarray:
        unknown = sorted(set(self.params) - {p["name"] for p in self.ctrl.manifest["params"]})
        if unknown:
            raise KeyError(f"unknown controller parameter(s) {unknown}")
        flat = []
        for p in self.ctrl.manifest["params"]:
            v = np.asarray(self.params[p["name"]], dtype=float).reshape(-1)
            if v.size != p["size"]:
                raise ValueError(f"parameter '{p['name']}' must have {p['size']} values, got {v.size}")
            flat.append(v)
        return np.ascontiguousarray(np.concatenate(flat))

    def init(self) -> int:
        """(Re)initialise with self.params; returns the status word (0 = ok)."""
        self._p = self._params_array()
        return int(self._c["init"](self._buf, self._p.ctypes.data_as(_DBL_P)))

    def set_params(self, **changes) -> int:
        """Change parameters without resetting the runtime's state; returns 0 or HICGEN_BAD_PARAMS."""
        candidate = {**self.params, **{k: np.asarray(v, dtype=float).reshape(-1) for k, v in changes.items()}}
        old, self.params = self.params, candidate
        p = self._params_array()
        st = int(self._c["set_params"](self._buf, p.ctypes.data_as(_DBL_P)))
        if st:
            self.params = old
        else:
            self._p = p
        return st

    def approach_start(self, q0, q_f, T: float) -> int:
        q0, q_f = self._vec(q0, self.n), self._vec(q_f, self.n)
        return int(self._c["approach_start"](self._buf, q0.ctypes.data_as(_DBL_P), q_f.ctypes.data_as(_DBL_P),
                                              ct.c_double(T)))

    def step_approach(self, q):
        q, tau = self._vec(q, self.n), np.zeros(self.n)
        st = self._c["step_approach"](self._buf, q.ctypes.data_as(_DBL_P), tau.ctypes.data_as(_DBL_P))
        return tau, int(st)

    def step_hic(self, q, w_meas, x_des, xd_des=None, xdd_des=None, F_des=None, s=None):
        """One HIC step; ref fields default to zero. Returns (tau, status)."""
        z6, z3 = np.zeros(6), np.zeros(3)
        ref = np.concatenate([self._vec(x_des, 6), self._vec(z6 if xd_des is None else xd_des, 6),
                              self._vec(z6 if xdd_des is None else xdd_des, 6), self._vec(z3 if F_des is None else F_des, 3),
                              self._vec(z3 if s is None else s, 3)])
        q, w, tau = self._vec(q, self.n), self._vec(w_meas, 6), np.zeros(self.n)
        st = self._c["step_hic"](self._buf, q.ctypes.data_as(_DBL_P), w.ctypes.data_as(_DBL_P),
                                  ref.ctypes.data_as(_DBL_P), tau.ctypes.data_as(_DBL_P))
        return tau, int(st)

    def clear_faults(self) -> None:
        self._c["clear_faults"](self._buf)

    def diagnostics(self) -> dict:
        out = np.zeros(6 * 4 + 3 + 3 + 3 + self.n + 2)
        self._c["diagnostics"](self._buf, out.ctypes.data_as(_DBL_P))
        keys = [("w_S", 6), ("x", 6), ("xd", 6), ("a_cmd", 6), ("ws_F", 3), ("pivot_min", 1), ("cos_theta", 1),
                ("cos_theta_L5", 1), ("s", 3), ("qd", self.n), ("status", 1), ("latched", 1)]
        d, i = {}, 0
        for k, size in keys:
            d[k] = out[i:i + size].copy() if size > 1 else float(out[i])
            i += size
        d["status"], d["latched"] = int(d["status"]), int(d["latched"])
        return d

    @staticmethod
    def _vec(v, n):
        a = np.ascontiguousarray(np.asarray(v, dtype=float).reshape(-1))
        if a.size != n:
            raise ValueError(f"expected {n} values, got {a.size}")
        return a


class Controller:
    """A generated controller folder: its manifest, the law and a factory of runtimes."""

    def __init__(self, gen_dir: Path, backend: str = "c", lib_dir: Path | None = None, opt=("-O2",)):
        self.gen_dir = Path(gen_dir).resolve()
        manifest_path = self.gen_dir / "manifest.json"
        if not manifest_path.is_file():
            raise FileNotFoundError(f"{manifest_path}: not a generated controller folder (run `make generate`)")
        self.manifest = json.loads(manifest_path.read_text())
        self.prefix, self.n = self.manifest["prefix"], self.manifest["n"]
        self.status_bits = self.manifest["status_bits"]
        self.lib = None
        if backend == "c":
            lib_dir = Path(lib_dir) if lib_dir else ROOT / "build" / self.manifest["robot"] / "lib"
            so = build_library(self.gen_dir, lib_dir, f"hicgen_{self.prefix}", tuple(opt))
            self.lib = ct.CDLL(str(so))
            self.law = CLaw(self.manifest, self.lib)
        elif backend == "casadi":
            self.law = CasadiLaw(self.manifest, self.gen_dir)
        else:
            raise ValueError(f"backend must be 'c' or 'casadi', got {backend!r}")

    def default_params(self) -> dict:
        return {p["name"]: np.array(p["default"]) if p["size"] > 1 else np.array([p["default"][0]])
                for p in self.manifest["params"]}

    def runtime(self, params: dict | None = None) -> Runtime:
        if self.lib is None:
            raise RuntimeError("the runtime needs the compiled library (backend='c')")
        return Runtime(self, params)

    def decode_status(self, status: int) -> list[str]:
        return [name for name, bit in sorted(self.status_bits.items(), key=lambda kv: kv[1]) if status & (1 << bit)]


def load_controller(gen_dir, backend: str = "c", **kwargs) -> Controller:
    """The generated controller in gen_dir, through its compiled library (backend 'c') or casadi."""
    return Controller(Path(gen_dir), backend, **kwargs)

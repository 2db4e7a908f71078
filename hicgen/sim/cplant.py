"""The twin's per-tick plumbing in C (hicgen/sim/cplant.c): built once per content key against the MuJoCo of the
`mujoco` wheel, bound with ctypes, used by hicgen.sim.plant.TwinPlant for its physics steps and the computed
head of its truth. The same operations as the Python of hicgen/sim/twin.py in the same order, so the same bits
(tests/test_cplant.py); what it saves is the Python around them (the demo loop's ticks).

Content-addressed like the controller libraries (hicgen/codegen/build.py): build/sim/<key>/ with key = hash(the
C source, the wheel's MuJoCo version and library, the compiler's version, the flags). HICGEN_PLANT=python makes
TwinPlant use the Python path instead (the reference the tests compare against); a failed build is an error
naming the command, never a silent fallback."""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from hicgen.artifacts import BUILD
from hicgen.codegen.build import compiler_version

SOURCE = Path(__file__).with_name("cplant.c")
FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", "-fPIC", "-shared")
MAX_LINKS = 64  # the C's per-link table
RUNTIME_ABI = 4  # the runtime ABI whose step functions hicgen_tick calls (their signatures, the structs' layout)


def mujoco_dir() -> Path:
    return Path(mujoco.__file__).parent


def mujoco_lib() -> Path:
    libs = sorted(mujoco_dir().glob("libmujoco.so*"))
    if not libs:
        raise FileNotFoundError(f"{mujoco_dir()}: no libmujoco.so* in the mujoco package (hicgen/sim/cplant.py "
                                "links the wheel's MuJoCo)")
    return libs[0]


def key(cc: str = "gcc") -> str:
    lib = mujoco_lib()
    h = hashlib.sha256()
    for part in (SOURCE.read_bytes(), mujoco.__version__.encode(), str(lib).encode(),
                 str(lib.stat().st_size).encode(), compiler_version(cc).encode(), " ".join(FLAGS).encode()):
        h.update(part + b"\0")
    return h.hexdigest()[:24]


def build(cc: str = "gcc", out_root: Path | None = None) -> Path:
    """libhicgen_cplant.so for this source and this MuJoCo, built once per key (atomically: a concurrent build of
    the same key by another process is identical)."""
    out = Path(out_root or BUILD) / "sim" / key(cc)
    so = out / "libhicgen_cplant.so"
    if so.is_file():
        return so
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    lib = mujoco_lib()
    cmd = [cc, *FLAGS, "-isystem", str(mujoco_dir() / "include"), str(SOURCE), "-o", str(tmp / so.name), str(lib),
           f"-Wl,-rpath,{lib.parent}", "-lm"]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode:
            raise RuntimeError(f"{SOURCE}: the twin's C plumbing did not compile ({' '.join(cmd)}):\n{r.stderr}")
        try:
            os.replace(tmp, out)
        except OSError:
            if not so.is_file():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return so


class _Ids(ctypes.Structure):
    _fields_ = [("ngeom", ctypes.c_int), ("obj_body", ctypes.c_int), ("obj_dof", ctypes.c_int),
                ("efc_direct", ctypes.c_int), ("mu", ctypes.c_double), ("r_yaw", ctypes.c_double),
                ("g_n", ctypes.c_double), ("kind", ctypes.c_void_p), ("link", ctypes.c_void_p),
                ("ws_R_b", ctypes.c_void_p), ("b_p_ws", ctypes.c_void_p)]


class _TickSpec(ctypes.Structure):
    _fields_ = [(name, ctypes.c_void_p) for name in ("ctrl", "hic", "approach", "get_diag", "q", "w", "ref", "tau",
                                                     "diag")] + \
               [(name, ctypes.c_int) for name in ("latched_at", "ws_F_at", "x_at", "n")] + \
               [(name, ctypes.c_void_p) for name in ("qadr", "tau_lo", "tau_hi", "tau_applied")] + \
               [(name, ctypes.c_int) for name in ("decimation", "e_body", "n_tracked")] + [("tracked", ctypes.c_void_p)]


@functools.lru_cache(maxsize=None)
def library() -> ctypes.CDLL:
    lib = ctypes.CDLL(str(build()))
    vp, i, d = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    for name, args in (("hicgen_physics_steps", [vp, vp, i, i, d, vp]), ("hicgen_truth_head", [vp, vp, vp, d, vp, vp]),
                       ("hicgen_table_normal", [vp, vp, vp, vp]), ("hicgen_tick", [vp, vp, vp, vp, i, d, d, vp, vp])):
        f = getattr(lib, name)
        f.argtypes, f.restype = args, ctypes.c_int  # 0, or 1 after a MuJoCo error
    lib.hicgen_cplant_error.argtypes, lib.hicgen_cplant_error.restype = [], ctypes.c_char_p
    return lib


def _raise(what: str):
    """A MuJoCo error inside the C, as the bindings raise it (the runner ends the run with it, its log kept)."""
    raise mujoco.FatalError(f"{library().hicgen_cplant_error().decode(errors='replace')} (in {what}, hicgen/sim/cplant.c)")


def enabled() -> bool:
    """The C path unless HICGEN_PLANT=python (any other value is an error: a typo must not pick a path)."""
    v = os.environ.get("HICGEN_PLANT", "c")
    if v not in ("c", "python"):
        raise ValueError(f"HICGEN_PLANT={v!r}: expected 'c' (the default) or 'python'")
    return v == "c"


def refusal(model: mujoco.MjModel, ids, obj_body: int) -> str | None:
    """Why the C does not apply to this model (the Python path then runs), or None: where its results would
    not be the Python path's."""
    if obj_body != ids.obj_body:
        return f"the object's pose body {obj_body} is not its mass body {ids.obj_body}"
    if not ids.table_axes_world:
        return "the table's axes are not the world's (numpy's rotation products there are not reproduced in C)"
    if model.nbody > MAX_LINKS:
        return f"{model.nbody} bodies, more than the C's per-link table holds ({MAX_LINKS})"
    if model.nflex:
        return "the model has flex objects (their contacts have no geom pair)"
    if np.any(model.geom_gap > 0):
        return "a geom has a gap (contacts outside the constraint set, which twin.contact_sums does not read)"
    return None


class CPlant:
    """The C functions bound to one model and data (TwinPlant makes one per reset): physics_steps(n, normal),
    truth_head(t, out_address) -> table normal (writes plant.TRUTH_SCALARS float64s at out_address),
    table_normal(), tick_function(...). A MuJoCo error inside them raises mujoco.FatalError."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, ids, obj_body: int, ws_R_b, b_p_ws):
        why = refusal(model, ids, obj_body)
        if why:
            raise ValueError(f"cplant: {why}; the Python path applies (HICGEN_PLANT=python)")
        ng = model.ngeom
        kind = np.zeros((ng, ng), np.int8)
        link = np.zeros((ng, ng), np.intc)
        for g1, row in enumerate(ids.pair_kind):
            for g2, k in enumerate(row):
                if isinstance(k, float):
                    kind[g1, g2] = int(k)
                elif k is not None:
                    kind[g1, g2], link[g1, g2] = 3, k
        R, p = np.ascontiguousarray(ws_R_b, float), np.ascontiguousarray(b_p_ws, float)
        self.ids = _Ids(ng, ids.obj_body, ids.obj_dof, int(ids.efc_direct), ids.mu, ids.r_yaw, ids.g_n,
                        kind.ctypes.data, link.ctypes.data, R.ctypes.data, p.ctypes.data)
        self._out = ctypes.c_double()
        # every address handed to the C lives as long as this object: the arrays, the model and the data
        self._keep = (kind, link, R, p)
        self.model, self.data = model, data
        self._ticks: dict[tuple, "_Tick"] = {}
        self._m, self._d, self._ip = model._address, data._address, ctypes.addressof(self.ids)
        self._out_p = ctypes.addressof(self._out)
        lib = library()
        self._steps, self._head, self._normal = lib.hicgen_physics_steps, lib.hicgen_truth_head, lib.hicgen_table_normal

    # bound methods: each holds the CPlant, so the addresses it passes live as long as the method does
    def physics_steps(self, n: int, table_normal=None) -> None:
        if self._steps(self._m, self._d, n, table_normal is not None, 0.0 if table_normal is None else table_normal,
                       self._ip):
            _raise("the physics steps")

    def truth_head(self, t: float, out_address: int) -> float:
        if self._head(self._m, self._d, self._ip, t, out_address, self._out_p):
            _raise("the truth's contact sums")
        return self._out.value

    def table_normal(self) -> float:
        if self._normal(self._m, self._d, self._ip, self._out_p):
            _raise("the table normal")
        return self._out.value

    def tick_function(self, fast, n: int, qadr, tau_lo, tau_hi, decimation: int, e_body: int, tracked):
        """(tick(hic, phase, t, row_address), tau_applied): hicgen_tick bound to the controller runtime of `fast`
        (hicgen.controller.FastStep) and this plant, made once per runtime and limits; tau_applied is the array the
        C writes the applied torque to."""
        h = fast.handles
        if h["abi"] != RUNTIME_ABI:
            raise ValueError(f"cplant: the controller's runtime ABI is {h['abi']}, hicgen_tick (hicgen/sim/cplant.c) calls "
                             f"ABI {RUNTIME_ABI}'s step functions: update it with the runtime's signatures")
        if not (n == len(fast.q) == len(fast.tau) == self.model.nu == len(tau_lo) == len(tau_hi) == len(qadr)):
            raise ValueError(f"cplant: {n} joints, but the runtime has {len(fast.q)}, the model {self.model.nu} "
                             f"actuators and the limits {len(tau_lo)}, {len(tau_hi)} entries")
        arrays = (np.array(qadr, np.intc), np.array(tau_lo, float), np.array(tau_hi, float), np.array(tracked, np.intc))
        key = (id(fast), decimation, e_body, *(a.tobytes() for a in arrays))
        if key not in self._ticks:
            self._ticks[key] = _Tick(self, fast, n, *arrays, decimation, e_body)
        t = self._ticks[key]
        return t, t.tau_applied


class _Tick:
    """hicgen_tick bound to a CPlant and a runtime: tick(hic, phase, t, row_address) -> status. It holds the plant,
    the runtime's FastStep and the arrays its spec points into."""

    def __init__(self, plant: CPlant, fast, n: int, qadr, tau_lo, tau_hi, tracked, decimation: int, e_body: int):
        h = fast.handles
        self.plant, self.fast, self.arrays = plant, fast, (qadr, tau_lo, tau_hi, tracked)
        self.tau_applied = np.zeros(n)
        self.spec = _TickSpec(h["ctrl"], h["hic"], h["approach"], h["get_diag"], h["q"], h["w"], h["ref"], h["tau"],
                              h["diag"], h["latched_at"], h["ws_F_at"], h["x_at"], n, qadr.ctypes.data,
                              tau_lo.ctypes.data, tau_hi.ctypes.data, self.tau_applied.ctypes.data, decimation, e_body,
                              len(tracked), tracked.ctypes.data)
        self.status = ctypes.c_uint32()
        self._fn = library().hicgen_tick
        self._args = (plant._m, plant._d, plant._ip, ctypes.addressof(self.spec))
        self._status_p = ctypes.addressof(self.status)

    def __call__(self, hic: bool, phase: int, t: float, row: int) -> int:
        if self._fn(*self._args, hic, phase, t, row, self._status_p):
            _raise("the tick")
        return self.status.value
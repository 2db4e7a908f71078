"""The twin's per-tick plumbing in C (hicgen/sim/cplant.c): built once per content key against the MuJoCo of the
`mujoco` wheel, bound with ctypes, used by hicgen.sim.plant.TwinPlant for its physics steps and the computed
head of its truth. The same operations as the Python of hicgen/sim/twin.py in the same order, so the same bits
(tests/test_plant_fast_path.py); what it saves is the Python around them (the demo loop's ticks).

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
    lib.hicgen_physics_steps.argtypes = [vp, vp, i, i, d, vp]
    lib.hicgen_physics_steps.restype = None
    lib.hicgen_truth_head.argtypes = [vp, vp, vp, d, vp]
    lib.hicgen_truth_head.restype = d
    lib.hicgen_table_normal.argtypes = [vp, vp, vp]
    lib.hicgen_table_normal.restype = d
    lib.hicgen_tick.argtypes = [vp, vp, vp, vp, i, d, d, vp]
    lib.hicgen_tick.restype = ctypes.c_uint32
    return lib


def enabled() -> bool:
    """The C path unless HICGEN_PLANT=python (any other value is an error: a typo must not pick a path)."""
    v = os.environ.get("HICGEN_PLANT", "c")
    if v not in ("c", "python"):
        raise ValueError(f"HICGEN_PLANT={v!r}: expected 'c' (the default) or 'python'")
    return v == "c"


class CPlant:
    """The C functions bound to one model and data (TwinPlant makes one per reset): physics_steps(n, normal),
    truth_head(t, out) -> table normal; out is a float64 array of 15 (plant.TRUTH_SCALARS) written in place."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, ids, obj_body: int, ws_R_b, b_p_ws):
        if obj_body != ids.obj_body:
            raise ValueError(f"cplant: the object's pose body {obj_body} is not its mass body {ids.obj_body}")
        if not ids.table_axes_world:  # the tilted table's numpy products are not reproduced in C
            raise ValueError("cplant: the table's axes are not the world's; use the Python path (HICGEN_PLANT=python)")
        if model.nbody > MAX_LINKS:
            raise ValueError(f"cplant: {model.nbody} bodies, more than the C's per-link table holds ({MAX_LINKS})")
        ng = model.ngeom
        kind = np.zeros((ng, ng), np.int8)
        link = np.zeros((ng, ng), np.intc)
        for g1, row in enumerate(ids.pair_kind):
            for g2, k in enumerate(row):
                if isinstance(k, float):
                    kind[g1, g2] = int(k)
                elif k is not None:
                    kind[g1, g2], link[g1, g2] = 3, k
        self._keep = (kind, link, np.ascontiguousarray(ws_R_b, float), np.ascontiguousarray(b_p_ws, float))
        self.ids = _Ids(ng, ids.obj_body, ids.obj_dof, int(ids.efc_direct), ids.mu, ids.r_yaw, ids.g_n,
                        kind.ctypes.data, link.ctypes.data, self._keep[2].ctypes.data, self._keep[3].ctypes.data)
        self._keep += (model, data)  # the addresses below live as long as these objects
        self._m, self._d = model._address, data._address
        lib = library()
        m, d, p = model._address, data._address, ctypes.addressof(self.ids)
        steps, head, normal = lib.hicgen_physics_steps, lib.hicgen_truth_head, lib.hicgen_table_normal
        self.physics_steps = lambda n, table_normal=None: steps(m, d, n, table_normal is not None,
                                                                0.0 if table_normal is None else table_normal, p)
        self.truth_head = lambda t, out_address: head(m, d, p, t, out_address)
        self.table_normal = lambda: normal(m, d, p)

    def tick_function(self, fast, n: int, qadr, tau_lo, tau_hi, decimation: int, e_body: int, tracked):
        """(tick(hic, phase, t, row_address) -> status, tau_applied): hicgen_tick bound to the controller runtime of
        `fast` (hicgen.controller.FastStep) and this plant; tau_applied is the array the C writes the applied torque
        to."""
        h = fast.handles
        if h["abi"] != RUNTIME_ABI:
            raise ValueError(f"cplant: the controller's runtime ABI is {h['abi']}, hicgen_tick (hicgen/sim/cplant.c) calls "
                             f"ABI {RUNTIME_ABI}'s step functions: update it with the runtime's signatures")
        keep = [np.ascontiguousarray(qadr, np.intc), np.ascontiguousarray(tau_lo, float),
                np.ascontiguousarray(tau_hi, float), np.zeros(n), np.ascontiguousarray(tracked, np.intc)]
        spec = _TickSpec(h["ctrl"], h["hic"], h["approach"], h["get_diag"], h["q"], h["w"], h["ref"], h["tau"],
                         h["diag"], h["latched_at"], h["ws_F_at"], h["x_at"], n, *(a.ctypes.data for a in keep[:4]),
                         decimation, e_body, len(keep[4]), keep[4].ctypes.data)
        self._keep += (spec, keep, fast)
        fn, m, d, p, sp = library().hicgen_tick, self._m, self._d, ctypes.addressof(self.ids), ctypes.addressof(spec)
        return (lambda hic, phase, t, row: fn(m, d, p, sp, hic, phase, t, row)), keep[3]

"""The typed run log: one row per control tick in a preallocated float matrix (doubling when full):
the controller's side (phase, status, q, tau, diagnostics, reference) and the plant's Truth, given by the
plant itself when it can (TwinPlant.truth_parts: no Truth object per tick; the row then written by one
tuple and one concatenate) or flattened from its Truth; named columns are views into it; saved to .npz (one array per field), with
the phase table and run metadata, and loadable back."""

from __future__ import annotations

import json
import time
import zipfile
import zlib
from pathlib import Path

import numpy as np

from hicgen.sim.plant import TRUTH_SCALARS, flatten_truth, truth_columns
from hicgen.tasks.blocks import F, S, X, XD, XDD

# Integer fields, stored exactly in the float row (uint32 status words fit in a double).
INTEGER = {"phase": np.int16, "status": np.uint32, "latched": np.uint32}
# The controller's side of a row: q (as the controller got it), tau (its output), ws_F and x (its
# diagnostics), ref (the reference it was given).
CONTROLLER = ("phase", "status", "latched", "q", "tau", "ws_F", "x", "ref")


def columns(n: int, bodies: tuple[str, ...]) -> dict[str, tuple[int, ...]]:
    """Field name -> per-tick shape (the order of arrays() and of the saved file). Measured: q, tau, ws_F,
    x, ref (CONTROLLER); the plant's Truth: t, q_true, b_p_E, b_R_E, the contact forces F_*, object_ws
    and b_p_<tracked link> (hicgen.sim.plant.truth_columns)."""
    truth = truth_columns(n, bodies)
    cols = {"t": (), "phase": (), "status": (), "latched": (),
            "F_hand_object": (), "F_hand_table": (), "F_object_table": (), "F_links_table": (),
            "q": (n,), "tau": (n,), "ws_F": (3,), "x": (6,), "ref": (24,)}
    # the saved order (the row's order is truth_columns')
    cols.update({k: truth[k] for k in ("q_true", "b_p_E", "b_R_E", "F_hand_object_ws", "F_hand_table_ws", "object_ws")})
    cols.update({k: v for k, v in truth.items() if k not in cols})
    return cols


class RunLog:
    def __init__(self, n: int, bodies: tuple[str, ...], capacity: int = 4096):
        self.n, self.bodies = n, tuple(bodies)
        self.spec = columns(n, self.bodies)
        # row layout: the scalars (the controller's phase, status, latched, then the truth's computed head:
        # t, the forces, object_ws), then the arrays (the controller's q, tau, ws_F, x, ref, then the truth's
        # MjData part): a twin's row is written by one tuple and one concatenate (record_plant)
        truth = truth_columns(n, self.bodies)
        sizes = {name: int(np.prod(shape)) if shape else 1 for name, shape in self.spec.items()}
        head, size = [], 0
        for name in truth:
            if size == TRUTH_SCALARS:
                break
            head.append(name)
            size += sizes[name]
        tail = [name for name in truth if name not in head]
        self.offsets, i = {}, 0
        for name in (*CONTROLLER[:3], *head, *CONTROLLER[3:], *tail):
            self.offsets[name] = (i, i + sizes[name])
            i += sizes[name]
        self.width = i
        self.scalars = 3 + TRUTH_SCALARS   # row[:scalars]: phase, status, latched, the truth's head
        self.tail = self.offsets["ref"][1]  # row[tail:]: the truth's arrays
        self._truth = np.empty(self.width - self.tail + TRUTH_SCALARS)  # a flattened Truth (record)
        self.k = 0
        self.rows = np.zeros((capacity, self.width))
        self._base = self.rows.__array_interface__["data"][0]  # the rows' address (row_address)

    def _row(self) -> np.ndarray:
        k = self.k
        if k == len(self.rows):
            self.rows = np.concatenate([self.rows, np.zeros_like(self.rows)])
            self._base = self.rows.__array_interface__["data"][0]
        self.k = k + 1
        return self.rows[k]

    def record(self, phase: int, m, tau, status: int, d, ref, truth) -> None:
        """One tick: the measurement m, the controller's output and diagnostics d, the reference and the
        plant's Truth at the same instant."""
        row, flat = self._row(), self._truth
        flatten_truth(truth, self.bodies, flat)
        row[0:3] = (phase, status, d.latched)
        row[3:self.scalars] = flat[:TRUTH_SCALARS]
        np.concatenate((m.q, tau, d.ws_F, d.x, ref), out=row[self.scalars:self.tail])
        row[self.tail:] = flat[TRUTH_SCALARS:]

    def record_plant(self, phase: int, m, tau, status: int, latched: int, ws_F, x, ref, plant) -> None:
        """record() with the plant's truth as plant.truth_parts() gives it (its computed head as floats, its
        arrays as views; hicgen.sim.plant.truth_columns order) and the diagnostics as values (latched) and live
        views (ws_F, x)."""
        row = self._row()
        head, views = plant.truth_parts()
        row[0:self.scalars] = (phase, status, latched) + head
        np.concatenate((m.q, tau, ws_F, x, ref) + views, out=row[self.scalars:])

    def row_address(self) -> int:
        """The address of a new row (C writes it: hicgen.sim.plant.TwinPlant.fused_tick)."""
        self._row()
        return self._base + (self.k - 1) * self.width * 8

    def record_plant_c(self, phase: int, m, tau, status: int, latched: int, ws_F, x, ref, plant) -> None:
        """record_plant() for a plant whose truth head is written by C straight into the row (plant.c_truth:
        hicgen.sim.plant.TwinPlant.write_truth_head); the same row."""
        address = self.row_address()
        row = self.rows[self.k - 1]
        row[0:3] = (phase, status, latched)
        views = plant.write_truth_head(address + 3 * 8)  # after phase, status, latched
        np.concatenate((m.q, tau, ws_F, x, ref) + views, out=row[self.scalars:])

    def arrays(self) -> "LogData":
        rows = self.rows[: self.k]
        cols = {}
        for name, shape in self.spec.items():
            a, b = self.offsets[name]
            col = rows[:, a] if not shape else rows[:, a:b].reshape(len(rows), *shape)
            cols[name] = col.astype(INTEGER[name]) if name in INTEGER else col
        return LogData(cols)

    def save(self, path: str | Path, phase_names: list[str], meta: dict) -> Path:
        """npz with every column, the phase names (index = the 'phase' column), per-tick phase names and
        F_contact (= F_hand_object) for viewers, and meta (JSON: phase records, results, params)."""
        path = Path(path)
        a = self.arrays()
        names = np.array(phase_names, dtype=str)
        save_npz(path, dict(**a.cols, phase_names=names,
                            phase_name=names[a.cols["phase"]] if len(names) else np.array([], str),
                            F_contact=a.cols["F_hand_object"], meta=np.array(json.dumps(meta, allow_nan=False))))
        return path

    @staticmethod
    def load(path: str | Path) -> "LogData":
        with np.load(path, allow_pickle=False) as z:
            data = LogData({k: z[k] for k in z.files if k not in ("meta", "phase_names", "phase_name", "F_contact")})
            data.phase_names = [str(s) for s in z["phase_names"]]
            data.meta = json.loads(str(z["meta"]))
        return data


def save_npz(path: str | Path, arrays: dict, level: int = 1, store_above: float = 0.8, sample_rows: int = 128,
             blocks: int = 16) -> None:
    """An .npz as np.savez_compressed writes it (a zip of .npy members, read back by np.load) with each member
    deflated (zlib level `level`) only when that pays: an array whose sampled rows (`blocks` runs of
    `sample_rows` rows spread over it) deflate to more than `store_above` of their size is stored as is. The noisy float columns (q, tau, q_true, the
    poses: ~70 % of the bytes, ~0.8 s of a 37 s log's 1 s at level 6) shrink 10-20 % deflated; the rest
    (reference, phase names, forces off contact) shrink 4-100x."""
    with zipfile.ZipFile(path, mode="w", compression=zipfile.ZIP_DEFLATED, compresslevel=level, allowZip64=True) as zf:
        for name, value in arrays.items():
            value = np.asanyarray(value)
            member = name + ".npy"
            if _deflate_pays(value, store_above, sample_rows, blocks):
                fid = zf.open(member, "w", force_zip64=True)
            else:
                info = zipfile.ZipInfo(member, date_time=time.localtime(time.time())[:6])
                info.compress_type = zipfile.ZIP_STORED
                fid = zf.open(info, "w", force_zip64=True)
            with fid:
                np.lib.format.write_array(fid, value, allow_pickle=False)


def _deflate_pays(a: np.ndarray, store_above: float, sample_rows: int, blocks: int) -> bool:
    if a.dtype.kind != "f" or a.ndim == 0 or len(a) < blocks * sample_rows:
        return True
    starts = np.linspace(0, len(a) - sample_rows, blocks).astype(int)
    sample = np.concatenate([a[i:i + sample_rows] for i in starts]).tobytes()
    return len(zlib.compress(sample, 1)) <= store_above * len(sample)


class LogData:
    """Columns by name (attribute or item access) plus the reference views x_des, xd_des, xdd_des,
    F_des, s_des."""

    def __init__(self, cols: dict[str, np.ndarray]):
        self.cols = cols
        self.phase_names: list[str] = []
        self.meta: dict = {}

    def __getattr__(self, name):
        cols = self.__dict__.get("cols", {})
        if name in cols:
            return cols[name]
        views = {"x_des": X, "xd_des": XD, "xdd_des": XDD, "F_des": F, "s_des": S}
        if name in views and "ref" in cols:
            return cols["ref"][:, views[name]]
        raise AttributeError(name)

    def __getitem__(self, name):
        return getattr(self, name)

    def __len__(self):
        return len(self.cols["t"])

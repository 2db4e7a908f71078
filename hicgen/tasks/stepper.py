"""One controller runtime stepped without per-tick Python marshalling: the C step and diagnostics
functions called on preallocated buffers whose pointers are taken once (issue 11: ~2 us per call
instead of ~30 us through Runtime.step_hic + Runtime.diagnostics). Falls back to the public Runtime
API when the runtime does not expose its C handle; tests/test_tasks_runner.py checks both agree."""

from __future__ import annotations

import ctypes as ct

import numpy as np

from hicgen.tasks.blocks import F, S, X, XD, XDD


class Diagnostics:
    """Named views into the flat diagnostics buffer (refreshed in place by Stepper.read)."""

    def __init__(self, buf: np.ndarray, layout: dict[str, slice]):
        self.buf, self.layout = buf, layout
        for name, sl in layout.items():
            if sl.stop - sl.start > 1:
                setattr(self, name, buf[sl])
        self._latched = layout["latched"].start
        self._status = layout["status"].start

    @property
    def latched(self) -> int:
        return int(self.buf[self._latched])

    @property
    def status(self) -> int:
        return int(self.buf[self._status])

    def __getitem__(self, name):
        sl = self.layout[name]
        return self.buf[sl] if sl.stop - sl.start > 1 else float(self.buf[sl.start])


class Stepper:
    def __init__(self, rt):
        self.rt, self.n = rt, rt.n
        probe = rt.diagnostics()
        layout, i = {}, 0
        for name, v in probe.items():  # the wrapper's dict follows the C layout
            size = int(np.size(v))
            layout[name] = slice(i, i + size)
            i += size
        self.buf = np.zeros(i)
        self.diag = Diagnostics(self.buf, layout)
        self._q, self._w, self._ref, self._tau = np.zeros(self.n), np.zeros(6), np.zeros(24), np.zeros(self.n)
        self.ref = self._ref  # callers may write the reference here and pass it back (no copy)
        c, handle = getattr(rt, "_c", None), getattr(rt, "_buf", None)
        self.fast = c is not None and handle is not None
        if self.fast:
            ptr = lambda a: a.ctypes.data_as(ct.POINTER(ct.c_double))  # noqa: E731
            q, w, ref, tau, out = map(ptr, (self._q, self._w, self._ref, self._tau, self.buf))
            f_hic, f_app, f_diag = c["step_hic"], c["step_approach"], c["diagnostics"]
            self._hic = lambda: f_hic(handle, q, w, ref, tau)
            self._app = lambda: f_app(handle, q, tau)
            self._diag = lambda: f_diag(handle, out)

    def hic(self, q, w_meas, ref) -> tuple[np.ndarray, int]:
        """One HIC step with the 24 reference values (blocks.X, XD, XDD, F, S)."""
        if not self.fast:
            return self.rt.step_hic(q, w_meas, ref[X], ref[XD], ref[XDD], ref[F], ref[S])
        self._q[:], self._w[:] = q, w_meas
        if ref is not self._ref:
            self._ref[:] = ref
        st = self._hic()
        return self._tau.copy(), int(st)

    def approach(self, q) -> tuple[np.ndarray, int]:
        if not self.fast:
            return self.rt.step_approach(q)
        self._q[:] = q
        st = self._app()
        return self._tau.copy(), int(st)

    def read(self) -> Diagnostics:
        """Refresh the diagnostics views from the runtime."""
        if self.fast:
            self._diag()
        else:
            for name, v in self.rt.diagnostics().items():
                self.buf[self.diag.layout[name]] = v
        return self.diag

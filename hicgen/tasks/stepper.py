"""One controller runtime stepped without per-tick Python marshalling, through the runtime's own
fast path (hicgen.controller.FastStep: buffers bound once, ~2 us per call instead of ~30 us through
Runtime.step_hic + Runtime.diagnostics); tests/test_tasks_runner.py checks both agree."""

from __future__ import annotations

import numpy as np


class Stepper:
    def __init__(self, rt):
        self.rt, self.n = rt, rt.n
        self.fast = rt.fast()
        self.diag = self.fast.diag     # views: ws_F, x, qd, latched, ... (updated by read)
        self.ref = self.fast.ref       # callers may write the 24 reference values here (no copy)

    def hic(self, q, w_meas, ref) -> tuple[np.ndarray, int]:
        """One HIC step with the 24 reference values (blocks.X, XD, XDD, F, S)."""
        f = self.fast
        f.q[:], f.w[:] = q, w_meas
        if ref is not f.ref:
            f.ref[:] = ref
        st = f.hic()
        return f.tau.copy(), st

    def approach(self, q, w_meas=None) -> tuple[np.ndarray, int]:
        f = self.fast
        f.q[:] = q
        if w_meas is not None:
            f.w[:] = w_meas
        st = f.approach(w_meas is not None)
        return f.tau.copy(), st

    def read(self):
        """Refresh the diagnostics views from the runtime."""
        self.fast.read()
        return self.diag

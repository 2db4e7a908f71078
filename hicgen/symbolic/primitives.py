"""The exported primitives (hicgen/exporter), loaded and called on symbols."""

from __future__ import annotations

from pathlib import Path

import casadi as ca

CHAIN_PREFIX = "chain_"  # hicgen.exporter.chain.PREFIX (not imported: symbolic/ does not depend on the exporter)
SOURCES = ("chain", "pinocchio")


class Primitives:
    """M(q), C(q,v)v, g(q) and, per configured frame, pose, Jacobian (LWA) and drift Jdot v.

    source "chain" (the default when exported): the chain recursions (hicgen/exporter/chain.py), one
    shared forward pass, fewer SX operations; "pinocchio": Pinocchio's algorithms on SX
    (export.cpp). Both equal numeric Pinocchio (tests/test_primitives.py, test_exporter_chain.py).
    Minv is Pinocchio's in both."""

    def __init__(self, directory: Path, source: str | None = None):
        self.directory = Path(directory)
        if source is None:
            source = "chain" if (self.directory / f"{CHAIN_PREFIX}M.casadi").is_file() else "pinocchio"
        if source not in SOURCES:
            raise ValueError(f"primitives source {source!r}: expected one of {SOURCES}")
        self.source = source
        self._prefix = CHAIN_PREFIX if source == "chain" else ""
        self._f: dict[str, ca.Function] = {}
        self.nv = self._load("M").size1_out(0)

    def _load(self, name: str, prefixed: bool = True) -> ca.Function:
        file = (self._prefix if prefixed else "") + name
        if file not in self._f:
            path = self.directory / f"{file}.casadi"
            if not path.is_file():
                raise FileNotFoundError(f"{path}: primitive not exported (run `make generate`)")
            self._f[file] = ca.Function.load(str(path))
        return self._f[file]

    def M(self, q):
        return self._load("M")(q)

    def Minv(self, q):
        return self._load("Minv", prefixed=False)(q)

    def C_qdot(self, q, v):
        return self._load("C_qdot")(q, v)

    def M_arm(self, q):
        """Inertia of the arm up to the sensor frame S (the payload past S is environment)."""
        return self._load("M_arm")(q)

    def C_qdot_arm(self, q, v):
        return self._load("C_qdot_arm")(q, v)

    def g(self, q):
        return self._load("g")(q)

    def pose(self, frame: str, q):
        """(b_p_F (3), b_R_F (3x3))."""
        return self._load(f"pose_{frame}")(q)

    def J(self, frame: str, q):
        """b_J_F (6 x nv), rows [v; w], LOCAL_WORLD_ALIGNED."""
        return self._load(f"J_{frame}")(q)

    def Jdot_qdot(self, frame: str, q, v):
        """Classical acceleration of F at qddot = 0, LOCAL_WORLD_ALIGNED."""
        return self._load(f"Jdot_qdot_{frame}")(q, v)

    def instruction_counts(self) -> dict[str, int]:
        return {name: f.n_instructions() for name, f in sorted(self._f.items())}

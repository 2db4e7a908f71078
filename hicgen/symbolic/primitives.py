"""The exported Pinocchio<casadi::SX> primitives, loaded and called on symbols."""

from __future__ import annotations

from pathlib import Path

import casadi as ca


class Primitives:
    """M(q), C(q,v)v, g(q) and, per configured frame, pose, Jacobian (LWA) and drift Jdot v."""

    def __init__(self, directory: Path):
        self.directory = Path(directory)
        self._f: dict[str, ca.Function] = {}
        self.nv = self._load("M").size1_out(0)

    def _load(self, name: str) -> ca.Function:
        if name not in self._f:
            path = self.directory / f"{name}.casadi"
            if not path.is_file():
                raise FileNotFoundError(f"{path}: primitive not exported (run `make primitives`)")
            self._f[name] = ca.Function.load(str(path))
        return self._f[name]

    def M(self, q):
        return self._load("M")(q)

    def Minv(self, q):
        return self._load("Minv")(q)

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

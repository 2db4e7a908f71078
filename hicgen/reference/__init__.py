"""Independent numeric reference of the control law (docs/law.md): numeric Pinocchio + numpy only.

Never imports hicgen.symbolic, hicgen.codegen or casadi: it is the check the generated code is compared to.
"""

from hicgen.reference.euler import R_zyx, T, T_dot, T_inv, wrap, zyx_from_R
from hicgen.reference.ft_sensor import H_of_g, ft_estimate
from hicgen.reference.law import ReferenceLaw
from hicgen.reference.ldlt import ldlt_raised, ldlt_unpivoted

__all__ = [
    "ReferenceLaw",
    "ft_estimate",
    "H_of_g",
    "ldlt_raised",
    "ldlt_unpivoted",
    "R_zyx",
    "T",
    "T_inv",
    "T_dot",
    "wrap",
    "zyx_from_R",
]

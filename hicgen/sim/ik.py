"""Compatibility shim: the IK moved to hicgen.tasks.ik (twin.measure_contact_stiffness and
bench/closed_loop.py still import it from here; remove once they import hicgen.tasks.ik)."""

from hicgen.tasks.ik import NoIKSolution, solve_ik  # noqa: F401

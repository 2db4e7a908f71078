"""Symbolic derivation of the controller (casadi SX) from the exported Pinocchio primitives."""

"""hicgen: URDF -> generated, verified C controller for hybrid impedance control, proven in MuJoCo."""

from hicgen.controller import load_controller

__all__ = ["load_controller"]

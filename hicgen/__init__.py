"""hicgen: URDF -> generated, verified C controller for hybrid impedance control, proven in MuJoCo."""

__version__ = "0.2.0"
__all__ = ["load_controller", "__version__"]


def __getattr__(name):
    if name == "load_controller":  # lazy: `import hicgen.config` must not load ctypes and the codegen
        from hicgen.controller import load_controller

        return load_controller
    raise AttributeError(f"module 'hicgen' has no attribute {name!r}")

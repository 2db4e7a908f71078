"""The dependency rules of docs/architecture.md, checked on the import statements of every module
(and, for the leaf modules, at run time): data flows one way, and the test oracle stays out of the
product."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "hicgen"


def imports_of(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def modules(sub: str) -> list[Path]:
    base = PKG / sub
    return sorted(base.rglob("*.py")) if base.is_dir() else [base.with_suffix(".py")]


RULES = [
    # (modules, forbidden import prefixes, why)
    ("reference", ("casadi", "hicgen.symbolic", "hicgen.codegen"), "the oracle must be independent"),
    ("controller", ("hicgen.symbolic", "hicgen.sim", "hicgen.tasks"), "loading a controller needs no graph"),
    ("codegen", ("hicgen.sim", "hicgen.tasks", "hicgen.reference"), "codegen sits below the simulation"),
    ("scene", ("hicgen.sim", "hicgen.tasks", "hicgen.codegen", "hicgen.symbolic"), "the scene writer is below both"),
    ("symbolic", ("hicgen.sim", "hicgen.tasks", "hicgen.codegen", "hicgen.reference", "hicgen.controller"), "one way"),
    ("exporter", ("hicgen.sim", "hicgen.tasks", "hicgen.symbolic", "hicgen.reference"), "one way"),
    ("runtime_spec", ("hicgen",), "a leaf: pure data"),
    ("urdf_import", ("hicgen",), "a leaf"),
    ("tasks/params", ("hicgen",), "a leaf (the config reads [task] with it)"),
    ("config", ("hicgen.robot", "hicgen.sim", "hicgen.codegen", "hicgen.symbolic", "hicgen.controller"),
     "config imports only the leaf modules"),
]


@pytest.mark.parametrize("sub, forbidden, why", RULES, ids=[r[0] for r in RULES])
def test_dependency_rule(sub, forbidden, why):
    found = []
    for path in modules(sub):
        bad = [m for m in imports_of(path) if m.startswith(forbidden) and not m.startswith("hicgen.runtime_spec")
               and not (sub == "config" and m in ("hicgen.runtime_spec", "hicgen.urdf_import"))]
        if sub == "config":
            bad = [m for m in bad if m not in ("hicgen", "hicgen.runtime_spec", "hicgen.urdf_import", "hicgen.tasks",
                                               "hicgen.tasks.params")]
        found += [(path.name, m) for m in bad]
    assert not found, f"{why}: {found}"


def test_no_production_module_imports_the_reference():
    """hicgen.reference is the test oracle: only tests, bench and the inspection report use it."""
    allowed = {PKG / "inspect.py"} | set(modules("reference"))
    found = [(str(p.relative_to(ROOT)), m) for p in PKG.rglob("*.py") if p not in allowed
             for m in imports_of(p) if m.startswith("hicgen.reference")]
    assert not found, found


def test_the_scene_writer_is_imported_by_codegen_from_hicgen_scene():
    assert "hicgen.scene" in imports_of(PKG / "codegen/generate.py")


def test_leaf_modules_load_nothing_of_hicgen_at_run_time():
    code = ("import sys; import hicgen.runtime_spec, hicgen.urdf_import; "
            "bad = sorted(m for m in sys.modules if m.startswith('hicgen.') and m not in "
            "('hicgen.runtime_spec', 'hicgen.urdf_import')); print(bad); sys.exit(1 if bad else 0)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stdout + res.stderr


def test_a_rule_violation_would_be_seen(tmp_path):
    """The checker itself: a module that imports the oracle is reported."""
    bad = tmp_path / "bad.py"
    bad.write_text("from hicgen.reference import ReferenceLaw\nimport casadi as ca\n")
    assert {"hicgen.reference", "casadi"} <= imports_of(bad)

"""The runtime spec is the one source of the interface: the generated C, the manifest, the ctypes
wrapper and the config check all agree with it, element by element, for every shipped robot."""

import ctypes as ct
import re

import numpy as np
import pytest

from hicgen import runtime_spec
from hicgen.codegen.generate import param_spec
from hicgen.config import ConfigError, check_bounds


def c_bounds(ctrl):
    """(lower, upper) per parameter as the generated library reports them (<P>_param_info)."""
    lib, P = ctrl.lib, ctrl.prefix
    count, info = getattr(lib, f"{P}_param_count"), getattr(lib, f"{P}_param_info")
    info.restype = ct.c_char_p
    out = {}
    for i in range(count()):
        off, size = ct.c_size_t(), ct.c_int()
        lo, hi = ct.POINTER(ct.c_double)(), ct.POINTER(ct.c_double)()
        name = info(i, ct.byref(off), ct.byref(size), ct.byref(lo), ct.byref(hi)).decode()
        out[name] = (off.value, [lo[k] for k in range(size.value)], [hi[k] for k in range(size.value)])
    return out


def test_params_in_c_manifest_and_spec_agree(shipped):
    robot, ctrl = shipped
    spec = {p["name"]: p for p in param_spec(robot)}
    manifest = {p["name"]: p for p in ctrl.manifest["params"]}
    c = c_bounds(ctrl)
    assert list(spec) == list(manifest) == list(c) == [p.name for p in runtime_spec.params_for(robot.cfg.null_space.task)]
    for name, (off, lo, hi) in c.items():
        assert lo == spec[name]["lower"] == manifest[name]["lower"], name
        assert hi == spec[name]["upper"] == manifest[name]["upper"], name
        assert off * 8 == getattr(ctrl._structs[0], name).offset, name  # the ctypes struct is the C struct


def test_status_bits_and_layouts_agree(shipped):
    _, ctrl = shipped
    m = ctrl.manifest
    assert [(b["name"], b["bit"], b["reaction"]) for b in m["status_bits"]] == \
        [(b.name, b.bit, b.reaction) for b in runtime_spec.STATUS_BITS]
    name = getattr(ctrl.lib, f"{ctrl.prefix}_status_name")
    name.restype = ct.c_char_p
    for b in runtime_spec.STATUS_BITS:
        assert name(b.bit).decode() == b.name
    header = (ctrl.gen_dir / f"{ctrl.prefix}.h").read_text()
    for b in runtime_spec.STATUS_BITS:
        assert re.search(rf"#define HICGEN_{b.name}\s+\(1u << +{b.bit}\)", header), b.name
    assert [f["name"] for f in m["diagnostics"]] == [f.name for f in runtime_spec.DIAGNOSTICS]
    assert [f["name"] for f in m["hic_ref"]] == [f.name for f in runtime_spec.HIC_REF]


def test_config_and_c_reject_the_same_values(shipped):
    """Random values around every bound: the config check (Python) and <P>_bad_param (C) agree."""
    robot, ctrl = shipped
    rng = np.random.default_rng(0)
    rt = ctrl.runtime()
    specs = {p.name: p for p in runtime_spec.params_for(robot.cfg.null_space.task)}
    disagreements = []
    for p in ctrl.manifest["params"]:
        for _ in range(6):
            i = int(rng.integers(p["size"]))
            edge = p["lower"][i] if rng.random() < 0.5 else p["upper"][i]
            value = np.array(p["default"])
            value[i] = edge + rng.choice([-1, 0, 1]) * max(1e-9, abs(edge)) * 10 ** rng.uniform(-12, 0)
            try:
                check_bounds(specs[p["name"]], value, lambda msg: ConfigError(msg), robot.model_bound)
                py_ok = True
            except ConfigError:
                py_ok = False
            try:
                rt.set_params(**{p["name"]: value})
                c_ok = True
            except ValueError:
                c_ok = False
            rt.set_params(**{p["name"]: np.array(p["default"])}) if not c_ok else None
            if py_ok != c_ok and not _constraint(p["name"]):
                disagreements.append((p["name"], i, value[i], py_ok, c_ok))
            rt.set_params(**{p["name"]: np.array(p["default"])})
    assert not disagreements, disagreements


def _constraint(name):
    return any(c.param == name or f"p->{name}" in c.c_expr for c in runtime_spec.CONSTRAINTS)


def test_a_bound_defined_only_in_the_spec_reaches_the_c(shipped, monkeypatch):
    """Tighten one bound in the spec: param_spec (what generate renders) follows; nothing else holds a copy."""
    robot, _ = shipped
    p = next(p for p in runtime_spec.PARAMS if p.name == "s_rate")
    tightened = [q if q is not p else runtime_spec.Param(p.name, p.size, p.unit, 0.5, 3.0, p.doc) for q in runtime_spec.PARAMS]
    monkeypatch.setattr(runtime_spec, "PARAMS", tuple(tightened))
    s_rate = next(q for q in param_spec(robot) if q["name"] == "s_rate")
    assert (s_rate["lower"], s_rate["upper"]) == ([0.5], [3.0])


@pytest.mark.parametrize("field", ["K", "tau_max"])
def test_model_bounds_are_resolved_per_robot(shipped, field):
    robot, ctrl = shipped
    spec = {p["name"]: p for p in ctrl.manifest["params"]}
    if field == "tau_max":
        assert spec["tau_max"]["upper"] == list(robot.torque_limits)
    else:
        assert spec["K"]["upper"] == [1e5] * 6


def test_docs_runtime_lists_every_status_bit_with_its_reaction():
    from conftest import ROOT

    text = (ROOT / "docs/runtime.md").read_text()
    rows = dict((int(b), (n, k)) for b, n, k in re.findall(r"^\| (\d+) \| (\w+) \| ([^|]+) \|$", text, re.M))
    assert set(rows) == {b.bit for b in runtime_spec.STATUS_BITS}
    for b in runtime_spec.STATUS_BITS:
        name, kind = rows[b.bit]
        assert name == b.name and (b.reaction is None or f"({b.reaction})" in kind), (b, rows[b.bit])

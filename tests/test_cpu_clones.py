"""The law's CPU clones (hicgen/codegen/cfix.py clone_for_cpus): the library picks an AVX2 body on CPUs
that have it, and that body gives bit-identical results to the generic one, for every function of every
shipped robot; the library holds no FMA instruction."""

import platform
import re
import shutil
import subprocess

import numpy as np
import pytest

from conftest import cpu_has_avx2
from hicgen.controller import Controller

GENERIC = ("-O2", "-DHICGEN_NO_CPU_CLONES")


def _ifuncs(lib: str) -> list[str]:
    out = subprocess.run(["nm", lib], capture_output=True, text=True, check=True).stdout
    return [line.split()[-1] for line in out.splitlines() if line.split()[1:2] == ["i"]]


def _random_inputs(spec, rng, k):
    """Every input random; a few states with huge, tiny and zero values (the slow paths of libm)."""
    scale = [1.0, 1e-3, 1e3, 1e-300, 0.0][k % 5] if k >= 40 else 1.0
    return {i["name"]: rng.normal(0.0, 1.0, i["rows"] * i["cols"]) * scale + (1e-6 if "pivot" in i["name"] else 0.0)
            for i in spec["inputs"]}


@pytest.mark.skipif(platform.machine() != "x86_64", reason="the CPU clones are x86-64 only (one generic body elsewhere)")
def test_the_v3_clone_is_picked_and_equals_the_generic_body_bit_for_bit(shipped):
    robot, ctrl = shipped
    lib = ctrl.provenance["library"]
    names = _ifuncs(lib)
    assert len(names) == len(ctrl.manifest["functions"]), names   # one dispatched body per law function
    generic = Controller(ctrl.gen_dir, opt=GENERIC)
    assert _ifuncs(generic.provenance["library"]) == []
    rng = np.random.default_rng(5)
    compared = 0
    for name, spec in ctrl.manifest["functions"].items():
        for k in range(60):
            kw = _random_inputs(spec, rng, k)
            a, b = ctrl.law.call(name, **kw), generic.law.call(name, **kw)
            for o in a:
                assert np.array_equal(np.asarray(a[o]), np.asarray(b[o]), equal_nan=True), (name, o, k)
            compared += 1
    print(f"\n{ctrl.manifest['robot']}: {compared} calls bit-identical; the CPU "
          f"{'runs the AVX2 clone' if cpu_has_avx2() else 'has no AVX2: both ran the generic body'}")
    assert compared == 60 * len(ctrl.manifest["functions"])


FMA = re.compile(r"\bv?f(n?)m(add|sub|addsub|subadd)\d{3}[ps][sd]\b")


@pytest.mark.skipif(platform.machine() != "x86_64" or shutil.which("objdump") is None,
                    reason="x86-64 mnemonics, read with binutils' objdump")
def test_the_library_holds_no_fma_instruction(shipped, tmp_path):
    """The C is the graph's operations with no a*b+c fused (-ffp-contract=off); gcc 12's SLP vectorizer fuses
    add/sub pairs anyway (vfmsubadd) where the target has FMA, so the dispatched body is AVX2 without FMA.
    Every instruction of the default build is read: none is an FMA. The check sees one: the same sources
    built with -march=x86-64-v3 hold some (Panda's approach_tau)."""
    robot, ctrl = shipped
    lib = ctrl.provenance["library"]
    text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", lib], capture_output=True, text=True,
                          check=True).stdout
    assert "vmulsd" in text or "mulsd" in text  # the disassembly is there
    fused = [line for line in text.splitlines() if FMA.search(line)]
    assert fused == [], fused[:5]
    if ctrl.manifest["robot"] == "panda":  # the adversarial case: what the check would see
        from hicgen.codegen.build import build_library

        so = build_library(ctrl.gen_dir, f"hicgen_{ctrl.manifest['prefix']}", opt=("-O2", "-march=x86-64-v3"),
                           build=tmp_path, log=lambda m: None)
        v3 = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(so)], capture_output=True, text=True,
                            check=True).stdout
        assert any(FMA.search(line) for line in v3.splitlines())

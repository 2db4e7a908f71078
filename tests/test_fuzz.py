"""The runtime's claims under adversarial inputs (fuzz/fuzz_runtime.c, AddressSanitizer + UBSan), briefly
for every shipped robot; `make fuzz` runs it at length (and valgrind, and libFuzzer where clang exists).
The harness is shown to fail on a runtime that breaks a claim."""

import shutil
import subprocess
import sys

import pytest

from conftest import ROOT, SHIPPED

sys.path.insert(0, str(ROOT / "fuzz"))
import run as fuzz  # noqa: E402


@pytest.mark.parametrize("robot", SHIPPED)
def test_runtime_claims_hold_under_fuzzing(robot, tmp_path):
    exe = fuzz.build(robot, "san", tmp_path)
    r = fuzz.run(exe, 40_000, seed=3)
    assert r["returncode"] == 0, r["stderr"]
    assert "0 claim violations" in r["stdout"]
    import re

    counts = dict(re.findall(r"(C\d) (\d+)", r["stdout"].splitlines()[0]))
    assert len(counts) == 7
    assert all(int(v) > 100 for v in counts.values()), counts  # every claim was exercised


MUTATIONS = {
    "braking rate-limited": ("return finish(s, tau, st, 1);", "return finish(s, tau, st, 0);", "C3"),
    "no saturation": ("if (fabs(t) > s->p.tau_max[i]) {", "if (0) {", "C1"),
    "set_params accepts anything": ("if ({P}_bad_param(p, 0) != 0) return HICGEN_BAD_PARAMS;", "", "C5"),
}


@pytest.mark.parametrize("name", MUTATIONS)
def test_the_harness_catches_a_broken_runtime(name, tmp_path):
    old, new, claim = MUTATIONS[name]
    gen = tmp_path / "lwr4plus"
    shutil.copytree(ROOT / "generated/lwr4plus", gen)
    src = gen / "lwr4plus.c"
    text = src.read_text()
    old = old.replace("{P}", "lwr4plus")
    assert old in text, old
    src.write_text(text.replace(old, new))
    exe = fuzz.build("lwr4plus", "plain", tmp_path / "bin", gen_root=tmp_path)
    proc = subprocess.run([str(exe), "100000", "1"], capture_output=True, text=True)
    assert proc.returncode == 1 and f"VIOLATION {claim}" in proc.stderr, proc.stderr[:500]

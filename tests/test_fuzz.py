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


def test_the_libfuzzer_build_compiles_and_runs(tmp_path):
    """`make fuzz` builds a libFuzzer variant with clang (-Werror): it once did not compile (a variable
    only its standalone driver uses) and `make fuzz` died after the sanitizer runs. Where clang is
    missing `make fuzz` says it skips the variant, so this test needs clang to mean anything."""
    if not shutil.which("clang"):
        pytest.skip("clang not installed: make fuzz skips the libFuzzer variant too")
    exe = fuzz.build(SHIPPED[0], "libfuzzer", tmp_path)
    proc = subprocess.run([str(exe), "-runs=3000", "-max_len=4096", "-seed=1"], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Done 3000 runs" in proc.stderr, proc.stderr[-2000:]

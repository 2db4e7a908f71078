"""`hicgen inspect`: every block of the derivation is listed and agrees with the numeric reference."""

import re

from hicgen.inspect import EQUATIONS, block_table, report


def test_every_block_has_counts_and_an_equation(robot, primitives_dir):
    rows = block_table(robot, primitives_dir)
    assert {r["block"] for r in rows} == set(EQUATIONS)
    for r in rows:
        assert 0 < r["n_after"] <= r["n_before"] and r["inputs"]


def test_report_checks_each_block_against_the_reference_over_many_states(robot, primitives_dir, tmp_path):
    text = report(robot, primitives_dir, tmp_path / "derivation.md", n_states=10)
    assert (tmp_path / "derivation.md").read_text() == text
    errors = [float(e) for e in re.findall(r"max relative error ([0-9.e+-]+)", text)]
    assert len(errors) == len(EQUATIONS) and max(errors) < 1e-9
    others = re.findall(r"\| `(\w+)` \| \d+ \| ([0-9.e+-]+) \|", text)
    assert {k for k, _ in others} == {"approach_tau", "ft_wrench", "ft_gravity", "forward_kinematics"}
    assert max(float(e) for _, e in others) < 1e-10

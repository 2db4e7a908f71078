"""Compile cost of the Pinocchio<casadi::SX> exporter, variant by variant (wall time, CPU time, peak RSS).

    .venv/bin/python bench/exporter_build.py [--out out/bench/exporter_build.json] [--only NAME ...]

The default build is build.mk's own rule (`make -f hicgen/exporter/build.mk` into a temporary folder).
Every other variant is compiled from a copy of hicgen/exporter/ with build.mk's flags (EXPORTER_OPT
overridden) by a small makefile (-jN for the four-unit variants), under `/usr/bin/time -v`: wall
clock, user + system CPU of make and its children, and the peak RSS of the largest compiler process.
Variants, one at a time (never two heavy compiles at once):

- `before`: the exporter of 4ba75ee (one translation unit, Pinocchio's default joint collection, -O1).
- `default joints`: today's sources with Pinocchio's 25-joint default collection (what the chain
  collection replaces), one TU (all four .cpp #included in one file) or four.
- `chain joints`: today's sources (8 revolute/prismatic joint types), one TU or four TUs (-j1 or -j2),
  -O0 or -O1, with or without a precompiled exporter.hpp.

Each built binary is run on the LWR4+ and its primitives compared with those of the default build
(numerically, on random inputs). The machine is shared: the load average before each build is
recorded; CPU time is the figure that load changes least.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "hicgen" / "exporter"
PY = sys.executable
BEFORE_REV = "4ba75ee"
TUS = ["export.cpp", "export_inertia.cpp", "export_bias.cpp", "export_frames.cpp"]

# name: (sources: "before" | "unity" | "tus" | "make", joint collection, opt, jobs, pch)
VARIANTS = {
    "before (1 TU, default joints, -O1)": ("before", "default", "-O1", 1, False),
    "1 TU, default joints, -O0": ("unity", "default", "-O0", 1, False),
    "4 TUs -j2, default joints, -O0": ("tus", "default", "-O0", 2, False),
    "1 TU, chain joints, -O1": ("unity", "chain", "-O1", 1, False),
    "1 TU, chain joints, -O0 (default build: build.mk)": ("make", "chain", "-O0", 1, False),
    "4 TUs -j1, chain joints, -O0": ("tus", "chain", "-O0", 1, False),
    "4 TUs -j2, chain joints, -O1": ("tus", "chain", "-O1", 2, False),
    "4 TUs -j2, chain joints, -O0": ("tus", "chain", "-O0", 2, False),
    "4 TUs -j2, chain joints, -O0, precompiled header": ("tus", "chain", "-O0", 2, True),
}
DEFAULT = "1 TU, chain joints, -O0 (default build: build.mk)"


def log(msg):
    print(f"[exporter-build] {msg}", flush=True)


def prepare(tmp: Path, sources: str, joints: str) -> list[Path]:
    """A copy of hicgen/exporter/ in tmp/src for the variant; returns the translation units."""
    src = tmp / "src"
    shutil.copytree(SRC, src, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
    if joints == "default":
        hpp = src / "exporter.hpp"
        text = hpp.read_text()
        new = re.sub(r"pinocchio::(ModelTpl|DataTpl)<SX, 0, ChainJointCollectionTpl>",
                     r"pinocchio::\1<SX, 0, pinocchio::JointCollectionDefaultTpl>", text)
        new = new.replace("pinocchio::ModelTpl<double, 0, ChainJointCollectionTpl>",
                          "pinocchio::ModelTpl<double, 0, pinocchio::JointCollectionDefaultTpl>")
        assert new != text, "exporter.hpp: the model typedefs moved; update bench/exporter_build.py"
        hpp.write_text(new)
    if sources == "before":
        before = subprocess.run(["git", "show", f"{BEFORE_REV}:hicgen/exporter/export.cpp"], cwd=ROOT, check=True,
                                capture_output=True, text=True).stdout
        (src / "export_before.cpp").write_text(before)
        return [src / "export_before.cpp"]
    if sources == "unity":
        (src / "unity.cpp").write_text("".join(f'#include "{tu}"\n' for tu in TUS))
        return [src / "unity.cpp"]
    return [src / tu for tu in TUS]


def flags(opt: str) -> tuple[list[str], list[str]]:
    """EXPORTER_CXXFLAGS / EXPORTER_LDFLAGS of build.mk with EXPORTER_OPT = opt."""
    mk = (f"PY := {PY}\nEXPORTER_OPT := {opt}\ninclude hicgen/exporter/build.mk\n"
          "print: ; @echo $(EXPORTER_CXXFLAGS) ; echo $(EXPORTER_LDFLAGS)\n")
    out = subprocess.run(["make", "-s", "--no-print-directory", "-f", "-", "print"], input=mk, text=True, check=True,
                         capture_output=True, cwd=ROOT).stdout.splitlines()
    return out[0].split(), out[1].split()


def variant_makefile(tmp: Path, tus: list[Path], opt: str) -> Path:
    """A makefile compiling each unit to an object (in parallel under -jN), then linking."""
    cxx, ld = flags(opt)
    objs = [tmp / "obj" / (tu.stem + ".o") for tu in tus]
    lines = [f"CXXFLAGS := {' '.join(cxx)}", f"LDFLAGS := {' '.join(ld)}",
             f"{tmp / 'hicgen-export'}: {' '.join(map(str, objs))}", "\t$(CXX) -o $@ $^ $(LDFLAGS)"]
    for tu, obj in zip(tus, objs):
        lines += [f"{obj}: {tu}", f"\t@mkdir -p {obj.parent}", "\t$(CXX) $(CXXFLAGS) -c -o $@ $<"]
    mk = tmp / "variant.mk"
    mk.write_text("\n".join(lines) + "\n")
    return mk


def timed_v(cmd: list[str], cwd: Path) -> dict:
    """/usr/bin/time -v of cmd: wall s, user + sys CPU s, peak RSS (MB) of the largest process."""
    proc = subprocess.run(["/usr/bin/time", "-v", *cmd], cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:3])}...: exit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}")
    t = proc.stderr

    def field(name):
        return re.search(rf"{re.escape(name)}: (.+)", t).group(1).strip()

    h, m, s = ([0.0] + [float(x) for x in field("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":")])[-3:]
    return dict(wall_s=h * 3600 + m * 60 + s, cpu_s=float(field("User time (seconds)")) + float(field("System time (seconds)")),
                peak_rss_mb=int(field("Maximum resident set size (kbytes)")) / 1024, log=proc.stdout.strip().splitlines())


def build(name: str, spec) -> dict:
    sources, joints, opt, jobs, pch = spec
    wait_for_compilers()
    load = os.getloadavg()[0]
    tmp = Path(tempfile.mkdtemp(prefix="hicgen-exporter-build-"))
    try:
        exe = tmp / "hicgen-export"
        pch_t = None
        if sources == "make":  # build.mk's own rule, as `make exporter` runs it
            t = timed_v(["make", "--no-print-directory", "-f", "hicgen/exporter/build.mk", f"PY={PY}", f"EXPORTER={exe}",
                         f"EXPORTER_OPT={opt}", str(exe)], ROOT)
        else:
            tus = prepare(tmp, sources, joints)
            if pch:  # the header compiled once with the units' exact flags; gcc picks exporter.hpp.gch up
                pch_t = timed_v(["g++", *flags(opt)[0], "-x", "c++-header", str(tmp / "src" / "exporter.hpp"), "-o",
                                 str(tmp / "src" / "exporter.hpp.gch")], ROOT)
            t = timed_v(["make", "--no-print-directory", f"-j{jobs}", "-f", str(variant_makefile(tmp, tus, opt))], ROOT)
        if pch_t:
            t = dict(wall_s=t["wall_s"] + pch_t["wall_s"], cpu_s=t["cpu_s"] + pch_t["cpu_s"],
                     peak_rss_mb=max(t["peak_rss_mb"], pch_t["peak_rss_mb"]), log=t["log"], pch_wall_s=pch_t["wall_s"])
        t.update(loadavg_1min_before=load, sources=sources, joints=joints, opt=opt, jobs=jobs, pch=pch)
        out = tmp / "prims"
        out.mkdir()
        t0 = time.perf_counter()
        subprocess.run([str(exe), str(ROOT / "hicgen/robots/lwr4plus/lwr4plus.urdf"), str(out), "ft_sensor_tool",
                        "contact_point", "lwr_link_4", "lwr_link_5"], check=True)
        t["export_run_s"] = time.perf_counter() - t0
        t["_outputs"] = {p.stem: p.read_bytes() for p in out.glob("*.casadi")}
        return t
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def wait_for_compilers(poll_s: float = 10.0) -> None:
    """Never two heavy C++ compiles at once on this shared machine: wait while a cc1plus runs."""
    while subprocess.run(["pgrep", "-x", "cc1plus"], capture_output=True).returncode == 0:
        log("a C++ compile is running on this machine; waiting")
        time.sleep(poll_s)


def compare(outputs: dict, reference: dict) -> dict:
    """Max abs difference of every primitive against the reference build's, on random inputs."""
    import casadi as ca
    import numpy as np

    rng = np.random.default_rng(0)
    worst, names = 0.0, sorted(set(outputs) | set(reference))
    with tempfile.TemporaryDirectory() as d:
        for nm in names:
            if nm not in outputs or nm not in reference:
                return dict(same_names=False)
            fa, fb = Path(d) / "a.casadi", Path(d) / "b.casadi"
            fa.write_bytes(outputs[nm])
            fb.write_bytes(reference[nm])
            a, b = ca.Function.load(str(fa)), ca.Function.load(str(fb))
            args = [rng.normal(size=a.size_in(i)) for i in range(a.n_in())]
            for x, y in zip(a.call(args), b.call(args)):
                worst = max(worst, float(np.max(np.abs(np.array(x) - np.array(y)))))
    return dict(same_names=True, max_abs_diff=worst)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/bench/exporter_build.json")
    ap.add_argument("--only", nargs="*", help="variant names (substring match)")
    ap.add_argument("--table", action="store_true", help="only print the table of the recorded json (and update the README)")
    args = ap.parse_args(argv)
    if args.table:
        recorded = json.loads((ROOT / args.out).read_text())
        print(table(recorded))
        update_readme(ROOT / "bench" / "README.md", table(recorded))
        return 0
    names = [n for n in VARIANTS if not args.only or any(o in n for o in args.only)]
    if DEFAULT not in names:
        names.append(DEFAULT)
    names.sort(key=lambda n: n != DEFAULT)  # the reference build first
    res = {}
    for name in names:
        log(f"building: {name}")
        res[name] = build(name, VARIANTS[name])
        log(f"  {res[name]['wall_s']:.1f} s wall, {res[name]['cpu_s']:.1f} s CPU, {res[name]['peak_rss_mb']:.0f} MB peak")
    ref = res[DEFAULT].pop("_outputs")
    for name in names:
        if name != DEFAULT:
            res[name]["vs_default_build"] = compare(res[name].pop("_outputs"), ref)
        res[name].pop("primitives", None)
    out = ROOT / args.out
    out.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(out.read_text()) if out.exists() else {}
    old.update(res)
    out.write_text(json.dumps(old, indent=2) + "\n")
    print(table(old))
    update_readme(ROOT / "bench" / "README.md", table(old))
    return 0


def update_readme(path: Path, table_md: str) -> None:
    """The table between the exporter-build markers of bench/README.md."""
    begin, end = "<!-- exporter-build:begin -->", "<!-- exporter-build:end -->"
    text = path.read_text()
    if begin in text and end in text:
        text = re.sub(re.escape(begin) + ".*?" + re.escape(end), lambda _: f"{begin}\n{table_md}{end}", text, flags=re.S)
        path.write_text(text)


def table(res: dict) -> str:
    rows = ["| exporter build | wall s | CPU s | peak RSS GB | load before | export run s | primitives vs default build |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for name in VARIANTS:
        if name not in res:
            continue
        r = res[name]
        cmp = r.get("vs_default_build")
        c = "(reference)" if name == DEFAULT else ("-" if not cmp else
                                                   (f"max abs diff {cmp['max_abs_diff']:.1e}" if cmp["same_names"] else "different files"))
        rows.append(f"| {name} | {r['wall_s']:.0f} | {r['cpu_s']:.0f} | {r['peak_rss_mb'] / 1024:.2f} | "
                    f"{r['loadavg_1min_before']:.1f} | {r['export_run_s']:.2f} | {c} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    sys.exit(main())

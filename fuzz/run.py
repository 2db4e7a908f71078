"""Build and run the runtime fuzz harness (fuzz_runtime.c) for generated robots.

    .venv/bin/python fuzz/run.py [--robots lwr4plus panda ur5] [--calls 1000000] [--valgrind 20000]
                                 [--libfuzzer SECONDS] [--out out/fuzz]

Variants: `san` (gcc -O1 -g, AddressSanitizer + UndefinedBehaviorSanitizer, every error fatal), `plain`
(-O2, for valgrind memcheck and for the per-input-class step times), `libfuzzer` (clang
-fsanitize=fuzzer,address,undefined, only when clang is installed). Prints one line per run and writes
out/fuzz/fuzz.json; exits non-zero on any claim violation or sanitizer/valgrind error.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HARNESS = ROOT / "fuzz" / "fuzz_runtime.c"
SAN = ["-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]


def _manifest(gen: Path) -> dict:
    return json.loads((gen / "manifest.json").read_text())


def _q0(robot: str) -> str:
    sys.path.insert(0, str(ROOT))
    from hicgen.robot import Robot

    q = Robot.load(ROOT / "hicgen/robots" / robot / "robot.toml").q_home
    return "{" + ",".join(repr(float(v)) for v in q) + "}"


def build(robot: str, variant: str, out: Path, gen_root: Path = ROOT / "generated") -> Path:
    gen = gen_root / robot
    m = _manifest(gen)
    P, n = m["prefix"], m["n"]
    out.mkdir(parents=True, exist_ok=True)
    exe = out / f"fuzz_{P}_{variant}"
    cc = "clang" if variant == "libfuzzer" else "gcc"
    flags = {"san": SAN, "plain": ["-O2", "-g"],
             "libfuzzer": ["-O1", "-g", "-fsanitize=fuzzer,address,undefined", "-DFUZZ_LIBFUZZER"]}[variant]
    cmd = [cc, "-std=c99", "-D_POSIX_C_SOURCE=199309L", "-Wall", "-Wextra", "-Werror", *flags, f"-DROBOT={P}",
           f"-DNJ={n}", f"-DQ0={_q0(robot)}", "-I", str(gen), "-include", f"{P}_law.h", "-include", f"{P}.h",
           str(HARNESS), str(gen / f"{P}.c"), str(gen / f"{P}_law.c"), "-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True)
    return exe


def run(exe: Path, calls: int, seed: int = 1, wrapper: list[str] | None = None) -> dict:
    t = time.perf_counter()
    proc = subprocess.run([*(wrapper or []), str(exe), str(calls), str(seed)], capture_output=True, text=True)
    return dict(exe=exe.name, calls=calls, seed=seed, returncode=proc.returncode, seconds=time.perf_counter() - t,
                stdout=proc.stdout.strip(), stderr=proc.stderr.strip()[-4000:])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", nargs="*", default=None)
    ap.add_argument("--calls", type=int, default=1_000_000)
    ap.add_argument("--valgrind", type=int, default=20_000, help="operations under valgrind memcheck (0: skip)")
    ap.add_argument("--libfuzzer", type=int, default=60, help="seconds of libFuzzer per robot (needs clang)")
    ap.add_argument("--out", default=str(ROOT / "out/fuzz"))
    args = ap.parse_args(argv)
    robots = args.robots or sorted(p.parent.name for p in (ROOT / "hicgen/robots").glob("*/robot.toml"))
    out, results, ok = Path(args.out), [], True
    for robot in robots:
        r = run(build(robot, "san", out / "bin"), args.calls)
        results.append(dict(robot=robot, variant="asan+ubsan", **r))
        print(f"[fuzz] {robot} asan+ubsan: rc {r['returncode']}, {r['seconds']:.0f} s: {r['stdout'] or r['stderr'][-500:]}")
        ok &= r["returncode"] == 0
        plain = build(robot, "plain", out / "bin")
        r = run(plain, min(args.calls, 200_000), seed=7)
        results.append(dict(robot=robot, variant="plain -O2 (timing)", **r))
        print(f"[fuzz] {robot} -O2: rc {r['returncode']}: {r['stdout']}")
        ok &= r["returncode"] == 0
        if args.valgrind and shutil.which("valgrind"):
            r = run(plain, args.valgrind, seed=11, wrapper=["valgrind", "--error-exitcode=3", "--quiet"])
            results.append(dict(robot=robot, variant="valgrind memcheck", **r))
            print(f"[fuzz] {robot} valgrind: rc {r['returncode']} ({'0 errors' if r['returncode'] == 0 else 'ERRORS'})")
            ok &= r["returncode"] == 0
        if args.libfuzzer and shutil.which("clang"):
            exe = build(robot, "libfuzzer", out / "bin")
            corpus = out / "corpus" / robot
            corpus.mkdir(parents=True, exist_ok=True)
            t = time.perf_counter()
            proc = subprocess.run([str(exe), str(corpus), f"-max_total_time={args.libfuzzer}", "-max_len=4096"],
                                  capture_output=True, text=True)
            tail = proc.stderr.strip().splitlines()[-3:]
            results.append(dict(robot=robot, variant="libfuzzer", returncode=proc.returncode,
                                seconds=time.perf_counter() - t, stderr="\n".join(tail)))
            print(f"[fuzz] {robot} libFuzzer {args.libfuzzer} s: rc {proc.returncode}; {' | '.join(tail)}")
            ok &= proc.returncode == 0
        elif args.libfuzzer:
            print(f"[fuzz] {robot} libFuzzer: skipped, clang is not installed (Debian: apt install clang)")
    out.mkdir(parents=True, exist_ok=True)
    (out / "fuzz.json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"[fuzz] {'all claims held' if ok else 'VIOLATIONS or errors'}; see {out / 'fuzz.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

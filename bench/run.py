"""`make bench`: the generated controller against Pinocchio C++, pin + numpy and casadi, side by side.

    .venv/bin/python bench/run.py --config hicgen/robots/lwr4plus/robot.toml --out out/bench [--skip-cold]

Steps (see bench/README.md): build the generated library with every flag set of FLAG_SETS (the
first, -O2, is the default build), the Pinocchio C++ baselines (-O3, built once into build/bench/ and
reused while their source and flags are unchanged) and the C harness; draw random law states; the
harness checks every C/C++ candidate against the default build and times them interleaved; then the
Python-side candidates (interleaved too), callgrind instruction counts, the SX profile block by block
(chain and Pinocchio primitives), the law's time over adversarial inputs, the multi-rate option, gcc
compile times, `make generate` wall times (warm; cold = exporter compile + export + generate), and
closed-loop throughput in the MuJoCo twin. Writes out/bench/<robot>/bench.json, table.md and the
robot's results section of bench/README.md, and prints the table. Benchmarks report; nothing here
fails on a number.

Another robot: `--config hicgen/robots/panda/robot.toml` (every shipped robot has its generated/<robot>/;
a robot without one is generated into build/bench/<robot>/generated). hic_tau's inputs are read from the
manifest (the null-space task decides them: hicgen.symbolic.derivation.hic_inputs).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "bench"
BUILD = ROOT / "build" / "bench"
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(BENCH))

from hicgen import load_controller  # noqa: E402
from hicgen.artifacts import ensure_primitives  # noqa: E402
from hicgen.codegen.build import BASE_FLAGS, WARNINGS, build_library  # noqa: E402
from hicgen.reference import ReferenceLaw  # noqa: E402
from hicgen.robot import Robot  # noqa: E402

EXPORTER = ROOT / "build" / "exporter" / "hicgen-export"  # hicgen/exporter/build.mk's EXPORTER

PY = sys.executable
NATIVE = ("-O3", "-march=native")
# The generated library's compile flags under test: (label, flags). The first is the default build
# (hicgen.codegen.build: -O2); every other is checked against it on every bench state (a deviation
# of 0 = bit-identical results). x86-64-v3 = AVX2 + FMA + BMI (Haswell, 2013, and later); the
# generated C is ISO C99, so gcc contracts no a*b+c into an FMA (-ffp-contract=off), but its SLP vectorizer
# may still fuse add/sub pairs (vfmsubadd) where the target has FMA: v3 and native may deviate by an ulp.
# clang (when installed) the same way: it has no -ffp-contract=fast default either.
# The default build holds two bodies of each law function, generic and AVX2 (no FMA), and the loader picks the
# CPU's (hicgen/codegen/cfix.py clone_for_cpus); O2_generic is the same build with the generic body only.
FLAG_SETS = (("O2", ("-O2",)), ("O2_generic", ("-O2", "-DHICGEN_NO_CPU_CLONES")), ("v3", ("-O2", "-march=x86-64-v3")),
             ("O2_nomath", ("-O2", "-fno-math-errno", "-fno-trapping-math")), ("native", NATIVE))
CLANG_SETS = (("clang_O2", ("-O2",)), ("clang_v3", ("-O2", "-march=x86-64-v3"))) if shutil.which("clang") else ()
COMPILER = {label: "clang" for label, _ in CLANG_SETS}
FLAG_SETS = FLAG_SETS + CLANG_SETS
STEP_LABELS = ("O2", "O2_generic", "v3")  # runtime steps timed for these builds
CALLGRIND_GEN = ("O2", "O2_generic", "v3", "O2_nomath") + tuple(label for label, _ in CLANG_SETS)  # no AVX-512 (native)
PIN_HIC = ("pin_best", "pin_delassus", "pin_literal")
APP_KEYS = ["q", "qd", "q_d", "qd_d", "qdd_d", "K_p", "K_d"]
NULL_TASK_ID = {"elbow": 0, "posture": 1}  # bench/pinocchio_baseline.cpp's pinb_create
HIC_OUTPUTS = ("tau", "x", "xd", "a_cmd", "ws_F", "pivot_min", "cos_theta", "cos_theta_null")


def log(msg: str) -> None:
    print(f"[bench] {msg}", flush=True)


def timed(cmd, **kw) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, **kw)
    return time.perf_counter() - t


# ------------------------------------------------------------------ builds
def exporter_flags() -> tuple[list[str], list[str]]:
    """EXPORTER_CXXFLAGS / EXPORTER_LDFLAGS from hicgen/exporter/build.mk, as make expands them."""
    mk = f"PY := {PY}\ninclude hicgen/exporter/build.mk\nprint: ; @echo $(EXPORTER_CXXFLAGS) ; echo $(EXPORTER_LDFLAGS)\n"
    out = subprocess.run(["make", "-s", "--no-print-directory", "-f", "-", "print"], input=mk, text=True, check=True,
                         capture_output=True, cwd=ROOT).stdout.splitlines()
    return out[0].split(), out[1].split()


def pin_baseline_cmd(out: Path, march: tuple[str, ...] = ()) -> list[str]:
    """The exporter's recipe with -O3 -DNDEBUG (+ march), shared, and without casadi (double scalar only)."""
    cxx, ld = exporter_flags()
    cxx = [("-O3" if f.startswith("-O") else f) for f in cxx if "casadi" not in f]
    ld = [f for f in ld if "casadi" not in f]
    return ["g++", *cxx, *march, "-DNDEBUG", "-fPIC", "-shared", "-o", str(out), str(BENCH / "pinocchio_baseline.cpp"), *ld]


def build_pin_baseline(march: tuple[str, ...] = ()) -> tuple[Path, float | None]:
    """build/bench/libpinbaseline[_<march>].so, rebuilt only when the source or the command changed."""
    tag = "".join("_" + m.split("=")[-1] for m in march if m.startswith("-march"))
    so, stamp = BUILD / f"libpinbaseline{tag}.so", BUILD / f"libpinbaseline{tag}.cmd"
    cmd = pin_baseline_cmd(Path(str(so) + ".tmp"), march)
    src = BENCH / "pinocchio_baseline.cpp"
    if so.exists() and stamp.exists() and stamp.read_text() == " ".join(cmd) and so.stat().st_mtime >= src.stat().st_mtime:
        return so, None
    while subprocess.run(["pgrep", "-x", "cc1plus"], capture_output=True).returncode == 0:
        log("a C++ compile is running on this machine; waiting (never two heavy compiles at once)")
        time.sleep(10)
    log(f"compiling the Pinocchio C++ baselines (-O3 {' '.join(march)}; once, ~2-3 min, ~3 GB RAM)")
    dt = timed(cmd)
    os.replace(str(so) + ".tmp", so)
    stamp.write_text(" ".join(cmd))
    return so, dt


def build_harness() -> Path:
    exe, src = BUILD / "harness", BENCH / "harness.c"
    if not exe.exists() or exe.stat().st_mtime < src.stat().st_mtime:
        subprocess.run(["gcc", "-std=gnu11", "-O2", "-Wall", "-Wextra", "-o", str(exe), str(src), "-ldl", "-lm"],
                       check=True)
    return exe


def gcc_compile_times(gen: Path) -> dict:
    """Wall time of one cold gcc -c of each generated source, with the library's flags."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, opt in FLAG_SETS[:2]:
            for src in sorted(gen.glob("*.c")):
                out[f"{src.name} {' '.join(opt)}"] = timed(
                    ["gcc", *WARNINGS, *BASE_FLAGS, *opt, "-c", str(src), "-o", f"{tmp}/x.o", f"-I{gen}"])
    return out


# ------------------------------------------------------------------ states
def law_state(rng, robot: Robot, null_task: str) -> dict:
    """One random hic_tau input set: q uniform in the joint limits, random rates, gains and references,
    the runtime's pivot_bound, mu_fallback and cos_min from the config."""
    n, p = robot.n, robot.params
    kw = dict(q=rng.uniform(robot.q_lower, robot.q_upper), qd=rng.normal(0, 1.0, n), w_S=rng.normal(0, 10.0, 6),
              x_des=np.r_[rng.uniform(-0.5, 0.5, 3), rng.uniform(-3.0, 3.0, 3)], xd_des=rng.normal(0, 0.5, 6),
              xdd_des=rng.normal(0, 1.0, 6), F_des=rng.normal(0, 10.0, 3), s=rng.uniform(0, 1, 3),
              K=rng.uniform(0, 2000, 6), D=rng.uniform(0, 100, 6), c=rng.uniform(0, 2, 3),
              K_f=rng.uniform(0, 5, 3), B_f=rng.uniform(0, 60, 3))
    if null_task == "elbow":
        kw.update(null_k_z=rng.uniform(0, 5), null_k_att=rng.uniform(0, 5), null_k_d=rng.uniform(0, 5),
                  null_z_offset=rng.uniform(-0.3, 0.3), null_phi_des=rng.uniform(-np.pi, np.pi))
    else:
        kw.update(null_q=rng.uniform(robot.q_lower, robot.q_upper), null_K=rng.uniform(0, 20, n),
                  null_D=rng.uniform(0, 10, n))
    kw.update(pivot_bound=float(p["pivot_min"][0]), mu_fallback=float(p["mu_fallback"][0]),
              cos_min=float(p["cos_min"][0]))
    return kw


def random_states(ref: ReferenceLaw, robot: Robot, K: int, rng, null_task: str) -> tuple[list[dict], list[dict], int]:
    """K random hic_tau input sets with the LDL pivot of J_S B^-1 J_S^T at or above the runtime's
    pivot_bound (the exact law: under it the law switches to the damped one, timed as its own
    adversarial class), and K approach_tau sets."""
    n = robot.n
    lo, hi = robot.q_lower, robot.q_upper
    hic, rejected = [], 0
    while len(hic) < K:
        kw = law_state(rng, robot, null_task)
        if ref.hic_tau(**kw)["pivot_min"] < kw["pivot_bound"]:
            rejected += 1
            continue
        hic.append(kw)
    app = [dict(q=rng.uniform(lo, hi), qd=rng.normal(0, 1, n), q_d=rng.uniform(lo, hi), qd_d=rng.normal(0, 1, n),
                qdd_d=rng.normal(0, 2, n), K_p=rng.uniform(0, 1000, n), K_d=rng.uniform(0, 60, n)) for _ in range(K)]
    return hic, app, rejected


def runtime_path(ref: ReferenceLaw, hic: list[dict], ctrl, K_rt: int, rng) -> tuple[np.ndarray, dict]:
    """A smooth periodic 1 kHz joint path (0.5 Hz, 0.1 rad) around a well-conditioned state, with
    w_meas and HIC references (x_des = FK of the path, press 5 N on z): rows [q (n), w_meas (6), ref (24)]."""
    scored = [(min(ref.hic_tau(**kw)["pivot_min"], 1.0) * ref.hic_tau(**kw)["cos_theta"], kw) for kw in hic[:64]]
    q_c = max(scored, key=lambda t: t[0])[1]["q"]
    n, t = len(q_c), np.arange(K_rt) * 1e-3
    phase = rng.uniform(0, 2 * np.pi, n)
    q = q_c + 0.1 * np.sin(2 * np.pi * 0.5 * t[:, None] + phase)
    w_meas = 2.0 * np.sin(2 * np.pi * 1.0 * t[:, None] + rng.uniform(0, 2 * np.pi, 6))
    x_des = np.array([ctrl.law.forward_kinematics(q=qk)["x"] for qk in q])  # the reference follows the path
    refs = np.hstack([x_des, np.zeros((K_rt, 12)), np.tile([0.0, 0.0, -5.0, 0.0, 0.0, 1.0], (K_rt, 1))])
    rows = np.hstack([q, w_meas, refs])
    return rows, dict(samples=K_rt, rate_hz=1000, amplitude_rad=0.1, frequency_hz=0.5, q_center=list(map(float, q_c)))


def write_states(path: Path, robot: Robot, hic_keys, null_task: str, hic, app, rt_rows, gravity_in_law: bool) -> None:
    """The harness's input file (bench/harness.c: header, hic_tau sets, approach_tau sets, runtime path)."""
    n_null = len(hic_keys) - 16  # 13 fixed inputs, the null task's, pivot_bound, mu_fallback, cos_min
    hdr = np.r_[42.0, robot.n, len(hic), sum(np.size(hic[0][k]) for k in hic_keys), sum(np.size(app[0][k]) for k in APP_KEYS),
                len(rt_rows), float(gravity_in_law), robot.ws.b_p_ws, robot.ws.b_R_ws.ravel(), len(hic_keys),
                NULL_TASK_ID[null_task], n_null, [np.size(hic[0][k]) for k in hic_keys]]
    body = [np.concatenate([np.ravel(kw[k]) for k in hic_keys]) for kw in hic]
    body += [np.concatenate([np.ravel(kw[k]) for k in APP_KEYS]) for kw in app]
    np.concatenate([hdr, *body, rt_rows.ravel()]).astype(np.float64).tofile(path)


# ------------------------------------------------------------------ stats
# cond(Lambda_S) bound of the "well-conditioned" subset. Lambda_S mixes m and rad, and is the arm's up to S
# (no hand inertia past the sensor: a light wrist), so cond(Lambda_S) >= ~4e4 on every state; 1e5 keeps ~70%.
WELL_CONDITIONED = 1e5


def dev_summary(dev, conds) -> dict:
    """Relative deviations over the states, overall and where Lambda_S is well conditioned; a correct
    implementation differs from another by up to ~cond(Lambda_S) * eps, so the scaled column is the fair one."""
    dev, conds = np.asarray(dev, float), np.asarray(conds, float)
    good = conds <= WELL_CONDITIONED
    le6 = conds <= 1e6
    return dict(max=float(dev.max()), median=float(np.median(dev)), frac_le_1e_12=float(np.mean(dev <= 1e-12)),
                max_well_conditioned=float(dev[good].max()) if good.any() else None, n_well_conditioned=int(good.sum()),
                max_cond_le_1e6=float(dev[le6].max()) if le6.any() else None, n_cond_le_1e6=int(le6.sum()),
                max_over_cond_eps=float(np.max(dev / (conds * np.finfo(float).eps))), states=int(dev.size))


def stats(ns) -> dict:
    a = np.asarray(ns, float)
    return dict(median_ns=float(np.median(a)), min_ns=float(a.min()), max_ns=float(a.max()), p10_ns=float(np.percentile(a, 10)),
                p90_ns=float(np.percentile(a, 90)), batches=int(a.size))


def python_bench(fns: dict, rounds: int, target_s: float = 0.004) -> dict:
    """Interleaved Python timing: per round, each callable runs one batch sized to ~target_s."""
    sizes = {}
    for name, f in fns.items():
        f()
        t = time.perf_counter()
        f()
        sizes[name] = max(1, int(target_s / max(time.perf_counter() - t, 1e-7)))
    ns = {name: [] for name in fns}
    names = list(fns)
    for r in range(rounds):
        for k in range(len(names)):
            name = names[(r + k) % len(names)]
            f, m = fns[name], sizes[name]
            t = time.perf_counter_ns()
            for _ in range(m):
                f()
            ns[name].append((time.perf_counter_ns() - t) / m)
    return {name: dict(stats(v), calls_per_batch=sizes[name]) for name, v in ns.items()}


def callgrind_ir(harness: list[str], cand: str, genlist: str, calls=(2000, 12000)) -> float | None:
    """x86 instructions per call of one candidate: callgrind total Ir difference between two runs,
    with only the library GENLIST loaded (valgrind has no AVX-512: the native build is never loaded)."""
    if not shutil.which("valgrind"):
        return None
    harness = list(harness)
    harness[6], harness[7] = genlist, "-"
    irs = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in calls:
            out = f"{tmp}/cg.{n}"
            subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *harness, cand, str(n)],
                           check=True, capture_output=True, cwd=ROOT)
            for line in Path(out).read_text().splitlines():
                if line.startswith("totals:") or line.startswith("summary:"):
                    irs.append(int(line.split()[1]))
                    break
    return (irs[1] - irs[0]) / (calls[1] - calls[0])


# ------------------------------------------------------------------ make generate
def generate_times(config: Path, robot: str, skip_cold: bool, gen: Path, out_dir: Path) -> dict:
    try:
        return _generate_times(config, robot, skip_cold, gen, out_dir)
    except subprocess.CalledProcessError as exc:  # the tree is edited concurrently: report, don't die
        err = (exc.stderr or b"").decode(errors="replace").strip().splitlines()[-1:] if exc.stderr else []
        return dict(failed=f"{' '.join(map(str, exc.cmd[:4]))}...: exit {exc.returncode} {err}")


def _generate_times(config: Path, robot: str, skip_cold: bool, gen: Path, out_dir: Path) -> dict:
    """warm: `hicgen generate` with the content-addressed primitives present (best of two); cold: the
    exporter compiled by build.mk's rule into a temp dir, then `hicgen generate` with an empty build
    directory (HICGEN_BUILD_DIR: the primitives exported again by that exporter)."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="hicgen-bench-") as tmp:
        warm = [timed([PY, "-m", "hicgen.cli", "generate", "--config", str(config), "--out", f"{tmp}/warm{i}"],
                      capture_output=True) for i in range(2)]
        out["warm_s"] = min(warm)
        out["warm_runs_s"] = warm
        out["warm_output_equals_committed"] = _same_tree(Path(f"{tmp}/warm0"), gen)
        if skip_cold:
            out["cold"] = dict(ran=False, reason="--skip-cold")
            prev = previous_cold(out_dir)
            if prev:
                out["cold"]["previous_run"] = prev
            return out
        while subprocess.run(["pgrep", "-x", "cc1plus"], capture_output=True).returncode == 0:
            log("a C++ compile is running on this machine; waiting before the exporter compile")
            time.sleep(10)
        log("cold make generate: compiling the exporter into a temp dir with build.mk (~35 s, ~1.9 GB RAM)")
        exe = f"{tmp}/hicgen-export"
        t_cc = timed(["make", "--no-print-directory", "-f", "hicgen/exporter/build.mk", f"PY={PY}", f"EXPORTER={exe}",
                      exe], capture_output=True)
        env = dict(os.environ, HICGEN_BUILD_DIR=f"{tmp}/build")
        t_gen = timed([PY, "-m", "hicgen.cli", "generate", "--config", str(config), "--exporter", exe,
                       "--out", f"{tmp}/cold"], capture_output=True, env=env)
        out["cold"] = dict(ran=True, total_s=t_cc + t_gen, exporter_compile_s=t_cc, export_and_generate_s=t_gen,
                           output_equals_committed=_same_tree(Path(f"{tmp}/cold"), gen))
    return out


def previous_cold(out: Path) -> dict | None:
    """The last measured cold figure (OUT/bench.json), shown, labelled with its date, when skipped."""
    try:
        prev = json.loads((out / "bench.json").read_text())
    except (OSError, ValueError):
        return None
    cold = prev.get("make_generate", {}).get("cold", {})
    if cold.get("ran"):
        return dict(cold, date=prev.get("date"))
    return cold.get("previous_run")


def _same_tree(a: Path, b: Path) -> bool:
    fa = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    fb = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    return fa == fb and all((a / p).read_bytes() == (b / p).read_bytes() for p in fa)


# ------------------------------------------------------------------ machine
def machine() -> dict:
    cpu = "?"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    mem = next((int(x.split()[1]) // 1024 for x in Path("/proc/meminfo").read_text().splitlines()
                if x.startswith("MemTotal")), 0)
    import casadi
    import pinocchio

    hv = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    hyp = next((x.split(":", 1)[1].strip() for x in hv.splitlines() if x.startswith("Hypervisor vendor")), "none")
    load = os.getloadavg()
    return dict(cpu=cpu, cores=os.cpu_count(), mem_mib=mem, hypervisor=hyp, kernel=platform.release(),
                gcc=subprocess.run(["gcc", "-dumpfullversion"], capture_output=True, text=True).stdout.strip(),
                python=platform.python_version(), numpy=np.__version__, pinocchio=pinocchio.__version__,
                casadi=casadi.__version__, loadavg_at_start=[round(x, 2) for x in load])


# ------------------------------------------------------------------ adversarial inputs, multi-rate
def build_time_fn() -> Path:
    exe, src = BUILD / "time_fn", BENCH / "time_fn.c"
    if not exe.exists() or exe.stat().st_mtime < src.stat().st_mtime:
        subprocess.run(["gcc", "-std=gnu11", "-O2", "-Wall", "-Wextra", "-o", str(exe), str(src), "-ldl", "-lm"], check=True)
    return exe


def write_law_inputs(path: Path, states: list[dict], keys) -> None:
    np.concatenate([np.concatenate([np.ravel(kw[k]).astype(float) for k in keys]) for kw in states]).tofile(path)


def adversarial_classes(ref: ReferenceLaw, robot: Robot, hic: list[dict], rng, K: int = 32) -> dict[str, list[dict]]:
    """Input classes for the law's worst case (the law alone: the runtime's FTZ/DAZ is not in it)."""
    base = hic[:K]

    def vary(**changes):
        return [dict(kw, **{k: (v(kw) if callable(v) else v) for k, v in changes.items()}) for kw in base]

    n = robot.n
    sign = lambda kw: np.sign(rng.normal(size=n))  # noqa: E731
    keep = ("cos_min", "pivot_bound", "mu_fallback")
    out = {"nominal (bench states)": base,
           "resting arm: qd = 1e-160 (velocity products underflow to denormals)": vary(qd=lambda kw: 1e-160 * sign(kw)),
           "denormal qd = 1e-310": vary(qd=lambda kw: 1e-310 * sign(kw)),
           "denormal q = 1e-310 (arm stretched)": vary(q=lambda kw: 1e-310 * sign(kw), qd=np.zeros(n)),
           "all inputs zero but cos_min, pivot_bound, mu_fallback": [
               {k: (np.zeros_like(np.asarray(v, float)) if k not in keep else v) for k, v in kw.items()} for kw in base],
           "huge q = +-1e300 (beyond 1e6 rad the written-out sin/cos take 0; libm had a slow path)": vary(q=lambda kw: 1e300 * sign(kw)),
           "huge references = 1e300": vary(x_des=lambda kw: np.full(6, 1e300), F_des=np.full(3, 1e300),
                                          xd_des=np.full(6, 1e300)),
           "denormal w_S and gains = 1e-310": vary(w_S=np.full(6, 1e-310), K=np.full(6, 1e-310), D=np.full(6, 1e-310))}
    tilted, low_pivot = singular_states(ref, robot, base, rng, K)
    if tilted:
        out["Euler singular: cos theta < cos_min / 5"] = tilted
    if low_pivot:
        out["near-singular Lambda_S: LDL pivot < pivot_bound (the damped law)"] = low_pivot
    return out


def singular_states(ref: ReferenceLaw, robot: Robot, base: list[dict], rng, K: int) -> tuple[list[dict], list[dict]]:
    """Law states with the tool horizontal (cos theta of E under cos_min / 5) and with the smallest LDL pivot of
    J_S B^-1 J_S^T under pivot_bound (a near-singular arm), q drawn uniformly in the joint limits."""
    tilted, low_pivot = [], []
    for _ in range(40000):
        if len(tilted) >= K and len(low_pivot) >= K:
            break
        kw = dict(base[len(tilted) % len(base)], q=rng.uniform(robot.q_lower, robot.q_upper))
        r = ref.hic_tau(**kw)
        if r["cos_theta"] < 0.2 * kw["cos_min"] and len(tilted) < K:
            tilted.append(kw)
        if r["pivot_min"] < kw["pivot_bound"] and len(low_pivot) < K:
            low_pivot.append(kw)
    return tilted, low_pivot


def adversarial_times(time_fn: Path, libs: dict[str, Path], prefix: str, classes: dict, keys, batches: int,
                      calls: int) -> dict:
    """Median ns per call of the law on each class, per library, interleaved; ratio worst / nominal."""
    groups, names = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for c, (label, states) in enumerate(classes.items()):
            f = Path(tmp) / f"class{c}.f64"
            write_law_inputs(f, states, keys)
            for lib_label, so in libs.items():
                g = f"{lib_label}/{c}"
                names[g] = (lib_label, label)
                groups += [g, str(so), f"{prefix}_hic_tau", str(f), str(len(states))]
        js = Path(tmp) / "t.json"
        subprocess.run([str(time_fn), str(js), str(batches), str(calls), *groups], check=True)
        raw = json.loads(js.read_text())
    out = {}
    for g, (lib_label, label) in names.items():
        out.setdefault(lib_label, {})[label] = stats(raw[g]["ns_per_call"])
    for lib_label, per in out.items():
        nominal = per["nominal (bench states)"]["median_ns"]
        for label, st in per.items():
            st["ratio_to_nominal"] = st["median_ns"] / nominal
        worst = max(per, key=lambda k: per[k]["median_ns"])
        per["_worst"] = dict(case=worst, ratio_to_nominal=per[worst]["ratio_to_nominal"])
    return out


def multirate_bench(robot: Robot, prims: Path, time_fn: Path, path_states: list[dict], keys, batches: int,
                    calls: int) -> dict:
    """The multi-rate split (bench/multirate.py): SX sizes, ns per call at -O2, deviation along the 1 kHz path."""
    import multirate

    exact, slow, fast = multirate.functions(robot, prims)
    so = multirate.build(exact, slow, fast, BUILD / robot.cfg.name / "multirate")
    dev = multirate.deviation(exact, slow, fast, path_states, keys)
    with tempfile.TemporaryDirectory() as tmp:
        law, sl, fa = Path(tmp) / "law.f64", Path(tmp) / "slow.f64", Path(tmp) / "fast.f64"
        write_law_inputs(law, path_states, keys)
        write_law_inputs(sl, path_states, multirate.SLOW_INPUTS)
        facs = [dict(kw, factors=np.array(slow(*[kw[k] for k in multirate.SLOW_INPUTS])).ravel()) for kw in path_states]
        write_law_inputs(fa, facs, list(keys) + ["factors"])
        js = Path(tmp) / "t.json"
        K = str(len(path_states))
        subprocess.run([str(time_fn), str(js), str(batches), str(calls), "exact", str(so), "exact_hic_tau", str(law), K,
                        "slow", str(so), "slow_factor", str(sl), K, "fast", str(so), "fast_hic_tau", str(fa), K], check=True)
        raw = json.loads(js.read_text())
    ns = {k: stats(v["ns_per_call"])["median_ns"] for k, v in raw.items()}
    per_k = {k: dict(v, amortized_ns=ns["fast"] + ns["slow"] / int(k), speedup=ns["exact"] / (ns["fast"] + ns["slow"] / int(k)))
             for k, v in dev.items()}
    return dict(sx_instructions=dict(exact=exact.n_instructions(), slow=slow.n_instructions(), fast=fast.n_instructions()),
                ns_per_call=ns, per_k=per_k, path="the bench's 1 kHz runtime path (0.1 rad, 0.5 Hz), qd by differences",
                note="open loop: torque deviation from the exact law; closed-loop gates need the runtime's support")


def path_law_states(rt_rows: np.ndarray, kw0: dict, n: int, dt: float = 1e-3, count: int = 400) -> list[dict]:
    """hic_tau inputs along the runtime path (q, qd = backward difference, the rest from one bench state)."""
    q = rt_rows[:count + 1, :n]
    return [dict(kw0, q=q[t + 1], qd=(q[t + 1] - q[t]) / dt) for t in range(count)]


def noftz_copy(gen: Path, dest: Path) -> Path:
    """A bench-only copy of the generated folder whose runtime does not set FTZ/DAZ (FPU_ENTER keeps MXCSR):
    what the runtime's flush buys, measured. Never loaded as a controller (its sources differ from the manifest)."""
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(gen, dest)
    src = dest / f"{json.loads((gen / 'manifest.json').read_text())['prefix']}.c"
    text = src.read_text()
    old = "_mm_setcsr((mxcsr_saved_ | 0x8040u) & ~0x6000u)"
    if old not in text:
        raise RuntimeError(f"{src}: FPU_ENTER not found (runtime template changed); update bench/run.py noftz_copy")
    src.write_text(text.replace(old, "_mm_setcsr(mxcsr_saved_ & ~0x6000u)"))  # round to nearest, no FTZ/DAZ
    return dest


# ------------------------------------------------------------------ main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="hicgen/robots/lwr4plus/robot.toml")
    ap.add_argument("--out", default="out/bench", help="results go to OUT/<robot>/")
    ap.add_argument("--gen", default=None, help="generated folder (default generated/<robot>)")
    ap.add_argument("--skip-cold", action="store_true", help="skip the cold `make generate` (exporter compile)")
    ap.add_argument("--states", type=int, default=256, help="random law states (the harness rotates through them)")
    ap.add_argument("--batches", type=int, default=1000, help="timed rounds (each candidate one batch per round)")
    ap.add_argument("--calls", type=int, default=256, help="calls per batch")
    ap.add_argument("--py-rounds", type=int, default=40)
    ap.add_argument("--sim-seconds", type=float, default=3.0)
    ap.add_argument("--quick", action="store_true", help="small batches, no levers, no callgrind (to check the bench runs)")
    ap.add_argument("--no-readme", action="store_true", help="do not rewrite the robot's section of bench/README.md")
    args = ap.parse_args(argv)
    if args.quick:
        args.batches, args.calls, args.py_rounds, args.sim_seconds = 30, 64, 4, 0.5
    t_start = time.perf_counter()
    config = (ROOT / args.config).resolve() if not Path(args.config).is_absolute() else Path(args.config)
    robot = Robot.load(config)
    cfg = robot.cfg
    name = cfg.name
    work = BUILD / name
    work.mkdir(parents=True, exist_ok=True)
    out = (Path(args.out) if Path(args.out).is_absolute() else ROOT / args.out) / name
    out.mkdir(parents=True, exist_ok=True)
    prims, _ = ensure_primitives(robot, EXPORTER, log=log)
    gen = Path(args.gen) if args.gen else ROOT / "generated" / name
    if not args.gen and not (gen / "manifest.json").is_file():  # a robot that is not shipped: generated here, each run
        from hicgen.codegen.generate import generate

        gen = work / "generated"
        log(f"{name} has no generated/{name}: generating into {gen.relative_to(ROOT)}")
        generate(robot, prims, gen)
    manifest = json.loads((gen / "manifest.json").read_text())
    P, null_task = manifest["prefix"], manifest["null_task"]
    hic_spec = manifest["functions"]["hic_tau"]["inputs"]
    hic_keys = [i["name"] for i in hic_spec]
    if [i["name"] for i in manifest["functions"]["approach_tau"]["inputs"]] != APP_KEYS or \
            hic_keys[:13] != ["q", "qd", "w_S", "x_des", "xd_des", "xdd_des", "F_des", "s", "K", "D", "c", "K_f", "B_f"] \
            or hic_keys[-3:] != ["pivot_bound", "mu_fallback", "cos_min"] or robot.n != 7:
        raise SystemExit(f"bench: {gen}: the law's inputs ({hic_keys}) or n = {robot.n} are not what bench/harness.c and "
                         f"bench/pinocchio_baseline.cpp are written for; update them")
    info = dict(date=datetime.datetime.now().astimezone().isoformat(timespec="seconds"), machine=machine(),
                robot=name, n=robot.n, gravity_in_law=manifest["gravity_in_law"], null_task=null_task,
                generated=str(gen.relative_to(ROOT)),
                flag_sets={label: " ".join((COMPILER.get(label, "gcc"),) + opt) for label, opt in FLAG_SETS})
    log(f"{info['machine']['cpu']}, {info['machine']['cores']} cores, load {info['machine']['loadavg_at_start']}")

    # builds (content-addressed: build/lib/<key>/, shared with load_controller for the same flags)
    libs = {label: build_library(gen, f"hicgen_{P}", opt, cc=COMPILER.get(label, "gcc")) for label, opt in FLAG_SETS}
    libs_noftz = {label: build_library(noftz_copy(gen, work / "noftz"), f"hicgen_{P}", opt)
                  for label, opt in FLAG_SETS if label in STEP_LABELS}
    pin_so, pin_compile_s = build_pin_baseline()
    harness = build_harness()
    time_fn = build_time_fn()

    # states
    rng = np.random.default_rng(2024)
    ref = ReferenceLaw(robot, gravity_in_law=manifest["gravity_in_law"])
    ctrl = load_controller(gen, opt=FLAG_SETS[0][1])
    hic, app, rejected = random_states(ref, robot, args.states, rng, null_task)
    rt_rows, path_info = runtime_path(ref, hic, ctrl, 2000, rng)
    states = work / "states.f64"
    write_states(states, robot, hic_keys, null_task, hic, app, rt_rows, manifest["gravity_in_law"])

    # generated vs the Python reference (every state, through the compiled library)
    def rel(a, b):
        return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300))

    tau_dev, all_dev, conds = [], [], []
    for kw in hic:
        g, r = ctrl.law.hic_tau(**kw), ref.hic_tau(**kw)
        tau_dev.append(rel(g["tau"], r["tau"]))
        all_dev.append(max(rel(g[k], r[k]) for k in HIC_OUTPUTS))
        conds.append(float(np.linalg.cond(r["Lambda_S"])))
    conds = np.array(conds)
    app_dev = max(rel(ctrl.law.approach_tau(**akw)["tau"], ref.approach_tau(**akw)) for akw in app)
    ref_dev = dict(dev_summary(tau_dev, conds), per_state=dict(tau_rel_dev=[float(f"{x:.3e}") for x in tau_dev],
                                                               cond_Lambda_S=[float(f"{x:.4e}") for x in conds]),
                   all_outputs_max=float(max(all_dev)), approach_tau_max=float(app_dev),
                   cond_Lambda_S_median=float(np.median(conds)), cond_Lambda_S_max=float(conds.max()))

    # C / C++ candidates, interleaved
    frames = cfg.frames
    whole, arm = work / "robot.urdf", work / "arm.urdf"  # the imported URDF and the arm up to S (docs/law.md)
    whole.write_text(robot.urdf_text)
    arm.write_text(robot.arm_urdf_text)
    L4, L5 = (cfg.null_space.position_frame, cfg.null_space.attitude_frame) if null_task == "elbow" else ("-", "-")
    genlist = ",".join(f"{label}={so}" for label, so in libs.items())
    hargs = [str(harness), str(states), str(work / "harness.json"), str(args.batches), str(args.calls), P,
             genlist, ",".join(STEP_LABELS), str(pin_so), str(whole), str(arm), frames.sensor, frames.end_effector, L4, L5]
    log(f"timing C/C++ candidates: {args.batches} interleaved rounds x {args.calls} calls, {args.states} states")
    subprocess.run(hargs, check=True)
    hj = json.loads((work / "harness.json").read_text())
    raw = hj["candidates"]
    per = {(c["group"], c["name"]): np.array(c["ns_per_call"]) for c in raw}
    cpp_dev = {f"{c['group']}/{c['name']}": dev_summary(c.pop("tau_rel_dev_per_state"), conds)
               for c in raw if c["group"] == "hic_law" and "tau_rel_dev_per_state" in c}
    for c in raw:
        c.pop("tau_rel_dev_per_state", None)

    def med(group, name):
        return float(np.median(per[(group, name)]))

    def paired(group, a, b):  # median over rounds of the per-round ratio a / b (same round = same drift)
        return float(np.median(per[(group, a)] / per[(group, b)]))

    # instruction counts (callgrind), SX profile (both primitive sources)
    ir = {}
    if not args.quick:
        log("callgrind: instructions per call")
        for c in [f"gen_{label}" for label in CALLGRIND_GEN] + list(PIN_HIC):
            label = c[4:] if c.startswith("gen_") else "O2"
            try:
                ir[c] = callgrind_ir(hargs, c, f"{label}={libs[label]}")
            except subprocess.CalledProcessError as exc:
                ir[c] = None
                log(f"callgrind {c} failed: {exc}")
    import sx_profile

    prof = {src: sx_profile.hic_blocks(robot, prims, source=src) for src in ("chain", "pinocchio")}

    # the law and the runtime over adversarial inputs; the multi-rate option; the levers
    log("the law's time over adversarial inputs")
    adv = adversarial_times(time_fn, {label: libs[label] for label in STEP_LABELS}, P,
                            adversarial_classes(ref, robot, hic, rng), hic_keys, batches=200 if not args.quick else 20,
                            calls=32)
    log("the runtime's step_hic over adversarial input sequences (bench/step_worst.c)")
    import step_worst

    tilted, low_pivot = singular_states(ref, robot, hic[:32], np.random.default_rng(7), 8)
    worst = step_worst.measure(ctrl, robot, rt_rows, {label: libs[label] for label in STEP_LABELS},
                               {f"{label}_noftz": so for label, so in libs_noftz.items()}, tilted, low_pivot,
                               work / "step_worst", quick=args.quick)
    log("multi-rate option (B and the Lambda_S factorization every k steps)")
    mr = multirate_bench(robot, prims, time_fn, path_law_states(rt_rows, hic[0], robot.n), hic_keys,
                         batches=200 if not args.quick else 20, calls=64)
    lev = None
    if not args.quick:
        log("issue 11's levers one at a time (SX ops, callgrind, ns, deviation)")
        import levers

        lev = levers.measure(robot, prims, ref, hic[:64], hic_keys, time_fn, work / "levers")

    # Python side, interleaved
    log("timing Python-side candidates")
    import casadi as ca

    f_hic = ca.Function.load(str(gen / "law" / "hic_tau.casadi"))
    f_app = ca.Function.load(str(gen / "law" / "approach_tau.casadi"))
    kw0, akw0 = hic[0], app[0]
    hic_args = [np.asarray(kw0[k], float).reshape(-1) for k in hic_keys]
    app_args = [np.asarray(akw0[k], float).reshape(-1) for k in APP_KEYS]
    rt = ctrl.runtime()
    n = robot.n
    row = rt_rows[0]
    rt_q, rt_w, rt_ref = row[:n], row[n:n + 6], row[n + 6:]
    fast = ctrl.runtime().fast()
    fast.q[:], fast.w[:], fast.ref[:] = rt_q, rt_w, rt_ref
    pyc = python_bench({
        "reference_hic": lambda: ref.hic_tau(**kw0),
        "casadi_vm_hic": lambda: f_hic.call(hic_args),
        "ctypes_law_hic": lambda: ctrl.law.hic_tau(**kw0),
        "ctypes_step_hic": lambda: rt.step_hic(rt_q, rt_w, rt_ref[:6], rt_ref[6:12], rt_ref[12:18], rt_ref[18:21], rt_ref[21:24]),
        "fast_step_hic": fast.hic,
        "reference_approach": lambda: ref.approach_tau(**akw0),
        "casadi_vm_approach": lambda: f_app.call(app_args),
        "ctypes_law_approach": lambda: ctrl.law.approach_tau(**akw0),
    }, args.py_rounds)
    casadi_dev = rel(np.array(f_hic.call(hic_args)[0]).ravel(), ctrl.law.hic_tau(**kw0)["tau"])

    # closed loop
    import closed_loop

    try:
        log(f"closed loop: MuJoCo twin (hicgen.sim.plant.TwinPlant), {args.sim_seconds} s at 1 kHz")
        loop = closed_loop.run(robot, ctrl, args.sim_seconds)
    except Exception as exc:  # the twin of another robot may not build: report, don't die
        loop = dict(measured=False, reason=f"{type(exc).__name__}: {exc}")
    try:
        log(f"closed loop in plain C (bench/plain_loop.c): {max(10.0, args.sim_seconds)} s at 1 kHz")
        plain = closed_loop.plain_c(robot, ctrl, gen, libs["O2"].parent, work / "plain_loop",
                                    max(10.0, args.sim_seconds) if not args.quick else 1.0)
    except Exception as exc:
        plain = dict(measured=False, reason=f"{type(exc).__name__}: {exc}")

    # compile and generate times (the heavy exporter compile last, alone)
    log("gcc compile times of the generated sources")
    cc = gcc_compile_times(gen)
    log("make generate wall times")
    gt = generate_times(config, name, args.skip_cold or args.quick, gen, out)

    # ---------------------------------------------------------------- results
    H, A = "hic_law", "approach_law"
    best = min(PIN_HIC, key=lambda c: med(H, c))
    result = dict(
        info,
        generated_ns_per_step=med(H, "gen_O2"),
        speedup_vs_pinocchio_cpp=med(H, best) / med(H, "gen_O2"),
        generated_native_ns_per_step=med(H, "gen_native"),
        generated_ns_per_step_by_flags={label: med(H, f"gen_{label}") for label, _ in FLAG_SETS},
        speedup_vs_pinocchio_cpp_by_flags={label: med(H, best) / med(H, f"gen_{label}") for label, _ in FLAG_SETS},
        pinocchio_cpp_ns_per_step=med(H, best),
        pinocchio_cpp_best_baseline=best,
        pinocchio_cpp_ns_by_candidate={c: med(H, c) for c in PIN_HIC},
        pinocchio_cpp_literal_ns_per_step=med(H, "pin_literal"),
        speedup_vs_pinocchio_cpp_native=med(H, best) / med(H, "gen_native"),
        speedup_vs_pinocchio_cpp_literal=med(H, "pin_literal") / med(H, "gen_O2"),
        speedup_paired_median={f"{best}/gen_{label}": paired(H, best, f"gen_{label}") for label, _ in FLAG_SETS}
        | {"pin_literal/gen_O2": paired(H, "pin_literal", "gen_O2")}
        | {f"{c}/gen_{label}": paired(H, c, f"gen_{label}") for c in PIN_HIC for label in ("O2", "O2_generic")},
        speedup_vs_pinocchio_cpp_generic=med(H, best) / med(H, "gen_O2_generic"),
        approach=dict(generated_ns_per_step=med(A, "gen_O2"), generated_native_ns_per_step=med(A, "gen_native"),
                      generated_ns_per_step_by_flags={label: med(A, f"gen_{label}") for label, _ in FLAG_SETS},
                      pinocchio_rnea_ns=med(A, "pin_rnea"), pinocchio_crba_rnea_ns=med(A, "pin_crba"),
                      speedup_vs_pinocchio_rnea=med(A, "pin_rnea") / med(A, "gen_O2"),
                      speedup_vs_pinocchio_crba_rnea=med(A, "pin_crba") / med(A, "gen_O2"),
                      speedup_paired_median={f"{a}/gen_O2": paired(A, a, "gen_O2") for a in ("pin_rnea", "pin_crba")}),
        runtime_step_hic_ns={label: med("hic_step", f"gen_{label}_step") for label in STEP_LABELS},
        runtime_step_approach_ns={label: med("approach_step", f"gen_{label}_step") for label in STEP_LABELS},
        harness=dict(states=hj["states"], rejected_states_low_pivot=rejected, batches=hj["batches"],
                     calls_per_batch=hj["calls_per_batch"], runtime_path=path_info,
                     candidates={f"{c['group']}/{c['name']}": {k: v for k, v in c.items() if k not in ("ns_per_call",)}
                                 | stats(c["ns_per_call"]) for c in raw}),
        deviation=dict(max_rel_vs_generated={f"{c['group']}/{c['name']}": c.get("max_rel_dev") for c in raw if "max_rel_dev" in c},
                       generated_vs_python_reference=ref_dev, tau_vs_generated_per_state=cpp_dev,
                       casadi_vm_vs_generated_tau=casadi_dev, well_conditioned_bound=WELL_CONDITIONED),
        python=pyc,
        python_call_overhead_ns=dict(law_hic=pyc["ctypes_law_hic"]["median_ns"] - med(H, "gen_O2"),
                                     step_hic=pyc["ctypes_step_hic"]["median_ns"] - med("hic_step", "gen_O2_step"),
                                     fast_step_hic=pyc["fast_step_hic"]["median_ns"] - med("hic_step", "gen_O2_step"),
                                     law_approach=pyc["ctypes_law_approach"]["median_ns"] - med(A, "gen_O2")),
        sx_instructions={k: dict(n_instructions=v["n_instructions"], before_cse=v["n_instructions_before_cse"])
                         for k, v in manifest["functions"].items()},
        callgrind_instructions_per_call=ir,
        sx_profile=prof["chain"],
        sx_profile_pinocchio_primitives=prof["pinocchio"],
        adversarial=adv,
        runtime_worst_case=worst,
        multirate=mr,
        levers=lev,
        gcc_compile_s=cc,
        pinocchio_baseline_compile_s=pin_compile_s,
        make_generate=gt,
        closed_loop=loop,
        closed_loop_plain_c=plain,
        targets=dict(generated_ns_le_600=med(H, "gen_O2") <= 600.0, speedup_ge_5=med(H, best) / med(H, "gen_O2") >= 5.0,
                     callgrind_le_4600=(ir.get("gen_O2") or 1e99) <= 4600,
                     worst_case_le_1_5x={label: adv[label]["_worst"]["ratio_to_nominal"] <= 1.5 for label in adv},
                     runtime_worst_case_le_1_5x={label: w["_worst"]["ratio_to_nominal"] <= 1.5
                                                 for label, w in worst["by_build"].items() if label in STEP_LABELS},
                     rel_dev_le_1e_10_cond_le_1e6=ref_dev["max_cond_le_1e6"] is not None
                     and ref_dev["max_cond_le_1e6"] <= 1e-10,
                     rel_dev_le_1e_12=ref_dev["max"] <= 1e-12,
                     rel_dev_le_1e_12_well_conditioned=ref_dev["max_well_conditioned"] is not None
                     and ref_dev["max_well_conditioned"] <= 1e-12),
        quick=args.quick,
        bench_wall_s=time.perf_counter() - t_start,
    )
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    import report

    table = report.table(result)
    (out / "table.md").write_text(table)
    if not (args.quick or args.no_readme):
        report.update_readme(BENCH / "README.md", table, name)
    print(table)
    log(f"wrote {out / 'bench.json'}, {out / 'table.md'}" + ("" if args.quick or args.no_readme else
                                                              f" and the {name} results section of bench/README.md"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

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

Another robot: `--config build/panda/robot.toml` (bench/panda_setup.py writes it); its law is
generated into build/<robot>/generated when the robot has no generated/<robot>/.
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
from hicgen.codegen.build import WARNINGS, build_library  # noqa: E402
from hicgen.config import load_robot_config  # noqa: E402
from hicgen.model import arm_urdf, b_R_ws, load_model  # noqa: E402
from hicgen.reference import ReferenceLaw  # noqa: E402

PY = sys.executable
NATIVE = ("-O3", "-march=native")
# The generated library's compile flags under test: (label, flags). The first is the default build
# (hicgen.codegen.build: -O2); every other is checked against it on every bench state (a deviation
# of 0 = bit-identical results). x86-64-v3 = AVX2 + FMA + BMI (Haswell, 2013, and later); the
# generated C is ISO C99, so gcc contracts no a*b+c into an FMA (-ffp-contract=off).
# clang (when installed) the same way: it has no -ffp-contract=fast default either.
FLAG_SETS = (("O2", ("-O2",)), ("v3", ("-O2", "-march=x86-64-v3")),
             ("O2_nomath", ("-O2", "-fno-math-errno", "-fno-trapping-math")), ("native", NATIVE))
CLANG_SETS = (("clang_O2", ("-O2",)), ("clang_v3", ("-O2", "-march=x86-64-v3"))) if shutil.which("clang") else ()
COMPILER = {label: "clang" for label, _ in CLANG_SETS}
FLAG_SETS = FLAG_SETS + CLANG_SETS
STEP_LABELS = ("O2", "v3")            # runtime steps timed for these builds
CALLGRIND_GEN = ("O2", "v3", "O2_nomath") + tuple(label for label, _ in CLANG_SETS)  # valgrind: no AVX-512 (native)
PIN_HIC = ("pin_best", "pin_delassus", "pin_literal")
HIC_KEYS = ["q", "qd", "w_S", "x_des", "xd_des", "xdd_des", "F_des", "s", "K", "D", "c", "K_f", "B_f", "null_gains",
            "mu", "cos_min"]
APP_KEYS = ["q", "qd", "q_d", "qd_d", "qdd_d", "K_p", "K_d"]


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
        for label, opt in FLAG_SETS[:2] + FLAG_SETS[-1:]:
            for src in sorted(gen.glob("*.c")):
                out[f"{src.name} {' '.join(opt)}"] = timed(
                    ["gcc", *WARNINGS, *opt, "-fPIC", "-c", str(src), "-o", f"{tmp}/x.o", f"-I{gen}"])
    return out


# ------------------------------------------------------------------ states
def random_states(ref: ReferenceLaw, model, cfg, K: int, rng, n_null: int) -> tuple[list[dict], list[dict], int]:
    """K random hic_tau input sets (mu = 0: the runtime's exact law), with the LDL pivot of
    J_S B^-1 J_S^T above the runtime's fallback bound (else the runtime would use mu > 0)."""
    n, ctrl_cfg = model.nv, cfg.controller
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    pivot_bound = float(ctrl_cfg["pivot_min"][0])
    hic, rejected = [], 0
    while len(hic) < K:
        kw = dict(q=rng.uniform(lo, hi), qd=rng.normal(0, 1.0, n), w_S=rng.normal(0, 10.0, 6),
                  x_des=np.r_[rng.uniform(-0.5, 0.5, 3), rng.uniform(-3.0, 3.0, 3)], xd_des=rng.normal(0, 0.5, 6),
                  xdd_des=rng.normal(0, 1.0, 6), F_des=rng.normal(0, 10.0, 3), s=rng.uniform(0, 1, 3),
                  K=rng.uniform(0, 2000, 6), D=rng.uniform(0, 100, 6), c=rng.uniform(0, 2, 3),
                  K_f=rng.uniform(0, 5, 3), B_f=rng.uniform(0, 60, 3),
                  null_gains=np.r_[rng.uniform(0, 5, 3), rng.uniform(-0.3, 0.3), rng.uniform(-np.pi, np.pi)][:n_null], mu=0.0,
                  cos_min=float(ctrl_cfg["cos_min"][0]))
        if ref.hic_tau(**kw)["pivot_min"] < pivot_bound:
            rejected += 1
            continue
        hic.append(kw)
    app = [dict(q=rng.uniform(lo, hi), qd=rng.normal(0, 1, n), q_d=rng.uniform(lo, hi), qd_d=rng.normal(0, 1, n),
                qdd_d=rng.normal(0, 2, n), K_p=rng.uniform(0, 1000, n), K_d=rng.uniform(0, 60, n)) for _ in range(K)]
    return hic, app, rejected


def runtime_path(ref: ReferenceLaw, hic: list[dict], ctrl, K_rt: int, rng) -> tuple[np.ndarray, dict]:
    """A smooth periodic 1 kHz joint path (0.5 Hz, 0.1 rad) around a well-conditioned state, with
    w_meas and HIC references (hold the pose, press 5 N on z): rows [q (n), w_meas (6), ref (24)]."""
    scored = [(min(ref.hic_tau(**kw)["pivot_min"], 1.0) * ref.hic_tau(**kw)["cos_theta"], kw) for kw in hic[:64]]
    q_c = max(scored, key=lambda t: t[0])[1]["q"]
    n, t = len(q_c), np.arange(K_rt) * 1e-3
    phase = rng.uniform(0, 2 * np.pi, n)
    q = q_c + 0.1 * np.sin(2 * np.pi * 0.5 * t[:, None] + phase)
    w_meas = 2.0 * np.sin(2 * np.pi * 1.0 * t[:, None] + rng.uniform(0, 2 * np.pi, 6))
    x_des = ctrl.law.forward_kinematics(q=q_c)["x"]
    refs = np.r_[x_des, np.zeros(12), [0.0, 0.0, -5.0], [0.0, 0.0, 1.0]]
    rows = np.hstack([q, w_meas, np.tile(refs, (K_rt, 1))])
    return rows, dict(samples=K_rt, rate_hz=1000, amplitude_rad=0.1, frequency_hz=0.5, q_center=list(map(float, q_c)))


def write_states(path: Path, cfg, n: int, hic, app, rt_rows, gravity_in_law: bool) -> None:
    hdr = np.r_[42.0, n, len(hic), sum(np.size(hic[0][k]) for k in HIC_KEYS), sum(np.size(app[0][k]) for k in APP_KEYS),
                len(rt_rows), float(gravity_in_law), cfg.frames.b_p_ws, b_R_ws(cfg).ravel(),
                [np.size(hic[0][k]) for k in HIC_KEYS]]
    body = [np.concatenate([np.ravel(kw[k]) for k in HIC_KEYS]) for kw in hic]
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
    out = {}
    prims = ROOT / "build" / robot / "primitives"
    with tempfile.TemporaryDirectory(prefix="hicgen-bench-") as tmp:
        warm = [timed([PY, "-m", "hicgen.cli", "generate", "--config", str(config), "--primitives", str(prims),
                       "--out", f"{tmp}/warm{i}"], capture_output=True) for i in range(2)]
        out["warm_s"] = min(warm)
        out["warm_runs_s"] = warm
        out["warm_output_equals_committed"] = _same_tree(Path(f"{tmp}/warm0"), gen)
        if skip_cold:
            out["cold"] = dict(ran=False, reason="--skip-cold")
            prev = previous_cold(out_dir)
            if prev:
                out["cold"]["previous_run"] = prev
            return out
        log("cold make generate: compiling the exporter into a temp dir with build.mk (~1-2 min, ~1.3 GB RAM per unit)")
        exe = f"{tmp}/hicgen-export"
        t_cc = timed(["make", "--no-print-directory", "-f", "hicgen/exporter/build.mk", f"PY={PY}", f"EXPORTER={exe}",
                      f"EXPORTER_OBJDIR={tmp}/obj", exe], capture_output=True)
        t_exp = timed([PY, "-m", "hicgen.cli", "export", "--config", str(config), "--out", f"{tmp}/prims",
                       "--exporter", exe], capture_output=True)
        t_gen = timed([PY, "-m", "hicgen.cli", "generate", "--config", str(config), "--primitives", f"{tmp}/prims",
                       "--out", f"{tmp}/cold"], capture_output=True)
        out["cold"] = dict(ran=True, total_s=t_cc + t_exp + t_gen, exporter_compile_s=t_cc, export_s=t_exp,
                           generate_s=t_gen, output_equals_committed=_same_tree(Path(f"{tmp}/cold"), gen))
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


def adversarial_classes(ref: ReferenceLaw, model, cfg, hic: list[dict], rng, K: int = 32) -> dict[str, list[dict]]:
    """Input classes for the law's worst case (the law alone: the runtime's flush/FTZ is not in it)."""
    base = hic[:K]

    def vary(**changes):
        return [dict(kw, **{k: (v(kw) if callable(v) else v) for k, v in changes.items()}) for kw in base]

    n = model.nv
    sign = lambda kw: np.sign(rng.normal(size=n))  # noqa: E731
    out = {"nominal (bench states)": base,
           "resting arm: qd = 1e-160 (velocity products underflow to denormals)": vary(qd=lambda kw: 1e-160 * sign(kw)),
           "denormal qd = 1e-310": vary(qd=lambda kw: 1e-310 * sign(kw)),
           "denormal q = 1e-310 (arm stretched)": vary(q=lambda kw: 1e-310 * sign(kw), qd=np.zeros(n)),
           "all inputs zero but cos_min": [{k: (np.zeros_like(np.asarray(v, float)) if k != "cos_min" else v)
                                            for k, v in kw.items()} for kw in base],
           "huge q = +-1e300 (libm sin/cos slow path)": vary(q=lambda kw: 1e300 * sign(kw)),
           "huge references = 1e300": vary(x_des=lambda kw: np.full(6, 1e300), F_des=np.full(3, 1e300),
                                          xd_des=np.full(6, 1e300)),
           "denormal w_S and gains = 1e-310": vary(w_S=np.full(6, 1e-310), K=np.full(6, 1e-310), D=np.full(6, 1e-310))}
    # singular: the tool horizontal (cos theta ~ 0, under cos_min) and a near-singular Lambda_S
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    tilted, low_pivot = [], []
    for _ in range(20000):
        if len(tilted) >= K and len(low_pivot) >= K:
            break
        kw = dict(base[len(tilted) % K], q=rng.uniform(lo, hi))
        r = ref.hic_tau(**kw)
        if r["cos_theta"] < 0.2 * float(cfg.controller["cos_min"][0]) and len(tilted) < K:
            tilted.append(kw)
        if r["pivot_min"] < float(cfg.controller["pivot_min"][0]) and len(low_pivot) < K:
            low_pivot.append(kw)
    if tilted:
        out["Euler singular: cos theta < cos_min / 5"] = tilted
    if low_pivot:
        out["near-singular Lambda_S: LDL pivot < pivot_min (runtime: damped law)"] = low_pivot
    return out


def adversarial_times(time_fn: Path, libs: dict[str, Path], prefix: str, classes: dict, batches: int, calls: int) -> dict:
    """Median ns per call of the law on each class, per library, interleaved; ratio worst / nominal."""
    groups, names = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for c, (label, states) in enumerate(classes.items()):
            f = Path(tmp) / f"class{c}.f64"
            write_law_inputs(f, states, HIC_KEYS)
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


def multirate_bench(cfg, prims: Path, time_fn: Path, path_states: list[dict], batches: int, calls: int) -> dict:
    """The multi-rate split (bench/multirate.py): SX sizes, ns per call at -O2, deviation along the 1 kHz path."""
    import multirate

    exact, slow, fast = multirate.functions(cfg, prims)
    so = multirate.build(exact, slow, fast, BUILD / "multirate")
    dev = multirate.deviation(exact, slow, fast, path_states, HIC_KEYS)
    with tempfile.TemporaryDirectory() as tmp:
        law, sl, fa = Path(tmp) / "law.f64", Path(tmp) / "slow.f64", Path(tmp) / "fast.f64"
        write_law_inputs(law, path_states, HIC_KEYS)
        write_law_inputs(sl, path_states, ["q", "mu"])
        facs = [dict(kw, factors=np.array(slow(kw["q"], kw["mu"])).ravel()) for kw in path_states]
        write_law_inputs(fa, facs, HIC_KEYS + ["factors"])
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
    """hic_tau inputs along the runtime path (q, qd = backward difference, the rest from one bench state, mu = 0)."""
    q = rt_rows[:count + 1, :n]
    return [dict(kw0, q=q[t + 1], qd=(q[t + 1] - q[t]) / dt, mu=0.0) for t in range(count)]


# ------------------------------------------------------------------ main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="hicgen/robots/lwr4plus/robot.toml")
    ap.add_argument("--out", default="out/bench", help="results go to OUT/<robot>/")
    ap.add_argument("--gen", default=None, help="generated folder (default generated/<robot>, else build/<robot>/generated)")
    ap.add_argument("--skip-cold", action="store_true", help="skip the cold `make generate` (exporter compile)")
    ap.add_argument("--states", type=int, default=256, help="random law states (the harness rotates through them)")
    ap.add_argument("--batches", type=int, default=1000, help="timed rounds (each candidate one batch per round)")
    ap.add_argument("--calls", type=int, default=256, help="calls per batch")
    ap.add_argument("--py-rounds", type=int, default=40)
    ap.add_argument("--sim-seconds", type=float, default=3.0)
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    config = (ROOT / args.config).resolve() if not Path(args.config).is_absolute() else Path(args.config)
    BUILD.mkdir(parents=True, exist_ok=True)
    cfg = load_robot_config(config)
    model = load_model(cfg)
    out = (Path(args.out) if Path(args.out).is_absolute() else ROOT / args.out) / cfg.name
    out.mkdir(parents=True, exist_ok=True)
    prims = ROOT / "build" / cfg.name / "primitives"
    gen = Path(args.gen) if args.gen else ROOT / "generated" / cfg.name
    if not args.gen and not (gen / "manifest.json").is_file():  # a robot that is not shipped: generated here, each run
        from hicgen.codegen.generate import generate

        gen = ROOT / "build" / cfg.name / "generated"
        log(f"{cfg.name} has no generated/{cfg.name}: generating into {gen.relative_to(ROOT)}")
        generate(cfg, prims, gen)
    manifest = json.loads((gen / "manifest.json").read_text())
    P = manifest["prefix"]
    info = dict(date=datetime.datetime.now().astimezone().isoformat(timespec="seconds"), machine=machine(),
                robot=cfg.name, n=cfg.n, gravity_in_law=manifest["gravity_in_law"], generated=str(gen.relative_to(ROOT)),
                flag_sets={label: " ".join((COMPILER.get(label, "gcc"),) + opt) for label, opt in FLAG_SETS})
    log(f"{info['machine']['cpu']}, {info['machine']['cores']} cores, load {info['machine']['loadavg_at_start']}")

    # builds
    libs = {label: build_library(gen, BUILD / cfg.name / f"gen-{label}", f"hicgen_{P}", opt, cc=COMPILER.get(label, "gcc"))
            for label, opt in FLAG_SETS}
    so_o2 = libs["O2"]
    pin_so, pin_compile_s = build_pin_baseline()
    harness = build_harness()
    time_fn = build_time_fn()

    # states
    rng = np.random.default_rng(2024)
    ref = ReferenceLaw(cfg, gravity_in_law=manifest["gravity_in_law"])
    ctrl = load_controller(gen, lib_dir=BUILD / cfg.name / "gen-O2")
    spec = {i["name"]: i["rows"] * i["cols"] for i in manifest["functions"]["hic_tau"]["inputs"]}
    if list(spec) != HIC_KEYS or [i["name"] for i in manifest["functions"]["approach_tau"]["inputs"]] != APP_KEYS:
        raise SystemExit(f"bench: the generated law's inputs changed ({list(spec)}); update bench/run.py and the baselines")
    hic, app, rejected = random_states(ref, model, cfg, args.states, rng, spec["null_gains"])
    rt_rows, path_info = runtime_path(ref, hic, ctrl, 2000, rng)
    states = BUILD / cfg.name / "states.f64"
    write_states(states, cfg, cfg.n, hic, app, rt_rows, manifest["gravity_in_law"])

    # generated vs the Python reference (a few states, through the compiled library)
    def rel(a, b):
        return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300))

    outs = ("tau", "x", "xd", "a_cmd", "ws_F", "pivot_min", "cos_theta", "cos_theta_L5")
    tau_dev, all_dev, conds = [], [], []
    for kw in hic:
        g, r = ctrl.law.hic_tau(**kw), ref.hic_tau(**kw)
        tau_dev.append(rel(g["tau"], r["tau"]))
        all_dev.append(max(rel(g[k], r[k]) for k in outs))
        conds.append(float(np.linalg.cond(r["Lambda_S"])))
    conds = np.array(conds)
    app_dev = max(rel(ctrl.law.approach_tau(**akw)["tau"], ref.approach_tau(**akw)) for akw in app)
    ref_dev = dict(dev_summary(tau_dev, conds), per_state=dict(tau_rel_dev=[float(f"{x:.3e}") for x in tau_dev],
                                                               cond_Lambda_S=[float(f"{x:.4e}") for x in conds]),
                   all_outputs_max=float(max(all_dev)), approach_tau_max=float(app_dev),
                   cond_Lambda_S_median=float(np.median(conds)), cond_Lambda_S_max=float(conds.max()))

    # C / C++ candidates, interleaved
    frames = cfg.frames
    arm = BUILD / cfg.name / "arm.urdf"  # the arm up to S: B and C q̇ of the HIC law (docs/law.md, "The payload is environment")
    arm.write_text(arm_urdf(cfg))
    genlist = ",".join(f"{label}={so}" for label, so in libs.items())
    hargs = [str(harness), str(states), str(BUILD / cfg.name / "harness.json"), str(args.batches), str(args.calls), P,
             genlist, ",".join(STEP_LABELS), str(pin_so), str(cfg.urdf), str(arm), frames.sensor, frames.end_effector,
             frames.null_space_position, frames.null_space_attitude]
    log(f"timing C/C++ candidates: {args.batches} interleaved rounds x {args.calls} calls, {args.states} states")
    subprocess.run(hargs, check=True)
    hj = json.loads((BUILD / cfg.name / "harness.json").read_text())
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
    log("callgrind: instructions per call")
    ir = {}
    for c in [f"gen_{label}" for label in CALLGRIND_GEN] + list(PIN_HIC):
        label = c[4:] if c.startswith("gen_") else "O2"
        try:
            ir[c] = callgrind_ir(hargs, c, f"{label}={libs[label]}")
        except subprocess.CalledProcessError as exc:
            ir[c] = None
            log(f"callgrind {c} failed: {exc}")
    import sx_profile

    prof = {src: sx_profile.hic_blocks(cfg, prims, source=src) for src in ("chain", "pinocchio")}

    # the law over adversarial inputs; the multi-rate option
    log("the law's time over adversarial inputs")
    adv = adversarial_times(time_fn, {label: libs[label] for label in STEP_LABELS}, P,
                            adversarial_classes(ref, model, cfg, hic, rng), batches=200, calls=32)
    log("multi-rate option (B and the Lambda_S factorization every k steps)")
    mr = multirate_bench(cfg, prims, time_fn, path_law_states(rt_rows, hic[0], cfg.n), batches=200, calls=64)
    log("issue 11's levers one at a time (SX ops, callgrind, ns, deviation)")
    import levers

    lev = levers.measure(cfg, prims, ref, hic[:64], HIC_KEYS, time_fn, BUILD / cfg.name / "levers")

    # Python side, interleaved
    log("timing Python-side candidates")
    import casadi as ca

    f_hic = ca.Function.load(str(gen / "law" / "hic_tau.casadi"))
    f_app = ca.Function.load(str(gen / "law" / "approach_tau.casadi"))
    kw0, akw0 = hic[0], app[0]
    hic_args = [np.asarray(kw0[k], float).reshape(-1) for k in HIC_KEYS]
    app_args = [np.asarray(akw0[k], float).reshape(-1) for k in APP_KEYS]
    rt = ctrl.runtime()
    row = rt_rows[0]
    n = cfg.n
    rt_q, rt_w, rt_ref = row[:n], row[n:n + 6], row[n + 6:]
    pyc = python_bench({
        "reference_hic": lambda: ref.hic_tau(**kw0),
        "casadi_vm_hic": lambda: f_hic.call(hic_args),
        "ctypes_law_hic": lambda: ctrl.law.hic_tau(**kw0),
        "ctypes_step_hic": lambda: rt.step_hic(rt_q, rt_w, rt_ref[:6], rt_ref[6:12], rt_ref[12:18], rt_ref[18:21], rt_ref[21:24]),
        "reference_approach": lambda: ref.approach_tau(**akw0),
        "casadi_vm_approach": lambda: f_app.call(app_args),
        "ctypes_law_approach": lambda: ctrl.law.approach_tau(**akw0),
    }, args.py_rounds)
    casadi_dev = rel(np.array(f_hic.call(hic_args)[0]).ravel(), ctrl.law.hic_tau(**kw0)["tau"])

    # closed loop
    try:
        import closed_loop

        log(f"closed loop: MuJoCo twin, {args.sim_seconds} s at 1 kHz")
        loop = closed_loop.run(cfg, ctrl, args.sim_seconds)
    except Exception as exc:  # the twin of another robot may not build: report, don't die
        loop = dict(measured=False, reason=f"{type(exc).__name__}: {exc}")
    try:
        log(f"closed loop in plain C (bench/plain_loop.c): {max(10.0, args.sim_seconds)} s at 1 kHz")
        plain = closed_loop.plain_c(cfg, ctrl, gen, BUILD / cfg.name / "gen-O2", BUILD / cfg.name / "plain_loop",
                                    max(10.0, args.sim_seconds))
    except Exception as exc:
        plain = dict(measured=False, reason=f"{type(exc).__name__}: {exc}")

    # compile and generate times (the heavy exporter compile last, alone)
    log("gcc compile times of the generated sources")
    cc = gcc_compile_times(gen)
    log("make generate wall times")
    gt = generate_times(config, cfg.name, args.skip_cold, gen, out)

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
        | {"pin_literal/gen_O2": paired(H, "pin_literal", "gen_O2")},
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
                                     law_approach=pyc["ctypes_law_approach"]["median_ns"] - med(A, "gen_O2")),
        sx_instructions={k: dict(n_instructions=v["n_instructions"], before_cse=v["n_instructions_before_cse"])
                         for k, v in manifest["functions"].items()},
        callgrind_instructions_per_call=ir,
        sx_profile=prof["chain"],
        sx_profile_pinocchio_primitives=prof["pinocchio"],
        adversarial=adv,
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
                     rel_dev_le_1e_10_cond_le_1e6=ref_dev["max_cond_le_1e6"] is not None
                     and ref_dev["max_cond_le_1e6"] <= 1e-10,
                     rel_dev_le_1e_12=ref_dev["max"] <= 1e-12,
                     rel_dev_le_1e_12_well_conditioned=ref_dev["max_well_conditioned"] is not None
                     and ref_dev["max_well_conditioned"] <= 1e-12),
        bench_wall_s=time.perf_counter() - t_start,
    )
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    import report

    table = report.table(result)
    (out / "table.md").write_text(table)
    report.update_readme(BENCH / "README.md", table, cfg.name)
    print(table)
    log(f"wrote {out / 'bench.json'}, {out / 'table.md'} and the {cfg.name} results section of bench/README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())

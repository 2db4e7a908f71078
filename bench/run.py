"""`make bench`: the generated controller against Pinocchio C++, pin + numpy and casadi, side by side.

    .venv/bin/python bench/run.py --config hicgen/robots/lwr4plus/robot.toml --out out/bench [--skip-cold]

Steps (see bench/README.md): build the generated library at -O2 (the default build) and at
-O3 -march=native, the Pinocchio C++ baselines (-O3, built once into build/bench/ and reused while
their source and flags are unchanged) and the C harness; draw random law states; the harness checks
every C/C++ candidate against the generated -O2 law and times them interleaved; then the Python-side
candidates (interleaved too), a callgrind instruction count, the SX profile block by block, gcc
compile times, `make generate` wall times (warm; cold = exporter compile + export + generate), and
closed-loop throughput in the MuJoCo twin. Writes out/bench/bench.json, out/bench/table.md and the
results section of bench/README.md, and prints the table. Benchmarks report; nothing here fails on a
number.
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


def pin_baseline_cmd(out: Path) -> list[str]:
    """The exporter's recipe with -O3 -DNDEBUG, shared, and without casadi (double scalar only)."""
    cxx, ld = exporter_flags()
    cxx = [("-O3" if f.startswith("-O") else f) for f in cxx if "casadi" not in f]
    ld = [f for f in ld if "casadi" not in f]
    return ["g++", *cxx, "-DNDEBUG", "-fPIC", "-shared", "-o", str(out), str(BENCH / "pinocchio_baseline.cpp"), *ld]


def build_pin_baseline() -> tuple[Path, float | None]:
    """build/bench/libpinbaseline.so, rebuilt only when the source or the command changed."""
    so, stamp = BUILD / "libpinbaseline.so", BUILD / "libpinbaseline.cmd"
    cmd = pin_baseline_cmd(Path(str(so) + ".tmp"))
    src = BENCH / "pinocchio_baseline.cpp"
    if so.exists() and stamp.exists() and stamp.read_text() == " ".join(cmd) and so.stat().st_mtime >= src.stat().st_mtime:
        return so, None
    log("compiling the Pinocchio C++ baselines (-O3; once, ~2-3 min, ~3 GB RAM)")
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
        for label, opt in (("O2", ("-O2",)), ("native", NATIVE)):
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
    return dict(max=float(dev.max()), median=float(np.median(dev)), frac_le_1e_12=float(np.mean(dev <= 1e-12)),
                max_well_conditioned=float(dev[good].max()) if good.any() else None, n_well_conditioned=int(good.sum()),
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


def callgrind_ir(harness: list[str], cand: str, calls=(2000, 12000)) -> float | None:
    """x86 instructions per call of one candidate: callgrind total Ir difference between two runs
    (the native build is left out: valgrind has no AVX-512)."""
    if not shutil.which("valgrind"):
        return None
    harness = list(harness)
    harness[7] = "-"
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
def generate_times(config: Path, robot: str, skip_cold: bool) -> dict:
    try:
        return _generate_times(config, robot, skip_cold)
    except subprocess.CalledProcessError as exc:  # the tree is edited concurrently: report, don't die
        err = (exc.stderr or b"").decode(errors="replace").strip().splitlines()[-1:] if exc.stderr else []
        return dict(failed=f"{' '.join(map(str, exc.cmd[:4]))}...: exit {exc.returncode} {err}")


def _generate_times(config: Path, robot: str, skip_cold: bool) -> dict:
    out = {}
    prims = ROOT / "build" / robot / "primitives"
    with tempfile.TemporaryDirectory(prefix="hicgen-bench-") as tmp:
        warm = [timed([PY, "-m", "hicgen.cli", "generate", "--config", str(config), "--primitives", str(prims),
                       "--out", f"{tmp}/warm{i}"], capture_output=True) for i in range(2)]
        out["warm_s"] = min(warm)
        out["warm_runs_s"] = warm
        out["warm_output_equals_committed"] = _same_tree(Path(f"{tmp}/warm0"), ROOT / "generated" / robot)
        if skip_cold:
            out["cold"] = dict(ran=False, reason="--skip-cold")
            prev = previous_cold()
            if prev:
                out["cold"]["previous_run"] = prev
            return out
        log("cold make generate: compiling the exporter into a temp dir (~2-3 min, ~4.4 GB RAM)")
        cxx, ld = exporter_flags()
        exe = f"{tmp}/hicgen-export"
        t_cc = timed(["g++", *cxx, "-o", exe, "hicgen/exporter/export.cpp", *ld])
        t_exp = timed([PY, "-m", "hicgen.cli", "export", "--config", str(config), "--out", f"{tmp}/prims",
                       "--exporter", exe], capture_output=True)
        t_gen = timed([PY, "-m", "hicgen.cli", "generate", "--config", str(config), "--primitives", f"{tmp}/prims",
                       "--out", f"{tmp}/cold"], capture_output=True)
        out["cold"] = dict(ran=True, total_s=t_cc + t_exp + t_gen, exporter_compile_s=t_cc, export_s=t_exp,
                           generate_s=t_gen, output_equals_committed=_same_tree(Path(f"{tmp}/cold"),
                                                                                ROOT / "generated" / robot))
    return out


def previous_cold() -> dict | None:
    """The last measured cold figure (out/bench/bench.json), shown, labelled with its date, when skipped."""
    try:
        prev = json.loads((ROOT / "out" / "bench" / "bench.json").read_text())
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


# ------------------------------------------------------------------ main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="hicgen/robots/lwr4plus/robot.toml")
    ap.add_argument("--out", default="out/bench")
    ap.add_argument("--skip-cold", action="store_true", help="skip the cold `make generate` (exporter compile)")
    ap.add_argument("--states", type=int, default=256, help="random law states (the harness rotates through them)")
    ap.add_argument("--batches", type=int, default=1000, help="timed rounds (each candidate one batch per round)")
    ap.add_argument("--calls", type=int, default=256, help="calls per batch")
    ap.add_argument("--py-rounds", type=int, default=40)
    ap.add_argument("--sim-seconds", type=float, default=3.0)
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    config = (ROOT / args.config).resolve() if not Path(args.config).is_absolute() else Path(args.config)
    out = (ROOT / args.out) if not Path(args.out).is_absolute() else Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    BUILD.mkdir(parents=True, exist_ok=True)
    cfg = load_robot_config(config)
    model = load_model(cfg)
    gen = ROOT / "generated" / cfg.name
    manifest = json.loads((gen / "manifest.json").read_text())
    P = manifest["prefix"]
    info = dict(date=datetime.datetime.now().astimezone().isoformat(timespec="seconds"), machine=machine(),
                robot=cfg.name, n=cfg.n, gravity_in_law=manifest["gravity_in_law"])
    log(f"{info['machine']['cpu']}, {info['machine']['cores']} cores, load {info['machine']['loadavg_at_start']}")

    # builds
    so_o2 = build_library(gen, BUILD / "gen-O2", f"hicgen_{P}", ("-O2",))
    so_nat = build_library(gen, BUILD / "gen-native", f"hicgen_{P}", NATIVE)
    pin_so, pin_compile_s = build_pin_baseline()
    harness = build_harness()

    # states
    rng = np.random.default_rng(2024)
    ref = ReferenceLaw(cfg, gravity_in_law=manifest["gravity_in_law"])
    ctrl = load_controller(gen, lib_dir=BUILD / "gen-O2")
    spec = {i["name"]: i["rows"] * i["cols"] for i in manifest["functions"]["hic_tau"]["inputs"]}
    if list(spec) != HIC_KEYS or [i["name"] for i in manifest["functions"]["approach_tau"]["inputs"]] != APP_KEYS:
        raise SystemExit(f"bench: the generated law's inputs changed ({list(spec)}); update bench/run.py and the baselines")
    hic, app, rejected = random_states(ref, model, cfg, args.states, rng, spec["null_gains"])
    rt_rows, path_info = runtime_path(ref, hic, ctrl, 2000, rng)
    states = BUILD / "states.f64"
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
    arm = BUILD / "arm.urdf"  # the arm up to S: B and C q̇ of the HIC law (docs/law.md, "The payload is environment")
    arm.write_text(arm_urdf(cfg))
    hargs = [str(harness), str(states), str(BUILD / "harness.json"), str(args.batches), str(args.calls), P, str(so_o2),
             str(so_nat), str(pin_so), str(cfg.urdf), str(arm), frames.sensor, frames.end_effector, frames.null_space_position,
             frames.null_space_attitude]
    log(f"timing C/C++ candidates: {args.batches} interleaved rounds x {args.calls} calls, {args.states} states")
    subprocess.run(hargs, check=True)
    hj = json.loads((BUILD / "harness.json").read_text())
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

    # instruction counts (callgrind), SX profile
    log("callgrind: instructions per call")
    ir = {}
    for c in ("gen_O2", "pin_best", "pin_literal"):
        try:
            ir[c] = callgrind_ir(hargs, c)
        except subprocess.CalledProcessError as exc:
            ir[c] = None
            log(f"callgrind {c} failed: {exc}")
    import sx_profile

    prof = sx_profile.hic_blocks(cfg, ROOT / "build" / cfg.name / "primitives")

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
    except ImportError as exc:
        loop = dict(measured=False, reason=f"MuJoCo twin not importable: {exc}")

    # compile and generate times (the heavy exporter compile last, alone)
    log("gcc compile times of the generated sources")
    cc = gcc_compile_times(gen)
    log("make generate wall times")
    gt = generate_times(config, cfg.name, args.skip_cold)

    # ---------------------------------------------------------------- results
    H, A = "hic_law", "approach_law"
    best = min(("pin_best", "pin_literal"), key=lambda c: med(H, c))
    result = dict(
        info,
        generated_ns_per_step=med(H, "gen_O2"),
        speedup_vs_pinocchio_cpp=med(H, best) / med(H, "gen_O2"),
        generated_native_ns_per_step=med(H, "gen_native"),
        pinocchio_cpp_ns_per_step=med(H, best),
        pinocchio_cpp_best_baseline=best,
        pinocchio_cpp_literal_ns_per_step=med(H, "pin_literal"),
        speedup_vs_pinocchio_cpp_native=med(H, best) / med(H, "gen_native"),
        speedup_vs_pinocchio_cpp_literal=med(H, "pin_literal") / med(H, "gen_O2"),
        speedup_paired_median={f"{a}/{b}": paired(H, a, b) for a, b in
                               (("pin_best", "gen_O2"), ("pin_literal", "gen_O2"), ("pin_best", "gen_native"))},
        approach=dict(generated_ns_per_step=med(A, "gen_O2"), generated_native_ns_per_step=med(A, "gen_native"),
                      pinocchio_rnea_ns=med(A, "pin_rnea"), pinocchio_crba_rnea_ns=med(A, "pin_crba"),
                      speedup_vs_pinocchio_rnea=med(A, "pin_rnea") / med(A, "gen_O2"),
                      speedup_vs_pinocchio_crba_rnea=med(A, "pin_crba") / med(A, "gen_O2"),
                      speedup_paired_median={f"{a}/gen_O2": paired(A, a, "gen_O2") for a in ("pin_rnea", "pin_crba")}),
        runtime_step_hic_ns=med("hic_step", "gen_O2_step"), runtime_step_hic_native_ns=med("hic_step", "gen_native_step"),
        runtime_step_approach_ns=med("approach_step", "gen_O2_step"),
        runtime_step_approach_native_ns=med("approach_step", "gen_native_step"),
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
        sx_profile=prof,
        gcc_compile_s=cc,
        pinocchio_baseline_compile_s=pin_compile_s,
        make_generate=gt,
        closed_loop=loop,
        targets=dict(generated_ns_le_600=med(H, "gen_O2") <= 600.0, speedup_ge_5=med(H, best) / med(H, "gen_O2") >= 5.0,
                     rel_dev_le_1e_12=ref_dev["max"] <= 1e-12,
                     rel_dev_le_1e_12_well_conditioned=ref_dev["max_well_conditioned"] is not None
                     and ref_dev["max_well_conditioned"] <= 1e-12),
        bench_wall_s=time.perf_counter() - t_start,
    )
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    import report

    table = report.table(result)
    (out / "table.md").write_text(table)
    report.update_readme(BENCH / "README.md", table)
    print(table)
    log(f"wrote {out / 'bench.json'}, {out / 'table.md'} and the results section of bench/README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The printed / README table of `make bench`, from bench.json's dict."""

from __future__ import annotations

import re
from pathlib import Path

BEGIN, END = "<!-- bench:results:begin -->", "<!-- bench:results:end -->"

# hic_tau of 4ba75ee (the law before issue 11's work), from its bench run of 2026-12-13 (same machine kind):
# SX operations per block (Pinocchio primitives), 9199 x86 instructions per call, 1.089 µs at -O2, 3.94x.
BEFORE = dict(date="2026-12-13", commit="4ba75ee", total_ops=3226, sx_instructions=3457, callgrind=9199, ns=1089.0,
              speedup=3.94, blocks={
                  "frame poses E, S, L4, L5 (forward kinematics)": 156,
                  "Jacobians J_S, J_L4 (v rows), J_L5 (w rows)": 143,
                  "drift Jdot_E qd (classical acceleration)": 268,
                  "C(q, qd) qd of the arm (RNEA)": 681,
                  "B(q) of the arm (CRBA)": 524,
                  "operational state: Euler ZYX, T, x, xd, Jdot_A qd": 165,  # then with A^-1 formed
                  "outer loop a_cmd (HIC)": 75,
                  "null space gamma_0 (elbow)": 141,
                  "LDL^T of B (7x7)": 197,
                  "Y = L_B^-1 J_S^T (forward substitution, 6 columns)": 215,
                  "J_S B^-1 J_S^T = Y^T D_B^-1 Y (upper triangle)": 285,  # then: + mu I, mu an input
                  "LDL^T of Lambda_S^-1 (6x6), short pivots raised, + pivot_min": 125,  # then: exact, the only one
                  "rhs, 6x6 solve, tau = h + gamma_0 + J_S^T (w_S + wrench)": 300,
                  "(correction: intermediates exposed for this profile only)": -49})


def _us(ns):
    return f"{ns / 1000:.3f}" if ns < 1e4 else f"{ns / 1000:.1f}"


def _row(cells):
    return "| " + " | ".join(str(c) for c in cells) + " |"


def table(r: dict) -> str:
    m, h, d = r["machine"], r["harness"]["candidates"], r["deviation"]
    best = r["pinocchio_cpp_ns_per_step"]
    app_best = r["approach"]["pinocchio_rnea_ns"]
    py = r["python"]
    flags = r["flag_sets"]
    robot = r["robot"]
    L = [f"### hicgen bench: {robot} ({r['n']} joints), {r['date']}", "",
         f"Machine: {m['cpu']}, {m['cores']} cores, {m['mem_mib']} MiB, hypervisor {m['hypervisor']}, Linux {m['kernel']}; "
         f"gcc {m['gcc']}, Python {m['python']}, pinocchio {m['pinocchio']}, casadi {m['casadi']}, numpy {m['numpy']}; "
         f"load average at start {m['loadavg_at_start']} (shared machine). Law: `{r['generated']}` "
         f"(null-space task {r.get('null_task')}, G {'in' if r['gravity_in_law'] else 'not in'} the law).", "",
         f"C/C++: {r['harness']['batches']} interleaved rounds x {r['harness']['calls_per_batch']} calls on "
         f"{r['harness']['states']} random states (the LDL pivot of J_S B^-1 J_S^T >= pivot_bound: the exact law); "
         "per-call time of each batch, "
         "median [min, max] over batches. Python: interleaved rounds of ~4 ms batches. Generated library builds: "
         + ", ".join(f"`{k}` = {v}" for k, v in flags.items()) + f" (`O2` is the default build).", ""]

    def dev(key, out="tau"):
        v = d["max_rel_vs_generated"].get(key)
        return "-" if not v else f"{v[out]:.1e}"

    ir = r["callgrind_instructions_per_call"]

    def irs(name):
        v = ir.get(name)
        return f"{v:.0f}" if v else "-"

    L += [_row(["HIC step (law hic_tau)", "median µs", "min µs", "max µs", "best Pinocchio C++ / this",
                "x86 instr. per call", "max rel dev of tau vs generated O2"]), _row(["---"] * 7)]
    rows = [(f"generated, {label} ({flags[label]})", f"hic_law/gen_{label}", f"gen_{label}") for label in flags]
    rows += [("Pinocchio C++ -O3, best (crba + LLT, same structure)", "hic_law/pin_best", "pin_best"),
             ("Pinocchio C++ -O3, Delassus (OSIM recursion) + ABA", "hic_law/pin_delassus", "pin_delassus"),
             ("Pinocchio C++ -O3, literal (computeMinverse + 6x6 inverses)", "hic_law/pin_literal", "pin_literal")]
    rows += [(f"runtime {robot}_step_hic, {label} (F/T comp., checks, limits)", f"hic_step/gen_{label}_step", None)
             for label in r["runtime_step_hic_ns"]]
    for label, key, irk in rows:
        c = h[key]
        L.append(_row([label, _us(c["median_ns"]), _us(c["min_ns"]), _us(c["max_ns"]), f"{best / c['median_ns']:.2f}x",
                       irs(irk) if irk else "-", dev(key)]))
    for label, key in (("pin + numpy reference (Python)", "reference_hic"), ("casadi VM, Function.call (Python)", "casadi_vm_hic"),
                       ("Python: ctrl.law.hic_tau (ctypes, C -O2)", "ctypes_law_hic"),
                       ("Python: runtime().step_hic (ctypes, C -O2)", "ctypes_step_hic"),
                       ("Python: runtime().fast().hic() (bound buffers, C -O2)", "fast_step_hic")):
        c = py[key]
        L.append(_row([label, _us(c["median_ns"]), _us(c["min_ns"]), _us(c["max_ns"]), f"{best / c['median_ns']:.3f}x", "-",
                       f"{d['generated_vs_python_reference']['max']:.1e} (generated vs this)" if key == "reference_hic"
                       else (f"{d['casadi_vm_vs_generated_tau']:.1e}" if key == "casadi_vm_hic" else "-")]))
    ov = r["python_call_overhead_ns"]
    L += ["", f"Best Pinocchio C++ baseline: `{r['pinocchio_cpp_best_baseline']}` (the fastest of "
              + ", ".join(f"{k} {_us(v)} µs" for k, v in r["pinocchio_cpp_ns_by_candidate"].items()) + "). "
              f"Python-side cost of one call into the imported controller (ctypes time minus C time): "
              f"law hic_tau {_us(ov['law_hic'])} µs, runtime step_hic {_us(ov['step_hic'])} µs, "
              f"FastStep.hic {_us(ov['fast_step_hic'])} µs, "
              f"law approach_tau {_us(ov['law_approach'])} µs.", ""]

    L += [_row(["Approach step (law approach_tau)", "median µs", "min µs", "max µs", "Pinocchio rnea / this", "max rel dev vs generated O2"]),
          _row(["---"] * 6)]
    arows = [(f"generated, {label}", f"approach_law/gen_{label}") for label in flags]
    arows += [("Pinocchio C++ -O3, rnea(q, qd, a) (best, O(n))", "approach_law/pin_rnea"),
              ("Pinocchio C++ -O3, crba + rnea (the generated algorithm)", "approach_law/pin_crba")]
    arows += [(f"runtime {robot}_step_approach, {label} (quintic, checks, limits)", f"approach_step/gen_{label}_step")
              for label in r["runtime_step_approach_ns"]]
    for label, key in arows:
        c = h[key]
        L.append(_row([label, _us(c["median_ns"]), _us(c["min_ns"]), _us(c["max_ns"]), f"{app_best / c['median_ns']:.2f}x",
                       dev(key)]))
    for label, key in (("pin + numpy reference (Python)", "reference_approach"), ("casadi VM (Python)", "casadi_vm_approach"),
                       ("Python: ctrl.law.approach_tau (ctypes)", "ctypes_law_approach")):
        c = py[key]
        L.append(_row([label, _us(c["median_ns"]), _us(c["min_ns"]), _us(c["max_ns"]), f"{app_best / c['median_ns']:.3f}x", "-"]))

    sp = r["speedup_paired_median"]
    b = r["pinocchio_cpp_best_baseline"]
    L += ["", f"**Ratios** (medians of the same run; in brackets the median of per-round ratios): best Pinocchio C++ ({b}) / "
              + "; ".join(f"generated {label} = **{r['speedup_vs_pinocchio_cpp_by_flags'][label]:.2f}x** [{sp[f'{b}/gen_{label}']:.2f}x]"
                          for label in flags)
              + f"; literal / generated O2 = {r['speedup_vs_pinocchio_cpp_literal']:.2f}x [{sp['pin_literal/gen_O2']:.2f}x]. "
              + (f"Each Pinocchio candidate, paired, against the default build O2 / its generic body O2_generic: "
                 + "; ".join(f"{c} {sp[f'{c}/gen_O2']:.2f}x / {sp[f'{c}/gen_O2_generic']:.2f}x"
                             for c in r["pinocchio_cpp_ns_by_candidate"] if f"{c}/gen_O2_generic" in sp) + ". "
                 if "gen_O2_generic" in str(sp) else "")
              + f"Approach: rnea / generated = {r['approach']['speedup_vs_pinocchio_rnea']:.2f}x, "
              f"crba + rnea / generated = {r['approach']['speedup_vs_pinocchio_crba_rnea']:.2f}x.", ""]

    rd = d["generated_vs_python_reference"]
    per = d["tau_vs_generated_per_state"]

    def fmt(x):
        return "-" if x is None else f"{x:.1e}"

    L += [f"Relative deviation of tau, ||a − b|| / ||b||, over the {rd['states']} benchmark states "
          f"(cond(Λ_S) median {rd['cond_Lambda_S_median']:.0f}, max {rd['cond_Lambda_S_max']:.1e}; "
          f"{rd['n_well_conditioned']} states with cond(Λ_S) <= {d['well_conditioned_bound']:.0e}, {rd['n_cond_le_1e6']} <= 1e6):", "",
          _row(["deviation of tau", "max", "median", "share <= 1e-12", f"max, cond(Λ_S) <= {d['well_conditioned_bound']:.0e}",
                "max, cond(Λ_S) <= 1e6", "max of dev / (cond(Λ_S) eps)"]),
          _row(["---"] * 7)]
    devrows = [("generated O2 vs Python reference", rd)] + [(f"{c} vs generated O2", per[f"hic_law/{c}"])
                                                             for c in ("pin_best", "pin_delassus", "pin_literal")]
    devrows += [(f"generated {label} vs generated O2", per[f"hic_law/gen_{label}"]) for label in flags if label != "O2"]
    for label, v in devrows:
        L.append(_row([label, fmt(v["max"]), fmt(v["median"]), f"{100 * v['frac_le_1e_12']:.0f}%", fmt(v["max_well_conditioned"]),
                       fmt(v["max_cond_le_1e6"]), f"{v['max_over_cond_eps']:.2f}"]))
    allmax = max(v for c in d["max_rel_vs_generated"].values() if c for v in c.values())
    ident = [label for label in flags if label != "O2"
             and max(d["max_rel_vs_generated"][f"hic_law/gen_{label}"].values()) == 0.0]
    L += ["", f"All hic_tau outputs, generated vs reference: max {rd['all_outputs_max']:.1e}; approach_tau {rd['approach_tau_max']:.1e}; "
          f"any output of any C/C++ candidate vs generated O2: max {allmax:.1e}. Builds bit-identical to O2 on every output "
          f"and state: {', '.join(ident) if ident else 'none'}.", ""]

    sx = r["sx_instructions"]
    L += [_row(["Counts", "hic_tau", "approach_tau", "ft_wrench", "forward_kinematics"]), _row(["---"] * 5),
          _row(["SX instructions (after cse; before)"] + [f"{sx[k]['n_instructions']} ({sx[k]['before_cse']})"
                                                       for k in ("hic_tau", "approach_tau", "ft_wrench", "forward_kinematics")]),
          "", "x86 instructions per HIC call (callgrind): " + ", ".join(
              f"{k} {v:.0f}" if v else f"{k} n/a" for k, v in ir.items()) + ".", ""]

    L += _levers(r) + _adversarial(r) + _runtime_worst(r) + _multirate(r)

    cc = r["gcc_compile_s"]
    gt = r["make_generate"]
    if "failed" in gt:
        gt = dict(warm_s=float("nan"), warm_output_equals_committed=gt["failed"], cold=dict(ran=False, reason=gt["failed"]))
    cold = gt["cold"]
    if not cold.get("ran") and cold.get("previous_run"):
        pr = cold["previous_run"]
        cold = dict(pr, ran=True, note=f" [not re-run ({cold['reason']}); measured {pr['date']}]")
    cold_s = (f"{cold['total_s']:.1f} s (exporter compile {cold['exporter_compile_s']:.1f} s + export and generate "
              f"{cold['export_and_generate_s']:.1f} s; output identical to {r['generated']}: {cold['output_equals_committed']})"
              f"{cold.get('note', '')}" if cold.get("ran") and "export_and_generate_s" in cold
              else f"not run ({cold.get('reason')})")
    L += ["**Build**: gcc -c of the generated sources: " + ", ".join(f"{k} {v:.2f} s" for k, v in cc.items()) + ". "
          f"`make generate` warm {gt['warm_s']:.1f} s (output identical to {r['generated']}: {gt['warm_output_equals_committed']}); "
          f"cold {cold_s}." + (f" Pinocchio baseline compile {r['pinocchio_baseline_compile_s']:.0f} s."
                               if r.get("pinocchio_baseline_compile_s") else ""), ""]

    lp = r["closed_loop"]
    if lp.get("measured"):
        ps = lp["per_step_us"]
        L += [f"**Closed loop** (hicgen.sim.plant.TwinPlant at 1 kHz, the runtime through Runtime.fast(), no logging, "
              f"{lp['simulated_s']:.0f} s): **{lp['sim_s_per_wall_s']:.1f} simulated s per wall s**; per step "
              f"{ps['total']:.1f} µs = plant.read {ps['plant_read']:.1f} + step_hic {ps['controller_fast_step']:.1f} + "
              f"plant.apply {ps['plant_apply']:.1f} + plant.step (physics) {ps['plant_step']:.1f} + loop {ps['loop_other']:.1f}. "
              f"Scenario: {lp['scenario']}; status bits seen {lp['status_bits']}, final ws_F {[round(x, 2) for x in lp['final_ws_F']]} N.", ""]
        fz = lp.get("fused", {})
        if fz.get("measured"):
            fs = fz["per_step_us"]
            L += [f"**Closed loop, the demo's tick** (plant.read in Python, then TwinPlant.fused_tick: the controller step, "
                  f"the clamp, the logged row and the physics steps in one C call, hicgen/sim/cplant.c; same scenario, every "
                  f"tick logged): **{fz['sim_s_per_wall_s']:.1f} simulated s per wall s**; per step {fs['total']:.1f} µs = "
                  f"plant.read {fs['plant_read']:.1f} + fused tick {fs['fused_tick']:.1f}.", ""]
        elif fz:
            L += [f"**Closed loop, the demo's tick**: not measured ({fz.get('reason')}).", ""]
    else:
        L += [f"**Closed loop**: not measured ({lp.get('reason')}).", ""]
    pc = r.get("closed_loop_plain_c", {})
    if pc.get("measured"):
        ps = pc["per_step_us"]
        L += [f"**Closed loop in plain C** (bench/plain_loop.c: MuJoCo's C API + the generated runtime, static, same scenario, "
              f"{pc['simulated_s']:.0f} s): **{pc['steps_per_s']:.0f} steps per s = {pc['sim_s_per_wall_s']:.1f} simulated s per "
              f"wall s**; per step {ps['total']:.1f} µs = {robot}_step_hic {ps['controller']:.2f} (caches cold after mj_step) "
              f"+ mj_step {ps['mj_step']:.1f}; status bits {pc['status_bits']}, final ws_F {[round(x, 2) for x in pc['final_ws_F']]} N.", ""]
    elif pc:
        L += [f"**Closed loop in plain C**: not measured ({pc.get('reason')}).", ""]

    t = r["targets"]
    L += [f"**Targets** (issue 11): >= 5x best Pinocchio C++ at the default build: {'met' if t['speedup_ge_5'] else 'missed'} "
          f"({r['speedup_vs_pinocchio_cpp']:.2f}x, the AVX2 body on this CPU, against {r['pinocchio_cpp_best_baseline']} "
          f"-O3 generic x86-64; the generic body alone: {r.get('speedup_vs_pinocchio_cpp_generic', float('nan')):.2f}x); "
          f"<= 4.6k x86 instructions per call (callgrind, default build): {'met' if t['callgrind_le_4600'] else 'missed'} "
          f"({irs('gen_O2')}; generic body {irs('gen_O2_generic')}); runtime step_hic's worst case over the adversarial inputs <= 1.5x "
          "its nominal median: " + ", ".join(f"{k} {'met' if v else 'missed'} ({_worst_ratio(r, k):.2f}x)"
                                             for k, v in t.get("runtime_worst_case_le_1_5x", {}).items())
          + "; the law alone (no FTZ/DAZ): "
          + ", ".join(f"{k} {'met' if v else 'missed'}" for k, v in t["worst_case_le_1_5x"].items())
          + f"; accuracy <= 1e-10 vs the reference where cond(Λ_S) <= 1e6: {'met' if t['rel_dev_le_1e_10_cond_le_1e6'] else 'missed'} "
          f"(max {fmt(rd['max_cond_le_1e6'])}).", ""]

    L += _profile(r)
    return "\n".join(L) + "\n"


def _levers(r) -> list[str]:
    lev = r.get("levers")
    if not lev:
        return []
    L = ["Issue 11's levers, each on top of the previous ones (hic_tau rebuilt with bench/levers.py, compiled -O2 -mavx2: the default build's AVX2 body, "
         "64 bench states, 200 interleaved rounds; deviation of tau from the Python reference where cond(Λ_S) <= 1e6):", "",
         _row(["law", "SX ops", "SX instructions", "x86 instr. per call", "ns per call", "vs previous", "max rel dev"]),
         _row(["---"] * 7)]
    prev = None
    for v in lev:
        ir = v["callgrind_instructions"]
        L.append(_row([v["lever"], v["sx_ops"], v["sx_instructions"], f"{ir:.0f}" if ir else "-", f"{v['median_ns']:.0f}",
                       "-" if prev is None else f"{v['median_ns'] / prev - 1:+.1%}", f"{v['max_rel_dev_cond_le_1e6']:.1e}"]))
        prev = v["median_ns"]
    return L + [""]


def _adversarial(r) -> list[str]:
    adv = r.get("adversarial")
    if not adv:
        return []
    labels = list(adv)
    cases = [k for k in adv[labels[0]] if not k.startswith("_")]
    L = ["The law alone (`hic_tau`, no runtime, no FTZ/DAZ) over adversarial inputs: median ns per call, and the ratio "
         "to the nominal states' median (32 states per class, 200 interleaved rounds x 32 calls):", "",
         _row(["input class"] + [f"{lab} ns" for lab in labels] + [f"{lab} / nominal" for lab in labels]),
         _row(["---"] * (1 + 2 * len(labels)))]
    for c in cases:
        L.append(_row([c] + [f"{adv[lab][c]['median_ns']:.0f}" for lab in labels]
                      + [f"{adv[lab][c]['ratio_to_nominal']:.2f}x" for lab in labels]))
    L += ["", "Worst case: " + "; ".join(f"{lab}: {adv[lab]['_worst']['case']} ({adv[lab]['_worst']['ratio_to_nominal']:.2f}x)"
                                         for lab in labels) + ".", ""]
    return L


def _did(st) -> str:
    warn = [b for b in st["status_bits"] if b not in st["latched"] and b != "FAULT_LATCHED"]
    react = st["reaction"] if st["reaction"] != "NONE" else "no reaction"
    return f"{react}" + (f": {', '.join(st['latched'])}" if st["latched"] else "") + (f"; {', '.join(warn)}" if warn else "")


def _worst_ratio(r, label) -> float:
    return r["runtime_worst_case"]["by_build"][label]["_worst"]["ratio_to_nominal"]


def _runtime_worst(r) -> list[str]:
    w = r.get("runtime_worst_case")
    if not w:
        return []
    builds = list(w["by_build"])
    L = [f"The runtime's `{r['robot']}_step_hic` over adversarial input sequences (bench/step_worst.py: a fresh controller "
         "per class with the config's parameters and a calibrated payload, an untimed lead-in, then "
         f"{w['batches']} interleaved rounds x {w['calls_per_batch']} steps): median ns per step and its ratio to the "
         f"build's nominal median; p99 of {w['single_steps']} single steps timed one by one; the status bits seen "
         "(reaction at the end: latched faults; warnings). `_noftz`: a bench-only copy of the runtime without FTZ/DAZ.", "",
         _row(["input sequence"] + [f"{b} ns" for b in builds] + [f"{b} / nominal" for b in builds]
              + [f"p99 {builds[0]} ns", f"what the runtime did ({builds[0]})"]),
         _row(["---"] * (3 + 2 * len(builds)))]
    for c in w["classes"]:
        first = w["by_build"][builds[0]][c]
        L.append(_row([c] + [f"{w['by_build'][b][c]['median_ns']:.0f}" for b in builds]
                      + [f"{w['by_build'][b][c]['ratio_to_nominal']:.2f}x" for b in builds]
                      + [f"{first['single_step_ns']['p99']:.0f}", _did(first)]))
    L += ["", "Worst class: " + "; ".join(f"{b}: {w['by_build'][b]['_worst']['case']} "
                                          f"({w['by_build'][b]['_worst']['ratio_to_nominal']:.2f}x)" for b in builds) + ".", ""]
    return L


def _multirate(r) -> list[str]:
    mr = r.get("multirate")
    if not mr:
        return []
    ns, sx = mr["ns_per_call"], mr["sx_instructions"]
    L = [f"Multi-rate option (an option only; the exact law is the default): B and the Λ_S factorization refreshed every "
         f"k steps. SX instructions: exact {sx['exact']}, slow part {sx['slow']}, fast part {sx['fast']}; -O2 ns per call: "
         f"exact {ns['exact']:.0f}, slow {ns['slow']:.0f}, fast {ns['fast']:.0f}. Along {mr['path']}, {mr['note']}:", "",
         _row(["k", "amortized ns per step", "speedup vs exact", "max rel dev of tau", "median rel dev of tau"]),
         _row(["---"] * 5)]
    for k, v in mr["per_k"].items():
        L.append(_row([k, f"{v['amortized_ns']:.0f}", f"{v['speedup']:.2f}x", f"{v['max_rel_dev']:.1e}", f"{v['median_rel_dev']:.1e}"]))
    return L + [""]


def _profile(r) -> list[str]:
    p, q = r["sx_profile"], r.get("sx_profile_pinocchio_primitives")
    before = BEFORE if r["robot"] == "lwr4plus" else None  # the recorded profile is the LWR4+'s
    ns_per_op = r["generated_ns_per_step"] / p["total_ops"]
    L = [f"SX profile of hic_tau, block by block: operations added by each block once every earlier one is shared "
         f"(est. µs = share of the measured O2 time). "
         + (f"Before = {BEFORE['commit']} ({BEFORE['date']} run: Pinocchio primitives, atan2(sin, cos) wraps, fmin/fmax "
            f"calls, divisions); " if before else "")
         + "now with the Pinocchio primitives, and now with the chain primitives (the generated law):", "",
         _row(["block"] + ([f"before ({BEFORE['commit']})"] if before else []) + (["now, Pinocchio primitives"] if q else [])
              + ["now (chain)", "share", "est. µs", "sin/cos/atan2/sqrt (sin, cos, atan2 written out)", "div"]),
         _row(["---"] * (6 + bool(q) + bool(before)))]
    qb = {b["block"]: b["sx_ops"] for b in q["blocks"]} if q else {}
    for b in p["blocks"]:
        L.append(_row([b["block"]] + ([BEFORE["blocks"].get(b["block"], "-")] if before else [])
                      + ([qb.get(b["block"], "-")] if q else [])
                      + [b["sx_ops"], f"{100 * b['sx_ops'] / p['total_ops']:.1f}%", f"{b['sx_ops'] * ns_per_op / 1000:.3f}",
                         b["transcendental"], b["divisions"]]))
    L.append(_row(["**total operations**"] + ([BEFORE["total_ops"]] if before else []) + ([q["total_ops"]] if q else [])
                  + [p["total_ops"], "", "", "", ""]))
    L += ["", "Op mix (chain): " + ", ".join(f"{k} {v}" for k, v in p["generated_hic_tau_op_mix"].items()) + ".", ""]
    return L


def update_readme(path: Path, table_md: str, robot: str = "lwr4plus") -> None:
    """Replace the robot's results section between its markers in bench/README.md (append it if absent)."""
    begin, end = (BEGIN, END) if robot == "lwr4plus" else (f"<!-- bench:results:{robot}:begin -->",
                                                            f"<!-- bench:results:{robot}:end -->")
    text = path.read_text() if path.exists() else ""
    block = f"{begin}\n{table_md}{end}"
    if begin in text and end in text:
        text = re.sub(re.escape(begin) + ".*?" + re.escape(end), lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip() + ("\n\n" if text else "") + f"## Latest results: {robot}\n\n" + block + "\n"
    path.write_text(text)

"""The printed / README table of `make bench`, from bench.json's dict."""

from __future__ import annotations

import re
from pathlib import Path

BEGIN, END = "<!-- bench:results:begin -->", "<!-- bench:results:end -->"


def _us(ns):
    return f"{ns / 1000:.3f}" if ns < 1e4 else f"{ns / 1000:.1f}"


def _row(cells):
    return "| " + " | ".join(str(c) for c in cells) + " |"


def table(r: dict) -> str:
    m, h, d = r["machine"], r["harness"]["candidates"], r["deviation"]
    best = r["pinocchio_cpp_ns_per_step"]
    app_best = r["approach"]["pinocchio_rnea_ns"]
    py = r["python"]
    L = [f"### hicgen bench: {r['robot']} ({r['n']} joints), {r['date']}", "",
         f"Machine: {m['cpu']}, {m['cores']} cores, {m['mem_mib']} MiB, hypervisor {m['hypervisor']}, Linux {m['kernel']}; "
         f"gcc {m['gcc']}, Python {m['python']}, pinocchio {m['pinocchio']}, casadi {m['casadi']}, numpy {m['numpy']}; "
         f"load average at start {m['loadavg_at_start']} (shared machine).", "",
         f"C/C++: {r['harness']['batches']} interleaved rounds x {r['harness']['calls_per_batch']} calls on "
         f"{r['harness']['states']} random states (mu = 0, pivot >= the runtime bound); per-call time of each batch, "
         "median [min, max] over batches. Python: interleaved rounds of ~4 ms batches.", ""]

    def dev(key, out="tau"):
        v = d["max_rel_vs_generated"].get(key)
        return "-" if not v else f"{v[out]:.1e}"

    L += [_row(["HIC step (law hic_tau)", "median µs", "min µs", "max µs", "best Pinocchio C++ / this", "max rel dev of tau vs generated -O2"]),
          _row(["---"] * 6)]
    rows = [("generated, -O2 (default build)", "hic_law/gen_O2"), ("generated, -O3 -march=native", "hic_law/gen_native"),
            ("Pinocchio C++ -O3, best (crba + LLT, same structure)", "hic_law/pin_best"),
            ("Pinocchio C++ -O3, literal (computeMinverse + 6x6 inverses)", "hic_law/pin_literal"),
            ("runtime lwr4plus_step_hic, -O2 (F/T comp., checks, limits)", "hic_step/gen_O2_step"),
            ("runtime lwr4plus_step_hic, -O3 -march=native", "hic_step/gen_native_step")]
    for label, key in rows:
        c = h[key]
        L.append(_row([label, _us(c["median_ns"]), _us(c["min_ns"]), _us(c["max_ns"]), f"{best / c['median_ns']:.2f}x",
                       dev(key)]))
    for label, key in (("pin + numpy reference (Python)", "reference_hic"), ("casadi VM, Function.call (Python)", "casadi_vm_hic"),
                       ("Python: ctrl.law.hic_tau (ctypes, C -O2)", "ctypes_law_hic"),
                       ("Python: runtime().step_hic (ctypes, C -O2)", "ctypes_step_hic")):
        c = py[key]
        L.append(_row([label, _us(c["median_ns"]), _us(c["min_ns"]), _us(c["max_ns"]), f"{best / c['median_ns']:.3f}x",
                       f"{d['generated_vs_python_reference']['max']:.1e} (generated vs this)" if key == "reference_hic"
                       else (f"{d['casadi_vm_vs_generated_tau']:.1e}" if key == "casadi_vm_hic" else "-")]))
    ov = r["python_call_overhead_ns"]
    L += ["", f"Python-side cost of one call into the imported controller (ctypes time minus C time): "
              f"law hic_tau {_us(ov['law_hic'])} µs, runtime step_hic {_us(ov['step_hic'])} µs, "
              f"law approach_tau {_us(ov['law_approach'])} µs.", ""]

    L += [_row(["Approach step (law approach_tau)", "median µs", "min µs", "max µs", "Pinocchio rnea / this", "max rel dev vs generated -O2"]),
          _row(["---"] * 6)]
    for label, key in (("generated, -O2", "approach_law/gen_O2"), ("generated, -O3 -march=native", "approach_law/gen_native"),
                       ("Pinocchio C++ -O3, rnea(q, qd, a) (best, O(n))", "approach_law/pin_rnea"),
                       ("Pinocchio C++ -O3, crba + rnea (the generated algorithm)", "approach_law/pin_crba"),
                       ("runtime lwr4plus_step_approach, -O2 (quintic, checks, limits)", "approach_step/gen_O2_step"),
                       ("runtime lwr4plus_step_approach, -O3 -march=native", "approach_step/gen_native_step")):
        c = h[key]
        L.append(_row([label, _us(c["median_ns"]), _us(c["min_ns"]), _us(c["max_ns"]), f"{app_best / c['median_ns']:.2f}x",
                       dev(key)]))
    for label, key in (("pin + numpy reference (Python)", "reference_approach"), ("casadi VM (Python)", "casadi_vm_approach"),
                       ("Python: ctrl.law.approach_tau (ctypes)", "ctypes_law_approach")):
        c = py[key]
        L.append(_row([label, _us(c["median_ns"]), _us(c["min_ns"]), _us(c["max_ns"]), f"{app_best / c['median_ns']:.3f}x", "-"]))

    sp = r["speedup_paired_median"]
    L += ["", "**Ratios** (medians of the same run; in brackets the median of per-round ratios): "
              f"best Pinocchio C++ ({r['pinocchio_cpp_best_baseline']}) / generated -O2 = **{r['speedup_vs_pinocchio_cpp']:.2f}x** "
              f"[{sp['pin_best/gen_O2']:.2f}x]; / generated native = {r['speedup_vs_pinocchio_cpp_native']:.2f}x "
              f"[{sp['pin_best/gen_native']:.2f}x]; literal / generated -O2 = {r['speedup_vs_pinocchio_cpp_literal']:.2f}x "
              f"[{sp['pin_literal/gen_O2']:.2f}x]. Approach: rnea / generated = {r['approach']['speedup_vs_pinocchio_rnea']:.2f}x, "
              f"crba + rnea / generated = {r['approach']['speedup_vs_pinocchio_crba_rnea']:.2f}x.", ""]

    rd = d["generated_vs_python_reference"]
    per = d["tau_vs_generated_per_state"]

    def fmt(x):
        return "-" if x is None else f"{x:.1e}"

    L += [f"Relative deviation of tau, ||a − b|| / ||b||, over the {rd['states']} benchmark states "
          f"(cond(Λ_S) median {rd['cond_Lambda_S_median']:.0f}, max {rd['cond_Lambda_S_max']:.1e}; "
          f"{rd['n_well_conditioned']} states with cond(Λ_S) <= {d['well_conditioned_bound']:.0e}):", "",
          _row(["deviation of tau", "max", "median", "share <= 1e-12", f"max, cond(Λ_S) <= {d['well_conditioned_bound']:.0e}",
                "max of dev / (cond(Λ_S) eps)"]),
          _row(["---"] * 6)]
    for label, v in (("generated -O2 vs Python reference", rd), ("Pinocchio C++ best vs generated -O2", per["hic_law/pin_best"]),
                     ("Pinocchio C++ literal vs generated -O2", per["hic_law/pin_literal"]),
                     ("generated native vs generated -O2", per["hic_law/gen_native"])):
        L.append(_row([label, fmt(v["max"]), fmt(v["median"]), f"{100 * v['frac_le_1e_12']:.0f}%", fmt(v["max_well_conditioned"]),
                       f"{v['max_over_cond_eps']:.2f}"]))
    allmax = max(v for c in d["max_rel_vs_generated"].values() if c for v in c.values())
    L += ["", f"All hic_tau outputs, generated vs reference: max {rd['all_outputs_max']:.1e}; approach_tau {rd['approach_tau_max']:.1e}; "
          f"any output of any C/C++ candidate vs generated -O2: max {allmax:.1e}.", ""]

    sx, ir = r["sx_instructions"], r["callgrind_instructions_per_call"]
    L += [_row(["Counts", "hic_tau", "approach_tau", "ft_wrench", "forward_kinematics"]), _row(["---"] * 5),
          _row(["SX instructions (after cse; before)"] + [f"{sx[k]['n_instructions']} ({sx[k]['before_cse']})"
                                                       for k in ("hic_tau", "approach_tau", "ft_wrench", "forward_kinematics")]),
          "", "x86 instructions per HIC call (callgrind): " + ", ".join(
              f"{k} {v:.0f}" if v else f"{k} n/a" for k, v in ir.items()) + ".", ""]

    cc = r["gcc_compile_s"]
    gt = r["make_generate"]
    if "failed" in gt:
        gt = dict(warm_s=float("nan"), warm_output_equals_committed=gt["failed"], cold=dict(ran=False, reason=gt["failed"]))
    cold = gt["cold"]
    if not cold.get("ran") and cold.get("previous_run"):
        pr = cold["previous_run"]
        cold = dict(pr, ran=True, note=f" [not re-run ({cold['reason']}); measured {pr['date']}]")
    cold_s = (f"{cold['total_s']:.1f} s (exporter compile {cold['exporter_compile_s']:.1f} s + export {cold['export_s']:.1f} s + "
              f"generate {cold['generate_s']:.1f} s; output identical to generated/: {cold['output_equals_committed']}){cold.get('note', '')}"
              if cold.get("ran") else f"not run ({cold.get('reason')})")
    L += ["**Build**: gcc -c of the generated sources: " + ", ".join(f"{k} {v:.2f} s" for k, v in cc.items()) + ". "
          f"`make generate` warm {gt['warm_s']:.1f} s (output identical to generated/: {gt['warm_output_equals_committed']}); "
          f"cold {cold_s}." + (f" Pinocchio baseline compile {r['pinocchio_baseline_compile_s']:.0f} s."
                               if r.get("pinocchio_baseline_compile_s") else ""), ""]

    lp = r["closed_loop"]
    if lp.get("measured"):
        ps = lp["per_step_us"]
        L += [f"**Closed loop** (MuJoCo twin, 1 kHz, generated controller through Python/ctypes, {lp['simulated_s']:.0f} s): "
              f"**{lp['sim_s_per_wall_s']:.1f} simulated s per wall s**; per step {ps['total']:.1f} µs = step_hic call "
              f"{ps['controller_python_call']:.1f} + mj_step {ps['mj_step']:.1f} + loop {ps['loop_other']:.1f}. "
              f"Scenario: {lp['scenario']}; status bits seen {lp['status_bits']}, final ws_F {[round(x, 2) for x in lp['final_ws_F']]} N.", ""]
    else:
        L += [f"**Closed loop**: not measured ({lp.get('reason')}).", ""]

    t = r["targets"]
    L += [f"**Targets**: <= 0.6 µs at -O2: {'met' if t['generated_ns_le_600'] else 'missed'} "
          f"({_us(r['generated_ns_per_step'])} µs); >= 5x best Pinocchio C++: {'met' if t['speedup_ge_5'] else 'missed'} "
          f"({r['speedup_vs_pinocchio_cpp']:.2f}x); <= 1e-12 relative deviation from the reference: "
          f"{'met' if t['rel_dev_le_1e_12'] else 'missed'} over all states (max {rd['max']:.1e}), "
          f"{'met' if t['rel_dev_le_1e_12_well_conditioned'] else 'missed'} on the states with cond(Λ_S) <= {d['well_conditioned_bound']:.0e} "
          f"(max {fmt(rd['max_well_conditioned'])}).", ""]

    p = r["sx_profile"]
    ns_per_op = r["generated_ns_per_step"] / p["total_ops"]
    L += [f"SX profile of hic_tau, block by block ({p['total_ops']} operations; est. µs = share of the measured -O2 time):", "",
          _row(["block", "SX ops", "share", "est. µs", "sin/cos/atan2/sqrt", "div"]), _row(["---"] * 6)]
    for b in p["blocks"]:
        L.append(_row([b["block"], b["sx_ops"], f"{100 * b['sx_ops'] / p['total_ops']:.1f}%", f"{b['sx_ops'] * ns_per_op / 1000:.3f}",
                       b["transcendental"], b["divisions"]]))
    L += ["", "Op mix: " + ", ".join(f"{k} {v}" for k, v in p["generated_hic_tau_op_mix"].items()) + ".", ""]
    return "\n".join(L) + "\n"


def update_readme(path: Path, table_md: str) -> None:
    """Replace the results section between the markers of bench/README.md (append it if absent)."""
    text = path.read_text() if path.exists() else ""
    block = f"{BEGIN}\n{table_md}{END}"
    if BEGIN in text and END in text:
        text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip() + ("\n\n" if text else "") + "## Latest results\n\n" + block + "\n"
    path.write_text(text)

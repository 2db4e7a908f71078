"""Post-processing of casadi's generated C: clean under -Wall -Wextra -Werror, and faster.

- `mark_unused_parameters`: `(void)name;` for every parameter (casadi leaves some unused).
- `internalize_helpers`: casadi emits its scalar helpers (casadi_sq, casadi_fmin, casadi_fmax, ...)
  as global, non-exported functions. In a -fPIC shared library gcc may not inline an interposable
  global, so every `casadi_sq(x)` in the law was a call through the PLT, and every call clobbers all
  xmm registers (the live values around it are spilled and reloaded). Made `static`, gcc inlines
  them; the math is unchanged (same C expressions, same libm calls), and the public entry points
  (CASADI_SYMBOL_EXPORT) stay exported.
- `guard_arithmetic`: refuses -ffast-math, -fassociative-math and x87 evaluation (#error), no contraction
  under clang: the law's exact roundings and its bit identity with the .casadi graph need the arithmetic as
  written.
- `clone_for_cpus`: each casadi function body is compiled twice, for generic x86-64 and for AVX2
  (Haswell 2013 and later; gcc's `target_clones("avx2")`: AVX2 without FMA), and the loader picks the
  clone the CPU runs (an ifunc). The AVX2 clone's VEX three-operand forms drop the register copies
  SSE2 needs (~700 movapd in hic_tau): -17 % instructions per call. The results are bit-identical:
  the C is ISO C99 with -ffp-contract=off, so no a*b+c is fused, and both clones call the same libm
  (tests/test_cpu_clones.py compares them). Not `arch=x86-64-v3`: its FMA let gcc 12's SLP vectorizer
  fuse a pair of a*b+c and a*b-c into one vfmsubadd despite -ffp-contract=off (Panda's approach_tau: 1
  ulp off the graph in 27 of 400 calls at the edges of sincos; tests/test_vtrig.py found it), and the
  library must not hold an FMA instruction (tests/test_cpu_clones.py). gcc on x86-64 glibc only;
  elsewhere, and with -DHICGEN_NO_CPU_CLONES, one generic body.
"""

from __future__ import annotations

import re

_DEF = re.compile(r"^(?:static |CASADI_SYMBOL_EXPORT )?[A-Za-z_][\w\s\*]*?\b\w+\(([^()]*)\)\s*\{$")
# a global helper definition at column 0: `casadi_real casadi_sq(casadi_real x) {...`
_HELPER = re.compile(r"^(?!static\b|CASADI_SYMBOL_EXPORT\b|extern\b)((?:const\s+)?\w+[\s\*]+)(casadi_\w+)\(([^()]*)\)\s*\{")


def mark_unused_parameters(source: str) -> str:
    """Insert `(void)name;` for every parameter after the opening brace of each function definition."""
    out = []
    for line in source.splitlines():
        out.append(line)
        m = _DEF.match(line)
        if not m or m.group(1).strip() in ("", "void"):
            continue
        names = [re.findall(r"\w+", p)[-1] for p in m.group(1).split(",")]
        out.append("  " + " ".join(f"(void){n};" for n in names))
    return "\n".join(out) + "\n"


def internalize_helpers(source: str) -> str:
    """Make casadi's non-exported global helper functions `static` (those that are called: an unused
    static function would fail -Werror=unused-function)."""
    out = []
    for line in source.splitlines():
        m = _HELPER.match(line)
        if m and len(re.findall(rf"\b{m.group(2)}\(", source)) > 1:
            line = "static " + line
        out.append(line)
    return "\n".join(out) + "\n"


GUARD = """/* hicgen: the law's exact roundings (the 1.5 * 2^52 shift of sin and cos, hicgen/symbolic/elementary.py)
   and its bit identity with the .casadi graph need IEEE double arithmetic as written: refuse the flags
   that fold or widen it */
#include <float.h>
#if defined(__FAST_MATH__) || defined(__ASSOCIATIVE_MATH__)
#error "hicgen: the law must not be compiled with -ffast-math or -fassociative-math (its exact roundings would be folded away)"
#endif
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0
#error "hicgen: the law needs double expressions evaluated in double (FLT_EVAL_METHOD 0: SSE2, not x87)"
#endif
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif
"""


def guard_arithmetic(source: str) -> str:
    """The GUARD block after casadi's `#include <math.h>`: before any arithmetic of the file."""
    at = source.find("#include <math.h>\n")
    if at == -1:
        raise ValueError("cfix.guard_arithmetic: no #include <math.h> in the source")
    at += len("#include <math.h>\n")
    return source[:at] + GUARD + source[at:]


CLONES_CONDITION = ("defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && "
                    "!defined(HICGEN_NO_CPU_CLONES)")
CLONES_MACRO = f"""/* hicgen: one body per CPU level, chosen when the library is loaded (hicgen/codegen/cfix.py) */
#if {CLONES_CONDITION}
#define HICGEN_CPU_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define HICGEN_CPU_CLONES
#endif
"""
_BODY = re.compile(r"^static int (casadi_f\d+)\(", re.M)
_FIRST = re.compile(r"^(?:HICGEN_CPU_CLONES static int casadi_f\d+\(|HICGEN_INLINE int casadi_f\d+_wide\()", re.M)


def clone_for_cpus(source: str) -> str:
    """Mark every casadi function body HICGEN_CPU_CLONES (defined once, before the first)."""
    if _BODY.search(source) is None:
        raise ValueError("cfix.clone_for_cpus: no casadi function body (static int casadi_fN) in the source")
    marked = _BODY.sub(r"HICGEN_CPU_CLONES static int \1(", source)
    # the macro before the first body, or before the first clones of a body (vtrig's dense wrapper)
    i = _FIRST.search(marked).start()
    above = marked.rfind("\n", 0, i - 1) + 1  # casadi's `/* name:(inputs)->(outputs) */` line stays on its body
    if marked.startswith("/* ", above) and marked[above:i].rstrip().endswith("*/"):
        i = above
    return marked[:i] + CLONES_MACRO + "\n" + marked[i:]

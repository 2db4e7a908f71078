"""Post-processing of casadi's generated C: clean under -Wall -Wextra -Werror, and faster.

- `mark_unused_parameters`: `(void)name;` for every parameter (casadi leaves some unused).
- `internalize_helpers`: casadi emits its scalar helpers (casadi_sq, casadi_fmin, casadi_fmax, ...)
  as global, non-exported functions. In a -fPIC shared library gcc may not inline an interposable
  global, so every `casadi_sq(x)` in the law was a call through the PLT, and every call clobbers all
  xmm registers (the live values around it are spilled and reloaded). Made `static`, gcc inlines
  them; the math is unchanged (same C expressions, same libm calls), and the public entry points
  (CASADI_SYMBOL_EXPORT) stay exported.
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

"""Make casadi's generated C clean under -Wall -Wextra -Werror by marking unused parameters."""

from __future__ import annotations

import re

_DEF = re.compile(r"^(?:static |CASADI_SYMBOL_EXPORT )?[A-Za-z_][\w\s\*]*?\b\w+\(([^()]*)\)\s*\{$")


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

"""Compile a generated controller folder into a shared and a static library (gcc, no casadi needed)."""

from __future__ import annotations

import subprocess
from pathlib import Path

WARNINGS = ["-std=c99", "-Wall", "-Wextra", "-Werror"]


def sources(gen_dir: Path) -> list[Path]:
    return sorted(Path(gen_dir).glob("*.c"))


def build_library(gen_dir: Path, out_dir: Path, name: str, opt: tuple[str, ...] = ("-O2",), cc: str = "gcc") -> Path:
    """Build lib<name>.so and lib<name>.a from gen_dir/*.c into out_dir; rebuild only when sources change."""
    gen_dir, out_dir = Path(gen_dir), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    so, a = out_dir / f"lib{name}.so", out_dir / f"lib{name}.a"
    srcs = sources(gen_dir)
    if not srcs:
        raise FileNotFoundError(f"{gen_dir}: no generated C sources (run `make generate`)")
    stamp = out_dir / "flags"
    flags = " ".join([cc, *WARNINGS, *opt])
    newest = max(p.stat().st_mtime for p in [*srcs, *gen_dir.glob("*.h")])
    if so.exists() and a.exists() and stamp.exists() and stamp.read_text() == flags and so.stat().st_mtime >= newest:
        return so
    objs = []
    for src in srcs:
        obj = out_dir / (src.stem + ".o")
        subprocess.run([cc, *WARNINGS, *opt, "-fPIC", "-c", str(src), "-o", str(obj), f"-I{gen_dir}"], check=True)
        objs.append(obj)
    subprocess.run([cc, "-shared", "-o", str(so), *map(str, objs), "-lm"], check=True)
    a.unlink(missing_ok=True)
    subprocess.run(["ar", "rcs", str(a), *map(str, objs)], check=True)
    stamp.write_text(flags)
    return so

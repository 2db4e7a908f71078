"""Compile a generated controller folder into a shared and a static library (gcc, no casadi needed).

Content-addressed: the library goes to build/lib/<key>/ with key = hash(the bytes of every generated
.c and .h, the compiler's version, the flags). Two folders with the same sources share a library;
any difference (another table, a hand edit, other flags) builds its own. Nothing is judged by file
times, and a library is never looked up by the robot's name."""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from hicgen.artifacts import BUILD

WARNINGS = ["-std=c99", "-Wall", "-Wextra", "-Werror"]
# -fno-strict-aliasing: the runtime keeps its state in the caller's opaque storage (see the header);
# -fPIC for the shared library. Exactness: no -ffast-math, no contraction into FMA.
BASE_FLAGS = ["-fno-strict-aliasing", "-ffp-contract=off", "-fPIC"]
DEFAULT_OPT = ("-O2",)
LINK_FLAGS = ["-Wl,-Bsymbolic"]  # the library's internal calls bind to its own symbols
LDLIBS = ["-lm"]
# These flags are rendered into generated/<robot>/build.mk (hicgen/codegen/install.py) for `make lib`.


def sources(gen_dir: Path) -> list[Path]:
    return sorted(Path(gen_dir).glob("*.c"))


@functools.lru_cache(maxsize=None)
def compiler_version(cc: str) -> str:
    return subprocess.run([cc, "--version"], capture_output=True, text=True, check=True).stdout.splitlines()[0]


def library_key(gen_dir: Path, opt=DEFAULT_OPT, cc: str = "gcc") -> str:
    h = hashlib.sha256()
    for p in sorted([*Path(gen_dir).glob("*.c"), *Path(gen_dir).glob("*.h")]):
        h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    h.update("\0".join([compiler_version(cc), cc, *WARNINGS, *BASE_FLAGS, *opt, *LINK_FLAGS]).encode())
    return h.hexdigest()[:24]


def library_dir(gen_dir: Path, opt=DEFAULT_OPT, cc: str = "gcc", build: Path | None = None) -> Path:
    return Path(build or BUILD) / "lib" / library_key(gen_dir, opt, cc)


def build_library(gen_dir: Path, name: str, opt=DEFAULT_OPT, cc: str = "gcc", build: Path | None = None,
                  log=None) -> Path:
    """lib<name>.so (returned) and lib<name>.a of gen_dir's sources, built once per content key."""
    gen_dir = Path(gen_dir)
    srcs = sources(gen_dir)
    if not srcs:
        raise FileNotFoundError(f"{gen_dir}: no generated C sources (run `make generate`)")
    out = library_dir(gen_dir, tuple(opt), cc, build)
    so = out / f"lib{name}.so"
    if so.is_file() and (out / f"lib{name}.a").is_file():
        return so
    if log:
        log(f"compiling {gen_dir} -> {out}")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        objs = []
        for src in srcs:
            obj = tmp / (src.stem + ".o")
            subprocess.run([cc, *WARNINGS, *BASE_FLAGS, *opt, "-c", str(src), "-o", str(obj), f"-I{gen_dir}"],
                           check=True)
            objs.append(obj)
        subprocess.run([cc, "-shared", *LINK_FLAGS, "-o", str(tmp / so.name), *map(str, objs), *LDLIBS], check=True)
        subprocess.run(["ar", "rcs", str(tmp / f"lib{name}.a"), *map(str, objs)], check=True)
        for h in gen_dir.glob("*.h"):
            shutil.copy(h, tmp / h.name)
        try:
            os.replace(tmp, out)
        except OSError:  # another process built the same key first: theirs is identical
            if not so.is_file():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return so

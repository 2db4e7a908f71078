"""The generated files a C user needs beyond the runtime (issue 12): the F/T calibration in C, build.mk
(the compile flags of hicgen.codegen.build, their one source), a pkg-config file and a CMake package
config; rendered by generate.py into generated/<robot>/, built and installed by hicgen/codegen/lib.mk
(`make lib`, `make install PREFIX=...`: plain make and cc, no Python).

Install layout (relocatable): include/hicgen/<P>.h, <P>_ftcal.h, <P>_law.h; lib/libhicgen_<P>.so.<ABI>
(soname), lib/libhicgen_<P>.so -> it, lib/libhicgen_<P>.a; lib/pkgconfig/hicgen_<P>.pc;
lib/cmake/hicgen_<P>/hicgen_<P>Config{,Version}.cmake (target hicgen::<P>, hicgen::<P>_static);
share/hicgen/<P>/scene.xml, manifest.json."""

from __future__ import annotations

from hicgen.codegen import build


def library_name(P: str) -> str:
    return f"hicgen_{P}"


def templates(P: str) -> list[tuple[str, str]]:
    """(template, file in generated/<robot>/) rendered by generate.py."""
    lib = library_name(P)
    return [("ftcal.h.j2", f"{P}_ftcal.h"), ("ftcal.c.j2", f"{P}_ftcal.c"), ("build.mk.j2", "build.mk"),
            ("pkgconfig.pc.j2", f"{lib}.pc"), ("cmake-config.cmake.j2", f"{lib}Config.cmake"),
            ("cmake-config-version.cmake.j2", f"{lib}ConfigVersion.cmake")]


def c_sources(P: str) -> list[str]:
    """The C files of a generated folder (what build.sources() globs), sorted."""
    return sorted([f"{P}.c", f"{P}_law.c", f"{P}_ftcal.c"])


def context(P: str, hicgen_version: str) -> dict:
    """Template values beyond generate.py's: library name, files, and build.py's flags."""
    return dict(lib=library_name(P), hicgen_version=hicgen_version, c_sources=c_sources(P),
                c_headers=[f"{P}.h", f"{P}_ftcal.h", f"{P}_law.h"], cflags=[*build.WARNINGS, *build.BASE_FLAGS],
                opt=list(build.DEFAULT_OPT), ldflags=list(build.LINK_FLAGS), ldlibs=list(build.LDLIBS))

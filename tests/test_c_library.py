"""The controller as a C library outside Python (issue 12): `make lib` with plain make and cc (no
Python on PATH) in a copy holding only what a fresh clone has, `make install PREFIX=...`, then a C
program through pkg-config and a CMake project through find_package build and run; the installed
headers compile alone under C99 and C++17 with every warning an error; build.mk carries build.py's
flags. The F/T calibration in C (<P>_ftcal_*) equals hicgen/tasks/ft_calibration.py on the same data, finds
the twin's payload from MuJoCo's static readings, and refuses too few or degenerate poses."""

import ctypes as ct
import json
import os
import platform
import re
import shutil
import subprocess

import mujoco
import numpy as np
import pytest

from conftest import ROOT, SHIPPED
from hicgen.codegen import build
from hicgen.robot import Robot
from hicgen.tasks.ft_calibration import PayloadCalibration, SensorGravity
from hicgen.reference.ft_sensor import H_of_g

# what `make lib` and `make install` may run: no python among them
TOOLS = ("make", "sh", "cc", "gcc", "as", "ld", "ar", "install", "ln", "mkdir", "rm", "sed", "chmod", "grep", "tr")
ROBOT = "lwr4plus"


def _manifest(robot):
    return json.loads((ROOT / "generated" / robot / "manifest.json").read_text())


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A copy with the files of a fresh clone that `make lib` reads, built and installed with a PATH
    that holds only TOOLS (no python, no venv)."""
    tmp = tmp_path_factory.mktemp("clib")
    src, bin_dir, prefix = tmp / "src", tmp / "bin", tmp / "prefix"
    for rel in ("Makefile", "hicgen/exporter/build.mk", "hicgen/codegen/lib.mk",
                *(f"hicgen/robots/{r}/robot.toml" for r in SHIPPED)):
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, src / rel)
    shutil.copytree(ROOT / "generated", src / "generated")
    bin_dir.mkdir()
    for tool in TOOLS:
        path = shutil.which(tool)
        assert path, f"{tool} not installed"
        os.symlink(path, bin_dir / tool)
    env = {"PATH": str(bin_dir), "HOME": str(tmp)}
    runs = {}
    for target in ("lib", f"install PREFIX={prefix}"):
        runs[target.split()[0]] = subprocess.run(["make", *target.split()], cwd=src, env=env, capture_output=True,
                                                 text=True)
    dry = subprocess.run(["make", "-n", "lib", "install", f"PREFIX={prefix}"], cwd=src, env=env, capture_output=True,
                         text=True)
    return dict(src=src, bin=bin_dir, prefix=prefix, runs=runs, dry=dry.stdout, tmp=tmp)


def test_make_lib_and_install_run_without_python(installed):
    assert shutil.which("python3", path=str(installed["bin"])) is None and not list(installed["bin"].glob("python*"))
    for name, r in installed["runs"].items():
        assert r.returncode == 0, f"make {name}:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    assert "python" not in installed["dry"]
    for robot in SHIPPED:  # every shipped robot, compiled with build.py's flags
        m = _manifest(robot)
        out = installed["src"] / "build/lib" / robot
        assert (out / f"libhicgen_{robot}.a").is_file()
        assert os.readlink(out / f"libhicgen_{robot}.so") == f"libhicgen_{robot}.so.{m['abi_version']}"
        flags = " ".join([*build.WARNINGS, *build.BASE_FLAGS, *build.DEFAULT_OPT])
        assert f"{flags} -Igenerated/{robot} -c generated/{robot}/{robot}_law.c" in installed["runs"]["lib"].stdout


def test_install_layout_soname_and_pkg_config_prefix(installed):
    prefix = installed["prefix"]
    for robot in SHIPPED:
        abi = _manifest(robot)["abi_version"]
        for rel in (f"include/hicgen/{robot}.h", f"include/hicgen/{robot}_ftcal.h", f"include/hicgen/{robot}_law.h",
                    f"lib/libhicgen_{robot}.a", f"lib/libhicgen_{robot}.so.{abi}", f"lib/pkgconfig/hicgen_{robot}.pc",
                    f"lib/cmake/hicgen_{robot}/hicgen_{robot}Config.cmake",
                    f"lib/cmake/hicgen_{robot}/hicgen_{robot}ConfigVersion.cmake",
                    f"share/hicgen/{robot}/scene.xml", f"share/hicgen/{robot}/manifest.json"):
            assert (prefix / rel).is_file(), rel
        assert os.readlink(prefix / f"lib/libhicgen_{robot}.so") == f"libhicgen_{robot}.so.{abi}"
        dyn = subprocess.run(["readelf", "-d", str(prefix / f"lib/libhicgen_{robot}.so.{abi}")], capture_output=True,
                             text=True, check=True).stdout
        assert f"Library soname: [libhicgen_{robot}.so.{abi}]" in dyn
        undefined = subprocess.run(["nm", "-D", "--undefined-only", str(prefix / f"lib/libhicgen_{robot}.so.{abi}")],
                                   capture_output=True, text=True, check=True).stdout
        libc = {s.split("@")[0] for s in re.findall(r"U (\S+)", undefined)}
        assert libc <= {"atan2", "cos", "exp", "fmax", "fmin", "sin", "sincos", "sqrt", "fabs", "floor", "log",
                        "pow", "tan", "acos", "asin", "atan", "memset", "memcpy", "memcmp"}, libc
        pc = (prefix / f"lib/pkgconfig/hicgen_{robot}.pc").read_text()
        assert f"prefix={prefix}\n" in pc


MAIN_C = r"""
#include <stdio.h>
#include <string.h>
#include "lwr4plus.h"
#include "lwr4plus_ftcal.h"
int main(void) {
  lwr4plus_params p;
  lwr4plus_controller c;
  lwr4plus_ftcal cal;
  double q[LWR4PLUS_NJ] = Q_HOME, tau[LWR4PLUS_NJ];
  double w[6] = {-0.39, 7.88, 7.0, -0.77, -0.097, 0.013};
  uint32_t st = 0;
  int k;
  lwr4plus_default_params(&p);
  if (lwr4plus_init(&c, &p, 0) != 0 || lwr4plus_approach_start(&c, q, q, 1.0) != 0) return 2;
  for (k = 0; k < 10; ++k) {
    w[0] += 1e-3; /* a live sensor: readings differ */
    st = lwr4plus_step_approach(&c, q, w, tau);
  }
  lwr4plus_ftcal_reset(&cal);
  if (lwr4plus_ftcal_add(&cal, q, w) != LWR4PLUS_FTCAL_OK) return 3;
  printf("build %s header %s abi %u status 0x%08x tau0 %.17g\n", lwr4plus_build_id(), LWR4PLUS_BUILD_ID,
         lwr4plus_abi_version(), st, tau[0]);
  return strcmp(lwr4plus_build_id(), LWR4PLUS_BUILD_ID) != 0 || (st & HICGEN_FAULT_MASK) != 0;
}
"""


def _main_c(tmp):
    from hicgen.config import load_robot_config

    q = load_robot_config(ROOT / f"hicgen/robots/{ROBOT}/robot.toml").q_home
    path = tmp / "main.c"
    path.write_text(MAIN_C.replace("Q_HOME", "{" + ", ".join(repr(float(v)) for v in q) + "}"))
    return path


def _check_output(out: str):
    m = re.fullmatch(r"build (\w+) header (\w+) abi (\d+) status 0x([0-9a-f]+) tau0 (\S+)\n", out)
    assert m, out
    manifest = _manifest(ROBOT)
    assert m[1] == m[2] == manifest["build_id"] and int(m[3]) == manifest["abi_version"]
    assert np.isfinite(float(m[5]))


def test_pkg_config_program_builds_and_runs(installed, tmp_path):
    env = dict(os.environ, PKG_CONFIG_PATH=str(installed["prefix"] / "lib/pkgconfig"))
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", f"hicgen_{ROBOT}"], env=env, capture_output=True,
                           text=True, check=True).stdout.split()
    assert "-lm" in flags
    main = _main_c(tmp_path)
    exe = tmp_path / "main"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", str(main), *flags, "-o", str(exe)],
                   check=True)
    dyn = subprocess.run(["readelf", "-d", str(exe)], capture_output=True, text=True, check=True).stdout
    assert f"[libhicgen_{ROBOT}.so.{_manifest(ROBOT)['abi_version']}]" in dyn  # linked by soname
    r = subprocess.run([str(exe)], env=dict(env, LD_LIBRARY_PATH=str(installed["prefix"] / "lib")),
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    _check_output(r.stdout)


CMAKE = """cmake_minimum_required(VERSION 3.16)
project(hicgen_consumer C)
find_package(hicgen_{robot} {abi} REQUIRED)
add_executable(app main.c)
target_link_libraries(app PRIVATE hicgen::{robot})
add_executable(app_static main.c)
target_link_libraries(app_static PRIVATE hicgen::{robot}_static)
"""


def _cmake(src, prefix, build_dir):
    return subprocess.run(["cmake", "-S", str(src), "-B", str(build_dir), f"-DCMAKE_PREFIX_PATH={prefix}"],
                          capture_output=True, text=True)


def test_cmake_find_package_builds_and_runs(installed, tmp_path):
    abi = _manifest(ROBOT)["abi_version"]
    _main_c(tmp_path)
    (tmp_path / "CMakeLists.txt").write_text(CMAKE.format(robot=ROBOT, abi=abi))
    r = _cmake(tmp_path, installed["prefix"], tmp_path / "b")
    assert r.returncode == 0, r.stdout + r.stderr
    subprocess.run(["cmake", "--build", str(tmp_path / "b")], check=True, capture_output=True)
    for exe in ("app", "app_static"):  # the shared one runs without LD_LIBRARY_PATH (CMake's rpath)
        run = subprocess.run([str(tmp_path / "b" / exe)], capture_output=True, text=True)
        assert run.returncode == 0, run.stdout + run.stderr
        _check_output(run.stdout)
    # the package version is the ABI: another ABI is refused
    (tmp_path / "CMakeLists.txt").write_text(CMAKE.format(robot=ROBOT, abi=abi + 1))
    r = _cmake(tmp_path, installed["prefix"], tmp_path / "b_other")
    assert r.returncode != 0 and "compatible with requested version" in r.stderr


@pytest.mark.parametrize("lang", ["c99", "c++17"])
def test_installed_headers_compile_alone(installed, tmp_path, lang):
    """Each installed header alone, and two robots' headers together, with -Wall -Wextra -Wpedantic -Werror."""
    inc = installed["prefix"] / "include"
    cc, ext = ("cc", "c") if lang == "c99" else ("c++", "cpp")
    units = [[f"hicgen/{r}{suffix}.h"] for r in SHIPPED for suffix in ("", "_ftcal", "_law")]
    units.append([f"hicgen/{r}.h" for r in SHIPPED] + [f"hicgen/{r}_ftcal.h" for r in SHIPPED])
    for i, headers in enumerate(units):
        src = tmp_path / f"u{i}.{ext}"
        src.write_text("".join(f"#include <{h}>\n" for h in headers) + "int main(void) { return 0; }\n")
        r = subprocess.run([cc, f"-std={lang}", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-fsyntax-only",
                            f"-I{inc}", str(src)], capture_output=True, text=True)
        assert r.returncode == 0, f"{headers}:\n{r.stderr}"


@pytest.mark.skipif(platform.machine() != "x86_64", reason="the CPU clones are x86-64 only (one generic body elsewhere)")
def test_make_lib_holds_both_law_bodies_and_the_generic_only_override_builds_one(installed, tmp_path):
    """build.mk's claim: the installed library holds a generic and an AVX2 body of each law function, and
    `make lib HICGEN_OPT="-O2 -DHICGEN_NO_CPU_CLONES"` builds a library with the generic body only."""
    def ifuncs(so):
        syms = subprocess.run(["nm", str(so)], capture_output=True, text=True, check=True).stdout
        return [line for line in syms.splitlines() if line.split()[1:2] == ["i"]]

    for robot in SHIPPED:
        abi = _manifest(robot)["abi_version"]
        assert len(ifuncs(installed["prefix"] / f"lib/libhicgen_{robot}.so.{abi}")) == len(_manifest(robot)["functions"])
    src = tmp_path / "src"
    shutil.copytree(installed["src"], src, ignore=shutil.ignore_patterns("build"))
    run = subprocess.run(["make", "lib", "HICGEN_OPT=-O2 -DHICGEN_NO_CPU_CLONES"], cwd=src, capture_output=True, text=True,
                         env={"PATH": str(installed["bin"]), "HOME": str(tmp_path)})
    assert run.returncode == 0, run.stderr
    assert "-DHICGEN_NO_CPU_CLONES" in run.stdout
    for robot in SHIPPED:
        abi = _manifest(robot)["abi_version"]
        assert ifuncs(src / f"build/lib/{robot}/libhicgen_{robot}.so.{abi}") == [], robot


def _make_vars(path):
    return dict(re.findall(r"^(\w+)\s*:=\s*(.*)$", path.read_text(), re.M))


@pytest.mark.parametrize("robot", SHIPPED)
def test_build_mk_carries_the_flags_of_build_py(robot):
    gen = ROOT / "generated" / robot
    v = _make_vars(gen / "build.mk")
    assert v["HICGEN_CFLAGS"].split() == [*build.WARNINGS, *build.BASE_FLAGS]
    assert v["HICGEN_OPT"].split() == list(build.DEFAULT_OPT)
    assert v["HICGEN_LDFLAGS"].split() == build.LINK_FLAGS and v["HICGEN_LDLIBS"].split() == build.LDLIBS
    assert v["HICGEN_SOURCES"].split() == [p.name for p in build.sources(gen)]
    assert set(v["HICGEN_HEADERS"].split()) == {p.name for p in gen.glob("*.h")}
    m = _manifest(robot)
    assert int(v["HICGEN_ABI_VERSION"]) == m["abi_version"] and int(v["HICGEN_NJ"]) == m["n"]


# ------------------------------------------------------------------------------ F/T calibration in C
class FtcalResult(ct.Structure):
    _fields_ = [("theta", ct.c_double * 10), ("mass", ct.c_double), ("com", ct.c_double * 3),
                ("condition", ct.c_double), ("residual_rms", ct.c_double * 6), ("poses", ct.c_int)]


CODES = {"OK": 0, "TOO_FEW_POSES": 1, "DEGENERATE": 2, "FULL": 3, "BAD_INPUT": 4}
CAL_OFFSETS = [(0, 0, 0), (0, 0.6, 0), (0, -0.6, 0), (0.8, 0.5, 1.2), (-0.8, 0.5, -1.2), (1.2, -0.5, 0.6),
               (-1.2, -0.5, 2.0), (0, 0.9, -1.5)]


class Ftcal:
    """<P>_ftcal_* through ctypes on a compiled library."""

    def __init__(self, lib, P):
        self.lib, self.P = lib, P
        fn = lambda name, res=ct.c_int: setattr(getattr(lib, f"{P}_{name}"), "restype", res) or getattr(lib, f"{P}_{name}")  # noqa: E731
        self.sizeof = fn("sizeof_ftcal", ct.c_size_t)
        assert fn("sizeof_ftcal_result", ct.c_size_t)() == ct.sizeof(FtcalResult)
        self.error = fn("ftcal_error", ct.c_char_p)
        self.buf = ct.create_string_buffer(self.sizeof())
        fn("ftcal_reset", None)(self.buf)

    def add(self, q, w) -> int:
        D = lambda a: (ct.c_double * len(a))(*map(float, a))  # noqa: E731
        return getattr(self.lib, f"{self.P}_ftcal_add")(self.buf, D(q), D(w))

    def solve(self, cond_max=0.0) -> tuple[int, FtcalResult]:
        res = FtcalResult()
        rc = getattr(self.lib, f"{self.P}_ftcal_solve")(self.buf, ct.c_double(cond_max), ct.byref(res))
        assert self.error(rc).decode() in CODES
        return rc, res


@pytest.fixture(scope="module")
def lwr():
    from hicgen import load_controller
    from hicgen.config import load_robot_config

    ctrl = load_controller(ROOT / "generated" / ROBOT)
    return ctrl, load_robot_config(ROOT / f"hicgen/robots/{ROBOT}/robot.toml")


def _poses(cfg):
    out = []
    for o in CAL_OFFSETS:
        q = np.array(cfg.q_home, float)
        q[-3:] += o
        out.append(q)
    return out


def _py_calibration(cfg):
    return PayloadCalibration(SensorGravity(Robot.of(cfg).model, cfg.frames.sensor))


def test_ftcal_equals_the_python_least_squares(lwr):
    """Same poses and readings (a payload, its bias, noise): theta, condition and residuals as
    hicgen/tasks/ft_calibration.py (numpy lstsq), <= 1e-9 relative."""
    ctrl, cfg = lwr
    rng = np.random.default_rng(7)
    theta_true = np.r_[0.818, 0.818 * np.array([0.002, -0.0025, 0.0888]), -0.4, 7.88, -1.02, -0.749, -0.082, 0.013]
    py, c = _py_calibration(cfg), Ftcal(ctrl.lib, ctrl.prefix)
    poses = _poses(cfg) + [rng.uniform(ctrl.default_params()["q_min"], ctrl.default_params()["q_max"])
                           for _ in range(5)]
    for q in poses:
        w = H_of_g(py.s_g(q)) @ theta_true + rng.normal(0.0, 1.0, 6) * np.r_[[0.05] * 3, [0.0025] * 3]
        py.add(q, w)
        assert c.add(q, w) == CODES["OK"]
    est = py.solve()
    rc, res = c.solve()
    assert rc == CODES["OK"] and res.poses == len(poses)
    theta = np.array(res.theta)
    assert np.linalg.norm(theta - est.theta) <= 1e-9 * np.linalg.norm(est.theta)
    assert abs(res.condition - est.condition) <= 1e-9 * est.condition
    assert np.allclose(res.residual_rms, est.residual_rms, rtol=1e-9, atol=1e-12)
    assert res.mass == theta[0] and np.allclose(res.com, theta[1:4] / theta[0], rtol=1e-15)


def test_ftcal_finds_the_twin_payload_from_static_readings(lwr):
    """MuJoCo's F/T sensor at rest at the calibration poses (w_meas = -(force, torque) + bias): the
    payload of the twin (subtree mass and CoM past the sensor site) and the bias, to 1e-12."""
    ctrl, cfg = lwr
    m = mujoco.MjModel.from_xml_path(str(ROOT / "generated" / ROBOT / "scene.xml"))
    d = mujoco.MjData(m)
    site = m.site("ft_site")
    body = int(site.bodyid[0])
    fa, ta = m.sensor_adr[m.sensor("ft_force").id], m.sensor_adr[m.sensor("ft_torque").id]
    qadr = [m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_bodyid[j] != m.body("object").id]
    bias = np.array([-0.40, 7.88, -1.02, -0.749, -0.082, 0.013])
    c = Ftcal(ctrl.lib, ctrl.prefix)
    for q in _poses(cfg):
        d.qpos[qadr], d.qvel[:] = q, 0.0
        mujoco.mj_forward(m, d)
        assert np.max(np.abs(d.qacc[:len(q)])) < 1e-10  # at rest: the scene's gravcomp holds the arm
        assert c.add(q, -np.r_[d.sensordata[fa:fa + 3], d.sensordata[ta:ta + 3]] + bias) == CODES["OK"]
    rc, res = c.solve()
    assert rc == CODES["OK"]
    mass = m.body_subtreemass[body]
    com = d.site_xmat[site.id].reshape(3, 3).T @ (d.subtree_com[body] - d.site_xpos[site.id])
    assert abs(res.mass - mass) <= 1e-12 * mass
    assert np.max(np.abs(np.array(res.com) - com)) <= 1e-12
    assert np.max(np.abs(np.array(res.theta[4:]) - bias)) <= 1e-12
    assert max(res.residual_rms) <= 1e-12


def test_ftcal_refuses_too_few_degenerate_and_bad_poses(lwr):
    ctrl, cfg = lwr
    py = _py_calibration(cfg)
    theta = np.r_[0.8, 0.001, -0.002, 0.07, 0.1, 0.2, 0.3, 0.01, 0.02, 0.03]
    reading = lambda q: H_of_g(py.s_g(q)) @ theta  # noqa: E731

    c = Ftcal(ctrl.lib, ctrl.prefix)
    for q in _poses(cfg)[:2]:
        c.add(q, reading(q))
    rc, res = c.solve()
    assert rc == CODES["TOO_FEW_POSES"] and res.poses == 2 and not any(res.theta)

    # turning only the first joint (about the vertical) leaves gravity in S unchanged: rank deficient
    c = Ftcal(ctrl.lib, ctrl.prefix)
    for a in np.linspace(-1.0, 1.0, 6):
        q = np.array(cfg.q_home, float)
        q[0] = a
        assert c.add(q, reading(q)) == CODES["OK"]
    rc, res = c.solve()
    assert rc == CODES["DEGENERATE"] and res.condition > 1e8 and not any(res.theta)
    # three gravity directions close together: finite condition above the bound; a looser bound accepts
    c = Ftcal(ctrl.lib, ctrl.prefix)
    for i, a in enumerate(np.linspace(-1.0, 1.0, 6)):
        q = np.array(cfg.q_home, float)
        q[0], q[-2] = a, q[-2] + 1e-3 * (i % 3)  # three wrist angles 1 mrad apart
        c.add(q, reading(q))
    rc, res = c.solve()
    assert rc == CODES["DEGENERATE"] and 1e4 < res.condition < 1e12
    rc2, res2 = c.solve(cond_max=10 * res.condition)
    assert rc2 == CODES["OK"] and abs(res2.mass - theta[0]) < 1e-6

    c = Ftcal(ctrl.lib, ctrl.prefix)
    q = np.array(cfg.q_home, float)
    assert c.add(np.r_[q[:-1], np.nan], reading(q)) == CODES["BAD_INPUT"]
    assert c.add(q, np.r_[reading(q)[:5], np.inf]) == CODES["BAD_INPUT"]
    for _ in range(64):
        assert c.add(q, reading(q)) == CODES["OK"]
    assert c.add(q, reading(q)) == CODES["FULL"]


def test_the_refusal_test_catches_a_solver_without_the_condition_check(tmp_path, lwr):
    """The degenerate-pose refusal above fails on a solver whose condition check is removed."""
    ctrl, cfg = lwr
    gen = tmp_path / ROBOT
    shutil.copytree(ROOT / "generated" / ROBOT, gen)
    src = gen / f"{ROBOT}_ftcal.c"
    check = f"  if (!(out->condition <= cond_max)) return {ROBOT.upper()}_FTCAL_DEGENERATE;\n"
    assert check in src.read_text()
    src.write_text(src.read_text().replace(check, ""))
    lib = ct.CDLL(str(build.build_library(gen, f"hicgen_{ROBOT}", build=tmp_path / "build")))
    py = _py_calibration(cfg)
    c = Ftcal(lib, ROBOT)
    for a in np.linspace(-1.0, 1.0, 6):
        q = np.array(cfg.q_home, float)
        q[0] = a
        c.add(q, H_of_g(py.s_g(q)) @ np.r_[0.8, 0.001, -0.002, 0.07, 0.1, 0.2, 0.3, 0.01, 0.02, 0.03])
    rc, res = c.solve()
    assert rc != CODES["DEGENERATE"]  # the mutant accepts the rank-deficient poses

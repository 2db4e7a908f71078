# hicgen: URDF -> generated hybrid impedance controller (C) -> MuJoCo.
# `make demo` and `make test` set everything up on a fresh machine.
ROBOT      ?= lwr4plus
CONFIG     ?= hicgen/robots/$(ROBOT)/robot.toml
VENV       := .venv
PY         := $(VENV)/bin/python
VENV_STAMP := $(VENV)/.installed
PYTHON3    ?= python3
GEN        := generated/$(ROBOT)

.PHONY: setup exporter generate generate-all check-generated inspect test demo scenarios fuzz bench clean lib install examples

setup: $(VENV_STAMP)

$(VENV_STAMP): pyproject.toml
	@echo "[setup] Python venv and packages (casadi, pin, mujoco, example-robot-data, ...): 1-3 min on a fresh machine"
	test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install --progress-bar off -e ".[test]"
	touch $@

include hicgen/exporter/build.mk

exporter: $(EXPORTER)

# Derivation + code generation into generated/<robot>/ (committed). The primitives are exported once
# per content key (build/primitives/<key>/: URDF texts, frames, exporter sources) and reused after.
generate: $(EXPORTER) | $(VENV_STAMP)
	$(PY) -m hicgen.cli generate --config $(CONFIG) --out $(GEN)

# Fails when `make generate` would change a committed generated/<robot>/ (every shipped robot).
SHIPPED := $(patsubst hicgen/robots/%/robot.toml,%,$(wildcard hicgen/robots/*/robot.toml))
check-generated: $(EXPORTER) | $(VENV_STAMP)
	@for r in $(SHIPPED); do \
	  rm -rf build/regen/$$r && \
	  $(PY) -m hicgen.cli generate --config hicgen/robots/$$r/robot.toml --out build/regen/$$r > /dev/null && \
	  diff -r generated/$$r build/regen/$$r && echo "generated/$$r is up to date" || exit 1; \
	done

# Every shipped robot (hicgen/robots/*/robot.toml).
generate-all: $(EXPORTER) | $(VENV_STAMP)
	@for r in $(SHIPPED); do $(PY) -m hicgen.cli generate --config hicgen/robots/$$r/robot.toml || exit 1; done

inspect: $(EXPORTER) | $(VENV_STAMP)
	$(PY) -m hicgen.cli inspect --config $(CONFIG) --report out/inspect/derivation.md

test: check-generated
	$(PY) -m pytest -q; rc=$$?; if [ $$rc -eq 5 ]; then echo "pytest collected no tests"; exit 1; fi; exit $$rc

# Offscreen pictures: OSMesa when Debian's libosmesa6 is there, else EGL; the demo says when neither works.
GL := $(shell ldconfig -p 2>/dev/null | grep -q libOSMesa && echo osmesa || echo egl)

demo: $(VENV_STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-$(GL)} $(PY) -m hicgen.cli demo --config $(CONFIG) --generated $(GEN) --out out/demo

scenarios: $(VENV_STAMP)
	$(PY) -m hicgen.cli scenarios --config $(CONFIG) --generated $(GEN) --out out/scenarios

# The runtime's claims under adversarial inputs: ASan + UBSan (1e6 operations per robot), valgrind,
# libFuzzer when clang is installed. A short version runs in `make test` (tests/test_fuzz.py).
FUZZ_FLAGS ?=
fuzz: $(VENV_STAMP)
	$(PY) fuzz/run.py $(FUZZ_FLAGS)

# --- clib: the C library, no Python needed (plain make + cc over the committed generated/<robot>/) -------
# `make lib`: build/lib/<robot>/libhicgen_<robot>.{a,so} with the flags of hicgen/codegen/build.py (read
# from generated/<robot>/build.mk). `make install PREFIX=<dir>`: headers, libraries, pkg-config file,
# CMake package (find_package(hicgen_<robot>), target hicgen::<robot>). Every shipped robot, or ROBOT=...
PREFIX     ?= /usr/local
LIB_ROBOTS := $(if $(filter command line environment,$(origin ROBOT)),$(ROBOT),$(SHIPPED))
LIB_MAKE    = $(MAKE) --no-print-directory -f hicgen/codegen/lib.mk GEN=generated/$$r OUT=build/lib/$$r

lib:
	@for r in $(LIB_ROBOTS); do $(LIB_MAKE) lib || exit 1; done

install:
	@for r in $(LIB_ROBOTS); do $(LIB_MAKE) install PREFIX=$(PREFIX) DESTDIR=$(DESTDIR) || exit 1; done

# The plain-C closed loop on MuJoCo's C API (examples/c; MuJoCo from the venv's wheel) and the
# ros2_control/FRI-shaped C++ example (examples/cpp, LWR4+). Run: make -C examples/c run; make -C examples/cpp run
examples: | $(VENV_STAMP)
	@$(MAKE) --no-print-directory lib ROBOT="$(sort $(ROBOT) lwr4plus)"
	$(MAKE) --no-print-directory -C examples/c ROBOT=$(ROBOT) PYTHON=$(abspath $(PY))
	$(MAKE) --no-print-directory -C examples/cpp
# --- end clib ------------------------------------------------------------------------------------------

# --- campaign: randomized fault runs of the contact task (issue 10; hicgen/tasks/campaign.py) -------------
# `make campaign`: 11 perturbation kinds x 20 single runs + 60 mixed, in parallel on the cores; writes
# out/campaign/summary.json and the worst runs' force plots; exits 1 if a run is UNSAFE or a kind with
# >= 20 runs succeeds in < 95 %. CAMPAIGN_FLAGS: --runs-per-kind N --mixed M --mode single|mixed|both
# --kinds a,b --seed S --workers W --plots K --set PARAM=V (e.g. --set F_contact_max=25)
.PHONY: campaign
CAMPAIGN_FLAGS ?=
campaign: $(VENV_STAMP)
	$(PY) -m hicgen.tasks.campaign --config $(CONFIG) --out out/campaign $(CAMPAIGN_FLAGS)
# --- end campaign -------------------------------------------------------------------------------------------

BENCH_FLAGS ?=

bench: $(EXPORTER) | $(VENV_STAMP)
	$(PY) bench/run.py --config $(CONFIG) --out out/bench $(BENCH_FLAGS)

clean:
	rm -rf build out .pytest_cache

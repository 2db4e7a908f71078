# hicgen: URDF -> generated hybrid impedance controller (C) -> MuJoCo.
# `make demo` and `make test` set everything up on a fresh machine.
ROBOT      ?= lwr4plus
CONFIG     ?= hicgen/robots/$(ROBOT)/robot.toml
VENV       := .venv
PY         := $(VENV)/bin/python
VENV_STAMP := $(VENV)/.installed
PYTHON3    ?= python3
PRIMS      := build/$(ROBOT)/primitives
GEN        := generated/$(ROBOT)

.PHONY: setup exporter primitives generate check-generated inspect test demo scenarios bench clean

setup: $(VENV_STAMP)

$(VENV_STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test]"
	touch $@

include hicgen/exporter/build.mk

exporter: $(EXPORTER)

# Symbolic primitives of the robot (serialized casadi Functions), re-exported when the model changes.
$(PRIMS)/.stamp: $(EXPORTER) $(CONFIG) $(wildcard hicgen/robots/$(ROBOT)/*.urdf) hicgen/exporter/__init__.py hicgen/model.py | $(VENV_STAMP)
	$(PY) -m hicgen.cli export --config $(CONFIG) --out $(PRIMS) --exporter $(EXPORTER)
	touch $@

primitives: $(PRIMS)/.stamp

# Derivation + code generation into generated/<robot>/ (committed).
generate: $(PRIMS)/.stamp
	$(PY) -m hicgen.cli generate --config $(CONFIG) --primitives $(PRIMS) --out $(GEN)

# Fails when `make generate` would change the committed generated/<robot>/.
check-generated: $(PRIMS)/.stamp
	rm -rf build/$(ROBOT)/regen
	$(PY) -m hicgen.cli generate --config $(CONFIG) --primitives $(PRIMS) --out build/$(ROBOT)/regen
	diff -r $(GEN) build/$(ROBOT)/regen && echo "generated/$(ROBOT) is up to date"

inspect: $(PRIMS)/.stamp
	$(PY) -m hicgen.cli inspect --config $(CONFIG) --primitives $(PRIMS) --report out/inspect/derivation.md

test: check-generated
	$(PY) -m pytest -q; rc=$$?; if [ $$rc -eq 5 ]; then echo "pytest collected no tests"; exit 1; fi; exit $$rc

# Offscreen pictures: OSMesa when Debian's libosmesa6 is there, else EGL; the demo says when neither works.
GL := $(shell ldconfig -p 2>/dev/null | grep -q libOSMesa && echo osmesa || echo egl)

demo: $(VENV_STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-$(GL)} $(PY) -m hicgen.cli demo --config $(CONFIG) --out out/demo

scenarios: $(VENV_STAMP)
	$(PY) -m hicgen.cli scenarios --config $(CONFIG) --out out/scenarios

BENCH_FLAGS ?=

bench: $(PRIMS)/.stamp
	$(PY) bench/run.py --config $(CONFIG) --out out/bench $(BENCH_FLAGS)

clean:
	rm -rf build out .pytest_cache

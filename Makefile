# hicgen: URDF -> generated hybrid impedance controller (C) -> MuJoCo.
# `make demo` and `make test` set everything up on a fresh machine.
ROBOT      ?= lwr4plus
CONFIG     ?= hicgen/robots/$(ROBOT)/robot.toml
VENV       := .venv
PY         := $(VENV)/bin/python
VENV_STAMP := $(VENV)/.installed
PYTHON3    ?= python3
GEN        := generated/$(ROBOT)

.PHONY: setup exporter generate generate-all check-generated inspect test demo scenarios fuzz bench clean

setup: $(VENV_STAMP)

$(VENV_STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test]"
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
	MUJOCO_GL=$${MUJOCO_GL:-$(GL)} $(PY) -m hicgen.cli demo --config $(CONFIG) --out out/demo

scenarios: $(VENV_STAMP)
	$(PY) -m hicgen.cli scenarios --config $(CONFIG) --out out/scenarios

# The runtime's claims under adversarial inputs: ASan + UBSan (1e6 operations per robot), valgrind,
# libFuzzer when clang is installed. A short version runs in `make test` (tests/test_fuzz.py).
FUZZ_FLAGS ?=
fuzz: $(VENV_STAMP)
	$(PY) fuzz/run.py $(FUZZ_FLAGS)

BENCH_FLAGS ?=

bench: $(EXPORTER) | $(VENV_STAMP)
	$(PY) bench/run.py --config $(CONFIG) --out out/bench $(BENCH_FLAGS)

clean:
	rm -rf build out .pytest_cache

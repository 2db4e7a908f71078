# examples/c/Makefile -- the plain-C closed loop: MuJoCo's C API (plant) + the generated runtime (controller).
#
#   make                      build build/<robot>/hicgen_task against ../../generated/<robot>/ and the
#                             library of `make lib` (../../build/lib/<robot>/libhicgen_<robot>.a)
#   make run                  run it on ../../generated/<robot>/scene.xml (ARGS="--seed 1 --log run.csv")
#   make ROBOT=panda          another generated robot
#   make HICGEN_CFLAGS="$(pkg-config --cflags hicgen_lwr4plus)" HICGEN_LIBS="$(pkg-config --libs hicgen_lwr4plus)"
#                             against an installed library (`make install PREFIX=...` at the top)
#
# MuJoCo: headers and libmujoco.so ship in the `mujoco` wheel; MUJOCO_DIR is that package's folder, found
# with PYTHON (the repository's venv if there is one), or set it: make MUJOCO_DIR=/path/to/site-packages/mujoco
ROBOT  ?= lwr4plus
ROOT   ?= ../..
OUT    ?= build/$(ROBOT)
PYTHON ?= $(firstword $(wildcard $(ROOT)/.venv/bin/python) python3)
ifeq ($(origin MUJOCO_DIR),undefined)
MUJOCO_DIR := $(shell $(PYTHON) -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))' 2>/dev/null)
endif
MUJOCO_LIB    ?= $(firstword $(wildcard $(MUJOCO_DIR)/libmujoco.so*))
HICGEN_CFLAGS ?= -I$(ROOT)/generated/$(ROBOT)
HICGEN_LIBS   ?= $(ROOT)/build/lib/$(ROBOT)/libhicgen_$(ROBOT).a -lm
CFLAGS        ?= -O2 -g
WARNINGS      := -std=c99 -Wall -Wextra -Wpedantic -Wshadow -Werror
UPPER         := $(shell echo $(ROBOT) | tr a-z A-Z)
SRCS          := main.c plant.c ik.c stats.c

.PHONY: all run clean check-mujoco
all: $(OUT)/hicgen_task

check-mujoco:
	@test -n "$(MUJOCO_LIB)" || { echo "examples/c: MuJoCo not found (MUJOCO_DIR='$(MUJOCO_DIR)'); pip install mujoco or set MUJOCO_DIR" >&2; exit 1; }

# robot.h: which generated controller hic.h names (HIC(step_hic) = <robot>_step_hic)
$(OUT)/robot.h: Makefile
	@mkdir -p $(OUT)
	@{ echo '/* robot.h -- written by examples/c/Makefile for ROBOT=$(ROBOT); do not edit. */'; \
	   echo '#include "$(ROBOT)_ftcal.h" /* includes $(ROBOT).h */'; \
	   echo '#include "$(ROBOT)_law.h"'; \
	   echo '#define ROBOT $(ROBOT)'; \
	   echo '#define NJ $(UPPER)_NJ'; \
	   echo '#define HIC_BUILD_ID $(UPPER)_BUILD_ID'; \
	   echo '#define HIC_ABI_VERSION $(UPPER)_ABI_VERSION'; \
	   echo '#define HIC_HICGEN_VERSION $(UPPER)_HICGEN_VERSION'; } > $@

$(OUT)/hicgen_task: $(SRCS) hic.h ik.h plant.h stats.h $(OUT)/robot.h $(filter %.a %.so,$(HICGEN_LIBS)) | check-mujoco
	$(CC) $(WARNINGS) $(CFLAGS) -I$(OUT) -I. $(HICGEN_CFLAGS) -isystem $(MUJOCO_DIR)/include $(SRCS) -o $@ \
	  $(HICGEN_LIBS) $(MUJOCO_LIB) -Wl,-rpath,$(MUJOCO_DIR) -lm

run: $(OUT)/hicgen_task
	$(OUT)/hicgen_task --scene $(ROOT)/generated/$(ROBOT)/scene.xml $(ARGS)

clean:
	rm -rf build

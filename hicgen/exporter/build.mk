# Build rule for the Pinocchio<casadi::SX> exporter, included by the top-level Makefile.
# Headers and libraries come from the pin, cmeel-* and casadi wheels in the venv. The paths are
# recursive variables: they are read when the rule runs, after the venv exists (fresh clone).
#
# The four sources (export.cpp: model loading, snapping, output; export_inertia.cpp: CRBA, M^-1;
# export_bias.cpp: RNEA, gravity; export_frames.cpp: frame kinematics) are compiled as ONE
# translation unit at -O0, with Pinocchio instantiated for the 8 revolute/prismatic joint types
# only (exporter.hpp): 36 s of CPU and 1.9 GB where the one-unit -O1 exporter with Pinocchio's
# 25-joint collection took 115 s and 4.2 GB. Four units built in parallel instantiate the model and
# data templates four times (70 s of CPU): slower on a loaded 2-core machine, and no faster on a
# quiet one. The exporter runs once per robot (~0.05 s at -O0). Variants: bench/exporter_build.py.
SITE       = $(shell $(PY) -c "import sysconfig;print(sysconfig.get_paths()['purelib'])" 2>/dev/null)
CMEEL      = $(SITE)/cmeel.prefix
CASADI     = $(SITE)/casadi
EXPORTER  := build/exporter/hicgen-export
EXPORTER_DIR  := hicgen/exporter
EXPORTER_SRCS := $(addprefix $(EXPORTER_DIR)/,export.cpp export_inertia.cpp export_bias.cpp export_frames.cpp)
EXPORTER_OPT  ?= -O0
EXPORTER_CXXFLAGS = -std=c++17 $(EXPORTER_OPT) -w \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
  -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
  -I$(CMEEL)/include -I$(CMEEL)/include/eigen3 -I$(CMEEL)/include/urdfdom \
  -I$(CMEEL)/include/urdfdom_headers -I$(CASADI)/include
EXPORTER_LDFLAGS = -L$(CMEEL)/lib -L$(CASADI) \
  -lpinocchio_parsers -lpinocchio_default -lcasadi -lurdfdom_model \
  -Wl,-rpath,$(CMEEL)/lib -Wl,-rpath,$(CASADI)

$(EXPORTER): $(EXPORTER_SRCS) $(EXPORTER_DIR)/exporter.hpp $(EXPORTER_DIR)/build.mk | $(VENV_STAMP)
	@mkdir -p $(dir $@)
	@printf '#include "%s"\n' $(abspath $(EXPORTER_SRCS)) > $@.unity.cpp
	@echo "  [exporter] compiling $(notdir $(EXPORTER_SRCS)) as one C++ unit (once; ~40 s, ~2 GB RAM) ..."
	@t0=$$(date +%s); $(CXX) $(EXPORTER_CXXFLAGS) -o $@.tmp $@.unity.cpp $(EXPORTER_LDFLAGS) && mv $@.tmp $@ && \
	  rm -f $@.unity.cpp && echo "  [exporter] built $@ in $$(( $$(date +%s) - t0 )) s"

# Build rule for the Pinocchio<casadi::SX> exporter, included by the top-level Makefile.
# Headers and libraries come from the pin, cmeel-* and casadi wheels in the venv. The paths are
# recursive variables: they are read when the rule runs, after the venv exists (fresh clone).
#
# Four translation units (export.cpp: model loading and output; export_inertia.cpp: CRBA, M^-1;
# export_bias.cpp: RNEA, gravity; export_frames.cpp: frame kinematics), compiled EXPORTER_JOBS at
# a time by a sub-make, at -O0: the exporter runs once per robot (~0.3 s), its compile is what
# costs. Measured variants (-O0/-O1, 1 or 4 TUs, joint collection, precompiled header): bench/README.md.
SITE       = $(shell $(PY) -c "import sysconfig;print(sysconfig.get_paths()['purelib'])" 2>/dev/null)
CMEEL      = $(SITE)/cmeel.prefix
CASADI     = $(SITE)/casadi
EXPORTER  := build/exporter/hicgen-export
EXPORTER_DIR  := hicgen/exporter
EXPORTER_SRCS := $(addprefix $(EXPORTER_DIR)/,export.cpp export_inertia.cpp export_bias.cpp export_frames.cpp)
EXPORTER_OBJDIR := build/exporter/obj
EXPORTER_OBJS = $(patsubst $(EXPORTER_DIR)/%.cpp,$(EXPORTER_OBJDIR)/%.o,$(EXPORTER_SRCS))
EXPORTER_JOBS ?= 2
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
	@echo "building the Pinocchio<casadi::SX> exporter (once): 4 C++ units, $(EXPORTER_JOBS) at a time, ~1-2 min, ~1.4 GB RAM each"
	@$(MAKE) --no-print-directory -j$(EXPORTER_JOBS) -f $(EXPORTER_DIR)/build.mk PY=$(PY) \
	  EXPORTER_OBJDIR=$(EXPORTER_OBJDIR) EXPORTER_OPT="$(EXPORTER_OPT)" exporter-objects
	@echo "  [exporter] link $@"
	@$(CXX) -o $@.tmp $(EXPORTER_OBJS) $(EXPORTER_LDFLAGS) && mv $@.tmp $@

.PHONY: exporter-objects
exporter-objects: $(EXPORTER_OBJS)

$(EXPORTER_OBJDIR)/%.o: $(EXPORTER_DIR)/%.cpp $(EXPORTER_DIR)/exporter.hpp $(EXPORTER_DIR)/build.mk
	@mkdir -p $(dir $@)
	@echo "  [exporter] compiling $(notdir $<) ..."
	@t0=$$(date +%s); $(CXX) $(EXPORTER_CXXFLAGS) -c -o $@.tmp $< && mv $@.tmp $@ && \
	  echo "  [exporter] $(notdir $<) done in $$(( $$(date +%s) - t0 )) s"

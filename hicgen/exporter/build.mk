# Build rule for the Pinocchio<casadi::SX> exporter, included by the top-level Makefile.
# Headers and libraries come from the pin, cmeel-* and casadi wheels in the venv. The paths are
# recursive variables: they are read when the rule runs, after the venv exists (fresh clone).
SITE       = $(shell $(PY) -c "import sysconfig;print(sysconfig.get_paths()['purelib'])" 2>/dev/null)
CMEEL      = $(SITE)/cmeel.prefix
CASADI     = $(SITE)/casadi
EXPORTER  := build/exporter/hicgen-export
EXPORTER_CXXFLAGS = -std=c++17 -O1 -w \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
  -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
  -I$(CMEEL)/include -I$(CMEEL)/include/eigen3 -I$(CMEEL)/include/urdfdom \
  -I$(CMEEL)/include/urdfdom_headers -I$(CASADI)/include
EXPORTER_LDFLAGS = -L$(CMEEL)/lib -L$(CASADI) \
  -lpinocchio_parsers -lpinocchio_default -lcasadi -lurdfdom_model \
  -Wl,-rpath,$(CMEEL)/lib -Wl,-rpath,$(CASADI)

$(EXPORTER): hicgen/exporter/export.cpp hicgen/exporter/build.mk | $(VENV_STAMP)
	@mkdir -p $(dir $@)
	@echo "building the Pinocchio<casadi::SX> exporter (once; minutes, ~4 GB RAM)"
	$(CXX) $(EXPORTER_CXXFLAGS) -o $@.tmp $< $(EXPORTER_LDFLAGS) && mv $@.tmp $@

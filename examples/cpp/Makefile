# examples/cpp/Makefile -- the ros2_control / FRI-shaped integration example against a stub robot.
#
#   make         build build/fri_example (OUT=build) against ../../generated/lwr4plus and `make lib`'s static library
#   make run     run it with params.txt
#   make HICGEN_CFLAGS="$(pkg-config --cflags hicgen_lwr4plus)" HICGEN_LIBS="$(pkg-config --libs hicgen_lwr4plus)"
#                against an installed library; in CMake: find_package(hicgen_lwr4plus 3) + hicgen::lwr4plus
ROOT          ?= ../..
HICGEN_CFLAGS ?= -I$(ROOT)/generated/lwr4plus
HICGEN_LIBS   ?= $(ROOT)/build/lib/lwr4plus/libhicgen_lwr4plus.a -lm
CXXFLAGS      ?= -O2 -g
OUT           ?= build
WARNINGS      := -std=c++17 -Wall -Wextra -Wpedantic -Wshadow -Werror
SRCS          := main.cpp hicgen_fri_system.cpp params_file.cpp

.PHONY: all run clean
all: $(OUT)/fri_example

$(OUT)/fri_example: $(SRCS) hicgen_fri_system.hpp params_file.hpp stub_fri.hpp $(filter %.a %.so,$(HICGEN_LIBS))
	@mkdir -p $(OUT)
	$(CXX) $(WARNINGS) $(CXXFLAGS) $(HICGEN_CFLAGS) $(SRCS) -o $@ $(HICGEN_LIBS)

run: $(OUT)/fri_example
	$(OUT)/fri_example params.txt

clean:
	rm -rf build

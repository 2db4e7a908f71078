// params_file.hpp -- runtime parameters from a text file, by the names of the generated header:
//
//   # comment
//   K_f = 0.07 0.07 0.07          # a field's values in order
//   approach_K_p = 700            # one value for an array fills every element
//
// Starts from lwr4plus_default_params (the config's values as generated) and overrides what the file
// names, found through lwr4plus_param_info (name, offset, size); the ranges are checked with
// lwr4plus_bad_param. Errors name the file, the line and the parameter.
#pragma once

#include <string>

#include "lwr4plus.h"

namespace hicgen_example {

// Fills *p; returns "" or the error ("params.txt:3: unknown parameter 'K_ff'").
std::string load_params(const std::string& path, lwr4plus_params* p);

}  // namespace hicgen_example

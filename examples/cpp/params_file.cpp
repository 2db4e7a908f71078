// params_file.cpp -- see params_file.hpp.
#include "params_file.hpp"

#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

namespace hicgen_example {

std::string load_params(const std::string& path, lwr4plus_params* p) {
  lwr4plus_default_params(p);
  std::ifstream in(path);
  if (!in) return path + ": cannot open";
  double* fields = reinterpret_cast<double*>(p);  // the params struct is doubles only (param_info offsets)
  std::string line;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    line = line.substr(0, line.find('#'));
    const auto eq = line.find('=');
    std::istringstream lhs(line.substr(0, eq));
    std::string name;
    if (!(lhs >> name)) continue;  // blank or comment
    if (eq == std::string::npos) return where + "expected 'name = value ...'";
    std::istringstream rhs(line.substr(eq + 1));
    std::vector<double> values;
    std::string tok;
    while (rhs >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0') return where + "'" + tok + "' is not a number (" + name + ")";
      values.push_back(v);
    }
    int i = 0, size = 0;
    std::size_t offset = 0;
    const char* found = nullptr;
    for (; (found = lwr4plus_param_info(i, &offset, &size, nullptr, nullptr)) != nullptr; ++i)
      if (name == found) break;
    if (!found) return where + "unknown parameter '" + name + "' (see lwr4plus.h, lwr4plus_params)";
    if (values.size() != static_cast<std::size_t>(size) && values.size() != 1)
      return where + "'" + name + "' takes " + std::to_string(size) + " values (or 1 for all), got " +
             std::to_string(values.size());
    for (int k = 0; k < size; ++k) fields[offset + k] = values.size() == 1 ? values[0] : values[k];
  }
  int index = 0;
  if (const char* bad = lwr4plus_bad_param(p, &index)) {
    for (int i = 0; const char* name = lwr4plus_param_info(i, nullptr, nullptr, nullptr, nullptr); ++i) {
      std::size_t offset = 0;
      int size = 0;
      const double *lo = nullptr, *hi = nullptr;
      lwr4plus_param_info(i, &offset, &size, &lo, &hi);
      const double v = fields[offset + index];
      if (std::strcmp(name, bad) == 0 && !(v >= lo[index] && v <= hi[index])) {
        std::ostringstream msg;
        msg << path << ": " << bad << "[" << index << "] = " << v << " is outside [" << lo[index] << ", "
            << hi[index] << "]";
        return msg.str();
      }
    }
    return path + ": parameter " + bad + "[" + std::to_string(index) + "] violates a constraint (lwr4plus.h)";
  }
  return "";
}

}  // namespace hicgen_example

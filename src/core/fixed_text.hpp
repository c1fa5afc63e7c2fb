// A number as fixed-point text with `digits` decimals: how the verdict's reasons and the advice
// write their figures (one formatting, so a refusal line and its advice read alike).
#pragma once

#include <sstream>
#include <string>

namespace facereg {

inline std::string fixed_text(double v, int digits = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

}  // namespace facereg

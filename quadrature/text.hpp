#pragma once
// A number in an error message or a verdict: significant digits, in exponent form when the number
// is far from 1 (std::to_string prints "%f": 1e-300 as 0.000000, 1e300 as 301 digits).
#include <cstdio>
#include <string>

namespace vrquad {

inline std::string to_text(double x, int digits = 6) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*g", digits, x);
  return text;
}

}  // namespace vrquad

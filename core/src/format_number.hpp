#pragma once

// Numbers in error messages: six significant digits, so 1e-9 reads "1e-09", not std::to_string's
// "0.000000". Private to core/src.

#include <cstdio>
#include <string>

namespace apsis {

inline std::string format_number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

}  // namespace apsis

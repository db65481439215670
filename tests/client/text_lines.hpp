#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace apsis::client::testing {

// The lines of a program's output, without their '\n'.
inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace apsis::client::testing

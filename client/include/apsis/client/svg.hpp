#pragma once

// Small helpers shared by the client's SVG plots (fit.cpp, trade.cpp).

#include <string>
#include <string_view>
#include <vector>

namespace apsis::client::svg {

// Text with <, >, & and " escaped for use in SVG text and attribute values.
std::string xml_escape(std::string_view text);

// "Nice" tick values (1, 2 or 5 times a power of ten apart) covering [lo, hi], about `count`.
std::vector<double> nice_ticks(double lo, double hi, int count);

}  // namespace apsis::client::svg

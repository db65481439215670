#pragma once

// Small helpers shared by the client's SVG plots (fit.cpp, trade.cpp, plan_plot.cpp).

#include <string>
#include <string_view>
#include <vector>

namespace apsis::client::svg {

// Text with <, >, & and " escaped for use in SVG text and attribute values.
std::string xml_escape(std::string_view text);

// Hours for spans under two days, else days: one unit for a whole table or plot.
struct TimeUnit {
  double seconds;
  const char* name;       // "h" or "days"
  const char* axis_name;  // "hours" or "days"
  double of(double s) const { return s / seconds; }
};
TimeUnit time_unit_for(double longest_s);

// "Nice" tick values (1, 2 or 5 times a power of ten apart) covering [lo, hi], about `count`.
std::vector<double> nice_ticks(double lo, double hi, int count);

}  // namespace apsis::client::svg

// `apsis plan --plot FILE.svg`: the transfer's history in five stacked panels sharing one time
// axis (hours, or days past two days): semi-major axis, eccentricity, inclination, mass ratio,
// and the thrust direction in RTN as two angles (in-plane from the transverse axis toward the
// radial one, and out of the plane). Each arc is shaded by its kind behind every panel.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "apsis/client/format.hpp"
#include "apsis/client/svg.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;

constexpr double kDegPerRad = 57.29577951308232;

// Geometry (SVG user units).
constexpr double kLeft = 90.0, kTop = 50.0, kPlotWidth = 640.0, kPanelHeight = 120.0;
constexpr double kPanelGap = 30.0, kLegendX = kLeft + kPlotWidth + 20.0, kDocWidth = kLegendX + 170.0;

struct Series {
  const char* css_class;
  const char* colour;
  const char* label;
  std::function<std::optional<double>(const v1::HistorySample&)> value;
};

struct Panel {
  const char* title;
  std::vector<Series> series;
};

const char* shade_of(v1::ArcKind kind) {
  switch (kind) {
    case v1::ARC_KIND_COAST:
      return "#f0f0f0";
    case v1::ARC_KIND_RAISE_APOGEE:
      return "#dbe9f6";
    case v1::ARC_KIND_PLANE_CHANGE:
      return "#f6e3d0";
    case v1::ARC_KIND_RECIRCULARIZE:
      return "#dcefd9";
    case v1::ARC_KIND_SPIRAL:
      return "#e8defa";
    case v1::ARC_KIND_COMBINED:
      return "#f7dbe4";
    case v1::ARC_KIND_ECLIPSE:
      return "#c8c8c8";
    default:
      return "#ffffff";
  }
}

std::optional<double> thrust_angle(const v1::HistorySample& s, bool in_plane) {
  if (!s.has_thrust_direction_rtn()) return std::nullopt;
  const auto& u = s.thrust_direction_rtn();
  return in_plane ? std::atan2(u.x(), u.y()) * kDegPerRad
                  : std::asin(std::clamp(u.z(), -1.0, 1.0)) * kDegPerRad;
}

std::vector<Panel> panels() {
  return {
      {"Semi-major axis (km)",
       {{"a", "#1f77b4", "a", [](const auto& s) { return std::optional(s.elements().semi_major_axis_km()); }}}},
      {"Eccentricity", {{"e", "#1f77b4", "e", [](const auto& s) { return std::optional(s.eccentricity()); }}}},
      {"Inclination (deg)",
       {{"i", "#1f77b4", "i", [](const auto& s) { return std::optional(s.inclination_deg()); }}}},
      {"Mass ratio m/m0",
       {{"mass", "#1f77b4", "m/m0", [](const auto& s) { return std::optional(s.mass_ratio()); }}}},
      {"Thrust in RTN (deg)",
       {{"in-plane", "#d62728", "in-plane, from T toward R",
         [](const auto& s) { return thrust_angle(s, true); }},
        {"out-of-plane", "#2ca02c", "out of plane, toward N", [](const auto& s) { return thrust_angle(s, false); }}}},
  };
}

}  // namespace

std::string plan_svg(const v1::PlanTransferResponse& plan) {
  const double t_end_s = std::max(plan.transfer_time_s(), 1e-9);
  const svg::TimeUnit unit = svg::time_unit_for(t_end_s);
  const double t_hi = unit.of(t_end_s);
  const auto px = [&](double t_s) { return kLeft + unit.of(t_s) / t_hi * kPlotWidth; };
  const std::vector<Panel> all = panels();
  const double doc_height = kTop + static_cast<double>(all.size()) * (kPanelHeight + kPanelGap) + 40.0;

  std::string out = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0:.0f}\" height=\"{1:.0f}\" "
      "viewBox=\"0 0 {0:.0f} {1:.0f}\" font-family=\"sans-serif\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text class=\"title\" x=\"{2:.1f}\" y=\"28\" font-size=\"16\">Transfer history: {3} arcs, "
      "{4} samples</text>\n",
      kDocWidth, doc_height, kLeft, plan.arcs_size(), plan.history_size());

  for (std::size_t p = 0; p < all.size(); ++p) {
    const Panel& panel = all[p];
    const double top = kTop + static_cast<double>(p) * (kPanelHeight + kPanelGap);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& s : plan.history()) {
      for (const Series& series : panel.series) {
        if (const auto v = series.value(s)) lo = std::min(lo, *v), hi = std::max(hi, *v);
      }
    }
    if (!(lo <= hi)) lo = 0.0, hi = 1.0;
    const double pad = std::max((hi - lo) * 0.08, std::max(std::abs(hi) * 1e-6, 1e-12));
    lo -= pad, hi += pad;
    const auto py = [&](double v) { return top + (hi - v) / (hi - lo) * kPanelHeight; };

    out += fmt::format("<g class=\"panel\" data-title=\"{}\">\n", svg::xml_escape(panel.title));
    for (const auto& arc : plan.arcs()) {
      const double x0 = px(arc.start_time_s());
      const double x1 = px(arc.start_time_s() + arc.duration_s());
      out += fmt::format(
          "<rect class=\"arc {}\" x=\"{:.2f}\" y=\"{:.1f}\" width=\"{:.2f}\" height=\"{:.1f}\" fill=\"{}\"/>\n",
          v1::ArcKind_Name(arc.kind()), x0, top, std::max(0.0, x1 - x0), kPanelHeight, shade_of(arc.kind()));
    }
    out += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#555\"/>\n"
        "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"12\">{}</text>\n",
        kLeft, top, kPlotWidth, kPanelHeight, kLeft, top - 6.0, svg::xml_escape(panel.title));
    for (const double v : svg::nice_ticks(lo, hi, 4)) {
      out += fmt::format("<text x=\"{:.1f}\" y=\"{:.2f}\" font-size=\"10\" text-anchor=\"end\">{:g}</text>\n",
                         kLeft - 6.0, py(v) + 3.5, v);
    }
    for (const Series& series : panel.series) {
      std::string points;
      for (const auto& s : plan.history()) {
        if (const auto v = series.value(s)) {
          points += fmt::format("{:.2f},{:.2f} ", px(s.time_s()), py(*v));
        } else if (!points.empty()) {  // a coast breaks the line
          out += fmt::format("<polyline class=\"series {}\" fill=\"none\" stroke=\"{}\" points=\"{}\"/>\n",
                             series.css_class, series.colour, points);
          points.clear();
        }
      }
      if (!points.empty()) {
        out += fmt::format("<polyline class=\"series {}\" fill=\"none\" stroke=\"{}\" points=\"{}\"/>\n",
                           series.css_class, series.colour, points);
      }
    }
    double legend_y = top + 14.0;
    for (const Series& series : panel.series) {
      out += fmt::format(
          "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" stroke-width=\"2\"/>\n"
          "<text x=\"{4:.1f}\" y=\"{5:.1f}\" font-size=\"10\">{6}</text>\n",
          kLegendX, legend_y, kLegendX + 18.0, series.colour, kLegendX + 22.0, legend_y + 3.5,
          svg::xml_escape(series.label));
      legend_y += 14.0;
    }
    out += "</g>\n";
  }
  // The shared time axis, under the last panel.
  const double axis_y = kTop + static_cast<double>(all.size()) * (kPanelHeight + kPanelGap) - kPanelGap;
  out += "<g class=\"time-axis\" font-size=\"10\">\n";
  for (const double t : svg::nice_ticks(0.0, t_hi, 8)) {
    out += fmt::format("<text x=\"{:.2f}\" y=\"{:.1f}\" text-anchor=\"middle\">{:g}</text>\n",
                       kLeft + t / t_hi * kPlotWidth, axis_y + 14.0, t);
  }
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" font-size=\"12\">Time ({})</text>\n",
                     kLeft + kPlotWidth / 2.0, axis_y + 30.0, unit.axis_name);
  out += "</g>\n";
  // Arc kinds, once.
  // Below the last panel's own legend (two series).
  double key_y = kTop + static_cast<double>(all.size() - 1) * (kPanelHeight + kPanelGap) + 50.0;
  out += "<g class=\"arc-legend\" font-size=\"10\">\n";
  for (const v1::ArcKind kind : {v1::ARC_KIND_RAISE_APOGEE, v1::ARC_KIND_COAST, v1::ARC_KIND_PLANE_CHANGE,
                                 v1::ARC_KIND_RECIRCULARIZE, v1::ARC_KIND_SPIRAL, v1::ARC_KIND_COMBINED, v1::ARC_KIND_ECLIPSE}) {
    out += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"14\" height=\"10\" fill=\"{}\" stroke=\"#999\"/>\n"
        "<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n",
        kLegendX, key_y, shade_of(kind), kLegendX + 20.0, key_y + 9.0, v1::ArcKind_Name(kind));
    key_y += 15.0;
  }
  out += "</g>\n</svg>\n";
  return out;
}

}  // namespace apsis::client

#include "apsis/client/trade.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include "apsis/client/format.hpp"
#include "apsis/client/request.hpp"
#include "apsis/client/svg.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;
using svg::xml_escape;

using svg::TimeUnit;
using svg::time_unit_for;

const v1::PlanTransferResponse* plan_of(const v1::TradePropellantAgainstTimeResponse& point) {
  return point.has_plan() ? &point.plan() : nullptr;
}

// The reference and bounds arrive with the first point.
const v1::TradePropellantAgainstTimeResponse* first_point(const TradePoints& points) {
  const auto first = std::find_if(points.begin(), points.end(),
                                  [](const auto& p) { return p.point_index() == 0; });
  return first == points.end() ? nullptr : &*first;
}

double longest_time_s(const TradePoints& points) {
  double longest = 0.0;
  for (const auto& p : points) {
    longest = std::max(longest, p.max_transfer_time_s());
    if (const auto* plan = plan_of(p)) longest = std::max(longest, plan->transfer_time_s());
  }
  if (const auto* first = first_point(points); first != nullptr && first->has_reference()) {
    longest = std::max(longest, first->reference().transfer_time_s());
  }
  return longest;
}

std::string failure_text(const v1::PlanFailure& failure) {
  std::string text = "no plan";
  if (!failure.type().empty()) text += " (" + failure.type();
  if (!failure.subject().empty()) text += ", " + failure.subject();
  if (!failure.type().empty()) text += ")";
  if (!failure.message().empty()) text += ": " + failure.message();
  return text;
}

TradePoints in_point_order(TradePoints points) {
  std::stable_sort(points.begin(), points.end(),
                   [](const auto& a, const auto& b) { return a.point_index() < b.point_index(); });
  return points;
}

}  // namespace

std::string trade_table(const TradePoints& unsorted) {
  const TradePoints points = in_point_order(unsorted);
  const TimeUnit unit = time_unit_for(longest_time_s(points));
  const auto* first = first_point(points);
  const v1::TransferBounds bounds = first != nullptr ? first->bounds() : v1::TransferBounds();
  std::string out = "Minimum propellant under each transfer-time limit\n";
  out += fmt::format("{:>3}  {:>16}  {:>14}  {:>16}  {:>8}\n", "#",
                     fmt::format("Limit ({})", unit.name), "Delta-v (m/s)",
                     fmt::format("Time ({})", unit.name), "Gap (%)");
  for (const auto& p : points) {
    out += fmt::format("{:>3}  {:>16.3f}  ", p.point_index(), unit.of(p.max_transfer_time_s()));
    if (const auto* plan = plan_of(p)) {
      out += fmt::format("{:>14.1f}  {:>16.3f}  {:>+8.2f}\n", plan->effective_delta_v().total_mps(),
                         unit.of(plan->transfer_time_s()),
                         plan->bounds().gap_to_impulsive_optimum_percent());
    } else {
      out += failure_text(p.failure()) + "\n";
    }
  }
  out += "\n";
  constexpr int kLabelWidth = 18;
  if (first != nullptr && first->has_reference()) {
    const auto& ref = first->reference();
    out += fmt::format("{:<{}}{:.1f} m/s in {:.3f} {} ({}, no limit), gap {:+.2f} %\n",
                       "Paper's strategy", kLabelWidth, ref.effective_delta_v().total_mps(),
                       unit.of(ref.transfer_time_s()), unit.name, strategy_name(ref.strategy()),
                       ref.bounds().gap_to_impulsive_optimum_percent());
  } else if (first != nullptr && first->has_reference_failure()) {
    out += fmt::format("{:<{}}{}\n", "Paper's strategy", kLabelWidth,
                       failure_text(first->reference_failure()));
  }
  if (first != nullptr && first->has_bounds()) {
    out += fmt::format(
        "{:<{}}impulsive optimum {:.1f} m/s, low-thrust limit {:.1f} m/s, Edelbaum {:.1f} m/s\n",
        "Bounds", kLabelWidth, bounds.impulsive_optimum_mps(), bounds.low_thrust_limit_mps(),
        bounds.edelbaum_mps());
  }
  for (const auto& p : points) {
    if (const auto* plan = plan_of(p); plan != nullptr && !plan->served_by().empty()) {
      out += fmt::format("{:<{}}{}\n", "Served by", kLabelWidth, plan->served_by());
      break;
    }
  }
  return out;
}

std::string trade_csv(const TradePoints& unsorted) {
  const TradePoints points = in_point_order(unsorted);
  const auto* first = first_point(points);
  std::string out =
      "point_index,max_transfer_time_s,feasible,total_mps,transfer_time_s,"
      "gap_to_impulsive_optimum_percent,failure_type,failure_subject,failure_message,"
      "reference_total_mps,reference_transfer_time_s,impulsive_optimum_mps,low_thrust_limit_mps,"
      "edelbaum_mps\n";
  std::string shared = ",,,,,";
  if (first != nullptr) {
    const auto& b = first->bounds();
    shared = first->has_reference()
                 ? fmt::format("{},{}", first->reference().effective_delta_v().total_mps(),
                               first->reference().transfer_time_s())
                 : std::string(",");
    shared += fmt::format(",{},{},{}", b.impulsive_optimum_mps(), b.low_thrust_limit_mps(),
                          b.edelbaum_mps());
  }
  const auto quoted = [](const std::string& text) {
    if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
    std::string q = "\"";
    for (const char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  for (const auto& p : points) {
    out += fmt::format("{},{},", p.point_index(), p.max_transfer_time_s());
    if (const auto* plan = plan_of(p)) {
      out +=
          fmt::format("1,{},{},{},,,,", plan->effective_delta_v().total_mps(),
                      plan->transfer_time_s(), plan->bounds().gap_to_impulsive_optimum_percent());
    } else {
      out += fmt::format("0,,,,{},{},{},", quoted(p.failure().type()),
                         quoted(p.failure().subject()), quoted(p.failure().message()));
    }
    out += shared + "\n";
  }
  return out;
}

std::string trade_svg(const TradePoints& unsorted) {
  const TradePoints points = in_point_order(unsorted);
  const auto* first = first_point(points);
  const TimeUnit unit = time_unit_for(longest_time_s(points));

  // Geometry (SVG user units): the plot area, with the legend to its right.
  constexpr double kLeft = 80.0, kTop = 50.0, kWidth = 560.0, kHeight = 360.0;
  constexpr double kLegendX = kLeft + kWidth + 20.0, kDocWidth = kLegendX + 290.0;
  constexpr double kDocHeight = kTop + kHeight + 70.0;

  struct Point {
    double t, dv;
  };
  std::vector<Point> curve;
  for (const auto& p : points) {
    if (const auto* plan = plan_of(p)) {
      curve.push_back({unit.of(plan->transfer_time_s()), plan->effective_delta_v().total_mps()});
    }
  }
  std::sort(curve.begin(), curve.end(), [](const Point& a, const Point& b) { return a.t < b.t; });
  std::optional<Point> reference;
  if (first != nullptr && first->has_reference()) {
    reference = Point{unit.of(first->reference().transfer_time_s()),
                      first->reference().effective_delta_v().total_mps()};
  }
  std::optional<double> impulsive, low_thrust;
  if (first != nullptr && first->has_bounds()) {
    if (first->bounds().impulsive_optimum_mps() > 0.0)
      impulsive = first->bounds().impulsive_optimum_mps();
    if (first->bounds().low_thrust_limit_mps() > 0.0)
      low_thrust = first->bounds().low_thrust_limit_mps();
  }

  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  double v_lo = t_lo, v_hi = -t_lo;
  const auto add = [&](const Point& p) {
    t_lo = std::min(t_lo, p.t), t_hi = std::max(t_hi, p.t);
    v_lo = std::min(v_lo, p.dv), v_hi = std::max(v_hi, p.dv);
  };
  for (const Point& p : curve) add(p);
  if (reference) add(*reference);
  for (const auto& p : points) {  // the limits, so infeasible ones still set the range
    t_lo = std::min(t_lo, unit.of(p.max_transfer_time_s()));
    t_hi = std::max(t_hi, unit.of(p.max_transfer_time_s()));
  }
  for (const auto& bound : {impulsive, low_thrust}) {
    if (bound) v_lo = std::min(v_lo, *bound), v_hi = std::max(v_hi, *bound);
  }
  if (!(t_lo <= t_hi)) t_lo = 0.0, t_hi = 1.0;
  if (!(v_lo <= v_hi)) v_lo = 0.0, v_hi = 1.0;
  const double t_pad = std::max((t_hi - t_lo) * 0.06, std::max(std::abs(t_hi) * 0.05, 1e-3));
  const double v_pad = std::max((v_hi - v_lo) * 0.08, std::max(std::abs(v_hi) * 0.01, 1.0));
  t_lo = std::max(0.0, t_lo - t_pad), t_hi += t_pad;
  v_lo -= v_pad, v_hi += v_pad;
  const auto px = [&](double t) { return kLeft + (t - t_lo) / (t_hi - t_lo) * kWidth; };
  const auto py = [&](double v) { return kTop + (v_hi - v) / (v_hi - v_lo) * kHeight; };

  std::string out = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0:.0f}\" height=\"{1:.0f}\" "
      "viewBox=\"0 0 {0:.0f} {1:.0f}\" font-family=\"sans-serif\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      kDocWidth, kDocHeight);
  out += fmt::format(
      "<text class=\"title\" x=\"{:.1f}\" y=\"28\" font-size=\"16\">Minimum propellant against "
      "transfer time</text>\n",
      kLeft);
  // Grid, ticks and tick labels.
  out += "<g class=\"axes\" font-size=\"11\">\n";
  for (const double t : svg::nice_ticks(t_lo, t_hi, 8)) {
    out += fmt::format(
        "<line x1=\"{0:.2f}\" y1=\"{1:.1f}\" x2=\"{0:.2f}\" y2=\"{2:.1f}\" stroke=\"#e4e4e4\"/>\n"
        "<text x=\"{0:.2f}\" y=\"{3:.1f}\" text-anchor=\"middle\">{4:g}</text>\n",
        px(t), kTop, kTop + kHeight, kTop + kHeight + 16.0, t);
  }
  for (const double v : svg::nice_ticks(v_lo, v_hi, 6)) {
    out += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.2f}\" x2=\"{2:.1f}\" y2=\"{1:.2f}\" stroke=\"#e4e4e4\"/>\n"
        "<text x=\"{3:.1f}\" y=\"{4:.2f}\" text-anchor=\"end\">{5:g}</text>\n",
        kLeft, py(v), kLeft + kWidth, kLeft - 6.0, py(v) + 4.0, v);
  }
  out += fmt::format(
      "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" "
      "stroke=\"black\"/>\n</g>\n",
      kLeft, kTop, kWidth, kHeight);
  out += fmt::format(
      "<text class=\"axis-label\" x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"13\" "
      "text-anchor=\"middle\">Transfer time ({})</text>\n",
      kLeft + kWidth / 2.0, kTop + kHeight + 40.0, unit.name);
  out += fmt::format(
      "<text class=\"axis-label\" x=\"{0:.1f}\" y=\"{1:.1f}\" font-size=\"13\" "
      "text-anchor=\"middle\" transform=\"rotate(-90 {0:.1f} {1:.1f})\">Effective delta-v "
      "(m/s)</text>\n",
      kLeft - 55.0, kTop + kHeight / 2.0);

  // The bounds as labelled horizontal lines.
  struct Bound {
    std::optional<double> value;
    const char* css;
    const char* colour;
    const char* label;
  };
  const Bound bound_lines[] = {
      {impulsive, "bound impulsive-optimum", "#2a8a2a", "impulsive optimum"},
      {low_thrust, "bound low-thrust-limit", "#c07000", "low-thrust limit"}};
  for (const Bound& b : bound_lines) {
    if (!b.value) continue;
    out += fmt::format(
        "<g class=\"{0}\"><line x1=\"{1:.1f}\" y1=\"{2:.2f}\" x2=\"{3:.1f}\" y2=\"{2:.2f}\" "
        "stroke=\"{4}\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>"
        "<text x=\"{5:.1f}\" y=\"{6:.2f}\" font-size=\"11\" fill=\"{4}\" "
        "text-anchor=\"end\">{7} {8:.1f} m/s</text></g>\n",
        b.css, kLeft, py(*b.value), kLeft + kWidth, b.colour, kLeft + kWidth - 6.0,
        py(*b.value) - 5.0, xml_escape(b.label), *b.value);
  }
  // The curve and its points.
  constexpr const char* kCurveColour = "#1f4fbf";
  if (!curve.empty()) {
    std::string pts;
    for (const Point& p : curve) pts += fmt::format("{:.2f},{:.2f} ", px(p.t), py(p.dv));
    pts.pop_back();
    out += fmt::format(
        "<polyline class=\"trade-curve\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\" "
        "points=\"{}\"/>\n",
        kCurveColour, pts);
    for (const Point& p : curve) {
      out += fmt::format(
          "<circle class=\"trade-point\" cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"4\" fill=\"{}\"/>\n",
          px(p.t), py(p.dv), kCurveColour);
    }
  }
  constexpr const char* kReferenceColour = "#c02020";
  if (reference) {
    const double x = px(reference->t), y = py(reference->dv);
    out += fmt::format(
        "<g class=\"reference-point\"><path d=\"M {0:.2f} {1:.2f} L {2:.2f} {3:.2f} L {0:.2f} "
        "{4:.2f} L {5:.2f} {3:.2f} Z\" fill=\"{6}\"/>"
        "<text x=\"{7:.2f}\" y=\"{8:.2f}\" font-size=\"11\" fill=\"{6}\">paper's strategy "
        "{9:.1f} m/s</text></g>\n",
        x, y - 7.0, x + 7.0, y, y + 7.0, x - 7.0, kReferenceColour, x + 10.0, y - 8.0,
        reference->dv);
  }
  // The legend.
  out += fmt::format("<g class=\"legend\" font-size=\"12\">\n");
  double ly = kTop + 10.0;
  out += fmt::format(
      "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" "
      "stroke-width=\"2\"/><circle cx=\"{4:.1f}\" cy=\"{1:.1f}\" r=\"4\" fill=\"{3}\"/>"
      "<text x=\"{5:.1f}\" y=\"{6:.1f}\">minimum propellant</text>\n",
      kLegendX, ly, kLegendX + 28.0, kCurveColour, kLegendX + 14.0, kLegendX + 36.0, ly + 4.0);
  ly += 22.0;
  out += fmt::format(
      "<path d=\"M {0:.1f} {1:.1f} L {2:.1f} {3:.1f} L {0:.1f} {4:.1f} L {5:.1f} {3:.1f} Z\" "
      "fill=\"{6}\"/><text x=\"{7:.1f}\" y=\"{8:.1f}\">paper's strategy (Spencer &amp; "
      "Culp)</text>\n",
      kLegendX + 14.0, ly - 6.0, kLegendX + 20.0, ly, ly + 6.0, kLegendX + 8.0, kReferenceColour,
      kLegendX + 36.0, ly + 4.0);
  for (const Bound& b : bound_lines) {
    ly += 22.0;
    out += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" "
        "stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/><text x=\"{4:.1f}\" y=\"{5:.1f}\">{6}"
        "</text>\n",
        kLegendX, ly, kLegendX + 28.0, b.colour, kLegendX + 36.0, ly + 4.0, xml_escape(b.label));
  }
  out += "</g>\n</svg>\n";
  return out;
}

}  // namespace apsis::client

#include "apsis/client/fit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "apsis/client/channel.hpp"
#include "apsis/client/svg.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;

// Plot geometry (SVG user units).
constexpr double kPanelWidth = 460.0;
constexpr double kPanelHeight = 260.0;
constexpr double kMarginLeft = 70.0;
constexpr double kMarginRight = 20.0;
constexpr double kMarginTop = 30.0;
constexpr double kMarginBottom = 45.0;
constexpr double kPairHeight = kPanelHeight + kMarginTop + kMarginBottom;
constexpr double kDocumentWidth = 2.0 * (kPanelWidth + kMarginLeft + kMarginRight);
// Polylines carry at most this many points (the samples are strided down to it).
constexpr std::size_t kMaxPlotPoints = 4000;
// |difference| below this is drawn at it: the log axis needs a positive floor (far below the
// rounding of e ~ 1 and i ~ 30 deg, ~1e-16 relative).
constexpr double kResidualFloor = 1e-18;

std::string phase_label(v1::Phase phase) {
  switch (phase) {
    case v1::PHASE_FIRST_BURN:
      return "first burn";
    case v1::PHASE_PLANE_CHANGE:
      return "plane change";
    case v1::PHASE_RECIRCULARIZATION:
      return "recircularization";
    case v1::PHASE_TRIM:
      return "trim";
    default:
      return "unknown";
  }
}

std::string quantity_label(v1::FitQuantity quantity) {
  return quantity == v1::FIT_QUANTITY_INCLINATION_DEG ? "i (deg)" : "e";
}

std::string basis_label(v1::FitBasis basis) {
  switch (basis) {
    case v1::FIT_BASIS_FOURIER:
      return "fourier";
    case v1::FIT_BASIS_POLYNOMIAL:
      return "polynomial";
    case v1::FIT_BASIS_LINE:
      return "line";
    default:
      return "unknown";
  }
}

using svg::xml_escape;

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  // A non-empty range (a constant is widened so it can be drawn).
  void settle() {
    if (!(lo <= hi)) lo = 0.0, hi = 1.0;
    if (hi - lo <= std::abs(hi) * 1e-12 + 1e-300) {
      const double pad = std::max(std::abs(hi) * 1e-6, 1e-12);
      lo -= pad;
      hi += pad;
    }
  }
};

// Maps data to one panel's pixels.
struct Axes {
  double x0, y0;  // panel origin (top-left of the plotting area)
  Range t, y;
  double px(double t_s) const { return x0 + (t_s - t.lo) / (t.hi - t.lo) * kPanelWidth; }
  double py(double v) const { return y0 + (y.hi - v) / (y.hi - y.lo) * kPanelHeight; }
};

// How a curve is drawn: the history wide and dark, the fit thin and dashed over it, so the
// history stays visible where the two coincide (everywhere, at the paper's counts).
struct Stroke {
  const char* colour;
  double width = 1.0;
  const char* dash = "";  // SVG stroke-dasharray, empty: solid
};
constexpr Stroke kHistoryStroke{"#555", 3.0, ""};
constexpr Stroke kFitStroke{"red", 1.2, "6 4"};

std::string polyline(const Axes& axes, const std::vector<double>& t, const std::vector<double>& v,
                     const char* css_class, const Stroke& stroke) {
  std::string points;
  const std::size_t stride =
      std::max<std::size_t>(1, (t.size() + kMaxPlotPoints - 1) / kMaxPlotPoints);
  for (std::size_t i = 0; i < t.size(); i += stride) {
    points += fmt::format("{:.2f},{:.2f} ", axes.px(t[i]), axes.py(v[i]));
  }
  if (!points.empty()) points.pop_back();
  const std::string dash =
      *stroke.dash ? fmt::format(" stroke-dasharray=\"{}\"", stroke.dash) : std::string();
  return fmt::format(
      "<polyline class=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{:g}\"{} "
      "points=\"{}\"/>\n",
      css_class, stroke.colour, stroke.width, dash, points);
}

// A legend at the panel's top right: one line sample and its label per entry.
std::string legend(const Axes& axes, std::initializer_list<std::pair<const char*, Stroke>> items) {
  std::string out = "<g class=\"legend\">\n";
  double y = axes.y0 + 14.0;
  const double x = axes.x0 + kPanelWidth - 120.0;
  for (const auto& [label, stroke] : items) {
    const std::string dash =
        *stroke.dash ? fmt::format(" stroke-dasharray=\"{}\"", stroke.dash) : std::string();
    out += fmt::format(
        "<line x1=\"{:.1f}\" x2=\"{:.1f}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" "
        "stroke-width=\"{:g}\"{}/>\n<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">{}</text>\n",
        x, x + 28.0, y, y, stroke.colour, stroke.width, dash, x + 34.0, y + 4.0, xml_escape(label));
    y += 16.0;
  }
  return out + "</g>\n";
}

constexpr double kSecondsPerHour = 3600.0;

std::string frame(const Axes& axes, const std::string& title, const std::string& y_label,
                  const std::string& y_lo, const std::string& y_hi) {
  std::string out = fmt::format(
      "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" "
      "stroke=\"black\"/>\n",
      axes.x0, axes.y0, kPanelWidth, kPanelHeight);
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"13\">{}</text>\n", axes.x0,
                     axes.y0 - 10.0, xml_escape(title));
  out += fmt::format(
      "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\" text-anchor=\"end\">{}</text>\n",
      axes.x0 - 4.0, axes.y0 + 10.0, xml_escape(y_hi));
  out += fmt::format(
      "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\" text-anchor=\"end\">{}</text>\n",
      axes.x0 - 4.0, axes.y0 + kPanelHeight, xml_escape(y_lo));
  out += fmt::format(
      "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\" text-anchor=\"end\" "
      "transform=\"rotate(-90 {:.1f} {:.1f})\">{}</text>\n",
      axes.x0 - 40.0, axes.y0 + kPanelHeight / 2.0, axes.x0 - 40.0, axes.y0 + kPanelHeight / 2.0,
      xml_escape(y_label));
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">{:.5g} h</text>\n", axes.x0,
                     axes.y0 + kPanelHeight + 15.0, axes.t.lo / kSecondsPerHour);
  out += fmt::format(
      "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\" text-anchor=\"end\">{:.5g} h</text>\n",
      axes.x0 + kPanelWidth, axes.y0 + kPanelHeight + 15.0, axes.t.hi / kSecondsPerHour);
  out += fmt::format(
      "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\" text-anchor=\"middle\">time since "
      "start of transfer (h)</text>\n",
      axes.x0 + kPanelWidth / 2.0, axes.y0 + kPanelHeight + 30.0);
  return out;
}

}  // namespace

v1::FitPhase parse_fit_phase(std::string_view name) {
  if (name == "first-burn") return v1::FIT_PHASE_FIRST_BURN;
  if (name == "plane-change") return v1::FIT_PHASE_PLANE_CHANGE;
  if (name == "recircularization") return v1::FIT_PHASE_RECIRCULARIZATION;
  if (name == "all") return v1::FIT_PHASE_ALL;
  throw UsageError("--phase must be first-burn, plane-change, recircularization or all");
}

v1::FitBasis parse_fit_basis(std::string_view name) {
  if (name == "fourier") return v1::FIT_BASIS_FOURIER;
  if (name == "polynomial") return v1::FIT_BASIS_POLYNOMIAL;
  if (name == "line") return v1::FIT_BASIS_LINE;
  throw UsageError("--basis must be fourier, polynomial or line");
}

v1::FitControlHistoryRequest make_fit_request(const FitInputs& inputs) {
  v1::FitControlHistoryRequest request;
  *request.mutable_transfer() = make_plan_request(inputs.transfer, inputs.thrust_to_mass_n_per_kg);
  request.set_phase(inputs.phase);
  request.set_basis(inputs.basis);
  if (inputs.coefficients) request.set_coefficients(*inputs.coefficients);
  if (inputs.max_residual) request.set_max_residual(*inputs.max_residual);
  if (inputs.paper_coefficients) request.set_paper_coefficients(true);
  request.set_clamp_coefficients_to_samples(inputs.clamp_coefficients_to_samples);
  request.set_replay(inputs.replay);
  request.set_include_samples(inputs.include_samples);
  v1::ReplayPerturbation* p = request.mutable_perturbation();
  p->set_thrust_error_percent(inputs.thrust_error_percent);
  p->set_isp_error_percent(inputs.isp_error_percent);
  p->set_position_error_km(inputs.position_error_km);
  p->set_velocity_error_mps(inputs.velocity_error_mps);
  if (p->ByteSizeLong() == 0) request.clear_perturbation();
  request.set_include_guidance_set(inputs.include_guidance_set);
  request.set_find_smallest_uplink(inputs.find_smallest_uplink);
  return request;
}

void check_perturbation_flags(const FitInputs& inputs) {
  struct Flag {
    const char* name;
    double value;
    double bound;
    const char* unit;
  };
  for (const Flag& f :
       {Flag{"--thrust-error-percent", inputs.thrust_error_percent, kMaxThrustErrorPercent, "%"},
        Flag{"--isp-error-percent", inputs.isp_error_percent, kMaxIspErrorPercent, "%"},
        Flag{"--position-error-km", inputs.position_error_km, kMaxPositionErrorKm, "km"},
        Flag{"--velocity-error-mps", inputs.velocity_error_mps, kMaxVelocityErrorMps, "m/s"}}) {
    if (!(std::isfinite(f.value) && std::abs(f.value) <= f.bound)) {
      throw UsageError(
          fmt::format("{} must be within +-{:g} {} (got {:g})", f.name, f.bound, f.unit, f.value));
    }
    if (f.value != 0.0 && !inputs.replay && !inputs.find_smallest_uplink) {
      throw UsageError(fmt::format(
          "{} applies to the replay and the uplink search: add --replay or --smallest-uplink",
          f.name));
    }
  }
}

namespace {
// The final-orbit lines of a replay (ReplayDeviation and TrackedReplay share the field names).
template <typename Replay>
std::string final_orbit_errors(const Replay& r) {
  return fmt::format("  final semi-major axis error   {:.6g} km ({:.3e} relative)\n",
                     r.final_semi_major_axis_error_km(), r.final_semi_major_axis_relative_error()) +
         fmt::format("  final eccentricity error      {:.6g}\n", r.final_eccentricity_error()) +
         fmt::format("  final inclination error       {:.6g} deg\n",
                     r.final_inclination_error_deg());
}
}  // namespace

namespace {
// The smallest uplink: per arc the count found, what it compresses, and the landing of its flight
// (flown - planned). A count of 0 is the server's "no count up to the fitted one lands"; that
// row's landing is the flight at the fitted count.
std::string uplink_table(const v1::FitControlHistoryResponse& response) {
  std::string out =
      "smallest uplink (fewest coefficients whose guided flight lands; landing flown - planned):\n";
  // The landing is judged on a, e and i; the delta-v and time it took are shown beside them
  // (burns end on events, so a short law can land late and dearer).
  out += fmt::format(
      "{:>4} {:<18} {:>6} {:>7} {:>8} {:>11} {:>11} {:>11} {:>11} {:>10} {:>10} {:>7}\n", "arc",
      "phase", "count", "samples", "ratio", "da_km", "da/a", "de", "di_deg", "dv_mps", "dt_s",
      "flights");
  for (const v1::UplinkArc& u : response.smallest_uplink()) {
    const std::string count = u.lands() ? fmt::format("{}", u.coefficients()) : "none";
    const std::string ratio = u.lands() ? fmt::format("{:.1f}", u.compression_ratio()) : "-";
    out += fmt::format(
        "{:>4} {:<18} {:>6} {:>7} {:>8} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>10.4g} "
        "{:>10.1f} {:>7}\n",
        u.arc_index(), phase_label(u.phase()), count, u.samples(), ratio,
        u.final_semi_major_axis_error_km(), u.final_semi_major_axis_relative_error(),
        u.final_eccentricity_error(), u.final_inclination_error_deg(), u.delta_v_error_mps(),
        u.transfer_time_error_s(), u.guided_flights());
  }
  return out;
}
}  // namespace

std::string fit_table(const v1::FitControlHistoryResponse& response) {
  std::string out = fmt::format(
      "{:>4} {:<18} {:<8} {:<10} {:>6} {:>6} {:>7} {:>12} {:>12} {:>10}\n", "arc", "phase",
      "quantity", "basis", "count", "rank", "samples", "max_resid", "rms_resid", "cond");
  for (const v1::ArcFit& f : response.fits()) {
    out +=
        fmt::format("{:>4} {:<18} {:<8} {:<10} {:>6} {:>6} {:>7} {:>12.4e} {:>12.4e} {:>10.3e}\n",
                    f.arc_index(), phase_label(f.phase()), quantity_label(f.quantity()),
                    basis_label(f.basis()), f.coefficients_size(), f.rank(), f.sample_count(),
                    f.max_residual(), f.rms_residual(), f.condition_number());
  }
  out += fmt::format("transfer time {:.1f} s, history step {:g} s\n", response.transfer_time_s(),
                     response.history_step_s());
  if (response.has_replay()) {
    const v1::ReplayDeviation& r = response.replay();
    out += "replay (replayed - planned):\n";
    out += final_orbit_errors(r);
    out += fmt::format("  delta-v error                 {:.6g} m/s (planned {:.3f} m/s)\n",
                       r.delta_v_error_mps(), r.planned_delta_v_mps());
    out += fmt::format("  steps {} (saturated {}, singular {})\n", r.step_count(),
                       r.saturated_step_count(), r.singular_step_count());
  }
  if (response.has_tracked_replay()) {
    const v1::TrackedReplay& r = response.tracked_replay();
    out += "tracked replay (flown - planned; burns end on the plan's events):\n";
    out += final_orbit_errors(r);
    out += fmt::format("  delta-v error                 {:.6g} m/s\n", r.delta_v_error_mps());
    out += fmt::format("  transfer time error           {:.6g} s\n", r.transfer_time_error_s());
    out += fmt::format("  burns {} fitted, {} on the reference direction\n", r.fitted_burns(),
                       r.unfitted_burns());
  }
  if (response.smallest_uplink_size() > 0) out += uplink_table(response);
  return out;
}

std::string fit_csv(const v1::FitControlHistoryResponse& response) {
  std::string out =
      "arc_index,phase,quantity,basis,coefficient_count,rank,sample_count,max_residual,"
      "rms_residual,condition_number,period_s,arc_start_time_s,arc_end_time_s\n";
  for (const v1::ArcFit& f : response.fits()) {
    out += fmt::format("{},{},{},{},{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                       f.arc_index(), v1::Phase_Name(f.phase()), v1::FitQuantity_Name(f.quantity()),
                       v1::FitBasis_Name(f.basis()), f.coefficients_size(), f.rank(),
                       f.sample_count(), f.max_residual(), f.rms_residual(), f.condition_number(),
                       f.period_s(), f.arc_start_time_s(), f.arc_end_time_s());
  }
  return out;
}

namespace {
// The whole transfer in one panel (document-wide, hours): every fitted arc's history, e arcs on
// the left scale and i arcs (degrees) on the right one, each arc's span shaded.
std::string overview(const v1::FitControlHistoryResponse& response) {
  Range t_range, e_range, i_range;
  t_range.add(0.0);
  t_range.add(response.transfer_time_s());
  e_range.add(0.0);
  i_range.add(0.0);
  for (const v1::ArcFit& f : response.fits()) {
    const bool incl = f.quantity() == v1::FIT_QUANTITY_INCLINATION_DEG;
    for (const v1::FitSample& sample : f.samples()) {
      t_range.add(sample.time_s());
      (incl ? i_range : e_range).add(sample.value());
    }
  }
  t_range.settle();
  e_range.settle();
  i_range.settle();
  const double width = kDocumentWidth - 2.0 * kMarginLeft;
  Axes e_axes{kMarginLeft, kMarginTop, t_range, e_range};
  Axes i_axes{kMarginLeft, kMarginTop, t_range, i_range};
  auto px = [&](double t_s) {
    return kMarginLeft + (t_s - t_range.lo) / (t_range.hi - t_range.lo) * width;
  };
  std::string out = "<g class=\"overview\">\n";
  out += fmt::format(
      "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" "
      "stroke=\"black\"/>\n<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"13\">whole transfer: "
      "fitted arcs, e (black, left) and i in deg (blue, right)</text>\n",
      kMarginLeft, kMarginTop, width, kPanelHeight, kMarginLeft, kMarginTop - 10.0);
  for (const v1::ArcFit& f : response.fits()) {
    if (f.samples_size() == 0) continue;
    const bool incl = f.quantity() == v1::FIT_QUANTITY_INCLINATION_DEG;
    const Axes& axes = incl ? i_axes : e_axes;
    const double x0 = px(f.samples(0).time_s());
    const double x1 = px(f.samples(f.samples_size() - 1).time_s());
    out += fmt::format(
        "<rect class=\"overview-arc\" x=\"{:.2f}\" y=\"{:.1f}\" width=\"{:.2f}\" "
        "height=\"{:.1f}\" fill=\"#eef\"/>\n",
        x0, kMarginTop, std::max(x1 - x0, 0.5), kPanelHeight);
    std::string points;
    const int stride = std::max(1, f.samples_size() / 400);
    for (int j = 0; j < f.samples_size(); j += stride) {
      points +=
          fmt::format("{:.2f},{:.2f} ", px(f.samples(j).time_s()), axes.py(f.samples(j).value()));
    }
    out += fmt::format(
        "<polyline class=\"overview-{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" "
        "points=\"{}\"/>\n",
        incl ? "i" : "e", incl ? "blue" : "black", points);
  }
  const double y_bottom = kMarginTop + kPanelHeight;
  out += fmt::format(
      "<text x=\"{0:.1f}\" y=\"{1:.1f}\" font-size=\"11\" text-anchor=\"end\">{2:.4g}</text>\n"
      "<text x=\"{0:.1f}\" y=\"{3:.1f}\" font-size=\"11\" text-anchor=\"end\">{4:.4g}</text>\n"
      "<text x=\"{5:.1f}\" y=\"{1:.1f}\" font-size=\"11\" fill=\"blue\">{6:.4g} deg</text>\n"
      "<text x=\"{5:.1f}\" y=\"{3:.1f}\" font-size=\"11\" fill=\"blue\">{7:.4g} deg</text>\n"
      "<text x=\"{0:.1f}\" y=\"{8:.1f}\" font-size=\"11\" text-anchor=\"start\">{9:.4g} h</text>\n"
      "<text x=\"{5:.1f}\" y=\"{8:.1f}\" font-size=\"11\" text-anchor=\"end\">{10:.4g} h</text>\n",
      kMarginLeft - 4.0, kMarginTop + 10.0, e_range.hi, y_bottom, e_range.lo,
      kMarginLeft + width + 4.0, i_range.hi, i_range.lo, y_bottom + 15.0,
      t_range.lo / kSecondsPerHour, t_range.hi / kSecondsPerHour);
  return out + "</g>\n";
}
}  // namespace

std::string fit_svg(const v1::FitControlHistoryResponse& response) {
  int pairs = 0;
  for (const v1::ArcFit& f : response.fits()) pairs += f.samples_size() > 0 ? 1 : 0;
  const double height = (std::max(1, pairs) + (pairs > 0 ? 1 : 0)) * kPairHeight;
  std::string out = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0:.0f}\" height=\"{1:.0f}\" "
      "viewBox=\"0 0 {0:.0f} {1:.0f}\" font-family=\"sans-serif\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      kDocumentWidth, height);
  int row = 0;
  if (pairs > 0) {
    out += overview(response);
    row = 1;
  }
  for (const v1::ArcFit& f : response.fits()) {
    if (f.samples_size() == 0) continue;
    std::vector<double> t, value, fit, diff;
    Range t_range, y_range, log_range;
    for (const v1::FitSample& s : f.samples()) {
      t.push_back(s.time_s());
      value.push_back(s.value());
      fit.push_back(s.fit());
      diff.push_back(std::log10(std::max(std::abs(s.value() - s.fit()), kResidualFloor)));
      t_range.add(s.time_s());
      y_range.add(s.value());
      y_range.add(s.fit());
      log_range.add(diff.back());
    }
    t_range.settle();
    y_range.settle();
    log_range.lo = std::floor(log_range.lo);
    log_range.hi = std::ceil(log_range.hi);
    log_range.settle();
    const double top = row * kPairHeight + kMarginTop;
    const Axes history{kMarginLeft, top, t_range, y_range};
    const Axes residual{kPanelWidth + kMarginLeft + kMarginRight + kMarginLeft, top, t_range,
                        log_range};
    const std::string what =
        fmt::format("arc {} ({}), {} {} coefficients", f.arc_index(), phase_label(f.phase()),
                    f.coefficients_size(), basis_label(f.basis()));
    out += fmt::format("<g class=\"panel-pair\" data-arc-index=\"{}\">\n", f.arc_index());
    out += "<g class=\"panel history\">\n";
    out += frame(history, what + ": history and fit", quantity_label(f.quantity()),
                 fmt::format("{:.6g}", y_range.lo), fmt::format("{:.6g}", y_range.hi));
    out += polyline(history, t, value, "history", kHistoryStroke);
    out += polyline(history, t, fit, "fit", kFitStroke);
    out += legend(history, {{"history", kHistoryStroke}, {"fit", kFitStroke}});
    out += "</g>\n<g class=\"panel residual\">\n";
    out += frame(residual, fmt::format("|difference|, max {:.3e}", f.max_residual()),
                 "|history - fit| (log)", fmt::format("1e{:.0f}", log_range.lo),
                 fmt::format("1e{:.0f}", log_range.hi));
    for (double decade = log_range.lo + 1.0; decade < log_range.hi; decade += 1.0) {
      out += fmt::format(
          "<line class=\"decade\" x1=\"{0:.1f}\" x2=\"{1:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" "
          "stroke=\"#ddd\"/>\n",
          residual.x0, residual.x0 + kPanelWidth, residual.py(decade));
    }
    out += polyline(residual, t, diff, "difference", Stroke{"blue"});
    out += "</g>\n</g>\n";
    ++row;
  }
  out += "</svg>\n";
  return out;
}

}  // namespace apsis::client

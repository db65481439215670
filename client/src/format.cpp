#include "apsis/client/format.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <map>

#include "apsis/client/paper.hpp"
#include "apsis/client/request.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;

constexpr double kSecondsPerHour = 3600.0;
constexpr double kSecondsPerDay = 86400.0;

std::string strip_prefix(const std::string& name, std::string_view prefix) {
  return name.substr(0, prefix.size()) == prefix ? name.substr(prefix.size()) : name;
}

std::string arc_kind_name(v1::ArcKind kind) {
  return strip_prefix(v1::ArcKind_Name(kind), "ARC_KIND_");
}

std::string phase_name(v1::Phase phase) { return strip_prefix(v1::Phase_Name(phase), "PHASE_"); }

std::string duration_text(double seconds) {
  if (seconds < 2.0 * kSecondsPerDay) {
    return fmt::format("{:.1f} s ({:.2f} h)", seconds, seconds / kSecondsPerHour);
  }
  return fmt::format("{:.1f} s ({:.2f} days)", seconds, seconds / kSecondsPerDay);
}

// RFC 4180 quoting where needed.
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  quoted += '"';
  return quoted;
}

std::vector<const v1::SweepThrustLevelsResponse*> in_level_order(
    const std::vector<v1::SweepThrustLevelsResponse>& levels) {
  std::vector<const v1::SweepThrustLevelsResponse*> sorted;
  sorted.reserve(levels.size());
  for (const auto& level : levels) sorted.push_back(&level);
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto* a, const auto* b) {
    return a->level_index() < b->level_index();
  });
  return sorted;
}

// The delta-v columns of a table: Table 1's four, with the minimum-time spiral before the
// total when a plan has one.
struct DeltaVLayout {
  bool spiral = false;

  std::vector<std::string_view> titles() const {
    std::vector<std::string_view> out{"First burn", "Plane change", "Recircularization"};
    if (spiral) out.emplace_back("Spiral");
    out.emplace_back("Total");
    return out;
  }
  std::vector<double> columns(const v1::PhaseDeltaV& dv) const {
    std::vector<double> out{dv.first_burn_mps(), dv.plane_change_mps(), dv.recircularization_mps()};
    if (spiral) out.push_back(dv.spiral_mps());
    out.push_back(dv.total_mps());
    return out;
  }
  // The paper has no spiral: that column has no paper value.
  std::vector<std::optional<double>> columns(const PaperDeltaV& dv) const {
    std::vector<std::optional<double>> out{dv.first_burn_mps, dv.plane_change_mps,
                                           dv.recircularization_mps};
    if (spiral) out.emplace_back(std::nullopt);
    out.emplace_back(dv.total_mps);
    return out;
  }
};

constexpr int kLabelWidth = 18;
constexpr int kPhaseWidth = 18;         // one phase column without the paper comparison
constexpr int kCompareGroupWidth = 26;  // "  Apsis  Paper    Diff" group
constexpr int kExtraWidth = 16;         // the sweep's time and gap columns

std::string sweep_row(std::string_view label, const std::vector<double>& ours,
                      const std::optional<std::vector<std::optional<double>>>& paper,
                      bool compare) {
  std::string line = fmt::format("{:<{}}", label, kLabelWidth);
  for (std::size_t i = 0; i < ours.size(); ++i) {
    if (!compare) {
      line += fmt::format("{:>{}.1f}", ours[i], kPhaseWidth);
      continue;
    }
    if (paper && (*paper)[i]) {
      const double theirs = *(*paper)[i];
      line += fmt::format("  {:>8.1f} {:>6.0f} {:>+8.1f}", ours[i], theirs, ours[i] - theirs);
    } else {
      line += fmt::format("  {:>8.1f} {:>6} {:>8}", ours[i], "-", "-");
    }
  }
  return line;
}

// The Total column alone (the bounds under a plan's delta-v table).
std::string total_only_row(std::string_view label, const std::string& value,
                           const DeltaVLayout& layout) {
  const int before = static_cast<int>(layout.titles().size() - 1) * kPhaseWidth;
  return fmt::format("{:<{}}{:>{}}{:>{}}\n", label, kLabelWidth, "", before, value, kPhaseWidth);
}

std::string short_duration(double seconds) {
  if (seconds < 2.0 * kSecondsPerDay) return fmt::format("{:.2f} h", seconds / kSecondsPerHour);
  return fmt::format("{:.2f} d", seconds / kSecondsPerDay);
}

// The gap of `total_mps` to the impulsive optimum, percent; nullopt without an optimum.
std::optional<double> gap_percent(double total_mps, const v1::TransferBounds& bounds) {
  if (!(bounds.impulsive_optimum_mps() > 0.0)) return std::nullopt;
  return (total_mps - bounds.impulsive_optimum_mps()) / bounds.impulsive_optimum_mps() * 100.0;
}

}  // namespace

OutputFormat parse_output_format(std::string_view name) {
  if (name == "table") return OutputFormat::kTable;
  if (name == "json") return OutputFormat::kJson;
  if (name == "csv") return OutputFormat::kCsv;
  throw std::invalid_argument("unknown output format '" + std::string(name) +
                              "' (table, json or csv)");
}

std::string to_json_line(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  options.add_whitespace = false;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) {
    throw std::runtime_error("cannot print the response as JSON: " + status.ToString());
  }
  json += '\n';
  return json;
}

std::string format_thrust_level(double thrust_to_mass_n_per_kg) {
  return fmt::format("{}", thrust_to_mass_n_per_kg);
}

std::string plan_table(const v1::PlanTransferResponse& plan) {
  std::string out =
      fmt::format("{:<{}}{}\n\n", "Strategy", kLabelWidth, strategy_name(plan.strategy()));
  out += fmt::format("Arcs ({})\n", plan.arcs_size());
  out += fmt::format("{:>5}  {:<14} {:<18} {:>13} {:>13} {:>13} {:>12} {:>9} {:>11}\n", "#", "Kind",
                     "Phase", "Start (s)", "Duration (s)", "Delta-v (m/s)", "End a (km)", "End e",
                     "End i (deg)");
  for (int i = 0; i < plan.arcs_size(); ++i) {
    const auto& arc = plan.arcs(i);
    out += fmt::format(
        "{:>5}  {:<14} {:<18} {:>13.1f} {:>13.1f} {:>13.1f} {:>12.1f} {:>9.5f} {:>11.4f}\n", i,
        arc_kind_name(arc.kind()), phase_name(arc.phase()), arc.start_time_s(), arc.duration_s(),
        arc.delta_v_mps(), arc.end_orbit().semi_major_axis_km(), arc.end_orbit().eccentricity(),
        arc.end_orbit().inclination_deg());
  }
  out += "\n";
  const DeltaVLayout layout{.spiral = plan.effective_delta_v().spiral_mps() != 0.0};
  out += fmt::format("{:<{}}", "Delta-v (m/s)", kLabelWidth);
  for (auto title : layout.titles()) out += fmt::format("{:>{}}", title, kPhaseWidth);
  out += "\n";
  out +=
      sweep_row("Effective", layout.columns(plan.effective_delta_v()), std::nullopt, false) + "\n";
  // Both are absent for an elliptical start (they are those of circular orbits).
  if (plan.has_impulsive_delta_v()) {
    out += sweep_row("3 Impulse Approx.", layout.columns(plan.impulsive_delta_v()), std::nullopt,
                     false) +
           "\n";
  }
  if (plan.has_bounds()) {
    const auto& bounds = plan.bounds();
    out += total_only_row("Impulsive optimum", fmt::format("{:.1f}", bounds.impulsive_optimum_mps()),
                          layout);
    out += total_only_row("Low-thrust limit", fmt::format("{:.1f}", bounds.low_thrust_limit_mps()),
                          layout);
    out += total_only_row("Edelbaum", fmt::format("{:.1f}", bounds.edelbaum_mps()), layout);
    out +=
        total_only_row("Gap to optimum",
                       fmt::format("{:+.2f} %", bounds.gap_to_impulsive_optimum_percent()), layout);
  }
  out += "\n";
  out += fmt::format("{:<{}}{}\n", "Fidelity", kLabelWidth,
                     plan.fidelity() == v1::FIDELITY_AVERAGED ? "averaged" : "osculating");
  out += fmt::format("{:<{}}argument of latitude {:.3f} deg on the initial orbit\n", "Start",
                     kLabelWidth, plan.initial_argument_of_latitude_deg());
  const auto& orbit = plan.final_orbit();
  out += fmt::format("{:<{}}{}\n", "Transfer time", kLabelWidth,
                     duration_text(plan.transfer_time_s()));
  out += fmt::format(
      "{:<{}}a {:.1f} km, e {:.5f}, i {:.4f} deg, apogee {:.1f} km, perigee {:.1f} km\n",
      "Final orbit", kLabelWidth, orbit.semi_major_axis_km(), orbit.eccentricity(),
      orbit.inclination_deg(), orbit.apogee_radius_km(), orbit.perigee_radius_km());
  out += fmt::format("{:<{}}{:.5f}\n", "Final mass ratio", kLabelWidth, plan.final_mass_ratio());
  if (plan.has_propellant_mass_kg() && plan.has_final_mass_kg()) {
    out += fmt::format("{:<{}}{:.1f} kg (final mass {:.1f} kg)\n", "Propellant", kLabelWidth,
                       plan.propellant_mass_kg(), plan.final_mass_kg());
  }
  if (plan.eclipse_time_s() > 0.0) {
    int eclipses = 0;
    double longest_s = 0.0;
    for (const auto& arc : plan.arcs()) {
      if (arc.kind() != v1::ARC_KIND_ECLIPSE) continue;
      ++eclipses;
      longest_s = std::max(longest_s, arc.duration_s());
    }
    out += fmt::format("{:<{}}{}", "Eclipse", kLabelWidth, duration_text(plan.eclipse_time_s()));
    if (eclipses > 0) {
      out += fmt::format(" in {} eclipse arcs, the longest {:.1f} min", eclipses, longest_s / 60.0);
    }
    out += "\n";
  }
  out += fmt::format("{:<{}}{:.4f} deg\n", "Final RAAN", kLabelWidth, plan.final_raan_deg());
  const auto& pc = plan.plane_change();
  if (pc.window_count() > 0 || plan.strategy() == v1::STRATEGY_SPENCER_CULP ||
      plan.strategy() == v1::STRATEGY_UNSPECIFIED) {
    out += fmt::format(
        "{:<{}}{} window{}, half-width {:.2f} deg, centre offset {:.2f} deg, {} iteration{}\n",
        "Plane change", kLabelWidth, pc.window_count(), pc.window_count() == 1 ? "" : "s",
        pc.half_window_deg(), pc.centre_offset_deg(), pc.iteration_count(),
        pc.iteration_count() == 1 ? "" : "s");
  }
  if (plan.history_size() > 0) {
    out += fmt::format("{:<{}}{} samples (--format json or csv prints them)\n", "History",
                       kLabelWidth, plan.history_size());
  }
  if (!plan.served_by().empty()) {
    out += fmt::format("{:<{}}{}\n", "Served by", kLabelWidth, plan.served_by());
  }
  return out;
}

std::string plan_arcs_csv(const v1::PlanTransferResponse& plan) {
  std::string out =
      "index,kind,phase,start_time_s,duration_s,delta_v_mps,start_mass_ratio,end_mass_ratio,"
      "end_semi_major_axis_km,end_eccentricity,end_inclination_deg,end_apogee_radius_km,"
      "end_perigee_radius_km,strategy,impulsive_optimum_mps,low_thrust_limit_mps,edelbaum_mps,"
      "gap_to_impulsive_optimum_percent\n";
  // The plan's strategy and bounds repeat on every row, so the file is one table.
  const auto& b = plan.bounds();
  const std::string plan_columns =
      fmt::format("{},{},{},{},{}", strategy_name(plan.strategy()), b.impulsive_optimum_mps(),
                  b.low_thrust_limit_mps(), b.edelbaum_mps(), b.gap_to_impulsive_optimum_percent());
  for (int i = 0; i < plan.arcs_size(); ++i) {
    const auto& arc = plan.arcs(i);
    const auto& end = arc.end_orbit();
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", i, arc_kind_name(arc.kind()),
                       phase_name(arc.phase()), arc.start_time_s(), arc.duration_s(),
                       arc.delta_v_mps(), arc.start_mass_ratio(), arc.end_mass_ratio(),
                       end.semi_major_axis_km(), end.eccentricity(), end.inclination_deg(),
                       end.apogee_radius_km(), end.perigee_radius_km(), plan_columns);
  }
  return out;
}

std::string plan_history_csv(const v1::PlanTransferResponse& plan) {
  std::string out =
      "time_s,arc_index,thrusting,semi_major_axis_km,h,k,p,q,mean_longitude_rad,eccentricity,"
      "inclination_deg,radius_km,apogee_radius_km,perigee_radius_km,mass_ratio,yaw_rad,"
      "pitch_rad\n";
  for (const auto& s : plan.history()) {
    const auto& el = s.elements();
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", s.time_s(),
                       s.arc_index(), s.thrusting() ? 1 : 0, el.semi_major_axis_km(), el.h(),
                       el.k(), el.p(), el.q(), el.mean_longitude_rad(), s.eccentricity(),
                       s.inclination_deg(), s.radius_km(), s.apogee_radius_km(),
                       s.perigee_radius_km(), s.mass_ratio(), s.yaw_rad(), s.pitch_rad());
  }
  return out;
}

std::string sweep_table(const std::vector<v1::SweepThrustLevelsResponse>& levels,
                        const SweepTableOptions& options) {
  const bool compare = options.compare_paper;
  const auto sorted = in_level_order(levels);
  const DeltaVLayout layout{.spiral = std::any_of(sorted.begin(), sorted.end(), [](const auto* l) {
                              return l->plan().effective_delta_v().spiral_mps() != 0.0;
                            })};
  const auto titles = layout.titles();
  std::string out;
  if (compare) {
    out += fmt::format("{:<{}}", "", kLabelWidth);
    for (auto title : titles) {
      out += fmt::format("  {:<{}}", fmt::format("{} (m/s)", title), kCompareGroupWidth - 2);
    }
    out += fmt::format("{:>{}}{:>{}}", "Time", kExtraWidth, "Gap", kExtraWidth);
    out += "\n";
    out += fmt::format("{:<{}}", "T/m0 (N/kg)", kLabelWidth);
    for (std::size_t i = 0; i < titles.size(); ++i) {
      out += fmt::format("  {:>8} {:>6} {:>8}", "Apsis", "Paper", "Diff");
    }
    out += fmt::format("{:>{}}{:>{}}", "", kExtraWidth, "(%)", kExtraWidth);
    out.erase(out.find_last_not_of(' ') + 1);
    out += "\n";
  } else {
    out += fmt::format("{:<{}}", "T/m0 (N/kg)", kLabelWidth);
    for (auto title : titles) out += fmt::format("{:>{}}", title, kPhaseWidth);
    out += fmt::format("{:>{}}{:>{}}", "Time", kExtraWidth, "Gap", kExtraWidth);
    out += "\n";
    out += fmt::format("{:<{}}", "", kLabelWidth);
    for (std::size_t i = 0; i < titles.size(); ++i) {
      out += fmt::format("{:>{}}", "(m/s)", kPhaseWidth);
    }
    out += fmt::format("{:>{}}{:>{}}", "", kExtraWidth, "(%)", kExtraWidth);
    out += "\n";
  }
  for (const auto* level : sorted) {
    const double thrust = level->thrust_to_mass_n_per_kg();
    const auto& plan = level->plan();
    std::optional<std::vector<std::optional<double>>> paper;
    if (const auto row = paper_row(thrust)) paper = layout.columns(*row);
    out += sweep_row(format_thrust_level(thrust), layout.columns(plan.effective_delta_v()), paper,
                     compare);
    out += fmt::format("{:>{}}{:>{}.2f}\n", short_duration(plan.transfer_time_s()), kExtraWidth,
                       plan.bounds().gap_to_impulsive_optimum_percent(), kExtraWidth);
  }
  if (!sorted.empty()) {
    const auto& first = sorted.front()->plan();
    out += sweep_row("3 Impulse Approx.", layout.columns(first.impulsive_delta_v()),
                     layout.columns(kPaperImpulsive), compare);
    const auto gap = gap_percent(first.impulsive_delta_v().total_mps(), first.bounds());
    out += gap ? fmt::format("{:>{}}{:>{}.2f}\n", "-", kExtraWidth, *gap, kExtraWidth)
               : fmt::format("{:>{}}{:>{}}\n", "-", kExtraWidth, "-", kExtraWidth);
    // The bounds depend on the orbits only: the same for every level.
    const auto& b = first.bounds();
    out += fmt::format(
        "\nStrategy: {}\nBounds: impulsive optimum {:.1f} m/s, low-thrust limit {:.1f} m/s, "
        "Edelbaum {:.1f} m/s (Gap: total over the impulsive optimum)\n",
        strategy_name(first.strategy()), b.impulsive_optimum_mps(), b.low_thrust_limit_mps(),
        b.edelbaum_mps());
  }
  // Which server computed how many levels (several when the client spreads a sweep out).
  std::map<std::string, int> served;
  for (const auto* level : sorted) {
    if (!level->plan().served_by().empty()) ++served[level->plan().served_by()];
  }
  if (!served.empty()) {
    out += "\nServed by: ";
    bool first = true;
    for (const auto& [server, count] : served) {
      out +=
          fmt::format("{}{} ({} level{})", first ? "" : ", ", server, count, count == 1 ? "" : "s");
      first = false;
    }
    out += "\n";
  }
  return out;
}

std::string sweep_csv_header(const SweepTableOptions& options) {
  std::string header =
      "level_index,thrust_to_mass_n_per_kg,first_burn_mps,plane_change_mps,"
      "recircularization_mps,total_mps,impulsive_first_burn_mps,impulsive_plane_change_mps,"
      "impulsive_recircularization_mps,impulsive_total_mps,transfer_time_s,final_eccentricity,"
      "final_inclination_deg,served_by,strategy,spiral_mps,impulsive_optimum_mps,"
      "low_thrust_limit_mps,edelbaum_mps,gap_to_impulsive_optimum_percent";
  if (options.compare_paper) {
    header +=
        ",paper_first_burn_mps,paper_plane_change_mps,paper_recircularization_mps,"
        "paper_total_mps";
  }
  return header + "\n";
}

std::string sweep_csv_row(const v1::SweepThrustLevelsResponse& level,
                          const SweepTableOptions& options) {
  const auto& plan = level.plan();
  const auto& dv = plan.effective_delta_v();
  const auto& imp = plan.impulsive_delta_v();
  const auto& b = plan.bounds();
  std::string row =
      fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                  level.level_index(), level.thrust_to_mass_n_per_kg(), dv.first_burn_mps(),
                  dv.plane_change_mps(), dv.recircularization_mps(), dv.total_mps(),
                  imp.first_burn_mps(), imp.plane_change_mps(), imp.recircularization_mps(),
                  imp.total_mps(), plan.transfer_time_s(), plan.final_orbit().eccentricity(),
                  plan.final_orbit().inclination_deg(), csv_field(plan.served_by()),
                  strategy_name(plan.strategy()), dv.spiral_mps(), b.impulsive_optimum_mps(),
                  b.low_thrust_limit_mps(), b.edelbaum_mps(), b.gap_to_impulsive_optimum_percent());
  if (options.compare_paper) {
    if (const auto paper = paper_row(level.thrust_to_mass_n_per_kg())) {
      row += fmt::format(",{},{},{},{}", paper->first_burn_mps, paper->plane_change_mps,
                         paper->recircularization_mps, paper->total_mps);
    } else {
      row += ",,,,";
    }
  }
  return row + "\n";
}

}  // namespace apsis::client

#include "apsis/client/format.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <map>

#include "apsis/client/paper.hpp"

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

PaperDeltaV from_proto(const v1::PhaseDeltaV& dv) {
  return {dv.first_burn_mps(), dv.plane_change_mps(), dv.recircularization_mps(), dv.total_mps()};
}

std::array<double, 4> columns(const PaperDeltaV& dv) {
  return {dv.first_burn_mps, dv.plane_change_mps, dv.recircularization_mps, dv.total_mps};
}

constexpr std::array<std::string_view, 4> kPhaseTitles{"First burn", "Plane change",
                                                       "Recircularization", "Total"};
constexpr int kLabelWidth = 18;
constexpr int kPhaseWidth = 18;         // one phase column without the paper comparison
constexpr int kCompareGroupWidth = 26;  // "  Apsis  Paper    Diff" group

std::string sweep_row(std::string_view label, const PaperDeltaV& ours,
                      const std::optional<PaperDeltaV>& paper, bool compare) {
  std::string line = fmt::format("{:<{}}", label, kLabelWidth);
  const auto our_columns = columns(ours);
  for (std::size_t i = 0; i < our_columns.size(); ++i) {
    if (!compare) {
      line += fmt::format("{:>{}.1f}", our_columns[i], kPhaseWidth);
      continue;
    }
    if (paper) {
      const double theirs = columns(*paper)[i];
      line += fmt::format("  {:>8.1f} {:>6.0f} {:>+8.1f}", our_columns[i], theirs,
                          our_columns[i] - theirs);
    } else {
      line += fmt::format("  {:>8.1f} {:>6} {:>8}", our_columns[i], "-", "-");
    }
  }
  return line + "\n";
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
  std::string out = fmt::format("Arcs ({})\n", plan.arcs_size());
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
  out += fmt::format("{:<{}}", "Delta-v (m/s)", kLabelWidth);
  for (auto title : kPhaseTitles) out += fmt::format("{:>{}}", title, kPhaseWidth);
  out += "\n";
  out += sweep_row("Effective", from_proto(plan.effective_delta_v()), std::nullopt, false);
  out += sweep_row("3 Impulse Approx.", from_proto(plan.impulsive_delta_v()), std::nullopt, false);
  out += "\n";
  const auto& orbit = plan.final_orbit();
  out += fmt::format("{:<{}}{}\n", "Transfer time", kLabelWidth,
                     duration_text(plan.transfer_time_s()));
  out += fmt::format(
      "{:<{}}a {:.1f} km, e {:.5f}, i {:.4f} deg, apogee {:.1f} km, perigee {:.1f} km\n",
      "Final orbit", kLabelWidth, orbit.semi_major_axis_km(), orbit.eccentricity(),
      orbit.inclination_deg(), orbit.apogee_radius_km(), orbit.perigee_radius_km());
  out += fmt::format("{:<{}}{:.5f}\n", "Final mass ratio", kLabelWidth, plan.final_mass_ratio());
  const auto& pc = plan.plane_change();
  out += fmt::format(
      "{:<{}}{} window{}, half-width {:.2f} deg, centre offset {:.2f} deg, {} iteration{}\n",
      "Plane change", kLabelWidth, pc.window_count(), pc.window_count() == 1 ? "" : "s",
      pc.half_window_deg(), pc.centre_offset_deg(), pc.iteration_count(),
      pc.iteration_count() == 1 ? "" : "s");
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
      "end_perigee_radius_km\n";
  for (int i = 0; i < plan.arcs_size(); ++i) {
    const auto& arc = plan.arcs(i);
    const auto& end = arc.end_orbit();
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", i, arc_kind_name(arc.kind()),
                       phase_name(arc.phase()), arc.start_time_s(), arc.duration_s(),
                       arc.delta_v_mps(), arc.start_mass_ratio(), arc.end_mass_ratio(),
                       end.semi_major_axis_km(), end.eccentricity(), end.inclination_deg(),
                       end.apogee_radius_km(), end.perigee_radius_km());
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
  std::string out;
  if (compare) {
    out += fmt::format("{:<{}}", "", kLabelWidth);
    for (auto title : kPhaseTitles) {
      out += fmt::format("  {:<{}}", fmt::format("{} (m/s)", title), kCompareGroupWidth - 2);
    }
    out.erase(out.find_last_not_of(' ') + 1);
    out += "\n";
    out += fmt::format("{:<{}}", "T/m0 (N/kg)", kLabelWidth);
    for (std::size_t i = 0; i < kPhaseTitles.size(); ++i) {
      out += fmt::format("  {:>8} {:>6} {:>8}", "Apsis", "Paper", "Diff");
    }
    out += "\n";
  } else {
    out += fmt::format("{:<{}}", "T/m0 (N/kg)", kLabelWidth);
    for (auto title : kPhaseTitles) out += fmt::format("{:>{}}", title, kPhaseWidth);
    out += "\n";
    out += fmt::format("{:<{}}", "", kLabelWidth);
    for (std::size_t i = 0; i < kPhaseTitles.size(); ++i) {
      out += fmt::format("{:>{}}", "(m/s)", kPhaseWidth);
    }
    out += "\n";
  }
  const auto sorted = in_level_order(levels);
  for (const auto* level : sorted) {
    const double thrust = level->thrust_to_mass_n_per_kg();
    out += sweep_row(format_thrust_level(thrust), from_proto(level->plan().effective_delta_v()),
                     paper_row(thrust), compare);
  }
  if (!sorted.empty()) {
    out += sweep_row("3 Impulse Approx.", from_proto(sorted.front()->plan().impulsive_delta_v()),
                     kPaperImpulsive, compare);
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
      "final_inclination_deg,served_by";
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
  std::string row =
      fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}", level.level_index(),
                  level.thrust_to_mass_n_per_kg(), dv.first_burn_mps(), dv.plane_change_mps(),
                  dv.recircularization_mps(), dv.total_mps(), imp.first_burn_mps(),
                  imp.plane_change_mps(), imp.recircularization_mps(), imp.total_mps(),
                  plan.transfer_time_s(), plan.final_orbit().eccentricity(),
                  plan.final_orbit().inclination_deg(), csv_field(plan.served_by()));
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

// The CCSDS OCM writer (502.0-B-3 §6, KVN). Keyword order within each block follows the
// standard's tables: header (CCSDS_OCM_VERS, COMMENT, CREATION_DATE, ORIGINATOR, MESSAGE_ID),
// metadata (object names, TIME_SYSTEM, EPOCH_TZERO, START_TIME, STOP_TIME, TIME_SPAN,
// TAIMUTC_AT_TZERO), then the data blocks in the standard's order TRAJ, MAN, PERT.
//
// Times in TRAJ rows and MAN rows are TIME_RELATIVE: SI seconds after EPOCH_TZERO, so a leap
// second during the transfer needs no special handling and no label rounding enters the rows.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "apsis/ccsds.hpp"

namespace apsis {
namespace {

// Strings built by appending (GCC 12 -O3 reports a false -Wrestrict on operator+ chains).
std::string join(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (std::string_view p : parts) out.append(p);
  return out;
}

std::string fixed(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

void put(std::string& out, std::string_view key, std::string_view value) {
  out.append(join({key, " = ", value, "\n"}));
}

void note(std::string& out, std::string_view text) { out.append(join({"COMMENT ", text, "\n"})); }

std::string arc_id(int arc_index) { return join({"ARC_", std::to_string(arc_index)}); }

std::string relative_time(double t_s) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", kExportRelativeTimeDigits, t_s);
  return buffer;
}

}  // namespace

std::string write_ocm(const EphemerisExport& e) {
  std::string out;
  put(out, "CCSDS_OCM_VERS", "3.0");
  for (const std::string& c : e.comments) note(out, c);
  note(out, "Apsis continuous-thrust transfer, two-body gravity (GM in the PERT block)");
  note(out, "EME2000 axes; for this two-body plan EME2000 and GCRF coincide to the precision kept");
  note(out, leap_second_table_stamp());
  put(out, "CREATION_DATE", format_iso8601(e.creation_date, TimeSystem::kUtc, 3));
  put(out, "ORIGINATOR", e.originator);
  if (e.message_id) put(out, "MESSAGE_ID", *e.message_id);

  double start_s = 0.0;
  double stop_s = 0.0;
  bool any = false;
  for (const EphemerisSegment& s : e.segments) {
    if (s.samples.empty()) continue;
    start_s = any ? std::min(start_s, s.samples.front().t_s) : s.samples.front().t_s;
    stop_s = any ? std::max(stop_s, s.samples.back().t_s) : s.samples.back().t_s;
    any = true;
  }
  const auto label = [&](double t) {
    return format_iso8601(add_seconds(e.epoch, t), e.time_system, kExportEpochDigits);
  };

  out.append("\nMETA_START\n");
  note(out, "times in TRAJ and MAN rows: SI seconds after EPOCH_TZERO");
  put(out, "OBJECT_NAME", e.object_name);
  put(out, "OBJECT_DESIGNATOR", e.object_id);
  put(out, "TIME_SYSTEM", to_string(e.time_system));
  put(out, "EPOCH_TZERO", label(0.0));
  if (any) {
    put(out, "START_TIME", label(start_s));
    put(out, "STOP_TIME", label(stop_s));
    put(out, "TIME_SPAN", join({fixed("%.9f", (stop_s - start_s) / 86400.0), " [d]"}));
  }
  put(out, "TAIMUTC_AT_TZERO", join({fixed("%.0f", tai_minus_utc_s(e.epoch)), " [s]"}));
  out.append("META_STOP\n");

  // One TRAJ block per arc, linked by TRAJ_PREV_ID/TRAJ_NEXT_ID.
  std::vector<const EphemerisSegment*> segments;
  for (const EphemerisSegment& s : e.segments) {
    if (!s.samples.empty()) segments.push_back(&s);
  }
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const EphemerisSegment& s = *segments[i];
    out.append("\nTRAJ_START\n");
    note(out, join({"arc ", std::to_string(s.arc_index), ": ", to_string(s.kind),
                    s.thrusting ? " (engine on)" : " (engine off)"}));
    put(out, "TRAJ_ID", arc_id(s.arc_index));
    if (i > 0) put(out, "TRAJ_PREV_ID", arc_id(segments[i - 1]->arc_index));
    if (i + 1 < segments.size()) put(out, "TRAJ_NEXT_ID", arc_id(segments[i + 1]->arc_index));
    put(out, "TRAJ_BASIS", "PREDICTED");
    put(out, "INTERPOLATION", "HERMITE");
    put(out, "INTERPOLATION_DEGREE", s.samples.size() >= 3 ? "5" : "3");
    put(out, "PROPAGATOR", "APSIS");
    put(out, "CENTER_NAME", "EARTH");
    put(out, "TRAJ_REF_FRAME", "EME2000");
    put(out, "USEABLE_START_TIME", label(s.samples.front().t_s));
    put(out, "USEABLE_STOP_TIME", label(s.samples.back().t_s));
    put(out, "TRAJ_TYPE", "CARTPV");
    put(out, "TRAJ_UNITS", "[km,km,km,km/s,km/s,km/s]");
    for (const EphemerisSample& p : s.samples) {
      out.append(relative_time(p.t_s));
      for (int k = 0; k < 3; ++k) out.append(fixed(" %.9f", p.position_km(k)));
      for (int k = 0; k < 3; ++k) out.append(fixed(" %.12f", p.velocity_kmps(k)));
      out.push_back('\n');
    }
    out.append("TRAJ_STOP\n");
  }

  // One MAN block per burn arc: the acceleration vector at each row, linear between rows
  // (ACC_INTERP = ON), zero outside the blocks; its components along EME2000 or along RTN of
  // the current state (ManeuverFrame, ccsds.hpp). DELTA_MASS is the mass change from the row to the
  // next (≤ 0; 0 on the last row, where the burn ends).
  const bool with_mass = e.initial_mass_kg.has_value();
  const bool rtn = e.maneuver_frame == ManeuverFrame::kRtn;
  std::vector<const EphemerisSegment*> burns;
  for (const EphemerisSegment* s : segments) {
    if (s->thrusting) burns.push_back(s);
  }
  for (std::size_t i = 0; i < burns.size(); ++i) {
    const EphemerisSegment& s = *burns[i];
    out.append("\nMAN_START\n");
    note(out, join({"arc ", std::to_string(s.arc_index), ": ", to_string(s.kind),
                    ", continuous thrust; acceleration linear between rows, zero after the last"}));
    if (rtn) {
      note(out,
           "ACC_X, ACC_Y, ACC_Z along R, T, N of the current state: R = r/|r|, "
           "N = (r x v)/|r x v|, T = N x R");
    }
    put(out, "MAN_ID", arc_id(s.arc_index));
    if (i > 0) put(out, "MAN_PREV_ID", arc_id(burns[i - 1]->arc_index));
    if (i + 1 < burns.size()) put(out, "MAN_NEXT_ID", arc_id(burns[i + 1]->arc_index));
    put(out, "MAN_BASIS", "PLANNED");
    put(out, "MAN_DEVICE_ID", "ENGINE_1");
    put(out, "MAN_PURPOSE", "ORBIT");
    put(out, "MAN_REF_FRAME", to_string(e.maneuver_frame));
    put(out, "DC_TYPE", "CONTINUOUS");
    put(out, "MAN_COMPOSITION",
        with_mass ? "TIME_RELATIVE,ACC_X,ACC_Y,ACC_Z,ACC_INTERP,DELTA_MASS"
                  : "TIME_RELATIVE,ACC_X,ACC_Y,ACC_Z,ACC_INTERP");
    put(out, "MAN_UNITS",
        with_mass ? "[km/s**2,km/s**2,km/s**2,n/a,kg]" : "[km/s**2,km/s**2,km/s**2,n/a]");
    for (std::size_t k = 0; k < s.samples.size(); ++k) {
      const EphemerisSample& p = s.samples[k];
      const Vector3& acc = rtn ? p.thrust_accel_rtn_kmps2 : p.thrust_accel_kmps2;
      out.append(relative_time(p.t_s));
      for (int c = 0; c < 3; ++c) out.append(fixed(" %.15e", acc(c)));
      out.append(" ON");
      if (with_mass) {
        const double next = k + 1 < s.samples.size() ? s.samples[k + 1].mass_ratio : p.mass_ratio;
        out.append(fixed(" %.9f", *e.initial_mass_kg * (next - p.mass_ratio)));
      }
      out.push_back('\n');
    }
    out.append("MAN_STOP\n");
  }

  out.append("\nPERT_START\n");
  note(out, "two-body point-mass gravity only: no harmonics, drag, third bodies or radiation");
  put(out, "GM", join({fixed("%.6f", e.mu_km3_per_s2), " [km**3/s**2]"}));
  out.append("PERT_STOP\n");
  return out;
}

}  // namespace apsis

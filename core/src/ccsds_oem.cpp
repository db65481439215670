// export_from_plan(), the CCSDS OEM writer and the CSV writer.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <string_view>

#include "apsis/ccsds.hpp"
#include "apsis/frames.hpp"

namespace apsis {
namespace {

// Arc boundaries and history grid times can coincide to rounding; a sample this close to a
// boundary is the boundary.
constexpr double kSameInstantS = 1e-9;

const char* oem_kind_name(ArcKind kind) { return to_string(kind); }

// The unit direction at `t` extrapolated from the samples nearest to it (`near` first):
// Lagrange through up to three, then renormalized.
Vector3 extrapolated_direction(const std::vector<EphemerisSample>& near, double t) {
  const std::size_t n = std::min<std::size_t>(near.size(), 3);
  Vector3 sum = Vector3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    double w = 1.0;
    for (std::size_t j = 0; j < n; ++j) {
      if (j != i) w *= (t - near[j].t_s) / (near[i].t_s - near[j].t_s);
    }
    sum += w * near[i].thrust_accel_kmps2.normalized();
  }
  return sum.normalized();
}

// Strings built by appending (GCC 12 -O3 reports a false -Wrestrict on operator+ chains).
std::string cat(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (std::string_view p : parts) out.append(p);
  return out;
}

std::string number(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

void key_value(std::string& out, const char* key, const std::string& value) {
  out.append(key);
  out.append(" = ");
  out.append(value);
  out.push_back('\n');
}

void comment(std::string& out, const std::string& text) {
  out.append("COMMENT ");
  out.append(text);
  out.push_back('\n');
}

// The thrust acceleration's RTN components at the sample's own state; set while coasting too
// (a rotated zero, with the signed zeros the CSV has always written).
void set_rtn_acceleration(EphemerisSample& s) {
  s.thrust_accel_rtn_kmps2 =
      inertial_to_rtn(rtn_basis({s.position_km, s.velocity_kmps}), s.thrust_accel_kmps2);
}

}  // namespace

const char* to_string(ManeuverFrame frame) {
  switch (frame) {
    case ManeuverFrame::kEme2000:
      return "EME2000";
    case ManeuverFrame::kRtn:
      return "RTN";
  }
  return "UNKNOWN";
}

Expected<EphemerisExport> export_from_plan(const TransferRequest& request, const TransferPlan& plan,
                                           const ExportOptions& options) {
  if (plan.history.empty()) {
    return invalid_argument("transfer.history_step_s",
                            "an export needs the plan's history: set history_step_s");
  }
  if (!std::isfinite(options.initial_raan_deg)) {
    return invalid_argument("initial_raan_deg", "must be finite");
  }
  if (options.initial_mass_kg &&
      !(*options.initial_mass_kg > 0.0 && std::isfinite(*options.initial_mass_kg))) {
    return invalid_argument("initial_mass_kg", "must be positive and finite");
  }
  EphemerisExport out;
  out.epoch = options.epoch;
  out.time_system = options.time_system;
  out.object_name = options.object_name;
  out.object_id = options.object_id;
  out.originator = options.originator;
  out.message_id = options.message_id;
  out.creation_date = options.creation_date;
  out.initial_mass_kg = options.initial_mass_kg;
  out.thrust_to_mass_n_per_kg = initial_thrust_to_mass_n_per_kg(request);
  out.specific_impulse_s = request.specific_impulse_s;
  out.comments = options.comments;
  out.maneuver_frame = options.maneuver_frame;

  const Matrix3 raan = rotation_about_z(options.initial_raan_deg * kRadPerDeg);
  const double thrust_to_mass_kmps2 = initial_thrust_to_mass_n_per_kg(request) / 1000.0;
  const auto state_sample = [&](double t, const Equinoctial& el, double mass_ratio) {
    const CartesianState s = to_cartesian(el);
    EphemerisSample sample;
    sample.t_s = t;
    sample.position_km = raan * s.r_km;
    sample.velocity_kmps = raan * s.v_kmps;
    sample.mass_ratio = mass_ratio;
    return sample;
  };

  for (std::size_t a = 0; a < plan.arcs.size(); ++a) {
    const Arc& arc = plan.arcs[a];
    if (!(arc.duration_s > 0.0)) continue;
    const double t0 = arc.start_time_s;
    const double t1 = arc.start_time_s + arc.duration_s;
    EphemerisSegment segment;
    segment.arc_index = static_cast<int>(a);
    segment.kind = arc.kind;
    segment.thrusting = fires(arc.kind);
    std::vector<EphemerisSample> inside;
    for (const HistorySample& h : plan.history) {
      if (h.arc_index != static_cast<int>(a)) continue;
      if (h.t_s <= t0 + kSameInstantS || h.t_s >= t1 - kSameInstantS) continue;
      EphemerisSample s = state_sample(h.t_s, h.elements, h.mass_ratio);
      if (segment.thrusting) {
        s.thrust_accel_kmps2 = (thrust_to_mass_kmps2 / h.mass_ratio) * raan *
                               thrust_direction_inertial(h.elements, h.yaw_rad, h.pitch_rad);
      }
      set_rtn_acceleration(s);
      inside.push_back(s);
    }
    EphemerisSample first = state_sample(t0, arc.start.elements, arc.start.mass_ratio);
    EphemerisSample last = state_sample(t1, arc.end.elements, arc.end.mass_ratio);
    if (segment.thrusting) {
      if (inside.empty()) {
        return invalid_argument(
            "transfer.history_step_s",
            cat({"burn arc ", std::to_string(a), " (", to_string(arc.kind), ", ",
                 number("%.3f", arc.duration_s),
                 " s) has no history sample to take its thrust direction from; use a step "
                 "shorter than the shortest burn arc"}));
      }
      const std::vector<EphemerisSample> head(
          inside.begin(), inside.begin() + std::min<std::ptrdiff_t>(3, std::ssize(inside)));
      std::vector<EphemerisSample> tail(
          inside.rbegin(), inside.rbegin() + std::min<std::ptrdiff_t>(3, std::ssize(inside)));
      first.thrust_accel_kmps2 =
          (thrust_to_mass_kmps2 / first.mass_ratio) * extrapolated_direction(head, t0);
      last.thrust_accel_kmps2 =
          (thrust_to_mass_kmps2 / last.mass_ratio) * extrapolated_direction(tail, t1);
    }
    set_rtn_acceleration(first);
    set_rtn_acceleration(last);
    segment.samples.reserve(inside.size() + 2);
    segment.samples.push_back(first);
    segment.samples.insert(segment.samples.end(), inside.begin(), inside.end());
    segment.samples.push_back(last);
    out.segments.push_back(std::move(segment));
  }
  return out;
}

std::string write_oem(const EphemerisExport& e) {
  std::string out;
  key_value(out, "CCSDS_OEM_VERS", "3.0");
  for (const std::string& c : e.comments) comment(out, c);
  comment(out, cat({"Apsis continuous-thrust transfer, two-body gravity, GM = ",
                    number("%.4f", e.mu_km3_per_s2), " km**3/s**2"}));
  comment(out,
          "EME2000 axes; for this two-body plan EME2000 and GCRF coincide to the precision kept");
  comment(out, "one block per arc: do not interpolate across blocks (engine switches)");
  comment(out, leap_second_table_stamp());
  key_value(out, "CREATION_DATE", format_iso8601(e.creation_date, TimeSystem::kUtc, 3));
  key_value(out, "ORIGINATOR", e.originator);
  if (e.message_id) key_value(out, "MESSAGE_ID", *e.message_id);
  const auto label = [&](double t) {
    return format_iso8601(add_seconds(e.epoch, t), e.time_system, kExportEpochDigits);
  };
  for (const EphemerisSegment& s : e.segments) {
    if (s.samples.empty()) continue;
    out.push_back('\n');
    out.append("META_START\n");
    key_value(out, "OBJECT_NAME", e.object_name);
    key_value(out, "OBJECT_ID", e.object_id);
    key_value(out, "CENTER_NAME", "EARTH");
    key_value(out, "REF_FRAME", "EME2000");
    key_value(out, "TIME_SYSTEM", to_string(e.time_system));
    key_value(out, "START_TIME", label(s.samples.front().t_s));
    key_value(out, "STOP_TIME", label(s.samples.back().t_s));
    key_value(out, "INTERPOLATION", "HERMITE");
    // Hermite through n states (position and velocity) is of degree 2n − 1; 5 (three states)
    // where the block has them.
    const int degree = s.samples.size() >= 3 ? 5 : 2 * static_cast<int>(s.samples.size()) - 1;
    key_value(out, "INTERPOLATION_DEGREE", std::to_string(degree));
    out.append("META_STOP\n");
    comment(out, cat({"arc ", std::to_string(s.arc_index), ": ", oem_kind_name(s.kind),
                      s.thrusting ? " (engine on)" : " (engine off)"}));
    for (const EphemerisSample& p : s.samples) {
      out.append(label(p.t_s));
      for (int i = 0; i < 3; ++i) out.append(number(" %.9f", p.position_km(i)));
      for (int i = 0; i < 3; ++i) out.append(number(" %.12f", p.velocity_kmps(i)));
      out.push_back('\n');
    }
  }
  return out;
}

std::string write_csv(const EphemerisExport& e) {
  std::string out =
      cat({"t_s,epoch_", to_string(e.time_system),
           ",arc_index,arc_kind,thrusting,x_km,y_km,z_km,vx_kmps,vy_kmps,vz_kmps,"
           "acc_x_kmps2,acc_y_kmps2,acc_z_kmps2,acc_r_kmps2,acc_t_kmps2,acc_n_kmps2,mass_ratio,"
           "mass_kg\n"});
  for (const EphemerisSegment& s : e.segments) {
    for (const EphemerisSample& p : s.samples) {
      const Vector3& rtn = p.thrust_accel_rtn_kmps2;
      char t[64];
      std::snprintf(t, sizeof t, "%.*f", kExportRelativeTimeDigits, p.t_s);
      out.append(t);
      out.push_back(',');
      out.append(format_iso8601(add_seconds(e.epoch, p.t_s), e.time_system, kExportEpochDigits));
      out.append(cat({",", std::to_string(s.arc_index), ",", to_string(s.kind), ",",
                      s.thrusting ? "1" : "0"}));
      for (int i = 0; i < 3; ++i) out.append(number(",%.9f", p.position_km(i)));
      for (int i = 0; i < 3; ++i) out.append(number(",%.12f", p.velocity_kmps(i)));
      for (int i = 0; i < 3; ++i) out.append(number(",%.12e", p.thrust_accel_kmps2(i)));
      for (int i = 0; i < 3; ++i) out.append(number(",%.12e", rtn(i)));
      out.append(number(",%.12f", p.mass_ratio));
      out.append(e.initial_mass_kg ? number(",%.6f", *e.initial_mass_kg * p.mass_ratio) : ",");
      out.push_back('\n');
    }
  }
  return out;
}

}  // namespace apsis

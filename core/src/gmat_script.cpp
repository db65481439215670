// The GMAT script writer: a Spacecraft at the export's first state, a two-body propagator, one
// ThrustSegment per burn arc in a ThrustHistoryFile (GMAT R2020a+) of accelerations and mass
// flow rates, and a mission sequence that propagates arc by arc, the engine on
// (BeginFileThrust/EndFileThrust) exactly during burn arcs, then reports the final elements.
//
// Why accelerations (ModelAccelAndMassRate) rather than thrust: the plan is made of
// accelerations (T/m0)/η; a thrust file would make GMAT divide by its own mass, which is only
// as exact as the tank figures. The mass flow still drains the tank so the reported mass is
// the plan's.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "apsis/ccsds.hpp"

namespace apsis {
namespace {

std::string concat(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (std::string_view p : parts) out.append(p);
  return out;
}

std::string format_double(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// "08 Jun 2017 00:00:00.000", GMAT's Gregorian format.
std::string gmat_gregorian(const Epoch& epoch, TimeSystem system) {
  constexpr std::array<const char*, 12> kMonths{"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                                                "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};
  const CalendarTime c = to_calendar(epoch, system, 3);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%02d %s %04d %02d:%02d:%02d.%03lld", c.day,
                kMonths[static_cast<std::size_t>(c.month - 1)], c.year, c.hour, c.minute, c.second,
                static_cast<long long>(std::llround(c.fraction_s * 1000.0)));
  return buffer;
}

const char* gmat_date_format(TimeSystem system) {
  switch (system) {
    case TimeSystem::kUtc:
      return "UTCGregorian";
    case TimeSystem::kTai:
      return "TAIGregorian";
    case TimeSystem::kTt:
      return "TTGregorian";
  }
  return "UTCGregorian";
}

std::string segment_name(int arc_index) { return concat({"Arc", std::to_string(arc_index)}); }

}  // namespace

GmatExport write_gmat_script(const EphemerisExport& e,
                             const std::string& thrust_history_file_name) {
  GmatExport out;
  out.thrust_history_file_name = thrust_history_file_name;
  std::vector<const EphemerisSegment*> segments;
  for (const EphemerisSegment& s : e.segments) {
    if (s.samples.size() >= 2) segments.push_back(&s);
  }
  const double m0_kg = e.initial_mass_kg.value_or(kGmatDefaultMassKg);
  const double final_ratio = segments.empty() ? 1.0 : segments.back()->samples.back().mass_ratio;
  // 1 % more fuel than the plan burns, so rounding in GMAT's mass flow never empties the tank.
  const double fuel_kg = 1.01 * m0_kg * (1.0 - final_ratio);
  const double dry_kg = m0_kg - fuel_kg;
  const double exhaust_mps = e.specific_impulse_s * kStandardGravityMps2;
  const double mass_flow_kgps = e.thrust_to_mass_n_per_kg * m0_kg / exhaust_mps;
  const EphemerisSample first =
      segments.empty() ? EphemerisSample{} : segments.front()->samples.front();
  const Epoch start = add_seconds(e.epoch, first.t_s);

  std::string& s = out.script;
  const auto line = [&s](std::initializer_list<std::string_view> parts) {
    s.append(concat(parts));
    s.push_back('\n');
  };
  line({"% Apsis continuous-thrust transfer for GMAT R2020a or later (ThrustHistoryFile)."});
  for (const std::string& c : e.comments) line({"% ", c});
  line({"% Thrust history: '", thrust_history_file_name,
        "' (written with this script; one ThrustSegment per burn arc)."});
  line({"% Two-body Earth point mass, EarthMJ2000Eq (EME2000) axes."});
  if (!e.initial_mass_kg) {
    line({"% No spacecraft mass was given: ", format_double("%.1f", kGmatDefaultMassKg),
          " kg assumed (the acceleration history does not depend on it)."});
  }
  line({});
  line({"Earth.Mu = ", format_double("%.6f", e.mu_km3_per_s2), ";"});
  line({});
  line({"Create ChemicalTank ApsisTank;"});
  line({"ApsisTank.AllowNegativeFuelMass = false;"});
  line({"ApsisTank.FuelMass = ", format_double("%.6f", fuel_kg), ";"});
  line({});
  line({"Create Spacecraft ApsisSat;"});
  line({"ApsisSat.DateFormat = ", gmat_date_format(e.time_system), ";"});
  line({"ApsisSat.Epoch = '", gmat_gregorian(start, e.time_system), "';"});
  line({"ApsisSat.CoordinateSystem = EarthMJ2000Eq;"});
  line({"ApsisSat.DisplayStateType = Cartesian;"});
  const std::array<const char*, 3> position_fields{"X", "Y", "Z"};
  const std::array<const char*, 3> velocity_fields{"VX", "VY", "VZ"};
  for (int i = 0; i < 3; ++i) {
    line({"ApsisSat.", position_fields[static_cast<std::size_t>(i)], " = ",
          format_double("%.9f", first.position_km(i)), ";"});
  }
  for (int i = 0; i < 3; ++i) {
    line({"ApsisSat.", velocity_fields[static_cast<std::size_t>(i)], " = ",
          format_double("%.12f", first.velocity_kmps(i)), ";"});
  }
  line({"ApsisSat.DryMass = ", format_double("%.6f", dry_kg), ";"});
  line({"ApsisSat.Tanks = {ApsisTank};"});
  line({});
  line({"Create ForceModel ApsisForces;"});
  line({"ApsisForces.CentralBody = Earth;"});
  line({"ApsisForces.PointMasses = {Earth};"});
  line({"ApsisForces.Drag = None;"});
  line({"ApsisForces.SRP = Off;"});
  line({"ApsisForces.RelativisticCorrection = Off;"});
  line({});
  line({"Create Propagator ApsisProp;"});
  line({"ApsisProp.FM = ApsisForces;"});
  line({"ApsisProp.Type = PrinceDormand78;"});
  line({"ApsisProp.InitialStepSize = 10;"});
  line({"ApsisProp.Accuracy = 1e-12;"});
  line({"ApsisProp.MinStep = 0;"});
  line({"ApsisProp.MaxStep = 60;"});
  line({});
  std::string segment_list;
  for (const EphemerisSegment* seg : segments) {
    if (!seg->thrusting) continue;
    const std::string name = segment_name(seg->arc_index);
    line({"Create ThrustSegment ", name, ";"});
    line({name, ".ThrustScaleFactor = 1;"});
    line({name, ".ApplyThrustScaleToMassFlow = false;"});
    line({name, ".MassFlowScaleFactor = 1;"});
    line({name, ".MassSource = {ApsisTank};"});
    if (!segment_list.empty()) segment_list.append(", ");
    segment_list.append(name);
  }
  const bool any_burn = !segment_list.empty();
  if (any_burn) {
    line({});
    line({"Create ThrustHistoryFile ApsisThrust;"});
    line({"ApsisThrust.AddThrustSegment = {", segment_list, "};"});
    line({"ApsisThrust.FileName = '", thrust_history_file_name, "';"});
  }
  line({});
  line({"Create ReportFile ApsisReport;"});
  line({"ApsisReport.Filename = 'apsis_final_state.txt';"});
  line({"ApsisReport.WriteHeaders = true;"});
  line({});
  line({"BeginMissionSequence;"});
  for (const EphemerisSegment* seg : segments) {
    const double duration_s = seg->samples.back().t_s - seg->samples.front().t_s;
    line({"% arc ", std::to_string(seg->arc_index), ": ", to_string(seg->kind)});
    if (seg->thrusting) line({"BeginFileThrust ApsisThrust(ApsisSat);"});
    line({"Propagate ApsisProp(ApsisSat) {ApsisSat.ElapsedSecs = ",
          format_double("%.9f", duration_s), "};"});
    if (seg->thrusting) line({"EndFileThrust ApsisThrust(ApsisSat);"});
  }
  line(
      {"Report ApsisReport ApsisSat.UTCGregorian ApsisSat.Earth.SMA ApsisSat.Earth.ECC "
       "ApsisSat.EarthMJ2000Eq.INC ApsisSat.EarthMJ2000Eq.RAAN ApsisSat.EarthMJ2000Eq.AOP "
       "ApsisSat.Earth.TA ApsisSat.TotalMass;"});

  // The thrust history: every segment starts its clock at the spacecraft's epoch (UTC, as
  // GMAT reads Start_Epoch), so rows carry the export's own seconds and no label rounding.
  std::string& t = out.thrust_history;
  const std::string start_utc = gmat_gregorian(start, TimeSystem::kUtc);
  for (const EphemerisSegment* seg : segments) {
    if (!seg->thrusting) continue;
    const std::string name = segment_name(seg->arc_index);
    t.append(concat({"BeginThrust{", name, "}\n"}));
    t.append(concat({"Start_Epoch = ", start_utc, "\n"}));
    t.append("Thrust_Vector_Coordinate_System = EarthMJ2000Eq\n");
    t.append("Thrust_Vector_Interpolation_Method = Linear\n");
    t.append("Mass_Flow_Rate_Interpolation_Method = Linear\n");
    t.append("ModelAccelAndMassRate\n");
    for (const EphemerisSample& p : seg->samples) {
      t.append(format_double("%.9f", p.t_s - first.t_s));
      // GMAT reads accelerations in m/s².
      for (int i = 0; i < 3; ++i)
        t.append(format_double(" %.15e", 1000.0 * p.thrust_accel_kmps2(i)));
      t.append(format_double(" %.12e", mass_flow_kgps));
      t.push_back('\n');
    }
    t.append(concat({"EndThrust{", name, "}\n"}));
  }
  return out;
}

}  // namespace apsis

#pragma once

// Exports of a plan other tools can fly: CCSDS OEM and OCM (CCSDS 502.0-B-3, KVN), a GMAT
// script with its thrust history file, and CSV. Writers take an EphemerisExport (a value type
// that knows nothing of the planner) and return the text; export_from_plan() builds one from a
// plan with a history.
//
// What an export states: EME2000 axes (= GCRF for two-body, frames.hpp) centred on the Earth,
// positions in km, velocities in km/s, thrust accelerations in km/s² along inertial axes (the
// OCM's maneuver blocks optionally in RTN, ManeuverFrame), times as SI seconds after `epoch`
// labelled in `time_system`. Each arc of the plan is its own segment
// (an OEM data block, an OCM trajectory block, an OCM maneuver block per burn arc, a GMAT thrust
// segment per burn arc), so no interpolation crosses an engine switch; consecutive segments
// share their boundary instant.

#include <optional>
#include <string>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/error.hpp"
#include "apsis/time_scales.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

struct EphemerisSample {
  double t_s = 0.0;  // SI seconds after EphemerisExport::epoch
  Vector3 position_km = Vector3::Zero();
  Vector3 velocity_kmps = Vector3::Zero();
  Vector3 thrust_accel_kmps2 = Vector3::Zero();  // inertial; zero while coasting
  // The same acceleration's components along R, T, N (frames.hpp) of this sample's own
  // position and velocity; zero while coasting.
  Vector3 thrust_accel_rtn_kmps2 = Vector3::Zero();
  double mass_ratio = 1.0;  // m/m0
};

// The axes of the OCM's maneuver accelerations (MAN_REF_FRAME).
//
// kEme2000: inertial components. Linear interpolation between rows Δt apart cuts the chord of a
// vector turning at the orbit rate ω, losing (ωΔt)²/8 of the thrust; over a many-revolution
// transfer that energy error becomes an along-track phase drift growing quadratically in time,
// and an open-loop inertial vector then points where the spacecraft no longer is. Fine for a few
// revolutions at a short step (ocm_reflight_test), not for hundreds.
//
// kRtn: components along R = r/|r|, T = N × R, N = (r × v)/|r × v| of the spacecraft's current
// state (CCSDS/SANA orbit-relative frame "RTN", also RSW/RIC), to be turned into inertial axes
// by whoever flies the message with its own r and v at each instant. A spiral's thrust turns
// slowly in these axes, so the rows' linear interpolation keeps it, and a phase drift does not
// turn the thrust.
enum class ManeuverFrame { kEme2000, kRtn };
// "EME2000" or "RTN": the MAN_REF_FRAME value.
const char* to_string(ManeuverFrame frame);

struct EphemerisSegment {
  int arc_index = 0;
  ArcKind kind = ArcKind::kCoast;
  bool thrusting = false;
  std::vector<EphemerisSample> samples;  // time order, first and last on the arc's boundaries
};

struct EphemerisExport {
  Epoch epoch;  // the instant of t = 0
  TimeSystem time_system = TimeSystem::kUtc;
  std::string object_name = "APSIS TRANSFER";
  std::string object_id = "APSIS-0001";
  std::string originator = "APSIS";
  std::optional<std::string> message_id;
  Epoch creation_date;  // written in UTC
  // Initial wet mass; when absent, messages carry mass ratios only (the OCM drops DELTA_MASS, the
  // GMAT script assumes kGmatDefaultMassKg and says so).
  std::optional<double> initial_mass_kg;
  double thrust_to_mass_n_per_kg = 0.0;  // T/m0
  double specific_impulse_s = kDefaultSpecificImpulseS;
  double mu_km3_per_s2 = kMuEarthKm3PerS2;
  ManeuverFrame maneuver_frame = ManeuverFrame::kEme2000;  // the OCM's MAN blocks
  // Written as COMMENT lines (e.g. the reproducibility stamp); one line each, no line breaks.
  std::vector<std::string> comments;
  std::vector<EphemerisSegment> segments;
};

struct ExportOptions {
  Epoch epoch;  // instant of the plan's t = 0
  TimeSystem time_system = TimeSystem::kUtc;
  // RAAN of the initial orbit: the planner's own is 0 (node on +x, frames.hpp); every vector is
  // rotated by this about z.
  double initial_raan_deg = 0.0;
  std::optional<double> initial_mass_kg;
  std::string object_name = "APSIS TRANSFER";
  std::string object_id = "APSIS-0001";
  std::string originator = "APSIS";
  std::optional<std::string> message_id;
  Epoch creation_date;
  std::vector<std::string> comments;
  // The axes of the OCM's maneuver accelerations; the other formats ignore it.
  ManeuverFrame maneuver_frame = ManeuverFrame::kEme2000;
};

// Converts a plan with a history (request.history_step_s) into segments: per arc of positive
// duration, the arc's start state (the plan's arc elements), the history samples strictly inside
// it, and its end state. Thrust acceleration = (T/m0)/η along the yaw/pitch direction of eqs.
// 6-8, and its RTN components at the sample's state; at the arc's two boundaries the direction
// is extrapolated from the nearest samples (quadratic through three, linear through two) because
// the plan keeps no steering there.
// Fails (kInvalidArgument) without a history, for a burn arc without a sample
// ("transfer.history_step_s"), a non-finite RAAN or a non-positive mass.
Expected<EphemerisExport> export_from_plan(const TransferRequest& request, const TransferPlan& plan,
                                           const ExportOptions& options);

// Decimals of the seconds in absolute epochs (microseconds) and of relative times (nanoseconds).
inline constexpr int kExportEpochDigits = 6;
inline constexpr int kExportRelativeTimeDigits = 9;

// CCSDS OEM 3.0 (502.0-B-3 §5, KVN): header, then per segment META_START..META_STOP (OBJECT_NAME,
// OBJECT_ID, CENTER_NAME = EARTH, REF_FRAME = EME2000, TIME_SYSTEM, START_TIME, STOP_TIME,
// INTERPOLATION = HERMITE, INTERPOLATION_DEGREE) and lines "EPOCH X Y Z X_DOT Y_DOT Z_DOT".
std::string write_oem(const EphemerisExport& ephemeris);

// CCSDS OCM 3.0 (502.0-B-3 §6, KVN): header; META_START..META_STOP with TIME_SYSTEM and
// EPOCH_TZERO; per segment a TRAJ block (TRAJ_TYPE = CARTPV, TRAJ_REF_FRAME = EME2000, rows of
// seconds after EPOCH_TZERO); per burn segment a MAN block (MAN_REF_FRAME = EME2000 or RTN as
// ephemeris.maneuver_frame says, DC_TYPE = CONTINUOUS, MAN_COMPOSITION =
// TIME_RELATIVE,ACC_X,ACC_Y,ACC_Z,ACC_INTERP and DELTA_MASS when the mass is known, ACC_X..Z the
// components along that frame's axes (RTN: R, T, N), MAN_UNITS to match, ACC_INTERP = ON: linear
// between rows);
// a PERT block with GM (two-body). Enough to fly the transfer again from the message alone.
std::string write_ocm(const EphemerisExport& ephemeris);

// Mass assumed by the GMAT script when the export has none (the acceleration history does not
// depend on it; only the tank's fuel figures do).
inline constexpr double kGmatDefaultMassKg = 1000.0;

// A GMAT (R2020a or later) script and the thrust history file it reads (`FileName` =
// thrust_history_file_name, resolved by GMAT relative to the script's working directory).
struct GmatExport {
  std::string script;
  std::string thrust_history;
  std::string thrust_history_file_name;
};
GmatExport write_gmat_script(const EphemerisExport& ephemeris,
                             const std::string& thrust_history_file_name = "apsis_transfer.thf");

// One line per sample: time, epoch label, arc, position, velocity, thrust acceleration
// (inertial and RTN), mass ratio and mass; a header row names every column with its unit.
std::string write_csv(const EphemerisExport& ephemeris);

}  // namespace apsis

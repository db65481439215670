#pragma once

// The propagation engine shared by every phase of every strategy: Dormand–Prince 5(4) with
// dense output (Boost.Odeint) on the equinoctial elements plus mass ratio, a steering law
// (what the thrust does), and event detectors (when it starts and stops firing, when the phase
// ends) located by TOMS 748 on the dense output. Coasting is "not firing", not another path.
//
// A strategy (strategy.hpp) is data over this engine: a Schedule of phases, each a steering
// law with its start/stop triggers and its end, solved for its free parameters by the
// strategy and then flown once by fly().

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/error.hpp"
#include "apsis/transfer.hpp"

namespace apsis::engine {

// a_km, h, k, p, q, lambda_rad, mass_ratio η = m/m0.
using StateVector = std::array<double, 7>;

Equinoctial elements_of(const StateVector& x);
StateVector make_state(const Equinoctial& el, double mass_ratio);

struct Propulsion {
  double thrust_to_mass_kmps2 = 0.0;  // T/m0
  double exhaust_speed_kmps = 0.0;    // c = Isp·g0

  double accel_kmps2(double mass_ratio) const { return thrust_to_mass_kmps2 / mass_ratio; }
  // dη/dt while firing (eq. 5).
  double mass_ratio_rate_per_s() const { return -thrust_to_mass_kmps2 / exhaust_speed_kmps; }
  // Effective Δv of a burn from η0 to η1: eq. 38 with its typos corrected (ERRATA 2). With
  // η1 − η0 = −(T/m0)τ/c (eq. 36) it reduces to the rocket equation c·ln(η0/η1) = ∫ T/m dt.
  double delta_v_mps(double eta0, double eta1) const;
};

// The osculating state as the laws and detectors see it.
struct OrbitPoint {
  Equinoctial el;
  double eccentric_longitude_rad;
  double mass_ratio;
  double t_s = 0.0;  // transfer time
};
OrbitPoint orbit_point(const StateVector& x, double t_s);

// Thrust direction as a unit vector in the f, g, w frame.
using SteeringLaw = std::function<Vector3(const OrbitPoint&)>;

enum class Crossing { kRising, kFalling };

// Event sampling: a switching function is evaluated at least this many times per orbit so that
// no pair of crossings of a once-per-revolution function falls between two samples.
inline constexpr int kEventSamplesPerRevolution = 16;

// A switching function g(x): the event is a zero crossing in the given direction, taken only
// where `armed` (if set) holds at the crossing.
struct EventDetector {
  std::function<double(const OrbitPoint&)> g;
  Crossing crossing = Crossing::kRising;
  std::function<bool(const OrbitPoint&)> armed;
  // The engine samples g at least kEventSamplesPerRevolution times a revolution, enough for a
  // function that crosses zero once or twice per revolution; a state shorter than that (a
  // shadow) asks for more. A sign change that begins and ends between two samples is missed.
  int samples_per_revolution = kEventSamplesPerRevolution;
};

// One phase of a strategy: a steering law plus its triggers and its end.
struct PhaseSpec {
  Phase phase = Phase::kFirstBurn;
  ArcKind burn_kind = ArcKind::kRaiseApogee;
  ArcKind coast_kind = ArcKind::kCoast;
  SteeringLaw steering;
  bool fire_at_start = true;
  std::vector<EventDetector> start_firing;  // watched while coasting: any one starts a burn
  std::vector<EventDetector> stop_firing;   // watched while firing: any one stops it
  std::optional<EventDetector> end;         // watched always; ends the phase
  std::optional<int> end_after_burns;       // the phase ends when this many burns have stopped
};

// Mass ratio η = m/m0 at which a burn stops the plan as "propellant exhausted": 95 % of the
// initial mass burnt is beyond any single stage, and the acceleration would diverge as η → 0.
inline constexpr double kMinimumMassRatio = 0.05;

// What acts on the spacecraft besides two-body gravity and the thrust, on coasts and burns.
struct ForceModel {
  double j2 = 0.0;  // the Earth's J2 (kJ2Earth); 0: two-body
};

struct IntegratorSettings {
  double abs_tol = 1e-11;
  double rel_tol = 1e-11;
  int max_arcs = 20000;
  double max_revolutions = 20000.0;
  // Where every phase adds the steps and revolutions it integrated (none when null).
  PlanningWork* work = nullptr;
  ForceModel forces;
};

// The Earth's cylindrical shadow (shadow_depth_km in dynamics.hpp), the Sun placed by the
// low-precision ephemeris (sun.hpp) at the epoch plus the transfer time.
struct EarthShadow {
  double epoch_days_since_j2000_tt = 0.0;  // the transfer's t = 0
  double radius_km = kEarthEquatorialRadiusKm;
};
// Shadow depth (positive inside) of the spacecraft at `pt`.
double shadow_depth_km(const EarthShadow& shadow, const OrbitPoint& pt);

// For a phase that fires throughout (no triggers of its own, as a spiral): the engine off in the
// shadow. Entering it stops the burn, leaving it starts it again; those coasts are
// ArcKind::kEclipse; a phase that begins in the shadow begins coasting. `start`: where the
// phase begins.
PhaseSpec fire_outside_shadow(PhaseSpec spec, const EarthShadow& shadow, const OrbitPoint& start);

// Receives the state on a uniform time grid (for the element history): t = n·step_s, n ≥ 0,
// each grid time once, up to the end of the flight.
class HistoryRecorder {
 public:
  using Sink = std::function<bool(const HistorySample&)>;  // false: stop the flight
  // Appends to `out`, at most kMaxHistorySamples.
  HistoryRecorder(double step_s, std::vector<HistorySample>& out);
  // Hands every sample to `sink`, at most `max_samples`.
  HistoryRecorder(double step_s, std::int64_t max_samples, Sink sink);
  // Records every grid time in [t0, t1) (and t1 itself when `last`). An error when the sample
  // cap would be exceeded (kBudgetExceeded) or the sink refused a sample (kCancelled).
  std::optional<Error> record(double t0_s, double t1_s, bool last,
                              const std::function<StateVector(double)>& state_at,
                              const SteeringLaw* law, int arc_index);
  void set_arc_offset(int offset) { arc_offset_ = offset; }
  [[nodiscard]] std::int64_t recorded() const { return recorded_; }

 private:
  HistorySample sample_at(double t, const StateVector& x, const SteeringLaw* law,
                          int arc_index) const;
  double step_s_;
  std::int64_t max_samples_;
  Sink sink_;
  std::int64_t next_index_ = 0;
  std::int64_t recorded_ = 0;
  int arc_offset_ = 0;
};

// kCancelled: a HistorySink (or a recorder's sink) refused a sample.
Error history_receiver_stopped();

// How many samples a recorder with `step_s` records over a flight of [0, duration_s]: the grid
// times n·step_s ≤ duration_s.
std::int64_t history_sample_count(double duration_s, double step_s);

struct PhaseRun {
  StateVector x;
  double t_s = 0.0;
  std::vector<Arc> arcs;
};

Expected<PhaseRun> run_phase(const PhaseSpec& spec, const StateVector& x0, double t0_s,
                             const Propulsion& propulsion, const IntegratorSettings& settings,
                             const CancelCheck& cancelled, HistoryRecorder* recorder);

// One step of a schedule: sees the state where its phase would begin and returns the phase to
// fly, or nothing to skip it (e.g. no recircularization when the orbit is already circular).
using PhaseFactory = std::function<std::optional<PhaseSpec>(const OrbitPoint& start)>;

// A whole transfer (or its tail) as data: where and when it starts, and its phases in order.
struct Schedule {
  StateVector start{};
  std::vector<PhaseFactory> phases;
  double start_time_s = 0.0;
};

// Flies a schedule phase after phase; arcs come out in time order, history (when a recorder is
// given) on one uniform grid across all phases.
Expected<PhaseRun> fly(const Schedule& schedule, const Propulsion& propulsion,
                       const IntegratorSettings& settings, const CancelCheck& cancelled,
                       HistoryRecorder* recorder);

// A phase that coasts until the spacecraft reaches the osculating apogee.
PhaseSpec coast_to_apogee_phase(Phase phase);
// A phase that coasts until the eccentric anomaly from apogee rises through `anomaly_rad` (in
// (−π, π); 0 is the apogee).
PhaseSpec coast_to_anomaly_phase(Phase phase, double anomaly_rad);

}  // namespace apsis::engine

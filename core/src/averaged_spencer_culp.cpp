// Spencer & Culp's strategy averaged over each revolution (apsis/averaged_spencer_culp.hpp): a
// small phase engine over the averaged Gauss equations (a steering law at the quadrature nodes,
// the arc it fires on, the event that ends the phase), the plane change's window solved by
// TOMS 748, and the plan's arcs placed by the revolution count.

#include "apsis/averaged_spencer_culp.hpp"

#include <boost/math/tools/toms748_solve.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "apsis/averaged_dynamics.hpp"
#include "apsis/averaged_transfer.hpp"
#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/steering.hpp"
#include "apsis/sun.hpp"
#include "format_number.hpp"
#include "shooting.hpp"
#include "spencer_culp.hpp"
#include "step_control.hpp"

namespace apsis {

namespace {

// a km, h, k, p, q, mass ratio η, Δv km/s, revolutions ∫ n dt / 2π, Ω_w, the node the plane
// change's windows are centred on (rad), and the eclipse time (s): the time the engine would
// fire but the Earth hides the Sun (the penumbra's lost share of the thrust counted as time).
// And the firing time (s): the time the schedule asks the engine to fire, before the shadow.
using OdeState = std::array<double, 11>;
enum Slot : std::size_t { kA, kH, kK, kP, kQ, kEta, kDeltaV, kRevolutions, kNode, kEclipse, kFiring };

Equinoctial elements_of(const OdeState& y) { return {y[kA], y[kH], y[kK], y[kP], y[kQ], 0.0}; }

constexpr double kTolerance = kAveragedSpencerCulpTolerance;
constexpr int kCancelPollSteps = 16;
// Work budget in averaged right-hand sides. A whole solve takes 886 to 1,477 of them (its
// window solved in 5 or 6 trial flights; AveragedTransfer::rhs_evaluations, LEO to GEO from
// 28.5° and 70° at 1e-5, 1e-4 and 1e-3 N/kg), with the shadow and J2 from 2017-06-08 5,189
// to 135,635 (5 to 27 trials): this is over twice the most.
constexpr long kMaxRhsEvaluations = 300'000;
// The window's solve: TOMS 748 on the half-width until the plane change's revolutions are within
// kWindowRevolutionTolerance of their integer count (a trial within it is taken as the root), or
// the bracket within kWindowRelTol. The trial flights' revolutions carry integration noise of
// ~1e-7 (measured on BM_ShadowAndJ2's LEO at 1e-4 N/kg: windows 1e-12 rad apart differ by 8e-8
// revolutions, of either sign), and TOMS 748 spent 6 of its 11 trials inside it; at GEO the
// tolerance is 0.09 s of the last window. Measured: there 5 trials instead of 11 (154-166 ms
// instead of 270-300); to 42164 km from LEO at 28.5° and 70°, 1e-5 to 1e-3 N/kg, 5 or 6
// instead of 7 to 9, and with the shadow and J2 at 1e-4 N/kg 8 instead of 19 and 20, the same
// Δv to 1e-4 m/s.
// (With the shadow at 1e-5 N/kg the revolutions jump by up to ~20 where the plane change's end
// crosses an eclipse season: 10 and 27 trials, either way.)
constexpr double kWindowRevolutionTolerance = 1e-6;
constexpr double kWindowRelTol = 1e-12;
// Every TOMS 748 here: the window, the phases' ends, the arcs' revolution boundaries.
constexpr std::uintmax_t kMaxRootIterations = 100;
// The narrowest trial window is its sin w estimate halved at most this often (2⁻⁶⁰ of it, far
// below any window that ends a plane change of 1e-10 rad in one revolution at 1e-5 N/kg).
constexpr int kMaxWindowHalvings = 60;
// The bracket's lower end as a fraction of the sin w estimate of the window (solve_window):
// below it by more than the estimate's error (the mass ratio's and the shadow's change of the
// rate along the plane change, a few per cent).
constexpr double kWindowGuessMargin = 0.95;
// A trial window that has not ended the plane change after this many times its revolution
// count is too narrow: its flight stops there.
constexpr double kTrialRevolutionFactor = 4.0;
// Below this |tan(i/2)| the windows' node stops following the orbit's (Model::node_rate), which
// is undefined at i = 0: a plane turn after it is at most this times the eclipse's asymmetry
// (2e-5 rad of inclination, 0.001°, for a window wholly lit on one side).
constexpr double kNodeTrackingMinPole = 1e-5;
// The arcs' boundaries in time: a microsecond (as averaged_arcs' eclipses).
constexpr double kArcTimeToleranceS = 1e-6;

struct AveragedPhase {
  Phase phase = Phase::kFirstBurn;
  // Unit thrust direction in RTN at a quadrature node.
  std::function<Vector3(const Equinoctial&, const OrbitNode&)> steering;
  // The arc of eccentric longitude the engine fires on; the whole revolution when empty.
  std::function<std::optional<LongitudeArc>(const OdeState&)> window;
  // The phase ends where this falls through zero.
  std::function<double(const OdeState&)> end;
};

// Eccentric longitude F at true longitude L: E = ν − 2 atan(β sin ν / (1 + β cos ν)), β =
// e / (1 + √(1 − e²)), in longitudes (F − ϖ = E, L − ϖ = ν, e sin ν = k sin L − h cos L).
double eccentric_longitude_at(const Equinoctial& el, double true_longitude_rad) {
  const double b = 1.0 / (1.0 + std::sqrt(1.0 - el.h * el.h - el.k * el.k));
  const double sl = std::sin(true_longitude_rad);
  const double cl = std::cos(true_longitude_rad);
  return true_longitude_rad -
         2.0 * std::atan2(b * (el.k * sl - el.h * cl), 1.0 + b * (el.k * cl + el.h * sl));
}

struct Recording {
  std::vector<double> t_s;
  std::vector<AveragedTrajectory::State> states;
  std::vector<AveragedTrajectory::State> rates;
  FiringTime firing;
};

struct Flight {
  double t_s = 0.0;
  OdeState y{};
};

class Model {
 public:
  Model(const TransferRequest& request, const CancelCheck& cancelled)
      : thrust_to_mass_kmps2_(request.thrust_to_mass_n_per_kg / 1000.0),
        epoch_days_(request.epoch_days_since_j2000_tt.value_or(0.0)),
        cancelled_(cancelled) {
    options_.j2 = request.j2;
    options_.earth_shadow = request.earth_shadow;
    options_.specific_impulse_s = request.specific_impulse_s;
  }

  void rates(const AveragedPhase& phase, const OdeState& y, double t_s, OdeState& dy) {
    ++rhs_evaluations_;
    const Equinoctial el = elements_of(y);
    AveragingOptions options = options_;
    // The share of the revolution the engine is asked to fire on, before the shadow.
    double firing_fraction = 1.0;
    if (phase.window) {
      options.firing_window = phase.window(y);
      const LongitudeArc& w = *options.firing_window;
      firing_fraction = (mean_longitude_from_eccentric_rad(el.h, el.k, w.end_rad) -
                         mean_longitude_from_eccentric_rad(el.h, el.k, w.begin_rad)) /
                        kTwoPi;
    }
    if (options.earth_shadow) options.sun_direction = sun_direction_eme2000(epoch_days_ + t_s / kSecondsPerDay);
    const double accel = thrust_to_mass_kmps2_ / y[kEta];
    const AveragedRates r = averaged_rates(el, accel, phase.steering, options);
    for (std::size_t i = 0; i < 5; ++i) dy[i] = r.elements_per_s(static_cast<Eigen::Index>(i));
    dy[kEta] = r.mass_rate_per_s * y[kEta];
    dy[kDeltaV] = accel * r.lit_fraction;
    dy[kRevolutions] = mean_motion_rad_per_s(el.a_km) / kTwoPi;
    dy[kNode] = node_rate(y, dy);
    dy[kEclipse] = options.earth_shadow ? std::max(0.0, firing_fraction - r.lit_fraction) : 0.0;
    dy[kFiring] = firing_fraction;
  }

  // Flies `phase` from (t0, y0) to its end event, or to `max_revolutions` past the start.
  Expected<Flight> fly(const AveragedPhase& phase, const OdeState& y0, double t0_s,
                       double max_revolutions, Recording* recording) {
    ++flights_;
    auto rhs = [&](const OdeState& x, OdeState& dx, double t) { rates(phase, x, t, dx); };
    if (!(phase.end(y0) > 0.0)) return Flight{t0_s, y0};
    auto record = [&](double t, const OdeState& x) {
      if (recording == nullptr) return;
      OdeState dx{};
      rhs(x, dx, t);
      recording->t_s.push_back(t);
      recording->states.push_back(trajectory_state(x));
      recording->rates.push_back(trajectory_state(dx));
      recording->firing.t_s.push_back(t);
      recording->firing.firing_s.push_back(x[kFiring]);
      recording->firing.rates.push_back(dx[kFiring]);
    };
    record(t0_s, y0);
    auto stepper = ode::make_dense_dopri5<OdeState>(kTolerance, kTolerance);
    stepper.initialize(y0, t0_s, 0.1 * orbital_period_s(y0[kA]));
    for (long steps = 1;; ++steps) {
      stepper.do_step(rhs);
      if (cancelled_ && steps % kCancelPollSteps == 0 && cancelled_()) {
        return Error{ErrorCode::kCancelled, "cancelled", {}};
      }
      if (rhs_evaluations_ > kMaxRhsEvaluations) {
        return Error{ErrorCode::kBudgetExceeded,
                     std::string("averaged ") + to_string(phase.phase) + ": over the budget of " +
                         std::to_string(kMaxRhsEvaluations) + " averaged right-hand sides",
                     {}};
      }
      const OdeState& x = stepper.current_state();
      // As the osculating engine's kPropellantExhausted: rather than integrate towards η = 0,
      // where the acceleration diverges and the step collapses (a specific impulse of a few s).
      if (!(x[kEta] > engine::kMinimumMassRatio)) {
        return Error{ErrorCode::kBudgetExceeded,
                     std::string("propellant exhausted in phase ") + to_string(phase.phase) +
                         " (averaged): the mass ratio fell to " + format_number(engine::kMinimumMassRatio) +
                         " by t = " + format_number(stepper.current_time()) +
                         " s; a higher specific_impulse_s is needed",
                     {}};
      }
      const double e = std::hypot(x[kH], x[kK]);
      if (!(x[kA] > 0.0 && e < 1.0)) {
        return Error{ErrorCode::kNotConverged,
                     std::string("averaged ") + to_string(phase.phase) +
                         " left the elliptical orbits (a " + format_number(x[kA]) + " km, e " +
                         format_number(e) + ")",
                     {}};
      }
      if (!(phase.end(x) > 0.0)) {
        OdeState at{};
        const auto gap = [&](double t) {
          stepper.calc_state(t, at);
          return phase.end(at);
        };
        std::uintmax_t iterations = kMaxRootIterations;
        // The bracket's upper end: the first time at which the phase has ended.
        const double t_end = boost::math::tools::toms748_solve(
                                 gap, stepper.previous_time(), stepper.current_time(),
                                 [](double a, double b) { return b - a <= kArcTimeToleranceS; },
                                 iterations)
                                 .second;
        stepper.calc_state(t_end, at);
        record(t_end, at);
        return Flight{t_end, at};
      }
      record(stepper.current_time(), x);
      if (x[kRevolutions] - y0[kRevolutions] > max_revolutions) {
        return Flight{stepper.current_time(), x};
      }
    }
  }

  [[nodiscard]] double thrust_to_mass_kmps2() const { return thrust_to_mass_kmps2_; }

  // The windows' node's rate: J2's regression. With the shadow, the orbit's own node's rate
  // (which includes it), while the pole is off the target's axis by more than
  // kNodeTrackingMinPole: an eclipse cuts a window asymmetrically about the node and turns the
  // plane about another axis, and windows held on the first node would end the plane change
  // off the target's pole by that turn (0.4° LEO to GEO at 1e-4 N/kg).
  [[nodiscard]] double node_rate(const OdeState& y, const OdeState& dy) const {
    const double pole2 = y[kP] * y[kP] + y[kQ] * y[kQ];
    if (options_.earth_shadow && pole2 > kNodeTrackingMinPole * kNodeTrackingMinPole) {
      return (y[kQ] * dy[kP] - y[kP] * dy[kQ]) / pole2;
    }
    return options_.j2 ? j2_secular_rates(elements_of(y)).raan_rad_per_s : 0.0;
  }
  [[nodiscard]] long rhs_evaluations() const { return rhs_evaluations_; }
  [[nodiscard]] int flights() const { return flights_; }

 private:
  // The AveragedTrajectory layout with unit scales: a in km, t in s, Δv in km/s; no costates.
  static AveragedTrajectory::State trajectory_state(const OdeState& y) {
    AveragedTrajectory::State s = AveragedTrajectory::State::Zero();
    for (std::size_t i = 0; i < 6; ++i) s(static_cast<Eigen::Index>(i)) = y[i];
    s(12) = y[kDeltaV];
    s(13) = y[kEclipse];
    s(14) = y[kRevolutions];
    return s;
  }

  double thrust_to_mass_kmps2_;
  double epoch_days_;
  CancelCheck cancelled_;
  AveragingOptions options_;
  long rhs_evaluations_ = 0;
  int flights_ = 0;
};

AveragedPhase first_burn(double target_radius_km) {
  AveragedPhase phase;
  phase.phase = Phase::kFirstBurn;
  phase.steering = [](const Equinoctial& el, const OrbitNode& node) {
    return fgw_to_rtn(max_semi_major_axis_rate_direction(el, node.eccentric_longitude_rad),
                      node.true_longitude_rad);
  };
  phase.end = [target_radius_km](const OdeState& y) {
    return target_radius_km - apogee_radius_km(elements_of(y));
  };
  return phase;
}

// Normal thrust (sign `normal_sign` along the orbit normal) in a window of half-width
// `half_width_rad` about the descending node Ω_w + π, until the pole's component along the
// node's direction, tan(i/2) cos(Ω − Ω_w), passes tan(i_t/2). At the descending node di/dt =
// −a_N r / h, so +1 lowers the inclination.
AveragedPhase plane_change(double half_width_rad, double normal_sign, double target_inclination_rad) {
  AveragedPhase phase;
  phase.phase = Phase::kPlaneChange;
  phase.steering = [normal_sign](const Equinoctial&, const OrbitNode&) {
    return Vector3(0.0, 0.0, normal_sign);
  };
  phase.window = [half_width_rad](const OdeState& y) -> std::optional<LongitudeArc> {
    const double centre = eccentric_longitude_at(elements_of(y), y[kNode] + kPi);
    return LongitudeArc{centre - half_width_rad, centre + half_width_rad};
  };
  const double q_target = std::tan(0.5 * target_inclination_rad);
  phase.end = [normal_sign, q_target](const OdeState& y) {
    const double along_node = y[kP] * std::sin(y[kNode]) + y[kQ] * std::cos(y[kNode]);
    return normal_sign * (along_node - q_target);
  };
  return phase;
}

// The osculating recircularization's law (recircularization_phase), averaged: the
// apogee-holding direction, fired where r/rp is at least `coast_radius_ratio` (its coast rule,
// averaged over both passes: the arc about perigee below the ratio is coasted), until e falls
// to `stop_eccentricity`. r/rp = (1 − e cos E)/(1 − e) ≥ c where cos E ≤ (1 − c (1 − e))/e.
AveragedPhase recircularization(double stop_eccentricity, double coast_radius_ratio) {
  AveragedPhase phase;
  phase.phase = Phase::kRecircularization;
  phase.steering = [](const Equinoctial& el, const OrbitNode& node) {
    return fgw_to_rtn(apogee_holding_direction(el, node.eccentric_longitude_rad),
                      node.true_longitude_rad);
  };
  phase.window = [coast_radius_ratio](const OdeState& y) -> std::optional<LongitudeArc> {
    const Equinoctial el = elements_of(y);
    const double e = eccentricity(el);
    const double cos_limit = (1.0 - coast_radius_ratio * (1.0 - e)) / e;
    if (!(cos_limit < 1.0)) return std::nullopt;  // r/rp ≥ c all the way round
    const double perigee = std::atan2(el.h, el.k);
    const double from_perigee = std::acos(std::max(-1.0, cos_limit));
    return LongitudeArc{perigee + from_perigee, perigee + kTwoPi - from_perigee};
  };
  phase.end = [stop_eccentricity](const OdeState& y) {
    return eccentricity(elements_of(y)) - stop_eccentricity;
  };
  return phase;
}

// The osculating trim (trim_phase), averaged: the apogee-holding direction in a window of
// half-width `half_width_rad` about apogee, until e falls to `final_eccentricity`.
AveragedPhase trim(double final_eccentricity, double half_width_rad) {
  AveragedPhase phase = recircularization(final_eccentricity, 1.0);
  phase.phase = Phase::kTrim;
  phase.window = [half_width_rad](const OdeState& y) -> std::optional<LongitudeArc> {
    const Equinoctial el = elements_of(y);
    const double apogee = std::atan2(el.h, el.k) + kPi;
    return LongitudeArc{apogee - half_width_rad, apogee + half_width_rad};
  };
  return phase;
}

struct WindowSolution {
  int count = 0;
  double half_width_rad = 0.0;
  int trials = 0;
};

// The half-width w for which `count` revolutions of windows end on the target inclination, with
// count as the osculating strategy's (solve_plane_change: the widest window's count at the
// start's rate), or, where the shadow makes the widest window need more, its revolutions to the
// end rounded up. The revolutions a window needs fall as
// it widens (a wider window adds normal thrust of the same sign, where lit), so
// "revolutions(w) = count" has one root.
Expected<WindowSolution> solve_window(Model& model, const TransferRequest& request,
                                      const OdeState& y1, double t1_s, double normal_sign) {
  const Equinoctial el = elements_of(y1);
  const double target_rad = request.target_orbit.inclination_deg * kRadPerDeg;
  const double di_needed = std::abs(inclination_rad(el) - target_rad);
  const double accel = model.thrust_to_mass_kmps2() / y1[kEta];
  const double widest_rad = request.options.plane_change_max_half_window_deg * kRadPerDeg;
  // The count the widest window needs at the start's rate (as the osculating strategy), without
  // the shadow, which only adds to it.
  const double di_widest = engine::window_inclination_change_rad(el, accel, widest_rad);
  const int first_count = std::max(1, static_cast<int>(std::ceil(di_needed / di_widest)));
  const double cap = kTrialRevolutionFactor * first_count;
  std::optional<Error> failure;
  int trials = 0;
  // Revolutions to the end, or past the cap for a window that has not ended there.
  const auto revolutions = [&](double w) {
    ++trials;
    auto flight = model.fly(plane_change(w, normal_sign, target_rad), y1, t1_s, cap, nullptr);
    if (!flight) {
      failure = flight.error();
      return 0.0;  // ends the solve; the failure is returned below
    }
    return flight->y[kRevolutions] - y1[kRevolutions];
  };
  const double at_widest_revolutions = revolutions(widest_rad);
  if (failure) return *failure;
  if (at_widest_revolutions > cap) {
    return Error{ErrorCode::kNotConverged,
                 "averaged plane change: windows of half-width " +
                     format_number(request.options.plane_change_max_half_window_deg) +
                     " deg do not remove the inclination in " + format_number(cap) + " revolutions",
                 {}};
  }
  // Or, where the shadow makes the widest window need more, its own revolutions rounded up.
  const int count = std::max(first_count, static_cast<int>(std::ceil(at_widest_revolutions)));
  // Revolutions to the end minus count: positive for too narrow a window, zero within the
  // tolerance (TOMS 748 returns at a zero).
  const auto excess = [&](double w) {
    const double revs = revolutions(w);
    if (failure) return -1.0;  // ends the solve; the failure is returned below
    return std::abs(revs - count) <= kWindowRevolutionTolerance ? 0.0 : revs - count;
  };
  const double at_widest = at_widest_revolutions - count;
  // A window narrow enough to need more than count revolutions. A window's inclination change
  // per revolution goes as sin w (−f sin w/(π n a) on a circle), so the root is near
  // sin w = sin w_widest · revolutions(w_widest)/count: the bracket's lower end starts just
  // below that and is halved from there (a small plane change ends inside the first revolution
  // of a window of a few degrees).
  double narrowest =
      kWindowGuessMargin *
      std::asin(std::min(1.0, std::sin(widest_rad) * at_widest_revolutions / count));
  double at_narrowest = excess(narrowest);
  if (failure) return *failure;
  for (int halving = 0; halving < kMaxWindowHalvings && at_narrowest < 0.0; ++halving) {
    narrowest *= 0.5;
    at_narrowest = excess(narrowest);
    if (failure) return *failure;
  }
  if (!(at_narrowest >= 0.0)) {
    return Error{ErrorCode::kNotConverged,
                 "averaged plane change: no window narrower than " +
                     format_number(request.options.plane_change_max_half_window_deg) +
                     " deg needs more than " + std::to_string(count) + " revolutions",
                 {}};
  }
  if (at_narrowest == 0.0) return WindowSolution{count, narrowest, trials};
  if (std::abs(at_widest) <= kWindowRevolutionTolerance) return WindowSolution{count, widest_rad, trials};
  std::uintmax_t iterations = kMaxRootIterations;
  const auto [lo, hi] = boost::math::tools::toms748_solve(
      excess, narrowest, widest_rad, at_narrowest, at_widest,
      [](double a, double b) { return b - a <= kWindowRelTol * b; }, iterations);
  if (failure) return *failure;
  return WindowSolution{count, 0.5 * (lo + hi), trials};
}

// The time at which the path's revolution count reaches `revolutions`, within [from, to].
double time_at_revolutions(const AveragedTrajectory& path, double revolutions, double from_s,
                           double to_s) {
  const auto gap = [&](double t) { return path.at(t).revolutions - revolutions; };
  if (gap(to_s) <= 0.0) return to_s;
  if (gap(from_s) >= 0.0) return from_s;
  std::uintmax_t iterations = kMaxRootIterations;
  const auto [lo, hi] = boost::math::tools::toms748_solve(
      gap, from_s, to_s, [](double a, double b) { return b - a <= kArcTimeToleranceS; },
      iterations);
  return 0.5 * (lo + hi);
}

ArcState arc_state(const AveragedPoint& pt) { return {pt.elements, pt.mass_ratio}; }

}  // namespace

Expected<AveragedSpencerCulp> solve_averaged_spencer_culp(const TransferRequest& request,
                                                          const CancelCheck& cancelled) {
  Model model(request, cancelled);
  OdeState y0{};
  y0[kA] = request.initial_orbit.radius_km;
  y0[kQ] = std::tan(0.5 * request.initial_orbit.inclination_deg * kRadPerDeg);
  y0[kEta] = 1.0;
  Recording recording;
  const double no_cap = std::numeric_limits<double>::infinity();
  auto first = model.fly(first_burn(request.target_orbit.radius_km), y0, 0.0, no_cap, &recording);
  if (!first) return first.error();

  AveragedSpencerCulp solved;
  solved.first_burn_end_s = first->t_s;
  OdeState y1 = first->y;
  Flight last = *first;
  const Equinoctial el1 = elements_of(y1);
  const double target_rad = request.target_orbit.inclination_deg * kRadPerDeg;
  const double di_rad = inclination_rad(el1) - target_rad;
  if (di_rad != 0.0) {
    // The windows' node: the orbit's (on its f axis, Ω = 0, for an equatorial start).
    y1[kNode] = std::atan2(el1.p, el1.q);
    const double sign = di_rad > 0.0 ? 1.0 : -1.0;
    auto window = solve_window(model, request, y1, first->t_s, sign);
    if (!window) return window.error();
    auto flown = model.fly(plane_change(window->half_width_rad, sign, target_rad), y1,
                           first->t_s, no_cap, &recording);
    if (!flown) return flown.error();
    last = *flown;
    const double r_threshold_km = el1.a_km * (1.0 + eccentricity(el1) * std::cos(window->half_width_rad));
    solved.plane_change = {window->count,
                           window->half_width_rad * kDegPerRad,
                           0.0,
                           1000.0 * speed_kmps(el1.a_km, r_threshold_km),
                           sign,
                           window->trials};
  }
  solved.plane_change_end_s = last.t_s;
  // From a circular start the mean e stays 0 (see the header); the shadow, off the flight
  // direction's symmetric thrust, raises it, and the osculating strategy's last two phases
  // remove it, as there: recircularization to e_stop, then the trim to the tolerance.
  const double e_tol = request.final_eccentricity_tolerance;
  const double e_stop = std::max(e_tol, request.options.recircularization_switch_eccentricity);
  for (const AveragedPhase& phase :
       {recircularization(e_stop, request.options.coast_radius_ratio),
        trim(e_tol, request.options.trim_half_window_deg * kRadPerDeg)}) {
    if (!(phase.end(last.y) > 0.0)) continue;
    auto flown = model.fly(phase, last.y, last.t_s, no_cap, &recording);
    if (!flown) return flown.error();
    last = *flown;
  }
  solved.recircularization_end_s = last.t_s;
  const Equinoctial final_el = elements_of(last.y);

  AveragedTransfer& path = solved.path;
  path.delta_v_mps = 1000.0 * last.y[kDeltaV];
  path.time_s = last.t_s;
  path.revolutions = last.y[kRevolutions];
  path.eclipse_time_s = last.y[kEclipse];
  path.final_mass_ratio = last.y[kEta];
  path.final_elements = final_el;
  path.final_raan_deg = std::atan2(final_el.p, final_el.q) * kDegPerRad;
  path.start_mean_longitude_rad =
      request.initial_argument_of_latitude_deg.value_or(0.0) * kRadPerDeg;
  path.rhs_evaluations = model.rhs_evaluations();
  path.trajectories = model.flights();
  path.trajectory = AveragedTrajectory({1.0, 1.0, 1.0}, std::move(recording.t_s),
                                       std::move(recording.states), std::move(recording.rates));
  solved.firing = std::move(recording.firing);
  return solved;
}

double FiringTime::at(double time_s) const {
  if (t_s.empty()) return 0.0;
  return cubic_hermite(t_s, firing_s, rates, time_s);
}

Expected<TransferPlan> averaged_spencer_culp_plan(const TransferRequest& request,
                                                  const AveragedSpencerCulp& solved) {
  const AveragedTrajectory& path = solved.path.trajectory;
  const engine::Propulsion propulsion{request.thrust_to_mass_n_per_kg / 1000.0,
                                      request.specific_impulse_s * kStandardGravityMps2 / 1000.0};
  const double t1 = solved.first_burn_end_s;
  const double t2 = solved.plane_change_end_s;
  const double t3 = solved.recircularization_end_s;
  const int windows = solved.plane_change.windows;
  // Recircularization and trim as revolutions of windows, one per revolution begun.
  const int recircularization_slices =
      t3 > t2 ? std::max(1, static_cast<int>(std::ceil(path.at(t3).revolutions -
                                                        path.at(t2).revolutions)))
              : 0;
  // The first burn, cut at its eclipses (with the shadow).
  std::vector<Arc> first_burn = eclipse_cut_arcs(
      request, path, solved.path.start_mean_longitude_rad,
      {ArcKind::kRaiseApogee, Phase::kFirstBurn, 0.0, t1});
  // A window with an eclipse is two arcs.
  const std::size_t arcs_per_window = request.earth_shadow ? 3 : 2;
  const std::size_t arc_count =
      first_burn.size() +
      arcs_per_window * static_cast<std::size_t>(windows + recircularization_slices);
  if (arc_count > static_cast<std::size_t>(request.options.max_arcs)) {
    return Error{ErrorCode::kBudgetExceeded,
                 "the paper's averaged plan needs up to " + std::to_string(arc_count) + " arcs (" +
                     std::to_string(first_burn.size()) +
                     " in its first burn, a coast and a window in each of its " +
                     std::to_string(windows + recircularization_slices) +
                     " windowed revolutions" +
                     (request.earth_shadow ? ", and the window's eclipse" : "") +
                     "), over the planner's budget of " +
                     std::to_string(request.options.max_arcs) + " arcs",
                 {}};
  }
  TransferPlan plan;
  plan.strategy = request.strategy;
  plan.fidelity = Fidelity::kAveraged;
  plan.plane_change = solved.plane_change;
  plan.arcs = std::move(first_burn);
  plan.arcs.reserve(arc_count);
  // An arc from `from_s` to `to_s` whose states are the path's at `state_from_s` and
  // `state_to_s`.
  const auto add_arc = [&](ArcKind kind, Phase phase, double from_s, double to_s,
                           double state_from_s, double state_to_s) {
    const AveragedPoint start = path.at(state_from_s);
    const AveragedPoint end = path.at(state_to_s);
    const double delta_v_mps =
        fires(kind) ? propulsion.delta_v_mps(start.mass_ratio, end.mass_ratio) : 0.0;
    plan.arcs.push_back(
        {kind, phase, from_s, to_s - from_s, delta_v_mps, arc_state(start), arc_state(end)});
  };
  // A windowed stretch from `from_s` to `to_s` in `slices` slices of equal revolutions. Per
  // slice a coast holding its starting state, then its window at its end, as long as the
  // slice's firing time and taking the state to the slice's end, with the slice's whole Δv
  // (the averaged state moves through the whole revolution). The window's eclipse, the slice's
  // share of the path's eclipse time, closes it: the averaged model knows how long the shadow
  // covers the window, not where in it.
  const auto add_windowed = [&](ArcKind kind, Phase phase, double from_s, double to_s,
                                int slices) {
    const double revolutions_from = path.at(from_s).revolutions;
    const double per_slice = (path.at(to_s).revolutions - revolutions_from) / slices;
    double slice_start = from_s;
    for (int k = 1; k <= slices; ++k) {
      const double slice_end =
          k == slices ? to_s
                      : time_at_revolutions(path, revolutions_from + k * per_slice, slice_start, to_s);
      const double length_s = slice_end - slice_start;
      const double window_s =
          std::clamp(solved.firing.at(slice_end) - solved.firing.at(slice_start), 0.0, length_s);
      const double eclipse_s = std::clamp(
          path.at(slice_end).eclipse_time_s - path.at(slice_start).eclipse_time_s, 0.0, window_s);
      const double burn_start = slice_end - window_s;
      const double lit_end = slice_end - eclipse_s;
      if (burn_start - slice_start >= kArcTimeToleranceS) {
        add_arc(ArcKind::kCoast, phase, slice_start, burn_start, slice_start, slice_start);
      }
      if (eclipse_s < kArcTimeToleranceS) {
        add_arc(kind, phase, burn_start, slice_end, slice_start, slice_end);
      } else {
        add_arc(kind, phase, burn_start, lit_end, slice_start, slice_end);
        add_arc(ArcKind::kEclipse, phase, lit_end, slice_end, slice_end, slice_end);
      }
      slice_start = slice_end;
    }
  };
  if (windows > 0) add_windowed(ArcKind::kPlaneChange, Phase::kPlaneChange, t1, t2, windows);
  if (recircularization_slices > 0) {
    add_windowed(ArcKind::kRecircularize, Phase::kRecircularization, t2, t3,
                 recircularization_slices);
  }
  plan.effective_delta_v = phase_totals(plan.arcs);
  plan.transfer_time_s = solved.path.time_s;
  plan.eclipse_time_s = solved.path.eclipse_time_s;
  plan.final_elements = solved.path.final_elements;
  plan.final_mass_ratio = solved.path.final_mass_ratio;
  plan.final_orbit = summarize(plan.final_elements);
  plan.work.revolutions = solved.path.revolutions;
  plan.impulsive_delta_v = impulsive_reference(request.initial_orbit, request.target_orbit);
  plan.bounds = transfer_bounds(request.initial_orbit, request.target_orbit,
                                plan.effective_delta_v.total_mps);
  return plan;
}

}  // namespace apsis

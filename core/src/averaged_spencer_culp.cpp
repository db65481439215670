// Spencer & Culp's strategy averaged over each revolution (apsis/averaged_spencer_culp.hpp): a
// small phase engine over the averaged Gauss equations (a steering law at the quadrature nodes,
// the arc it fires on, the event that ends the phase), the plane change's window solved by
// TOMS 748, and the plan's arcs placed by the revolution count.

#include "apsis/averaged_spencer_culp.hpp"

#include <boost/math/tools/toms748_solve.hpp>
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
#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/steering.hpp"
#include "format_number.hpp"
#include "spencer_culp.hpp"
#include "step_control.hpp"

namespace apsis {

namespace {

// a km, h, k, p, q, mass ratio η, Δv km/s, revolutions ∫ n dt / 2π, and Ω_w, the node the
// plane change's windows are centred on (rad).
using OdeState = std::array<double, 9>;
enum Slot : std::size_t { kA, kH, kK, kP, kQ, kEta, kDeltaV, kRevolutions, kNode };

Equinoctial elements_of(const OdeState& y) { return {y[kA], y[kH], y[kK], y[kP], y[kQ], 0.0}; }

constexpr double kTolerance = kAveragedSpencerCulpTolerance;
constexpr int kCancelPollSteps = 16;
// Work budget in averaged right-hand sides. A whole solve takes 1,082 to 1,893 of them (its
// window solved in 9 or 10 trial flights; AveragedTransfer::rhs_evaluations, LEO to GEO from
// 28.5° and 70° at 1e-5, 1e-4 and 1e-3 N/kg): this is over 150 times that.
constexpr long kMaxRhsEvaluations = 300'000;
// The window's solve: TOMS 748 on the half-width to this relative width, which puts the
// plane change's revolution count within ~1e-9 of its integer.
constexpr double kWindowRelTol = 1e-12;
// Every TOMS 748 here: the window, the phases' ends, the arcs' revolution boundaries.
constexpr std::uintmax_t kMaxRootIterations = 100;
// The narrowest trial window is the widest halved at most this often (2⁻⁶⁰ of 60°, far below
// any window that ends a plane change of 1e-10 rad in one revolution at 1e-5 N/kg).
constexpr int kMaxWindowHalvings = 60;
// A trial window that has not ended the plane change after this many times its revolution
// count is too narrow: its flight stops there.
constexpr double kTrialRevolutionFactor = 4.0;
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
};

struct Flight {
  double t_s = 0.0;
  OdeState y{};
};

class Model {
 public:
  Model(const TransferRequest& request, const CancelCheck& cancelled)
      : thrust_to_mass_kmps2_(request.thrust_to_mass_n_per_kg / 1000.0), cancelled_(cancelled) {
    options_.j2 = request.j2;
    options_.specific_impulse_s = request.specific_impulse_s;
  }

  void rates(const AveragedPhase& phase, const OdeState& y, OdeState& dy) {
    ++rhs_evaluations_;
    const Equinoctial el = elements_of(y);
    AveragingOptions options = options_;
    if (phase.window) options.firing_window = phase.window(y);
    const double accel = thrust_to_mass_kmps2_ / y[kEta];
    const AveragedRates r = averaged_rates(el, accel, phase.steering, options);
    for (std::size_t i = 0; i < 5; ++i) dy[i] = r.elements_per_s(static_cast<Eigen::Index>(i));
    dy[kEta] = r.mass_rate_per_s * y[kEta];
    dy[kDeltaV] = accel * r.lit_fraction;
    dy[kRevolutions] = mean_motion_rad_per_s(el.a_km) / kTwoPi;
    dy[kNode] = options_.j2 ? j2_secular_rates(el).raan_rad_per_s : 0.0;
  }

  // Flies `phase` from (t0, y0) to its end event, or to `max_revolutions` past the start.
  Expected<Flight> fly(const AveragedPhase& phase, const OdeState& y0, double t0_s,
                       double max_revolutions, Recording* recording) {
    ++flights_;
    auto rhs = [&](const OdeState& x, OdeState& dx, double) { rates(phase, x, dx); };
    if (!(phase.end(y0) > 0.0)) return Flight{t0_s, y0};
    auto record = [&](double t, const OdeState& x) {
      if (recording == nullptr) return;
      OdeState dx{};
      rhs(x, dx, t);
      recording->t_s.push_back(t);
      recording->states.push_back(trajectory_state(x));
      recording->rates.push_back(trajectory_state(dx));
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
      const double e = std::hypot(x[kH], x[kK]);
      if (!(x[kA] > 0.0 && e < 1.0 && x[kEta] > 0.0)) {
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
  [[nodiscard]] long rhs_evaluations() const { return rhs_evaluations_; }
  [[nodiscard]] int flights() const { return flights_; }

 private:
  // The AveragedTrajectory layout with unit scales: a in km, t in s, Δv in km/s; no costates.
  static AveragedTrajectory::State trajectory_state(const OdeState& y) {
    AveragedTrajectory::State s = AveragedTrajectory::State::Zero();
    for (std::size_t i = 0; i < 6; ++i) s(static_cast<Eigen::Index>(i)) = y[i];
    s(12) = y[kDeltaV];
    s(14) = y[kRevolutions];
    return s;
  }

  double thrust_to_mass_kmps2_;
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

struct WindowSolution {
  int count = 0;
  double half_width_rad = 0.0;
  int trials = 0;
};

// The half-width w for which `count` revolutions of windows end on the target inclination, with
// count the fewest the widest window allows (as the osculating strategy, solve_plane_change):
// the revolutions a window needs fall as it widens, so "revolutions(w) = count" has one root.
Expected<WindowSolution> solve_window(Model& model, const TransferRequest& request,
                                      const OdeState& y1, double t1_s, double normal_sign) {
  const Equinoctial el = elements_of(y1);
  const double target_rad = request.target_orbit.inclination_deg * kRadPerDeg;
  const double di_needed = std::abs(inclination_rad(el) - target_rad);
  const double accel = model.thrust_to_mass_kmps2() / y1[kEta];
  const double widest_rad = request.options.plane_change_max_half_window_deg * kRadPerDeg;
  const double di_widest = engine::window_inclination_change_rad(el, accel, widest_rad);
  const int first_count = std::max(1, static_cast<int>(std::ceil(di_needed / di_widest)));
  std::optional<Error> failure;
  int trials = 0;
  for (int count = first_count; count < first_count + 3; ++count) {
    const double cap = kTrialRevolutionFactor * count;
    // Revolutions to the end minus count: positive for too narrow a window.
    const auto excess = [&](double w) {
      ++trials;
      auto flight = model.fly(plane_change(w, normal_sign, target_rad), y1, t1_s, cap, nullptr);
      if (!flight) {
        failure = flight.error();
        return -1.0;  // ends the solve; the failure is returned below
      }
      return flight->y[kRevolutions] - y1[kRevolutions] - count;
    };
    const double at_widest = excess(widest_rad);
    if (failure) return *failure;
    if (at_widest > 0.0) continue;  // the widest window needs more revolutions than count
    // A window narrow enough to need more than count revolutions: halved from the widest
    // (a small plane change ends inside the first revolution of a window of a few degrees).
    double narrowest = widest_rad;
    double at_narrowest = at_widest;
    for (int halving = 0; halving < kMaxWindowHalvings && !(at_narrowest > 0.0); ++halving) {
      narrowest *= 0.5;
      at_narrowest = excess(narrowest);
      if (failure) return *failure;
    }
    if (!(at_narrowest > 0.0)) break;
    std::uintmax_t iterations = kMaxRootIterations;
    const auto [lo, hi] = boost::math::tools::toms748_solve(
        excess, narrowest, widest_rad, at_narrowest, at_widest,
        [](double a, double b) { return b - a <= kWindowRelTol * b; }, iterations);
    if (failure) return *failure;
    return WindowSolution{count, 0.5 * (lo + hi), trials};
  }
  return Error{ErrorCode::kNotConverged,
               "averaged plane change: windows of half-width " +
                   format_number(request.options.plane_change_max_half_window_deg) +
                   " deg do not remove the inclination in " + std::to_string(first_count + 2) +
                   " revolutions",
               {}};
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
  const Equinoctial final_el = elements_of(last.y);
  if (eccentricity(final_el) > request.final_eccentricity_tolerance) {
    return Error{ErrorCode::kNotConverged,
                 "the averaged paper's strategy ends its plane change at e = " +
                     format_number(eccentricity(final_el)) +
                     ", above final_eccentricity_tolerance; its recircularization is flown "
                     "osculating only (FIDELITY_OSCULATING, from " +
                     format_number(kMinPaperThrustToMassNPerKg) + " N/kg)",
                 {}};
  }

  AveragedTransfer& path = solved.path;
  path.delta_v_mps = 1000.0 * last.y[kDeltaV];
  path.time_s = last.t_s;
  path.revolutions = last.y[kRevolutions];
  path.final_mass_ratio = last.y[kEta];
  path.final_elements = final_el;
  path.final_raan_deg = std::atan2(final_el.p, final_el.q) * kDegPerRad;
  path.start_mean_longitude_rad =
      request.initial_argument_of_latitude_deg.value_or(0.0) * kRadPerDeg;
  path.rhs_evaluations = model.rhs_evaluations();
  path.trajectories = model.flights();
  path.trajectory = AveragedTrajectory({1.0, 1.0, 1.0}, std::move(recording.t_s),
                                       std::move(recording.states), std::move(recording.rates));
  return solved;
}

Expected<TransferPlan> averaged_spencer_culp_plan(const TransferRequest& request,
                                                  const AveragedSpencerCulp& solved) {
  const AveragedTrajectory& path = solved.path.trajectory;
  const engine::Propulsion propulsion{request.thrust_to_mass_n_per_kg / 1000.0,
                                      request.specific_impulse_s * kStandardGravityMps2 / 1000.0};
  const int windows = solved.plane_change.windows;
  const std::size_t arc_count = 1 + 2 * static_cast<std::size_t>(windows);
  if (arc_count > static_cast<std::size_t>(request.options.max_arcs)) {
    return Error{ErrorCode::kBudgetExceeded,
                 "the paper's averaged plan needs " + std::to_string(arc_count) +
                     " arcs (a coast and a window in each of its " + std::to_string(windows) +
                     " plane-change revolutions), over the planner's budget of " +
                     std::to_string(request.options.max_arcs) + " arcs",
                 {}};
  }
  TransferPlan plan;
  plan.strategy = request.strategy;
  plan.fidelity = Fidelity::kAveraged;
  plan.plane_change = solved.plane_change;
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
  const double t1 = solved.first_burn_end_s;
  add_arc(ArcKind::kRaiseApogee, Phase::kFirstBurn, 0.0, t1, 0.0, t1);
  if (windows > 0) {
    const double t2 = solved.path.time_s;
    const double revs1 = path.at(t1).revolutions;
    const double per_window = (path.at(t2).revolutions - revs1) / windows;
    const double window_fraction = solved.plane_change.half_window_deg * kRadPerDeg / kPi;
    double slice_start = t1;
    for (int k = 1; k <= windows; ++k) {
      const double slice_end =
          k == windows ? t2 : time_at_revolutions(path, revs1 + k * per_window, slice_start, t2);
      const double burn_start = slice_end - window_fraction * (slice_end - slice_start);
      // The coast holds the revolution's starting state; the window takes it to the next.
      add_arc(ArcKind::kCoast, Phase::kPlaneChange, slice_start, burn_start, slice_start,
              slice_start);
      add_arc(ArcKind::kPlaneChange, Phase::kPlaneChange, burn_start, slice_end, slice_start,
              slice_end);
      slice_start = slice_end;
    }
  }
  for (const Arc& arc : plan.arcs) {
    (arc.phase == Phase::kFirstBurn ? plan.effective_delta_v.first_burn_mps
                                    : plan.effective_delta_v.plane_change_mps) += arc.delta_v_mps;
  }
  plan.effective_delta_v.total_mps =
      plan.effective_delta_v.first_burn_mps + plan.effective_delta_v.plane_change_mps;
  plan.transfer_time_s = solved.path.time_s;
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

// Electric orbit raising through plan_transfer: the averaged fidelity from elliptical starts,
// thrust and mass in newtons and kilograms, shadow, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlopt.hpp>

#include "apsis/averaged_transfer.hpp"
#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/sun.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/transfer.hpp"

namespace apsis {
namespace {

constexpr double kGeoRadiusKm = 42164.0;
// The landing tolerances at GEO: 1e-3 in e, 0.01° in i, 0.05 % in a.
constexpr double kLandingEccentricity = 1e-3;
constexpr double kLandingInclinationDeg = 0.01;
constexpr double kLandingSemiMajorAxisRel = 5e-4;

// Ariane-type GTO: 250 × 35786 km altitude, argument of perigee 180°.
EllipticalStartOrbit gto(double inclination_deg) {
  return {kEarthEquatorialRadiusKm + 250.0, kEarthEquatorialRadiusKm + 35786.0, inclination_deg, 0.0, 180.0, 0.0};
}

TransferRequest electric(const EllipticalStartOrbit& start, double thrust_to_mass_n_per_kg) {
  TransferRequest r;
  r.strategy = Strategy::kMinimumTime;
  r.initial_elliptical_orbit = start;
  r.target_orbit = {kGeoRadiusKm, 0.0};
  r.thrust_to_mass_n_per_kg = thrust_to_mass_n_per_kg;
  r.specific_impulse_s = 1500.0;
  r.final_eccentricity_tolerance = kLandingEccentricity;
  return r;
}

TransferPlan plan_or_fail(const TransferRequest& request) {
  auto plan = plan_transfer(request);
  EXPECT_TRUE(plan.ok()) << (plan.ok() ? "" : plan.error().message);
  if (!plan.ok()) return {};
  std::printf("%s: dv %.2f m/s, %.3f d, eclipse %.3f d, revs %.1f, final a %.3f km e %.2e i %.2e deg\n",
              to_string(plan->fidelity), plan->effective_delta_v.total_mps, plan->transfer_time_s / 86400.0,
              plan->eclipse_time_s / 86400.0, plan->work.revolutions, plan->final_orbit.semi_major_axis_km,
              plan->final_orbit.eccentricity, plan->final_orbit.inclination_deg);
  return std::move(plan).value();
}

void expect_landed(const TransferPlan& plan, double target_radius_km) {
  EXPECT_LT(plan.final_orbit.eccentricity, kLandingEccentricity);
  EXPECT_LT(plan.final_orbit.inclination_deg, kLandingInclinationDeg);
  EXPECT_NEAR(plan.final_orbit.semi_major_axis_km, target_radius_km, kLandingSemiMajorAxisRel * target_radius_km);
}

TEST(AveragedTransfer, GtoToGeoIsPlannedAveragedByDefault) {
  const TransferPlan plan = plan_or_fail(electric(gto(6.0), 1e-4));
  EXPECT_EQ(plan.fidelity, Fidelity::kAveraged);
  EXPECT_EQ(plan.strategy, Strategy::kMinimumTime);
  // The figure for this transfer, from its own indirect averaged solver: 2202 m/s.
  EXPECT_NEAR(plan.effective_delta_v.total_mps, 2202.0, 0.01 * 2202.0);
  expect_landed(plan, kGeoRadiusKm);
  ASSERT_EQ(plan.arcs.size(), 1u);
  EXPECT_EQ(plan.arcs[0].kind, ArcKind::kSpiral);
  EXPECT_FALSE(plan.bounds.has_value());  // the bounds are those of circular orbits
  EXPECT_FALSE(plan.impulsive_delta_v.has_value());
}

TEST(AveragedTransfer, LeoAtElectricThrustMatchesTheCircularOptimum) {
  TransferRequest r;
  r.strategy = Strategy::kMinimumTime;
  r.thrust_to_mass_n_per_kg = 1e-4;
  const TransferPlan plan = plan_or_fail(r);
  EXPECT_EQ(plan.fidelity, Fidelity::kAveraged);
  ASSERT_TRUE(plan.bounds.has_value());
  // The averaged circular optimum (bounds.cpp, itself checked against a direct NLopt oracle).
  EXPECT_NEAR(plan.effective_delta_v.total_mps, plan.bounds->low_thrust_limit_mps, 1e-3 * plan.bounds->low_thrust_limit_mps);
}

// Mass in kilograms, thrust in newtons: a 2-tonne satellite with two 165 mN thrusters.
TEST(AveragedTransfer, ThrustInNewtonsGivesThePropellantInKilograms) {
  TransferRequest by_ratio = electric(gto(27.0), 0.33 / 2000.0);
  by_ratio.specific_impulse_s = 3500.0;
  TransferRequest by_mass = by_ratio;
  by_mass.thrust_to_mass_n_per_kg = 0.0;
  by_mass.thrust_n = 0.33;
  by_mass.initial_mass_kg = 2000.0;
  const TransferPlan a = plan_or_fail(by_ratio);
  const TransferPlan b = plan_or_fail(by_mass);
  // The same transfer; the second solve starts from the first one's unknowns (the warm-start
  // cache), so the two agree to the shooting's convergence (residual 1e-8), not bit for bit.
  EXPECT_NEAR(a.effective_delta_v.total_mps, b.effective_delta_v.total_mps, 1e-6 * a.effective_delta_v.total_mps);
  EXPECT_FALSE(a.propellant_mass_kg.has_value());
  ASSERT_TRUE(b.propellant_mass_kg && b.final_mass_kg);
  EXPECT_NEAR(*b.final_mass_kg, 2000.0 * b.final_mass_ratio, 1e-9);
  EXPECT_NEAR(*b.propellant_mass_kg + *b.final_mass_kg, 2000.0, 1e-9);
  // The rocket equation on the reported Δv.
  const double c_mps = 3500.0 * kStandardGravityMps2;
  EXPECT_NEAR(*b.propellant_mass_kg, 2000.0 * (1.0 - std::exp(-b.effective_delta_v.total_mps / c_mps)), 1e-6);
}

TEST(AveragedTransfer, ShadowLengthensTheTransferAndLandsOnTheSameOrbit) {
  TransferRequest lit = electric(gto(6.0), 1.5e-4);
  lit.epoch_days_since_j2000_tt = 6368.5;  // 2017-06-08
  TransferRequest shadowed = lit;
  shadowed.earth_shadow = true;
  const TransferPlan a = plan_or_fail(lit);
  const TransferPlan b = plan_or_fail(shadowed);
  EXPECT_EQ(a.eclipse_time_s, 0.0);
  EXPECT_GT(b.eclipse_time_s, 0.0);
  EXPECT_GT(b.transfer_time_s, a.transfer_time_s);
  // Engine off in the shadow: the thrusting time is what it was without the shadow, to the
  // change of the optimal path.
  EXPECT_NEAR(b.transfer_time_s - b.eclipse_time_s, a.transfer_time_s, 0.02 * a.transfer_time_s);
  expect_landed(b, kGeoRadiusKm);
}

// Issue 9: eclipse arcs are coasts of their own kind, and their total is the eclipse time.
// Two independent computations of the same shadow: the solver integrates each revolution's lit
// fraction (the shadow's boundaries in eccentric longitude, by quadrature), averaged_arcs places
// each revolution's eclipse in time by the mean longitude. Their totals differ by the
// discretisation of the second, one revolution's change of the eclipse length per eclipse
// season boundary: measured −0.19 % for this GTO (106 eclipses), asserted within
// kEclipseTotalAgreementRel.
constexpr double kEclipseTotalAgreementRel = 5e-3;

TEST(AveragedTransfer, EclipsesAreArcsOfTheirOwnKindAddingUpToTheEclipseTime) {
  TransferRequest request = electric(gto(6.0), 1.5e-4);
  request.epoch_days_since_j2000_tt = 6368.5;  // 2017-06-08
  request.earth_shadow = true;
  const TransferPlan plan = plan_or_fail(request);
  ASSERT_GT(plan.arcs.size(), 2u);
  double eclipses_s = 0.0;
  double delta_v_mps = 0.0;
  int eclipse_count = 0;
  double longest_s = 0.0;
  for (std::size_t i = 0; i < plan.arcs.size(); ++i) {
    const Arc& arc = plan.arcs[i];
    SCOPED_TRACE(i);
    ASSERT_TRUE(arc.kind == ArcKind::kSpiral || arc.kind == ArcKind::kEclipse);
    EXPECT_GT(arc.duration_s, 0.0);
    // Contiguous, alternating, spirals carrying all the Δv.
    if (i > 0) {
      EXPECT_NEAR(arc.start_time_s, plan.arcs[i - 1].start_time_s + plan.arcs[i - 1].duration_s, 1e-6);
      EXPECT_NE(arc.kind, plan.arcs[i - 1].kind);
    }
    if (arc.kind == ArcKind::kEclipse) {
      EXPECT_EQ(arc.delta_v_mps, 0.0);
      EXPECT_FALSE(fires(arc.kind));
      eclipses_s += arc.duration_s;
      longest_s = std::max(longest_s, arc.duration_s);
      ++eclipse_count;
    }
    delta_v_mps += arc.delta_v_mps;
  }
  const Arc& last = plan.arcs.back();
  EXPECT_NEAR(last.start_time_s + last.duration_s, plan.transfer_time_s, 1e-6);
  EXPECT_NEAR(delta_v_mps, plan.effective_delta_v.total_mps, 1e-6 * plan.effective_delta_v.total_mps);
  std::printf("%d eclipse arcs, longest %.1f min, total %.4f d against the integrated %.4f d "
              "(%+.3f %%)\n",
              eclipse_count, longest_s / 60.0, eclipses_s / 86400.0, plan.eclipse_time_s / 86400.0,
              100.0 * (eclipses_s / plan.eclipse_time_s - 1.0));
  EXPECT_NEAR(eclipses_s, plan.eclipse_time_s, kEclipseTotalAgreementRel * plan.eclipse_time_s);
  // A GEO eclipse lasts at most ~72 min (the Earth's shadow across the orbit at equinox); the
  // transfer orbits' are shorter or, near apogee of a GTO, not much longer.
  EXPECT_LT(longest_s, 3.0 * 3600.0);
}

// Each eclipse arc's middle is in the Earth's shadow and each spiral arc's middle in sunlight,
// by Cartesian geometry (the position from the mean elements and the mean longitude at that
// time, the cylinder r·ŝ < 0, |r − (r·ŝ)ŝ| < R), not by the shadow's roots in eccentric
// longitude that placed them.
TEST(AveragedTransfer, EclipseArcsAreInTheShadowBySeparateGeometry) {
  TransferRequest request = electric(gto(6.0), 1.5e-4);
  request.epoch_days_since_j2000_tt = 6368.5;
  request.earth_shadow = true;
  const auto solution = solve_averaged(request, {});
  ASSERT_TRUE(solution.ok()) << solution.error().message;
  const std::vector<Arc> arcs = averaged_arcs(request, *solution);
  const double lambda0 = engine::elements_of(start_state_of(request)).lambda_rad;
  const double revolutions0 = solution->trajectory.at(0.0).revolutions;
  for (std::size_t i = 0; i < arcs.size(); ++i) {
    SCOPED_TRACE(i);
    const double t = arcs[i].start_time_s + 0.5 * arcs[i].duration_s;
    const AveragedPoint pt = solution->trajectory.at(t);
    Equinoctial el = pt.elements;
    el.lambda_rad = lambda0 + 2.0 * kPi * (pt.revolutions - revolutions0);
    const Vector3 r = to_cartesian(el).r_km;
    const Vector3 sun = sun_direction_eme2000(*request.epoch_days_since_j2000_tt + t / 86400.0);
    const double along = r.dot(sun);
    const bool in_shadow = along < 0.0 && (r - along * sun).norm() < kEarthEquatorialRadiusKm;
    EXPECT_EQ(in_shadow, arcs[i].kind == ArcKind::kEclipse)
        << "duration " << arcs[i].duration_s << " s, r.s " << along << " km, off axis "
        << (r - along * sun).norm() << " km";
  }
}

// The history's samples inside an eclipse arc are not thrusting, and name that arc.
TEST(AveragedTransfer, HistorySamplesInAnEclipseAreNotThrusting) {
  TransferRequest request = electric(gto(6.0), 1.5e-4);
  request.epoch_days_since_j2000_tt = 6368.5;
  request.earth_shadow = true;
  request.history_step_s = 600.0;
  const TransferPlan plan = plan_or_fail(request);
  int dark = 0;
  for (const HistorySample& s : plan.history) {
    ASSERT_GE(s.arc_index, 0);
    ASSERT_LT(s.arc_index, static_cast<int>(plan.arcs.size()));
    const Arc& arc = plan.arcs[static_cast<std::size_t>(s.arc_index)];
    EXPECT_GE(s.t_s, arc.start_time_s - 1e-6);
    EXPECT_LE(s.t_s, arc.start_time_s + arc.duration_s + 1e-6);
    EXPECT_EQ(s.thrusting, fires(arc.kind));
    if (!s.thrusting) ++dark;
  }
  EXPECT_GT(dark, 0);
}

// The averaged model against the full osculating propagation of the same steering (u* = Bᵀλ/|Bᵀλ|
// with the averaged costates at the same time, the osculating elements in B), flown until the
// semi-major axis reaches the target's: Δv and transfer time agree within 0.5 % (the issue's
// figure). The flight is open loop: it reaches the target's a with some e and i left (from GTO
// e ≈ 0.006, whose removal costs 0.5 % of the transfer), which the averaged plan has removed.
// So the flight's Δv is compared completed by the least Δv that removes what it left
// (residual_delta_v_mps), and its time by that Δv at its final thrust acceleration.
constexpr double kFidelityAgreementRel = 5e-3;

// The least low-thrust Δv that removes a small eccentricity vector (k, h) and pole (q, p) from a
// near-circular orbit of speed V at constant a, over many revolutions; a derivation of its own,
// independent of the planner. Near e = i = 0 the Gauss equations in the true longitude L are
//   dk/dt = (a_r sin L + 2 a_t cos L)/V,  dh/dt = (2 a_t sin L − a_r cos L)/V,
//   dq/dt = a_n cos L/(2V),               dp/dt = a_n sin L/(2V),
// with coefficients that do not depend on the elements. The set of revolution-averaged rates
// per unit thrust acceleration, ⟨B u⟩ over unit u(L), is convex and symmetric with support
// function σ(λ) = ⟨|Bᵀλ|⟩, and the least Δv that moves the elements by d is its gauge,
// max over λ of λ·d / σ(λ) (the problem is linear and time-invariant: a constant λ). In e
// alone that is V e/⟨√(1 + 3 cos² L)⟩ = 0.6485 V e; in i alone (π/2) V Δi (Edelbaum's); both
// are checked below. The maximum over λ by NLopt's Nelder–Mead; the average by the trapezoid
// rule on kResidualQuadratureNodes, exponentially convergent for this periodic integrand where
// |Bᵀλ| has no zero, and to π²/(3N²) where it does (kinks of |cos L| at the zeros, for a
// normal-only λ: i alone).
constexpr int kResidualQuadratureNodes = 720;

double residual_delta_v_mps(const Equinoctial& el, double speed_mps) {
  constexpr int kNodes = kResidualQuadratureNodes;
  const Eigen::Vector4d d(el.k, el.h, el.q, el.p);
  if (!(d.norm() > 0.0)) return 0.0;
  auto support = [](const Eigen::Vector4d& l) {
    double sum = 0.0;
    for (int j = 0; j < kNodes; ++j) {
      const double L = 2.0 * kPi * j / kNodes;
      const double c = std::cos(L);
      const double sn = std::sin(L);
      const double radial = l(0) * sn - l(1) * c;
      const double along = 2.0 * (l(0) * c + l(1) * sn);
      const double normal = 0.5 * (l(2) * c + l(3) * sn);
      sum += std::sqrt(radial * radial + along * along + normal * normal);
    }
    return sum / kNodes;
  };
  auto ratio = [&](const std::vector<double>& x, std::vector<double>&, void*) {
    const Eigen::Vector4d l(x[0], x[1], x[2], x[3]);
    const double s = support(l);
    return s > 0.0 ? std::abs(l.dot(d)) / s : 0.0;
  };
  struct Objective {
    decltype(ratio)* f;
  } objective{&ratio};
  double best = 0.0;
  const Eigen::Vector4d unit = d.normalized();
  for (const Eigen::Vector4d& start : {Eigen::Vector4d(unit), Eigen::Vector4d(unit(0), unit(1), 0.0, 0.0),
                                       Eigen::Vector4d(0.0, 0.0, unit(2), unit(3))}) {
    if (!(start.norm() > 0.0)) continue;
    nlopt::opt opt(nlopt::LN_NELDERMEAD, 4);
    opt.set_max_objective(
        [](const std::vector<double>& x, std::vector<double>& g, void* data) {
          return (*static_cast<Objective*>(data)->f)(x, g, nullptr);
        },
        &objective);
    opt.set_xtol_rel(1e-10);
    opt.set_maxeval(4000);
    opt.set_initial_step(0.1);
    std::vector<double> x{start(0), start(1), start(2), start(3)};
    double value = 0.0;
    try {
      opt.optimize(x, value);
    } catch (const nlopt::roundoff_limited&) {
      // the best point so far stands
    }
    best = std::max(best, value);
  }
  return speed_mps * best;
}

// The oracle's limits: e alone, i alone (a 0.01 rad pole, p = tan(i/2)), to the maximization's
// precision, and in i alone the trapezoid's error at the kinks, π²/(3N²) (6.3e-6).
TEST(ResidualDeltaV, ReducesToTheClosedFormsForEccentricityAndInclinationAlone) {
  constexpr double kSpeedMps = 3074.7;
  constexpr double kOracleRel = 1e-6;
  constexpr double kKinkQuadratureRel =
      kPi * kPi / (3.0 * kResidualQuadratureNodes * kResidualQuadratureNodes);
  // ⟨√(1 + 3 cos² L)⟩ = (2/π) · 2 E(3/4), E the complete elliptic integral of the second kind.
  const double mean_norm = 4.0 / kPi * std::comp_ellint_2(std::sqrt(0.75));
  const Equinoctial e_only{kGeoRadiusKm, 0.006 * std::sin(1.0), 0.006 * std::cos(1.0), 0.0, 0.0, 0.0};
  EXPECT_NEAR(residual_delta_v_mps(e_only, kSpeedMps), kSpeedMps * 0.006 / mean_norm,
              kOracleRel * kSpeedMps * 0.006);
  const double i_rad = 0.01;
  const Equinoctial i_only{kGeoRadiusKm, 0.0, 0.0, std::tan(i_rad / 2.0) * std::sin(2.0),
                           std::tan(i_rad / 2.0) * std::cos(2.0), 0.0};
  const double edelbaum_mps = 0.5 * kPi * kSpeedMps * 2.0 * std::tan(i_rad / 2.0);
  EXPECT_NEAR(residual_delta_v_mps(i_only, kSpeedMps), edelbaum_mps,
              (kOracleRel + kKinkQuadratureRel) * edelbaum_mps);
  // Together they cost less than apart and more than either.
  const Equinoctial both{kGeoRadiusKm, e_only.h, e_only.k, i_only.p, i_only.q, 0.0};
  const double together = residual_delta_v_mps(both, kSpeedMps);
  EXPECT_LT(together, residual_delta_v_mps(e_only, kSpeedMps) + residual_delta_v_mps(i_only, kSpeedMps));
  EXPECT_GT(together, std::max(residual_delta_v_mps(e_only, kSpeedMps), residual_delta_v_mps(i_only, kSpeedMps)));
}

// The osculating flight of an averaged plan's steering, with the request's J2 (full) and shadow
// (engine::fire_outside_shadow, in the schedule).
Expected<engine::PhaseRun> osculating_flight(const TransferRequest& request, const AveragedTransfer& averaged) {
  const engine::Schedule schedule = averaged_steering_schedule(request, averaged);
  const engine::Propulsion propulsion{request.thrust_to_mass_n_per_kg / 1000.0,
                                      request.specific_impulse_s * kStandardGravityMps2 / 1000.0};
  engine::IntegratorSettings settings;
  settings.abs_tol = 1e-10;
  settings.rel_tol = 1e-10;
  settings.forces.j2 = request.j2 ? kJ2Earth : 0.0;
  return engine::fly(schedule, propulsion, settings, {}, nullptr);
}

void expect_fidelities_agree(const TransferRequest& request, double agreement_rel) {
  auto averaged = solve_averaged(request, {});
  ASSERT_TRUE(averaged.ok()) << averaged.error().message;
  const engine::Propulsion propulsion{request.thrust_to_mass_n_per_kg / 1000.0,
                                      request.specific_impulse_s * kStandardGravityMps2 / 1000.0};
  auto flown = osculating_flight(request, *averaged);
  ASSERT_TRUE(flown.ok()) << flown.error().message;
  const double flown_dv_mps = propulsion.delta_v_mps(1.0, flown->x[6]);
  const Equinoctial end_elements = engine::elements_of(flown->x);
  const OrbitSummary end = summarize(end_elements);
  // Completed: what the flight left, at the target's circular speed and its final acceleration.
  const double residual_mps =
      residual_delta_v_mps(end_elements, 1000.0 * std::sqrt(kMuEarthKm3PerS2 / request.target_orbit.radius_km));
  const double final_accel_mps2 = request.thrust_to_mass_n_per_kg / flown->x[6];
  const double dv_mps = flown_dv_mps + residual_mps;
  const double time_s = flown->t_s + residual_mps / final_accel_mps2;
  std::printf("T/m0 %.0e: averaged %.2f m/s %.4f d; osculating %.2f m/s %.4f d, final e %.2e i %.4f deg a %.1f km, "
              "%zu arcs; completed by %.2f m/s: %.2f m/s %.4f d (%+.3f %%, %+.3f %%)\n",
              request.thrust_to_mass_n_per_kg, averaged->delta_v_mps, averaged->time_s / 86400.0, flown_dv_mps,
              flown->t_s / 86400.0, end.eccentricity, end.inclination_deg, end.semi_major_axis_km,
              flown->arcs.size(), residual_mps, dv_mps, time_s / 86400.0,
              (dv_mps / averaged->delta_v_mps - 1.0) * 100.0, (time_s / averaged->time_s - 1.0) * 100.0);
  EXPECT_NEAR(dv_mps, averaged->delta_v_mps, agreement_rel * averaged->delta_v_mps);
  EXPECT_NEAR(time_s, averaged->time_s, agreement_rel * averaged->time_s);
}

TEST(AveragedTransfer, OsculatingFlightOfTheSameSteeringAgreesFromLeo) {
  TransferRequest r;
  r.strategy = Strategy::kMinimumTime;
  r.target_orbit = {kGeoRadiusKm, 0.0};
  r.specific_impulse_s = 1500.0;
  for (const double level : {1e-3, 1e-4}) {
    r.thrust_to_mass_n_per_kg = level;
    expect_fidelities_agree(r, kFidelityAgreementRel);
  }
}

// From a GTO (e = 0.73) the open-loop flight reaches the target's semi-major axis sooner and
// with more left to do than from LEO (measured at 1e-4 N/kg: 0.55 % sooner and cheaper, e 0.0058
// left, whose removal costs 11.65 m/s; completed, −0.02 %; at 1e-3 N/kg, 33 revolutions: 5.9 %
// sooner with e 0.062 left, completed −0.2 %, the residual's linearization good to O(e²) of its
// 124 m/s). At 1e-4 N/kg the open-loop pace is within kOpenLoopPaceRel of the plan's.
constexpr double kOpenLoopPaceRel = 1e-2;

TEST(AveragedTransfer, OsculatingFlightOfTheSameSteeringFromGto) {
  for (const double level : {1e-3, 1e-4}) expect_fidelities_agree(electric(gto(6.0), level), kFidelityAgreementRel);
}

// The same with the Earth's shadow and J2 in both models, from the GTO's perigee (250 km),
// where J2's short-period terms are largest: secular J2 and each revolution's lit fraction in
// the averaged model, which starts from the mean orbit of the request's osculating one
// (averaged_start_orbit_of); the full J2 acceleration and the engine stopped at each shadow
// entry in the osculating flight. They agree as without J2 and shadow, within
// kFidelityAgreementRel once completed. Taking the request's elements as mean ones instead
// measured +5.2 % in Δv with J2 alone: the two models then started on orbits 0.4 % apart in a.
// Beside Δv and time:
// - the eclipse time to kEclipseFidelityAgreementRel: the open-loop flight's pace differs by up
//   to kOpenLoopPaceRel, and the eclipse seasons fall where the orbit is at each date;
// - the node at mid-transfer (the target is equatorial, where the node is not defined), to the
//   same fraction of the regression accumulated by then, doubled: the pace, plus the O(J2)
//   difference of the secular rate of mean and osculating elements (J2Osculating tests).
constexpr double kEclipseFidelityAgreementRel = 2.0 * kOpenLoopPaceRel;
constexpr double kNodeFidelityAgreementRel = 2.0 * kOpenLoopPaceRel;

// The mean start orbit against Brouwer's first-order short-period term of a (Brouwer 1959,
// a' − a'' = a'' γ2 {(3 cos² i − 1)[(a/r)³ − (1 − e²)^(−3/2)] + 3 sin² i (a/r)³ cos 2(ω + ν)},
// γ2 = (J2/2)(R/a)², the right side in mean elements): at the GTO's perigee about 82 km, 0.34 %
// of a. What is left is second order: the first-order terms' own relative size at the perigee
// (δa/a ≈ δr/r ≈ 0.34 %) times the powers they enter with ((a/r)³: 3 each, and
// (1 − e²)^(−3/2)), ≲ 3 %: kBrouwerSecondOrderRel. Measured 2.1 % (84.16 against 82.45 km).
constexpr double kBrouwerSecondOrderRel = 3e-2;

TEST(AveragedTransfer, MeanStartOrbitUnderJ2IsBrouwersShortPeriodTerm) {
  TransferRequest r = electric(gto(6.0), 1e-4);
  const EllipticalStartOrbit osculating = averaged_start_orbit_of(r).value();
  EXPECT_EQ(osculating.perigee_radius_km, r.initial_elliptical_orbit->perigee_radius_km);  // two-body: as given
  r.j2 = true;
  const EllipticalStartOrbit mean = averaged_start_orbit_of(r).value();
  const double a_osc = 0.5 * (osculating.perigee_radius_km + osculating.apogee_radius_km);
  const double a = 0.5 * (mean.perigee_radius_km + mean.apogee_radius_km);
  const double e = (mean.apogee_radius_km - mean.perigee_radius_km) / (mean.apogee_radius_km + mean.perigee_radius_km);
  const double i = mean.inclination_deg * kRadPerDeg;
  const double nu = mean.true_anomaly_deg * kRadPerDeg;
  const double u = mean.argument_of_perigee_deg * kRadPerDeg + nu;
  const double radius_km = a * (1.0 - e * e) / (1.0 + e * std::cos(nu));
  const double a_over_r3 = std::pow(a / radius_km, 3);
  const double gamma2 = 0.5 * kJ2Earth * std::pow(kEarthEquatorialRadiusKm / a, 2);
  const double brouwer_km = a * gamma2 *
                            ((3.0 * std::cos(i) * std::cos(i) - 1.0) * (a_over_r3 - std::pow(1.0 - e * e, -1.5)) +
                             3.0 * std::sin(i) * std::sin(i) * a_over_r3 * std::cos(2.0 * u));
  std::printf("a osculating − mean: %.3f km; Brouwer's first-order term %.3f km\n", a_osc - a, brouwer_km);
  EXPECT_NEAR(a_osc - a, brouwer_km, kBrouwerSecondOrderRel * brouwer_km);
}

TEST(AveragedTransfer, OsculatingFlightWithJ2FromGtoPerigeeStartsOnTheSameOrbit) {
  TransferRequest r = electric(gto(6.0), 1e-4);
  r.j2 = true;
  expect_fidelities_agree(r, kFidelityAgreementRel);
}

TEST(AveragedTransfer, OsculatingFlightWithShadowAndJ2AgreesFromGto) {
  TransferRequest r = electric(gto(6.0), 1.5e-4);
  r.epoch_days_since_j2000_tt = 6368.5;  // 2017-06-08
  r.earth_shadow = true;
  r.j2 = true;
  expect_fidelities_agree(r, kFidelityAgreementRel);
  auto averaged = solve_averaged(r, {});
  ASSERT_TRUE(averaged.ok()) << averaged.error().message;
  const engine::Schedule schedule = averaged_steering_schedule(r, *averaged);
  engine::IntegratorSettings settings;
  settings.forces.j2 = kJ2Earth;
  const double mid_s = 0.5 * averaged->time_s;
  std::vector<HistorySample> samples;
  engine::HistoryRecorder recorder(mid_s, samples);
  auto flown = engine::fly(schedule,
                           {r.thrust_to_mass_n_per_kg / 1000.0, r.specific_impulse_s * kStandardGravityMps2 / 1000.0},
                           settings, {}, &recorder);
  ASSERT_TRUE(flown.ok()) << flown.error().message;
  ASSERT_GE(samples.size(), 2u);
  double eclipse_s = 0.0;
  int eclipses = 0;
  for (const Arc& arc : flown->arcs) {
    if (arc.kind != ArcKind::kEclipse) continue;
    eclipse_s += arc.duration_s;
    ++eclipses;
  }
  auto node_deg = [](const Equinoctial& el) { return std::atan2(el.p, el.q) * kDegPerRad; };
  const double start_node_deg = node_deg(engine::elements_of(schedule.start));
  const double averaged_drift_deg =
      std::remainder(node_deg(averaged->trajectory.at(mid_s).elements) - start_node_deg, 360.0);
  const double osculating_drift_deg = std::remainder(node_deg(samples[1].elements) - start_node_deg, 360.0);
  std::printf("eclipses: osculating %d, %.4f d; averaged %.4f d (%+.3f %%); node drift by mid-transfer: "
              "osculating %.3f deg, averaged %.3f deg\n",
              eclipses, eclipse_s / 86400.0, averaged->eclipse_time_s / 86400.0,
              (eclipse_s / averaged->eclipse_time_s - 1.0) * 100.0, osculating_drift_deg, averaged_drift_deg);
  EXPECT_GT(eclipses, 0);
  EXPECT_NEAR(eclipse_s, averaged->eclipse_time_s, kEclipseFidelityAgreementRel * averaged->eclipse_time_s);
  EXPECT_NEAR(osculating_drift_deg, averaged_drift_deg, kNodeFidelityAgreementRel * std::abs(averaged_drift_deg));
}

// FIDELITY_OSCULATING from an elliptical start: the osculating flight guided by re-planning
// (replanned_averaged_flight) lands where the open-loop one does not (e 0.0058 from the GTO at
// 1e-4 N/kg): e within the 1e-3, i within 0.01°. Its a is osculating, cut off at the
// optimum's time, so it is off the target's by at most the short-period oscillation of a under
// the circularizing thrust, whose along-track part is modulated once per revolution at up to
// the full acceleration f: da/dt = (2/n) f cos(nt) oscillates by 2f/n² (44 km at GEO at
// 1.16e-4 N/kg). Each re-plan solves the averaged optimum again from the flight's mean state:
// the time the flight takes is the first solution's to kReplannedTimeRel, the averaged model's
// error accumulated along the way.
constexpr double kReplannedTimeRel = 1e-3;

void expect_replanned_flight_lands(TransferRequest request) {
  auto averaged = solve_averaged(request, {});
  ASSERT_TRUE(averaged.ok()) << averaged.error().message;
  request.fidelity = Fidelity::kOsculating;
  const TransferPlan plan = plan_or_fail(request);
  EXPECT_EQ(plan.fidelity, Fidelity::kOsculating);
  const double f_final_kmps2 = request.thrust_to_mass_n_per_kg * 1e-3 / plan.final_mass_ratio;
  const double n_target = mean_motion_rad_per_s(request.target_orbit.radius_km);
  const double oscillation_km = 2.0 * f_final_kmps2 / (n_target * n_target);
  std::printf("osculating, re-planned: %.2f m/s %.4f d, e %.2e i %.5f deg a %.1f km (±%.1f); averaged %.2f m/s %.4f d\n",
              plan.effective_delta_v.total_mps, plan.transfer_time_s / 86400.0, plan.final_orbit.eccentricity,
              plan.final_orbit.inclination_deg, plan.final_orbit.semi_major_axis_km, oscillation_km,
              averaged->delta_v_mps, averaged->time_s / 86400.0);
  EXPECT_LT(plan.final_orbit.eccentricity, kLandingEccentricity);
  EXPECT_LT(plan.final_orbit.inclination_deg, kLandingInclinationDeg);
  EXPECT_NEAR(plan.final_orbit.semi_major_axis_km, request.target_orbit.radius_km, oscillation_km);
  EXPECT_NEAR(plan.transfer_time_s, averaged->time_s, kReplannedTimeRel * averaged->time_s);
}

TEST(AveragedTransfer, ReplannedOsculatingFlightLandsFromGto) {
  expect_replanned_flight_lands(electric(gto(6.0), 1e-4));
  expect_replanned_flight_lands(electric(gto(27.0), 1e-4));
}

TEST(AveragedTransfer, ReplannedOsculatingFlightWithShadowAndJ2LandsFromGto) {
  TransferRequest r = electric(gto(6.0), 1.5e-4);
  r.epoch_days_since_j2000_tt = 6368.5;  // 2017-06-08
  r.earth_shadow = true;
  r.j2 = true;
  expect_replanned_flight_lands(r);
}

// Minimum propellant from an elliptical start, many revolutions to an equatorial target: the
// averaged spiral, the minimum-time plan itself (as from a circular start, resolved_fidelity),
// reported as minimum propellant.
TEST(AveragedTransfer, MinimumPropellantFromGtoIsTheSpiral) {
  TransferRequest r = electric(gto(27.0), 1e-4);
  auto fastest = plan_transfer(r);
  ASSERT_TRUE(fastest.ok()) << fastest.error().message;
  r.strategy = Strategy::kMinimumPropellant;
  auto cheapest = plan_transfer(r);
  ASSERT_TRUE(cheapest.ok()) << cheapest.error().message;
  EXPECT_EQ(cheapest->strategy, Strategy::kMinimumPropellant);
  EXPECT_EQ(cheapest->fidelity, Fidelity::kAveraged);
  // The second solve may start from the first's unknowns (a recent solve of the same start):
  // two roots each within the shooting's goal, 1e-8 of the final state.
  constexpr double kSameRootRel = 1e-7;
  EXPECT_NEAR(cheapest->effective_delta_v.total_mps, fastest->effective_delta_v.total_mps,
              kSameRootRel * fastest->effective_delta_v.total_mps);
  EXPECT_NEAR(cheapest->transfer_time_s, fastest->transfer_time_s,
              kSameRootRel * fastest->transfer_time_s);
}

TEST(AveragedTransfer, BadInputNamesTheField) {
  auto field_of = [](const TransferRequest& r) -> std::string {
    const auto violations = validate(r);
    return violations.empty() ? "" : violations.front().field;
  };
  TransferRequest r = electric(gto(6.0), 1e-4);
  r.initial_elliptical_orbit->apogee_radius_km = 6500.0;  // below the perigee
  EXPECT_EQ(field_of(r), "initial_elliptical_orbit.apogee_radius_km");
  r = electric(gto(6.0), 1e-4);
  r.initial_elliptical_orbit->perigee_radius_km = kEarthEquatorialRadiusKm + 50.0;
  EXPECT_EQ(field_of(r), "initial_elliptical_orbit.perigee_radius_km");
  r = electric(gto(6.0), 0.0);
  r.thrust_n = 0.3;
  EXPECT_EQ(field_of(r), "thrust_n");  // without a mass
  r = electric(gto(6.0), 1e-4);
  r.thrust_n = 0.3;
  r.initial_mass_kg = 2000.0;
  EXPECT_EQ(field_of(r), "thrust_n");  // both forms of the thrust
  r = electric(gto(6.0), 1e-4);
  r.earth_shadow = true;
  EXPECT_EQ(field_of(r), "epoch");
  r = electric(gto(6.0), 1e-4);
  r.strategy = Strategy::kSpencerCulp;
  EXPECT_EQ(field_of(r), "initial_elliptical_orbit");
  r.strategy = Strategy::kMinimumPropellant;  // the averaged spiral
  EXPECT_EQ(field_of(r), "");
  r.thrust_to_mass_n_per_kg = 5e-3;  // not many-revolution: no spiral
  EXPECT_EQ(field_of(r), "initial_elliptical_orbit");
  r.thrust_to_mass_n_per_kg = 1e-4;
  r.fidelity = Fidelity::kOsculating;
  EXPECT_EQ(field_of(r), "initial_elliptical_orbit");
  TransferRequest low;
  low.thrust_to_mass_n_per_kg = 5e-5;  // the paper's strategy at 5e-5 N/kg: averaged
  EXPECT_EQ(field_of(low), "");
  low.earth_shadow = true;  // averaged, with its shadow
  low.epoch_days_since_j2000_tt = 6368.5;
  EXPECT_EQ(field_of(low), "");
  low.thrust_to_mass_n_per_kg = 5e-4;
  EXPECT_EQ(field_of(low), "");  // averaged, for the shadow
  low.fidelity = Fidelity::kOsculating;
  EXPECT_EQ(field_of(low), "earth_shadow");
  low.earth_shadow = false;
  low.thrust_to_mass_n_per_kg = 5e-5;
  EXPECT_EQ(field_of(low), "thrust_to_mass_n_per_kg");
  low.fidelity = Fidelity::kAveraged;
  low.thrust_to_mass_n_per_kg = 2e-3;  // beyond the averaged paper's range
  EXPECT_EQ(field_of(low), "thrust_to_mass_n_per_kg");
  low.fidelity = Fidelity::kAutomatic;
  low.thrust_to_mass_n_per_kg = 1e-4;
  EXPECT_EQ(field_of(low), "");
  low.thrust_to_mass_n_per_kg = 5e-6;
  low.strategy = Strategy::kMinimumTime;
  EXPECT_EQ(field_of(low), "thrust_to_mass_n_per_kg");
  // The osculating fidelity: J2 with any strategy, the shadow with minimum time only.
  TransferRequest paper;
  paper.thrust_to_mass_n_per_kg = 1.0;
  paper.j2 = true;
  EXPECT_EQ(field_of(paper), "");
  paper.earth_shadow = true;
  paper.epoch_days_since_j2000_tt = 6368.5;
  EXPECT_EQ(field_of(paper), "earth_shadow");
  paper.strategy = Strategy::kMinimumTime;
  paper.fidelity = Fidelity::kOsculating;
  paper.thrust_to_mass_n_per_kg = 1e-2;  // the circular spiral
  EXPECT_EQ(field_of(paper), "earth_shadow");
  paper.thrust_to_mass_n_per_kg = 1e-4;  // the averaged optimum's steering
  EXPECT_EQ(field_of(paper), "");
  TransferRequest from_gto = electric(gto(6.0), 1e-3);
  from_gto.fidelity = Fidelity::kOsculating;
  from_gto.earth_shadow = true;
  from_gto.epoch_days_since_j2000_tt = 6368.5;
  EXPECT_EQ(field_of(from_gto), "");
}

// The paper's strategy flown with J2 (osculating, 6 h at 1 N/kg) still lands (plan_transfer
// checks the orbit reached against the target), and by the end of its first burn (the apogee
// raised from 7000 km, still at 28.5°) the node has regressed from its start at 0 by about
// the closed-form rate, −1.5 n J2 (R/a)² cos i: less than the rate at the initial orbit would
// give over that time (a grows), and more than a tenth of it. (The final node of an equatorial
// target is not defined.)
TEST(OsculatingJ2, ThePaperStrategyLandsAndItsNodeRegresses) {
  TransferRequest r;
  r.thrust_to_mass_n_per_kg = 1.0;
  r.j2 = true;
  const TransferPlan plan = plan_or_fail(r);
  ASSERT_FALSE(plan.arcs.empty());
  const Arc& first = plan.arcs.front();
  const double t_s = first.start_time_s + first.duration_s;
  const double a = r.initial_orbit.radius_km;
  const double initial_rate_drift_deg = -1.5 * mean_motion_rad_per_s(a) * kJ2Earth *
                                        std::pow(kEarthEquatorialRadiusKm / a, 2) *
                                        std::cos(r.initial_orbit.inclination_deg * kRadPerDeg) * t_s * kDegPerRad;
  const double node_deg = std::atan2(first.end.elements.p, first.end.elements.q) * kDegPerRad;
  std::printf("node after the first burn (%.0f s): %.5f deg; at the initial orbit's rate %.5f deg\n", t_s, node_deg,
              initial_rate_drift_deg);
  EXPECT_LT(node_deg, 0.1 * initial_rate_drift_deg);
  EXPECT_GT(node_deg, initial_rate_drift_deg);
}


// The paper's strategy with J2 flies osculating at 0.01 N/kg (9 days) and above; from 1e-3 N/kg
// (81 days) down, J2 turns the apsides off the line of nodes, where its plane-change windows
// are placed, and the osculating plan is refused with the reason rather than flown off its
// target. There the planner's choice is the averaged strategy, whose windows follow the node.
TEST(OsculatingJ2, ThePaperStrategyWithJ2PlansDownTo1e2NPerKg) {
  TransferRequest r;
  r.j2 = true;
  for (const double level : {0.1, 0.01}) {
    r.thrust_to_mass_n_per_kg = level;
    const TransferPlan plan = plan_or_fail(r);
    EXPECT_EQ(plan.fidelity, Fidelity::kOsculating);
    EXPECT_GT(plan.transfer_time_s, 0.0) << level;
  }
  r.thrust_to_mass_n_per_kg = 1e-3;
  r.fidelity = Fidelity::kOsculating;
  const auto refused = plan_transfer(r);
  ASSERT_FALSE(refused.ok());
  std::printf("1e-3 N/kg with J2: %s\n", refused.error().message.c_str());
  EXPECT_NE(refused.error().message.find("line of nodes"), std::string::npos);
  r.fidelity = Fidelity::kAutomatic;
  const TransferPlan averaged = plan_or_fail(r);
  EXPECT_EQ(averaged.fidelity, Fidelity::kAveraged);
  EXPECT_LT(averaged.final_orbit.inclination_deg, kTargetInclinationToleranceDeg);
}

}  // namespace
}  // namespace apsis

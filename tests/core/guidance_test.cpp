#include "apsis/guidance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "apsis/constants.hpp"

namespace apsis {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
// 1 N/kg in km/s².
constexpr double kAccelKmps2 = 1e-3;
// A rate reproduced through eq. 13/17 carries the rounding of M·u and of the solve: a few tens
// of ε relative to the largest rate the angle can give.
constexpr double kRateRelTol = 64.0 * kEps;

Equinoctial random_state(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> a(7000.0, 42000.0);
  std::uniform_real_distribution<double> e(1e-3, 0.7);
  std::uniform_real_distribution<double> inc(1.0 * kRadPerDeg, 40.0 * kRadPerDeg);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  const double ecc = e(rng);
  const double lp = ang(rng);
  const double node = ang(rng);
  const double t = std::tan(inc(rng) / 2.0);
  return {a(rng),  ecc * std::sin(lp), ecc * std::cos(lp), t * std::sin(node), t * std::cos(node),
          ang(rng)};
}

struct Rates {
  double e_rate;
  double i_rate;
};
Rates rates_of(const Equinoctial& el, double yaw, double pitch, double accel) {
  const auto r = element_rates(el, thrust_direction(yaw, pitch), accel);
  return {eccentricity_rate(el, r), inclination_rate(el, r)};
}

TEST(GuidanceYaw, Eq13SolutionReproducesTheCommandedEccentricityRate) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  std::uniform_real_distribution<double> pitch(-1.0, 1.0);
  int compared_angles = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Equinoctial el = random_state(rng);
    const double yaw_true = ang(rng);
    const double beta = pitch(rng);
    const double e_rate = rates_of(el, yaw_true, beta, kAccelKmps2).e_rate;
    const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
    // Reference: the true yaw nudged, as the planned yaw is near the root the law flew.
    const auto sol = yaw_for_eccentricity_rate(el, m, beta, e_rate, kAccelKmps2, yaw_true + 1e-4);
    ASSERT_EQ(sol.status, AngleStatus::kSolved) << trial;
    const double achieved = rates_of(el, sol.angle_rad, beta, kAccelKmps2).e_rate;
    EXPECT_NEAR(achieved, e_rate, kRateRelTol * std::abs(sol.max_rate_per_s) + 1e-300) << trial;
    // The angle itself is recovered except near the double root (where dė/dα → 0 and both
    // roots merge): there an ε error in ė moves α by ~√ε. Away from it (roots ≥ 0.02 rad apart,
    // 200 × the nudge) |Δα| ≈ |Δė|/|dė/dα| ≤ kRateRelTol · R/slope ≤ 100 · kRateRelTol.
    const double e = eccentricity(el);
    const double a_coef = (el.h * m(1, 0) + el.k * m(2, 0)) / e;
    const double b_coef = (el.h * m(1, 1) + el.k * m(2, 1)) / e;
    const double slope = std::abs(-a_coef * std::sin(yaw_true) + b_coef * std::cos(yaw_true));
    if (slope > 1e-2 * std::hypot(a_coef, b_coef)) {
      ++compared_angles;
      EXPECT_NEAR(wrap_pi(sol.angle_rad - yaw_true), 0.0, 100.0 * kRateRelTol) << trial;
    }
  }
  EXPECT_GT(compared_angles, 1900);
}

TEST(GuidanceYaw, RootClosestToTheReferenceIsChosen) {
  std::mt19937_64 rng(1);
  const Equinoctial el = random_state(rng);
  const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
  const double e_rate = 0.3 * rates_of(el, 0.0, 0.0, kAccelKmps2).e_rate;
  const auto a = yaw_for_eccentricity_rate(el, m, 0.0, e_rate, kAccelKmps2, 0.0);
  // Reference on the far side: the mirror root about φ.
  const double e = eccentricity(el);
  const double phi =
      std::atan2((el.h * m(1, 1) + el.k * m(2, 1)) / e, (el.h * m(1, 0) + el.k * m(2, 0)) / e);
  const double mirror = 2.0 * phi - a.angle_rad;
  const auto b = yaw_for_eccentricity_rate(el, m, 0.0, e_rate, kAccelKmps2, mirror + 0.01);
  EXPECT_NEAR(wrap_pi(b.angle_rad - mirror), 0.0, 1e-9);
  EXPECT_NEAR(rates_of(el, b.angle_rad, 0.0, kAccelKmps2).e_rate, e_rate,
              1e-12 * std::abs(e_rate) + 1e-18);
}

TEST(GuidanceYaw, UnreachableRateSaturatesAtTheExtremalYaw) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 50; ++trial) {
    const Equinoctial el = random_state(rng);
    const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
    const auto probe = yaw_for_eccentricity_rate(el, m, 0.2, 0.0, kAccelKmps2, 0.0);
    for (double sign : {1.0, -1.0}) {
      const auto sol = yaw_for_eccentricity_rate(el, m, 0.2, sign * 10.0 * probe.max_rate_per_s,
                                                 kAccelKmps2, 0.0);
      ASSERT_EQ(sol.status, AngleStatus::kSaturated);
      const double achieved = rates_of(el, sol.angle_rad, 0.2, kAccelKmps2).e_rate;
      // No yaw does better in the commanded direction.
      for (double yaw = -kPi; yaw < kPi; yaw += 0.01) {
        EXPECT_GE(sign * achieved + 1e-15, sign * rates_of(el, yaw, 0.2, kAccelKmps2).e_rate);
      }
    }
  }
}

TEST(GuidanceYaw, CircularOrbitAndNormalThrustAreSingular) {
  Equinoctial circular{7000.0, 0.0, 0.0, 0.1, 0.2, 0.3};
  const GaussMatrix m = gauss_matrix(circular, eccentric_longitude_rad(circular));
  const auto sol = yaw_for_eccentricity_rate(circular, m, 0.0, 1e-6, kAccelKmps2, 0.7);
  EXPECT_EQ(sol.status, AngleStatus::kSingular);
  EXPECT_EQ(sol.angle_rad, 0.7);
  std::mt19937_64 rng(3);
  const Equinoctial el = random_state(rng);
  const GaussMatrix m2 = gauss_matrix(el, eccentric_longitude_rad(el));
  const auto normal = yaw_for_eccentricity_rate(el, m2, kPi / 2.0, 0.0, kAccelKmps2, -0.4);
  EXPECT_EQ(normal.status, AngleStatus::kSingular);
  EXPECT_EQ(normal.angle_rad, -0.4);
}

TEST(GuidancePitch, Eq17SolutionReproducesTheCommandedInclinationRate) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  std::uniform_real_distribution<double> pitch(-1.5, 1.5);
  for (int trial = 0; trial < 2000; ++trial) {
    const Equinoctial el = random_state(rng);
    const double yaw = ang(rng);
    const double beta_true = pitch(rng);
    const double i_rate = rates_of(el, yaw, beta_true, kAccelKmps2).i_rate;
    const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
    const auto sol = pitch_for_inclination_rate(el, m, i_rate, kAccelKmps2, 0.0);
    if (sol.status == AngleStatus::kSingular) continue;  // 90° from the node: checked below
    ASSERT_EQ(sol.status, AngleStatus::kSolved) << trial;
    EXPECT_NEAR(rates_of(el, yaw, sol.angle_rad, kAccelKmps2).i_rate, i_rate,
                kRateRelTol * sol.max_rate_per_s)
        << trial;
    // asin is well conditioned away from ±π/2: |Δβ| ≤ |Δ sin β| / cos β, and Δ sin β carries the
    // rounding of the rate on both sides of the comparison (up to ~150 ε seen): 4 × kRateRelTol.
    EXPECT_NEAR(sol.angle_rad, beta_true, 4.0 * kRateRelTol / std::cos(beta_true)) << trial;
  }
}

TEST(GuidancePitch, PrintedEq17TimesTheThrustAccelerationGivesTheSameSine) {
  // Eq. 17 as printed: sin β = i̇ tan(i/2) sec²(i/2) / (2(p M43 + q M53)); ERRATA 14 divides by a_T.
  std::mt19937_64 rng(8);
  const Equinoctial el = random_state(rng);
  const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
  const double i = inclination_rad(el);
  const double i_rate = 0.5 * rates_of(el, 0.0, kPi / 2.0, kAccelKmps2).i_rate;
  const double printed = i_rate * std::tan(i / 2.0) / std::pow(std::cos(i / 2.0), 2) /
                         (2.0 * (el.p * m(3, 2) + el.q * m(4, 2)));
  const auto sol = pitch_for_inclination_rate(el, m, i_rate, kAccelKmps2, 0.0);
  EXPECT_NEAR(std::sin(sol.angle_rad), printed / kAccelKmps2, 1e-13);
  EXPECT_NEAR(std::sin(sol.angle_rad), 0.5, 1e-13);
}

TEST(GuidancePitch, UnreachableRateSaturatesToNormalThrust) {
  std::mt19937_64 rng(9);
  const Equinoctial el = random_state(rng);
  const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
  const double max_rate = std::abs(rates_of(el, 0.0, kPi / 2.0, kAccelKmps2).i_rate);
  const auto up = pitch_for_inclination_rate(el, m, 3.0 * max_rate, kAccelKmps2, 0.0);
  const auto down = pitch_for_inclination_rate(el, m, -3.0 * max_rate, kAccelKmps2, 0.0);
  EXPECT_EQ(up.status, AngleStatus::kSaturated);
  EXPECT_EQ(down.status, AngleStatus::kSaturated);
  EXPECT_NEAR(up.max_rate_per_s, max_rate, 1e-12 * max_rate);
  EXPECT_NEAR(rates_of(el, 0.0, up.angle_rad, kAccelKmps2).i_rate, max_rate, 1e-12 * max_rate);
  EXPECT_NEAR(rates_of(el, 0.0, down.angle_rad, kAccelKmps2).i_rate, -max_rate, 1e-12 * max_rate);
}

TEST(GuidancePitch, ZeroInclinationAndNinetyDegreesFromTheNodeAreSingular) {
  const Equinoctial equatorial{42164.0, 0.01, 0.0, 0.0, 0.0, 1.0};
  const GaussMatrix m = gauss_matrix(equatorial, eccentric_longitude_rad(equatorial));
  const auto sol = pitch_for_inclination_rate(equatorial, m, -1e-6, kAccelKmps2, 1.2);
  EXPECT_EQ(sol.status, AngleStatus::kSingular);
  EXPECT_EQ(sol.angle_rad, 1.2);
  // Circular orbit, position (X, Y) ∝ (p, −q): p·Y + q·X = 0, normal thrust only turns the node.
  Equinoctial el{24000.0, 0.0, 0.0, 0.2, 0.3, 0.0};
  el.lambda_rad = std::atan2(-el.q, el.p);
  const GaussMatrix m2 = gauss_matrix(el, eccentric_longitude_rad(el));
  EXPECT_EQ(pitch_for_inclination_rate(el, m2, -1e-6, kAccelKmps2, 0.0).status,
            AngleStatus::kSingular);
  // …while at the node, (X, Y) ∝ (q, p), normal thrust changes i at the full rate.
  el.lambda_rad = std::atan2(el.p, el.q);
  const GaussMatrix m3 = gauss_matrix(el, eccentric_longitude_rad(el));
  EXPECT_EQ(pitch_for_inclination_rate(el, m3, -1e-7, kAccelKmps2, 0.0).status,
            AngleStatus::kSolved);
}

}  // namespace
}  // namespace apsis

namespace apsis {
namespace {

// ---- Plan-level fits and the replay ------------------------------------------------------------

// Targets of issue 4 for the Fourier-driven replay.
constexpr double kTargetInclinationDeg = 0.01;
constexpr double kTargetEccentricity = 1e-3;
constexpr double kTargetSemiMajorAxisRelative = 1e-3;

struct Planned {
  TransferRequest request;
  TransferPlan plan;
};

const Planned& planned(double thrust_to_mass, double step_s) {
  static std::vector<std::pair<std::pair<double, double>, Planned>> cache;
  for (const auto& [key, value] : cache) {
    if (key.first == thrust_to_mass && key.second == step_s) return value;
  }
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = thrust_to_mass;
  request.history_step_s = step_s;
  auto plan = plan_transfer(request);
  EXPECT_TRUE(plan.ok()) << plan.error().message;
  cache.emplace_back(std::make_pair(thrust_to_mass, step_s), Planned{request, *plan});
  return cache.back().second;
}

TEST(TransferFit, PaperCountsFitEveryPhaseOfThe1NPerKgPlanToNearRounding) {
  const Planned& p = planned(1.0, 1.0);
  const auto fits = fit_transfer(p.plan, paper_fit_options());
  ASSERT_TRUE(fits.ok()) << fits.error().message;
  ASSERT_EQ(fits->size(), 3u);  // first burn, plane change, recircularization
  for (const ArcFit& f : *fits) {
    EXPECT_EQ(f.fit.count(), f.requested_coefficients);
    // e is O(1) and i is O(30°): both fits are within 1e-8 of the samples (measured: 6e-13,
    // 3e-10°, 6e-12), far below anything the replay targets care about.
    EXPECT_LT(f.fit.max_residual, 1e-8) << to_string(f.kind);
    EXPECT_LE(f.fit.rank, f.fit.count());
  }
}

TEST(TransferFit, CountBeyondTheSamplesOfAnArcNamesThePhaseField) {
  const Planned& p = planned(1.0, 1.0);
  TransferFitOptions o;
  o.plane_change = FitOptions{};
  o.plane_change->coefficients = 100001;
  const auto fits = fit_transfer(p.plan, o);
  ASSERT_FALSE(fits.ok());
  EXPECT_EQ(fits.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(fits.error().violations.at(0).field, "plane_change.coefficients");
  o.clamp_coefficients_to_samples = true;
  o.plane_change->coefficients = 2001;
  const auto clamped = fit_transfer(p.plan, o);
  ASSERT_TRUE(clamped.ok()) << clamped.error().message;
  EXPECT_EQ(clamped->at(0).requested_coefficients, 2001);
  EXPECT_LE(clamped->at(0).fit.count(), clamped->at(0).fit.samples);
}

TEST(TransferFit, PlanWithoutHistoryIsRejectedNamingHistory) {
  TransferRequest request;
  auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok());
  const auto fits = fit_transfer(*plan, paper_fit_options());
  ASSERT_FALSE(fits.ok());
  EXPECT_EQ(fits.error().violations.at(0).field, "history");
  const auto replay = replay_transfer(request, *plan, ReplayOptions{});
  ASSERT_FALSE(replay.ok());
  EXPECT_EQ(replay.error().violations.at(0).field, "history");
}

TEST(Replay, PlannedAnglesReproduceThePlanAtBothThrustLevels) {
  // The machinery check: the same schedule flown on the planner's own angles (interpolated from
  // the history) lands on the plan; what is left is interpolation + integration error.
  for (double level : {1.0, 0.1}) {
    const Planned& p = planned(level, level == 1.0 ? 1.0 : 2.0);
    ReplayOptions o;
    o.fits = {};
    const auto r = replay_transfer(p.request, p.plan, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_LT(std::abs(r->final_inclination_error_deg), 1e-5) << level;
    EXPECT_LT(std::abs(r->final_eccentricity_error), 1e-6) << level;
    EXPECT_LT(std::abs(r->final_semi_major_axis_relative_error), 1e-5) << level;
    EXPECT_LT(std::abs(r->delta_v_error_mps), 1e-6) << level;
    EXPECT_EQ(r->transfer_time_error_s, 0.0);
    EXPECT_EQ(r->saturated_steps, 0);
  }
}

TEST(Replay, EachPhaseFourierDrivenAloneAt1NPerKgMeetsTheTargets) {
  const Planned& p = planned(1.0, 1.0);
  const TransferFitOptions paper = paper_fit_options();
  for (int phase = 0; phase < 3; ++phase) {
    ReplayOptions o;
    o.fits = {};
    if (phase == 0) o.fits.first_burn = paper.first_burn;
    if (phase == 1) o.fits.plane_change = paper.plane_change;
    if (phase == 2) o.fits.recircularization = paper.recircularization;
    const auto r = replay_transfer(p.request, p.plan, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_LT(std::abs(r->final_inclination_error_deg), kTargetInclinationDeg) << phase;
    EXPECT_LT(std::abs(r->final_eccentricity_error), kTargetEccentricity) << phase;
    EXPECT_LT(std::abs(r->final_semi_major_axis_relative_error), kTargetSemiMajorAxisRelative)
        << phase;
  }
}

TEST(Replay, FullyFourierDrivenAt1NPerKgMeetsInclinationButMissesEccentricityAndSemiMajorAxis) {
  // Measured (dopri5 1e-10, planned yaw below e = 1e-3): Δi = 2e-5°, Δe = 1.3e-3, Δa = +58 km
  // (0.14 %), Δv error ~1e-10 m/s. Why e and a miss: the recircularization starts 0.03 rad past
  // apogee and is within 2e-5 … 7e-3 (relative) of the extremum of de/dt over the yaw for its
  // whole length, i.e. next to the double root of A cos α + B sin α = C. There a relative
  // mismatch δm between the planned and the flown state's extremal rate moves the yaw by
  // √(2m) − √(2(m − δm)): the 5e-6 left by the earlier phases gives 9e-4 rad at the start,
  // the yaw no longer holds apogee (r_a drifts +8 km in 820 s), the fitted rate then exceeds
  // the extremum (saturated for the last ~40 s) and r_a climbs another ~90 km. The recircular-
  // ization flown alone from the planned state meets every target (previous test).
  const Planned& p = planned(1.0, 1.0);
  const auto r = replay_transfer(p.request, p.plan, ReplayOptions{});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(std::abs(r->final_inclination_error_deg), kTargetInclinationDeg);
  EXPECT_LT(std::abs(r->final_eccentricity_error), 2.0 * kTargetEccentricity);
  EXPECT_LT(std::abs(r->final_semi_major_axis_relative_error), 2.0 * kTargetSemiMajorAxisRelative);
  EXPECT_LT(std::abs(r->delta_v_error_mps), 1e-6);
  EXPECT_GT(r->saturated_steps, 0);
}

TEST(Replay, FullyFourierDrivenAtTenthNPerKgMeetsEveryTarget) {
  // Measured (history every 2 s, counts clamped to the short recircularization arcs, 181/157/
  // 131/17 instead of 563): Δi = 5.2e-5°, Δe = 8e-6, Δa = +1.1 km (2.7e-5).
  const Planned& p = planned(0.1, 2.0);
  ReplayOptions o;
  o.fits.clamp_coefficients_to_samples = true;
  const auto r = replay_transfer(p.request, p.plan, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(std::abs(r->final_inclination_error_deg), kTargetInclinationDeg);
  EXPECT_LT(std::abs(r->final_eccentricity_error), kTargetEccentricity);
  EXPECT_LT(std::abs(r->final_semi_major_axis_relative_error), kTargetSemiMajorAxisRelative);
  EXPECT_LT(std::abs(r->delta_v_error_mps), 1e-6);
}

TEST(Replay, LiteralEq13FromTheCircularStartTurnsTheApsidesAndMissesAtTenthNPerKg) {
  // The same replay with eq. 13 flown from e = 0: measured Δi = 0.040°, Δe = 1.8e-3,
  // Δa = +224 km. The first burn ends 5.7 km low with its apsides turned; the plane-change
  // windows keep their planned times, so the spacecraft is no longer on the node when it
  // thrusts, the largest di/dt there is below the fitted one, and eq. 17 saturates on every step.
  const Planned& p = planned(0.1, 2.0);
  ReplayOptions o;
  o.fits.clamp_coefficients_to_samples = true;
  o.singular_eccentricity = kGuidanceSingularEccentricity;
  const auto r = replay_transfer(p.request, p.plan, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GT(std::abs(r->final_inclination_error_deg), kTargetInclinationDeg);
  const ArcReplay* plane_change = nullptr;
  for (const ArcReplay& a : r->arcs) {
    if (a.kind == ArcKind::kPlaneChange && a.fourier_driven) plane_change = &a;
  }
  ASSERT_NE(plane_change, nullptr);
  EXPECT_GT(plane_change->saturated_steps, plane_change->steps / 2);
}

TEST(Replay, RejectsBadOptionsNamingTheField) {
  const Planned& p = planned(1.0, 1.0);
  ReplayOptions o;
  o.abs_tol = 0.0;
  EXPECT_EQ(replay_transfer(p.request, p.plan, o).error().violations.at(0).field, "abs_tol");
  o = ReplayOptions{};
  o.singular_eccentricity = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(replay_transfer(p.request, p.plan, o).error().violations.at(0).field,
            "singular_eccentricity");
  o = ReplayOptions{};
  o.feedback_time_constant_s = -1.0;
  EXPECT_EQ(replay_transfer(p.request, p.plan, o).error().violations.at(0).field,
            "feedback_time_constant_s");
  TransferRequest bad = p.request;
  bad.thrust_to_mass_n_per_kg = -1.0;
  const auto r = replay_transfer(bad, p.plan, ReplayOptions{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
}

TEST(Replay, CancellationStopsTheReplay) {
  const Planned& p = planned(1.0, 1.0);
  const auto r =
      replay_transfer(p.request, p.plan, ReplayOptions{}, FitControl{[] { return true; }, {}, {}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled);
}

TEST(Replay, ValueFeedbackOptionStillTracksEachPhaseAlone) {
  // Not the paper's law: rate = fit' + (fit − value)/τ. Flown on the plane change alone it keeps
  // the final inclination on target (the fit's value is what the feedback pulls towards).
  const Planned& p = planned(1.0, 1.0);
  ReplayOptions o;
  o.fits = {};
  o.fits.plane_change = paper_fit_options().plane_change;
  o.feedback_time_constant_s = 100.0;
  const auto r = replay_transfer(p.request, p.plan, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(std::abs(r->final_inclination_error_deg), kTargetInclinationDeg);
}

TEST(Replay, StopsWithinOnePollPeriodOfStepsAfterADeadlineCountedInSteps) {
  // The deadline is a step count: the stop signal turns on after that many integrator steps;
  // steps reported after it are the work done after the deadline.
  const Planned& p = planned(0.1, 1.0);
  ReplayOptions o;
  o.fits = {};
  std::int64_t steps = 0;
  std::int64_t deadline_steps = std::numeric_limits<std::int64_t>::max();
  FitControl control;
  control.cancelled = [&] { return steps >= deadline_steps; };
  control.on_work = [&](const WorkReport& r) { steps += r.replay_steps; };
  ASSERT_TRUE(replay_transfer(p.request, p.plan, o, control).ok());
  const std::int64_t total_steps = steps;
  ASSERT_GT(total_steps, 100);
  steps = 0;
  deadline_steps = total_steps / 2 + 7;  // not on a poll (polls: each arc start, every 256)
  const auto r = replay_transfer(p.request, p.plan, o, control);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled);
  // A poll every kReplayCancelPollSteps accepted steps; the steps tried include the few
  // rejected ones.
  EXPECT_LE(steps - deadline_steps, kReplayCancelPollSteps + 16) << total_steps;
}

TEST(TransferFit, RequestOverItsWorkBudgetIsRefusedBeforeAnySolveNamingTheFigures) {
  const Planned& p = planned(1.0, 1.0);
  FitControl control;
  control.budget.max_request_work = 100'000'000;  // the paper's fits need 5.1e8
  std::int64_t solves = 0;
  control.on_work = [&](const WorkReport& r) { solves += r.solves; };
  const auto fits = fit_transfer(p.plan, paper_fit_options(), control);
  ASSERT_FALSE(fits.ok());
  EXPECT_EQ(fits.error().code, ErrorCode::kBudgetExceeded);
  EXPECT_EQ(solves, 0);
  EXPECT_NE(fits.error().message.find("per-request budget of 1e+08"), std::string::npos)
      << fits.error().message;
}

TEST(TransferFit, StopSignalBetweenArcsEndsTheFitsAfterTheCurrentSolve) {
  const Planned& p = planned(1.0, 1.0);
  std::int64_t solves = 0;
  FitControl control;
  control.cancelled = [&] { return solves >= 1; };  // the deadline passes during the first solve
  control.on_work = [&](const WorkReport& r) { solves += r.solves; };
  const auto fits = fit_transfer(p.plan, paper_fit_options(), control);
  ASSERT_FALSE(fits.ok());
  EXPECT_EQ(fits.error().code, ErrorCode::kCancelled);
  EXPECT_EQ(solves, 1);
}

}  // namespace
}  // namespace apsis

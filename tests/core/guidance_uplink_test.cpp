// The smallest uplink (issue 12, point 4): per arc the fewest coefficients whose guided flight
// lands, against a brute-force scan of every count on one arc.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "apsis/guidance_flight.hpp"
#include "guidance_landing.hpp"

namespace apsis {
namespace {

// Tighter than the issue's landing so that the recircularization needs more than a handful of
// terms (at the issue's 0.01° / 1e-3 / 0.1 % every arc lands with 1: the burns end on events and
// the recircularization holds the apogee by feedback; measured 39 here).
constexpr LandingTolerance kTight{1e-6, 1e-9, 1e-7, {}, {}};

struct UplinkCase {
  TransferRequest request;
  TransferPlan plan;
  TransferFitOptions base;
};

const UplinkCase& at_1_n_per_kg() {
  static const UplinkCase s = [] {
    UplinkCase out;
    out.request.thrust_to_mass_n_per_kg = 1.0;
    out.plan = *plan_transfer(out.request);
    out.base = paper_fit_options();
    out.base.samples_per_arc = landing::kSamplesPerArc;
    return out;
  }();
  return s;
}

TEST(SmallestUplink, SearchAgreesWithABruteForceScanOnTheRecircularization) {
  const UplinkCase& s = at_1_n_per_kg();
  const auto uplink = smallest_uplink(s.request, s.plan, s.base, kTight, {});
  ASSERT_TRUE(uplink.ok()) << uplink.error().message;
  ASSERT_EQ(uplink->size(), 3u);
  for (const UplinkArc& u : *uplink) {
    std::printf("arc %d %-18s %4d coefficients for %d samples (ratio %.1f), %d flights\n",
                u.arc_index, to_string(u.phase), u.coefficients, u.samples, u.compression_ratio,
                u.flights);
    ASSERT_GT(u.coefficients, 0) << u.arc_index;
    EXPECT_TRUE(lands(u.landing, kTight)) << u.arc_index;
  }
  const UplinkArc& recirc = uplink->back();
  ASSERT_EQ(recirc.phase, Phase::kRecircularization);

  // Brute force: every odd count from 1 up, the other arcs at the paper's counts.
  auto fits = fit_transfer(s.request, s.plan, s.base);
  ASSERT_TRUE(fits.ok()) << fits.error().message;
  const auto samples = resampled_arc(s.request, s.plan, recirc.arc_index,
                                     FitQuantity::kEccentricity, landing::kSamplesPerArc);
  ASSERT_TRUE(samples.ok());
  int smallest = 0;
  for (int n = 1; n <= kPaperRecircularizationCoefficients && smallest == 0; n += 2) {
    FitOptions o;
    o.coefficients = n;
    auto refit = fit_history(samples->t_s, samples->values, o);
    ASSERT_TRUE(refit.ok()) << refit.error().message;
    std::vector<ArcFit> trial = *fits;
    trial.back().fit = *refit;
    const auto l = guided_landing(s.request, s.plan, trial, {});
    ASSERT_TRUE(l.ok()) << l.error().message;
    if (lands(*l, kTight)) smallest = n;
  }
  EXPECT_EQ(recirc.coefficients, smallest);
  EXPECT_GT(smallest, 1);  // the tight tolerance does need terms
  EXPECT_DOUBLE_EQ(recirc.compression_ratio,
                   static_cast<double>(recirc.samples) / recirc.coefficients);
}

TEST(SmallestUplink, IssueToleranceNeedsFarFewerThanThePapersCounts) {
  const UplinkCase& s = at_1_n_per_kg();
  const auto uplink = smallest_uplink(s.request, s.plan, s.base, LandingTolerance{}, {});
  ASSERT_TRUE(uplink.ok()) << uplink.error().message;
  const int paper[] = {kPaperFirstBurnCoefficients, kPaperPlaneChangeCoefficients,
                       kPaperRecircularizationCoefficients};
  ASSERT_EQ(uplink->size(), 3u);
  for (std::size_t j = 0; j < 3; ++j) {
    const UplinkArc& u = (*uplink)[j];
    std::printf("issue tolerance: arc %d %-18s %d coefficients (ratio %.1f)\n", u.arc_index,
                to_string(u.phase), u.coefficients, u.compression_ratio);
    EXPECT_GT(u.coefficients, 0);
    EXPECT_LT(u.coefficients, paper[j]);
  }
}

// The guided flight's feedback brings even a 1-term first burn to the target orbit, by a detour:
// landing on a, e and i alone accepts it. Bounding the cost (Δv within 1 %, time within 5 % of
// the fitted set's own flight, the service's bounds) refuses the detour and keeps the count
// whose flight is the plan's.
TEST(SmallestUplink, ACostBoundRefusesALandingByDetour) {
  const UplinkCase& s = at_1_n_per_kg();
  const auto orbit_only = smallest_uplink(s.request, s.plan, s.base, LandingTolerance{}, {});
  ASSERT_TRUE(orbit_only.ok()) << orbit_only.error().message;
  LandingTolerance bounded;
  bounded.delta_v_relative = 0.01;
  bounded.transfer_time_relative = 0.05;
  const auto costed = smallest_uplink(s.request, s.plan, s.base, bounded, {});
  ASSERT_TRUE(costed.ok()) << costed.error().message;
  ASSERT_EQ(costed->size(), orbit_only->size());
  bool any_detour_refused = false;
  for (std::size_t j = 0; j < costed->size(); ++j) {
    const UplinkArc& free_cost = (*orbit_only)[j];
    const UplinkArc& u = (*costed)[j];
    std::printf("arc %d %-18s orbit only: %d coefficients, time %+.2f %%; cost-bounded: %d, "
                "time %+.2f %%, delta-v %+.3f %%\n",
                u.arc_index, to_string(u.phase), free_cost.coefficients,
                100.0 * free_cost.landing.transfer_time_relative_error, u.coefficients,
                100.0 * u.landing.transfer_time_relative_error,
                100.0 * u.landing.delta_v_relative_error);
    ASSERT_GT(u.coefficients, 0);
    EXPECT_GE(u.coefficients, free_cost.coefficients);
    // The nominal fitted set flies the plan to ~1e-10, so the bound holds against the plan too.
    EXPECT_LT(std::abs(u.landing.delta_v_relative_error), 0.01);
    EXPECT_LT(std::abs(u.landing.transfer_time_relative_error), 0.05);
    any_detour_refused = any_detour_refused ||
                         std::abs(free_cost.landing.transfer_time_relative_error) >= 0.05;
  }
  EXPECT_TRUE(any_detour_refused);
}

TEST(SmallestUplink, EveryFlightsStepsAndEveryRefitAreCounted) {
  const UplinkCase& s = at_1_n_per_kg();
  WorkReport total;
  FitControl control;
  control.on_work = [&](const WorkReport& r) {
    total.solves += r.solves;
    total.solve_work += r.solve_work;
    total.replay_steps += r.replay_steps;
  };
  const auto uplink = smallest_uplink(s.request, s.plan, s.base, LandingTolerance{}, {}, control);
  ASSERT_TRUE(uplink.ok()) << uplink.error().message;
  std::int64_t steps = 0;
  int flights = 0;
  for (const UplinkArc& u : *uplink) {
    EXPECT_GT(u.flight_steps, u.flights) << u.arc_index;  // a flight is many steps
    steps += u.flight_steps;
    flights += u.flights;
  }
  std::printf("%d flights, %lld steps, %lld solves\n", flights, static_cast<long long>(steps),
              static_cast<long long>(total.solves));
  EXPECT_EQ(total.replay_steps, steps);
  // The base fits (one per arc) and one refit per flight.
  EXPECT_EQ(total.solves, static_cast<std::int64_t>(uplink->size()) + flights);
}

TEST(SmallestUplink, RefitsAreHeldToWhatTheBaseFitsLeftOfTheRequestBudget) {
  // A per-request budget the base fits fit in, with less than one more recircularization fit to
  // spare: the search's first refit of that size is refused, naming the request budget.
  const UplinkCase& s = at_1_n_per_kg();
  std::int64_t base_work = 0;
  FitControl measure;
  measure.on_work = [&](const WorkReport& r) { base_work += r.solve_work; };
  ASSERT_TRUE(fit_transfer(s.request, s.plan, s.base, measure).ok());
  FitControl control;
  control.budget.max_request_work = base_work + 1;
  const auto uplink = smallest_uplink(s.request, s.plan, s.base, LandingTolerance{}, {}, control);
  ASSERT_FALSE(uplink.ok());
  EXPECT_EQ(uplink.error().code, ErrorCode::kBudgetExceeded);
  EXPECT_NE(uplink.error().message.find("per-request budget"), std::string::npos)
      << uplink.error().message;
}

}  // namespace
}  // namespace apsis

// The uplinkable guidance set: JSON read back bit for bit, the transfer flown with only the set
// and its evaluator, no allocation in the evaluator, bad files named by field.

#include "apsis/guidance_set.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <string>

#include "apsis/guidance_flight.hpp"
#include "guidance_landing.hpp"

namespace {
std::atomic<std::int64_t> g_allocations{0};
}  // namespace

// Counts every allocation of the test program (the evaluator must make none). GCC 12 reports
// free() of a pointer from "operator new" as mismatched even when both are replaced here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace apsis {
namespace {

constexpr double kLandInclinationDeg = landing::kInclinationDeg;
constexpr double kLandEccentricity = landing::kEccentricity;
constexpr double kLandSemiMajorAxisRelative = landing::kSemiMajorAxisRelative;
constexpr int kSamplesPerArc = landing::kSamplesPerArc;

struct Fixture {
  TransferRequest request;
  TransferPlan plan;
  GuidanceSet set;
};

const Fixture& at_1_n_per_kg() {
  static const Fixture f = [] {
    Fixture out;
    out.request.thrust_to_mass_n_per_kg = 1.0;
    out.plan = *plan_transfer(out.request);
    TransferFitOptions o = paper_fit_options();
    o.samples_per_arc = kSamplesPerArc;
    auto fits = fit_transfer(out.request, out.plan, o);
    EXPECT_TRUE(fits.ok()) << fits.error().message;
    auto set = guidance_set_from_fits(out.request, out.plan, *fits);
    EXPECT_TRUE(set.ok()) << set.error().message;
    out.set = *set;
    return out;
  }();
  return f;
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

void expect_same_bits(const std::vector<double>& a, const std::vector<double>& b,
                      const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t j = 0; j < a.size(); ++j) EXPECT_TRUE(same_bits(a[j], b[j])) << what << j;
}

TEST(GuidanceSet, JsonIsReadBackBitForBit) {
  const GuidanceSet& set = at_1_n_per_kg().set;
  const std::string text = to_json(set);
  const auto back = guidance_set_from_json(text);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(same_bits(back->thrust_to_mass_n_per_kg, set.thrust_to_mass_n_per_kg));
  EXPECT_TRUE(same_bits(back->specific_impulse_s, set.specific_impulse_s));
  const GuidanceEvents& a = set.events;
  const GuidanceEvents& b = back->events;
  for (auto [x, y] :
       {std::pair{a.target_apogee_radius_km, b.target_apogee_radius_km},
        {a.window_half_width_rad, b.window_half_width_rad},
        {a.window_centre_offset_rad, b.window_centre_offset_rad},
        {a.window_guard_half_width_rad, b.window_guard_half_width_rad},
        {a.normal_sign, b.normal_sign},
        {a.recircularization_stop_eccentricity, b.recircularization_stop_eccentricity},
        {a.coast_radius_ratio, b.coast_radius_ratio},
        {a.final_eccentricity, b.final_eccentricity},
        {a.trim_half_window_rad, b.trim_half_window_rad}}) {
    EXPECT_TRUE(same_bits(x, y)) << x << " " << y;
  }
  EXPECT_EQ(a.plane_change_windows, b.plane_change_windows);
  expect_same_bits(a.window_end_p, b.window_end_p, "window_end_p");
  expect_same_bits(a.window_end_q, b.window_end_q, "window_end_q");
  expect_same_bits(a.window_centre_longitude_rad, b.window_centre_longitude_rad, "centre");
  expect_same_bits(a.window_aim_rad, b.window_aim_rad, "aim");
  ASSERT_EQ(back->arcs.size(), set.arcs.size());
  for (std::size_t j = 0; j < set.arcs.size(); ++j) {
    const GuidanceArc& x = set.arcs[j];
    const GuidanceArc& y = back->arcs[j];
    EXPECT_EQ(x.arc_index, y.arc_index);
    EXPECT_EQ(x.phase, y.phase);
    EXPECT_EQ(x.law, y.law);
    EXPECT_EQ(x.reference, y.reference);
    EXPECT_EQ(x.basis, y.basis);
    expect_same_bits(x.coefficients, y.coefficients, "coefficients");
    for (auto [u, v] : {std::pair{x.t0_s, y.t0_s},
                        {x.t1_s, y.t1_s},
                        {x.period_s, y.period_s},
                        {x.start_mass_ratio, y.start_mass_ratio},
                        {x.time_constant_s, y.time_constant_s},
                        {x.correction_fraction, y.correction_fraction},
                        {x.regularization, y.regularization},
                        {x.reference_below_eccentricity, y.reference_below_eccentricity},
                        {x.normal_sign, y.normal_sign}}) {
      EXPECT_TRUE(same_bits(u, v)) << u << " " << v;
    }
  }
  EXPECT_EQ(to_json(*back), text);  // and writes the same text again
}

TEST(GuidanceSet, TransferFlownWithOnlyTheSetAndItsEvaluatorLands) {
  const Fixture& f = at_1_n_per_kg();
  // Only what an uplink carries: the set's text, and the start state.
  const auto set = guidance_set_from_json(to_json(f.set));
  ASSERT_TRUE(set.ok()) << set.error().message;
  const ArcState start = f.plan.arcs.front().start;
  const auto flight = fly_guidance_set(*set, start, 0.0, {});
  ASSERT_TRUE(flight.ok()) << flight.error().message;
  const OrbitSummary planned = summarize(f.plan.final_elements);
  const OrbitSummary flown = summarize(flight->final_elements);
  EXPECT_LT(std::abs(flown.inclination_deg - planned.inclination_deg), kLandInclinationDeg);
  EXPECT_LT(std::abs(flown.eccentricity - planned.eccentricity), kLandEccentricity);
  EXPECT_LT(std::abs(flown.semi_major_axis_km / planned.semi_major_axis_km - 1.0),
            kLandSemiMajorAxisRelative);
  EXPECT_EQ(flight->unfitted_burns, 0);
  EXPECT_EQ(flight->fitted_burns, static_cast<int>(set->arcs.size()));
}

TEST(GuidanceSet, EvaluatorDoesNotAllocate) {
  const Fixture& f = at_1_n_per_kg();
  const ArcState start = f.plan.arcs.front().start;
  Equinoctial el = f.plan.arcs[2].start.elements;  // plane-change window start
  el.lambda_rad += 0.01;
  const std::int64_t before = g_allocations.load();
  double sum = 0.0;
  for (const GuidanceArc& arc : f.set.arcs) {
    for (double dv : {0.0, 100.0, 1000.0}) {
      sum += evaluate_guidance(f.set, arc, dv, el, 1e-3).u_fgw.norm();
      sum += evaluate_guidance(f.set, arc, dv, start.elements, 1e-3).u_fgw.norm();
    }
  }
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_NEAR(sum, 6.0 * static_cast<double>(f.set.arcs.size()), 1e-12);  // unit directions
}

TEST(GuidanceSet, TextThatDoesNotParseIsRejectedNamingJson) {
  const std::string text = to_json(at_1_n_per_kg().set);
  const auto r = guidance_set_from_json(text.substr(0, text.size() / 2));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r.error().violations.front().field, "json");
  EXPECT_NE(r.error().message.find("byte"), std::string::npos) << r.error().message;
  EXPECT_EQ(guidance_set_from_json("[1, 2]").error().violations.front().field, "json");
}

TEST(GuidanceSet, UnknownBasisIsRejectedNamingTheArcField) {
  std::string text = to_json(at_1_n_per_kg().set);
  const auto at = text.find("\"basis\": \"fourier\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 18, "\"basis\": \"wavelet\"");
  const auto r = guidance_set_from_json(text);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().violations.front().field, "arcs[0].basis");
  EXPECT_NE(r.error().message.find("wavelet"), std::string::npos) << r.error().message;
}

TEST(GuidanceSet, MissingOrInvalidFieldsAreNamed) {
  std::string text = to_json(at_1_n_per_kg().set);
  std::string no_tau = text;
  const auto at = no_tau.find("\"time_constant_s\"");
  no_tau.replace(at, 17, "\"time_constant_x\"");
  EXPECT_EQ(guidance_set_from_json(no_tau).error().violations.front().field,
            "arcs[0].time_constant_s");
  std::string bad_count = text;
  const auto c = bad_count.find("\"coefficients\": [");
  bad_count.insert(c + 17, "1.5, ");  // 318 coefficients: even, not a Fourier count
  EXPECT_EQ(guidance_set_from_json(bad_count).error().violations.front().field,
            "arcs[0].coefficients");
}

TEST(GuidanceSet, HoldingApogeeLawNeedsTheApogeeHoldingReference) {
  GuidanceSet set = at_1_n_per_kg().set;
  std::size_t j = 0;
  while (j < set.arcs.size() && set.arcs[j].law != SteeringLawKind::kEccentricityYawHoldingApogee) ++j;
  ASSERT_LT(j, set.arcs.size());
  set.arcs[j].reference = ReferenceDirection::kFlightDirection;
  const auto v = validate(set);
  ASSERT_FALSE(v.empty());
  EXPECT_EQ(v.front().field, "arcs[" + std::to_string(j) + "].reference");
  const auto r = guidance_set_from_json(to_json(set));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().violations.front().field, "arcs[" + std::to_string(j) + "].reference");
}

}  // namespace
}  // namespace apsis

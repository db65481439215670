// plan_transfer with a HistorySink: the plan is announced before its first sample with the
// exact number that follow, the samples are those of TransferPlan::history (bit for bit for an
// osculating plan of the paper's strategy; within the shooting tolerance for a minimum-time plan
// of the averaged model, solved twice), a sink that stops the stream stops the plan, and a
// history longer than a plan may hold streams.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"

namespace apsis {
namespace {

struct Recorded {
  std::int64_t announced = -1;
  int begins = 0;
  std::vector<HistorySample> samples;
  TransferPlan plan;
};

// Keeps what it is given; refuses sample `stop_at` (and every later one) when set.
class RecordingSink final : public HistorySink {
 public:
  explicit RecordingSink(std::int64_t stop_at = -1) : stop_at_(stop_at) {}
  bool begin(const TransferPlan& plan, std::int64_t sample_count) override {
    ++got.begins;
    got.plan = plan;
    got.announced = sample_count;
    return true;
  }
  bool add(const HistorySample& sample) override {
    if (got.begins != 1) ADD_FAILURE() << "a sample before begin()";
    if (stop_at_ >= 0 && static_cast<std::int64_t>(got.samples.size()) >= stop_at_) return false;
    got.samples.push_back(sample);
    return true;
  }
  Recorded got;

 private:
  std::int64_t stop_at_;
};

bool same_bits(const HistorySample& a, const HistorySample& b) {
  const auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  return same(a.t_s, b.t_s) && same(a.elements.a_km, b.elements.a_km) &&
         same(a.elements.h, b.elements.h) && same(a.elements.k, b.elements.k) &&
         same(a.elements.p, b.elements.p) && same(a.elements.q, b.elements.q) &&
         same(a.elements.lambda_rad, b.elements.lambda_rad) && same(a.radius_km, b.radius_km) &&
         same(a.mass_ratio, b.mass_ratio) && same(a.yaw_rad, b.yaw_rad) &&
         same(a.pitch_rad, b.pitch_rad) && a.thrusting == b.thrusting &&
         a.arc_index == b.arc_index;
}

// Two solves of an averaged plan (the planner keeps the last solution as the next one's warm
// start) stop at different points inside the shooting tolerance, 1e-8 on a, e and i: their
// histories agree to well within 100 times that, not bit for bit.
constexpr double kRepeatedAveragedSolveAgreement = 1e-6;

bool near(const HistorySample& a, const HistorySample& b, double tolerance) {
  const auto close = [&](double x, double y) {
    return std::abs(x - y) <= tolerance * std::max(1.0, std::abs(y));
  };
  return a.t_s == b.t_s && close(a.elements.a_km, b.elements.a_km) &&
         close(a.elements.h, b.elements.h) && close(a.elements.k, b.elements.k) &&
         close(a.elements.p, b.elements.p) && close(a.elements.q, b.elements.q) &&
         close(a.mass_ratio, b.mass_ratio) && a.thrusting == b.thrusting &&
         a.arc_index == b.arc_index;
}

enum class Agreement { kBitForBit, kRepeatedAveragedSolve };

void expect_streams_the_history(const TransferRequest& request, Agreement agreement) {
  const auto held = plan_transfer(request);
  ASSERT_TRUE(held.ok()) << held.error().message;
  RecordingSink sink;
  const auto streamed = plan_transfer(request, {}, sink);
  ASSERT_TRUE(streamed.ok()) << streamed.error().message;
  EXPECT_TRUE(streamed->history.empty());
  EXPECT_EQ(sink.got.begins, 1);
  EXPECT_EQ(sink.got.announced, static_cast<std::int64_t>(held->history.size()));
  ASSERT_EQ(sink.got.samples.size(), held->history.size());
  // The end sample of an averaged plan is at its own end time.
  const std::size_t grid = agreement == Agreement::kBitForBit ? held->history.size()
                                                              : held->history.size() - 1;
  for (std::size_t i = 0; i < grid; ++i) {
    if (agreement == Agreement::kBitForBit) {
      ASSERT_TRUE(same_bits(sink.got.samples[i], held->history[i])) << "sample " << i;
    } else {
      ASSERT_TRUE(near(sink.got.samples[i], held->history[i], kRepeatedAveragedSolveAgreement))
          << "sample " << i;
    }
  }
  // The plan begin() saw is the one returned, and the held plan's but for its history.
  EXPECT_EQ(sink.got.plan.transfer_time_s, streamed->transfer_time_s);
  EXPECT_EQ(sink.got.plan.arcs.size(), streamed->arcs.size());
  EXPECT_EQ(streamed->arcs.size(), held->arcs.size());
  EXPECT_EQ(streamed->fidelity, held->fidelity);
  if (agreement == Agreement::kBitForBit) {
    EXPECT_EQ(streamed->transfer_time_s, held->transfer_time_s);
    EXPECT_EQ(streamed->effective_delta_v.total_mps, held->effective_delta_v.total_mps);
  } else {
    EXPECT_NEAR(streamed->transfer_time_s, held->transfer_time_s,
                kRepeatedAveragedSolveAgreement * held->transfer_time_s);
  }
}

TEST(HistorySink, StreamsThePapersPlanBitForBit) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1.0;
  request.history_step_s = 7.0;  // the 6.1 h transfer: 3140 samples
  expect_streams_the_history(request, Agreement::kBitForBit);
}

TEST(HistorySink, StreamsAnAveragedPlan) {
  TransferRequest request;  // Ariane GTO (250 × 35786 km, 6°) → GEO at 1e-4 N/kg: averaged
  request.strategy = Strategy::kMinimumTime;
  request.thrust_to_mass_n_per_kg = 1e-4;
  request.initial_elliptical_orbit = EllipticalStartOrbit{
      kEarthEquatorialRadiusKm + 250.0, kEarthEquatorialRadiusKm + 35786.0, 6.0, 0.0, 180.0, 0.0};
  request.target_orbit = {42164.0, 0.0};
  request.final_eccentricity_tolerance = 1e-3;
  request.history_step_s = 3600.0;
  expect_streams_the_history(request, Agreement::kRepeatedAveragedSolve);
}

TEST(HistorySink, ASinkThatStopsStopsThePlan) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1.0;
  request.history_step_s = 7.0;
  RecordingSink sink(/*stop_at=*/100);
  const auto plan = plan_transfer(request, {}, sink);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kCancelled);
  EXPECT_EQ(sink.got.samples.size(), 100u);
}

TEST(HistorySink, NeedsAHistoryStep) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1.0;
  RecordingSink sink;
  const auto plan = plan_transfer(request, {}, sink);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(sink.got.begins, 0);
}

// Beyond the 200000 samples a plan may hold: a 0.05 s step over the 6.1 h transfer is ~440000
// samples, which plan_transfer refuses to hold and a sink receives.
TEST(HistorySink, StreamsAHistoryLongerThanAPlanMayHold) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1.0;
  request.history_step_s = 0.05;
  const auto held = plan_transfer(request);
  ASSERT_FALSE(held.ok());
  EXPECT_EQ(held.error().code, ErrorCode::kBudgetExceeded);

  class CountingSink final : public HistorySink {
   public:
    bool begin(const TransferPlan&, std::int64_t sample_count) override {
      announced = sample_count;
      return true;
    }
    bool add(const HistorySample& sample) override {
      in_order = in_order && sample.t_s > last_t_s;
      last_t_s = sample.t_s;
      ++count;
      return true;
    }
    std::int64_t announced = 0;
    std::int64_t count = 0;
    double last_t_s = -1.0;
    bool in_order = true;
  } sink;
  const auto streamed = plan_transfer(request, {}, sink);
  ASSERT_TRUE(streamed.ok()) << streamed.error().message;
  EXPECT_GT(sink.count, kMaxHistorySamples);
  EXPECT_EQ(sink.count, sink.announced);
  EXPECT_TRUE(sink.in_order);
}

}  // namespace
}  // namespace apsis

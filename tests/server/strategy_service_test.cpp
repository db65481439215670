// Issue 8's service parts with fake planners: the strategy and time limit converted both ways,
// INFEASIBLE / TARGET_MISSED mapped to FAILED_PRECONDITION with a PreconditionFailure, and the
// TradePropellantAgainstTime stream (limits, reference, bounds, per-point failures, deadline).

#include <grpcpp/support/error_details.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "apsis/server/conversion.hpp"
#include "apsis/server/status.hpp"
#include "apsis/server/trade.hpp"
#include "apsis/server/validation.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "test_support.hpp"

namespace apsis::server::testing {
namespace {

using std::chrono::milliseconds;

ServiceOptions with_planner(Planner planner) {
  ServiceOptions options;
  options.planner = std::move(planner);
  options.served_by = "test-instance";
  return options;
}

google::rpc::PreconditionFailure precondition_failure(const grpc::Status& status) {
  google::rpc::Status details;
  google::rpc::PreconditionFailure failure;
  if (!grpc::ExtractErrorDetails(status, &details).ok()) return failure;
  for (const auto& any : details.details()) {
    if (any.UnpackTo(&failure)) return failure;
  }
  return failure;
}

// ---- conversion ----

TEST(StrategyConversion, EveryStrategyRoundTripsAndUnspecifiedIsThePapers) {
  for (const Strategy s :
       {Strategy::kSpencerCulp, Strategy::kMinimumTime, Strategy::kMinimumPropellant}) {
    EXPECT_EQ(to_core(to_proto(s)), s) << to_string(s);
    EXPECT_NE(to_proto(s), v1::STRATEGY_UNSPECIFIED);
  }
  EXPECT_EQ(to_core(v1::STRATEGY_UNSPECIFIED), Strategy::kSpencerCulp);
  EXPECT_EQ(to_proto(Strategy::kSpencerCulp), v1::STRATEGY_SPENCER_CULP);
}

TEST(StrategyConversion, PlanAndSweepRequestsCarryStrategyAndTimeLimitZeroMeaningNone) {
  v1::PlanTransferRequest plan = paper_plan_request(1.0);
  EXPECT_EQ(to_core(plan).strategy, Strategy::kSpencerCulp);
  EXPECT_FALSE(to_core(plan).max_transfer_time_s.has_value());
  plan.set_strategy(v1::STRATEGY_MINIMUM_PROPELLANT);
  plan.set_max_transfer_time_s(86400.0);
  EXPECT_EQ(to_core(plan).strategy, Strategy::kMinimumPropellant);
  EXPECT_EQ(to_core(plan).max_transfer_time_s, 86400.0);

  v1::SweepThrustLevelsRequest sweep;
  sweep.set_strategy(v1::STRATEGY_MINIMUM_TIME);
  sweep.set_max_transfer_time_s(5e5);
  EXPECT_EQ(to_core_base(sweep).strategy, Strategy::kMinimumTime);
  EXPECT_EQ(to_core_base(sweep).max_transfer_time_s, 5e5);
}

TEST(StrategyConversion, PlanResponseCarriesStrategyBoundsSpiralAndTheNewArcKinds) {
  TransferPlan plan;
  plan.strategy = Strategy::kMinimumTime;
  plan.bounds = TransferBounds{4121.5, 5636.5, 5784.9, 12.5};
  plan.effective_delta_v.spiral_mps = 5700.0;
  plan.effective_delta_v.total_mps = 5700.0;
  Arc spiral;
  spiral.kind = ArcKind::kSpiral;
  spiral.phase = Phase::kSpiral;
  Arc combined;
  combined.kind = ArcKind::kCombined;
  combined.phase = Phase::kRecircularization;
  plan.arcs = {spiral, combined};
  v1::PlanTransferResponse out;
  to_proto(plan, "me", &out);
  EXPECT_EQ(out.strategy(), v1::STRATEGY_MINIMUM_TIME);
  EXPECT_EQ(out.bounds().impulsive_optimum_mps(), 4121.5);
  EXPECT_EQ(out.bounds().low_thrust_limit_mps(), 5636.5);
  EXPECT_EQ(out.bounds().edelbaum_mps(), 5784.9);
  EXPECT_EQ(out.bounds().gap_to_impulsive_optimum_percent(), 12.5);
  EXPECT_EQ(out.effective_delta_v().spiral_mps(), 5700.0);
  ASSERT_EQ(out.arcs_size(), 2);
  EXPECT_EQ(out.arcs(0).kind(), v1::ARC_KIND_SPIRAL);
  EXPECT_EQ(out.arcs(0).phase(), v1::PHASE_SPIRAL);
  EXPECT_EQ(out.arcs(1).kind(), v1::ARC_KIND_COMBINED);
}

TEST(StrategyConversion, GivenStrategyAndLimitReachTheCoreThroughTheService) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  v1::PlanTransferRequest request = paper_plan_request(1.0);
  request.set_strategy(v1::STRATEGY_MINIMUM_PROPELLANT);
  request.set_max_transfer_time_s(40000.0);
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  ASSERT_TRUE(t.stub->PlanTransfer(&context, request, &response).ok());
  ASSERT_EQ(planner.requests().size(), 1u);
  EXPECT_EQ(planner.requests()[0].strategy, Strategy::kMinimumPropellant);
  EXPECT_EQ(planner.requests()[0].max_transfer_time_s, 40000.0);
}

// ---- status mapping ----

TEST(StatusMapping, InfeasibleIsFailedPreconditionNamingTheFieldWithTheMessageKept) {
  const Error error{ErrorCode::kInfeasible,
                    "max_transfer_time_s 1000 s is below the minimum transfer time 21000 s",
                    {{"max_transfer_time_s", "below the minimum transfer time 21000 s"}}};
  const grpc::Status status = to_grpc_status(error);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(status.error_message(), error.message);
  const auto failure = precondition_failure(status);
  ASSERT_EQ(failure.violations_size(), 1);
  EXPECT_EQ(failure.violations(0).type(), "INFEASIBLE");
  EXPECT_EQ(failure.violations(0).subject(), "max_transfer_time_s");
}

TEST(StatusMapping, TargetMissedIsFailedPreconditionOfItsOwnType) {
  const grpc::Status named = to_grpc_status(
      Error{ErrorCode::kTargetMissed, "ended 3 km off", {{"target_orbit.radius_km", "3 km off"}}});
  EXPECT_EQ(named.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(named.error_message(), "ended 3 km off");
  ASSERT_EQ(precondition_failure(named).violations_size(), 1);
  EXPECT_EQ(precondition_failure(named).violations(0).type(), "TARGET_MISSED");
  EXPECT_EQ(precondition_failure(named).violations(0).subject(), "target_orbit.radius_km");

  const grpc::Status unnamed = to_grpc_status(Error{ErrorCode::kTargetMissed, "off", {}});
  ASSERT_EQ(precondition_failure(unnamed).violations_size(), 1);
  EXPECT_EQ(precondition_failure(unnamed).violations(0).subject(),
            "apsis.v1.TransferPlannerService");
}

TEST(StatusMapping, InfeasibleFromThePlannerReachesTheClient) {
  TestServer t(with_planner([](const TransferRequest&, const CancelCheck&) {
    return Expected<TransferPlan>(Error{ErrorCode::kInfeasible,
                                        "cannot spiral: thrust above local gravity",
                                        {{"thrust_to_mass_n_per_kg", "above local gravity"}}});
  }));
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  const grpc::Status status = t.stub->PlanTransfer(&context, paper_plan_request(1e5), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("cannot spiral"), std::string::npos);
  const auto failure = precondition_failure(status);
  ASSERT_EQ(failure.violations_size(), 1);
  EXPECT_EQ(failure.violations(0).subject(), "thrust_to_mass_n_per_kg");
}

// ---- the trade ----

constexpr double kReferenceTimeS = 1000.0;
constexpr double kMinimumTimeS = 800.0;
// The fake's minimum propellant without a limit: as under this one.
constexpr double kUnlimitedLimitS = 1e9;
constexpr double kUnlimitedTimeS = 0.9 * kUnlimitedLimitS;

// Paper's strategy: 5000 m/s in 1000 s. Minimum time: 6000 m/s in 800 s (or infeasible).
// Minimum propellant under a limit L: 4000 + 1e6 / L m/s in 0.9 L; infeasible below 850 s.
class TradePlanner {
 public:
  explicit TradePlanner(bool minimum_time_feasible = true)
      : minimum_time_feasible_(minimum_time_feasible) {}

  Planner planner() {
    return [this](const TransferRequest& r, const CancelCheck&) -> Expected<TransferPlan> {
      {
        std::lock_guard lock(mutex_);
        requests_.push_back(r);
      }
      TransferPlan plan;
      plan.strategy = r.strategy;
      plan.bounds = TransferBounds{4100.0, 5600.0, 5800.0, 0.0};
      switch (r.strategy) {
        case Strategy::kSpencerCulp:
          plan.effective_delta_v.total_mps = 5000.0;
          plan.transfer_time_s = kReferenceTimeS;
          break;
        case Strategy::kMinimumTime:
          if (!minimum_time_feasible_) {
            return Error{ErrorCode::kInfeasible,
                         "cannot spiral",
                         {{"thrust_to_mass_n_per_kg", "thrust above local gravity"}}};
          }
          plan.effective_delta_v.total_mps = 6000.0;
          plan.transfer_time_s = kMinimumTimeS;
          break;
        case Strategy::kMinimumPropellant: {
          const double limit_s = r.max_transfer_time_s.value_or(kUnlimitedLimitS);
          if (limit_s < 850.0) {
            return Error{ErrorCode::kInfeasible,
                         "max_transfer_time_s is below the minimum transfer time 850 s",
                         {{"max_transfer_time_s", "below 850 s"}}};
          }
          plan.effective_delta_v.total_mps = 4000.0 + 1e6 / limit_s;
          plan.transfer_time_s = 0.9 * limit_s;
          break;
        }
      }
      plan.bounds->gap_to_impulsive_optimum_percent =
          (plan.effective_delta_v.total_mps - 4100.0) / 4100.0 * 100.0;
      return plan;
    };
  }
  std::vector<TransferRequest> requests() const {
    std::lock_guard lock(mutex_);
    return requests_;
  }

 private:
  bool minimum_time_feasible_;
  mutable std::mutex mutex_;
  std::vector<TransferRequest> requests_;
};

std::vector<v1::TradePropellantAgainstTimeResponse> trade(
    TestServer& t, const v1::TradePropellantAgainstTimeRequest& request, grpc::Status* status) {
  grpc::ClientContext context;
  auto reader = t.stub->TradePropellantAgainstTime(&context, request);
  std::vector<v1::TradePropellantAgainstTimeResponse> out;
  v1::TradePropellantAgainstTimeResponse point;
  while (reader->Read(&point)) out.push_back(point);
  *status = reader->Finish();
  return out;
}

v1::TradePropellantAgainstTimeRequest trade_request(std::vector<double> limits = {}) {
  v1::TradePropellantAgainstTimeRequest request;
  request.set_thrust_to_mass_n_per_kg(1.0);
  for (const double l : limits) request.add_max_transfer_time_s(l);
  return request;
}

TEST(TradeLimits, DefaultLimitsAreTheShortestTimeTimesTheFactors) {
  EXPECT_EQ(default_trade_limits(100.0),
            (std::vector<double>{100.0, 125.0, 150.0, 200.0, 300.0, 500.0}));
  // The plan without a limit, beyond the factors, ends the curve, after two limits spaced
  // geometrically from the factors' last (4000 = 500 × 2³: 1000 and 2000).
  const std::vector<double> extended = default_trade_limits(100.0, 4000.0);
  ASSERT_EQ(extended.size(), std::size(kTradeLimitFactors) + kTradeLimitsToUnlimited + 1);
  EXPECT_EQ(std::vector<double>(extended.begin(), extended.begin() + 6), default_trade_limits(100.0));
  EXPECT_DOUBLE_EQ(extended[6], 1000.0);
  EXPECT_DOUBLE_EQ(extended[7], 2000.0);
  EXPECT_EQ(extended[8], 4000.0);
  EXPECT_EQ(default_trade_limits(100.0, 400.0), default_trade_limits(100.0))
      << "within them it adds no limit";
  TransferPlan fast, slow;
  fast.transfer_time_s = 10.0;
  slow.transfer_time_s = 30.0;
  EXPECT_EQ(shortest_transfer_time_s(&slow, {&fast}), 30.0) << "minimum time wins when given";
  EXPECT_EQ(shortest_transfer_time_s(nullptr, {&slow, nullptr, &fast}), 10.0);
  EXPECT_FALSE(shortest_transfer_time_s(nullptr, {nullptr}).has_value());
}

TEST(Trade, DefaultLimitsStartAtTheMinimumTimeAndTheFirstPointCarriesReferenceAndBounds) {
  TradePlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::Status status;
  const auto points = trade(t, trade_request(), &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  // The factors' limits, two on the way, then the fake's plan without a limit (0.9e9 s).
  const std::vector<double> limits = default_trade_limits(kMinimumTimeS, kUnlimitedTimeS);
  const std::size_t factors = std::size(kTradeLimitFactors);
  const std::size_t solved = limits.size() - 1;
  ASSERT_EQ(points.size(), limits.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(points[i].point_index(), static_cast<int>(i));
    EXPECT_DOUBLE_EQ(points[i].max_transfer_time_s(), limits[i]);
    if (i < factors) {
      EXPECT_DOUBLE_EQ(points[i].max_transfer_time_s(), kMinimumTimeS * kTradeLimitFactors[i]);
    }
    EXPECT_EQ(points[i].has_reference(), i == 0);
    EXPECT_EQ(points[i].has_bounds(), i == 0);
  }
  EXPECT_EQ(limits.back(), kUnlimitedTimeS);
  ASSERT_TRUE(points.back().has_plan());
  EXPECT_DOUBLE_EQ(points.back().plan().transfer_time_s(), kUnlimitedTimeS);
  EXPECT_DOUBLE_EQ(points.back().plan().effective_delta_v().total_mps(),
                   4000.0 + 1e6 / kUnlimitedLimitS);
  // 800 s is below the fake's 850 s: the point says why, the stream goes on.
  ASSERT_TRUE(points[0].has_failure());
  EXPECT_EQ(points[0].failure().type(), "INFEASIBLE");
  EXPECT_EQ(points[0].failure().subject(), "max_transfer_time_s");
  EXPECT_NE(points[0].failure().message().find("850 s"), std::string::npos);
  for (std::size_t i = 1; i < solved; ++i) {
    ASSERT_TRUE(points[i].has_plan()) << i;
    const double limit_s = points[i].max_transfer_time_s();
    EXPECT_DOUBLE_EQ(points[i].plan().effective_delta_v().total_mps(), 4000.0 + 1e6 / limit_s);
    EXPECT_DOUBLE_EQ(points[i].plan().transfer_time_s(), 0.9 * limit_s);
    EXPECT_EQ(points[i].plan().strategy(), v1::STRATEGY_MINIMUM_PROPELLANT);
  }
  EXPECT_EQ(points[0].reference().strategy(), v1::STRATEGY_SPENCER_CULP);
  EXPECT_EQ(points[0].reference().effective_delta_v().total_mps(), 5000.0);
  EXPECT_EQ(points[0].bounds().impulsive_optimum_mps(), 4100.0);
  EXPECT_EQ(points[0].bounds().low_thrust_limit_mps(), 5600.0);
  EXPECT_DOUBLE_EQ(points[0].bounds().gap_to_impulsive_optimum_percent(),
                   (5000.0 - 4100.0) / 4100.0 * 100.0);

  // The planner saw the paper's strategy, minimum time and minimum propellant without a limit,
  // then minimum propellant once per limit but the last (the plan without one).
  int reference = 0, minimum_time = 0, minimum_propellant = 0, unlimited = 0;
  for (const TransferRequest& r : planner.requests()) {
    switch (r.strategy) {
      case Strategy::kSpencerCulp:
        ++reference;
        EXPECT_FALSE(r.max_transfer_time_s.has_value());
        break;
      case Strategy::kMinimumTime:
        ++minimum_time;
        EXPECT_FALSE(r.max_transfer_time_s.has_value());
        break;
      case Strategy::kMinimumPropellant:
        ++(r.max_transfer_time_s ? minimum_propellant : unlimited);
        break;
    }
    EXPECT_EQ(r.thrust_to_mass_n_per_kg, 1.0);
  }
  EXPECT_EQ(reference, 1);
  EXPECT_EQ(minimum_time, 1);
  EXPECT_EQ(unlimited, 1);
  EXPECT_EQ(minimum_propellant, static_cast<int>(solved));
}

TEST(Trade, ThePlanWithoutALimitIsEveryLongerPointWhereItIsTheCheapest) {
  // Minimum propellant: 4500 m/s in 1000 s under any limit from 1000 s, 4200 m/s in 1500 s
  // without one, which is within the factors' limits (800 s × 5).
  TestServer t(with_planner([](const TransferRequest& r, const CancelCheck&) {
    TransferPlan plan = fake_plan(r);
    if (r.strategy == Strategy::kMinimumTime) plan.transfer_time_s = kMinimumTimeS;
    if (r.strategy == Strategy::kMinimumPropellant) {
      if (r.max_transfer_time_s && *r.max_transfer_time_s < 1000.0) {
        return Expected<TransferPlan>(Error{ErrorCode::kInfeasible, "below 1000 s",
                                            {{"max_transfer_time_s", "below 1000 s"}}});
      }
      plan.effective_delta_v.total_mps = r.max_transfer_time_s ? 4500.0 : 4200.0;
      plan.transfer_time_s = r.max_transfer_time_s ? 1000.0 : 1500.0;
    }
    return Expected<TransferPlan>(plan);
  }));
  grpc::Status status;
  const auto points = trade(t, trade_request(), &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(points.size(), std::size(kTradeLimitFactors)) << "1500 s is within 5 × 800 s";
  for (const auto& point : points) {
    const double limit_s = point.max_transfer_time_s();
    if (limit_s < 1000.0) {
      EXPECT_TRUE(point.has_failure()) << limit_s;
      continue;
    }
    ASSERT_TRUE(point.has_plan()) << limit_s;
    EXPECT_EQ(point.plan().effective_delta_v().total_mps(), limit_s >= 1500.0 ? 4200.0 : 4500.0)
        << limit_s;
  }
}

TEST(Trade, WhereMinimumTimeIsInfeasibleTheLimitsStartAtThePapersTime) {
  TradePlanner planner(/*minimum_time_feasible=*/false);
  TestServer t(with_planner(planner.planner()));
  grpc::Status status;
  const auto points = trade(t, trade_request(), &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_FALSE(points.empty());
  EXPECT_DOUBLE_EQ(points[0].max_transfer_time_s(), kReferenceTimeS);
  ASSERT_TRUE(points[0].has_plan());
}

TEST(Trade, GivenLimitsAreAnsweredInAscendingOrderWithoutMinimumTime) {
  TradePlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::Status status;
  const auto points = trade(t, trade_request({3000.0, 1000.0, 2000.0}), &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0].max_transfer_time_s(), 1000.0);
  EXPECT_EQ(points[1].max_transfer_time_s(), 2000.0);
  EXPECT_EQ(points[2].max_transfer_time_s(), 3000.0);
  for (const TransferRequest& r : planner.requests()) {
    EXPECT_NE(r.strategy, Strategy::kMinimumTime);
  }
}

TEST(Trade, AFailureThatIsNotAPointsEndsTheStreamNamingTheLimit) {
  TestServer t(with_planner([](const TransferRequest& r, const CancelCheck&) {
    if (r.strategy == Strategy::kMinimumPropellant && r.max_transfer_time_s == 2000.0) {
      return Expected<TransferPlan>(Error{ErrorCode::kBudgetExceeded, "too many arcs", {}});
    }
    return Expected<TransferPlan>(fake_plan(r));
  }));
  grpc::Status status;
  const auto points = trade(t, trade_request({1000.0, 2000.0, 3000.0}), &status);
  EXPECT_LE(points.size(), 1u);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_NE(status.error_message().find("max_transfer_time_s[1]"), std::string::npos)
      << status.error_message();
}

TEST(Trade, AFailedReferenceIsReportedInTheFirstPoint) {
  TestServer t(with_planner([](const TransferRequest& r, const CancelCheck&) {
    if (r.strategy == Strategy::kSpencerCulp) {
      return Expected<TransferPlan>(Error{ErrorCode::kNotConverged, "no root", {}});
    }
    return Expected<TransferPlan>(fake_plan(r));
  }));
  grpc::Status status;
  const auto points = trade(t, trade_request({1000.0}), &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(points.size(), 1u);
  EXPECT_FALSE(points[0].has_reference());
  EXPECT_EQ(points[0].reference_failure().type(), "NOT_CONVERGED");
  EXPECT_TRUE(points[0].has_plan());
}

TEST(TradeValidation, BadLimitsAreNamedWithTheirIndexAndNothingIsComputed) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::Status status;
  trade(t, trade_request({1000.0, -1.0, std::numeric_limits<double>::quiet_NaN(), 0.0}), &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status),
            (std::vector<std::string>{"max_transfer_time_s[1]", "max_transfer_time_s[2]",
                                      "max_transfer_time_s[3]"}));
  EXPECT_TRUE(planner.requests().empty());
}

TEST(TradeValidation, ThrustIsRequiredAndTooManyLimitsAreRejected) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::Status status;
  v1::TradePropellantAgainstTimeRequest request = trade_request();
  request.clear_thrust_to_mass_n_per_kg();
  trade(t, request, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status), std::vector<std::string>{"thrust_to_mass_n_per_kg"});

  request = trade_request(std::vector<double>(kMaxTradePoints + 1, 1000.0));
  trade(t, request, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status), std::vector<std::string>{"max_transfer_time_s"});
  EXPECT_TRUE(planner.requests().empty());
}

TEST(TradeDeadline, EveryComputationStopsPromptlyAfterTheDeadline) {
  HoldingPlanner planner;
  ServiceOptions options = with_planner(planner.planner());
  options.sweep_threads = 2;
  TestServer t(std::move(options));
  grpc::ClientContext context;
  const auto steady_deadline = Clock::now() + milliseconds(200);
  context.set_deadline(std::chrono::system_clock::now() + milliseconds(200));
  auto reader = t.stub->TradePropellantAgainstTime(&context, trade_request());
  v1::TradePropellantAgainstTimeResponse point;
  EXPECT_FALSE(reader->Read(&point));
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  ASSERT_TRUE(planner.wait_all_exited(2));
  // The reference and minimum time; minimum propellant without a limit, third on two threads,
  // never starts.
  EXPECT_EQ(planner.stopped_by_cancel(), 2);
  EXPECT_LT(planner.last_exit() - steady_deadline, milliseconds(500));
  // Not asserted here: computations_in_flight() == 0. The client's DEADLINE_EXCEEDED comes from
  // its own timer, so the handler may still be returning (and releasing its slot) at this point.
}

}  // namespace
}  // namespace apsis::server::testing

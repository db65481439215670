// libFuzzer target: request bytes -> parse -> the service's validation -> core's planner, as a
// PlanTransfer call does it. Any crash, sanitizer report, hang or broken invariant is a finding.
//   scripts/fuzz.sh [seconds]   (builds with clang-16, runs on tests/fuzz/corpus/plan_request)
//
// The planner's work per input is bounded by its own stop signal (kMaxCancelPolls polls, i.e.
// at most 16 integrator steps each), so a slow valid request is a quick kCancelled here, as
// a deadline makes it in the service.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/server/conversion.hpp"
#include "apsis/server/status.hpp"
#include "apsis/server/validation.hpp"
#include "apsis/transfer.hpp"
#include "apsis/v1/transfer_planner.pb.h"

namespace {

constexpr int kMaxCancelPolls = 400;
// Slack of the lower-bound invariant: the plan's Δv is a sum over arcs of c·ln(η0/η1), each to
// the integrator's relative tolerance (1e-11 by default); 1e-7 covers any request's tolerance.
constexpr double kBoundRelativeSlack = 1e-7;

[[noreturn]] void finding(const char* what, const apsis::v1::PlanTransferRequest& request) {
  std::fprintf(stderr, "invariant broken: %s\nrequest: %s\n", what,
               request.ShortDebugString().c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  apsis::v1::PlanTransferRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  const auto violations = apsis::server::validate_plan(request);
  if (!violations.empty()) {
    for (const auto& v : violations) {
      if (v.field.empty() || v.description.empty()) finding("a violation without a field", request);
    }
    // What the client would get: INVALID_ARGUMENT naming the fields.
    if (apsis::server::invalid_argument_status(violations).error_code() !=
        grpc::StatusCode::INVALID_ARGUMENT) {
      finding("violations not INVALID_ARGUMENT", request);
    }
    return 0;
  }
  const apsis::TransferRequest core = apsis::server::to_core(request);
  int polls = 0;
  const auto plan = apsis::plan_transfer(core, [&polls] { return ++polls > kMaxCancelPolls; });
  if (!plan) {
    const apsis::Error& error = plan.error();
    if (error.message.empty()) finding("an error without a message", request);
    if (error.code == apsis::ErrorCode::kInvalidArgument) {
      finding("core rejected what the service validated", request);
    }
    if (apsis::server::to_grpc_status(error).error_code() == grpc::StatusCode::INTERNAL) {
      finding("a planner error mapped to INTERNAL", request);
    }
    return 0;
  }
  const double dv = plan->effective_delta_v.total_mps;
  if (!std::isfinite(dv) || dv < 0.0 || !std::isfinite(plan->transfer_time_s) ||
      plan->transfer_time_s < 0.0) {
    finding("a non-finite or negative Δv or time", request);
  }
  // No continuous-thrust transfer beats the impulsive optimum between the same orbits, less what
  // the plan may leave undone: the accepted final orbit is within e ≤ tolerance, a within
  // kTargetSemiMajorAxisMargin and i within kTargetInclinationToleranceDeg of the target, and
  // finishing it exactly costs at most v_T·(e + δa/a + δi) impulsively (each small correction
  // costs less than v_T times the element change).
  const double v_target_mps =
      std::sqrt(apsis::kMuEarthKm3PerS2 / core.target_orbit.radius_km) * 1000.0;
  const double undone_mps =
      v_target_mps * (core.final_eccentricity_tolerance + apsis::kTargetSemiMajorAxisMargin +
                      apsis::kTargetInclinationToleranceDeg * apsis::kRadPerDeg);
  // (The bound is that of circular orbits: none is checked from an elliptical start.)
  const double bound = core.initial_elliptical_orbit
                           ? 0.0
                           : apsis::impulsive_optimum(core.initial_orbit, core.target_orbit).delta_v_mps;
  if (dv < (bound - undone_mps) * (1.0 - kBoundRelativeSlack)) {
    finding("Δv below the impulsive optimum", request);
  }
  if (plan->final_mass_ratio <= 0.0 || plan->final_mass_ratio > 1.0) {
    finding("a final mass ratio outside (0, 1]", request);
  }
  return 0;
}

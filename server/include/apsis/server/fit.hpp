#pragma once

// FitControlHistory: validation of its request and conversion of core's fits and replay
// (apsis/guidance.hpp) to apsis.v1. The handler itself is TransferPlannerServiceImpl's.

#include <optional>
#include <vector>

#include "apsis/error.hpp"
#include "apsis/guidance.hpp"
#include "apsis/guidance_flight.hpp"
#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::server {

// The sampling step of the fitted histories when transfer.history_step_s is 0: 1 s, or longer
// when a 1 s step could exceed the history cap. Derivation: the plan's transfer time is at
// least min_transfer_time_s() and, with its coasts and plane change, measured at most about
// 2.5 times that over the paper's levels; a step of kFitHistoryMarginFactor × that bound over
// the cap keeps the history under it.
inline constexpr double kDefaultFitHistoryStepS = 1.0;
inline constexpr double kFitHistoryMarginFactor = 4.0;
double default_fit_history_step_s(const TransferRequest& request);

// The core request of a fit: the transfer's, with the history step defaulted as above.
// Requires a request that passes validate_fit_request().
TransferRequest fit_transfer_request(const v1::FitControlHistoryRequest& request);

// Core's fit options per phase for the request (the selected phases only).
TransferFitOptions fit_options(const v1::FitControlHistoryRequest& request);

// Every violation of a FitControlHistory request (empty = valid). The transfer's are named
// "transfer.<field>"; counts and tolerances "coefficients" / "max_residual".
std::vector<FieldViolation> validate_fit_request(const v1::FitControlHistoryRequest& request);

// A core fit/replay error with its per-phase field names ("plane_change.coefficients") mapped
// onto the request's ("coefficients").
Error map_fit_error(Error error);

// Fills `out` from core's fits (and the replay, when given).
void to_proto(const std::vector<ArcFit>& fits, const TransferPlan& plan,
              const std::optional<ReplayResult>& replay, bool include_samples,
              v1::FitControlHistoryResponse* out);

// The request's perturbation (absent: nominal). Requires a validated request.
Perturbation perturbation_of(const v1::FitControlHistoryRequest& request);

// The tracked replay's landing and counts.
void to_proto(const GuidedFlight& flight, const Landing& landing, v1::TrackedReplay* out);

// The landing FitControlHistoryRequest.find_smallest_uplink searches for: issue 12's 0.01 deg in
// i, 1e-3 in e and 0.1 % in a (core's LandingTolerance defaults), and a cost near the fitted
// set's own flight under the same errors: at most 1 % more Δv and 5 % more time (of the plan's).
// A count too small can still reach the orbit by a long detour (measured at 1 N/kg: a 1-term
// first burn lands 179 % late); the bounds refuse those and keep the truncation's small cost
// (the 5-term first burn that passes costs +0.05 % Δv and −2.0 % time).
inline constexpr double kUplinkDeltaVRelative = 0.01;
inline constexpr double kUplinkTransferTimeRelative = 0.05;
inline constexpr LandingTolerance kSmallestUplinkLanding{0.01, 1e-3, 1e-3, kUplinkDeltaVRelative,
                                                         kUplinkTransferTimeRelative};

// Appends the smallest uplink, one UplinkArc per arc, to out->smallest_uplink.
void to_proto(const std::vector<UplinkArc>& uplink, v1::FitControlHistoryResponse* out);

}  // namespace apsis::server

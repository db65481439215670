#pragma once

// Validation of apsis.v1 requests before any work: core's validate() for every physical input
// (its field names are already the proto's dotted paths), plus what only the service sees (an
// enum value it does not know, a time limit's 0 = no limit) and its own limits.

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <cstdint>
#include <string>
#include <vector>

#include "apsis/error.hpp"
#include "apsis/transfer.hpp"
#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::server {

// Most thrust levels one SweepThrustLevels call may ask for.
inline constexpr int kMaxThrustLevelsPerSweep = 64;
// Most transfer-time limits one TradePropellantAgainstTime call may ask for.
inline constexpr int kMaxTradePoints = 64;
// Most history samples one plan may carry (core's limit).
inline constexpr std::int64_t kMaxHistorySamplesPerPlan = kMaxHistorySamples;

// A lower bound on the transfer time of any plan for `request`, for rejecting history steps
// that would give more samples than allowed before computing anything. Derivation: the
// effective delta-v of any transfer between the two circles is at least the least impulsive
// coplanar cost, min(Hohmann, bi-parabolic); burning delta-v at constant thrust and exhaust
// speed c from T/m0 = a0 takes (c/a0)(1 - exp(-dv/c)) of burn time, which is no more than
// the transfer time. Requires a request that passes validate().
double min_transfer_time_s(const TransferRequest& request);

// Fields of `message` (and of every message inside it but `skip`) that arrived with a wire type
// their declaration does not have: the parser keeps such a value as an unknown field and the
// request would silently be read as if the field were unset. Named "prefix" + dotted path.
// (Unknown field numbers are not violations: newer clients may send fields this server does
// not know.)
std::vector<FieldViolation> wire_type_violations(
    const google::protobuf::Message& message, const std::string& prefix = "",
    const google::protobuf::FieldDescriptor* skip = nullptr);

// Every violation in a PlanTransfer request (empty = valid).
std::vector<FieldViolation> validate_plan(const v1::PlanTransferRequest& request);

// Every violation in a SweepThrustLevels request (empty = valid). A bad level is named with
// its index, e.g. "thrust_to_mass_n_per_kg[3]".
std::vector<FieldViolation> validate_sweep(const v1::SweepThrustLevelsRequest& request);

// Every violation in a TradePropellantAgainstTime request (empty = valid). A bad limit is
// named with its index, e.g. "max_transfer_time_s[2]".
std::vector<FieldViolation> validate_trade(const v1::TradePropellantAgainstTimeRequest& request);

}  // namespace apsis::server

#pragma once

// Validation of apsis.v1 requests before any work: core's validate() for every physical input
// (its field names are already the proto's dotted paths), plus what only the service sees (an
// enum value it does not know, a time limit's 0 = no limit) and its own limits.

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <cstddef>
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
// Most samples one StreamTrajectory call may stream (core's limit for a history never held
// whole).
inline constexpr std::int64_t kMaxStreamedHistorySamplesPerCall = kMaxStreamedHistorySamples;

// Most history samples a unary PlanTransfer response may carry inline, so the response stays
// under gRPC's default 4 MB receive limit: a HistorySample encodes to at most 150 bytes
// (measured 125 on average at 1e-3 N/kg), so 20000 samples are at most 3.0 MB, leaving 1 MB for
// the arcs (~210 bytes each). Longer histories: StreamTrajectory.
inline constexpr std::int64_t kMaxInlineHistorySamples = 20000;
// What the unary response as a whole may encode to, checked once it is built (the arcs, or a
// plan longer than the bound min_transfer_time_s() gives, can still make it too large): below
// gRPC's default 4194304-byte limit with room for the transport's framing.
inline constexpr std::size_t kMaxInlineResponseBytes = 4000000;

// Most samples per StreamTrajectory response, and the default. A TrajectorySample encodes to
// at most 256 bytes (all fields set, an epoch label of 26 characters), so a chunk is at most
// 8192 x 256 B = 2 MiB.
inline constexpr int kMaxSamplesPerChunk = 8192;
inline constexpr int kDefaultSamplesPerChunk = 1024;
inline constexpr std::size_t kMaxTrajectorySampleBytes = 256;

// Largest ExportTrajectory text (the GMAT script and its thrust history together): above it,
// OUT_OF_RANGE with the figure. 64 MiB holds an OEM of ~500000 states.
inline constexpr std::size_t kMaxExportTextBytes = std::size_t{64} << 20;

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

// validate_plan() and what only the unary PlanTransfer needs: a history step whose history
// could not come back inline (more than kMaxInlineHistorySamples) is named "history_step_s",
// pointing to StreamTrajectory.
std::vector<FieldViolation> validate_plan_transfer(const v1::PlanTransferRequest& request);
// The violation of a unary response that turned out too large to send (`samples` history
// samples, `bytes` encoded): "history_step_s", pointing to StreamTrajectory.
FieldViolation inline_history_too_large(std::size_t samples, std::size_t bytes);

// Every violation in a StreamTrajectory request (empty = valid): the transfer's named
// "transfer.<field>" (transfer.history_step_s is required), max_samples_per_chunk.
std::vector<FieldViolation> validate_stream(const v1::StreamTrajectoryRequest& request);

// Every violation in an ExportTrajectory request (empty = valid): the transfer's named
// "transfer.<field>" (transfer.history_step_s is required), format, object_name, object_id,
// thrust_history_file_name.
std::vector<FieldViolation> validate_export(const v1::ExportTrajectoryRequest& request);

// Every violation in a SweepThrustLevels request (empty = valid). A bad level is named with
// its index, e.g. "thrust_to_mass_n_per_kg[3]".
std::vector<FieldViolation> validate_sweep(const v1::SweepThrustLevelsRequest& request);

// Every violation in a TradePropellantAgainstTime request (empty = valid). A bad limit is
// named with its index, e.g. "max_transfer_time_s[2]".
std::vector<FieldViolation> validate_trade(const v1::TradePropellantAgainstTimeRequest& request);

}  // namespace apsis::server

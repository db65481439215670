// StreamTrajectory and ExportTrajectory with the real planner at 1 N/kg (a 6.1 h transfer that
// plans in milliseconds): every sample arrives in chunks bounded well under gRPC's default 4 MB
// limit, the states are core's to_cartesian of the plan's elements turned to the initial RAAN,
// the exports are core's writers' texts, and each bad input is named.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/frames.hpp"
#include "apsis/server/conversion.hpp"
#include "apsis/server/validation.hpp"
#include "apsis/transfer.hpp"
#include "test_support.hpp"

namespace apsis::server::testing {
namespace {

constexpr double kThrustNPerKg = 1.0;
constexpr double kRaanDeg = 30.0;

v1::PlanTransferRequest transfer_request(double history_step_s) {
  v1::PlanTransferRequest request = paper_plan_request(kThrustNPerKg);
  request.set_history_step_s(history_step_s);
  request.set_epoch("2026-03-20T12:00:00");
  request.set_time_system(v1::TIME_SYSTEM_UTC);
  request.set_initial_raan_deg(kRaanDeg);
  return request;
}

struct Streamed {
  grpc::Status status;
  std::vector<v1::StreamTrajectoryResponse> responses;
  std::size_t max_chunk_bytes = 0;
  std::size_t max_sample_bytes = 0;
};

// Reads the whole stream through a client with gRPC's default limits (TestServer's channel).
Streamed stream(TestServer& t, const v1::StreamTrajectoryRequest& request) {
  grpc::ClientContext context;
  auto reader = t.stub->StreamTrajectory(&context, request);
  Streamed out;
  v1::StreamTrajectoryResponse response;
  while (reader->Read(&response)) {
    out.max_chunk_bytes = std::max(out.max_chunk_bytes, response.ByteSizeLong());
    for (const v1::TrajectorySample& s : response.samples()) {
      out.max_sample_bytes = std::max(out.max_sample_bytes, s.ByteSizeLong());
    }
    out.responses.push_back(std::move(response));
    response.Clear();
  }
  out.status = reader->Finish();
  return out;
}

Vector3 to_eigen(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

TEST(TrajectoryService, StreamDeliversEverySampleInBoundedChunksAsCoreStates) {
  TestServer t(ServiceOptions{});
  v1::StreamTrajectoryRequest request;
  *request.mutable_transfer() = transfer_request(1.0);
  request.set_max_samples_per_chunk(kMaxSamplesPerChunk);
  request.set_include_epochs(true);
  const Streamed streamed = stream(t, request);
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();

  const TransferRequest core = to_core(request.transfer());
  const Expected<TransferPlan> plan = plan_transfer(core);
  ASSERT_TRUE(plan.ok());
  ASSERT_GE(streamed.responses.size(), 2u);
  EXPECT_TRUE(streamed.responses.front().has_plan());
  EXPECT_EQ(streamed.responses.front().samples_size(), 0);
  EXPECT_EQ(streamed.responses.front().plan().history_size(), 0);
  EXPECT_EQ(streamed.responses.front().total_sample_count(),
            static_cast<std::int64_t>(plan->history.size()));

  const Matrix3 to_raan = rotation_about_z(kRaanDeg * kRadPerDeg);
  std::size_t index = 0;
  double worst_position_km = 0.0;
  double worst_rtn = 0.0;
  for (std::size_t c = 1; c < streamed.responses.size(); ++c) {
    const v1::StreamTrajectoryResponse& chunk = streamed.responses[c];
    EXPECT_EQ(chunk.chunk_index(), static_cast<int>(c));
    EXPECT_EQ(chunk.first_sample_index(), static_cast<std::int64_t>(index));
    EXPECT_LE(chunk.samples_size(), kMaxSamplesPerChunk);
    for (const v1::TrajectorySample& s : chunk.samples()) {
      ASSERT_LT(index, plan->history.size());
      const HistorySample& expected = plan->history[index];
      EXPECT_EQ(s.time_s(), expected.t_s);
      const CartesianState state = to_cartesian(expected.elements);
      worst_position_km =
          std::max(worst_position_km, (to_eigen(s.position_km()) - to_raan * state.r_km).norm());
      EXPECT_LT((to_eigen(s.velocity_kmps()) - to_raan * state.v_kmps).norm(), 1e-9);
      EXPECT_EQ(s.thrusting(), expected.thrusting);
      if (expected.thrusting) {
        const Vector3 inertial = to_eigen(s.thrust_direction_inertial());
        EXPECT_NEAR(inertial.norm(), 1.0, 1e-12);
        // RTN of the streamed state (EME2000 turned to the RAAN) against the streamed vector.
        const CartesianState turned{to_eigen(s.position_km()), to_eigen(s.velocity_kmps())};
        worst_rtn = std::max(worst_rtn, (inertial_to_rtn(rtn_basis(turned), inertial) -
                                         to_eigen(s.thrust_direction_rtn()))
                                            .norm());
        EXPECT_NEAR(s.thrust_acceleration_kmps2(), kThrustNPerKg * 1e-3 / expected.mass_ratio,
                    1e-18);
      }
      EXPECT_EQ(s.mass_ratio(), expected.mass_ratio);
      EXPECT_EQ(s.arc_index(), expected.arc_index);
      EXPECT_EQ(s.epoch().size(), 26u) << s.epoch();
      ++index;
    }
  }
  EXPECT_EQ(index, plan->history.size());
  EXPECT_EQ(streamed.responses[1].samples(0).epoch(), "2026-03-20T12:00:00.000000");
  EXPECT_LT(worst_position_km, 1e-9);
  EXPECT_LT(worst_rtn, 1e-12);
  EXPECT_LE(streamed.max_sample_bytes, kMaxTrajectorySampleBytes);
  EXPECT_LE(streamed.max_chunk_bytes, kMaxSamplesPerChunk * (kMaxTrajectorySampleBytes + 4));
  std::printf(
      "[ figures ] %zu samples in %zu chunks; largest chunk %zu bytes, largest sample "
      "%zu bytes\n",
      index, streamed.responses.size() - 1, streamed.max_chunk_bytes, streamed.max_sample_bytes);
}

TEST(TrajectoryService, StreamCarriesTheLargestHistoryThroughTheDefaultLimit) {
  // 0.11 s over the 6.1 h transfer: ~200000 samples, core's history cap (kMaxHistorySamples),
  // about 40 MB in all, far beyond what one 4 MB message could carry.
  TestServer t(ServiceOptions{});
  v1::StreamTrajectoryRequest request;
  *request.mutable_transfer() = transfer_request(0.11);
  const Streamed streamed = stream(t, request);
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();
  std::int64_t samples = 0;
  for (const auto& r : streamed.responses) samples += r.samples_size();
  EXPECT_EQ(samples, streamed.responses.front().total_sample_count());
  EXPECT_GT(samples, 190000);
  EXPECT_LT(streamed.max_chunk_bytes, std::size_t{4} << 20);
  std::printf("[ figures ] %lld samples in %zu chunks of the default %d; largest chunk %zu bytes\n",
              static_cast<long long>(samples), streamed.responses.size() - 1,
              kDefaultSamplesPerChunk, streamed.max_chunk_bytes);
}

// Reads a stream without keeping it: the sample count, the chunks' continuity, the largest
// chunk (through TestServer's channel: gRPC's default 4 MB receive limit).
struct Counted {
  grpc::Status status;
  std::int64_t announced = 0;
  std::int64_t samples = 0;
  std::size_t chunks = 0;
  std::size_t max_chunk_bytes = 0;
  bool contiguous = true;
  bool in_time_order = true;
};

Counted count_stream(TestServer& t, const v1::StreamTrajectoryRequest& request) {
  grpc::ClientContext context;
  auto reader = t.stub->StreamTrajectory(&context, request);
  Counted out;
  v1::StreamTrajectoryResponse response;
  double last_t_s = -1.0;
  while (reader->Read(&response)) {
    out.max_chunk_bytes = std::max(out.max_chunk_bytes, response.ByteSizeLong());
    if (response.chunk_index() == 0) {
      out.announced = response.total_sample_count();
      continue;
    }
    ++out.chunks;
    out.contiguous = out.contiguous && response.first_sample_index() == out.samples;
    for (const v1::TrajectorySample& s : response.samples()) {
      out.in_time_order = out.in_time_order && s.time_s() > last_t_s;
      last_t_s = s.time_s();
    }
    out.samples += response.samples_size();
  }
  out.status = reader->Finish();
  return out;
}

// Issue 11: a history of a million samples reaches a client with the default 4 MB limit. The
// Ariane GTO to GEO at 1e-4 N/kg (averaged, ~237 days) sampled every 20 s: ~1,020,000 samples,
// five times what one plan may hold (kMaxHistorySamples), ~150 MB on the wire. The server never
// holds the history: it converts it into chunks as the planner computes it (its memory while
// streaming: bench/stream_memory_bench.cpp).
TEST(TrajectoryService, StreamsAMillionSamplesThroughTheDefaultLimit) {
  TestServer t(ServiceOptions{});
  v1::StreamTrajectoryRequest request;
  v1::PlanTransferRequest& transfer = *request.mutable_transfer();
  v1::EllipticalOrbit& gto = *transfer.mutable_initial_elliptical_orbit();
  gto.set_perigee_radius_km(6628.137);
  gto.set_apogee_radius_km(42164.137);
  gto.set_inclination_deg(6.0);
  gto.set_argument_of_perigee_deg(180.0);
  transfer.mutable_target_orbit()->set_radius_km(42164.0);
  transfer.set_strategy(v1::STRATEGY_MINIMUM_TIME);
  transfer.set_thrust_to_mass_n_per_kg(1e-4);
  transfer.set_specific_impulse_s(1500.0);
  transfer.set_final_eccentricity_tolerance(1e-3);
  transfer.set_history_step_s(20.0);
  request.set_max_samples_per_chunk(kMaxSamplesPerChunk);
  const Counted counted = count_stream(t, request);
  ASSERT_TRUE(counted.status.ok()) << counted.status.error_message();
  EXPECT_GT(counted.samples, 1000000);
  EXPECT_EQ(counted.samples, counted.announced);
  EXPECT_TRUE(counted.contiguous);
  EXPECT_TRUE(counted.in_time_order);
  EXPECT_LT(counted.max_chunk_bytes, std::size_t{4} << 20);
  std::printf("[ figures ] %lld samples in %zu chunks of %d; largest chunk %zu bytes\n",
              static_cast<long long>(counted.samples), counted.chunks, kMaxSamplesPerChunk,
              counted.max_chunk_bytes);
}

// A streaming planner of `total` samples that makes each only when the stream takes it (its
// sink), counting what it made and stopping when the sink or the call says so.
struct EndlessHistory {
  static constexpr std::int64_t kTotal = 20000000;
  std::atomic<std::int64_t> made{0};
  StreamingPlanner planner() {
    return [this](const TransferRequest& request, const CancelCheck& cancelled,
                  HistorySink& sink) -> Expected<TransferPlan> {
      TransferPlan plan = fake_plan(request);
      if (!sink.begin(plan, kTotal)) return Error{ErrorCode::kCancelled, "stopped", {}};
      HistorySample sample;
      sample.elements.a_km = 7000.0;
      for (std::int64_t i = 0; i < kTotal; ++i) {
        if (i % 1024 == 0 && cancelled && cancelled()) {
          return Error{ErrorCode::kCancelled, "stopped", {}};
        }
        sample.t_s = static_cast<double>(i);
        if (!sink.add(sample)) return Error{ErrorCode::kCancelled, "stopped", {}};
        made.fetch_add(1, std::memory_order_relaxed);
      }
      return plan;
    };
  }
};

// The server makes the history only as fast as the client takes it: a client that reads two
// chunks and cancels leaves the planner stopped a bounded number of chunks later (the queue's,
// the one being filled, and what gRPC's flow-control window lets the writer send ahead), far
// short of the 20 million samples announced. Work done is counted, not time.
TEST(TrajectoryService, AStreamMakesItsHistoryOnlyAsFastAsTheClientReads) {
  EndlessHistory history;
  ServiceOptions options;
  options.streaming_planner = history.planner();
  auto t = std::make_unique<TestServer>(std::move(options));
  v1::StreamTrajectoryRequest request;
  *request.mutable_transfer() = transfer_request(60.0);
  {
    grpc::ClientContext context;
    auto reader = t->stub->StreamTrajectory(&context, request);
    v1::StreamTrajectoryResponse response;
    int read = 0;
    while (read < 3 && reader->Read(&response)) ++read;  // the head and two chunks
    ASSERT_EQ(read, 3);
    EXPECT_EQ(response.samples_size(), kDefaultSamplesPerChunk);
    context.TryCancel();
    while (reader->Read(&response)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  t.reset();  // the server's shutdown waits for the handler, which joins the planner
  // Measured: 4 chunks of 1024 samples made (two read, the queue's two); the bound, 1 % of the
  // history, leaves room for any flow-control window gRPC grows before the cancel.
  EXPECT_LT(history.made.load(), EndlessHistory::kTotal / 100);
  std::printf("[ figures ] made %lld samples (%lld chunks) for a client that read 2 chunks\n",
              static_cast<long long>(history.made.load()),
              static_cast<long long>(history.made.load() / kDefaultSamplesPerChunk));
}

// A planner that throws, before its history or in the middle of it, ends the stream with
// INTERNAL (the handler sees the end of the chunks however the planner ends: it does not wait
// for a deadline that may never come).
TEST(TrajectoryService, APlannerThatThrowsEndsTheStreamWithInternal) {
  for (const bool after_begin : {false, true}) {
    ServiceOptions options;
    options.streaming_planner = [after_begin](const TransferRequest& request, const CancelCheck&,
                                              HistorySink& sink) -> Expected<TransferPlan> {
      if (after_begin) {
        const TransferPlan plan = fake_plan(request);
        if (sink.begin(plan, 10)) sink.add(HistorySample{});
      }
      throw std::runtime_error("planner fault");
    };
    TestServer t(std::move(options));
    v1::StreamTrajectoryRequest request;
    *request.mutable_transfer() = transfer_request(60.0);
    const Streamed streamed = stream(t, request);
    EXPECT_EQ(streamed.status.error_code(), grpc::StatusCode::INTERNAL) << after_begin;
    EXPECT_NE(streamed.status.error_message().find("planner fault"), std::string::npos)
        << streamed.status.error_message();
  }
}

v1::ExportTrajectoryResponse export_text(
    TestServer& t, v1::ExportFormat format, grpc::Status* status,
    v1::ManeuverFrame maneuver_frame = v1::MANEUVER_FRAME_UNSPECIFIED) {
  v1::ExportTrajectoryRequest request;
  *request.mutable_transfer() = transfer_request(60.0);
  request.set_format(format);
  request.set_maneuver_frame(maneuver_frame);
  request.set_object_name("TEST SAT");
  grpc::ClientContext context;
  v1::ExportTrajectoryResponse response;
  *status = t.stub->ExportTrajectory(&context, request, &response);
  return response;
}

TEST(TrajectoryService, ExportsAreCoreWritersTexts) {
  TestServer t(ServiceOptions{});
  grpc::Status status;
  const v1::ExportTrajectoryResponse oem = export_text(t, v1::EXPORT_FORMAT_OEM, &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(oem.text().rfind("CCSDS_OEM_VERS", 0), 0u) << oem.text().substr(0, 80);
  EXPECT_NE(oem.text().find("OBJECT_NAME = TEST SAT"), std::string::npos);
  EXPECT_NE(oem.text().find("REF_FRAME = EME2000"), std::string::npos);
  EXPECT_NE(oem.text().find("2026-03-20T12:00:00"), std::string::npos);
  EXPECT_EQ(oem.format(), v1::EXPORT_FORMAT_OEM);
  // The reproducibility stamp.
  EXPECT_NE(oem.text().find("COMMENT Apsis "), std::string::npos);
  EXPECT_NE(oem.text().find("strategy spencer-culp"), std::string::npos)
      << oem.text().substr(0, 900);
  EXPECT_NE(oem.text().find("rel tol 1e-11"), std::string::npos);

  const v1::ExportTrajectoryResponse ocm = export_text(t, v1::EXPORT_FORMAT_OCM, &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(ocm.text().rfind("CCSDS_OCM_VERS", 0), 0u);
  EXPECT_NE(ocm.text().find("ACC_X"), std::string::npos);
  EXPECT_NE(ocm.text().find("MAN_REF_FRAME = EME2000"), std::string::npos);
  const v1::ExportTrajectoryResponse ocm_rtn =
      export_text(t, v1::EXPORT_FORMAT_OCM, &status, v1::MANEUVER_FRAME_RTN);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_NE(ocm_rtn.text().find("MAN_REF_FRAME = RTN"), std::string::npos);
  EXPECT_EQ(ocm_rtn.text().find("MAN_REF_FRAME = EME2000"), std::string::npos);

  const v1::ExportTrajectoryResponse gmat = export_text(t, v1::EXPORT_FORMAT_GMAT, &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_NE(gmat.text().find("Create Spacecraft"), std::string::npos);
  EXPECT_FALSE(gmat.thrust_history_text().empty());
  EXPECT_EQ(gmat.thrust_history_file_name(), "apsis_transfer.thf");
  EXPECT_NE(gmat.text().find("apsis_transfer.thf"), std::string::npos);

  const v1::ExportTrajectoryResponse csv = export_text(t, v1::EXPORT_FORMAT_CSV, &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_GT(std::count(csv.text().begin(), csv.text().end(), '\n'), 300);
  std::printf("[ figures ] 60 s history: OEM %zu bytes, OCM %zu, GMAT %zu + %zu, CSV %zu\n",
              oem.text().size(), ocm.text().size(), gmat.text().size(),
              gmat.thrust_history_text().size(), csv.text().size());
}

TEST(TrajectoryService, PlanReportsWhereItStartsAndRejectsAnInlineHistoryTooLarge) {
  TestServer t(ServiceOptions{});
  {
    grpc::ClientContext context;
    v1::PlanTransferResponse response;
    const grpc::Status status =
        t.stub->PlanTransfer(&context, paper_plan_request(kThrustNPerKg), &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_GE(response.initial_argument_of_latitude_deg(), 0.0);
    EXPECT_LT(response.initial_argument_of_latitude_deg(), 360.0);
  }
  {
    // Starting elsewhere: reported as asked, and the stream's first state is there (the angle
    // from the ascending node, the node turned by initial_raan_deg).
    constexpr double kStartDeg = 200.0;
    constexpr double kMassKg = 1200.0;
    v1::PlanTransferRequest request = transfer_request(60.0);
    request.set_initial_argument_of_latitude_deg(kStartDeg);
    request.set_initial_mass_kg(kMassKg);
    grpc::ClientContext context;
    v1::PlanTransferResponse response;
    const grpc::Status status = t.stub->PlanTransfer(&context, request, &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_NEAR(response.initial_argument_of_latitude_deg(), kStartDeg, 1e-9);
    EXPECT_EQ(response.arcs(0).kind(), v1::ARC_KIND_COAST);
    v1::StreamTrajectoryRequest stream_request;
    *stream_request.mutable_transfer() = request;
    const Streamed streamed = stream(t, stream_request);
    ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();
    ASSERT_GE(streamed.responses.size(), 2u);
    const Vector3 r = to_eigen(streamed.responses[1].samples(0).position_km());
    const Vector3 v = to_eigen(streamed.responses[1].samples(0).velocity_kmps());
    const Vector3 node(std::cos(kRaanDeg * kRadPerDeg), std::sin(kRaanDeg * kRadPerDeg), 0.0);
    const Vector3 normal = r.cross(v).normalized();
    const double latitude_deg =
        std::atan2(normal.cross(node).dot(r), node.dot(r)) * kDegPerRad + 360.0;
    EXPECT_NEAR(latitude_deg, kStartDeg, 1e-9);
    // With the mass known, every sample carries it in kg.
    for (std::size_t c = 1; c < streamed.responses.size(); ++c) {
      for (const v1::TrajectorySample& sample : streamed.responses[c].samples()) {
        ASSERT_TRUE(sample.has_mass_kg());
        EXPECT_EQ(sample.mass_kg(), kMassKg * sample.mass_ratio());
      }
    }
  }
  // 0.5 s over 6.1 h: ~44000 samples, over the inline cap but within core's.
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  v1::PlanTransferRequest request = paper_plan_request(kThrustNPerKg);
  request.set_history_step_s(0.5);
  const grpc::Status status = t.stub->PlanTransfer(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status), std::vector<std::string>{"history_step_s"});
  EXPECT_NE(status.error_message().find("StreamTrajectory"), std::string::npos)
      << status.error_message();
}

template <typename Request>
grpc::Status call(TestServer& t, const Request& request);
template <>
grpc::Status call(TestServer& t, const v1::PlanTransferRequest& request) {
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  return t.stub->PlanTransfer(&context, request, &response);
}
template <>
grpc::Status call(TestServer& t, const v1::ExportTrajectoryRequest& request) {
  grpc::ClientContext context;
  v1::ExportTrajectoryResponse response;
  return t.stub->ExportTrajectory(&context, request, &response);
}
template <>
grpc::Status call(TestServer& t, const v1::StreamTrajectoryRequest& request) {
  grpc::ClientContext context;
  auto reader = t.stub->StreamTrajectory(&context, request);
  v1::StreamTrajectoryResponse response;
  while (reader->Read(&response)) {
  }
  return reader->Finish();
}

template <typename Request>
void expect_rejected(TestServer& t, const Request& request, const std::string& field) {
  const grpc::Status status = call(t, request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << field;
  EXPECT_EQ(bad_request_fields(status), std::vector<std::string>{field}) << status.error_message();
}

TEST(TrajectoryService, BadInputIsNamed) {
  RecordingPlanner planner;
  ServiceOptions options;
  options.planner = planner.planner();
  TestServer t(std::move(options));

  v1::PlanTransferRequest plan = transfer_request(60.0);
  plan.set_epoch("2026-13-01T00:00:00");
  expect_rejected(t, plan, "epoch");
  plan = transfer_request(60.0);
  plan.set_epoch("yesterday");
  expect_rejected(t, plan, "epoch");
  plan = transfer_request(60.0);
  plan.set_epoch("2026-03-20T12:00:00Z");
  plan.set_time_system(v1::TIME_SYSTEM_TT);  // "Z" means UTC
  expect_rejected(t, plan, "epoch");
  plan = transfer_request(60.0);
  plan.set_time_system(static_cast<v1::TimeSystem>(42));
  expect_rejected(t, plan, "time_system");
  plan = transfer_request(60.0);
  plan.set_initial_raan_deg(std::nan(""));
  expect_rejected(t, plan, "initial_raan_deg");
  plan = transfer_request(60.0);
  plan.set_initial_argument_of_latitude_deg(400.0);
  expect_rejected(t, plan, "initial_argument_of_latitude_deg");
  plan = transfer_request(60.0);
  plan.set_initial_argument_of_latitude_deg(std::nan(""));
  expect_rejected(t, plan, "initial_argument_of_latitude_deg");

  v1::ExportTrajectoryRequest exported;
  *exported.mutable_transfer() = transfer_request(60.0);
  exported.set_format(static_cast<v1::ExportFormat>(9));
  expect_rejected(t, exported, "format");
  exported.set_format(v1::EXPORT_FORMAT_UNSPECIFIED);
  expect_rejected(t, exported, "format");
  exported.set_format(v1::EXPORT_FORMAT_OEM);
  exported.mutable_transfer()->set_history_step_s(0.0);
  expect_rejected(t, exported, "transfer.history_step_s");
  *exported.mutable_transfer() = transfer_request(60.0);
  exported.mutable_transfer()->set_epoch("2026-03-20 12:00:00");
  expect_rejected(t, exported, "transfer.epoch");
  *exported.mutable_transfer() = transfer_request(60.0);
  exported.set_object_name("two\nlines");
  expect_rejected(t, exported, "object_name");
  exported.set_object_name("");
  exported.set_thrust_history_file_name("../escape.thf");
  expect_rejected(t, exported, "thrust_history_file_name");
  exported.set_thrust_history_file_name("");
  exported.set_maneuver_frame(v1::MANEUVER_FRAME_RTN);  // the OEM has no maneuver blocks
  expect_rejected(t, exported, "maneuver_frame");
  exported.set_format(v1::EXPORT_FORMAT_OCM);
  exported.set_maneuver_frame(static_cast<v1::ManeuverFrame>(9));
  expect_rejected(t, exported, "maneuver_frame");

  v1::StreamTrajectoryRequest streamed;
  *streamed.mutable_transfer() = transfer_request(0.0);
  expect_rejected(t, streamed, "transfer.history_step_s");
  *streamed.mutable_transfer() = transfer_request(60.0);
  streamed.mutable_transfer()->set_time_system(static_cast<v1::TimeSystem>(-1));
  expect_rejected(t, streamed, "transfer.time_system");
  *streamed.mutable_transfer() = transfer_request(60.0);
  streamed.set_max_samples_per_chunk(kMaxSamplesPerChunk + 1);
  expect_rejected(t, streamed, "max_samples_per_chunk");
  // Nothing reached the planner.
  EXPECT_TRUE(planner.requests().empty());
}

}  // namespace
}  // namespace apsis::server::testing

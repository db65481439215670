#include "apsis/server/metrics.hpp"

#include <prometheus/exposer.h>

#include <stdexcept>

#include "apsis/server/service.hpp"

namespace apsis::server {
namespace {

// go-grpc-prometheus's default buckets, extended to the minutes a low-thrust sweep can take.
const prometheus::Histogram::BucketBoundaries& handling_buckets() {
  static const prometheus::Histogram::BucketBoundaries buckets{
      0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120, 300};
  return buckets;
}

const char* type_name(grpc::experimental::ServerRpcInfo::Type type) {
  using Type = grpc::experimental::ServerRpcInfo::Type;
  switch (type) {
    case Type::UNARY:
      return "unary";
    case Type::CLIENT_STREAMING:
      return "client_stream";
    case Type::SERVER_STREAMING:
      return "server_stream";
    case Type::BIDI_STREAMING:
      return "bidi_stream";
  }
  return "unknown";
}

prometheus::MetricFamily one_value(std::string name, std::string help, prometheus::MetricType type,
                                   double value) {
  prometheus::ClientMetric metric;
  if (type == prometheus::MetricType::Counter) {
    metric.counter.value = value;
  } else {
    metric.gauge.value = value;
  }
  return prometheus::MetricFamily{std::move(name), std::move(help), type, {metric}};
}

}  // namespace

CallLabels call_labels(const char* full_method, grpc::experimental::ServerRpcInfo::Type type) {
  const std::string path = full_method != nullptr ? full_method : "";
  const auto slash = path.rfind('/');
  CallLabels labels{type_name(type), "unknown", "unknown"};
  if (path.size() > 1 && path[0] == '/' && slash != std::string::npos && slash > 1) {
    labels.service = path.substr(1, slash - 1);
    labels.method = path.substr(slash + 1);
  }
  return labels;
}

const char* prometheus_code_name(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::CANCELLED: return "Canceled";
    case grpc::StatusCode::UNKNOWN: return "Unknown";
    case grpc::StatusCode::INVALID_ARGUMENT: return "InvalidArgument";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DeadlineExceeded";
    case grpc::StatusCode::NOT_FOUND: return "NotFound";
    case grpc::StatusCode::ALREADY_EXISTS: return "AlreadyExists";
    case grpc::StatusCode::PERMISSION_DENIED: return "PermissionDenied";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "ResourceExhausted";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FailedPrecondition";
    case grpc::StatusCode::ABORTED: return "Aborted";
    case grpc::StatusCode::OUT_OF_RANGE: return "OutOfRange";
    case grpc::StatusCode::UNIMPLEMENTED: return "Unimplemented";
    case grpc::StatusCode::INTERNAL: return "Internal";
    case grpc::StatusCode::UNAVAILABLE: return "Unavailable";
    case grpc::StatusCode::DATA_LOSS: return "DataLoss";
    case grpc::StatusCode::UNAUTHENTICATED: return "Unauthenticated";
    default: return "Unknown";
  }
}

CallMetrics::CallMetrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      started_(prometheus::BuildCounter()
                   .Name("grpc_server_started_total")
                   .Help("Total number of RPCs started on the server.")
                   .Register(*registry_)),
      handled_(prometheus::BuildCounter()
                   .Name("grpc_server_handled_total")
                   .Help("Total number of RPCs completed on the server, regardless of success or "
                         "failure.")
                   .Register(*registry_)),
      handling_seconds_(prometheus::BuildHistogram()
                            .Name("grpc_server_handling_seconds")
                            .Help("Histogram of response latency (seconds) of gRPC that had been "
                                  "application-level handled by the server.")
                            .Register(*registry_)),
      in_flight_(prometheus::BuildGauge()
                     .Name("apsis_server_calls_in_flight")
                     .Help("Calls arrived and not yet answered.")
                     .Register(*registry_)),
      rejected_(prometheus::BuildCounter()
                    .Name("apsis_server_rejected_total")
                    .Help("Calls answered RESOURCE_EXHAUSTED (every computation permit taken).")
                    .Register(*registry_)) {}

void CallMetrics::started(const CallLabels& call) {
  started_.Add({{"grpc_type", call.type}, {"grpc_service", call.service}, {"grpc_method", call.method}})
      .Increment();
  in_flight_.Add({{"grpc_service", call.service}, {"grpc_method", call.method}}).Increment();
}

void CallMetrics::handled(const CallLabels& call, grpc::StatusCode code, double seconds) {
  handled_
      .Add({{"grpc_type", call.type},
            {"grpc_service", call.service},
            {"grpc_method", call.method},
            {"grpc_code", prometheus_code_name(code)}})
      .Increment();
  handling_seconds_
      .Add({{"grpc_type", call.type}, {"grpc_service", call.service}, {"grpc_method", call.method}},
           handling_buckets())
      .Observe(seconds);
  in_flight_.Add({{"grpc_service", call.service}, {"grpc_method", call.method}}).Decrement();
  if (code == grpc::StatusCode::RESOURCE_EXHAUSTED) {
    rejected_.Add({{"grpc_method", call.method}}).Increment();
    rejected_total_.fetch_add(1.0, std::memory_order_relaxed);
  }
}

std::vector<prometheus::MetricFamily> ServiceCollectable::Collect() const {
  using prometheus::MetricType;
  const ServiceSnapshot service = snapshot_();
  const auto count = [](const std::atomic<std::int64_t>& value) {
    return static_cast<double>(value.load(std::memory_order_relaxed));
  };
  return {
      one_value("apsis_computations_in_flight", "Computation permits taken (a sweep counts once).",
                MetricType::Gauge, service.computations_in_flight),
      one_value("apsis_computation_limit", "Computation permits in all (--max-concurrent).",
                MetricType::Gauge, service.computation_limit),
      one_value("apsis_planner_plans_total", "Plans computed (every sweep level and trade point).",
                MetricType::Counter, count(work_.planner_plans)),
      one_value("apsis_planner_integrator_steps_total",
                "Integrator steps of every plan computed, trial flights of its solver included.",
                MetricType::Counter, count(work_.planner_integrator_steps)),
      one_value("apsis_planner_revolutions_total",
                "Revolutions flown by every plan computed, trial flights included.",
                MetricType::Counter, work_.planner_revolutions.load(std::memory_order_relaxed)),
      one_value("apsis_cancel_polls_total", "Stop-signal polls by computations.",
                MetricType::Counter, count(work_.cancel_polls)),
      one_value("apsis_cancel_polls_after_stop_total",
                "Stop-signal polls after the signal was set (how late computations stop).",
                MetricType::Counter, count(work_.cancel_polls_after_stop)),
      one_value("apsis_fit_solves_total", "Least-squares solves of the Fourier fitter.",
                MetricType::Counter, count(work_.fit_solves)),
      one_value("apsis_replay_steps_total", "Integrator steps of guidance replays and guided flights.",
                MetricType::Counter, count(work_.replay_steps)),
  };
}

MetricsEndpoint::MetricsEndpoint(
    const std::string& address,
    const std::vector<std::weak_ptr<prometheus::Collectable>>& collectables) {
  try {
    exposer_ = std::make_unique<prometheus::Exposer>(address, 1);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot serve metrics on " + address + ": " + e.what());
  }
  for (const auto& collectable : collectables) exposer_->RegisterCollectable(collectable);
  const std::vector<int> ports = exposer_->GetListeningPorts();
  if (ports.empty() || ports.front() == 0) {
    throw std::runtime_error("cannot serve metrics on " + address + ": no port bound");
  }
  port_ = ports.front();
}

MetricsEndpoint::~MetricsEndpoint() = default;

}  // namespace apsis::server

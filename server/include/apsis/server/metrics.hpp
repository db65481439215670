#pragma once

// Prometheus metrics of one server (Debian's prometheus-cpp), served as text on an HTTP address
// of its own (--metrics-listen):
//   grpc_server_started_total{grpc_type,grpc_service,grpc_method}
//   grpc_server_handled_total{grpc_type,grpc_service,grpc_method,grpc_code}
//   grpc_server_handling_seconds{grpc_type,grpc_service,grpc_method} (histogram)
// with go-grpc-prometheus's names, labels and code spelling (OK, InvalidArgument, ...), so its
// dashboards and alerts work unchanged; and Apsis's own:
//   apsis_server_calls_in_flight{grpc_service,grpc_method}          calls between arrival and status
//   apsis_server_rejected_total{grpc_method}                        RESOURCE_EXHAUSTED answers
//   apsis_computations_in_flight, apsis_computation_limit           concurrency permits taken / limit
//   apsis_planner_plans_total, apsis_planner_integrator_steps_total,
//   apsis_planner_revolutions_total                                 work of every plan computed
//   apsis_cancel_polls_total, apsis_cancel_polls_after_stop_total,
//   apsis_fit_solves_total, apsis_replay_steps_total                 stop-signal and fit work
// The call families are kept by the call interceptor (server.cpp); the rest are read from the
// service at each scrape.

#include <grpcpp/support/server_interceptor.h>
#include <grpcpp/support/status.h>
#include <prometheus/collectable.h>
#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace prometheus {
class Exposer;
}

namespace apsis::server {

class WorkCounters;

// The labels of one call, from its full method name "/package.Service/Method".
struct CallLabels {
  std::string type;     // unary, client_stream, server_stream, bidi_stream
  std::string service;  // package.Service
  std::string method;   // Method
};
CallLabels call_labels(const char* full_method, grpc::experimental::ServerRpcInfo::Type type);

// go-grpc-prometheus's spelling of a status code ("OK", "InvalidArgument", "Canceled", ...).
const char* prometheus_code_name(grpc::StatusCode code);

// The call families, updated by the interceptor of every call. Thread-safe.
class CallMetrics {
 public:
  CallMetrics();
  void started(const CallLabels& call);
  void handled(const CallLabels& call, grpc::StatusCode code, double seconds);
  std::shared_ptr<prometheus::Registry> registry() const { return registry_; }
  // RESOURCE_EXHAUSTED answers so far, every method.
  double rejected_total() const { return rejected_total_.load(std::memory_order_relaxed); }

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>& started_;
  prometheus::Family<prometheus::Counter>& handled_;
  prometheus::Family<prometheus::Histogram>& handling_seconds_;
  prometheus::Family<prometheus::Gauge>& in_flight_;
  prometheus::Family<prometheus::Counter>& rejected_;
  std::atomic<double> rejected_total_{0.0};
};

// What the service reports at a scrape.
struct ServiceSnapshot {
  int computations_in_flight = 0;
  int computation_limit = 0;
};

// The service's live values as Prometheus families, read when scraped.
class ServiceCollectable final : public prometheus::Collectable {
 public:
  ServiceCollectable(std::function<ServiceSnapshot()> snapshot, const WorkCounters& work)
      : snapshot_(std::move(snapshot)), work_(work) {}
  std::vector<prometheus::MetricFamily> Collect() const override;

 private:
  std::function<ServiceSnapshot()> snapshot_;
  const WorkCounters& work_;
};

// /metrics over HTTP on `address` (HOST:PORT, port 0 = any free). Throws std::runtime_error
// when it cannot listen.
class MetricsEndpoint {
 public:
  MetricsEndpoint(const std::string& address,
                  const std::vector<std::weak_ptr<prometheus::Collectable>>& collectables);
  ~MetricsEndpoint();
  MetricsEndpoint(const MetricsEndpoint&) = delete;
  MetricsEndpoint& operator=(const MetricsEndpoint&) = delete;
  int port() const { return port_; }

 private:
  std::unique_ptr<prometheus::Exposer> exposer_;
  int port_ = 0;
};

}  // namespace apsis::server

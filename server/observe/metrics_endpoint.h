// MetricsEndpoint: Prometheus text format at http://ADDR/metrics (prometheus-cpp's Exposer, on
// civetweb), for a Server started with record_metrics. Everything is read at scrape time from the
// server's counters (ServiceMetrics, PlacementStats, LevelStats, LevelStore) and /proc/self: a
// scrape never touches the per-frame path. The metric names are listed in README.md (Metrics).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "server/core/status.h"
#include "server/service/server.h"

namespace prometheus {
class Exposer;
}

namespace footfall::observe {

class MetricsEndpoint {
 public:
  // `address` is host:port (port 0 picks one). `server` must outlive the endpoint and have been
  // started with record_metrics. UNAVAILABLE when the address cannot be bound.
  static core::StatusOr<std::unique_ptr<MetricsEndpoint>> Start(const std::string& address,
                                                                service::Server* server);
  ~MetricsEndpoint();

  // "127.0.0.1:9464" with the port chosen.
  const std::string& address() const { return address_; }
  int port() const { return port_; }

  // The text a scrape would return now (also what tests compare against).
  std::string Render() const;

 private:
  MetricsEndpoint() = default;
  class Collector;
  std::shared_ptr<Collector> collector_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  std::string address_;
  int port_ = 0;
};

// Splits "host:port" (an IPv6 host in brackets); false when there is no port. A bare "PORT" or
// ":PORT" binds loopback (127.0.0.1).
bool SplitHostPort(const std::string& address, std::string* host, int* port);

}  // namespace footfall::observe

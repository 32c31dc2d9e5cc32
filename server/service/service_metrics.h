// ServiceMetrics: what the per-frame path records for Prometheus when the server runs with
// --metrics (server/observe/metrics_endpoint exports it at scrape time). Only relaxed atomic adds
// on the recording side, no lock, no allocation: observability reads, never steers. Null in the
// services when metrics are off, so then nothing at all is recorded.
//
// Also the gRPC server interceptor behind grpc_server_started_total, grpc_server_handled_total
// and grpc_server_handling_seconds (the names and labels of go-grpc-prometheus).
#pragma once

#include <grpcpp/support/server_interceptor.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "server/core/ground_query.h"
#include "server/service/proto_convert.h"

namespace footfall::service {

// A histogram of durations with fixed bucket bounds (seconds), recorded lock-free.
class DurationHistogram {
 public:
  // Upper bounds in seconds, 50 us to 10 s (1-2.5-5 steps); the +Inf bucket is implicit.
  static constexpr std::array<double, 16> kBounds_s = {
      50e-6, 100e-6, 250e-6, 500e-6, 1e-3, 2.5e-3, 5e-3, 10e-3,
      25e-3, 50e-3,  100e-3, 250e-3, 0.5,  1.0,    2.5,  10.0};

  void Observe(std::chrono::nanoseconds duration);

  struct Snapshot {
    std::array<uint64_t, kBounds_s.size() + 1> counts{};  // per bucket, not cumulative; last +Inf
    uint64_t count = 0;
    double sum_s = 0.0;  // seconds
  };
  // Buckets may be a few observations apart from `count` while frames are being recorded.
  Snapshot Read() const;

 private:
  std::array<std::atomic<uint64_t>, kBounds_s.size() + 1> counts_{};
  std::atomic<uint64_t> sum_ns_{0};  // nanoseconds
};

// gRPC status codes 0..16, by name as Prometheus labels them ("OK", "INVALID_ARGUMENT").
inline constexpr size_t kGrpcCodeCount = 17;
const char* GrpcCodeName(size_t code);

// One RPC method's counters. Created once per method name, never freed before the table.
struct MethodMetrics {
  std::string service;  // "footfall.v1.FootPlacementService"
  std::string method;   // "Correct"
  std::string type;     // "unary", "client_stream", "server_stream", "bidi_stream"
  std::atomic<uint64_t> started{0};
  std::array<std::atomic<uint64_t>, kGrpcCodeCount> handled{};  // by grpc code
  DurationHistogram handling;  // from the call's arrival to its status being sent
};

// The per-method table. The server's own methods are created before it starts (Prime) and found
// without a lock; any other name (health, reflection, a made-up method) takes a mutex once per
// call (not per message). The label set is bounded: past kMaxMethods distinct names (a client
// calling made-up methods), the rest are counted under method "other".
class GrpcMetrics {
 public:
  static constexpr size_t kMaxMethods = 64;
  // Before the server starts only (not thread-safe against Find): creates the counters of
  // `full_name` ("/package.Service/Method") so that its calls find them without the mutex, and
  // so that they are exported at 0 before the first call (as go-grpc-prometheus does).
  void Prime(std::string_view full_name, std::string_view type);
  // `full_name` is "/package.Service/Method".
  MethodMetrics* Find(std::string_view full_name, std::string_view type);
  // Every method seen so far (pointers stay valid for the table's life).
  std::vector<const MethodMetrics*> Methods() const;

 private:
  MethodMetrics* FindLocked(std::string_view full_name, std::string_view type);

  // Read without a lock once the server runs (written by Prime only); keys view methods_'s keys.
  std::unordered_map<std::string_view, MethodMetrics*> primed_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, std::unique_ptr<MethodMetrics>> methods_;  // guarded
};

// The RPC type label of a method ("unary", "client_stream", "server_stream", "bidi_stream").
const char* RpcTypeName(bool client_streaming, bool server_streaming);

struct ServiceMetrics {
  // By RPC: [0] StreamCorrections frames, [1] Correct calls.
  enum Rpc : size_t { kStream = 0, kCorrect = 1 };
  std::array<std::atomic<uint64_t>, 2> frames_solved{};
  std::array<std::atomic<uint64_t>, 2> characters_solved{};  // characters without an error
  std::array<std::atomic<uint64_t>, 2> feet_solved{};
  std::atomic<int64_t> tracked_characters{0};  // per-character states held by open streams
  std::atomic<uint64_t> frames_skipped{0};  // stream frames replaced by a newer one (latest wins)
  std::atomic<uint64_t> rays_cast{0};       // rays the solver cast into levels
  // Errors answered inside a successful call, by code: a frame's error (its CorrectionFrame
  // error_code) and each character's own error. Failed calls are in grpc_server_handled_total.
  std::array<std::atomic<uint64_t>, kGrpcCodeCount> frame_errors{};
  std::array<std::atomic<uint64_t>, kGrpcCodeCount> character_errors{};
  DurationHistogram frame_server_seconds;  // arrival (or read) to answer, per frame, seconds
  GrpcMetrics grpc;

  void CountError(std::array<std::atomic<uint64_t>, kGrpcCodeCount>& by_code, int code) {
    if (code >= 0 && static_cast<size_t>(code) < kGrpcCodeCount) {
      by_code[static_cast<size_t>(code)].fetch_add(1, std::memory_order_relaxed);
    }
  }
};

// A GroundQuery that counts the rays cast through it into another (for rays_cast). One per call
// or stream, reset per frame; CastRays may run on several pool threads at once.
class CountingGround final : public core::GroundQuery {
 public:
  void Reset(const core::GroundQuery* inner) {
    inner_ = inner;
    rays_.store(0, std::memory_order_relaxed);
  }
  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override {
    rays_.fetch_add(rays.size(), std::memory_order_relaxed);
    inner_->CastRays(rays, hits);
  }
  const core::PartMotion* FindPart(uint32_t part_id) const override {
    return inner_->FindPart(part_id);
  }
  uint64_t rays() const { return rays_.load(std::memory_order_relaxed); }

 private:
  const core::GroundQuery* inner_ = nullptr;
  mutable std::atomic<uint64_t> rays_{0};
};

// The method whose calls the service counts itself (CallRecord) instead of the interceptor:
// gRPC runs a server's interceptors on every message batch of a call, and a stream carries a
// frame per batch (about 600 instructions a frame on the one-character stream,
// docs/PERFORMANCE.md).
inline constexpr const char* kStreamCorrectionsMethod =
    "/footfall.v1.FootPlacementService/StreamCorrections";

// One call's grpc_server_started_total, grpc_server_handled_total and
// grpc_server_handling_seconds, recorded by the code that serves it: started at Start, handled
// at the first Handled (later ones are ignored). Does nothing without a method (metrics off).
class CallRecord {
 public:
  void Start(MethodMetrics* method) {
    method_ = method;
    if (method_ == nullptr) return;
    start_ = std::chrono::steady_clock::now();
    method_->started.fetch_add(1, std::memory_order_relaxed);
  }
  void Handled(grpc::StatusCode code) {
    if (method_ == nullptr || handled_.exchange(true, std::memory_order_relaxed)) return;
    const auto index = static_cast<size_t>(code);
    method_->handled[index < kGrpcCodeCount ? index : 2].fetch_add(1, std::memory_order_relaxed);
    method_->handling.Observe(std::chrono::steady_clock::now() - start_);
  }

 private:
  MethodMetrics* method_ = nullptr;
  std::chrono::steady_clock::time_point start_;
  std::atomic<bool> handled_{false};
};

// Counts one solved frame of `rpc` (frames, characters and feet solved, character errors, rays).
void RecordSolvedFrame(ServiceMetrics* metrics, ServiceMetrics::Rpc rpc, const DecodedFrame& frame,
                       uint64_t rays);

// Installs one MetricsInterceptor per call (ServerBuilder::experimental().
// SetInterceptorCreators), except on kStreamCorrectionsMethod (counted by the service). `metrics`
// must outlive the server.
class MetricsInterceptorFactory final
    : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit MetricsInterceptorFactory(ServiceMetrics* metrics) : metrics_(metrics) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override;

 private:
  ServiceMetrics* metrics_;
};

}  // namespace footfall::service

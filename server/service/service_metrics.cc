#include "server/service/service_metrics.h"

#include <algorithm>
#include <cstring>
#include <tuple>

namespace footfall::service {
namespace {

constexpr const char* kCodeNames[kGrpcCodeCount] = {
    "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
    "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
    "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
    "DATA_LOSS", "UNAUTHENTICATED"};

const char* TypeName(grpc::experimental::ServerRpcInfo::Type type) {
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

// One call: started at construction, handled (with its code and duration) when the status is
// sent. A call that ends without sending a status (the client went away first) counts as
// CANCELLED when gRPC destroys the interceptor with the call.
class MetricsInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit MetricsInterceptor(MethodMetrics* method) { call_.Start(method); }
  ~MetricsInterceptor() override { call_.Handled(grpc::StatusCode::CANCELLED); }

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      call_.Handled(methods->GetSendStatus().error_code());
    }
    methods->Proceed();
  }

 private:
  CallRecord call_;
};

}  // namespace

const char* GrpcCodeName(size_t code) { return code < kGrpcCodeCount ? kCodeNames[code] : "?"; }

void DurationHistogram::Observe(std::chrono::nanoseconds duration) {
  const double seconds = std::chrono::duration<double>(duration).count();
  const size_t bucket = static_cast<size_t>(
      std::lower_bound(kBounds_s.begin(), kBounds_s.end(), seconds) - kBounds_s.begin());
  counts_[bucket].fetch_add(1, std::memory_order_relaxed);
  sum_ns_.fetch_add(static_cast<uint64_t>(std::max<int64_t>(duration.count(), 0)),
                    std::memory_order_relaxed);
}

DurationHistogram::Snapshot DurationHistogram::Read() const {
  Snapshot snapshot;
  for (size_t i = 0; i < counts_.size(); ++i) {
    snapshot.counts[i] = counts_[i].load(std::memory_order_relaxed);
    snapshot.count += snapshot.counts[i];
  }
  snapshot.sum_s = static_cast<double>(sum_ns_.load(std::memory_order_relaxed)) * 1e-9;
  return snapshot;
}

const char* RpcTypeName(bool client_streaming, bool server_streaming) {
  if (client_streaming) return server_streaming ? "bidi_stream" : "client_stream";
  return server_streaming ? "server_stream" : "unary";
}

void GrpcMetrics::Prime(std::string_view full_name, std::string_view type) {
  std::lock_guard lock(mutex_);
  MethodMetrics* method = FindLocked(full_name, type);
  auto found = methods_.find(std::string(full_name));
  if (found != methods_.end()) primed_.emplace(std::string_view(found->first), method);
}

MethodMetrics* GrpcMetrics::Find(std::string_view full_name, std::string_view type) {
  if (auto found = primed_.find(full_name); found != primed_.end()) return found->second;
  std::lock_guard lock(mutex_);
  return FindLocked(full_name, type);
}

MethodMetrics* GrpcMetrics::FindLocked(std::string_view full_name, std::string_view type) {
  std::string key(full_name);
  if (auto found = methods_.find(key); found != methods_.end()) return found->second.get();
  if (methods_.size() >= kMaxMethods) {
    key = "/other/other";
    if (auto found = methods_.find(key); found != methods_.end()) return found->second.get();
  }
  auto entry = std::make_unique<MethodMetrics>();
  // "/package.Service/Method"; anything else is kept whole as the method name.
  const size_t slash = key.rfind('/');
  if (key.size() > 1 && key[0] == '/' && slash != std::string::npos && slash > 0) {
    entry->service = key.substr(1, slash - 1);
    entry->method = key.substr(slash + 1);
  } else {
    entry->service = "unknown";
    entry->method = key;
  }
  entry->type = key == "/other/other" ? "unknown" : std::string(type);
  MethodMetrics* raw = entry.get();
  methods_.emplace(std::move(key), std::move(entry));
  return raw;
}

std::vector<const MethodMetrics*> GrpcMetrics::Methods() const {
  std::lock_guard lock(mutex_);
  std::vector<const MethodMetrics*> out;
  out.reserve(methods_.size());
  for (const auto& [name, method] : methods_) out.push_back(method.get());
  std::sort(out.begin(), out.end(), [](const MethodMetrics* a, const MethodMetrics* b) {
    return std::tie(a->service, a->method) < std::tie(b->service, b->method);
  });
  return out;
}

void RecordSolvedFrame(ServiceMetrics* metrics, ServiceMetrics::Rpc rpc, const DecodedFrame& frame,
                       uint64_t rays) {
  uint64_t characters = 0;
  uint64_t feet = 0;
  uint64_t errors = 0;
  for (const DecodedCharacter& c : frame.characters) {
    if (c.error.empty()) {
      ++characters;
      feet += c.input.feet.size();
    } else {
      ++errors;
    }
  }
  metrics->frames_solved[rpc].fetch_add(1, std::memory_order_relaxed);
  metrics->characters_solved[rpc].fetch_add(characters, std::memory_order_relaxed);
  metrics->feet_solved[rpc].fetch_add(feet, std::memory_order_relaxed);
  metrics->rays_cast.fetch_add(rays, std::memory_order_relaxed);
  // A character's own error is always a validation error (proto_convert's decode).
  if (errors > 0) {
    metrics->character_errors[static_cast<size_t>(grpc::StatusCode::INVALID_ARGUMENT)].fetch_add(
        errors, std::memory_order_relaxed);
  }
}

grpc::experimental::Interceptor* MetricsInterceptorFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  const char* method = info->method();
  // Its messages skip the interceptor machinery altogether (gRPC adds no interceptor for null).
  if (method != nullptr && std::strcmp(method, kStreamCorrectionsMethod) == 0) return nullptr;
  return new MetricsInterceptor(
      metrics_->grpc.Find(method != nullptr ? method : "", TypeName(info->type())));
}

}  // namespace footfall::service

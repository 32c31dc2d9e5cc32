// Typed errors for the inner rings (core, level). The service ring maps them to grpc::Status in
// one place (server/service/status_map.h); no other ring knows about gRPC.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace footfall::core {

enum class StatusCode {
  kOk,
  kInvalidArgument,    // malformed input: the message names the field, file, line or accessor
  kNotFound,           // unknown level id
  kPermissionDenied,   // a path outside the asset root
  kResourceExhausted,  // over a configured limit
  kUnavailable,        // shutting down
  kInternal,           // a bug or a library failure (e.g. Embree device error)
};

// A code and a message; cheap when ok.
class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return {}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string message) {
  return {StatusCode::kInvalidArgument, std::move(message)};
}
inline Status NotFound(std::string message) { return {StatusCode::kNotFound, std::move(message)}; }
inline Status PermissionDenied(std::string message) {
  return {StatusCode::kPermissionDenied, std::move(message)};
}
inline Status ResourceExhausted(std::string message) {
  return {StatusCode::kResourceExhausted, std::move(message)};
}
inline Status Internal(std::string message) { return {StatusCode::kInternal, std::move(message)}; }

// A value or the Status that explains why there is none (abseil's StatusOr, Jolt's Result).
template <typename T>
class StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}          // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {}  // NOLINT: must not be ok

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T& operator*() & { return *value_; }
  const T& operator*() const& { return *value_; }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace footfall::core

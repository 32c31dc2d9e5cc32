// Status and Result<T>: how every fallible call of the footfall client reports an error. No
// exception ever crosses the client API; a call that fails returns a Status with a code and a
// message that names what failed ("level 'lobby' is not loaded").
//
// Thread-safety: plain values; copy them freely between threads.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

#include "footfall/export.h"

namespace footfall {

// The gRPC status codes, with the same numeric values (so a CorrectionFrame.error_code or a
// grpc::StatusCode converts by value). What each means for footfall:
//   kInvalidArgument   malformed input; the message names the field and index
//   kNotFound          unknown level id
//   kPermissionDenied  a LoadLevel path outside the server's asset root
//   kResourceExhausted over a server limit (characters, triangles, bytes)
//   kDeadlineExceeded  the call's deadline passed first
//   kUnavailable       no server (not started, killed, shutting down) or the stream ended
//   kAborted           Session::Correct: a newer frame was answered instead of this one
enum class StatusCode : int {
  kOk = 0,
  kCancelled = 1,
  kUnknown = 2,
  kInvalidArgument = 3,
  kDeadlineExceeded = 4,
  kNotFound = 5,
  kAlreadyExists = 6,
  kPermissionDenied = 7,
  kResourceExhausted = 8,
  kFailedPrecondition = 9,
  kAborted = 10,
  kOutOfRange = 11,
  kUnimplemented = 12,
  kInternal = 13,
  kUnavailable = 14,
  kDataLoss = 15,
  kUnauthenticated = 16,
};

// "NOT_FOUND", "UNAVAILABLE", ... (the gRPC spelling); "UNKNOWN" for values outside the enum.
FOOTFALL_API const char* StatusCodeName(StatusCode code);

class Status {
 public:
  Status() = default;  // OK
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return {}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "NOT_FOUND: level 'lobby' is not loaded", or "OK".
  std::string ToString() const {
    if (ok()) return "OK";
    return std::string(StatusCodeName(code_)) + ": " + message_;
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// A value or the Status that explains why there is none. Constructed from a non-OK Status only.
template <typename T>
class Result {
 public:
  Result(T value) : state_(std::move(value)) {}        // NOLINT: implicit, like absl::StatusOr
  Result(Status status) : state_(std::move(status)) {  // NOLINT
    assert(!std::get<Status>(state_).ok() && "a Result is built from an error Status only");
  }

  bool ok() const { return std::holds_alternative<T>(state_); }
  // OK when a value is held.
  Status status() const { return ok() ? Status::Ok() : std::get<Status>(state_); }

  // Precondition: ok().
  T& value() & { return std::get<T>(state_); }
  const T& value() const& { return std::get<T>(state_); }
  T&& value() && { return std::get<T>(std::move(state_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<Status, T> state_;
};

}  // namespace footfall

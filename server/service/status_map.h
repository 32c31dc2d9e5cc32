// The one mapping from core::Status to grpc::Status. No other file converts status codes.
#pragma once

#include <grpcpp/support/status.h>

#include <cstddef>
#include <string>

#include "server/core/status.h"

namespace footfall::service {

// The longest status message the server sends, bytes. A status message travels as metadata
// (grpc-message); a long one exceeds a client's metadata limit and the client sees no answer
// at all (or "received initial metadata size exceeds limit"). Inputs quoted in messages are
// already cut to about 100 characters (level::QuoteInput); this cap holds whatever else happens.
inline constexpr size_t kMaxStatusMessageBytes = 1024;

// `message` cut to kMaxStatusMessageBytes, ending "...(N more bytes)" when it was cut.
std::string CapStatusMessage(const std::string& message);

// The grpc::Status for `status`, its message capped (CapStatusMessage).
grpc::Status ToGrpcStatus(const core::Status& status);

}  // namespace footfall::service

#include "server/service/status_map.h"

namespace footfall::service {
namespace {

grpc::StatusCode ToGrpcCode(core::StatusCode code) {
  switch (code) {
    case core::StatusCode::kOk:
      return grpc::StatusCode::OK;
    case core::StatusCode::kInvalidArgument:
      return grpc::StatusCode::INVALID_ARGUMENT;
    case core::StatusCode::kNotFound:
      return grpc::StatusCode::NOT_FOUND;
    case core::StatusCode::kPermissionDenied:
      return grpc::StatusCode::PERMISSION_DENIED;
    case core::StatusCode::kResourceExhausted:
      return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case core::StatusCode::kUnavailable:
      return grpc::StatusCode::UNAVAILABLE;
    case core::StatusCode::kInternal:
      return grpc::StatusCode::INTERNAL;
  }
  return grpc::StatusCode::UNKNOWN;
}

}  // namespace

std::string CapStatusMessage(const std::string& message) {
  if (message.size() <= kMaxStatusMessageBytes) return message;
  // The tail ("...(N more bytes)", at most 36 bytes) fits in the bytes kept free for it.
  constexpr size_t kKept = kMaxStatusMessageBytes - 40;
  return message.substr(0, kKept) + "...(" + std::to_string(message.size() - kKept) +
         " more bytes)";
}

grpc::Status ToGrpcStatus(const core::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return {ToGrpcCode(status.code()), CapStatusMessage(status.message())};
}

}  // namespace footfall::service

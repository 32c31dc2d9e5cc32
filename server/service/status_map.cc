#include "server/service/status_map.h"

namespace footfall::service {

grpc::Status ToGrpcStatus(const core::Status& status) {
  switch (status.code()) {
    case core::StatusCode::kOk:
      return grpc::Status::OK;
    case core::StatusCode::kInvalidArgument:
      return {grpc::StatusCode::INVALID_ARGUMENT, status.message()};
    case core::StatusCode::kNotFound:
      return {grpc::StatusCode::NOT_FOUND, status.message()};
    case core::StatusCode::kPermissionDenied:
      return {grpc::StatusCode::PERMISSION_DENIED, status.message()};
    case core::StatusCode::kResourceExhausted:
      return {grpc::StatusCode::RESOURCE_EXHAUSTED, status.message()};
    case core::StatusCode::kUnavailable:
      return {grpc::StatusCode::UNAVAILABLE, status.message()};
    case core::StatusCode::kInternal:
      return {grpc::StatusCode::INTERNAL, status.message()};
  }
  return {grpc::StatusCode::UNKNOWN, status.message()};
}

}  // namespace footfall::service

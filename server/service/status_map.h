// The one mapping from core::Status to grpc::Status. No other file converts status codes.
#pragma once

#include <grpcpp/support/status.h>

#include "server/core/status.h"

namespace footfall::service {

grpc::Status ToGrpcStatus(const core::Status& status);

}  // namespace footfall::service

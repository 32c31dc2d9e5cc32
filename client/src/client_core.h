// What a Client and its Sessions share: the channel, the stubs and the options. Held by
// shared_ptr so that a Session may outlive its Client. Internal to the client library.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "footfall/client.h"
#include "footfall/status.h"
#include "footfall/v1/level.grpc.pb.h"
#include "footfall/v1/placement.grpc.pb.h"

namespace footfall::client {

struct ClientCore {
  std::string address;
  ClientOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<::footfall::v1::LevelService::Stub> levels;
  std::unique_ptr<::footfall::v1::FootPlacementService::Stub> placement;

  // Every call and stream of this client goes through here before it starts: it carries
  // `authorization: Bearer TOKEN` when ClientOptions::auth_token is set.
  void Authorize(grpc::ClientContext* context) const {
    if (!options.auth_token.empty()) context->AddMetadata("authorization", bearer);
  }
  std::string bearer;  // "Bearer " + options.auth_token, built once by Connect
};

// grpc::Status -> Status (the codes share their values).
inline Status FromGrpc(const grpc::Status& status) {
  if (status.ok()) return Status::Ok();
  return {static_cast<StatusCode>(status.error_code()), status.error_message()};
}

}  // namespace footfall::client

// A real footfall server on a real port (127.0.0.1:0, then the selected port) for service
// tests, with a temporary asset root, and stubs whose calls all carry deadlines.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>

#include "footfall/v1/level.grpc.pb.h"
#include "footfall/v1/placement.grpc.pb.h"
#include "server/service/server.h"
#include "tests/test_time.h"

namespace footfall::testing {

namespace pb = ::footfall::v1;

// Sets a deadline `ms` from now, times kWaitScale (every test call has one).
inline void SetDeadline(grpc::ClientContext* context, int ms = 10000) {
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::milliseconds(ScaledWaitMs(ms)));
}

// A fresh temporary folder, removed with the object.
class TempDir {
 public:
  TempDir() {
    std::random_device random;
    path_ = std::filesystem::temp_directory_path() /
            ("footfall-test-" + std::to_string(random()) + std::to_string(random()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }
  // Writes `contents` to path()/name and returns the full path.
  std::filesystem::path Write(const std::string& name, const std::string& contents) const {
    const std::filesystem::path file = path_ / name;
    std::filesystem::create_directories(file.parent_path());
    std::ofstream(file, std::ios::binary) << contents;
    return file;
  }

 private:
  std::filesystem::path path_;
};

class ServerTest : public ::testing::Test {
 protected:
  // Override to change options before the server starts (asset_root is the TempDir).
  virtual void Configure(service::ServerOptions*) {}

  void SetUp() override {
    service::ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.asset_root = assets_.path();
    options.threads = 2;
    // The upload watchdog's limits are waits for a client that is sending: scaled like the
    // deadlines (under TSan, on a machine at load 12, the 50 MB upload once had 30 s between two
    // chunks and was ended by the default idle limit). A test of the limits sets its own in
    // Configure, unscaled.
    options.limits.upload_max_idle_s *= kWaitScale;
    options.limits.upload_max_open_s *= kWaitScale;
    Configure(&options);
    auto server = service::Server::Start(options);
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_ = std::move(*server);
    ASSERT_GT(server_->port(), 0);
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    levels_ = pb::LevelService::NewStub(channel_);
    placement_ = pb::FootPlacementService::NewStub(channel_);
  }
  void TearDown() override {
    if (server_) server_->Shutdown();
  }

  pb::ListLevelsResponse ListLevels() {
    grpc::ClientContext context;
    SetDeadline(&context);
    pb::ListLevelsResponse response;
    EXPECT_TRUE(levels_->ListLevels(&context, {}, &response).ok());
    return response;
  }

  grpc::Status Load(const std::string& id, const std::string& path, pb::LevelInfo* info) {
    grpc::ClientContext context;
    SetDeadline(&context, 60000);
    pb::LoadLevelRequest request;
    request.set_level_id(id);
    request.set_path(path);
    return levels_->LoadLevel(&context, request, info);
  }

  grpc::Status Correct(const pb::PoseFrame& frame, pb::CorrectionFrame* answer) {
    grpc::ClientContext context;
    SetDeadline(&context);
    return placement_->Correct(&context, frame, answer);
  }

  // One ray straight down from (x, y, z).
  grpc::Status RaycastDown(const std::string& id, float x, float y, float z, pb::RayHit* hit,
                           uint64_t* version = nullptr, std::optional<uint32_t> mask = {}) {
    grpc::ClientContext context;
    SetDeadline(&context);
    pb::RaycastRequest request;
    request.set_level_id(id);
    pb::Ray* ray = request.add_rays();
    ray->mutable_origin()->set_x(x);
    ray->mutable_origin()->set_y(y);
    ray->mutable_origin()->set_z(z);
    ray->mutable_direction()->set_y(-1.0f);
    if (mask) ray->set_layer_mask(*mask);
    pb::RaycastResponse response;
    grpc::Status status = levels_->Raycast(&context, request, &response);
    if (status.ok()) {
      *hit = response.hits(0);
      if (version) *version = response.level_version();
    }
    return status;
  }

  TempDir assets_;
  std::unique_ptr<service::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pb::LevelService::Stub> levels_;
  std::unique_ptr<pb::FootPlacementService::Stub> placement_;
};

}  // namespace footfall::testing

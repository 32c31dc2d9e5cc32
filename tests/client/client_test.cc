// footfall::Client against a real footfall-server process: connecting (TCP, unix socket, no
// server), the level calls, chunked uploads, raycasts in an engine frame, and errors as Status.
#include "footfall/client.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>

#include "tests/client/frames.h"
#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;

// A TCP port on 127.0.0.1 that nothing listens on (bound, then released).
int UnusedPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address));
  socklen_t length = sizeof(address);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

// A flat grid of cells x cells quads of 0.5 m at height y_m (canonical frame, meters), wound
// counter-clockwise seen from above: 2 * cells^2 triangles.
Mesh FlatGrid(uint32_t cells, float y_m) {
  Mesh mesh;
  for (uint32_t z = 0; z <= cells; ++z) {
    for (uint32_t x = 0; x <= cells; ++x) {
      mesh.positions.insert(mesh.positions.end(), {x * 0.5f, y_m, z * 0.5f});
    }
  }
  for (uint32_t z = 0; z < cells; ++z) {
    for (uint32_t x = 0; x < cells; ++x) {
      const uint32_t a = z * (cells + 1) + x, b = a + 1, c = a + cells + 1, d = c + 1;
      mesh.indices.insert(mesh.indices.end(), {a, c, d, a, d, b});
    }
  }
  return mesh;
}

class ClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(server_.address().empty()) << server_.log();
    auto client = Client::Connect(server_.address(), TestClientOptions());
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    client_ = std::move(*client);
  }
  ServerProcess server_;
  std::unique_ptr<Client> client_;
};

TEST(ClientConnect, FailsWithUnavailableWithinItsTimeoutWhenNoServerListens) {
  ClientOptions options;
  options.connect_timeout = milliseconds(300);
  auto client = Client::Connect("127.0.0.1:" + std::to_string(UnusedPort()), options);
  ASSERT_FALSE(client.ok());
  EXPECT_EQ(client.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(client.status().message(), HasSubstr("no footfall server at 127.0.0.1:"));
}

TEST(ClientConnect, SucceedsWithoutAServerWhenTheConnectionIsNotRequired) {
  ClientOptions options;
  options.connect_timeout = milliseconds(0);
  options.require_connection = false;
  auto client = Client::Connect("127.0.0.1:" + std::to_string(UnusedPort()), options);
  ASSERT_TRUE(client.ok());
  EXPECT_FALSE((*client)->connected());
  // Calls then fail with a status within their deadline, never hang.
  auto levels = (*client)->ListLevels(milliseconds(300));
  EXPECT_FALSE(levels.ok());
}

TEST(ClientConnect, RefusesAnEmptyAddressAndBadOptions) {
  EXPECT_EQ(Client::Connect("").status().code(), StatusCode::kInvalidArgument);
  ClientOptions options;
  options.upload_chunk_bytes = 10;
  EXPECT_THAT(Client::Connect("127.0.0.1:1", options).status().message(),
              HasSubstr("upload_chunk_bytes"));
}

TEST(ClientConnect, ReachesAServerOnAUnixSocket) {
  ScratchDir dir;
  const std::string socket = "unix:" + (dir.path() / "footfall.sock").string();
  ChildProcess server(BinDir() / "footfall-server", {"--listen", socket}, dir.path() / "log");
  ClientOptions options;
  options.connect_timeout = milliseconds(10000);
  auto client = Client::Connect(socket, options);
  ASSERT_TRUE(client.ok()) << client.status().ToString() << server.Output();
  auto levels = (*client)->ListLevels();
  ASSERT_TRUE(levels.ok()) << levels.status().ToString();
  ASSERT_EQ(levels->size(), 1u);
  EXPECT_EQ((*levels)[0].level_id, "demo");
}

TEST_F(ClientTest, ListsTheDemoLevelLoadsAFileAndUnloadsIt) {
  server_.scratch().Write("floor.obj",
                          "v -5 1 -5\nv 5 1 -5\nv 5 1 5\nv -5 1 5\nf 1 2 3\nf 1 3 4\n");
  LoadLevelRequest request;
  request.level_id = "floor";
  request.path = "floor.obj";
  auto info = client_->LoadLevel(request);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->level_id, "floor");
  EXPECT_EQ(info->version, 1u);
  EXPECT_EQ(info->triangle_count, 2u);
  EXPECT_FLOAT_EQ(info->bounds_max.y, 1.0f);

  auto levels = client_->ListLevels();
  ASSERT_TRUE(levels.ok());
  std::vector<std::string> ids;
  for (const LevelInfo& l : *levels) ids.push_back(l.level_id);
  EXPECT_THAT(ids, ::testing::UnorderedElementsAre("demo", "floor"));

  EXPECT_TRUE(client_->UnloadLevel("floor").ok());
  EXPECT_EQ(client_->UnloadLevel("floor").code(), StatusCode::kNotFound);
}

TEST_F(ClientTest, ReportsServerErrorsAsStatusWithTheServersMessage) {
  LoadLevelRequest missing;
  missing.level_id = "x";
  missing.path = "missing.obj";
  auto info = client_->LoadLevel(missing);
  EXPECT_FALSE(info.ok());
  EXPECT_THAT(info.status().message(), HasSubstr("missing.obj"));
  LoadLevelRequest outside;
  outside.level_id = "x";
  outside.path = "../../etc/passwd";
  EXPECT_EQ(client_->LoadLevel(outside).status().code(), StatusCode::kPermissionDenied);
  EXPECT_EQ(client_->Raycast("nope", {Ray{}}).status().code(), StatusCode::kNotFound);
}

// A 60 x 60 grid of quads (7,200 triangles) uploaded in 1 KiB chunks (about 21 triangles each):
// the server builds one level with every triangle, and rays hit it where it is.
TEST_F(ClientTest, UploadsALargeMeshInManySelfContainedChunks) {
  ClientOptions options = TestClientOptions();
  options.upload_chunk_bytes = 1024;
  auto small_chunks = Client::Connect(server_.address(), options);
  ASSERT_TRUE(small_chunks.ok());
  UploadLevelRequest request;
  request.level_id = "grid";
  constexpr uint32_t kCells = 60;
  Mesh& mesh = request.meshes.emplace_back(FlatGrid(kCells, 0.25f));
  mesh.name = "grid";
  mesh.layer = 2;
  auto info = (*small_chunks)->UploadLevel(request);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->triangle_count, 2u * kCells * kCells);
  EXPECT_EQ(info->layer_triangle_counts.at(2), 2u * kCells * kCells);

  Ray down;
  down.origin = {12.3f, 5.0f, 20.1f};
  down.direction = {0, -1, 0};
  Ray miss = down;
  miss.origin.x = -3.0f;
  auto hits = client_->Raycast("grid", {down, miss});
  ASSERT_TRUE(hits.ok()) << hits.status().ToString();
  ASSERT_EQ(hits->hits.size(), 2u);
  EXPECT_TRUE(hits->hits[0].hit);
  EXPECT_NEAR(hits->hits[0].point.y, 0.25f, 1e-4f);
  EXPECT_EQ(hits->hits[0].layer, 2u);
  EXPECT_FALSE(hits->hits[1].hit);
}

TEST_F(ClientTest, RefusesAMalformedMeshBeforeSendingAnything) {
  UploadLevelRequest request = FloorLevel("bad", 0.0f);
  request.meshes[0].indices.back() = 17;
  auto info = client_->UploadLevel(request);
  EXPECT_EQ(info.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(info.status().message(), HasSubstr("meshes[0].indices[5] is 17"));
  auto levels = client_->ListLevels();
  ASSERT_TRUE(levels.ok());
  EXPECT_EQ(levels->size(), 1u);  // only the demo level
}

// A floor uploaded in Unreal coordinates (centimeters, Z up) is hit by a ray cast in Unreal
// coordinates, and the hit comes back in centimeters with the normal along Unreal's +Z.
TEST_F(ClientTest, UploadsAndRaycastsInAnEngineFrame) {
  UploadLevelRequest request;
  request.level_id = "ue";
  Mesh& mesh = request.meshes.emplace_back();
  mesh.positions = {-500, -500, 30, 500, -500, 30, 500, 500, 30, -500, 500, 30};  // z = 30 cm
  mesh.indices = {0, 1, 2, 0, 2, 3};
  auto info = client_->UploadLevel(request, EngineFrame::kUnreal);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_NEAR(info->bounds_max.y, 0.3f, 1e-6f);  // LevelInfo is canonical: meters, Y up
  Ray down;
  down.origin = {120, -40, 200};
  down.direction = {0, 0, -1};
  auto hits = client_->Raycast("ue", {down}, EngineFrame::kUnreal);
  ASSERT_TRUE(hits.ok()) << hits.status().ToString();
  const RayHit& hit = hits->hits.at(0);
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.distance_m, 170.0f, 1e-2f);  // centimeters
  EXPECT_NEAR(hit.point.x, 120.0f, 1e-2f);
  EXPECT_NEAR(hit.point.y, -40.0f, 1e-2f);
  EXPECT_NEAR(hit.point.z, 30.0f, 1e-2f);
  EXPECT_NEAR(hit.normal.z, 1.0f, 1e-5f);
}

TEST_F(ClientTest, EveryCallHasADeadline) {
  // A deadline far too short for the work: the call returns DEADLINE_EXCEEDED instead of waiting.
  // (Not a 0 ms call: gRPC may judge a deadline of "now" against a clock it read a moment
  // earlier, and a fast loopback answer then beats it.) An upload of 80,000 triangles takes
  // tens of milliseconds to send, parse and build; 1 ms is not enough.
  UploadLevelRequest request;
  request.level_id = "slow";
  request.meshes.push_back(FlatGrid(200, 0.0f));
  auto info = client_->UploadLevel(request, EngineFrame::kCanonical, milliseconds(1));
  EXPECT_EQ(info.status().code(), StatusCode::kDeadlineExceeded) << info.status().ToString();
}

}  // namespace
}  // namespace footfall::testing

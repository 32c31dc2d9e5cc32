// The footfall-server binary as an operator runs it: flags, health, reflection, signals.
// Links only the protos (never the server code), so it also proves the wire contract.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "footfall/v1/level.grpc.pb.h"
#include "footfall/v1/placement.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/test_data.h"
#include "tests/test_time.h"

namespace footfall::testing {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::Not;
namespace health = ::grpc::health::v1;
namespace reflection = ::grpc::reflection::v1alpha;
namespace pb = ::footfall::v1;

// A deadline `ms` from now, times kWaitScale.
void SetDeadline(grpc::ClientContext* context, int ms = 10000) {
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::milliseconds(ScaledWaitMs(ms)));
}

// footfall-server as a child process; its stdout is read until it names its address.
class ServerProcess {
 public:
  explicit ServerProcess(std::vector<std::string> args) {
    int out[2];
    EXPECT_EQ(pipe(out), 0);
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      dup2(out[1], STDERR_FILENO);
      close(out[0]);
      const std::string binary = (BinDir() / "footfall-server").string();
      std::vector<char*> argv{const_cast<char*>(binary.c_str())};
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    output_ = fdopen(out[0], "r");
  }
  ~ServerProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (output_) fclose(output_);
  }

  // Reads lines until "listening on ADDR"; returns ADDR, or "" if the process ended first.
  std::string WaitForAddress() {
    char line[4096];
    while (fgets(line, sizeof(line), output_)) {
      log_ += line;
      std::string s(line);
      const std::string marker = "listening on ";
      if (auto at = s.find(marker); at != std::string::npos) {
        std::string address = s.substr(at + marker.size());
        while (!address.empty() && (address.back() == '\n' || address.back() == '\r')) {
          address.pop_back();
        }
        return address;
      }
    }
    return "";
  }

  // Waits for exit; returns the exit code (or -signal).
  int Wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    exited_ = true;
    char line[4096];
    while (fgets(line, sizeof(line), output_)) log_ += line;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }
  void Signal(int sig) { kill(pid_, sig); }
  const std::string& log() const { return log_; }

 private:
  pid_t pid_ = -1;
  FILE* output_ = nullptr;
  bool exited_ = false;
  std::string log_;
};

health::HealthCheckResponse::ServingStatus Health(const std::shared_ptr<grpc::Channel>& channel,
                                                  const std::string& service) {
  auto stub = health::Health::NewStub(channel);
  grpc::ClientContext context;
  SetDeadline(&context);
  health::HealthCheckRequest request;
  request.set_service(service);
  health::HealthCheckResponse response;
  grpc::Status status = stub->Check(&context, request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response.status();
}

TEST(ServerBinary, ServesTheDemoLevelWithHealthAndReflection) {
  ServerProcess server({"--listen", "127.0.0.1:0"});
  const std::string address = server.WaitForAddress();
  ASSERT_FALSE(address.empty()) << server.log();
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  EXPECT_EQ(Health(channel, ""), health::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(channel, "footfall.v1.FootPlacementService"),
            health::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(channel, "footfall.v1.LevelService"), health::HealthCheckResponse::SERVING);

  auto stub = reflection::ServerReflection::NewStub(channel);
  grpc::ClientContext context;
  SetDeadline(&context);
  auto stream = stub->ServerReflectionInfo(&context);
  reflection::ServerReflectionRequest request;
  request.set_list_services("*");
  ASSERT_TRUE(stream->Write(request));
  reflection::ServerReflectionResponse response;
  ASSERT_TRUE(stream->Read(&response));
  std::vector<std::string> names;
  for (const auto& s : response.list_services_response().service()) names.push_back(s.name());
  EXPECT_THAT(names, Contains("footfall.v1.LevelService"));
  EXPECT_THAT(names, Contains("footfall.v1.FootPlacementService"));
  EXPECT_THAT(names, Contains("grpc.health.v1.Health"));
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());

  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(), 0) << server.log();
}

TEST(ServerBinary, SigtermFinishesOpenStreamsWithUnavailableAndExitsZero) {
  ServerProcess server({"--listen", "127.0.0.1:0"});
  const std::string address = server.WaitForAddress();
  ASSERT_FALSE(address.empty()) << server.log();
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  auto stub = pb::FootPlacementService::NewStub(channel);
  grpc::ClientContext context;
  SetDeadline(&context, 20000);
  auto stream = stub->StreamCorrections(&context);
  pb::PoseFrame frame;
  frame.set_level_id("demo");
  frame.set_frame_id(1);
  ASSERT_TRUE(stream->Write(frame));
  pb::CorrectionFrame answer;
  ASSERT_TRUE(stream->Read(&answer));
  EXPECT_EQ(answer.frame_id(), 1u);

  server.Signal(SIGTERM);
  while (stream->Read(&answer)) {
  }
  grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  EXPECT_EQ(server.Wait(), 0) << server.log();
}

TEST(ServerBinary, ListensOnAUnixSocket) {
  const std::string socket = "/tmp/footfall-test-" + std::to_string(getpid()) + ".sock";
  ServerProcess server({"--listen", "unix:" + socket});
  const std::string address = server.WaitForAddress();
  ASSERT_EQ(address, "unix:" + socket) << server.log();
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  EXPECT_EQ(Health(channel, ""), health::HealthCheckResponse::SERVING);
  server.Signal(SIGINT);
  EXPECT_EQ(server.Wait(), 0) << server.log();
  unlink(socket.c_str());
}

TEST(ServerBinary, LoadsStartupLevelsFromTheAssetRoot) {
  FOOTFALL_REQUIRE_DATA("levels/nav_test.obj");
  ServerProcess server({"--listen", "127.0.0.1:0", "--asset-root", DataPath("levels").string(),
                        "--level", "nav=nav_test.obj", "--no-demo"});
  const std::string address = server.WaitForAddress();
  ASSERT_FALSE(address.empty()) << server.log();
  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(), 0);
  EXPECT_THAT(server.log(), HasSubstr("level 'nav' v1: 1612 triangles"));
  EXPECT_THAT(server.log(), Not(HasSubstr("'demo'")));
}

TEST(ServerBinary, AStartupLevelThatDoesNotLoadStopsTheServerWithItsName) {
  ServerProcess server({"--listen", "127.0.0.1:0", "--level", "x=missing.obj"});
  EXPECT_EQ(server.WaitForAddress(), "");
  EXPECT_NE(server.Wait(), 0);
  EXPECT_THAT(server.log(), HasSubstr("missing.obj"));
}

TEST(ServerBinary, BadFlagsAreRefused) {
  ServerProcess server({"--level", "no-equals-sign"});
  EXPECT_EQ(server.WaitForAddress(), "");
  EXPECT_NE(server.Wait(), 0);
  EXPECT_THAT(server.log(), HasSubstr("ID=PATH"));
}

// A folder of its own under /tmp, removed with the object.
class ScratchFolder {
 public:
  ScratchFolder() {
    char pattern[] = "/tmp/footfall-binary-test-XXXXXX";
    path_ = mkdtemp(pattern);
  }
  ~ScratchFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  std::string Write(const std::string& name, const std::string& contents) const {
    const std::filesystem::path file = path_ / name;
    std::ofstream(file, std::ios::binary) << contents;
    return file.string();
  }

 private:
  std::filesystem::path path_;
};

grpc::Status ListLevels(const std::shared_ptr<grpc::Channel>& channel, const std::string& token) {
  auto stub = pb::LevelService::NewStub(channel);
  grpc::ClientContext context;
  SetDeadline(&context, 5000);
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
  pb::ListLevelsResponse response;
  return stub->ListLevels(&context, {}, &response);
}

TEST(ServerBinary, SighupReloadsTheTokenFileAndNoTokenIsEverLogged) {
  ScratchFolder scratch;
  const std::string tokens = scratch.Write("tokens", "# operators\nold-token-5a1f\n");
  ServerProcess server({"--listen", "127.0.0.1:0", "--auth-token-file", tokens});
  const std::string address = server.WaitForAddress();
  ASSERT_FALSE(address.empty()) << server.log();
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  EXPECT_EQ(Health(channel, ""), health::HealthCheckResponse::SERVING);  // needs no token
  EXPECT_EQ(ListLevels(channel, "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(ListLevels(channel, "old-token-5a1f").ok());

  scratch.Write("tokens", "new-token-9c3e\n");
  server.Signal(SIGHUP);
  // The reload happens on the signal thread: wait (bounded) until the new token is taken.
  bool reloaded = false;
  for (int attempt = 0; attempt < 200 && !reloaded; ++attempt) {
    reloaded = ListLevels(channel, "new-token-9c3e").ok();
    if (!reloaded) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  EXPECT_TRUE(reloaded);
  EXPECT_EQ(ListLevels(channel, "old-token-5a1f").error_code(), grpc::StatusCode::UNAUTHENTICATED);

  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(), 0) << server.log();
  EXPECT_THAT(server.log(), HasSubstr("SIGHUP: token files reloaded"));
  EXPECT_THAT(server.log(), Not(HasSubstr("old-token-5a1f")));
  EXPECT_THAT(server.log(), Not(HasSubstr("new-token-9c3e")));
}

TEST(ServerBinary, NoReflectionTurnsReflectionOff) {
  ServerProcess server({"--listen", "127.0.0.1:0", "--no-reflection"});
  const std::string address = server.WaitForAddress();
  ASSERT_FALSE(address.empty()) << server.log();
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  EXPECT_EQ(Health(channel, ""), health::HealthCheckResponse::SERVING);
  auto stub = reflection::ServerReflection::NewStub(channel);
  grpc::ClientContext context;
  SetDeadline(&context);
  auto stream = stub->ServerReflectionInfo(&context);
  reflection::ServerReflectionRequest request;
  request.set_list_services("*");
  stream->Write(request);
  reflection::ServerReflectionResponse response;
  EXPECT_FALSE(stream->Read(&response));
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNIMPLEMENTED);
  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(), 0) << server.log();
}

TEST(ServerBinary, PlaintextOnANonLoopbackAddressNeedsInsecure) {
  {
    ServerProcess refused({"--listen", "0.0.0.0:0"});
    EXPECT_EQ(refused.WaitForAddress(), "");
    EXPECT_NE(refused.Wait(), 0);
    EXPECT_THAT(refused.log(), HasSubstr("refusing to serve plaintext on 0.0.0.0:0"));
    EXPECT_THAT(refused.log(), HasSubstr("--insecure"));
  }
  ServerProcess server({"--listen", "0.0.0.0:0", "--insecure"});
  const std::string address = server.WaitForAddress();
  ASSERT_FALSE(address.empty()) << server.log();
  EXPECT_THAT(server.log(), HasSubstr("PLAINTEXT"));
  const std::string port = address.substr(address.rfind(':') + 1);
  auto channel = grpc::CreateChannel("127.0.0.1:" + port, grpc::InsecureChannelCredentials());
  EXPECT_EQ(Health(channel, ""), health::HealthCheckResponse::SERVING);
  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(), 0) << server.log();
}

}  // namespace
}  // namespace footfall::testing

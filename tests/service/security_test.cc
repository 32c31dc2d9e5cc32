// The server's door (issue 11, security): TLS, mutual TLS, bearer tokens (full access and
// read-only, reloaded), reflection on and off, and which listen addresses may serve plaintext.
// Real servers on port 0, real stubs with deadlines, certificates made by openssl at test time.
// Health and reflection are called through generic stubs with hand-encoded messages: this binary
// links grpc++_reflection, whose descriptors may not be linked twice (footfall::grpc_std_proto).
#include <gmock/gmock.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "server/service/token_auth.h"
#include "server/service/transport_security.h"
#include "tests/service/test_server.h"
#include "tests/test_certs.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kFullToken = "full-7f3a9c1e";
constexpr const char* kReadOnlyToken = "ro-2b8d4e6f";
constexpr const char* kTriangleObj = "v 0 0 0\nv 1 0 0\nv 0 0 -1\nf 1 2 3\n";

// A unary call through a generic stub (raw bytes in and out).
grpc::Status GenericCall(const std::shared_ptr<grpc::Channel>& channel, const std::string& method,
                         const std::string& request_bytes, std::string* response_bytes,
                         const std::optional<std::string>& token = std::nullopt) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  SetDeadline(&context, 5000);
  if (token) context.AddMetadata("authorization", "Bearer " + *token);
  grpc::Slice slice(request_bytes);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  std::mutex mutex;
  std::condition_variable done_cv;
  bool done = false;
  grpc::Status result;
  stub.UnaryCall(&context, method, grpc::StubOptions(), &request, &response,
                 [&](grpc::Status status) {
                   std::lock_guard lock(mutex);
                   result = std::move(status);
                   done = true;
                   done_cv.notify_all();
                 });
  std::unique_lock lock(mutex);
  done_cv.wait(lock, [&] { return done; });
  if (result.ok() && response_bytes) {
    std::vector<grpc::Slice> slices;
    (void)response.Dump(&slices);
    response_bytes->clear();
    for (const grpc::Slice& s : slices) {
      response_bytes->append(reinterpret_cast<const char*>(s.begin()), s.size());
    }
  }
  return result;
}

// grpc.health.v1.Health/Check for the whole server (empty request); SERVING is status 1,
// encoded as field 1 varint 1.
grpc::Status HealthCheck(const std::shared_ptr<grpc::Channel>& channel, bool* serving) {
  std::string response;
  grpc::Status status = GenericCall(channel, "/grpc.health.v1.Health/Check", "", &response);
  *serving = response == std::string("\x08\x01", 2);
  return status;
}

// One grpc.reflection list_services request ("*": field 7, string) and its answer.
grpc::Status ListServicesByReflection(const std::shared_ptr<grpc::Channel>& channel,
                                      const std::optional<std::string>& token,
                                      std::string* response) {
  return GenericCall(channel, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                     std::string("\x3a\x01*", 3), response, token);
}

grpc::Status ListLevelsWith(const std::shared_ptr<grpc::Channel>& channel,
                            const std::optional<std::string>& token,
                            pb::ListLevelsResponse* response = nullptr) {
  auto stub = pb::LevelService::NewStub(channel);
  grpc::ClientContext context;
  SetDeadline(&context, 5000);
  if (token) context.AddMetadata("authorization", "Bearer " + *token);
  pb::ListLevelsResponse ignored;
  return stub->ListLevels(&context, {}, response ? response : &ignored);
}

std::shared_ptr<grpc::Channel> TlsChannel(const std::string& address, const std::string& roots,
                                          const std::string& cert = "",
                                          const std::string& key = "") {
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = roots;
  ssl.pem_cert_chain = cert;
  ssl.pem_private_key = key;
  return grpc::CreateChannel(address, grpc::SslCredentials(ssl));
}

std::shared_ptr<grpc::Channel> PlainChannel(const std::string& address) {
  return grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
}

// A one-character frame on the demo level.
pb::PoseFrame DemoFrame() {
  pb::PoseFrame frame;
  frame.set_level_id("demo");
  frame.set_frame_id(1);
  pb::CharacterPose* character = frame.add_characters();
  character->set_character_id(7);
  character->mutable_root_rotation()->set_w(1.0f);
  pb::FootPose* foot = character->add_feet();
  foot->mutable_ankle_position()->set_y(0.1f);
  foot->mutable_ankle_rotation()->set_w(1.0f);
  return frame;
}

class SecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    certs_dir_ = new TempDir();
    certs_ = new std::optional<TestCertificates>(MakeTestCertificates(certs_dir_->path()));
  }
  static void TearDownTestSuite() {
    delete certs_;
    delete certs_dir_;
  }
  void SetUp() override { ASSERT_TRUE(certs_->has_value()) << "no test certificates"; }
  void TearDown() override {
    if (server_) server_->Shutdown();
  }

  const TestCertificates& certs() const { return **certs_; }

  service::ServerOptions Options() const {
    service::ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.asset_root = assets_.path();
    options.threads = 2;
    return options;
  }
  service::ServerOptions WithTokens(service::ServerOptions options) {
    options.security.auth_token_file =
        scratch_.Write("tokens", std::string("# full access\n\n  ") + kFullToken + "  \n");
    options.security.read_only_token_file =
        scratch_.Write("read_only_tokens", std::string(kReadOnlyToken) + "\n");
    return options;
  }
  service::ServerOptions WithTls(service::ServerOptions options, bool mutual = false) const {
    options.security.tls_cert_file = certs().server_cert_file;
    options.security.tls_key_file = certs().server_key_file;
    if (mutual) options.security.tls_client_ca_file = certs().ca_file;
    return options;
  }
  // Starts the server (a failure to start fails the test).
  void Start(const service::ServerOptions& options) {
    auto server = service::Server::Start(options);
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_ = std::move(*server);
  }
  std::string LocalhostAddress() const { return "localhost:" + std::to_string(server_->port()); }

  TempDir assets_;
  TempDir scratch_;
  std::unique_ptr<service::Server> server_;
  static TempDir* certs_dir_;
  static std::optional<TestCertificates>* certs_;
};
TempDir* SecurityTest::certs_dir_ = nullptr;
std::optional<TestCertificates>* SecurityTest::certs_ = nullptr;

// ---- TLS and mutual TLS ---------------------------------------------------------------------

TEST_F(SecurityTest, TlsCallsSucceedWithTheServersCaAndFailWithoutIt) {
  ASSERT_NO_FATAL_FAILURE(Start(WithTls(Options())));
  // By name and by IP: the server certificate carries both as subjectAltName.
  EXPECT_TRUE(ListLevelsWith(TlsChannel(LocalhostAddress(), certs().ca_pem), {}).ok());
  grpc::Status by_ip = ListLevelsWith(TlsChannel(server_->address(), certs().ca_pem), {});
  EXPECT_TRUE(by_ip.ok()) << by_ip.error_message();

  // No CA (gRPC's default roots), another CA, or plaintext: no call gets through.
  EXPECT_EQ(ListLevelsWith(TlsChannel(LocalhostAddress(), ""), {}).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(ListLevelsWith(TlsChannel(LocalhostAddress(), certs().other_ca_pem), {}).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(ListLevelsWith(PlainChannel(server_->address()), {}).error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

TEST_F(SecurityTest, MutualTlsRefusesAClientWithoutACertificate) {
  ASSERT_NO_FATAL_FAILURE(Start(WithTls(Options(), /*mutual=*/true)));
  EXPECT_EQ(ListLevelsWith(TlsChannel(LocalhostAddress(), certs().ca_pem), {}).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  // A certificate the client CA did not sign (the server's own key pair is signed by the same CA
  // but is only for serverAuth; a self-signed CA certificate is signed by no trusted CA).
  const std::string other_ca_key = ReadTextFile(certs_dir_->path() / "other_ca.key");
  EXPECT_EQ(
      ListLevelsWith(
          TlsChannel(LocalhostAddress(), certs().ca_pem, certs().other_ca_pem, other_ca_key), {})
          .error_code(),
      grpc::StatusCode::UNAVAILABLE);
  grpc::Status with_cert =
      ListLevelsWith(TlsChannel(LocalhostAddress(), certs().ca_pem, certs().client_cert_pem,
                                certs().client_key_pem),
                     {});
  EXPECT_TRUE(with_cert.ok()) << with_cert.error_message();
}

TEST_F(SecurityTest, BadTlsOptionsStopTheServerNamingTheFlag) {
  service::ServerOptions cert_only = Options();
  cert_only.security.tls_cert_file = certs().server_cert_file;
  auto started = service::Server::Start(cert_only);
  ASSERT_FALSE(started.ok());
  EXPECT_THAT(started.status().message(), HasSubstr("--tls-key"));

  service::ServerOptions ca_only = Options();
  ca_only.security.tls_client_ca_file = certs().ca_file;
  started = service::Server::Start(ca_only);
  ASSERT_FALSE(started.ok());
  EXPECT_THAT(started.status().message(), HasSubstr("--tls-client-ca needs --tls-cert"));

  service::ServerOptions missing = WithTls(Options());
  missing.security.tls_key_file = scratch_.path() / "no-such.key";
  started = service::Server::Start(missing);
  ASSERT_FALSE(started.ok());
  EXPECT_THAT(started.status().message(), HasSubstr("no-such.key"));

  service::ServerOptions not_pem = WithTls(Options());
  not_pem.security.tls_cert_file = scratch_.Write("garbage.pem", "not a certificate");
  started = service::Server::Start(not_pem);
  ASSERT_FALSE(started.ok());
  EXPECT_THAT(started.status().message(), HasSubstr("--tls-cert"));
  EXPECT_THAT(started.status().message(), HasSubstr("no PEM block"));
}

// ---- Tokens ------------------------------------------------------------------------------------

TEST_F(SecurityTest, CallsWithoutTheRightTokenAreUnauthenticatedAndHealthNeedsNone) {
  ASSERT_NO_FATAL_FAILURE(Start(WithTokens(Options())));
  auto channel = PlainChannel(server_->address());
  grpc::Status missing = ListLevelsWith(channel, std::nullopt);
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_THAT(missing.error_message(), HasSubstr("authorization: Bearer TOKEN"));
  grpc::Status wrong = ListLevelsWith(channel, std::string("full-7f3a9c1f"));
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_THAT(wrong.error_message(), Not(HasSubstr("full-7f3a9c1f")));  // never echoed
  EXPECT_EQ(ListLevelsWith(channel, std::string("")).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);

  {  // Not of the form "Bearer TOKEN".
    auto stub = pb::LevelService::NewStub(channel);
    grpc::ClientContext context;
    SetDeadline(&context);
    context.AddMetadata("authorization", std::string("Basic ") + kFullToken);
    pb::ListLevelsResponse response;
    EXPECT_EQ(stub->ListLevels(&context, {}, &response).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
  }

  pb::ListLevelsResponse levels;
  grpc::Status right = ListLevelsWith(channel, std::string(kFullToken), &levels);
  ASSERT_TRUE(right.ok()) << right.error_message();
  EXPECT_EQ(levels.levels_size(), 1);  // the demo level

  bool serving = false;
  grpc::Status health = HealthCheck(channel, &serving);
  ASSERT_TRUE(health.ok()) << health.error_message();
  EXPECT_TRUE(serving);
}

TEST_F(SecurityTest, ATokenFileThatDoesNotReadStopsTheServerNamingFlagAndFile) {
  service::ServerOptions options = Options();
  options.security.read_only_token_file = scratch_.path() / "missing-tokens";
  auto started = service::Server::Start(options);
  ASSERT_FALSE(started.ok());
  EXPECT_THAT(started.status().message(), HasSubstr("--read-only-token-file"));
  EXPECT_THAT(started.status().message(), HasSubstr("missing-tokens"));

  options.security.read_only_token_file.clear();
  options.security.auth_token_file = scratch_.Write("bad-tokens", "ok-token\nbad\x01token\n");
  started = service::Server::Start(options);
  ASSERT_FALSE(started.ok());
  EXPECT_THAT(started.status().message(), HasSubstr("--auth-token-file"));
  EXPECT_THAT(started.status().message(), HasSubstr("bad-tokens line 2"));
  EXPECT_THAT(started.status().message(), Not(HasSubstr("ok-token")));
}

TEST_F(SecurityTest, AStreamNeedsATokenToo) {
  ASSERT_NO_FATAL_FAILURE(Start(WithTokens(Options())));
  auto stub = pb::FootPlacementService::NewStub(PlainChannel(server_->address()));
  grpc::ClientContext context;
  SetDeadline(&context);
  auto stream = stub->StreamCorrections(&context);
  stream->Write(DemoFrame());
  pb::CorrectionFrame answer;
  EXPECT_FALSE(stream->Read(&answer));
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
}

TEST_F(SecurityTest, AReadOnlyTokenStreamsCorrectsAndRaycastsButChangesNoLevel) {
  assets_.Write("triangle.obj", kTriangleObj);
  ASSERT_NO_FATAL_FAILURE(Start(WithTokens(Options())));
  auto channel = PlainChannel(server_->address());
  auto placement = pb::FootPlacementService::NewStub(channel);
  auto levels = pb::LevelService::NewStub(channel);
  const std::string bearer = std::string("Bearer ") + kReadOnlyToken;

  {
    grpc::ClientContext context;
    SetDeadline(&context);
    context.AddMetadata("authorization", bearer);
    pb::CorrectionFrame answer;
    grpc::Status status = placement->Correct(&context, DemoFrame(), &answer);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(answer.characters_size(), 1);
  }
  {
    grpc::ClientContext context;
    SetDeadline(&context);
    context.AddMetadata("authorization", bearer);
    auto stream = placement->StreamCorrections(&context);
    ASSERT_TRUE(stream->Write(DemoFrame()));
    pb::CorrectionFrame answer;
    ASSERT_TRUE(stream->Read(&answer));
    EXPECT_EQ(answer.frame_id(), 1u);
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
  }
  {
    grpc::ClientContext context;
    SetDeadline(&context);
    context.AddMetadata("authorization", bearer);
    pb::RaycastRequest request;
    request.set_level_id("demo");
    pb::Ray* ray = request.add_rays();
    ray->mutable_origin()->set_y(5.0f);
    ray->mutable_direction()->set_y(-1.0f);
    pb::RaycastResponse response;
    EXPECT_TRUE(levels->Raycast(&context, request, &response).ok());
  }
  {
    grpc::ClientContext context;
    SetDeadline(&context);
    context.AddMetadata("authorization", bearer);
    pb::LevelInfo info;
    auto upload = levels->UploadLevel(&context, &info);
    pb::UploadLevelChunk chunk;
    chunk.mutable_header()->set_level_id("uploaded");
    upload->Write(chunk);
    upload->WritesDone();
    grpc::Status status = upload->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::PERMISSION_DENIED);
    EXPECT_THAT(status.error_message(), HasSubstr("UploadLevel needs a full-access token"));
  }
  {
    grpc::ClientContext context;
    SetDeadline(&context);
    context.AddMetadata("authorization", bearer);
    pb::LoadLevelRequest request;
    request.set_level_id("loaded");
    request.set_path("triangle.obj");
    pb::LevelInfo info;
    EXPECT_EQ(levels->LoadLevel(&context, request, &info).error_code(),
              grpc::StatusCode::PERMISSION_DENIED);
  }
  {
    grpc::ClientContext context;
    SetDeadline(&context);
    context.AddMetadata("authorization", bearer);
    pb::UnloadLevelRequest request;
    request.set_level_id("demo");
    pb::UnloadLevelResponse ignored;
    EXPECT_EQ(levels->UnloadLevel(&context, request, &ignored).error_code(),
              grpc::StatusCode::PERMISSION_DENIED);
  }
  pb::ListLevelsResponse listed;
  ASSERT_TRUE(ListLevelsWith(channel, std::string(kReadOnlyToken), &listed).ok());
  ASSERT_EQ(listed.levels_size(), 1);
  EXPECT_EQ(listed.levels(0).level_id(), "demo");  // nothing loaded, uploaded or unloaded

  // The same load with a full-access token works: it was the token that was refused.
  grpc::ClientContext context;
  SetDeadline(&context);
  context.AddMetadata("authorization", std::string("Bearer ") + kFullToken);
  pb::LoadLevelRequest request;
  request.set_level_id("loaded");
  request.set_path("triangle.obj");
  pb::LevelInfo info;
  grpc::Status loaded = levels->LoadLevel(&context, request, &info);
  EXPECT_TRUE(loaded.ok()) << loaded.error_message();
}

TEST_F(SecurityTest, ReloadTakesNewTokensAndDropsRemovedOnes) {
  service::ServerOptions options = WithTokens(Options());
  ASSERT_NO_FATAL_FAILURE(Start(options));
  auto channel = PlainChannel(server_->address());
  ASSERT_TRUE(ListLevelsWith(channel, std::string(kFullToken)).ok());
  scratch_.Write("tokens", "new-token-1\n");
  ASSERT_TRUE(server_->ReloadTokens().ok());
  EXPECT_TRUE(ListLevelsWith(channel, std::string("new-token-1")).ok());
  EXPECT_EQ(ListLevelsWith(channel, std::string(kFullToken)).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);

  // A file with a bad line keeps the tokens that were in force, and says where the line is.
  scratch_.Write("tokens", "new-token-2\nnot a token\n");
  core::Status failed = server_->ReloadTokens();
  EXPECT_FALSE(failed.ok());
  EXPECT_THAT(failed.message(), HasSubstr("line 2"));
  EXPECT_TRUE(ListLevelsWith(channel, std::string("new-token-1")).ok());
  EXPECT_EQ(ListLevelsWith(channel, std::string("new-token-2")).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);

  // Emptying a file revokes its last token (the read-only file still holds one).
  scratch_.Write("tokens", "# all full-access tokens withdrawn\n");
  ASSERT_TRUE(server_->ReloadTokens().ok());
  EXPECT_EQ(ListLevelsWith(channel, std::string("new-token-1")).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(ListLevelsWith(channel, std::string(kReadOnlyToken)).ok());
}

TEST_F(SecurityTest, TokensWorkOverMutualTlsAndOnAUnixSocket) {
  ASSERT_NO_FATAL_FAILURE(Start(WithTokens(WithTls(Options(), /*mutual=*/true))));
  auto tls = TlsChannel(LocalhostAddress(), certs().ca_pem, certs().client_cert_pem,
                        certs().client_key_pem);
  EXPECT_EQ(ListLevelsWith(tls, std::nullopt).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(ListLevelsWith(tls, std::string(kFullToken)).ok());
  server_->Shutdown();
  server_.reset();

  service::ServerOptions unix_socket = WithTokens(Options());
  unix_socket.listen = "unix:" + (scratch_.path() / "footfall.sock").string();
  ASSERT_NO_FATAL_FAILURE(Start(unix_socket));
  auto channel = PlainChannel(server_->address());
  EXPECT_EQ(ListLevelsWith(channel, std::nullopt).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(ListLevelsWith(channel, std::string(kFullToken)).ok());
}

TEST_F(SecurityTest, ReflectionNeedsATokenWhenTokensAreOn) {
  ASSERT_NO_FATAL_FAILURE(Start(WithTokens(Options())));
  auto channel = PlainChannel(server_->address());
  std::string response;
  EXPECT_EQ(ListServicesByReflection(channel, std::nullopt, &response).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  grpc::Status status = ListServicesByReflection(channel, std::string(kReadOnlyToken), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_THAT(response, HasSubstr("footfall.v1.LevelService"));
}

TEST_F(SecurityTest, NoReflectionRemovesTheReflectionService) {
  service::ServerOptions options = Options();
  options.security.reflection = false;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  auto channel = PlainChannel(server_->address());
  std::string response;
  EXPECT_EQ(ListServicesByReflection(channel, std::nullopt, &response).error_code(),
            grpc::StatusCode::UNIMPLEMENTED);
  EXPECT_TRUE(ListLevelsWith(channel, std::nullopt).ok());  // everything else is still served
  server_->Shutdown();
  server_.reset();

  // And a server of the same process with reflection on still has it.
  ASSERT_NO_FATAL_FAILURE(Start(Options()));
  grpc::Status status =
      ListServicesByReflection(PlainChannel(server_->address()), std::nullopt, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
}

// ---- Which addresses may serve plaintext -----------------------------------------------------

TEST_F(SecurityTest, PlaintextOffLoopbackNeedsInsecure) {
  service::ServerOptions options = Options();
  options.listen = "0.0.0.0:0";
  auto refused = service::Server::Start(options);
  ASSERT_FALSE(refused.ok());
  EXPECT_THAT(refused.status().message(), HasSubstr("refusing to serve plaintext on 0.0.0.0:0"));
  EXPECT_THAT(refused.status().message(), HasSubstr("--insecure"));

  options.security.insecure = true;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  EXPECT_TRUE(
      ListLevelsWith(PlainChannel("127.0.0.1:" + std::to_string(server_->port())), {}).ok());
  server_->Shutdown();
  server_.reset();

  // TLS needs no --insecure anywhere.
  service::ServerOptions tls = WithTls(Options());
  tls.listen = "0.0.0.0:0";
  ASSERT_NO_FATAL_FAILURE(Start(tls));
  EXPECT_TRUE(ListLevelsWith(TlsChannel(LocalhostAddress(), certs().ca_pem), {}).ok());
}

TEST_F(SecurityTest, TokensOverPlaintextOffLoopbackAreRefused) {
  service::ServerOptions options = WithTokens(Options());
  options.listen = "0.0.0.0:0";
  options.security.insecure = true;
  auto refused = service::Server::Start(options);
  ASSERT_FALSE(refused.ok());
  EXPECT_THAT(refused.status().message(), HasSubstr("need TLS"));

  service::ServerOptions tls = WithTokens(WithTls(Options()));
  tls.listen = "0.0.0.0:0";
  ASSERT_NO_FATAL_FAILURE(Start(tls));
  auto channel = TlsChannel(LocalhostAddress(), certs().ca_pem);
  EXPECT_EQ(ListLevelsWith(channel, std::nullopt).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(ListLevelsWith(channel, std::string(kFullToken)).ok());
}

TEST(ListenAddress, LoopbackIs127Slash8AndColonColon1AndLocalhost) {
  EXPECT_TRUE(service::IsLoopbackAddress("127.0.0.1:50051"));
  EXPECT_TRUE(service::IsLoopbackAddress("127.1.2.3:0"));
  EXPECT_TRUE(service::IsLoopbackAddress("[::1]:50051"));
  EXPECT_TRUE(service::IsLoopbackAddress("localhost:50051"));
  EXPECT_FALSE(service::IsLoopbackAddress("0.0.0.0:50051"));
  EXPECT_FALSE(service::IsLoopbackAddress("[::]:50051"));
  EXPECT_FALSE(service::IsLoopbackAddress("128.0.0.1:50051"));
  EXPECT_FALSE(service::IsLoopbackAddress("10.0.0.5:50051"));
  EXPECT_FALSE(service::IsLoopbackAddress("localhost.example.com:50051"));
  EXPECT_FALSE(service::IsLoopbackAddress("ipv4:127.0.0.1:50051"));
  EXPECT_TRUE(service::IsUnixAddress("unix:/tmp/footfall.sock"));
  EXPECT_TRUE(service::IsUnixAddress("unix-abstract:footfall"));
  EXPECT_FALSE(service::IsUnixAddress("127.0.0.1:50051"));
}

// ---- Token files ------------------------------------------------------------------------------

TEST(TokenFile, OneTokenPerLineWithBlankLinesAndCommentsIgnored) {
  TempDir dir;
  auto tokens = service::ReadTokenFile(
      dir.Write("t", "# ops team\nalpha\n\n   beta\t\r\n  # rotated 2026-12\ngamma"));
  ASSERT_TRUE(tokens.ok()) << tokens.status().message();
  EXPECT_EQ(*tokens, (std::vector<std::string>{"alpha", "beta", "gamma"}));
}

TEST(TokenFile, ErrorsNameTheFileAndLineButNeverTheToken) {
  TempDir dir;
  auto spaced = service::ReadTokenFile(dir.Write("spaced", "good\nsecret with-space\n"));
  ASSERT_FALSE(spaced.ok());
  EXPECT_THAT(spaced.status().message(), HasSubstr("line 2"));
  EXPECT_THAT(spaced.status().message(), HasSubstr("spaced"));
  EXPECT_THAT(spaced.status().message(), Not(HasSubstr("secret")));

  auto empty = service::ReadTokenFile(dir.Write("empty", "# only comments\n\n"));
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
  // But a server started with no token at all is a mistake.
  auto none = service::TokenAuth::Create(dir.path() / "empty", "");
  ASSERT_FALSE(none.ok());
  EXPECT_THAT(none.status().message(), HasSubstr("no token in"));

  auto missing = service::ReadTokenFile(dir.path() / "absent");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.status().message(), HasSubstr("absent"));

  auto huge = service::ReadTokenFile(dir.Write("huge", std::string(5000, 'x')));
  ASSERT_FALSE(huge.ok());
  EXPECT_THAT(huge.status().message(), HasSubstr("5000 characters"));
}

TEST(TokenAuth, HealthIsOpenWritesNeedFullAccessAndOtherCallsAnyToken) {
  TempDir dir;
  auto auth = service::TokenAuth::Create(dir.Write("full", "F\n"), dir.Write("ro", "R\nF\n"));
  ASSERT_TRUE(auth.ok()) << auth.status().message();
  const auto code = [&](std::string_view method, std::optional<std::string_view> header) {
    return (*auth)->Authorize(method, header).error_code();
  };
  EXPECT_EQ(code("/grpc.health.v1.Health/Check", std::nullopt), grpc::StatusCode::OK);
  EXPECT_EQ(code("/grpc.health.v1.Health/Watch", "Bearer nope"), grpc::StatusCode::OK);
  EXPECT_EQ(code("/footfall.v1.FootPlacementService/Correct", std::nullopt),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(code("", "Bearer F"), grpc::StatusCode::OK);
  EXPECT_EQ(code("", std::nullopt), grpc::StatusCode::UNAUTHENTICATED);  // no path: no pass
  EXPECT_EQ(code("/footfall.v1.LevelService/UploadLevel", "Bearer R"),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(code("/footfall.v1.LevelService/LoadLevel", "Bearer R"),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(code("/footfall.v1.LevelService/UnloadLevel", "Bearer R"),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(code("/footfall.v1.LevelService/ListLevels", "Bearer R"), grpc::StatusCode::OK);
  EXPECT_EQ(code("/footfall.v1.LevelService/Raycast", "Bearer R"), grpc::StatusCode::OK);
  // In both files: full access wins.
  EXPECT_EQ(code("/footfall.v1.LevelService/UploadLevel", "Bearer F"), grpc::StatusCode::OK);
  // A prefix or an extension of a token is not that token.
  EXPECT_EQ(code("/footfall.v1.LevelService/ListLevels", "Bearer FF"),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(code("/footfall.v1.LevelService/ListLevels", "Bearer "),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(code("/footfall.v1.LevelService/ListLevels", "Basic F"),
            grpc::StatusCode::UNAUTHENTICATED);
  // The scheme is case-insensitive (RFC 7235), the token is not.
  EXPECT_EQ(code("/footfall.v1.LevelService/ListLevels", "bearer F"), grpc::StatusCode::OK);
  EXPECT_EQ(code("/footfall.v1.LevelService/ListLevels", "Bearer f"),
            grpc::StatusCode::UNAUTHENTICATED);
}

}  // namespace
}  // namespace footfall::testing

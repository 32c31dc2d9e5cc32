// footfall::Client and the C ABI against a footfall-server process that serves mutual TLS and
// bearer tokens: the client library connects with a CA, a client certificate and key and a
// token; it is refused without any of them. Certificates are made by openssl at test time.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "footfall/client.h"
#include "tests/client/frames.h"
#include "tests/client/server_process.h"
#include "tests/test_certs.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

constexpr const char* kToken = "client-test-token-41d2";
constexpr const char* kReadOnlyToken = "client-test-read-only-8e07";

class ClientSecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    files_ = new ScratchDir();
    certs_ = new std::optional<TestCertificates>(MakeTestCertificates(files_->path()));
    if (!certs_->has_value()) return;
    server_ = new ServerProcess(ServerArgs());
  }
  // Mutual TLS with the test CA, one full-access and one read-only token.
  static std::vector<std::string> ServerArgs() {
    const TestCertificates& c = **certs_;
    return {"--tls-cert",
            c.server_cert_file.string(),
            "--tls-key",
            c.server_key_file.string(),
            "--tls-client-ca",
            c.ca_file.string(),
            "--auth-token-file",
            files_->Write("tokens", std::string(kToken) + "\n").string(),
            "--read-only-token-file",
            files_->Write("read_only_tokens", std::string(kReadOnlyToken) + "\n").string()};
  }
  static void TearDownTestSuite() {
    delete server_;
    delete certs_;
    delete files_;
    server_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(certs_->has_value()) << "no test certificates";
    ASSERT_FALSE(server_->address().empty()) << server_->log();
  }

  // Everything a client needs: the CA, its certificate and key, and the token.
  static ClientOptions SecureOptions(const std::string& token = kToken) {
    const TestCertificates& c = **certs_;
    ClientOptions options = TestClientOptions();
    options.connect_timeout = std::chrono::milliseconds(5000);
    options.tls_root_certs_pem = c.ca_pem;
    options.tls_client_cert_pem = c.client_cert_pem;
    options.tls_client_key_pem = c.client_key_pem;
    options.auth_token = token;
    return options;
  }
  // "127.0.0.1:PORT": the server certificate carries 127.0.0.1 (and localhost) as subjectAltName.
  static std::string Address() { return server_->address(); }

  static ScratchDir* files_;
  static std::optional<TestCertificates>* certs_;
  static ServerProcess* server_;
};
ScratchDir* ClientSecurityTest::files_ = nullptr;
std::optional<TestCertificates>* ClientSecurityTest::certs_ = nullptr;
ServerProcess* ClientSecurityTest::server_ = nullptr;

TEST_F(ClientSecurityTest, ConnectsWithCaCertificateKeyAndTokenAndMakesEveryKindOfCall) {
  auto client = Client::Connect(Address(), SecureOptions());
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  auto uploaded = (*client)->UploadLevel(FloorLevel("secure-floor", 0.0f));
  ASSERT_TRUE(uploaded.ok()) << uploaded.status().ToString();
  auto levels = (*client)->ListLevels();
  ASSERT_TRUE(levels.ok()) << levels.status().ToString();
  EXPECT_EQ(levels->size(), 2u);  // demo and secure-floor

  // The stream carries the token too.
  auto session = (*client)->OpenSession({.level_id = "secure-floor"});
  ASSERT_TRUE(session.ok()) << session.status().ToString();
  CorrectionFrame answer;
  Status corrected =
      (*session)->Correct(CrowdFrame("secure-floor", 2), std::chrono::milliseconds(10000), &answer);
  ASSERT_TRUE(corrected.ok()) << corrected.ToString();
  ASSERT_EQ(answer.characters.size(), 2u);
  EXPECT_TRUE(answer.characters[0].feet[0].grounded);
}

TEST_F(ClientSecurityTest, WithoutTheTokenEveryCallIsUnauthenticated) {
  auto client = Client::Connect(Address(), SecureOptions(""));
  ASSERT_TRUE(client.ok()) << client.status().ToString();  // TLS itself is fine
  auto levels = (*client)->ListLevels();
  ASSERT_FALSE(levels.ok());
  EXPECT_EQ(levels.status().code(), StatusCode::kUnauthenticated);

  auto wrong = Client::Connect(Address(), SecureOptions("not-the-token"));
  ASSERT_TRUE(wrong.ok()) << wrong.status().ToString();
  EXPECT_EQ((*wrong)->ListLevels().status().code(), StatusCode::kUnauthenticated);
  auto session = (*wrong)->OpenSession({.level_id = "demo"});
  ASSERT_TRUE(session.ok());
  CorrectionFrame answer;
  Status corrected =
      (*session)->Correct(CrowdFrame("demo", 1), std::chrono::milliseconds(3000), &answer);
  EXPECT_FALSE(corrected.ok());
}

TEST_F(ClientSecurityTest, AReadOnlyTokenRaycastsButCannotUpload) {
  auto client = Client::Connect(Address(), SecureOptions(kReadOnlyToken));
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  Ray ray;
  ray.origin = {0.0f, 5.0f, 0.0f};
  ray.direction = {0.0f, -1.0f, 0.0f};
  auto hits = (*client)->Raycast("demo", {ray});
  EXPECT_TRUE(hits.ok()) << hits.status().ToString();
  auto uploaded = (*client)->UploadLevel(FloorLevel("read-only-floor", 0.0f));
  ASSERT_FALSE(uploaded.ok());
  EXPECT_EQ(uploaded.status().code(), StatusCode::kPermissionDenied);
  EXPECT_EQ((*client)->UnloadLevel("demo").code(), StatusCode::kPermissionDenied);
}

TEST_F(ClientSecurityTest, WithoutTheCaOrTheClientCertificateTheConnectionIsRefused) {
  ClientOptions no_ca = SecureOptions();
  no_ca.tls_root_certs_pem.clear();  // gRPC's default roots do not know the test CA
  no_ca.connect_timeout = std::chrono::milliseconds(1500);
  auto refused = Client::Connect(Address(), no_ca);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kUnavailable);

  ClientOptions no_cert = SecureOptions();
  no_cert.tls_client_cert_pem.clear();
  no_cert.tls_client_key_pem.clear();
  no_cert.connect_timeout = std::chrono::milliseconds(1500);
  auto client = Client::Connect(Address(), no_cert);
  // TLS 1.3 may finish the client's side of the handshake before the server checks the
  // certificate: then Connect succeeds and the first call fails.
  if (client.ok()) {
    EXPECT_EQ((*client)->ListLevels().status().code(), StatusCode::kUnavailable);
  } else {
    EXPECT_EQ(client.status().code(), StatusCode::kUnavailable);
  }

  ClientOptions plaintext = TestClientOptions();
  plaintext.connect_timeout = std::chrono::milliseconds(1500);
  EXPECT_FALSE(Client::Connect(Address(), plaintext).ok());
}

TEST_F(ClientSecurityTest, BadSecurityOptionsAreRefusedBeforeConnecting) {
  ClientOptions cert_only = SecureOptions();
  cert_only.tls_client_key_pem.clear();
  auto refused = Client::Connect(Address(), cert_only);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(refused.status().message(), HasSubstr("tls_client_key_pem"));

  auto spaced = Client::Connect(Address(), SecureOptions("two words"));
  ASSERT_FALSE(spaced.ok());
  EXPECT_EQ(spaced.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(spaced.status().message(), HasSubstr("auth_token character 4"));
  EXPECT_THAT(spaced.status().message(), ::testing::Not(HasSubstr("two words")));
}

TEST_F(ClientSecurityTest, ACProgramConnectsWithCaCertificateKeyAndTokenThroughTheCAbi) {
  const TestCertificates& c = **certs_;
  ServerProcess server(ServerArgs());  // of its own: the program expects a fresh server
  ASSERT_FALSE(server.address().empty()) << server.log();
  ChildProcess program(BinDir() / "footfall_c_abi_smoke",
                       {server.address(), c.ca_file.string(), c.client_cert_file.string(),
                        c.client_key_file.string(), kToken},
                       files_->path() / "c_abi_smoke_secure.log");
  ASSERT_TRUE(program.WaitFor(std::chrono::seconds(30))) << program.Output();
  EXPECT_EQ(program.Wait(), 0) << program.Output();
  EXPECT_THAT(program.Output(), HasSubstr("c_abi_smoke: ok"));
}

TEST_F(ClientSecurityTest, TheCliTakesTheCaCertificateKeyAndTokenFile) {
  const TestCertificates& c = **certs_;
  const std::vector<std::string> secure = {
      "--server",     Address(),
      "--tls-ca",     c.ca_file.string(),
      "--tls-cert",   c.client_cert_file.string(),
      "--tls-key",    c.client_key_file.string(),
      "--token-file", files_->Write("cli_token", std::string("# mine\n") + kToken + "\n").string()};
  std::vector<std::string> levels = secure;
  levels.push_back("levels");
  ChildProcess listed(BinDir() / "footfall-cli", levels, files_->path() / "cli_levels.log");
  ASSERT_TRUE(listed.WaitFor(std::chrono::seconds(20))) << listed.Output();
  EXPECT_EQ(listed.Wait(), 0) << listed.Output();
  EXPECT_THAT(listed.Output(), HasSubstr("\"level_id\": \"demo\""));

  // Without the token: health still answers, the level list does not.
  std::vector<std::string> anonymous(secure.begin(), secure.end() - 2);
  anonymous.push_back("health");
  ChildProcess health(BinDir() / "footfall-cli", anonymous, files_->path() / "cli_health.log");
  ASSERT_TRUE(health.WaitFor(std::chrono::seconds(20))) << health.Output();
  EXPECT_EQ(health.Wait(), 0) << health.Output();
  anonymous.back() = "levels";
  ChildProcess refused(BinDir() / "footfall-cli", anonymous, files_->path() / "cli_refused.log");
  ASSERT_TRUE(refused.WaitFor(std::chrono::seconds(20))) << refused.Output();
  EXPECT_NE(refused.Wait(), 0);
  EXPECT_THAT(refused.Output(), HasSubstr("error 16"));  // UNAUTHENTICATED
}

}  // namespace
}  // namespace footfall::testing

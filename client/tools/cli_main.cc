// footfall-cli: call a footfall server from a shell (health, levels, load, unload, raycast,
// correct one foot). Every call has a deadline (--timeout-ms).
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>

#include "footfall/v1/level.grpc.pb.h"
#include "footfall/v1/placement.grpc.pb.h"
#include "google/protobuf/util/json_util.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace pb = footfall::v1;

namespace {

std::string ToJson(const google::protobuf::Message& message) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  return json;
}

int Report(const grpc::Status& status, const google::protobuf::Message& answer) {
  if (!status.ok()) {
    std::fprintf(stderr, "error %d: %s\n", static_cast<int>(status.error_code()),
                 status.error_message().c_str());
    return 1;
  }
  std::printf("%s", ToJson(answer).c_str());
  return 0;
}

// Reads the whole file into `contents`; false when it cannot be read.
bool ReadFile(const std::string& path, std::string* contents) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::stringstream s;
  s << in.rdbuf();
  *contents = s.str();
  return true;
}

// The first line of a token file that is neither blank nor a # comment, trimmed.
std::string FirstToken(const std::string& text) {
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t begin = line.find_first_not_of(" \t\r");
    if (begin == std::string::npos || line[begin] == '#') continue;
    const size_t end = line.find_last_not_of(" \t\r");
    return line.substr(begin, end - begin + 1);
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  std::string server = "127.0.0.1:50051";
  int timeout_ms = 5000;
  CLI::App app{"footfall-cli: talk to a footfall server"};
  app.add_option("--server", server, "address (host:port or unix:/path)")->capture_default_str();
  app.add_option("--timeout-ms", timeout_ms, "deadline of each call")->capture_default_str();
  std::string tls_ca, tls_cert, tls_key, token_file;
  bool tls = false;
  app.add_flag("--tls", tls, "TLS with gRPC's default roots (implied by --tls-ca/--tls-cert)");
  app.add_option("--tls-ca", tls_ca, "PEM roots that verify the server (TLS)");
  app.add_option("--tls-cert", tls_cert, "PEM client certificate (mutual TLS), with --tls-key");
  app.add_option("--tls-key", tls_key, "PEM private key of --tls-cert");
  app.add_option("--token-file", token_file,
                 "send the file's first token as 'authorization: Bearer TOKEN'");
  app.require_subcommand(1);

  auto* health = app.add_subcommand("health", "grpc.health.v1 Check of the whole server");
  auto* levels = app.add_subcommand("levels", "list the loaded levels");
  std::string id, path;
  auto* load =
      app.add_subcommand("load", "load a level file (relative to the server's asset root)");
  load->add_option("id", id)->required();
  load->add_option("path", path)->required();
  auto* unload = app.add_subcommand("unload", "unload a level");
  unload->add_option("id", id)->required();
  float x = 0, y = 0, z = 0;
  auto* raycast = app.add_subcommand("raycast", "cast one ray straight down from X Y Z (meters)");
  raycast->add_option("level", id)->required();
  raycast->add_option("x", x)->required();
  raycast->add_option("y", y)->required();
  raycast->add_option("z", z)->required();
  auto* correct =
      app.add_subcommand("correct", "correct one foot whose ankle is at X Y Z (meters), no toe");
  correct->add_option("level", id)->required();
  correct->add_option("x", x)->required();
  correct->add_option("y", y)->required();
  correct->add_option("z", z)->required();
  CLI11_PARSE(app, argc, argv);

  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (tls || !tls_ca.empty() || !tls_cert.empty() || !tls_key.empty()) {
    grpc::SslCredentialsOptions ssl;
    for (const auto& [flag, file, pem] :
         {std::tuple{"--tls-ca", &tls_ca, &ssl.pem_root_certs},
          std::tuple{"--tls-cert", &tls_cert, &ssl.pem_cert_chain},
          std::tuple{"--tls-key", &tls_key, &ssl.pem_private_key}}) {
      if (!file->empty() && !ReadFile(*file, pem)) {
        std::fprintf(stderr, "%s %s: cannot read it\n", flag, file->c_str());
        return 2;
      }
    }
    credentials = grpc::SslCredentials(ssl);
  }
  std::string token;
  if (!token_file.empty()) {
    std::string text;
    if (!ReadFile(token_file, &text) || (token = FirstToken(text)).empty()) {
      std::fprintf(stderr, "--token-file %s: cannot read a token from it\n", token_file.c_str());
      return 2;
    }
  }
  auto channel = grpc::CreateChannel(server, credentials);
  auto level_stub = pb::LevelService::NewStub(channel);
  auto placement_stub = pb::FootPlacementService::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(timeout_ms));
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);

  if (*health) {
    auto stub = grpc::health::v1::Health::NewStub(channel);
    grpc::health::v1::HealthCheckResponse answer;
    const int code =
        Report(stub->Check(&context, grpc::health::v1::HealthCheckRequest(), &answer), answer);
    // Non-zero unless SERVING, so that container health checks can use it as is.
    return code != 0 ? code : (answer.status() == answer.SERVING ? 0 : 3);
  }
  if (*levels) {
    pb::ListLevelsResponse answer;
    return Report(level_stub->ListLevels(&context, pb::ListLevelsRequest(), &answer), answer);
  }
  if (*load) {
    pb::LoadLevelRequest request;
    request.set_level_id(id);
    request.set_path(path);
    pb::LevelInfo answer;
    return Report(level_stub->LoadLevel(&context, request, &answer), answer);
  }
  if (*unload) {
    pb::UnloadLevelRequest request;
    request.set_level_id(id);
    pb::UnloadLevelResponse answer;
    return Report(level_stub->UnloadLevel(&context, request, &answer), answer);
  }
  if (*raycast) {
    pb::RaycastRequest request;
    request.set_level_id(id);
    pb::Ray* ray = request.add_rays();
    ray->mutable_origin()->set_x(x);
    ray->mutable_origin()->set_y(y);
    ray->mutable_origin()->set_z(z);
    ray->mutable_direction()->set_y(-1.0f);
    pb::RaycastResponse answer;
    return Report(level_stub->Raycast(&context, request, &answer), answer);
  }
  pb::PoseFrame frame;
  frame.set_level_id(id);
  frame.set_frame_id(1);
  pb::CharacterPose* character = frame.add_characters();
  character->set_character_id(1);
  character->mutable_root_position()->set_x(x);
  character->mutable_root_position()->set_y(y - 0.08f);
  character->mutable_root_position()->set_z(z);
  character->mutable_root_rotation()->set_w(1.0f);
  pb::FootPose* foot = character->add_feet();
  foot->mutable_ankle_position()->set_x(x);
  foot->mutable_ankle_position()->set_y(y);
  foot->mutable_ankle_position()->set_z(z);
  foot->mutable_ankle_rotation()->set_w(1.0f);
  foot->set_contact_weight(1.0f);
  pb::CorrectionFrame answer;
  return Report(placement_stub->Correct(&context, frame, &answer), answer);
}

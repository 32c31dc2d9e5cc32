#include "server/service/token_auth.h"

#include <fmt/format.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <cctype>
#include <fstream>
#include <iterator>
#include <system_error>

namespace footfall::service {
namespace {

constexpr uintmax_t kMaxTokenFileBytes = 1u << 20;
constexpr size_t kMaxTokenChars = 4096;
constexpr std::string_view kBearer = "Bearer ";
constexpr std::string_view kHealthPrefix = "/grpc.health.v1.Health/";
// The calls that change what the server holds: a read-only token may not make them.
constexpr std::string_view kWriteMethods[] = {
    "/footfall.v1.LevelService/LoadLevel",
    "/footfall.v1.LevelService/UploadLevel",
    "/footfall.v1.LevelService/UnloadLevel",
};

core::Status Invalid(std::string message) {
  return core::Status(core::StatusCode::kInvalidArgument, std::move(message));
}

// `status` with the flag that named the file in front of its message.
core::Status Flagged(std::string_view flag, const core::Status& status) {
  return core::Status(status.code(), fmt::format("{}: {}", flag, status.message()));
}

std::string_view Trim(std::string_view s) {
  const size_t begin = s.find_first_not_of(" \t\r");
  if (begin == std::string_view::npos) return {};
  const size_t end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

std::array<uint8_t, 32> Sha256(std::string_view data) {
  std::array<uint8_t, 32> digest{};
  unsigned int size = 0;
  EVP_Digest(data.data(), data.size(), digest.data(), &size, EVP_sha256(), nullptr);
  return digest;
}

// Whether `digest` is one of `set`, comparing every element (no early exit) in constant time.
bool Contains(const std::vector<std::array<uint8_t, 32>>& set,
              const std::array<uint8_t, 32>& digest) {
  int found = 0;
  for (const auto& candidate : set) {
    found |= CRYPTO_memcmp(candidate.data(), digest.data(), digest.size()) == 0;
  }
  return found != 0;
}

// "Bearer " at the start, the scheme compared case-insensitively (RFC 7235).
bool HasBearerScheme(std::string_view authorization) {
  if (authorization.size() < kBearer.size()) return false;
  for (size_t i = 0; i < kBearer.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) !=
        std::tolower(static_cast<unsigned char>(kBearer[i]))) {
      return false;
    }
  }
  return true;
}

bool IsWriteMethod(std::string_view method) {
  for (std::string_view write : kWriteMethods) {
    if (method == write) return true;
  }
  return false;
}

std::string_view Quoted(std::string_view method) {
  return method.substr(0, 100);  // a path is client input: quote at most 100 characters of it
}

}  // namespace

core::StatusOr<std::vector<std::string>> ReadTokenFile(const std::filesystem::path& path) {
  std::error_code error;
  const uintmax_t size = std::filesystem::file_size(path, error);
  if (error) {
    return Invalid(
        fmt::format("token file {}: cannot read it ({})", path.string(), error.message()));
  }
  if (size > kMaxTokenFileBytes) {
    return Invalid(fmt::format("token file {}: {} bytes (at most {})", path.string(), size,
                               kMaxTokenFileBytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Invalid(fmt::format("token file {}: cannot open it", path.string()));
  std::string text;
  text.reserve(static_cast<size_t>(size));
  text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (text.size() > kMaxTokenFileBytes) {
    return Invalid(fmt::format("token file {}: over {} bytes", path.string(), kMaxTokenFileBytes));
  }
  std::vector<std::string> tokens;
  size_t line_number = 0;
  for (size_t begin = 0; begin <= text.size();) {
    const size_t end = std::min(text.find('\n', begin), text.size());
    ++line_number;
    const std::string_view line = Trim(std::string_view(text).substr(begin, end - begin));
    begin = end + 1;
    if (line.empty() || line.front() == '#') continue;
    if (line.size() > kMaxTokenChars) {
      return Invalid(fmt::format("token file {} line {}: the token has {} characters (at most {})",
                                 path.string(), line_number, line.size(), kMaxTokenChars));
    }
    for (size_t i = 0; i < line.size(); ++i) {
      const auto c = static_cast<unsigned char>(line[i]);
      if (c < 0x21 || c > 0x7E) {
        return Invalid(fmt::format(
            "token file {} line {}: character {} of the token is 0x{:02X} (a token is visible "
            "ASCII, 0x21 to 0x7E, with no spaces)",
            path.string(), line_number, i + 1, c));
      }
    }
    tokens.emplace_back(line);
  }
  return tokens;
}

core::StatusOr<std::unique_ptr<TokenAuth>> TokenAuth::Create(std::filesystem::path full_access_file,
                                                             std::filesystem::path read_only_file) {
  if (full_access_file.empty() && read_only_file.empty()) {
    return Invalid("token auth needs --auth-token-file or --read-only-token-file");
  }
  std::unique_ptr<TokenAuth> auth(
      new TokenAuth(std::move(full_access_file), std::move(read_only_file)));
  auto tokens = auth->Read();
  if (!tokens.ok()) return tokens.status();
  if ((*tokens)->full_access.empty() && (*tokens)->read_only.empty()) {
    return Invalid(
        fmt::format("no token in {}{}{} (only blank lines and # comments): no call could be made",
                    auth->full_access_file_.string(),
                    auth->full_access_file_.empty() || auth->read_only_file_.empty() ? "" : " or ",
                    auth->read_only_file_.string()));
  }
  auth->tokens_ = std::move(*tokens);
  return auth;
}

core::StatusOr<std::shared_ptr<const TokenAuth::Tokens>> TokenAuth::Read() const {
  auto tokens = std::make_shared<Tokens>();
  if (!full_access_file_.empty()) {
    auto read = ReadTokenFile(full_access_file_);
    if (!read.ok()) return Flagged("--auth-token-file", read.status());
    for (const std::string& token : *read) tokens->full_access.push_back(Sha256(token));
  }
  if (!read_only_file_.empty()) {
    auto read = ReadTokenFile(read_only_file_);
    if (!read.ok()) return Flagged("--read-only-token-file", read.status());
    for (const std::string& token : *read) tokens->read_only.push_back(Sha256(token));
  }
  return std::shared_ptr<const Tokens>(std::move(tokens));
}

core::Status TokenAuth::Reload() {
  auto tokens = Read();
  if (!tokens.ok()) return tokens.status();
  std::lock_guard lock(mutex_);
  tokens_ = std::move(*tokens);
  return core::Status();
}

std::shared_ptr<const TokenAuth::Tokens> TokenAuth::tokens() const {
  std::lock_guard lock(mutex_);
  return tokens_;
}

size_t TokenAuth::full_access_count() const { return tokens()->full_access.size(); }
size_t TokenAuth::read_only_count() const { return tokens()->read_only.size(); }

grpc::Status TokenAuth::Authorize(std::string_view method,
                                  std::optional<std::string_view> authorization) const {
  if (method.substr(0, kHealthPrefix.size()) == kHealthPrefix) return grpc::Status::OK;
  if (!authorization) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "missing authorization metadata (expected 'authorization: Bearer TOKEN')");
  }
  if (!HasBearerScheme(*authorization)) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "authorization metadata is not of the form 'Bearer TOKEN'");
  }
  const auto digest = Sha256(Trim(authorization->substr(kBearer.size())));
  const std::shared_ptr<const Tokens> tokens = this->tokens();
  const bool full_access = Contains(tokens->full_access, digest);
  const bool read_only = Contains(tokens->read_only, digest);
  if (!full_access && !read_only) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "the bearer token is not accepted");
  }
  if (!full_access && IsWriteMethod(method)) {
    return grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                        fmt::format("{} needs a full-access token (--auth-token-file); this token "
                                    "is read-only",
                                    Quoted(method)));
  }
  return grpc::Status::OK;
}

grpc::Status TokenAuthProcessor::Process(const InputMetadata& auth_metadata,
                                         grpc::AuthContext* /*context*/,
                                         OutputMetadata* /*consumed_auth_metadata*/,
                                         OutputMetadata* /*response_metadata*/) {
  std::string_view method;
  if (auto path = auth_metadata.find(":path"); path != auth_metadata.end()) {
    method = std::string_view(path->second.data(), path->second.size());
  }
  std::optional<std::string_view> authorization;
  if (auto found = auth_metadata.find("authorization"); found != auth_metadata.end()) {
    authorization = std::string_view(found->second.data(), found->second.size());
  }
  return auth_->Authorize(method, authorization);
}

}  // namespace footfall::service

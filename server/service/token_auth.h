// TokenAuth: the bearer tokens a server accepts, read from token files and swapped whole on
// Reload, and the rule that says which call a token may make. TokenAuthProcessor applies it to
// every call's initial metadata, before gRPC decodes a single message of the call.
//
// Token file: one token per line; surrounding spaces and tabs are trimmed; blank lines and lines
// whose first non-blank character is '#' are ignored; a token is 1 to 4096 visible ASCII
// characters (0x21 to 0x7E, what an HTTP/2 header value may carry). A file of at most 1 MiB.
//
// Rules (Authorize):
//   /grpc.health.v1.Health/*                      always allowed, no token needed
//   no `authorization` metadata, or not "Bearer X" UNAUTHENTICATED
//   a token in neither file                       UNAUTHENTICATED
//   a read-only token on LoadLevel, UploadLevel,  PERMISSION_DENIED
//     UnloadLevel
//   any accepted token on anything else           OK (streams, Correct, Raycast, ListLevels,
//                                                  reflection)
// A token in both files has full access. Tokens are compared as SHA-256 digests in constant time
// (every accepted token is compared, the first match does not end the loop), and no message or
// log line ever contains a token.
//
// Thread-safety: Authorize may run on any gRPC thread concurrently with Reload; a call sees
// either the old or the new token set, never a mix.
#pragma once

#include <grpcpp/security/auth_metadata_processor.h>
#include <grpcpp/support/status.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/core/status.h"

namespace footfall::service {

// The tokens of one file, in file order (none when it holds only blank lines and comments).
// Errors (kInvalidArgument) name the file and the line, never the token: an unreadable file, a
// file over 1 MiB, a token with a character outside 0x21..0x7E or longer than 4096 characters.
core::StatusOr<std::vector<std::string>> ReadTokenFile(const std::filesystem::path& path);

class TokenAuth {
 public:
  // Reads both files; either path may be empty (not given), not both. Errors as ReadTokenFile,
  // and no token in either file (a server nobody could call is a configuration mistake).
  static core::StatusOr<std::unique_ptr<TokenAuth>> Create(std::filesystem::path full_access_file,
                                                           std::filesystem::path read_only_file);

  // Reads the files again and swaps the token sets. On an error (a file that does not read or
  // holds a bad line) the previous tokens stay. A file emptied of tokens revokes them all: the
  // way to withdraw the last token of a kind, so it is not an error (an empty set refuses all).
  core::Status Reload();

  // The verdict for one call: `method` is the call's path ("/footfall.v1.LevelService/LoadLevel"),
  // `authorization` the value of its authorization metadata (nullopt when absent).
  grpc::Status Authorize(std::string_view method,
                         std::optional<std::string_view> authorization) const;

  size_t full_access_count() const;
  size_t read_only_count() const;

 private:
  using Digest = std::array<uint8_t, 32>;
  struct Tokens {
    std::vector<Digest> full_access;
    std::vector<Digest> read_only;
  };
  TokenAuth(std::filesystem::path full_access_file, std::filesystem::path read_only_file)
      : full_access_file_(std::move(full_access_file)),
        read_only_file_(std::move(read_only_file)) {}
  core::StatusOr<std::shared_ptr<const Tokens>> Read() const;
  std::shared_ptr<const Tokens> tokens() const;

  const std::filesystem::path full_access_file_;
  const std::filesystem::path read_only_file_;
  mutable std::mutex mutex_;
  std::shared_ptr<const Tokens> tokens_;  // guarded by mutex_; never null after Create
};

// The gRPC side of TokenAuth, installed on the listening port's credentials. Non-blocking: it
// runs on the transport thread that received the call's headers and costs one SHA-256.
class TokenAuthProcessor : public grpc::AuthMetadataProcessor {
 public:
  explicit TokenAuthProcessor(std::shared_ptr<const TokenAuth> auth) : auth_(std::move(auth)) {}
  bool IsBlocking() const override { return false; }
  grpc::Status Process(const InputMetadata& auth_metadata, grpc::AuthContext* context,
                       OutputMetadata* consumed_auth_metadata,
                       OutputMetadata* response_metadata) override;

 private:
  std::shared_ptr<const TokenAuth> auth_;
};

}  // namespace footfall::service

// What the server's door checks before any decoding work: the transport (TLS, mutual TLS or
// plaintext), the bearer tokens, and whether reflection is served. Every field is a server flag
// (main.cc); the defaults are a plaintext server on loopback with no tokens and reflection on.
#pragma once

#include <filesystem>

namespace footfall::service {

struct SecurityOptions {
  // PEM files. cert and key together serve TLS; client_ca also requires every client to present
  // a certificate that this CA signed (mutual TLS). Empty = not given.
  std::filesystem::path tls_cert_file;
  std::filesystem::path tls_key_file;
  std::filesystem::path tls_client_ca_file;
  // Plaintext is served on loopback (127.0.0.0/8, ::1, localhost) and unix sockets only; any
  // other address without TLS needs this, and logs a warning.
  bool insecure = false;
  // Token files: one token per line, blank lines and lines starting with '#' ignored, reloaded
  // by Server::ReloadTokens (SIGHUP). When either is given, every call except grpc.health.v1
  // needs `authorization: Bearer TOKEN`. Tokens of read_only_token_file may not load, upload or
  // unload levels. Empty = not given.
  std::filesystem::path auth_token_file;
  std::filesystem::path read_only_token_file;
  bool reflection = true;  // serve grpc.reflection (it needs a token too when tokens are on)
};

}  // namespace footfall::service

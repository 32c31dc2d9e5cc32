// The listening port's credentials: TLS or mutual TLS from PEM files, or plaintext where
// plaintext is safe (loopback, unix sockets) or explicitly asked for (--insecure), with the token
// processor installed on them so that a call is judged on its headers, before gRPC decodes any
// of its messages.
#pragma once

#include <grpcpp/security/auth_metadata_processor.h>
#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>
#include <string_view>

#include "server/core/status.h"
#include "server/service/security_options.h"

namespace footfall::service {

// "unix:/path", "unix-abstract:name": a unix socket.
bool IsUnixAddress(std::string_view listen);
// A listen address ("host:port", "[v6]:port") whose host is loopback: 127.0.0.0/8, ::1 or
// localhost. Anything else (0.0.0.0, [::], a name, a URI scheme) is not.
bool IsLoopbackAddress(std::string_view listen);

// The credentials for `listen`. `tokens` (may be null: no token auth) is installed on them.
// Errors (kInvalidArgument), each naming the flag: --tls-cert without --tls-key or the reverse,
// --tls-client-ca without them, a PEM file that cannot be read or holds no PEM block, plaintext
// on a non-loopback address without --insecure, and token auth over plaintext on an address
// gRPC cannot prove local (tokens without TLS: 127.0.0.1, [::1], localhost and unix: only).
// Logs a warning when it serves plaintext off loopback (--insecure).
core::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const SecurityOptions& options, const std::string& listen,
    std::shared_ptr<grpc::AuthMetadataProcessor> tokens);

}  // namespace footfall::service

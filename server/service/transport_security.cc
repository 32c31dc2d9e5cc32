#include "server/service/transport_security.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <fstream>
#include <iterator>
#include <system_error>

namespace footfall::service {
namespace {

constexpr uintmax_t kMaxPemBytes = 1u << 20;

core::Status Invalid(std::string message) {
  return core::Status(core::StatusCode::kInvalidArgument, std::move(message));
}

// The host of "host:port" or "[v6]:port" (brackets removed); the whole string without a port.
std::string_view HostOf(std::string_view listen) {
  if (!listen.empty() && listen.front() == '[') {
    const size_t close = listen.find(']');
    return close == std::string_view::npos ? listen : listen.substr(1, close - 1);
  }
  const size_t colon = listen.rfind(':');
  if (colon == std::string_view::npos) return listen;
  // More than one colon without brackets: an IPv6 literal with no port.
  if (listen.find(':') != colon) return listen;
  return listen.substr(0, colon);
}

core::StatusOr<std::string> ReadPem(const std::filesystem::path& path, std::string_view flag) {
  std::error_code error;
  const uintmax_t size = std::filesystem::file_size(path, error);
  if (error) {
    return Invalid(fmt::format("{} {}: cannot read it ({})", flag, path.string(), error.message()));
  }
  if (size > kMaxPemBytes) {
    return Invalid(
        fmt::format("{} {}: {} bytes (at most {})", flag, path.string(), size, kMaxPemBytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Invalid(fmt::format("{} {}: cannot open it", flag, path.string()));
  std::string pem((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (pem.find("-----BEGIN ") == std::string::npos) {
    return Invalid(
        fmt::format("{} {}: no PEM block in it (expected -----BEGIN ...)", flag, path.string()));
  }
  return pem;
}

}  // namespace

bool IsUnixAddress(std::string_view listen) {
  return listen.rfind("unix:", 0) == 0 || listen.rfind("unix-abstract:", 0) == 0;
}

bool IsLoopbackAddress(std::string_view listen) {
  const std::string host(HostOf(listen));
  if (host == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) return IN6_IS_ADDR_LOOPBACK(&v6);
  return false;
}

core::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const SecurityOptions& options, const std::string& listen,
    std::shared_ptr<grpc::AuthMetadataProcessor> tokens) {
  const bool has_cert = !options.tls_cert_file.empty();
  const bool has_key = !options.tls_key_file.empty();
  if (has_cert != has_key) {
    return Invalid(has_cert ? "--tls-cert needs --tls-key (the certificate's private key)"
                            : "--tls-key needs --tls-cert (the certificate of that key)");
  }
  if (!options.tls_client_ca_file.empty() && !has_cert) {
    return Invalid("--tls-client-ca needs --tls-cert and --tls-key (mutual TLS is TLS first)");
  }
  std::shared_ptr<grpc::ServerCredentials> credentials;
  if (has_cert) {
    auto cert = ReadPem(options.tls_cert_file, "--tls-cert");
    if (!cert.ok()) return cert.status();
    auto key = ReadPem(options.tls_key_file, "--tls-key");
    if (!key.ok()) return key.status();
    grpc::SslServerCredentialsOptions ssl(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
    ssl.pem_key_cert_pairs.push_back({*key, *cert});
    if (!options.tls_client_ca_file.empty()) {
      auto ca = ReadPem(options.tls_client_ca_file, "--tls-client-ca");
      if (!ca.ok()) return ca.status();
      ssl.pem_root_certs = *ca;
      ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
    }
    credentials = grpc::SslServerCredentials(ssl);
    if (!credentials) return Invalid("--tls-cert/--tls-key: gRPC refused the TLS options");
  } else {
    const bool unix_socket = IsUnixAddress(listen);
    const bool loopback = IsLoopbackAddress(listen);
    if (!unix_socket && !loopback && !options.insecure) {
      return Invalid(fmt::format(
          "refusing to serve plaintext on {}: it is not loopback or a unix socket; give "
          "--tls-cert and --tls-key, or --insecure to serve plaintext anyway",
          listen));
    }
    if (tokens) {
      // gRPC runs an AuthMetadataProcessor only on secure credentials; "local" credentials are
      // plaintext on the wire (an insecure client connects to them) and make gRPC check that
      // every connection is local. Their TCP check accepts exactly 127.0.0.1 and ::1.
      const std::string host(listen.substr(0, listen.rfind(':')));
      if (unix_socket) {
        credentials = grpc::experimental::LocalServerCredentials(UDS);
      } else if (host == "127.0.0.1" || host == "[::1]" || host == "localhost") {
        credentials = grpc::experimental::LocalServerCredentials(LOCAL_TCP);
      } else {
        return Invalid(fmt::format(
            "--auth-token-file/--read-only-token-file on {} need TLS (--tls-cert, --tls-key): "
            "tokens over plaintext are accepted on 127.0.0.1, [::1], localhost and unix: only",
            listen));
      }
    } else {
      credentials = grpc::InsecureServerCredentials();
    }
    if (!unix_socket && !loopback) {
      spdlog::warn(
          "serving PLAINTEXT on {} (--insecure): anyone on that network can read and make calls",
          listen);
    }
  }
  if (tokens) credentials->SetAuthMetadataProcessor(std::move(tokens));
  return credentials;
}

}  // namespace footfall::service

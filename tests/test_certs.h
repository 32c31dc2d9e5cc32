// Certificates made at test time with the openssl CLI (Debian's `openssl`, installed by
// scripts/install-deps.sh): a CA, a server certificate for localhost and 127.0.0.1
// (subjectAltName) signed by it, a client certificate signed by it, and a second CA that signed
// nothing the server trusts (to show that a client with the wrong roots is refused). EC P-256
// keys, valid for two days, written to a folder the caller owns.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace footfall::testing {

struct TestCertificates {
  std::filesystem::path ca_file, server_cert_file, server_key_file, client_cert_file,
      client_key_file, other_ca_file;
  std::string ca_pem, server_cert_pem, server_key_pem, client_cert_pem, client_key_pem,
      other_ca_pem;
};

inline std::string ReadTextFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Makes the certificates in `dir`. On failure (no openssl, a command that fails) adds a test
// failure naming the command and its output, and returns nullopt.
inline std::optional<TestCertificates> MakeTestCertificates(const std::filesystem::path& dir) {
  const std::string d = dir.string();
  const std::string log = d + "/openssl.log";
  const std::string key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
  {
    std::ofstream(dir / "server.ext") << "subjectAltName=DNS:localhost,IP:127.0.0.1\n"
                                         "basicConstraints=critical,CA:FALSE\n"
                                         "keyUsage=critical,digitalSignature,keyEncipherment\n"
                                         "extendedKeyUsage=serverAuth\n";
    std::ofstream(dir / "client.ext") << "basicConstraints=critical,CA:FALSE\n"
                                         "keyUsage=critical,digitalSignature,keyEncipherment\n"
                                         "extendedKeyUsage=clientAuth\n";
  }
  const std::string ca_ext =
      " -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign";
  const std::vector<std::string> commands = {
      "openssl req -x509 " + key + " -days 2 -subj '/CN=footfall test CA' -keyout " + d +
          "/ca.key -out " + d + "/ca.pem" + ca_ext,
      "openssl req -x509 " + key + " -days 2 -subj '/CN=footfall other CA' -keyout " + d +
          "/other_ca.key -out " + d + "/other_ca.pem" + ca_ext,
      "openssl req " + key + " -subj '/CN=localhost' -keyout " + d + "/server.key -out " + d +
          "/server.csr",
      "openssl x509 -req -days 2 -in " + d + "/server.csr -CA " + d + "/ca.pem -CAkey " + d +
          "/ca.key -set_serial 2 -extfile " + d + "/server.ext -out " + d + "/server.pem",
      "openssl req " + key + " -subj '/CN=footfall test client' -keyout " + d +
          "/client.key -out " + d + "/client.csr",
      "openssl x509 -req -days 2 -in " + d + "/client.csr -CA " + d + "/ca.pem -CAkey " + d +
          "/ca.key -set_serial 3 -extfile " + d + "/client.ext -out " + d + "/client.pem",
  };
  for (const std::string& command : commands) {
    if (std::system((command + " >" + log + " 2>&1").c_str()) != 0) {
      ADD_FAILURE() << "certificate generation failed (is openssl installed? "
                       "scripts/install-deps.sh installs it): "
                    << command << "\n"
                    << ReadTextFile(log);
      return std::nullopt;
    }
  }
  TestCertificates c;
  c.ca_file = dir / "ca.pem";
  c.other_ca_file = dir / "other_ca.pem";
  c.server_cert_file = dir / "server.pem";
  c.server_key_file = dir / "server.key";
  c.client_cert_file = dir / "client.pem";
  c.client_key_file = dir / "client.key";
  c.ca_pem = ReadTextFile(c.ca_file);
  c.other_ca_pem = ReadTextFile(c.other_ca_file);
  c.server_cert_pem = ReadTextFile(c.server_cert_file);
  c.server_key_pem = ReadTextFile(c.server_key_file);
  c.client_cert_pem = ReadTextFile(c.client_cert_file);
  c.client_key_pem = ReadTextFile(c.client_key_file);
  return c;
}

}  // namespace footfall::testing

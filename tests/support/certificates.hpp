#pragma once

// Certificates for the TLS tests, made with the openssl CLI in a temporary directory that is
// removed afterwards: a CA; a server certificate it signs (SAN 127.0.0.1 and localhost); a
// client certificate it signs; and a client certificate signed by an unrelated CA ("wrong").
// Plus any small text files a test wants beside them (tokens).

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace apsis::testing {

class TestCertificates {
 public:
  // `prefix` names the directory (one per test program); `files` are (name, content) pairs.
  TestCertificates(const std::string& prefix,
                   const std::vector<std::pair<std::string, std::string>>& files) {
    namespace fs = std::filesystem;
    dir_ = fs::temp_directory_path() / (prefix + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const std::string key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    const std::string sign = " -CAcreateserial -days 2 ";
    const std::string script =
        "cd '" + dir_.string() + "' && " +
        "openssl req -x509 " + key + " -keyout ca.key -out ca.pem -days 2 -subj /CN=apsis-ca && " +
        "openssl req -x509 " + key + " -keyout rogue.key -out rogue.pem -days 2 -subj /CN=rogue && " +
        "openssl req " + key + " -keyout server.key -out server.csr -subj /CN=localhost && " +
        "printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\n' > server.ext && " +
        "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key" + sign +
        "-extfile server.ext -out server.pem && " +
        "openssl req " + key + " -keyout client.key -out client.csr -subj /CN=client && " +
        "openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key" + sign + "-out client.pem && " +
        "openssl req " + key + " -keyout wrong.key -out wrong.csr -subj /CN=wrong && " +
        "openssl x509 -req -in wrong.csr -CA rogue.pem -CAkey rogue.key" + sign + "-out wrong.pem";
    ok_ = std::system(
              ("(" + script + ") > '" + (dir_ / "openssl.log").string() + "' 2>&1").c_str()) == 0;
    for (const auto& [name, content] : files) std::ofstream(dir_ / name) << content;
  }
  ~TestCertificates() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  TestCertificates(const TestCertificates&) = delete;
  TestCertificates& operator=(const TestCertificates&) = delete;

  bool ok() const { return ok_; }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string pem(const std::string& name) const {
    std::ifstream in(dir_ / name);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  std::filesystem::path dir_;
  bool ok_ = false;
};

}  // namespace apsis::testing

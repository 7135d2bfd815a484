#pragma once
// The TLS server context of `serve --tls-cert FILE --tls-key FILE` (docs/operations.md, "TLS").
#include <memory>
#include <stdexcept>
#include <string>

namespace boost::asio::ssl {
class context;
}

namespace uwbfuse::server::http {

// A certificate or key that cannot be used; the message names the file and what to do.
struct TlsConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// TLS 1.2 and 1.3 only, the certificate chain (PEM) and its private key (PEM), checked to match.
// Throws TlsConfigError.
std::shared_ptr<boost::asio::ssl::context> make_tls_context(const std::string& cert_file, const std::string& key_file);

}  // namespace uwbfuse::server::http

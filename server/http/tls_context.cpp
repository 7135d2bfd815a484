#include "server/http/tls_context.h"

#include <openssl/err.h>
#include <openssl/ssl.h>

#include <boost/asio/ssl/context.hpp>
#include <fstream>

namespace uwbfuse::server::http {
namespace ssl = boost::asio::ssl;

namespace {

// OpenSSL's reason for the last failure ("no start line", "key values mismatch"), or `fallback`.
std::string openssl_reason(const boost::system::error_code& ec) {
  const unsigned long e = ERR_peek_last_error();
  ERR_clear_error();
  if (e) {
    const char* reason = ERR_reason_error_string(e);
    if (reason) return reason;
  }
  return ec.message();
}

void require_readable(const std::string& file, const char* what, const char* flag) {
  if (file.empty()) throw TlsConfigError(std::string(flag) + " is needed as well: TLS needs both a certificate and its key");
  std::ifstream in(file);
  if (!in)
    throw TlsConfigError(std::string("cannot read the TLS ") + what + " " + file + " (" + flag +
                         "): check the path and that the server's user may read it");
}

}  // namespace

std::shared_ptr<ssl::context> make_tls_context(const std::string& cert_file, const std::string& key_file) {
  require_readable(cert_file, "certificate", "--tls-cert");
  require_readable(key_file, "private key", "--tls-key");
  auto ctx = std::make_shared<ssl::context>(ssl::context::tls_server);
  ctx->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 | ssl::context::no_sslv3 |
                   ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 | ssl::context::single_dh_use);
  // An encrypted key would make OpenSSL ask for its passphrase on the terminal (a hang under
  // systemd): no passphrase, so such a key fails with the message below instead.
  ctx->set_password_callback([](std::size_t, ssl::context::password_purpose) { return std::string(); });
  boost::system::error_code ec;
  ctx->use_certificate_chain_file(cert_file, ec);
  if (ec)
    throw TlsConfigError("the TLS certificate " + cert_file + " (--tls-cert) is not a PEM certificate (" + openssl_reason(ec) +
                         "): give the certificate chain in PEM, server certificate first");
  ctx->use_private_key_file(key_file, ssl::context::pem, ec);
  if (ec)
    throw TlsConfigError("the TLS private key " + key_file + " (--tls-key) is not a usable PEM key (" + openssl_reason(ec) +
                         "): give the unencrypted PEM private key of the certificate");
  if (SSL_CTX_check_private_key(ctx->native_handle()) != 1)
    throw TlsConfigError("the TLS private key " + key_file + " (--tls-key) does not belong to the certificate " + cert_file +
                         " (" + openssl_reason({}) + "): give the key the certificate was made for");
  return ctx;
}

}  // namespace uwbfuse::server::http

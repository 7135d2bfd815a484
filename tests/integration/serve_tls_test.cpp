// `uwbfuse serve --tls-cert --tls-key`: the real binary on loopback with a self-signed certificate
// made by the openssl tool at test time. HTTPS and WSS with certificate verification against that
// certificate, plain HTTP answered with a clear 400, a stalled handshake closed by the timeout
// with the server still serving, and unusable certificate or key files as startup errors (exit 2).
#include <sys/wait.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using uwbfuse::test::ServerProcess;
using TempDir = uwbfuse::test::TempDir;
using uwbfuse::test::with_stderr;

namespace {

namespace fs = std::filesystem;
namespace net = boost::asio;
namespace ssl = net::ssl;
namespace beast = boost::beast;
namespace bh = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

// A self-signed P-256 certificate for 127.0.0.1 (subjectAltName IP, as clients check it).
void make_certificate(const fs::path& cert, const fs::path& key) {
  const std::string cmd = "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2 -subj /CN=127.0.0.1"
                          " -addext subjectAltName=IP:127.0.0.1 -keyout '" + key.string() + "' -out '" + cert.string() +
                          "' 2>/dev/null";
  INFO("the openssl tool is needed (Debian package openssl, tools/setup.sh): " << cmd);
  REQUIRE(std::system(cmd.c_str()) == 0);
}

// A client context that trusts only `cert` and checks the server's name (IP) against it.
ssl::context client_context(const fs::path& cert) {
  ssl::context ctx(ssl::context::tls_client);
  ctx.load_verify_file(cert.string());
  ctx.set_verify_mode(ssl::verify_peer);
  return ctx;
}

using TlsStream = beast::ssl_stream<beast::tcp_stream>;

void connect_tls(TlsStream& s, int port) {
  beast::get_lowest_layer(s).expires_after(10s);
  beast::get_lowest_layer(s).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  s.set_verify_callback(ssl::host_name_verification("127.0.0.1"));
  s.handshake(ssl::stream_base::client);
}

bh::response<bh::string_body> https_get(int port, const fs::path& cert, const std::string& target,
                                         std::size_t pad_header_bytes = 0) {
  net::io_context ioc;
  ssl::context ctx = client_context(cert);
  TlsStream s(ioc, ctx);
  connect_tls(s, port);
  bh::request<bh::empty_body> req(bh::verb::get, target, 11);
  req.set(bh::field::host, "127.0.0.1");
  if (pad_header_bytes) req.set("X-Pad", std::string(pad_header_bytes, 'a'));
  bh::write(s, req);
  beast::flat_buffer buffer;
  bh::response<bh::string_body> res;
  bh::read(s, buffer, res);
  return res;
}

}  // namespace

TEST_CASE("serve --tls-cert/--tls-key: HTTPS and WSS on one port, plain HTTP refused, a stalled handshake closed") {
  TempDir tmp("uwbfuse-tls");
  const fs::path cert = tmp.path / "cert.pem", key = tmp.path / "key.pem";
  make_certificate(cert, key);
  ServerProcess server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", (tmp.path / "t.db").string(),
                                             "--sim", "paper", "--speed", "5", "--read-timeout", "2", "--max-header-bytes", "2048",
                                             "--tls-cert", cert.string(), "--tls-key", key.string()}));
  const auto listening = server.wait_for("listening on https://127.0.0.1:", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);

  // HTTPS, the certificate verified against the one the server was given.
  const auto health = https_get(port, cert, "/api/v1/health");
  REQUIRE(health.result_int() == 200);
  CHECK(nlohmann::json::parse(health.body()).at("status") == "ok");

  // The limits hold over TLS: headers over --max-header-bytes 2048 get 431.
  CHECK(https_get(port, cert, "/api/v1/health", 3000).result_int() == 431);

  // A client that does not trust the certificate fails the handshake (verification is real).
  {
    net::io_context ioc;
    ssl::context other(ssl::context::tls_client);
    other.set_verify_mode(ssl::verify_peer);
    TlsStream s(ioc, other);
    CHECK_THROWS_WITH(connect_tls(s, port), Catch::Contains("certificate verify failed"));
  }

  // WSS: the stream delivers fixes as JSON text frames.
  {
    net::io_context ioc;
    ssl::context ctx = client_context(cert);
    websocket::stream<TlsStream> ws(ioc, ctx);
    connect_tls(ws.next_layer(), port);
    ws.handshake("127.0.0.1", "/api/v1/stream");
    int fixes = 0;
    for (int i = 0; i < 20 && fixes < 3; ++i) {
      beast::flat_buffer b;
      beast::get_lowest_layer(ws).expires_after(10s);
      ws.read(b);
      const auto msg = nlohmann::json::parse(beast::buffers_to_string(b.data()));
      if (msg.at("type") == "fix") ++fixes;
    }
    CHECK(fixes == 3);
    ws.close(websocket::close_code::normal);
  }

  // Plain HTTP to the TLS port: a plain 400 that says to use https://, then the connection closes.
  const auto plain = uwbfuse::test::http_get(port, "/api/v1/health");
  CHECK(plain.status == 400);
  CHECK(nlohmann::json::parse(plain.body).at("error").at("code") == "tls_required");
  CHECK(plain.body.find("use https://") != std::string::npos);

  // A handshake that stalls after its first bytes is closed by --read-timeout (2 s).
  {
    net::io_context ioc;
    tcp::socket s(ioc);
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    const unsigned char start[] = {0x16, 0x03, 0x01, 0x00};  // a TLS record header, cut short
    net::write(s, net::buffer(start));
    const auto t0 = std::chrono::steady_clock::now();
    beast::tcp_stream ts(std::move(s));
    ts.expires_after(10s);  // the test's own bound, well above the server's 2 s
    char byte;
    beast::error_code ec;
    ts.read_some(net::buffer(&byte, 1), ec);
    const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CHECK(ec == net::error::eof);
    CHECK(waited_s >= 1.5);
    CHECK(waited_s < 5.0);
  }

  // Still serving, and /metrics counted the handshake the untrusting client gave up, the plain
  // request and the stalled handshake.
  const auto metrics = https_get(port, cert, "/metrics");
  REQUIRE(metrics.result_int() == 200);
  INFO(metrics.body());
  CHECK(metrics.body().find("\nuwbfuse_http_tls_handshake_failures_total 3\n") != std::string::npos);

  server.signal(SIGTERM);
  const auto code = server.wait(20s);
  REQUIRE(code);
  CHECK(*code == 0);
}

TEST_CASE("serve: an unusable TLS certificate or key is a startup error naming the file (exit 2)") {
  TempDir tmp("uwbfuse-tls");
  const fs::path cert = tmp.path / "cert.pem", key = tmp.path / "key.pem";
  make_certificate(cert, key);
  const fs::path other_cert = tmp.path / "other-cert.pem", other_key = tmp.path / "other-key.pem";
  make_certificate(other_cert, other_key);
  const fs::path garbage = tmp.path / "garbage.pem";
  std::ofstream(garbage) << "not a certificate\n";
  const fs::path missing = tmp.path / "missing.pem";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--tls-cert", missing.string(), "--tls-key", key.string()},
       "cannot read the TLS certificate " + missing.string() + " (--tls-cert)"},
      {{"--tls-cert", cert.string(), "--tls-key", missing.string()},
       "cannot read the TLS private key " + missing.string() + " (--tls-key)"},
      {{"--tls-cert", garbage.string(), "--tls-key", key.string()},
       "the TLS certificate " + garbage.string() + " (--tls-cert) is not a PEM certificate"},
      {{"--tls-cert", cert.string(), "--tls-key", garbage.string()}, "the TLS private key " + garbage.string()},
      {{"--tls-cert", cert.string(), "--tls-key", other_key.string()}, "the TLS private key " + other_key.string()},
      {{"--tls-cert", cert.string()}, "--tls-key is needed as well"},
  };
  for (const auto& [flags, expected] : cases) {
    std::vector<std::string> args{"serve", "--listen", "127.0.0.1:0", "--db", (tmp.path / "t.db").string()};
    args.insert(args.end(), flags.begin(), flags.end());
    ServerProcess p("/bin/sh", with_stderr(UWBFUSE_BIN, args));
    const auto code = p.wait(20s);
    INFO(p.output());
    REQUIRE(code);
    CHECK(*code == 2);
    CHECK(p.output().find(expected) != std::string::npos);
  }
}

#include "loopback_client.h"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <stdexcept>

#include "openapi_contract.h"

namespace uwbfuse::test {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

// Runs the io_context until the operation completed or the deadline passed.
void run_until(net::io_context& io, bool& done, std::chrono::milliseconds timeout, const char* what) {
  io.restart();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done && std::chrono::steady_clock::now() < deadline) io.run_one_for(std::chrono::milliseconds(20));
  if (!done) throw std::runtime_error(std::string("timed out: ") + what);
}

// Connects `stream` to 127.0.0.1:port within the timeout, or throws.
void connect_loopback(net::io_context& io, beast::tcp_stream& stream, int port, std::chrono::milliseconds timeout) {
  stream.expires_after(timeout);
  beast::error_code result;
  bool done = false;
  stream.async_connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)),
                       [&](beast::error_code ec) { result = ec; done = true; });
  run_until(io, done, timeout, "connect");
  if (result) throw std::runtime_error("connect: " + result.message());
}

}  // namespace

HttpResult raw_request(int port, const std::string& bytes, std::chrono::milliseconds timeout) {
  net::io_context io;
  beast::tcp_stream stream(io);
  connect_loopback(io, stream, port, timeout);
  beast::error_code result;
  bool done = false;
  net::async_write(stream, net::buffer(bytes), [&](beast::error_code ec, std::size_t) { result = ec; done = true; });
  run_until(io, done, timeout, "write request");
  if (result) throw std::runtime_error("write: " + result.message());
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  done = false;
  http::async_read(stream, buffer, res, [&](beast::error_code ec, std::size_t) { result = ec; done = true; });
  run_until(io, done, timeout, "read response");
  if (result) throw std::runtime_error("read: " + result.message());
  HttpResult out{res.result_int(), std::string(res[http::field::content_type]), std::move(res.body()), {}};
  for (const auto& field : res) out.headers.emplace_back(std::string(field.name_string()), std::string(field.value()));
  return out;
}

HttpResult http_get(int port, const std::string& target, std::chrono::milliseconds timeout) {
  return http_request(port, "GET", target, {}, {}, timeout);
}

std::string HttpResult::header(const std::string& name) const {
  for (const auto& [k, v] : headers)
    if (beast::iequals(k, name)) return v;
  return {};
}

int HttpResult::header_count(const std::string& name) const {
  int n = 0;
  for (const auto& [k, v] : headers) n += beast::iequals(k, name) ? 1 : 0;
  return n;
}

HttpResult http_request(int port, const std::string& method, const std::string& target, const std::string& token,
                        const std::string& body, std::chrono::milliseconds timeout) {
  HttpOptions options;
  options.timeout = timeout;
  return http_request(port, method, target, token, body, options);
}

HttpResult http_request(int port, const std::string& method, const std::string& target, const std::string& token,
                        const std::string& body, const HttpOptions& options) {
  const auto timeout = options.timeout;
  net::io_context io;
  beast::tcp_stream stream(io);
  connect_loopback(io, stream, port, timeout);
  beast::error_code result;
  bool done = false;

  http::request<http::string_body> req{http::string_to_verb(method), target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!token.empty()) req.set(http::field::authorization, "Bearer " + token);
  if (!body.empty()) {
    req.set(http::field::content_type, options.content_type);
    req.body() = body;
  }
  for (const auto& [name, value] : options.headers) req.set(name, value);
  req.prepare_payload();
  done = false;
  http::async_write(stream, req, [&](beast::error_code ec, std::size_t) { result = ec; done = true; });
  run_until(io, done, timeout, "write request");
  if (result) throw std::runtime_error("write: " + result.message());

  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(1ull << 31);
  parser.skip(method == "HEAD");  // a HEAD answer has GET's Content-Length and no body
  done = false;
  http::async_read(stream, buffer, parser, [&](beast::error_code ec, std::size_t) { result = ec; done = true; });
  run_until(io, done, timeout, ("read response to " + target).c_str());
  if (result) throw std::runtime_error("read: " + result.message());
  auto res = parser.release();
  HttpResult out{res.result_int(), std::string(res[http::field::content_type]), std::move(res.body()), {}};
  for (const auto& field : res) out.headers.emplace_back(std::string(field.name_string()), std::string(field.value()));
  // Every answer a test receives from the API is held to the OpenAPI document.
  if (target.rfind("/api/", 0) == 0 || target.rfind("/metrics", 0) == 0) {
    const auto broken = OpenApiContract::project().violations(method, target, out.status, out.content_type, out.body);
    if (!broken.empty()) {
      std::string list;
      for (const auto& b : broken) list += "\n  " + b;
      throw std::runtime_error("the answer breaks docs (server/api/openapi.json):" + list + "\n  body: " + out.body.substr(0, 400));
    }
  }
  return out;
}

struct WsClient::Impl {
  net::io_context io;
  websocket::stream<beast::tcp_stream> ws{io};
  beast::flat_buffer buffer;
  int close_code = 0;
};

WsClient::WsClient(int port, const std::string& target, std::chrono::milliseconds timeout)
    : impl_(std::make_unique<Impl>()) {
  beast::error_code result;
  bool done = false;
  beast::get_lowest_layer(impl_->ws).expires_after(timeout);
  beast::get_lowest_layer(impl_->ws)
      .async_connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)),
                     [&](beast::error_code ec) { result = ec; done = true; });
  run_until(impl_->io, done, timeout, "websocket connect");
  if (result) throw std::runtime_error("connect: " + result.message());
  done = false;
  impl_->ws.async_handshake("127.0.0.1:" + std::to_string(port), target,
                            [&](beast::error_code ec) { result = ec; done = true; });
  run_until(impl_->io, done, timeout, "websocket handshake");
  if (result) throw std::runtime_error("handshake: " + result.message());
  beast::get_lowest_layer(impl_->ws).expires_never();
  impl_->ws.read_message_max(1 << 20);
}

WsClient::~WsClient() {
  beast::error_code ec;
  beast::get_lowest_layer(impl_->ws).socket().close(ec);
}

std::optional<std::string> WsClient::read(std::chrono::milliseconds timeout) {
  beast::error_code result;
  bool done = false;
  impl_->buffer.clear();
  impl_->ws.async_read(impl_->buffer, [&](beast::error_code ec, std::size_t) { result = ec; done = true; });
  impl_->io.restart();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done && std::chrono::steady_clock::now() < deadline) impl_->io.run_one_for(std::chrono::milliseconds(20));
  if (!done) {
    // Abandon the read: cancel it and let the handler run so the stream stays usable.
    beast::get_lowest_layer(impl_->ws).cancel();
    impl_->io.restart();
    while (!done) impl_->io.run_one_for(std::chrono::milliseconds(20));
    return std::nullopt;
  }
  if (result) {
    if (result == websocket::error::closed) impl_->close_code = impl_->ws.reason().code;
    return std::nullopt;
  }
  return beast::buffers_to_string(impl_->buffer.data());
}

int WsClient::close_code() const { return impl_->close_code; }

}  // namespace uwbfuse::test

#pragma once
// Real loopback clients for the http tests: Beast's synchronous HTTP and WebSocket clients, and a
// temporary directory for web roots.
#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace uwbfuse::server::http::test {

namespace fs = std::filesystem;
namespace net = boost::asio;
namespace beast = boost::beast;
namespace bh = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

inline std::string str(beast::string_view s) { return std::string(s.data(), s.size()); }

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "uwbfuse-http-XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const fs::path& path() const { return path_; }
  void write(const std::string& rel, const std::string& content) const {
    const fs::path p = path_ / rel;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << content;
  }

 private:
  fs::path path_;
};

using Response = bh::response<bh::string_body>;

inline tcp::socket connect_to(net::io_context& ioc, std::uint16_t port) {
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  return socket;
}

inline Response read_response(tcp::socket& socket, beast::flat_buffer& buffer) {
  bh::response_parser<bh::string_body> parser;
  parser.body_limit(256u << 20);
  bh::read(socket, buffer, parser);
  return parser.release();
}

// One request on a fresh connection.
inline Response request(std::uint16_t port, const std::string& method, const std::string& target, const std::string& body = "",
                        const std::vector<std::pair<std::string, std::string>>& headers = {}) {
  net::io_context ioc;
  tcp::socket socket = connect_to(ioc, port);
  bh::request<bh::string_body> req;
  req.method_string(method);
  req.target(target);
  req.version(11);
  req.set(bh::field::host, "127.0.0.1");
  for (const auto& [k, v] : headers) req.set(k, v);
  req.body() = body;
  if (!body.empty() || method == "POST" || method == "PUT") req.prepare_payload();
  bh::write(socket, req);
  beast::flat_buffer buffer;
  Response res = read_response(socket, buffer);
  beast::error_code ec;
  socket.shutdown(tcp::socket::shutdown_both, ec);
  return res;
}

inline Response get(std::uint16_t port, const std::string& target) { return request(port, "GET", target); }

// Bytes exactly as given, for requests a well-behaved client would not make.
inline Response raw_request(std::uint16_t port, const std::string& bytes) {
  net::io_context ioc;
  tcp::socket socket = connect_to(ioc, port);
  net::write(socket, net::buffer(bytes));
  beast::flat_buffer buffer;
  return read_response(socket, buffer);
}

using Headers = std::vector<std::pair<std::string, std::string>>;

class WsClient {
 public:
  // receive_buffer > 0 pins the socket's kernel receive buffer (no autotuning), so a client that
  // does not read backs the server up after that many bytes instead of megabytes.
  explicit WsClient(std::uint16_t port, int receive_buffer = 0) : WsClient(port, "/api/v1/stream", {}, receive_buffer) {}

  // Beast's handshake to `target` with extra request headers (Origin, Authorization). Throws
  // if the server declines; use try_handshake() to see the refusal.
  WsClient(std::uint16_t port, const std::string& target, const Headers& headers, int receive_buffer = 0) : ws_(ioc_) {
    const auto res = try_handshake(port, target, headers, receive_buffer);
    if (res.result_int() != 101) throw std::runtime_error("handshake declined: " + std::to_string(res.result_int()) + " " + res.body());
  }

  // The server's answer to the upgrade (101 when accepted; otherwise the error response, body included).
  websocket::response_type try_handshake(std::uint16_t port, const std::string& target, const Headers& headers,
                                         int receive_buffer = 0) {
    auto& s = ws_.next_layer();
    s.open(tcp::v4());
    if (receive_buffer > 0) s.set_option(net::socket_base::receive_buffer_size(receive_buffer));
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    ws_.set_option(websocket::stream_base::decorator([headers](websocket::request_type& req) {
      for (const auto& [k, v] : headers) req.set(k, v);
    }));
    // The asynchronous handshake: Beast 1.74's synchronous one leaves `res` empty when the server
    // declines, and the declined answer is what the tests look at.
    websocket::response_type res;
    ws_.async_handshake(res, "127.0.0.1", target, [](beast::error_code) {});
    ioc_.run();
    ioc_.restart();
    return res;
  }
  // An unconnected client, for try_handshake().
  struct Unconnected {};
  explicit WsClient(Unconnected) : ws_(ioc_) {}
  void write(const std::string& text) { ws_.write(net::buffer(text)); }

  // The next text message, or nullopt once the server closed the stream (see close_code()).
  std::optional<std::string> read() {
    buffer_.consume(buffer_.size());
    beast::error_code ec;
    ws_.read(buffer_, ec);
    if (ec) {
      closed_ = true;
      return std::nullopt;
    }
    return beast::buffers_to_string(buffer_.data());
  }
  bool closed() const { return closed_; }
  std::uint16_t close_code() const { return ws_.reason().code; }
  std::string close_reason() const { return std::string(ws_.reason().reason.c_str()); }
  void close() {
    beast::error_code ec;
    ws_.close(websocket::close_code::normal, ec);
  }

 private:
  net::io_context ioc_;
  websocket::stream<tcp::socket> ws_;
  beast::flat_buffer buffer_;
  bool closed_ = false;
};

// Waits for a condition that another thread makes true; false if it never does within `limit`
// (a guard against hanging, not a speed requirement).
inline bool eventually(const std::function<bool()>& condition, std::chrono::seconds limit = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace uwbfuse::server::http::test

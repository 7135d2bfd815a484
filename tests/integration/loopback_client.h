#pragma once
// A small HTTP and WebSocket client for the integration tests, with a deadline on every
// operation (a hung server fails the test instead of hanging it).
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace uwbfuse::test {

struct HttpResult {
  unsigned status = 0;
  std::string content_type;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  // every header, in order
  // The first header of that name (case-insensitive), or "" when there is none.
  std::string header(const std::string& name) const;
  // How many headers of that name came (a policy may come twice).
  int header_count(const std::string& name) const;
};

// What http_request sends besides method, target, token and body.
struct HttpOptions {
  std::string content_type = "application/json";  // for a non-empty body
  std::vector<std::pair<std::string, std::string>> headers;  // more request headers
  std::chrono::milliseconds timeout = std::chrono::seconds(10);
};

// `method` http://127.0.0.1:port/target, with a bearer token and a JSON body when given. Throws on
// connection failure or timeout, and when an answer from /api/ or /metrics is not what
// server/api/openapi.json documents (tests/contracts/openapi_contract.h).
HttpResult http_request(int port, const std::string& method, const std::string& target, const std::string& token = {},
                        const std::string& body = {}, std::chrono::milliseconds timeout = std::chrono::seconds(10));
// The same with a body of any type (a floor plan image) and more headers (If-None-Match).
HttpResult http_request(int port, const std::string& method, const std::string& target, const std::string& token,
                        const std::string& body, const HttpOptions& options);
// Writes `bytes` as they are (a request line, headers, maybe no body) and reads one answer: for
// refusals made on the header alone (413 by Content-Length), where sending the body would only
// meet a closed connection. Throws on connection failure or timeout.
HttpResult raw_request(int port, const std::string& bytes, std::chrono::milliseconds timeout = std::chrono::seconds(10));
// GET http://127.0.0.1:port/target. Throws on connection failure or timeout.
HttpResult http_get(int port, const std::string& target, std::chrono::milliseconds timeout = std::chrono::seconds(10));

class WsClient {
 public:
  WsClient(int port, const std::string& target, std::chrono::milliseconds timeout = std::chrono::seconds(5));
  ~WsClient();
  // The next text message; nullopt on timeout or when the server closed the connection. A read
  // that timed out leaves the stream unusable (Beast cannot resume a cancelled frame read), so
  // time out only when the test is done with this client.
  std::optional<std::string> read(std::chrono::milliseconds timeout);
  // Close code the server sent, once read() returned nullopt because of a close (0 if none).
  int close_code() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uwbfuse::test

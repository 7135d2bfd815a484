// The server's answers decided without a socket (http_decisions.h): routing, the upgrade's
// checks, static files, body and upload limits, read errors, the rate limit, REST answers. The
// same paths through a real server are in http_limits.cpp, http_static.cpp and http_ws_access.cpp.
#include <catch2/catch.hpp>
#include <memory>
#include <stdexcept>
#include <string>

#include "http_test_support.h"
#include "server/http/http_decisions.h"
#include "server/http/server_state.h"

using namespace uwbfuse::server;
using namespace uwbfuse::server::http;
namespace bh = boost::beast::http;
using uwbfuse::server::http::test::TempDir;

namespace {

std::shared_ptr<ServerState> make_state(HttpServerOptions options = {}, RestHandler rest = {}) {
  options.rest_workers = 1;
  return std::make_shared<ServerState>(std::move(options), std::move(rest));
}

RestHandler echo_handler() {
  return [](const HttpRequest& r) { return HttpResponse{200, "application/json", {}, "{\"path\":\"" + r.path + "\"}", {}}; };
}

Request make_request(bh::verb method, const std::string& target, std::string body = {}) {
  Request req{method, target, 11};
  req.set(bh::field::host, "127.0.0.1");
  req.body() = std::move(body);
  if (!req.body().empty()) req.prepare_payload();
  return req;
}

Request upgrade_request(const std::string& target, const char* origin = nullptr) {
  Request req = make_request(bh::verb::get, target);
  req.set(bh::field::connection, "Upgrade");
  req.set(bh::field::upgrade, "websocket");
  req.set(bh::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  req.set(bh::field::sec_websocket_version, "13");
  if (origin) req.set(bh::field::origin, origin);
  return req;
}

unsigned status_of(const Reply& r) {
  return std::visit([](const auto& res) { return res.result_int(); }, r);
}

// The reply of a route that answers at once.
const Reply& reply_of(const Route& r) {
  REQUIRE(std::holds_alternative<Reply>(r));
  return std::get<Reply>(r);
}

std::string body_of(const Reply& r) {
  REQUIRE(std::holds_alternative<StringReply>(r));
  return std::get<StringReply>(r).body();
}

}  // namespace

TEST_CASE("routing: API paths go to the REST handler, others to the files", "[http][decisions]") {
  auto state = make_state({}, echo_handler());
  auto req = make_request(bh::verb::put, "/api/v1/anchors%2Fx?a=1&b=%20", "{\"k\":1}");
  auto r = route(req, *state, "10.0.0.1");
  REQUIRE(std::holds_alternative<ServeRest>(r));
  const auto& rest = std::get<ServeRest>(r).request;
  CHECK(rest.method == "PUT");
  CHECK(rest.path == "/api/v1/anchors/x");
  REQUIRE(rest.param("b"));
  CHECK(*rest.param("b") == " ");
  CHECK(rest.body == "{\"k\":1}");

  auto metrics = make_request(bh::verb::get, "/metrics");
  CHECK(std::holds_alternative<ServeRest>(route(metrics, *state, "10.0.0.1")));

  auto bad = make_request(bh::verb::get, "/api/%zz");
  CHECK(status_of(reply_of(route(bad, *state, "10.0.0.1"))) == 400);

  auto no_api_state = make_state();
  auto api = make_request(bh::verb::get, "/api/v1/health");
  const auto& none = reply_of(route(api, *no_api_state, "10.0.0.1"));
  CHECK(status_of(none) == 404);
  CHECK(body_of(none).find("no API is configured") != std::string::npos);
}

TEST_CASE("routing: the stream needs an upgrade from an allowed origin", "[http][decisions]") {
  auto state = make_state({}, echo_handler());
  auto plain = make_request(bh::verb::get, "/api/v1/stream");
  CHECK(status_of(reply_of(route(plain, *state, "10.0.0.1"))) == 426);

  auto elsewhere = upgrade_request("/api/v1/fixes");
  CHECK(status_of(reply_of(route(elsewhere, *state, "10.0.0.1"))) == 404);

  auto foreign = upgrade_request("/api/v1/stream", "https://evil.example");
  const auto& refused = reply_of(route(foreign, *state, "10.0.0.1"));
  CHECK(status_of(refused) == 403);
  CHECK(body_of(refused).find("forbidden_origin") != std::string::npos);
  CHECK(state->origin_refused.load() == 1);

  auto ok = upgrade_request("/api/v1/stream?tags=T0&token=abc", "http://127.0.0.1:8080");
  auto r = route(ok, *state, "10.0.0.1");
  REQUIRE(std::holds_alternative<StreamUpgrade>(r));
  auto& up = std::get<StreamUpgrade>(r);
  REQUIRE(up.filter);
  CHECK(up.filter->tags == std::vector<std::string>{"T0"});
  REQUIRE(up.auth.param("token"));
  StreamGrant grant;
  CHECK_FALSE(upgrade_refusal(ok, grant, up, *state, "10.0.0.1"));

  // A bad subscription is answered after the token check, which comes first.
  auto bad_filter = upgrade_request("/api/v1/stream?sources=gps");
  auto rb = route(bad_filter, *state, "10.0.0.1");
  REQUIRE(std::holds_alternative<StreamUpgrade>(rb));
  auto& bad_up = std::get<StreamUpgrade>(rb);
  CHECK_FALSE(bad_up.filter);
  const auto bad_answer = upgrade_refusal(bad_filter, grant, bad_up, *state, "10.0.0.1");
  REQUIRE(bad_answer);
  CHECK(bad_answer->result_int() == 400);
  CHECK(bad_answer->body().find("bad_parameter") != std::string::npos);

  StreamGrant denied;
  denied.refused = HttpResponse{401, "application/json", {}, R"({"error":{"code":"unauthorized","message":"x"}})", {}};
  const auto no = upgrade_refusal(ok, denied, up, *state, "10.0.0.1");
  REQUIRE(no);
  CHECK(no->result_int() == 401);
  CHECK(state->stream_auth_refused.load() == 1);
}

TEST_CASE("static files: GET, HEAD, 304 on a matching ETag, 405, 400 and 404", "[http][decisions]") {
  TempDir root;
  root.write("index.html", "<!doctype html><p>hi</p>");
  HttpServerOptions options;
  options.web_root = root.path().string();
  auto state = make_state(options);

  const auto get = static_reply(make_request(bh::verb::get, "/"), "/", state->files);
  REQUIRE(std::holds_alternative<bh::response<bh::file_body>>(get));
  const auto& file = std::get<bh::response<bh::file_body>>(get);
  CHECK(file.result_int() == 200);
  CHECK(file[bh::field::content_type].starts_with("text/html"));
  CHECK(file[bh::field::cache_control] == "no-cache");
  const std::string etag = uwbfuse::server::http::test::str(file[bh::field::etag]);
  CHECK_FALSE(etag.empty());
  CHECK(file[bh::field::content_length] == "24");

  const auto head = static_reply(make_request(bh::verb::head, "/index.html"), "/index.html", state->files);
  REQUIRE(std::holds_alternative<bh::response<bh::empty_body>>(head));
  CHECK(std::get<bh::response<bh::empty_body>>(head)[bh::field::content_length] == "24");

  auto conditional = make_request(bh::verb::get, "/");
  conditional.set(bh::field::if_none_match, "\"other\", " + etag);
  CHECK(status_of(static_reply(conditional, "/", state->files)) == 304);

  const auto post = static_reply(make_request(bh::verb::post, "/"), "/", state->files);
  CHECK(status_of(post) == 405);
  CHECK(std::get<StringReply>(post)[bh::field::allow] == "GET, HEAD");
  CHECK(status_of(static_reply(make_request(bh::verb::get, "/x"), "/../etc/passwd", state->files)) == 400);
  CHECK(status_of(static_reply(make_request(bh::verb::get, "/missing.js"), "/missing.js", state->files)) == 404);
}

TEST_CASE("the header decides the body limit: 413 over it, floor plans and uploads bounded", "[http][decisions]") {
  HttpServerOptions options;
  options.body_limit = 1000;
  options.upload_body_limit = 5000;
  options.max_uploads = 1;
  auto state = make_state(options);

  CHECK(max_body_limit(*state) == kFloorplanMaxBytes);
  auto small = admit_header(make_request(bh::verb::post, "/api/v1/points"), 10, *state, "10.0.0.1");
  CHECK_FALSE(small.refused);
  CHECK(small.body_limit == 1000);

  auto big = admit_header(make_request(bh::verb::post, "/api/v1/points"), 1001, *state, "10.0.0.1");
  REQUIRE(big.refused);
  CHECK(big.refused->result_int() == 413);
  CHECK(big.refused->body().find("--max-body-bytes") != std::string::npos);
  CHECK_FALSE(big.refused->keep_alive());
  CHECK(state->bad_requests.load() == 1);

  // Floor plans over the ordinary limit: kMaxLargeBodies at once, 503 beyond, closing after it.
  std::vector<HeaderVerdict> held;
  for (int i = 0; i < ServerState::kMaxLargeBodies; ++i) {
    held.push_back(admit_header(make_request(bh::verb::put, "/api/v1/floorplan"), 2'000'000, *state, "10.0.0.1"));
    CHECK_FALSE(held.back().refused);
    CHECK(held.back().body_limit == kFloorplanMaxBytes);
  }
  auto third = admit_header(make_request(bh::verb::put, "/api/v1/floorplan"), 2'000'000, *state, "10.0.0.1");
  REQUIRE(third.refused);
  CHECK(third.refused->result_int() == 503);
  CHECK(third.refused->at(bh::field::retry_after) == "2");
  CHECK_FALSE(third.refused->keep_alive());
  CHECK(state->large_bodies_refused.load() == 1);
  held.clear();  // the bodies were answered
  CHECK(state->large_bodies.load() == 0);
  CHECK_FALSE(admit_header(make_request(bh::verb::put, "/api/v1/floorplan"), 2'000'000, *state, "10.0.0.1").refused);

  // IMU uploads: their own limit and max_uploads at once (429).
  auto upload = admit_header(make_request(bh::verb::post, "/api/v1/imu/calibrate"), 4000, *state, "10.0.0.1");
  CHECK_FALSE(upload.refused);
  CHECK(upload.body_limit == 5000);
  auto second = admit_header(make_request(bh::verb::post, "/api/v1/imu/calibrate"), 4000, *state, "10.0.0.1");
  REQUIRE(second.refused);
  CHECK(second.refused->result_int() == 429);
  CHECK(state->uploads_refused.load() == 1);
  upload.upload.reset();  // handled
  CHECK_FALSE(admit_header(make_request(bh::verb::post, "/api/v1/imu/calibrate"), 4000, *state, "10.0.0.1").refused);
  auto over = admit_header(make_request(bh::verb::post, "/api/v1/imu/calibrate"), 5001, *state, "10.0.0.1");
  REQUIRE(over.refused);
  CHECK(over.refused->body().find("--max-upload-bytes") != std::string::npos);
}

TEST_CASE("read errors: 431, 400 for malformed HTTP, nothing for a closed connection", "[http][decisions]") {
  auto state = make_state();
  RequestParser parser;
  const auto too_long = read_error_reply(bh::error::header_limit, parser, *state, "10.0.0.1");
  REQUIRE(too_long);
  CHECK(too_long->result_int() == 431);
  const auto bad = read_error_reply(bh::error::bad_method, parser, *state, "10.0.0.1");
  REQUIRE(bad);
  CHECK(bad->result_int() == 400);
  CHECK(state->bad_requests.load() == 2);
  CHECK_FALSE(read_error_reply(bh::error::end_of_stream, parser, *state, "10.0.0.1"));
  CHECK_FALSE(read_error_reply(boost::beast::error::timeout, parser, *state, "10.0.0.1"));
  CHECK(state->read_timeouts.load() == 0);  // nothing was received: an idle keep-alive, not a slow sender
}

TEST_CASE("the rate limit answers 429 with Retry-After per address", "[http][decisions]") {
  HttpServerOptions options;
  options.rate_limit = 0.001;
  options.rate_burst = 2;
  auto state = make_state(options);
  const auto req = make_request(bh::verb::get, "/api/v1/health");
  CHECK_FALSE(rate_limit_reply(req, *state, "10.0.0.1"));
  CHECK_FALSE(rate_limit_reply(req, *state, "10.0.0.1"));
  const auto third = rate_limit_reply(req, *state, "10.0.0.1");
  REQUIRE(third);
  CHECK(third->result_int() == 429);
  CHECK_FALSE(third->at(bh::field::retry_after).empty());
  CHECK_FALSE(rate_limit_reply(req, *state, "10.0.0.2"));  // another address has its own bucket
}

TEST_CASE("REST answers: HEAD keeps the length, a throwing handler is a counted 500", "[http][decisions]") {
  auto head = rest_reply(11, true, true, HttpResponse{200, "application/json", {{"ETag", "\"1\""}}, "{\"a\":1}", {}});
  CHECK(head.body().empty());
  CHECK(head[bh::field::content_length] == "7");
  CHECK(head[bh::field::etag] == "\"1\"");
  CHECK(head[bh::field::cache_control] == "no-store");
  CHECK(head.keep_alive());

  auto state = make_state({}, [](const HttpRequest&) -> HttpResponse { throw std::runtime_error("boom"); });
  HttpRequest req;
  req.method = "GET";
  req.path = "/api/v1/x";
  const auto res = call_handler(*state, req, "10.0.0.1");
  CHECK(res.status == 500);
  CHECK(res.body.find("boom") != std::string::npos);
  CHECK(state->handler_errors.load() == 1);

  const auto busy = rest_busy_reply(make_request(bh::verb::get, "/api/v1/x"), *state, "10.0.0.1");
  CHECK(busy.result_int() == 503);
  CHECK(busy[bh::field::retry_after] == "1");
}

TEST_CASE("errors: the JSON shape, and a close when there was no request", "[http][decisions]") {
  const auto unparsed = error_reply(nullptr, 400, "bad_request", "nope");
  CHECK(unparsed.version() == 11);
  CHECK_FALSE(unparsed.keep_alive());
  CHECK(unparsed.body() == R"({"error":{"code":"bad_request","message":"nope"}})");
  CHECK(unparsed[bh::field::content_type] == "application/json");
  CHECK_FALSE(unparsed["Content-Security-Policy"].empty());

  auto head_req = make_request(bh::verb::head, "/x");
  const auto head = error_reply(&head_req, 404, "not_found", "no such file");
  CHECK(head.keep_alive());
  CHECK(head.body().empty());
  CHECK(head[bh::field::content_length] != "0");

  auto state = make_state();
  const auto plain = plain_on_tls_reply(*state, "10.0.0.1");
  CHECK(plain.starts_with("HTTP/1.1 400 Bad Request\r\n"));
  CHECK(plain.find("tls_required") != std::string_view::npos);
  CHECK(state->tls_handshake_failures.load() == 1);
}

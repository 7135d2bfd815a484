// The floor plan API (docs/api.md, "Floor plan") on a real `uwbfuse serve` over loopback, with a
// temporary SQLite database: PNG, JPEG and SVG uploads come back byte for byte under their type
// (an SVG sandboxed), a type the body does not match or that is not an image is 415 naming what
// the bytes are, more than 20 MiB is 413 while 20 MiB is taken (every other route keeps its 1 MiB),
// writes need an admin token, GET revalidates by ETag, and the placement is checked field by field.
// Everything is in SQLite and survives a restart. Every /api/ answer is held to openapi.json.
#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <catch2/catch.hpp>
#include <csignal>
#include <nlohmann/json.hpp>
#include <random>
#include <sqlite3.h>
#include <string>
#include <thread>
#include <vector>

#include "loopback_client.h"
#include "openapi_contract.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::http_get;
using uwbfuse::test::http_request;
using uwbfuse::test::HttpOptions;
using uwbfuse::test::HttpResult;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::TempDir;
using uwbfuse::test::with_stderr;

namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace bh = beast::http;
constexpr std::size_t kMax = 20u << 20;  // 20 MiB

std::string random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (auto& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

// The server checks only the leading bytes; the rest is arbitrary (and includes NUL bytes, which
// a text column would cut off).
std::string png(std::size_t n, unsigned seed = 1) { return std::string("\x89PNG\r\n\x1a\n", 8) + random_bytes(n - 8, seed); }
std::string jpeg(std::size_t n, unsigned seed = 2) { return "\xFF\xD8\xFF\xE0" + random_bytes(n - 4, seed); }
const std::string kSvg =
    "\xEF\xBB\xBF<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- drawn by hand -->\n"
    "<!DOCTYPE svg PUBLIC \"-//W3C//DTD SVG 1.1//EN\" \"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd\">\n"
    "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" height=\"100\"><rect width=\"200\" height=\"100\" fill=\"#0af\"/>"
    "<script>alert(1)</script></svg>\n";

HttpResult put_image(int port, const std::string& token, const std::string& type, const std::string& bytes) {
  HttpOptions o;
  o.content_type = type;
  o.headers = {{"Content-Type", type}};  // also on an empty body, which gets no type by default
  o.timeout = 60s;
  return http_request(port, "PUT", "/api/v1/floorplan", token, bytes, o);
}

std::string error_message(const HttpResult& r) {
  INFO(r.body);
  return json::parse(r.body).at("error").at("message");
}

// A request whose header announces `length` body bytes, of which none are sent: the server must
// answer from the header alone. (Sending 20 MiB that the server refuses would race the client's
// writes against the server's close.) The answer is held to the OpenAPI document too.
bh::response<bh::string_body> header_only(int port, const std::string& method, const std::string& target,
                                          const std::string& type, std::size_t length) {
  net::io_context ioc;
  net::ip::tcp::socket s(ioc);
  s.connect(net::ip::tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  timeval tv{10, 0};  // a server that never answers fails the read instead of hanging the test
  setsockopt(s.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  net::write(s, net::buffer(method + " " + target + " HTTP/1.1\r\nHost: x\r\nContent-Type: " + type +
                            "\r\nContent-Length: " + std::to_string(length) + "\r\n\r\n"));
  beast::flat_buffer buffer;
  bh::response<bh::string_body> res;
  bh::read(s, buffer, res);
  const auto broken = uwbfuse::test::OpenApiContract::project().violations(
      method, target, res.result_int(), std::string(res[bh::field::content_type]), res.body());
  for (const auto& b : broken) FAIL_CHECK(b);
  return res;
}

std::string sqlite_one(const std::string& db, const std::string& sql) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  REQUIRE(sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr) == SQLITE_OK);
  REQUIRE(sqlite3_step(st) == SQLITE_ROW);
  const auto* t = sqlite3_column_text(st, 0);
  std::string out = t ? reinterpret_cast<const char*>(t) : "";
  sqlite3_finalize(st);
  sqlite3_close(h);
  return out;
}

struct Serve {
  ServerProcess server;
  int port = 0;
  explicit Serve(const std::string& db)
      : server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", db, "--sim", "paper",
                                                    "--speed", "1"})) {
    const auto line = server.wait_for("listening on http://127.0.0.1:", 20s);
    INFO(server.output());
    REQUIRE(line);
    port = uwbfuse::test::port_from_listening_line(*line);
  }
  ~Serve() {
    server.signal(SIGTERM);
    server.wait(10s);
  }
};

}  // namespace

TEST_CASE("serve: the floor plan image and its placement over REST", "[floorplan]") {
  TempDir dir("uwbfuse-floorplan");
  const std::string db = (dir.path / "f.db").string();
  const std::string admin = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  const std::string reader = uwbfuse::test::create_token(UWBFUSE_BIN, db, "read");
  const std::string big_png = png(3u << 20);  // 3 MiB: beyond the 1 MiB every other body may have
  std::string svg_etag;

  {
    Serve s(db);
    const int port = s.port;

    // Nothing stored yet.
    CHECK(http_get(port, "/api/v1/floorplan").status == 404);
    const json none = json::parse(http_get(port, "/api/v1/floorplan/placement").body);
    CHECK(none.at("updated_ts").is_null());
    CHECK(none.at("metres_per_pixel") == 0.01);
    CHECK(none.at("image").is_null());

    // Writes need admin.
    CHECK(put_image(port, "", "image/png", png(100)).status == 401);
    CHECK(put_image(port, reader, "image/png", png(100)).status == 403);
    CHECK(http_get(port, "/api/v1/floorplan").status == 404);

    // PNG: stored as sent, served back under its type with an ETag, revalidated to a bare 304.
    const auto put = put_image(port, admin, "image/png", big_png);
    INFO(put.body);
    REQUIRE(put.status == 200);
    const json stored = json::parse(put.body);
    CHECK(stored.at("media_type") == "image/png");
    CHECK(stored.at("bytes") == big_png.size());
    const std::string etag = stored.at("etag");
    const auto got = http_get(port, "/api/v1/floorplan", 30s);
    REQUIRE(got.status == 200);
    CHECK(got.content_type == "image/png");
    CHECK(got.body.size() == big_png.size());
    CHECK(got.body == big_png);
    CHECK(got.header("ETag") == etag);
    CHECK(got.header("Cache-Control") == "no-cache");
    CHECK(sqlite_one(db, "SELECT length(image) FROM floorplan") == std::to_string(big_png.size()));
    const json told = json::parse(http_get(port, "/api/v1/floorplan/placement").body).at("image");
    CHECK(told.at("etag") == etag);
    CHECK(told.at("bytes") == big_png.size());
    CHECK(told.at("media_type") == "image/png");
    HttpOptions revalidate;
    revalidate.headers = {{"If-None-Match", etag}};
    const auto same = http_request(port, "GET", "/api/v1/floorplan", "", "", revalidate);
    CHECK(same.status == 304);
    CHECK(same.body.empty());
    CHECK(same.header("ETag") == etag);
    revalidate.headers = {{"If-None-Match", "\"other\", W/" + etag}};
    CHECK(http_request(port, "GET", "/api/v1/floorplan", "", "", revalidate).status == 304);
    revalidate.headers = {{"If-None-Match", "\"other\""}};
    CHECK(http_request(port, "GET", "/api/v1/floorplan", "", "", revalidate).status == 200);
    const auto head = http_request(port, "HEAD", "/api/v1/floorplan", "", "");
    CHECK(head.status == 200);
    CHECK(head.body.empty());

    // JPEG, then SVG: each replaces the last; the SVG is served in a sandbox.
    const std::string jpg = jpeg(5000);
    REQUIRE(put_image(port, admin, "image/jpeg", jpg).status == 200);
    const auto got_jpg = http_get(port, "/api/v1/floorplan");
    CHECK(got_jpg.content_type == "image/jpeg");
    CHECK(got_jpg.body == jpg);
    CHECK(got_jpg.header("ETag") != etag);
    const auto put_svg = put_image(port, admin, "image/svg+xml; charset=utf-8", kSvg);
    INFO(put_svg.body);
    REQUIRE(put_svg.status == 200);
    svg_etag = json::parse(put_svg.body).at("etag");
    const auto got_svg = http_get(port, "/api/v1/floorplan");
    CHECK(got_svg.content_type == "image/svg+xml");
    CHECK(got_svg.body == kSvg);
    CHECK(got_svg.header_count("Content-Security-Policy") == 2);  // the server's, and the sandbox
    bool sandboxed = false;
    for (const auto& [k, v] : got_svg.headers)
      if (beast::iequals(k, "Content-Security-Policy") && v.rfind("sandbox", 0) == 0) sandboxed = true;
    CHECK(sandboxed);
    CHECK(got_jpg.header_count("Content-Security-Policy") == 1);

    // Not an accepted type, or bytes that are not what the type says: 415 naming what they are.
    const auto gif = put_image(port, admin, "image/gif", "GIF89a" + random_bytes(100, 3));
    CHECK(gif.status == 415);
    CHECK(error_message(gif).find("expected image/png, image/jpeg or image/svg+xml, got 'image/gif'") != std::string::npos);
    CHECK(put_image(port, admin, "text/plain", "hello").status == 415);
    const auto lie = put_image(port, admin, "image/png", jpg);
    CHECK(lie.status == 415);
    CHECK(error_message(lie).find("Content-Type says image/png but the body is a JPEG image") != std::string::npos);
    const auto html = put_image(port, admin, "image/svg+xml", "<!DOCTYPE html><html><script>x()</script></html>");
    CHECK(html.status == 415);
    CHECK(error_message(html).find("the body is HTML") != std::string::npos);
    const auto gif_as_png = put_image(port, admin, "image/png", "GIF89a" + random_bytes(100, 4));
    CHECK(gif_as_png.status == 415);
    CHECK(error_message(gif_as_png).find("a GIF image") != std::string::npos);
    CHECK(json::parse(put_image(port, admin, "image/png", "").body).at("error").at("code") == "bad_body");
    CHECK(http_get(port, "/api/v1/floorplan").body == kSvg);  // refused uploads changed nothing

    // The size limit: 20 MiB is taken, one byte more is 413 from the header alone; any other
    // route still refuses more than its 1 MiB.
    const auto over = header_only(port, "PUT", "/api/v1/floorplan", "image/png", kMax + 1);
    CHECK(over.result_int() == 413);
    CHECK(over.body().find("20971520 bytes (20 MiB)") != std::string::npos);
    const auto anchors = header_only(port, "PUT", "/api/v1/anchors", "application/json", 2u << 20);
    CHECK(anchors.result_int() == 413);
    CHECK(anchors.body().find("(--max-body-bytes)") != std::string::npos);
    const std::string full = png(kMax, 5);
    const auto at_limit = put_image(port, admin, "image/png", full);
    INFO(at_limit.body);
    CHECK(at_limit.status == 200);
    CHECK(http_get(port, "/api/v1/floorplan", 30s).body == full);
    REQUIRE(put_image(port, admin, "image/svg+xml", kSvg).status == 200);

    // A client that asks first (curl does above 1 MB) is told to go on, then answered.
    {
      net::io_context ioc;
      net::ip::tcp::socket sock(ioc);
      sock.connect(net::ip::tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
      timeval tv{10, 0};
      setsockopt(sock.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
      const std::string body = png(2u << 20, 8);
      net::write(sock, net::buffer("PUT /api/v1/floorplan HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + admin +
                                   "\r\nContent-Type: image/png\r\nExpect: 100-continue\r\nContent-Length: " +
                                   std::to_string(body.size()) + "\r\n\r\n"));
      beast::flat_buffer buffer;
      bh::response<bh::empty_body> interim;
      bh::read(sock, buffer, interim);
      CHECK(interim.result_int() == 100);
      net::write(sock, net::buffer(body));
      bh::response<bh::string_body> final_answer;
      bh::read(sock, buffer, final_answer);
      CHECK(final_answer.result_int() == 200);
      CHECK(http_get(port, "/api/v1/floorplan", 30s).body == body);
    }

    // Two uploads over the normal limit whose bodies are still coming hold both slots: a third
    // is 503 with Retry-After (each would hold up to 20 MiB); once they are gone it is taken.
    {
      net::io_context ioc;
      std::vector<net::ip::tcp::socket> held;
      for (int i = 0; i < 2; ++i) {
        held.emplace_back(ioc);
        held.back().connect(net::ip::tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
        net::write(held.back(), net::buffer("PUT /api/v1/floorplan HTTP/1.1\r\nHost: x\r\nContent-Type: image/png\r\n"
                                            "Content-Length: 10485760\r\n\r\n\x89PNG\r\n\x1a\n"));
      }
      HttpResult busy;
      for (int i = 0; i < 50; ++i) {  // until the server has read both headers
        busy = put_image(port, admin, "image/png", png(2u << 20, 6));
        if (busy.status == 503) break;
        std::this_thread::sleep_for(100ms);
      }
      CHECK(busy.status == 503);
      CHECK(busy.header("Retry-After") == "2");
      CHECK(error_message(busy).find("2 large uploads are in progress") != std::string::npos);
      CHECK(put_image(port, admin, "image/png", png(1000, 7)).status == 200);  // a small one needs no slot
    }
    HttpResult after;
    for (int i = 0; i < 50; ++i) {  // the closed connections give their slots back
      after = put_image(port, admin, "image/svg+xml", kSvg + std::string(2u << 20, ' '));
      if (after.status == 200) break;
      std::this_thread::sleep_for(100ms);
    }
    CHECK(after.status == 200);
    const std::string metrics = http_get(port, "/metrics").body;
    const auto at = metrics.find("\nuwbfuse_http_large_uploads_refused_total ");
    REQUIRE(at != std::string::npos);
    CHECK(std::stod(metrics.substr(at + 42)) >= 1);  // counted
    REQUIRE(put_image(port, admin, "image/svg+xml", kSvg).status == 200);

    // Placement: every field checked, a refusal names it and changes nothing.
    const std::string good = R"({"origin":{"x":-1.5,"y":12.25},"metres_per_pixel":0.025,"rotation_deg":-12.5})";
    CHECK(http_request(port, "PUT", "/api/v1/floorplan/placement", "", good).status == 401);
    CHECK(http_request(port, "PUT", "/api/v1/floorplan/placement", reader, good).status == 403);
    const auto placed = http_request(port, "PUT", "/api/v1/floorplan/placement", admin, good);
    INFO(placed.body);
    REQUIRE(placed.status == 200);
    const json p = json::parse(http_get(port, "/api/v1/floorplan/placement").body);
    CHECK(p.at("origin").at("x") == -1.5);
    CHECK(p.at("origin").at("y") == 12.25);
    CHECK(p.at("metres_per_pixel") == 0.025);
    CHECK(p.at("rotation_deg") == -12.5);
    CHECK(p.at("updated_ts").is_number_integer());
    const std::pair<const char*, const char*> bad[] = {
        {R"({"origin":{"x":0,"y":0},"metres_per_pixel":0,"rotation_deg":0})", "metres_per_pixel: expected a number > 0"},
        {R"({"origin":{"x":0,"y":0},"metres_per_pixel":-0.1,"rotation_deg":0})", "metres_per_pixel: expected a finite number"},
        {R"({"origin":{"x":"a","y":0},"metres_per_pixel":0.1,"rotation_deg":0})", "origin.x: expected a number (m)"},
        {R"({"origin":{"x":0},"metres_per_pixel":0.1,"rotation_deg":0})", "origin.y: expected a number (m)"},
        {R"({"origin":{"x":1e9,"y":0},"metres_per_pixel":0.1,"rotation_deg":0})", "origin.x: expected a finite number from -10000 to 10000 m"},
        {R"({"origin":{"x":0,"y":0},"metres_per_pixel":0.1})", "rotation_deg: expected a number (degrees)"},
        {R"({"origin":{"x":0,"y":0},"metres_per_pixel":0.1,"rotation_deg":720})", "rotation_deg: expected a finite number from -360 to 360"},
        {R"({"origin":{"x":0,"y":0},"metres_per_pixel":0.1,"rotation_deg":0,"scale":2})", "scale: unknown field"},
        {R"({"origin":{"x":0,"y":0,"z":1},"metres_per_pixel":0.1,"rotation_deg":0})", "origin.z: unknown field"},
        {R"({"metres_per_pixel":0.1,"rotation_deg":0})", "origin: expected"},
        {R"([1,2])", "the body must be a JSON object"},
    };
    for (const auto& [body, message] : bad) {
      const auto r = http_request(port, "PUT", "/api/v1/floorplan/placement", admin, body);
      INFO(body << " -> " << r.body);
      CHECK(r.status == 400);
      CHECK(error_message(r).rfind(message, 0) == 0);
    }
    CHECK(json::parse(http_get(port, "/api/v1/floorplan/placement").body) == p);
    CHECK(http_request(port, "DELETE", "/api/v1/floorplan", admin, "").status == 405);
  }

  // A restart on the same database: the image and its placement are still there.
  Serve again(db);
  const auto got = http_get(again.port, "/api/v1/floorplan");
  CHECK(got.status == 200);
  CHECK(got.body == kSvg);
  CHECK(got.header("ETag") == svg_etag);
  const json p = json::parse(http_get(again.port, "/api/v1/floorplan/placement").body);
  CHECK(p.at("metres_per_pixel") == 0.025);
}

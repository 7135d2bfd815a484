// Static files from a real server on loopback: types, headers, and no way out of the web root.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "server/http/http_server.h"
#include "server/http/static_files.h"
#include "tests/server/http_test_support.h"

using namespace uwbfuse::server::http;
using namespace uwbfuse::server::http::test;

namespace {

constexpr const char* kSecret = "TOP-SECRET-outside-web-root-7f3a";

// base/secret.txt and base/etc/passwd sit beside base/root, the web root.
struct Site {
  TempDir base;
  fs::path root = base.path() / "root";
  HttpServer server;
  std::uint16_t port = 0;

  static HttpServerOptions options(const fs::path& root) {
    HttpServerOptions o;
    o.host = "127.0.0.1";
    o.port = 0;
    o.web_root = root.string();
    return o;
  }

  Site() : server((prepare(base), options(base.path() / "root")), nullptr) { port = server.start(); }

  static void prepare(const TempDir& b) {
    b.write("secret.txt", kSecret);
    b.write("etc/passwd", kSecret);
    b.write("root/index.html", "<!doctype html><title>uwbfuse</title>");
    b.write("root/js/app.mjs", "export const x = 1;\n");
    b.write("root/js/legacy.js", "var y = 2;\n");
    b.write("root/style.css", "body{margin:0}\n");
    b.write("root/plot.svg", "<svg xmlns='http://www.w3.org/2000/svg'/>");
    b.write("root/logo.png", std::string("\x89PNG\r\n\x1a\n", 8));
    b.write("root/anchors.json", "{\"a\":1}");
    b.write("root/favicon.ico", std::string("\0\0\1\0", 4));
    b.write("root/notes.txt", "plain");
    b.write("root/docs/index.html", "<p>docs</p>");
    std::error_code ec;
    fs::create_symlink(b.path() / "secret.txt", b.path() / "root" / "link-out.txt", ec);
  }
};

void check_security_headers(const Response& r) {
  CHECK(str(r["X-Content-Type-Options"]) == "nosniff");
  const std::string csp = str(r["Content-Security-Policy"]);
  CHECK(csp.find("connect-src 'self' ws: wss:") != std::string::npos);
  CHECK(csp.find("frame-ancestors 'none'") != std::string::npos);
  CHECK(csp.find("script-src 'self'") != std::string::npos);
  CHECK(csp.find("unsafe-eval") == std::string::npos);
  CHECK(str(r["Referrer-Policy"]) == "no-referrer");
}

void check_error_json(const Response& r, const std::string& code) {
  CHECK(str(r[bh::field::content_type]) == "application/json");
  const auto j = nlohmann::json::parse(r.body());
  CHECK(j.at("error").at("code") == code);
  CHECK(j.at("error").at("message").get<std::string>().size() > 0);
}

}  // namespace

TEST_CASE("static files are served with their content type and headers", "[http][static]") {
  Site site;
  struct Case {
    const char* target;
    const char* type;
    const char* file;
  };
  for (const Case& c : {Case{"/index.html", "text/html; charset=utf-8", "index.html"},
                        Case{"/js/app.mjs", "text/javascript; charset=utf-8", "js/app.mjs"},
                        Case{"/js/legacy.js", "text/javascript; charset=utf-8", "js/legacy.js"},
                        Case{"/style.css", "text/css; charset=utf-8", "style.css"},
                        Case{"/plot.svg", "image/svg+xml", "plot.svg"},
                        Case{"/logo.png", "image/png", "logo.png"},
                        Case{"/anchors.json", "application/json", "anchors.json"},
                        Case{"/favicon.ico", "image/x-icon", "favicon.ico"},
                        Case{"/notes.txt", "text/plain; charset=utf-8", "notes.txt"}}) {
    INFO(c.target);
    const Response r = get(site.port, c.target);
    CHECK(r.result_int() == 200);
    CHECK(str(r[bh::field::content_type]) == c.type);
    std::ifstream in(site.root / c.file, std::ios::binary);
    const std::string expected((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(r.body() == expected);
    check_security_headers(r);
  }
  const Response html = get(site.port, "/index.html");
  CHECK(str(html[bh::field::cache_control]) == "no-cache");
}

TEST_CASE("/ and directories serve their index.html", "[http][static]") {
  Site site;
  const Response root = get(site.port, "/");
  CHECK(root.result_int() == 200);
  CHECK(root.body() == "<!doctype html><title>uwbfuse</title>");
  CHECK(str(root[bh::field::content_type]) == "text/html; charset=utf-8");
  CHECK(get(site.port, "/docs/").body() == "<p>docs</p>");
  CHECK(get(site.port, "/docs").body() == "<p>docs</p>");
}

TEST_CASE("HEAD gives the length without the body", "[http][static]") {
  Site site;
  net::io_context ioc;
  tcp::socket s = connect_to(ioc, site.port);
  net::write(s, net::buffer(std::string("HEAD /style.css HTTP/1.1\r\nHost: x\r\n\r\n")));
  beast::flat_buffer buffer;
  bh::response_parser<bh::empty_body> parser;
  parser.skip(true);  // a HEAD answer has no body whatever Content-Length says
  bh::read(s, buffer, parser);
  CHECK(parser.get().result_int() == 200);
  CHECK(str(parser.get()[bh::field::content_length]) == std::to_string(std::string("body{margin:0}\n").size()));
}

TEST_CASE("an unchanged file revalidates to 304 by its ETag; an edited one does not", "[http][static]") {
  Site site;
  const auto first = get(site.port, "/js/app.mjs");
  REQUIRE(first.result_int() == 200);
  const std::string etag = str(first["ETag"]);
  CHECK(etag.rfind("W/\"", 0) == 0);
  CHECK(str(first["Cache-Control"]) == "no-cache");
  const auto again = request(site.port, "GET", "/js/app.mjs", "", {{"If-None-Match", etag}});
  CHECK(again.result_int() == 304);
  CHECK(again.body().empty());
  CHECK(str(again["ETag"]) == etag);
  // Strong or in a list: the same (weak comparison), "*" too; another file's tag is no match.
  CHECK(request(site.port, "GET", "/js/app.mjs", "", {{"If-None-Match", "\"x\", " + etag.substr(2)}}).result_int() == 304);
  CHECK(request(site.port, "GET", "/js/app.mjs", "", {{"If-None-Match", "*"}}).result_int() == 304);
  CHECK(request(site.port, "GET", "/style.css", "", {{"If-None-Match", etag}}).result_int() == 200);
  // The file edited in place (other size, later mtime): a new tag and the new body.
  site.base.write("root/js/app.mjs", "export const x = 22;\n");
  const auto edited = request(site.port, "GET", "/js/app.mjs", "", {{"If-None-Match", etag}});
  CHECK(edited.result_int() == 200);
  CHECK(edited.body() == "export const x = 22;\n");
  CHECK(str(edited["ETag"]) != etag);
}

TEST_CASE("missing files and other methods get JSON errors", "[http][static]") {
  Site site;
  const Response missing = get(site.port, "/nope.html");
  CHECK(missing.result_int() == 404);
  check_error_json(missing, "not_found");
  check_security_headers(missing);
  const Response post = request(site.port, "POST", "/index.html", "x");
  CHECK(post.result_int() == 405);
  check_error_json(post, "method_not_allowed");
}

TEST_CASE("no request reaches a file outside the web root", "[http][static]") {
  Site site;
  const std::vector<std::string> attacks{
      "/../secret.txt",
      "/%2e%2e/secret.txt",
      "/%2E%2E/secret.txt",
      "/.%2e/secret.txt",
      "/a/%2E%2E/%2e%2e/secret.txt",
      "/a/%2E%2E/%2e%2e/etc/passwd",
      "/..%2fsecret.txt",
      "/%2e%2e%2fsecret.txt",
      "/js/..%2f..%2fsecret.txt",
      "/..\\secret.txt",
      "/%5c..%5csecret.txt",
      "/..%5csecret.txt",
      "/secret.txt%00.html",
      "/%00",
      "//etc/passwd",
      "/%2fetc%2fpasswd",
      "/link-out.txt",
      "/../../../../../../etc/passwd",
  };
  for (const auto& target : attacks) {
    INFO(target);
    const Response r = raw_request(site.port, "GET " + target + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    CHECK((r.result_int() == 400 || r.result_int() == 404));
    CHECK(r.body().find(kSecret) == std::string::npos);
    check_error_json(r, r.result_int() == 400 ? (r.body().find("bad_path") != std::string::npos ? "bad_path" : "bad_request")
                                              : "not_found");
  }
  // The secret is really there, one level up: the checks above would catch a leak.
  std::ifstream in(site.base.path() / "secret.txt");
  std::string content;
  std::getline(in, content);
  CHECK(content == kSecret);
}

TEST_CASE("StaticFiles resolves inside the root only", "[http][static]") {
  TempDir base;
  Site::prepare(base);
  const StaticFiles files((base.path() / "root").string());
  CHECK(files.resolve("/").status == StaticFiles::Status::found);
  CHECK(files.resolve("/js/app.mjs").file == fs::canonical(base.path() / "root/js/app.mjs"));
  CHECK(files.resolve("/../secret.txt").status == StaticFiles::Status::bad_path);
  CHECK(files.resolve("/link-out.txt").status == StaticFiles::Status::not_found);
  CHECK(files.resolve("/js").status == StaticFiles::Status::not_found);  // directory without index
  const StaticFiles none("");
  CHECK(none.resolve("/").status == StaticFiles::Status::not_found);
}

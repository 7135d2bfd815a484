// The per-fix quality (fusion::FixQuality: ok, degraded, reinit) end to end through the server.
// Fixes of every quality and both sources, written by the real store into a real SQLite file,
// come back with their own quality from every read path: the store's pages and last fixes, REST
// JSON (/api/v1/fixes in pages, /api/v1/tags), the CSV export (FixCsvCursor serial and pipelined,
// at chunk sizes that cut through the qualities, and /api/v1/fixes.csv), and the WebSocket fix
// message through a real HttpServer in both stream modes (a frame per fix, and ?batch=1). And
// FixFanout hands the engine's quality to both of its sinks.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "api_test_util.h"
#include "server/http/http_server.h"
#include "server/pipeline/fix_fanout.h"
#include "server/api/fix_json.h"
#include "tests/server/http_test_support.h"

using namespace uwbfuse;
using namespace uwbfuse::server;
using fusion::FixQuality;
using fusion::FixSource;
using nlohmann::json;
namespace ht = uwbfuse::server::http::test;

namespace {

constexpr int kFixes = 60;  // 10 of every (source, quality) pair
constexpr double kDt = 0.25;  // s between fixes: t identifies a fix in every read path

// The i-th fix written: sources alternate, qualities cycle every two fixes, so each pair occurs
// and neighbouring rows (and chunk edges) differ in quality.
FixSource source_of(int i) { return i % 2 ? FixSource::Fused : FixSource::Uwb; }
FixQuality quality_of(int i) { return store::kFixQualities[(i / 2) % 3]; }
std::string tag_of(int i) { return i % 4 < 2 ? "T0" : "T1"; }
int index_of(double t) { return static_cast<int>(std::lround(t / kDt)); }

server::FixRecord record(std::int64_t run, int i) {
  auto f = test::make_fix(run, tag_of(i), source_of(i), i * kDt, 1'765'584'000'000 + 10 * i);
  f.quality = quality_of(i);
  return f;
}

struct QualityFixture {
  test::TempDir dir;
  store::StoreOptions options = test::options_for(dir);
  store::SqliteStore store{options};
  api::RestApi api{store, [] { return json{{"status", "ok"}, {"version", "0.1.0"}, {"uptime_s", 1.0}}; }};
  std::int64_t run = 0;
  std::vector<server::FixRecord> written;

  QualityFixture() {
    run = store.begin_run("quality", 1'765'584'000'000, "{}");
    for (int i = 0; i < kFixes; ++i) {
      written.push_back(record(run, i));
      store.submit(written.back());
    }
    store.flush();
  }
};

// What one read path gave: (t, quality name) per fix. Checks it is every fix once, each with the
// quality it was written with.
void check_every_fix(const std::vector<std::pair<double, std::string>>& got) {
  REQUIRE(got.size() == static_cast<std::size_t>(kFixes));
  std::map<std::string, int> per_quality;
  std::vector<bool> seen(kFixes, false);
  for (const auto& [t, quality] : got) {
    const int i = index_of(t);
    REQUIRE(i >= 0);
    REQUIRE(i < kFixes);
    CHECK_FALSE(seen[static_cast<std::size_t>(i)]);
    seen[static_cast<std::size_t>(i)] = true;
    INFO("fix " << i << " at t = " << t);
    CHECK(quality == fusion::to_string(quality_of(i)));
    ++per_quality[quality];
  }
  CHECK(per_quality == std::map<std::string, int>{{"ok", 20}, {"degraded", 20}, {"reinit", 20}});
}

// (t, quality) of every data row of a fixes CSV (header row first; the tags here need no quoting).
std::vector<std::pair<double, std::string>> csv_qualities(const std::string& csv) {
  std::vector<std::pair<double, std::string>> out;
  std::istringstream in(csv);
  std::string line;
  std::vector<std::string> header;
  std::size_t t_col = 0, q_col = 0;
  while (std::getline(in, line)) {
    REQUIRE(!line.empty());
    REQUIRE(line.back() == '\r');  // RFC 4180: CRLF
    line.pop_back();
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string cell; std::getline(cs, cell, ',');) cells.push_back(cell);
    if (line.back() == ',') cells.emplace_back();
    if (header.empty()) {
      header = cells;
      REQUIRE(header.back() == "quality");  // new columns go last
      t_col = static_cast<std::size_t>(std::find(header.begin(), header.end(), "t") - header.begin());
      q_col = header.size() - 1;
      continue;
    }
    REQUIRE(cells.size() == header.size());
    out.emplace_back(std::stod(cells[t_col]), cells[q_col]);
  }
  return out;
}

}  // namespace

TEST_CASE("FixFanout and make_fix_record hand the engine's quality on", "[quality]") {
  pipeline::ReferenceTracker tracker(std::vector<pipeline::ReferencePointRef>{});
  std::vector<FixQuality> stored, published;
  pipeline::FixSinks sinks;
  sinks.store = [&](server::FixRecord&& r) { stored.push_back(r.quality); };
  sinks.publish = [&](const server::FixRecord& r) { published.push_back(r.quality); };
  const pipeline::CurrentRun run(3);
  pipeline::FixFanout fanout(run, tracker, std::move(sinks));
  for (const auto q : store::kFixQualities) {
    fusion::Fix fix;
    fix.source = FixSource::Fused;
    fix.quality = q;
    CHECK(pipeline::make_fix_record(3, "T0", fix).quality == q);
    fanout("T0", fix);
  }
  const std::vector<FixQuality> all(std::begin(store::kFixQualities), std::end(store::kFixQualities));
  CHECK(stored == all);
  CHECK(published == all);
}

TEST_CASE("quality names parse and print as the column, the JSON and the CSV spell them", "[quality]") {
  for (const auto q : store::kFixQualities) {
    CHECK(store::parse_fix_quality(fusion::to_string(q)) == q);
    CHECK(store::stored_fix_quality(fusion::to_string(q)) == q);
  }
  CHECK_FALSE(store::parse_fix_quality("OK"));
  CHECK_FALSE(store::parse_fix_quality(""));
  CHECK(store::stored_fix_quality(nullptr) == FixQuality::Ok);  // NULL: the column's default
}

TEST_CASE("the store's pages and last fixes read each fix's quality back", "[quality]") {
  QualityFixture fx;
  std::vector<std::pair<double, std::string>> got;
  std::optional<store::FixKey> after;
  for (int pages = 0; pages < 100; ++pages) {
    const auto page = fx.store.fixes_page({}, after, 7);  // 7: pages cut through the cycle of 6
    for (const auto& r : page.fixes) got.emplace_back(r.fix.t, fusion::to_string(r.fix.quality));
    if (!page.next) break;
    after = page.next;
  }
  check_every_fix(got);

  const auto last = fx.store.last_fixes();
  REQUIRE(last.size() == 4);  // 2 tags x 2 sources
  for (const auto& r : last) {
    INFO(r.fix.tag << " " << fusion::to_string(r.fix.source));
    CHECK(r.fix.quality == quality_of(index_of(r.fix.t)));
  }
}

TEST_CASE("REST JSON: /api/v1/fixes pages and /api/v1/tags carry each fix's quality", "[quality]") {
  QualityFixture fx;
  std::vector<std::pair<double, std::string>> got;
  std::optional<std::string> cursor;
  for (int pages = 0; pages < 100; ++pages) {
    test::Query q = {{"limit", "7"}};
    if (cursor) q.emplace_back("cursor", *cursor);
    const auto r = fx.api.handle(test::request("GET", "/api/v1/fixes", q));
    REQUIRE(r.status == 200);
    const auto j = test::json_body(r);
    for (const auto& f : j["fixes"]) {
      REQUIRE(f["quality"].is_string());
      got.emplace_back(f["t"].get<double>(), f["quality"].get<std::string>());
    }
    if (j["next_cursor"].is_null()) break;
    cursor = j["next_cursor"].get<std::string>();
  }
  check_every_fix(got);

  const auto tags = test::json_body(fx.api.handle(test::request("GET", "/api/v1/tags")));
  REQUIRE(tags["tags"].size() == 2);
  int lasts = 0;
  for (const auto& tag : tags["tags"]) {
    for (const auto& [source, f] : tag["last"].items()) {
      INFO(tag["tag"] << " " << source);
      CHECK(f["quality"] == fusion::to_string(quality_of(index_of(f["t"].get<double>()))));
      ++lasts;
    }
  }
  CHECK(lasts == 4);
  // The newest fixes (56..59) are degraded and reinit: /tags does not just say "ok".
  CHECK(tags.dump().find("\"quality\":\"reinit\"") != std::string::npos);
}

TEST_CASE("CSV export: the serial and pipelined cursors and /api/v1/fixes.csv write each fix's quality", "[quality]") {
  QualityFixture fx;
  for (const auto mode : {store::CsvExportMode::Serial, store::CsvExportMode::Pipelined}) {
    for (const int chunk : {1, 7, 1000}) {
      CAPTURE(mode == store::CsvExportMode::Pipelined, chunk);
      store::FixCsvCursor cursor(fx.options.path, {}, chunk, std::nullopt, nullptr, mode);
      std::string csv = store::FixCsvCursor::header();
      while (cursor.next(csv)) {
      }
      check_every_fix(csv_qualities(csv));
    }
  }

  auto r = fx.api.handle(test::request("GET", "/api/v1/fixes.csv"));
  REQUIRE(r.status == 200);
  REQUIRE(r.next_chunk);
  std::string csv = r.body, piece;
  for (bool more = true; more;) {
    piece.clear();
    more = r.next_chunk(piece);
    csv += piece;
  }
  check_every_fix(csv_qualities(csv));
}

TEST_CASE("the WebSocket fix message carries the quality, a frame per fix and in ?batch=1 arrays", "[quality]") {
  QualityFixture fx;
  // The single-fix message itself.
  const auto one = json::parse(api::fix_message(fx.written[2]));  // fix 2: degraded
  CHECK(one["type"] == "fix");
  CHECK(one["quality"] == "degraded");

  http::HttpServerOptions o;
  o.port = 0;
  o.read_timeout = std::chrono::seconds(60);
  http::HttpServer server(o, nullptr);
  const auto port = server.start();
  ht::WsClient single(port, "/api/v1/stream", {});
  ht::WsClient batched(port, "/api/v1/stream?batch=1", {});
  // A subscribe round trip: once answered, the session is registered and gets every new fix.
  for (auto* c : {&single, &batched}) {
    c->write(R"({"type":"subscribe"})");
    const auto reply = c->read();
    REQUIRE(reply);
    REQUIRE(json::parse(*reply)["type"] == "subscribed");
  }
  // The fixes as the pipeline publishes them (serve.cpp's publish sink), read back from the store.
  for (const auto& r : fx.store.fixes_page({}, std::nullopt, 1000).fixes)
    server.publish(r.fix.tag, fusion::to_string(r.fix.source),
                   std::make_shared<const std::string>(api::fix_message(r.fix)));

  for (auto* c : {&single, &batched}) {
    const bool is_batched = c == &batched;
    CAPTURE(is_batched);
    std::vector<std::pair<double, std::string>> got;
    while (got.size() < static_cast<std::size_t>(kFixes)) {
      const auto frame = c->read();
      REQUIRE(frame);
      const auto j = json::parse(*frame);
      CHECK(j.is_array() == is_batched);
      for (const auto& m : j.is_array() ? j : json::array({j})) {
        REQUIRE(m["type"] == "fix");
        REQUIRE(m["quality"].is_string());
        got.emplace_back(m["t"].get<double>(), m["quality"].get<std::string>());
      }
    }
    check_every_fix(got);
  }
  server.stop();
}

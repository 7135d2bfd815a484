// The administrative tables of migration 002 and the store methods over them: single reference
// points, run stop, arrivals, tokens. (Upgrades from every earlier schema version:
// store_upgrade_test.cpp.)
#include <catch2/catch.hpp>

#include "server/store/token_query.h"
#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server::store;
using test::TempDir;

TEST_CASE("reference points one at a time", "[store.admin]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  store.put_reference_points({{"P1", {1, 1, 0}}, {"P2", {2, 2, 0}}});
  const auto p3 = store.add_reference_point({"P3", {3, 3, 0.5}});
  CHECK(p3.id == 3);
  CHECK(store.reference_point(3)->point.p.z() == 0.5);
  CHECK(store.update_reference_point(1, {"P1b", {1.5, 1, 0}}));
  CHECK_FALSE(store.update_reference_point(9, {"P9", {0, 0, 0}}));
  CHECK(store.delete_reference_point(2));
  CHECK_FALSE(store.delete_reference_point(2));
  const auto all = store.reference_points();
  REQUIRE(all.size() == 2);
  CHECK(all[0].id == 1);
  CHECK(all[0].point.name == "P1b");
  CHECK(all[1].id == 3);
  CHECK(store.add_reference_point({"P4", {0, 0, 0}}).id == 4);
  CHECK(store.reference_points().back().id == 4);  // last in path order
  CHECK_THROWS_AS(store.add_reference_point({"bad", {std::nan(""), 0, 0}}), std::invalid_argument);
  CHECK_FALSE(store.reference_point(2));
}

TEST_CASE("stop_run, arrivals, tokens", "[store.admin]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  const auto run = store.begin_run("r", 1000, "{}");
  CHECK(store.stop_run(run, 2000));
  CHECK_FALSE(store.stop_run(run, 3000));
  CHECK(store.run(run)->stopped_ts == 2000);
  CHECK_FALSE(store.stop_run(run + 1, 3000));

  const auto a1 = store.add_arrival(run, "T0", 1, 4.25, 5000);
  const auto a2 = store.add_arrival(run, "T1", 2, std::nullopt, 6000);
  CHECK(a2.id > a1.id);
  const auto list = store.arrivals(run);
  REQUIRE(list.size() == 2);
  CHECK(list[0].t == 4.25);
  CHECK_FALSE(list[1].t);
  CHECK(list[1].tag == "T1");
  CHECK(store.arrivals(run, 1).size() == 1);
  CHECK(store.arrivals(run, 1)[0].id == a2.id);  // the newest
  CHECK(store.arrivals(run + 1).empty());

  const std::string h1(64, 'a'), h2(64, 'b');
  const auto t1 = store.add_token("one", "admin", h1, 100);
  const auto t2 = store.add_token("two", "read", h2, 200);
  CHECK_THROWS_AS(store.add_token("x", "root", std::string(64, 'c'), 1), std::invalid_argument);
  CHECK_THROWS_AS(store.add_token("x", "read", "short", 1), std::invalid_argument);
  CHECK_THROWS(store.add_token("dup", "read", h1, 1));  // hash is UNIQUE
  store.touch_token(t2, 999);
  CHECK(store.revoke_token(t1));
  const auto all = store.tokens();
  REQUIRE(all.size() == 2);
  CHECK(all[0].revoked);
  CHECK(all[1].last_used_ts == 999);
  const auto active = store.tokens(true);
  REQUIRE(active.size() == 1);
  CHECK(active[0].id == t2);

  // The lookup an authenticated request makes: one row by hash, revoked ones included.
  const auto by2 = store.token_by_hash(h2);
  REQUIRE(by2);
  CHECK(by2->id == t2);
  CHECK(by2->role == "read");
  CHECK(by2->last_used_ts == 999);
  CHECK_FALSE(by2->revoked);
  REQUIRE(store.token_by_hash(h1));
  CHECK(store.token_by_hash(h1)->revoked);
  CHECK_FALSE(store.token_by_hash(std::string(64, 'c')));
  CHECK_FALSE(store.token_by_hash(std::string(64, 'A')));  // hex is lowercase: equality is exact
  CHECK_FALSE(store.token_by_hash(""));
}

TEST_CASE("the token lookup by hash is a search of the hash's index, not a scan", "[store.admin]") {
  TempDir dir;
  {
    SqliteStore store(test::options_for(dir));
    for (int i = 0; i < 200; ++i) {
      std::string h(64, '0');
      const std::string n = std::to_string(i);
      h.replace(64 - n.size(), n.size(), n);
      store.add_token("t" + n, "read", h, i);
    }
  }
  test::RawDb raw(dir.file("test.db"));
  raw.exec("ANALYZE");
  sqlite3_stmt* s = nullptr;
  REQUIRE(sqlite3_prepare_v2(raw.raw(), ("EXPLAIN QUERY PLAN " + std::string(kTokenByHashSql)).c_str(), -1, &s,
                             nullptr) == SQLITE_OK);
  std::string plan;
  while (sqlite3_step(s) == SQLITE_ROW) plan += std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, 3))) + "; ";
  sqlite3_finalize(s);
  INFO(plan);
  CHECK(plan.find("SEARCH api_tokens USING INDEX") != std::string::npos);
  CHECK(plan.find("(hash=?)") != std::string::npos);
  CHECK(plan.find("SCAN") == std::string::npos);
}

TEST_CASE("anchor versions: every replaced layout is kept, bounded, and survives a reopen", "[store.admin]") {
  TempDir dir;
  const std::vector<drivers::AnchorPosition> a = {{"A0", {0, 0, 2}}, {"A1", {5, 0, 2}}};
  const std::vector<drivers::AnchorPosition> b = {{"A0", {0.1, 0, 2}}, {"A1", {5, 0.2, 2}}};
  {
    SqliteStore store(test::options_for(dir));
    CHECK_FALSE(store.put_anchors(a, "serve start", 1000));  // nothing stored before: nothing kept
    CHECK_FALSE(store.put_anchors(a, "PUT /api/v1/anchors", 2000));  // the same layout: nothing kept
    const auto kept = store.put_anchors(b, "survey apply", 3000);
    REQUIRE(kept);
    const auto v = store.anchor_version(*kept);
    REQUIRE(v);
    CHECK(v->ts == 3000);
    CHECK(v->reason == "survey apply");
    REQUIRE(v->anchors.size() == 2);
    CHECK(v->anchors[1].id == "A1");
    CHECK(v->anchors[1].p == a[1].p);
    CHECK(store.anchors()[1].p == b[1].p);
    CHECK_FALSE(store.anchor_version(*kept + 1));
  }
  SqliteStore store(test::options_for(dir));
  REQUIRE(store.anchor_versions().size() == 1);
  CHECK(store.anchor_versions()[0].reason == "survey apply");
  // Past the bound, the oldest go; the newest come first.
  for (int k = 0; k < kMaxAnchorVersions + 5; ++k)
    store.put_anchors({{"A0", {static_cast<double>(k), 0, 2}}}, "PUT /api/v1/anchors", 4000 + k);
  const auto all = store.anchor_versions();
  REQUIRE(all.size() == static_cast<std::size_t>(kMaxAnchorVersions));
  CHECK(all.front().id > all.back().id);
  CHECK(all.front().ts == 4000 + kMaxAnchorVersions + 4);
  CHECK_FALSE(store.anchor_version(1));  // the first version was pruned
}

TEST_CASE("antenna delays: one row per device, replaced per device, kept across a reopen", "[store.admin]") {
  TempDir dir;
  {
    SqliteStore store(test::options_for(dir));
    CHECK(store.antenna_delays().empty());
    store.put_antenna_delays({{"anchor", "A0", 0.031, 0.004, "calibrate-delays", 1000},
                              {"tag", "T0", 0.25, 0.003, "tag-delay job", 2000}});
    store.put_antenna_delays({{"tag", "T0", 0.21, 0.002, "PUT /api/v1/antenna-delays", 3000}});
    CHECK_THROWS_AS(store.put_antenna_delays({{"gateway", "G0", 0.1, 0, "x", 1}}), std::invalid_argument);
    CHECK_THROWS_AS(store.put_antenna_delays({{"tag", "T1", std::nan(""), 0, "x", 1}}), std::invalid_argument);
  }
  SqliteStore store(test::options_for(dir));
  const auto all = store.antenna_delays();
  REQUIRE(all.size() == 2);
  CHECK(all[0].kind == "anchor");
  CHECK(all[0].delta_m == 0.031);
  CHECK(all[0].updated_ts == 1000);
  CHECK(all[1].id == "T0");
  CHECK(all[1].delta_m == 0.21);  // the second write replaced the first
  CHECK(all[1].source == "PUT /api/v1/antenna-delays");
}

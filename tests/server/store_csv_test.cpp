// RFC 4180 output checked by an independent reader; formula defusing only for text; exact numbers.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <limits>

#include "server/store/fix_quality.h"
#include "server/store/fixes_csv.h"
#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server::store;

namespace {

// A small RFC 4180 reader written from the RFC, not from the writer: records end in CRLF, fields
// may be quoted, "" inside quotes is one quote, quoted fields may contain , CR LF.
std::vector<std::vector<std::string>> read_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  std::size_t i = 0;
  bool quoted = false, field_started = false;
  while (i < text.size()) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') { field += '"'; i += 2; continue; }
      if (c == '"') { quoted = false; ++i; continue; }
      field += c; ++i; continue;
    }
    if (c == '"' && !field_started) { quoted = true; field_started = true; ++i; continue; }
    if (c == ',') { row.push_back(field); field.clear(); field_started = false; ++i; continue; }
    if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') {
      row.push_back(field); field.clear(); field_started = false;
      rows.push_back(row); row.clear();
      i += 2; continue;
    }
    if (c == '"' || c == '\r' || c == '\n') throw std::runtime_error("invalid CSV at byte " + std::to_string(i));
    field += c; field_started = true; ++i;
  }
  if (quoted || !row.empty() || !field.empty()) throw std::runtime_error("CSV does not end with CRLF");
  return rows;
}

server::FixRecord fix_with_tag(const std::string& tag) {
  auto f = test::make_fix(3, tag, fusion::FixSource::Fused, 1.25, 1'765'584'012'300);
  f.ref_point = 4;
  f.err = 0.042;
  return f;
}

}  // namespace

TEST_CASE("headers of both column sets", "[store.csv]") {
  std::string h;
  append_csv_header(h, kExportColumns);
  CHECK(h == "id,run,t,ts,tag,source,x,y,z,sxx,syy,szz,sxy,vx,vy,vz,ref_point,err,quality\r\n");
  h.clear();
  append_csv_header(h, kReplayColumns);
  CHECK(h == "t,tag,source,x,y,z,sxx,syy,szz,sxy,vx,vy,vz,quality\r\n");
}

TEST_CASE("awkward tag names round-trip through an RFC 4180 reader", "[store.csv]") {
  const std::vector<std::string> tags = {"T0", "a,b", "say \"hi\"", "line\nbreak", "cr\rhere", "\"", ",", "", "x\r\n,\"y\""};
  std::string csv;
  append_csv_header(csv, kExportColumns);
  for (std::size_t i = 0; i < tags.size(); ++i) append_csv_row(csv, kExportColumns, fix_with_tag(tags[i]), static_cast<std::int64_t>(i + 1));
  const auto rows = read_csv(csv);
  REQUIRE(rows.size() == tags.size() + 1);
  for (std::size_t i = 0; i < tags.size(); ++i) {
    REQUIRE(rows[i + 1].size() == 19);
    CHECK(rows[i + 1][4] == tags[i]);
    CHECK(rows[i + 1][0] == std::to_string(i + 1));
    CHECK(rows[i + 1][5] == "fused");
  }
}

TEST_CASE("text cells that a spreadsheet would run as formulas are defused; numbers are not", "[store.csv]") {
  for (const std::string tag : {"=1+2", "+SUM(A1)", "-2", "@cmd", "=x,y"}) {
    std::string csv;
    auto f = fix_with_tag(tag);
    f.p = {-1.5, -0.25, -3e-7};
    f.sxy = -1e-5;
    append_csv_row(csv, kExportColumns, f, 1);
    const auto rows = read_csv(csv);
    REQUIRE(rows.size() == 1);
    CHECK(rows[0][4] == "'" + tag);
    CHECK(rows[0][6] == "-1.5");
    CHECK(rows[0][7] == "-0.25");
    CHECK(std::strtod(rows[0][8].c_str(), nullptr) == -3e-7);
    CHECK(rows[0][12].front() == '-');
  }
}

TEST_CASE("numbers are written with round-trip precision; unknowns are empty", "[store.csv]") {
  auto f = fix_with_tag("T0");
  f.p = {0.1 + 0.2, 1.0 / 3.0, -123.45678901234567};
  f.sxx = 1e-300;
  f.syy = std::numeric_limits<double>::denorm_min();
  f.t = 12345.678901234;
  f.v = {std::numeric_limits<double>::quiet_NaN(), 0.0, -0.0};
  f.ref_point = -1;
  f.err = std::numeric_limits<double>::quiet_NaN();
  std::string csv;
  append_csv_row(csv, kExportColumns, f, 99);
  const auto rows = read_csv(csv);
  REQUIRE(rows.size() == 1);
  const auto& r = rows[0];
  auto num = [](const std::string& s) { return std::strtod(s.c_str(), nullptr); };
  CHECK(num(r[2]) == f.t);
  CHECK(r[3] == "1765584012300");
  CHECK(num(r[6]) == f.p.x());
  CHECK(num(r[7]) == f.p.y());
  CHECK(num(r[8]) == f.p.z());
  CHECK(num(r[9]) == f.sxx);
  CHECK(num(r[10]) == f.syy);
  CHECK(r[13].empty());   // vx NaN
  CHECK(r[16].empty());   // ref_point unknown
  CHECK(r[17].empty());   // err unknown
  CHECK(r[18] == "ok");   // quality, the default

  std::string replay;
  append_csv_row(replay, kReplayColumns, f);
  const auto rr = read_csv(replay);
  REQUIRE(rr[0].size() == 14);
  CHECK(num(rr[0][0]) == f.t);
  CHECK(rr[0][1] == "T0");
  CHECK(num(rr[0][3]) == f.p.x());
  CHECK(rr[0][13] == "ok");
}

TEST_CASE("the quality cell is the quality's name, last in both column sets", "[store.csv]") {
  for (const auto q : kFixQualities) {
    auto f = fix_with_tag("T0");
    f.quality = q;
    std::string csv;
    append_csv_row(csv, kExportColumns, f, 1);
    append_csv_row(csv, kReplayColumns, f);
    const auto rows = read_csv(csv);
    REQUIRE(rows.size() == 2);
    CHECK(rows[0].back() == fusion::to_string(q));
    CHECK(rows[1].back() == fusion::to_string(q));
  }
}

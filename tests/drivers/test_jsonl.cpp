// The JSON Lines recording format: writer/reader round trip, range grouping, malformed lines.
#include <catch2/catch.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "drivers/ids.h"
#include "drivers/recording/jsonl_reader.h"
#include "drivers/recording/jsonl_writer.h"
#include "measurement_text.h"

using namespace uwbfuse::drivers;
using uwbfuse::drivers::test::feed_in_chunks;
using uwbfuse::drivers::test::texts;

namespace {

struct Collected {
  std::vector<Measurement> out;
  std::vector<JsonlError> errors;
};

Collected read_all(const std::string& text, std::size_t chunk = 1 << 20,
                   std::size_t max_line = JsonlReader::kDefaultMaxLine) {
  Collected c;
  JsonlReader r([&](const JsonlError& e) { c.errors.push_back(e); }, max_line);
  c.out = feed_in_chunks(r, text, chunk);
  r.finish([&](const Measurement& m) { c.out.push_back(m); });
  return c;
}

std::vector<Measurement> random_measurements(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  std::uniform_real_distribution<double> tiny(-1e-7, 1e-7);
  std::vector<Measurement> ms;
  ms.push_back(AnchorPosition{"A0", {0.0, 0.0, 0.3}});
  ms.push_back(AnchorPosition{"A1", {1.2, 0.0, 0.3}});
  double t = 12.345;
  for (int i = 0; i < 300; ++i) {
    t += 0.001 + std::abs(tiny(rng));
    switch (i % 4) {
      case 0: {
        RangeReport r;
        r.t = t;
        r.tag = i % 8 == 0 ? "T0" : "tag \"q\"\\";   // escaping must round-trip too
        r.raw = (i % 12 == 0);
        r.n = 1 + i % 8;
        for (int k = 0; k < r.n; ++k) {
          r.ranges[k].anchor = indexed_id('A', k);
          r.ranges[k].d = std::abs(u(rng)) / 100.0;
          // Both powers, either one alone, or neither: each must come back as it was written.
          if (k % 2) r.ranges[k].rssi = -80.0 + u(rng) / 100.0;
          if (k % 3 != 2) r.ranges[k].fp_rssi = -82.0 + u(rng) / 100.0;
        }
        ms.push_back(r);
        break;
      }
      case 1: {
        ImuReport s;
        s.t = t;
        s.tag = "T0";
        s.acc = {tiny(rng), u(rng), 9.80665};
        s.gyro = {u(rng) * 1e-3, tiny(rng), 1e300};
        ms.push_back(s);
        break;
      }
      case 2: ms.push_back(TruthPosition{t, "T0", {u(rng), u(rng), 0.3}}); break;
      default: ms.push_back(InterAnchorRange{t, "A0", "A2", 1.2}); break;
    }
  }
  return ms;
}

}  // namespace

TEST_CASE("jsonl: writer then reader gives back every value bit for bit", "[jsonl]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    const auto in = random_measurements(seed);
    std::ostringstream os;
    JsonlWriter w(os);
    for (const auto& m : in) REQUIRE(w.write(m));
    const std::string text = os.str();
    const auto back = read_all(text);
    CHECK(back.errors.empty());
    REQUIRE(texts(back.out) == texts(in));
    // Chunked feeding must not change anything.
    for (std::size_t chunk : {1u, 2u, 7u, 64u, 1000u}) CHECK(texts(read_all(text, chunk).out) == texts(in));
  }
}

TEST_CASE("jsonl: one range line per anchor, grouped back by t and tag", "[jsonl]") {
  const std::string text =
      R"({"type":"range","t":1.5,"tag":"T0","anchor":"A0","d":1.0})" "\n"
      R"({"type":"range","t":1.5,"tag":"T0","anchor":"A1","d":2.0,"rssi":-79.5,"fp_rssi":-81})" "\n"
      R"({"type":"range","t":1.5,"tag":"T1","anchor":"A0","d":3.0})" "\n"   // other tag: new group
      R"({"type":"range","t":1.5,"tag":"T1","anchor":"A0","d":3.1})" "\n"   // repeated anchor: new group
      R"({"type":"range","t":1.6,"tag":"T1","anchor":"A1","d":4.0})" "\n"   // other time: new group
      R"({"type":"imu","t":1.6,"tag":"T0","ax":0,"ay":0,"az":9.81,"gx":0,"gy":0,"gz":0.01})" "\n"
      R"({"type":"range","t":1.6,"tag":"T1","anchor":"A2","d":5.0})";       // no final newline
  const auto c = read_all(text, 3);
  REQUIRE(c.out.size() == 6);
  const auto& g0 = std::get<RangeReport>(c.out[0]);
  CHECK(g0.tag == "T0");
  REQUIRE(g0.n == 2);
  CHECK(g0.ranges[1].anchor == "A1");
  CHECK(g0.ranges[1].d == 2.0);
  CHECK(g0.ranges[1].rssi == -79.5);
  CHECK(g0.ranges[1].fp_rssi == -81.0);
  CHECK(std::isnan(g0.ranges[0].rssi));
  CHECK(std::isnan(g0.ranges[0].fp_rssi));
  CHECK(std::get<RangeReport>(c.out[1]).n == 1);
  CHECK(std::get<RangeReport>(c.out[2]).ranges[0].d == 3.1);
  CHECK(std::get<RangeReport>(c.out[3]).t == 1.6);
  CHECK(std::get<ImuReport>(c.out[4]).acc.z() == 9.81);
  CHECK(std::get<RangeReport>(c.out[5]).ranges[0].anchor == "A2");
}

TEST_CASE("jsonl: a pause after whole lines closes the range group; a pause mid-line does not", "[jsonl]") {
  const std::string epoch =
      R"({"type":"imu","t":2.0,"tag":"T0","ax":0,"ay":0,"az":9.81,"gx":0,"gy":0,"gz":0})" "\n"
      R"({"type":"range","t":2.005,"tag":"T0","anchor":"A0","d":1.0})" "\n"
      R"({"type":"range","t":2.005,"tag":"T0","anchor":"A1","d":2.0})" "\n";
  JsonlReader reader;
  std::vector<Measurement> out;
  const MeasurementSink sink = [&](const Measurement& m) { out.push_back(m); };
  reader.feed(reinterpret_cast<const std::uint8_t*>(epoch.data()), epoch.size(), sink);
  CHECK(out.size() == 1);  // the IMU line; the group may still grow
  reader.input_paused(sink);
  REQUIRE(out.size() == 2);  // the gateway paused after its burst: the epoch is whole
  CHECK(std::get<RangeReport>(out[1]).n == 2);
  reader.input_paused(sink);
  CHECK(out.size() == 2);  // nothing pending: a second pause emits nothing
  // A pause inside a line: the line's rest is still to come, and the group stays open for it.
  const std::string half = R"({"type":"range","t":2.105,"tag":"T0","anchor":"A0","d":1.1})" "\n"
                           R"({"type":"range","t":2.105,"tag":"T0","anc)";
  reader.feed(reinterpret_cast<const std::uint8_t*>(half.data()), half.size(), sink);
  reader.input_paused(sink);
  CHECK(out.size() == 2);
  const std::string rest = R"(hor":"A1","d":2.1})" "\n";
  reader.feed(reinterpret_cast<const std::uint8_t*>(rest.data()), rest.size(), sink);
  CHECK(out.size() == 2);
  reader.input_paused(sink);
  REQUIRE(out.size() == 3);
  CHECK(std::get<RangeReport>(out[2]).n == 2);
  CHECK(std::get<RangeReport>(out[2]).t == 2.105);
  CHECK(reader.counters().messages == 3);
}

TEST_CASE("jsonl: malformed lines are counted with their line numbers and skipped", "[jsonl]") {
  const std::string text =
      R"({"type":"anchor","id":"A0","x":0,"y":0,"z":0.3})" "\n"                 // 1 ok
      "this is not json\n"                                                         // 2
      "\n"                                                                         // 3 blank: skipped
      R"({"type":"range","t":1})" "\n"                                             // 4 missing fields
      R"({"type":"imu","t":"x","tag":"T0","ax":0,"ay":0,"az":0,"gx":0,"gy":0,"gz":0})" "\n"   // 5 type
      + std::string(300, ' ') + "{}\n" +                                           // 6 too long (limit 256)
      "[1,2,3]\n"                                                                  // 7 not an object
      R"({"type":"future_thing","t":1})" "\n"                                      // 8 unknown type: ignored
      R"({"type":"truth","t":2,"tag":"T0","x":1,"y":2,"z":3,"extra":{"nested":[1,{"d":"s"}]}})" "\r\n"  // 9 ok
      R"({"type":"truth","t":2,"tag":"T0","x":1,"y":2,"z":3} trailing)" "\n"       // 10 trailing junk
      R"({"type":"truth","t":2,"tag":"T0","x":null,"y":2,"z":3})" "\n"             // 11 null
      R"({"type":"anchor","id":"","x":0,"y":0,"z":0})" "\n"                        // 12 empty id
      R"({"t":2})" "\n"                                                            // 13 no type
      R"({"type":"range","t":1e999,"tag":"T0","anchor":"A0","d":1})" "\n"          // 14 overflow
      R"({"type":"anchor","id":"A1","x":1.2,"y":0,"z":0.3})";                     // 15 ok, no newline
  const auto c = read_all(text, 5, 256);
  std::vector<std::uint64_t> lines;
  for (const auto& e : c.errors) lines.push_back(e.line);
  CHECK(lines == std::vector<std::uint64_t>{2, 4, 5, 6, 7, 10, 11, 12, 13, 14});
  for (const auto& e : c.errors) {
    INFO("line " << e.line << ": " << e.message);
    CHECK_FALSE(e.message.empty());
  }
  CHECK(c.errors[1].message.find("missing field \"tag\"") != std::string::npos);
  CHECK(c.errors[2].message.find("\"t\" must be a number") != std::string::npos);
  REQUIRE(c.out.size() == 3);
  CHECK(std::get<AnchorPosition>(c.out[0]).id == "A0");
  CHECK(std::get<TruthPosition>(c.out[1]).p.y() == 2.0);
  CHECK(std::get<AnchorPosition>(c.out[2]).p.x() == 1.2);

  JsonlReader r({}, 256);
  const auto again = feed_in_chunks(r, text, 4096);
  r.finish([](const Measurement&) {});
  CHECK(r.malformed() == 10);
  CHECK(r.counters().ignored == 1);
  CHECK(r.lines() == 15);
  CHECK(r.last_error().line == 14);
}

TEST_CASE("jsonl: fp_rssi is read like rssi, and refused like it when it is not a number", "[jsonl]") {
  const std::string range = R"({"type":"range","t":1,"tag":"T0","anchor":"A0","d":2)";
  const std::string text =
      range + R"(,"fp_rssi":-81.25})" "\n"                        // 1 alone, no rssi
      + range + R"(,"fp_rssi":"-81"})" "\n"                       // 2 a string
      + range + R"(,"fp_rssi":null})" "\n"                        // 3 null
      + range + R"(,"fp_rssi":true})" "\n"                        // 4 a bool
      + range + R"(,"fp_rssi":[-81]})" "\n"                       // 5 an array
      + range + R"(,"fp_rssi":1e999})" "\n"                       // 6 out of range
      + range + R"(,"fp_rssi":-81.})" "\n"                        // 7 not JSON's number grammar
      + range + R"(,"fp_rssi":-80,"rssi":-78.5})" "\n"            // 8 ok, either order
      + range + R"(,"fp\u005frssi":-77})" "\n"                    // 9 ok, an escaped key is the same key
      + range + R"(,"fp_rssi2":"x","fp_rss":"y","fp_rssj":{}})" "\n";   // 10 near names: unknown, ignored
  const auto c = read_all(text, 3);
  std::vector<std::uint64_t> lines;
  for (const auto& e : c.errors) lines.push_back(e.line);
  CHECK(lines == std::vector<std::uint64_t>{2, 3, 4, 5, 6, 7});
  REQUIRE(c.errors.size() == 6);
  CHECK(c.errors[0].message == R"(field "fp_rssi" must be a number)");
  CHECK(c.errors[1].message == R"(field "fp_rssi" is null)");
  CHECK(c.errors[2].message == R"(field "fp_rssi" must be a number)");
  CHECK(c.errors[3].message == R"(field "fp_rssi" must be a number)");
  CHECK(c.errors[4].message == R"(field "fp_rssi" is out of range)");
  CHECK(c.errors[5].message.find("invalid number") != std::string::npos);
  // Lines 1, 8, 9 and 10 repeat anchor A0 at the same t: four one-range groups.
  REQUIRE(c.out.size() == 4);
  const auto& r1 = std::get<RangeReport>(c.out[0]).ranges[0];
  CHECK(r1.fp_rssi == -81.25);
  CHECK(std::isnan(r1.rssi));
  const auto& r8 = std::get<RangeReport>(c.out[1]).ranges[0];
  CHECK(r8.fp_rssi == -80.0);
  CHECK(r8.rssi == -78.5);
  CHECK(std::get<RangeReport>(c.out[2]).ranges[0].fp_rssi == -77.0);
  CHECK(std::isnan(std::get<RangeReport>(c.out[3]).ranges[0].fp_rssi));
}

TEST_CASE("jsonl: the writer puts fp_rssi beside rssi and leaves out whichever is NaN", "[jsonl]") {
  RangeReport r;
  r.t = 2.5;
  r.tag = "T0";
  r.n = 3;
  r.ranges[0] = {"A0", 1.0, -79.5, -81.25};
  r.ranges[1] = {"A1", 2.0, kNaN, -90.0};
  r.ranges[2] = {"A2", 3.0, -80.0, kNaN};
  std::string out;
  REQUIRE(format_jsonl(r, out));
  CHECK(out ==
        R"({"type":"range","t":2.5,"tag":"T0","anchor":"A0","d":1,"rssi":-79.5,"fp_rssi":-81.25})" "\n"
        R"({"type":"range","t":2.5,"tag":"T0","anchor":"A1","d":2,"fp_rssi":-90})" "\n"
        R"({"type":"range","t":2.5,"tag":"T0","anchor":"A2","d":3,"rssi":-80})" "\n");
  // Bit for bit back, including the values the shortest form is tight on.
  r.ranges[0].fp_rssi = std::nextafter(-81.25, 0.0);
  r.ranges[2].rssi = -79.71000000000001;
  out.clear();
  REQUIRE(format_jsonl(r, out));
  const auto back = read_all(out);
  CHECK(back.errors.empty());
  REQUIRE(back.out.size() == 1);
  CHECK(texts(back.out) == texts({Measurement{r}}));
}

TEST_CASE("jsonl: every number reads as std::from_chars reads it, bit for bit", "[jsonl]") {
  // The reader takes a fast path for numbers of few digits and small exponents; whatever the
  // path, the value must be the correctly rounded one. Numbers of every shape: shortest
  // round-trip, 15 and 17 significant digits, fixed point, exponents near the fast path's edge
  // (|e| 22, 23), integers around 2^53, many leading zeros, and 19 or more digits.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(1.0, 10.0);
  std::uniform_int_distribution<int> exponent(-30, 30);
  std::vector<std::string> numbers = {"0", "-0", "9007199254740992", "9007199254740993", "9007199254740991",
                                      "18446744073709551615", "18446744073709551616", "1e22", "1e23", "1e-22",
                                      "1e-23", "123456789012345678901234567890", "0.0000000000000000000000001",
                                      "4.9406564584124654e-324", "1.7976931348623157e308", "0.1", "1E+2", "5e-0",
                                      "12345678.87654321", "1234567890123456789", "0.12345678901234567890"};
  char buf[64];
  for (int i = 0; i < 20000; ++i) {
    double v = mantissa(rng) * std::pow(10.0, exponent(rng));
    if (i % 2) v = -v;
    const auto shortest = std::to_chars(buf, buf + sizeof buf, v);
    numbers.emplace_back(buf, shortest.ptr);
    std::snprintf(buf, sizeof buf, i % 3 ? "%.17g" : "%.15g", v);
    numbers.emplace_back(buf);
    std::snprintf(buf, sizeof buf, "%.*f", i % 12, std::fmod(v, 1e6));
    numbers.emplace_back(buf);
  }
  std::string text;
  for (const auto& n : numbers) text += R"({"type":"anchor","id":"A0","x":)" + n + R"(,"y":0,"z":0})" "\n";
  const auto c = read_all(text);
  CHECK(c.errors.empty());
  REQUIRE(c.out.size() == numbers.size());
  for (std::size_t i = 0; i < numbers.size(); ++i) {
    double want = 0;
    std::from_chars(numbers[i].data(), numbers[i].data() + numbers[i].size(), want);
    const double got = std::get<AnchorPosition>(c.out[i]).p.x();
    INFO(numbers[i]);
    CHECK(std::memcmp(&got, &want, sizeof got) == 0);
  }
}

TEST_CASE("jsonl: numbers fast_float reads but JSON does not are refused where the grammar fails", "[jsonl]") {
  // Known fields' numbers are read by fast_float first and only checked against JSON's grammar
  // afterwards; these are the spellings fast_float accepts (or partly accepts) and JSON does
  // not. Each must be refused with the strict grammar's message, at the byte where it fails.
  struct Case {
    const char* number;
    std::size_t fails_at;   // offset in `number` of the byte the error points at
    const char* what;
  };
  const Case cases[] = {{"01", 1, "expected ',' or '}'"}, {"-01.5", 2, "expected ',' or '}'"},
                        {"1.", 2, "invalid number"},      {"1.e5", 2, "invalid number"},
                        {"-inf", 1, "invalid number"},    {"-nan", 1, "invalid number"},
                        {"-", 1, "invalid number"},       {"1e", 2, "invalid number"},
                        {"2E+", 3, "invalid number"},     {"1.5e-", 5, "invalid number"},
                        {"1.5.3", 3, "expected ',' or '}'"}, {"1e5e", 3, "expected ',' or '}'"}};
  const std::string prefix = R"({"type":"anchor","id":"A0","x":)";
  std::string text;
  for (const auto& k : cases) text += prefix + k.number + R"(,"y":0,"z":0})" "\n";
  const auto c = read_all(text);
  CHECK(c.out.empty());
  REQUIRE(c.errors.size() == std::size(cases));
  for (std::size_t i = 0; i < std::size(cases); ++i) {
    const std::string want = "invalid JSON at column " + std::to_string(prefix.size() + cases[i].fails_at + 1) +
                             ": " + cases[i].what;
    INFO(cases[i].number);
    CHECK(c.errors[i].message == want);
  }
}

TEST_CASE("jsonl: non-finite values are not written", "[jsonl]") {
  std::ostringstream os;
  JsonlWriter w(os);
  ImuReport bad;
  bad.acc.x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(w.write(bad));
  CHECK(w.skipped() == 1);
  CHECK(os.str().empty());
  RangeReport r;   // rssi NaN is "not reported": the field is left out, the line is written
  r.tag = "T0";
  r.n = 1;
  r.ranges[0] = {"A0", 1.0, kNaN};
  CHECK(w.write(r));
  CHECK(os.str() == "{\"type\":\"range\",\"t\":0,\"tag\":\"T0\",\"anchor\":\"A0\",\"d\":1}\n");
}

TEST_CASE("jsonl: a file is streamed through read_jsonl_file", "[jsonl]") {
  const std::string path = "test_drivers_jsonl_tmp.jsonl";
  {
    std::ofstream f(path);
    JsonlWriter w(f);
    for (const auto& m : random_measurements(9)) w.write(m);
  }
  std::vector<Measurement> got;
  JsonlReader r;
  std::string err;
  REQUIRE(read_jsonl_file(path, [&](const Measurement& m) { got.push_back(m); }, r, &err));
  CHECK(texts(got) == texts(random_measurements(9)));
  std::remove(path.c_str());
  JsonlReader r2;
  CHECK_FALSE(read_jsonl_file("/nonexistent/x.jsonl", [](const Measurement&) {}, r2, &err));
  CHECK(err.find("cannot open") != std::string::npos);
}

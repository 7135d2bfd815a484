#pragma once
// Shared body of the libFuzzer targets: the input is fed to a fresh parser twice, once whole and
// once in chunks whose sizes come from the input itself, and the two outputs must be identical
// (a parser is a state machine over bytes: chunking must never matter). Then the counters must
// add up and every emitted value must be sane. Any violation aborts, which libFuzzer reports as
// a crash; sanitizers catch memory errors and undefined behaviour.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "drivers/parsers/parser_registry.h"
#include "drivers/recording/jsonl_reader.h"
#include "fusion/twr/time_of_flight.h"
#include "tests/drivers/measurement_text.h"

namespace uwbfuse::fuzz {

inline double twr_distance(const drivers::RawTwrTimestamps& ts) {
  namespace ft = fusion::twr;
  const auto i = [](std::uint64_t v) { return static_cast<std::int64_t>(v); };
  if (ts.has_final)
    return ft::ds_twr_tof_seconds(ft::ds_twr_intervals(
               {i(ts.poll_tx), i(ts.poll_rx), i(ts.resp_tx), i(ts.resp_rx), i(ts.final_tx), i(ts.final_rx)},
               ft::TimestampWidth::Bits40)) *
           ft::kSpeedOfLightAir;
  return ft::ss_twr_distance_m(
      ft::ss_twr_intervals({i(ts.poll_tx), i(ts.poll_rx), i(ts.resp_tx), i(ts.resp_rx)}, ft::TimestampWidth::Bits40));
}

[[noreturn]] inline void fail(const char* what) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}

inline void check_sane(const drivers::Measurement& m) {
  using namespace drivers;
  if (auto* r = std::get_if<RangeReport>(&m)) {
    if (r->n < 1 || r->n > fusion::kMaxAnchors) fail("range report anchor count");
    for (int k = 0; k < r->n; ++k) {
      if (!std::isfinite(r->ranges[k].d) || r->ranges[k].anchor.empty()) fail("range value");
      // A receive power is a number or NaN ("not reported"), never an infinity (log of zero).
      if (std::isinf(r->ranges[k].rssi) || std::isinf(r->ranges[k].fp_rssi)) fail("range receive power");
    }
    if (std::isinf(r->t)) fail("range time");
  } else if (auto* u = std::get_if<ImuReport>(&m)) {
    if (!u->acc.allFinite() || !u->gyro.allFinite() || std::isinf(u->t)) fail("imu value");
  } else if (auto* a = std::get_if<AnchorPosition>(&m)) {
    if (!a->p.allFinite() || a->id.empty()) fail("anchor value");
  } else if (auto* q = std::get_if<InterAnchorRange>(&m)) {
    if (!std::isfinite(q->d) || !std::isfinite(q->t)) fail("inter-anchor value");
  }
}

inline std::vector<std::string> parse(drivers::Parser& p, const std::uint8_t* data, std::size_t size,
                                      const std::uint8_t* chunks, std::size_t n_chunks) {
  std::vector<std::string> out;
  const drivers::MeasurementSink sink = [&](const drivers::Measurement& m) {
    check_sane(m);
    out.push_back(drivers::test::to_text(m));
  };
  std::size_t off = 0, c = 0;
  while (off < size) {
    const std::size_t len = n_chunks ? 1 + chunks[c++ % n_chunks] % 64 : size;
    const std::size_t n = std::min(len, size - off);
    p.feed(data + off, n, sink);
    off += n;
  }
  if (auto* j = dynamic_cast<drivers::JsonlReader*>(&p)) j->finish(sink);
  const drivers::ParserCounters& k = p.counters();
  if (k.bytes != size) fail("bytes counter");
  if (k.messages != out.size()) fail("messages counter");
  return out;
}

inline int run(const char* name, const std::uint8_t* data, std::size_t size) {
  drivers::ParserOptions o;
  o.twr_distance = twr_distance;
  o.jsonl_max_line = 4096;   // small, so the fuzzer reaches the overflow path
  auto whole = drivers::make_parser(name, o);
  auto chunked = drivers::make_parser(name, o);
  if (!whole || !chunked) fail("registry");
  // The first 8 bytes choose chunk sizes for the second run (they are parsed too).
  const std::size_t n_chunks = std::min<std::size_t>(size, 8);
  const auto a = parse(*whole, data, size, nullptr, 0);
  const auto b = parse(*chunked, data, size, data, n_chunks);
  if (a != b) fail("output depends on chunking");
  const drivers::ParserCounters &x = whole->counters(), &y = chunked->counters();
  if (x.bad_frames != y.bad_frames || x.ignored != y.ignored || x.resyncs != y.resyncs)
    fail("counters depend on chunking");
  return 0;
}

}  // namespace uwbfuse::fuzz

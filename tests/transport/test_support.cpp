#include "test_support.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "drivers/parsers/parser_registry.h"

namespace uwbfuse::test {

bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return done();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

std::string trek1000_capture_path() { return std::string(UWBFUSE_DATASETS_DIR) + "/trek1000-capture/anchor0_capture.txt"; }

std::optional<std::string> trek1000_capture() {
  std::ifstream in(trek1000_capture_path(), std::ios::binary);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<drivers::Measurement> reference_parse(const std::string& parser, const std::string& bytes, const std::string& tag) {
  drivers::ParserOptions options;
  options.tag = tag;
  auto p = drivers::make_parser(parser, options);
  std::vector<drivers::Measurement> out;
  p->feed(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(),
          [&](const drivers::Measurement& m) { out.push_back(m); });
  return out;
}

drivers::ParserCounters reference_counters(const std::string& parser, const std::string& bytes) {
  auto p = drivers::make_parser(parser, {});
  p->feed(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), [](const drivers::Measurement&) {});
  return p->counters();
}

void in_odd_chunks(const std::string& bytes, const std::function<void(const char*, std::size_t)>& write) {
  static constexpr std::size_t kSizes[] = {7, 13, 1, 29, 64, 3};
  std::size_t at = 0, k = 0;
  while (at < bytes.size()) {
    const std::size_t n = std::min(kSizes[k++ % std::size(kSizes)], bytes.size() - at);
    write(bytes.data() + at, n);
    at += n;
  }
}

std::vector<drivers::Measurement> pop_n(pipeline::MeasurementQueue& q, std::size_t n, std::chrono::milliseconds timeout) {
  std::vector<drivers::Measurement> out;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  pipeline::QueuedMeasurement item;
  while (out.size() < n && std::chrono::steady_clock::now() < deadline)
    if (q.pop(item, std::chrono::milliseconds(20))) out.push_back(item.m);
  return out;
}

std::vector<std::string> range_signature(const std::vector<drivers::Measurement>& ms) {
  std::vector<std::string> out;
  for (const auto& m : ms)
    if (const auto* r = std::get_if<drivers::RangeReport>(&m)) {
      std::string s = r->tag + (r->raw ? " raw" : " mc");
      for (int i = 0; i < r->n; ++i) s += " " + r->ranges[i].anchor + "=" + std::to_string(std::lround(r->ranges[i].d * 1000));
      out.push_back(s);
    }
  return out;
}

}  // namespace uwbfuse::test

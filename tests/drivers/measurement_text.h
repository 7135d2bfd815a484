#pragma once
// Test helper: a measurement as text with every double at full precision, so two runs can be
// compared as strings (independent of the JSONL writer under test).
#include <cstdio>
#include <string>
#include <vector>

#include "drivers/measurement.h"

namespace uwbfuse::drivers::test {

inline std::string to_text(const Measurement& m) {
  char buf[512];
  std::string s;
  if (auto* r = std::get_if<RangeReport>(&m)) {
    std::snprintf(buf, sizeof buf, "range t=%.17g tag=%s raw=%d n=%d", r->t, r->tag.c_str(), r->raw, r->n);
    s = buf;
    for (int i = 0; i < r->n; ++i) {
      std::snprintf(buf, sizeof buf, " %s=%.17g/%.17g/%.17g", r->ranges[i].anchor.c_str(), r->ranges[i].d,
                    r->ranges[i].rssi, r->ranges[i].fp_rssi);
      s += buf;
    }
  } else if (auto* a = std::get_if<InterAnchorRange>(&m)) {
    std::snprintf(buf, sizeof buf, "anchor_range t=%.17g %s-%s d=%.17g", a->t, a->from.c_str(), a->to.c_str(), a->d);
    s = buf;
  } else if (auto* u = std::get_if<ImuReport>(&m)) {
    std::snprintf(buf, sizeof buf, "imu t=%.17g tag=%s acc=%.17g,%.17g,%.17g gyro=%.17g,%.17g,%.17g", u->t,
                  u->tag.c_str(), u->acc.x(), u->acc.y(), u->acc.z(), u->gyro.x(), u->gyro.y(), u->gyro.z());
    s = buf;
  } else if (auto* p = std::get_if<AnchorPosition>(&m)) {
    std::snprintf(buf, sizeof buf, "anchor %s %.17g,%.17g,%.17g", p->id.c_str(), p->p.x(), p->p.y(), p->p.z());
    s = buf;
  } else if (auto* q = std::get_if<TruthPosition>(&m)) {
    std::snprintf(buf, sizeof buf, "truth t=%.17g tag=%s %.17g,%.17g,%.17g", q->t, q->tag.c_str(), q->p.x(),
                  q->p.y(), q->p.z());
    s = buf;
  }
  return s;
}

// Feeds bytes to a parser in chunks of the given size and returns what it emitted.
template <class P>
std::vector<Measurement> feed_in_chunks(P& parser, const std::string& bytes, std::size_t chunk) {
  std::vector<Measurement> out;
  const MeasurementSink sink = [&](const Measurement& m) { out.push_back(m); };
  const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data());
  for (std::size_t off = 0; off < bytes.size(); off += chunk)
    parser.feed(p + off, std::min(chunk, bytes.size() - off), sink);
  return out;
}

inline std::vector<std::string> texts(const std::vector<Measurement>& ms) {
  std::vector<std::string> out;
  for (const auto& m : ms) out.push_back(to_text(m));
  return out;
}

}  // namespace uwbfuse::drivers::test

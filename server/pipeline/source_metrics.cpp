#include "server/pipeline/source_metrics.h"

namespace uwbfuse::pipeline {

void collect_source_counts(const std::string& name, std::uint64_t bytes, std::uint64_t messages,
                           const drivers::ParserCounters& parser, obs::Samples& s) {
  using namespace source_metrics;
  const obs::Labels l{{"source", name}};
  s.add(kBytes, static_cast<double>(bytes), l);
  s.add(kMessages, static_cast<double>(messages), l);
  s.add(kBadFrames, static_cast<double>(parser.bad_frames), l);
  s.add(kIgnored, static_cast<double>(parser.ignored), l);
  s.add(kResyncs, static_cast<double>(parser.resyncs), l);
}

}  // namespace uwbfuse::pipeline

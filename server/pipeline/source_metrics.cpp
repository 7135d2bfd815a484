#include "server/pipeline/source_metrics.h"

namespace uwbfuse::pipeline {

void collect_source_counts(const std::string& name, std::uint64_t bytes, std::uint64_t messages,
                           const drivers::ParserCounters& parser, obs::Samples& s) {
  using namespace source_metrics;
  const obs::Labels l{{"source", name}};
  s.add(kBytes, bytes, l);
  s.add(kMessages, messages, l);
  s.add(kBadFrames, parser.bad_frames, l);
  s.add(kIgnored, parser.ignored, l);
  s.add(kResyncs, parser.resyncs, l);
}

}  // namespace uwbfuse::pipeline

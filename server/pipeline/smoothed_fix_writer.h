#pragma once
// `replay --smooth`: collects every fix the fusion stage emits, in order; the UWB-only rows pass
// through unchanged, each fused row waits until its tag's smoother window is smoothed and then
// carries the smoothed position, covariance and velocity. Rows leave in the order they came, as
// soon as every row before them is final, so memory stays bounded by the smoother windows.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "fusion/smoother/tag_smoother.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::pipeline {

class SmoothedFixWriter {
 public:
  using Emit = std::function<void(const std::string& tag, const fusion::Fix& fix)>;
  // window_bytes: node memory per tag before a window is smoothed and released.
  SmoothedFixWriter(std::size_t window_bytes, Emit emit);

  // The FusionStage's node sink for a tag (created on first use, kept for the whole replay).
  fusion::smoother::NodeSink* sink_for(const std::string& tag);
  // Every fix the stage emits, in emission order.
  void add(const std::string& tag, const fusion::Fix& fix);
  // End of the recording: smooths every open window and emits the remaining rows.
  void finish();

  long windows() const;        // smoothed windows over all tags
  long skipped_links() const;  // node links left unsmoothed (non-positive-definite prediction)
  std::size_t peak_bytes() const { return peak_bytes_; }  // most node memory held at once, bytes

 private:
  struct Row {
    const std::string* tag;
    fusion::Fix fix;
    bool final;
  };
  struct TagRows {
    explicit TagRows(std::size_t window_bytes) : smoother(window_bytes) {}
    fusion::smoother::TagSmoother smoother;
    std::deque<std::uint64_t> fused_rows;  // absolute indices of this tag's rows still waiting
  };
  using TagMap = std::map<std::string, std::unique_ptr<TagRows>, std::less<>>;
  TagMap::iterator tag_entry(const std::string& tag);
  void apply_ready(TagRows& t);
  void emit_final();

  std::size_t window_bytes_;
  Emit emit_;
  TagMap tags_;
  std::deque<Row> rows_;
  std::uint64_t first_row_ = 0;  // absolute index of rows_.front()
  std::size_t peak_bytes_ = 0;
};

}  // namespace uwbfuse::pipeline

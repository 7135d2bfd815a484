#include "server/pipeline/smoothed_fix_writer.h"

#include <algorithm>
#include <stdexcept>

namespace uwbfuse::pipeline {

SmoothedFixWriter::SmoothedFixWriter(std::size_t window_bytes, Emit emit)
    : window_bytes_(window_bytes), emit_(std::move(emit)) {}

SmoothedFixWriter::TagMap::iterator SmoothedFixWriter::tag_entry(const std::string& tag) {
  auto it = tags_.find(tag);
  if (it == tags_.end()) it = tags_.emplace(tag, std::make_unique<TagRows>(window_bytes_)).first;
  return it;
}

fusion::smoother::NodeSink* SmoothedFixWriter::sink_for(const std::string& tag) {
  return &tag_entry(tag)->second->smoother;
}

void SmoothedFixWriter::add(const std::string& tag, const fusion::Fix& fix) {
  const auto it = tag_entry(tag);
  const bool fused = fix.source == fusion::FixSource::Fused;
  rows_.push_back(Row{&it->first, fix, !fused});  // map keys stay put: the pointer is stable
  if (fused) it->second->fused_rows.push_back(first_row_ + rows_.size() - 1);
  std::size_t held = 0;
  for (const auto& [name, t] : tags_) held += t->smoother.held_bytes();
  peak_bytes_ = std::max(peak_bytes_, held);
  apply_ready(*it->second);
  emit_final();
}

// A window closes inside the engine, before the stage hands out the fix of the node that
// closed it: smoothed fixes can be one ahead of the rows, so only matched pairs are applied.
void SmoothedFixWriter::apply_ready(TagRows& t) {
  auto& ready = t.smoother.ready();
  while (!ready.empty() && !t.fused_rows.empty()) {
    Row& row = rows_[t.fused_rows.front() - first_row_];
    if (ready.front().t != row.fix.t)
      throw std::logic_error("replay --smooth: smoothed fix at t = " + std::to_string(ready.front().t) +
                             " s does not match the fused fix at t = " + std::to_string(row.fix.t) +
                             " s (smoother out of step with the engine; please report this recording)");
    // The smoothed position, covariance and velocity; the forward filter's verdict on the fix.
    const fusion::FixQuality quality = row.fix.quality;
    row.fix = ready.front();
    row.fix.quality = quality;
    row.final = true;
    ready.pop_front();
    t.fused_rows.pop_front();
  }
}

void SmoothedFixWriter::emit_final() {
  while (!rows_.empty() && rows_.front().final) {
    emit_(*rows_.front().tag, rows_.front().fix);
    rows_.pop_front();
    ++first_row_;
  }
}

void SmoothedFixWriter::finish() {
  for (auto& [name, t] : tags_) {
    t->smoother.finish();
    apply_ready(*t);
    if (!t->fused_rows.empty() || !t->smoother.ready().empty())
      throw std::logic_error("replay --smooth: tag " + name + " has " + std::to_string(t->fused_rows.size()) +
                             " fused fixes without a smoothed value and " +
                             std::to_string(t->smoother.ready().size()) +
                             " smoothed values without a fix (smoother out of step with the engine)");
  }
  emit_final();
}

long SmoothedFixWriter::windows() const {
  long n = 0;
  for (const auto& [name, t] : tags_) n += t->smoother.windows();
  return n;
}

long SmoothedFixWriter::skipped_links() const {
  long n = 0;
  for (const auto& [name, t] : tags_) n += t->smoother.skipped_links();
  return n;
}

}  // namespace uwbfuse::pipeline

#pragma once
// Reads export rows on a thread of its own, at most two batches ahead of the consumer, so that
// stepping SQLite (about half of a CSV row's CPU) overlaps with formatting the previous batch on
// another core. Memory is constant: two batches, reused (their capacity is that of the largest
// batch and tags seen). The filler runs only on the reader thread; the consumer sees a batch only
// once it is complete and hands it back when done, so no batch is touched by two threads at once.
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "server/store/export_row.h"

namespace uwbfuse::server::store {

struct ExportBatch {
  std::vector<ExportRow> rows;
  std::string tags;  // the rows' tags back to back (ExportRow::tag_offset, tag_size)
  std::string_view tag(const ExportRow& r) const { return std::string_view(tags).substr(r.tag_offset, r.tag_size); }
};

class ReadAhead {
 public:
  // Fills a cleared batch; returns false when it was the last one (a short or empty batch). An
  // exception it throws ends the reading and is rethrown by take() after the batches filled
  // before it.
  using Fill = std::function<bool(ExportBatch&)>;
  explicit ReadAhead(Fill fill);  // starts the reader thread
  // Stops the reader and joins it: it finishes the batch it is filling (bounded by the batch
  // size), then sees the stop instead of waiting for a free batch.
  ~ReadAhead();
  ReadAhead(const ReadAhead&) = delete;
  ReadAhead& operator=(const ReadAhead&) = delete;

  // Waits for the next filled batch and calls `use` on it. Returns false, calling nothing, when
  // the reader has ended and every batch was taken; rethrows the filler's exception then.
  bool take(const std::function<void(const ExportBatch&)>& use);

 private:
  void run();

  Fill fill_;
  std::mutex m_;
  std::condition_variable cv_;
  ExportBatch batches_[2];
  int filled_ = 0;       // batches filled and not yet handed back (0..2), guarded by m_
  int fill_slot_ = 0;    // the reader's next batch
  int take_slot_ = 0;    // the consumer's next batch
  bool ended_ = false;   // the reader filled its last batch or failed, guarded by m_
  bool stop_ = false;    // the destructor asks the reader to end, guarded by m_
  std::exception_ptr error_;
  std::thread thread_;   // last: started after everything it uses exists
};

}  // namespace uwbfuse::server::store

#pragma once
// The bounded queue between the threads that submit rows and a store's one writer thread, shared by
// both stores: producers push (blocking while it is full, unless the store says to drop), the
// writer takes batches (up to batch_max_rows, letting a partial batch fill for batch_max_ms),
// flush() waits for everything pushed before it. Every field is guarded by the queue's mutex.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <vector>

#include "server/store/fix_quality.h"
#include "server/store/queued_row.h"

namespace uwbfuse::server::store {

class WriteQueue {
 public:
  using Clock = std::chrono::steady_clock;
  struct Options {
    std::size_t capacity = 65536;   // rows
    std::size_t batch_max_rows = 2000;
    int batch_max_ms = 100;
    int stats_refresh_ms = 1000;    // while rows back up, statistics are refreshed at most this often
  };
  enum class Pushed { Queued, Dropped, Closed };
  // [source][quality] of the fixes queued (uwb 0, fused 1; fix_quality_index).
  using FixCounts = std::array<std::array<std::uint64_t, kFixQualityCount>, 2>;

  explicit WriteQueue(Options options);

  // Queues the row; while the queue is full it waits for room (counted in blocked_submits), or,
  // when `drop_when_full` says so (asked again whenever wake_blocked() is called), returns Dropped.
  // After close(): Closed.
  Pushed push(QueuedRow row, const std::function<bool()>& drop_when_full = {});
  // Blocked pushes ask their drop_when_full again.
  void wake_blocked();
  // Returns when every row pushed before the call is done().
  void flush();
  // No more pushes; the writer drains what is queued. Returns false if it was closed already.
  bool close();

  // Writer thread. Waits for rows, for close(), or until `idle_until` (when given); then takes up to
  // batch_max_rows. Returns false once closed and drained; true with an empty batch when it
  // woke idle. `refresh_stats`: the writer should refresh statistics with this batch (it is
  // keeping up, a flush or close waits, or stats_refresh_ms have passed).
  bool next_batch(std::vector<QueuedRow>& batch, bool& refresh_stats, std::optional<Clock::time_point> idle_until);
  // Writer thread: the rows of the last batch are committed or dropped.
  void done(std::size_t rows);

  std::size_t depth() const;
  std::uint64_t blocked_submits() const;
  FixCounts accepted_fixes() const;

 private:
  Options opt_;
  mutable std::mutex mu_;
  std::condition_variable not_empty_, not_full_, committed_;
  std::deque<QueuedRow> rows_;
  std::uint64_t pushed_ = 0, finished_ = 0, blocked_ = 0;
  FixCounts accepted_{};
  int flush_waiters_ = 0;
  bool closing_ = false;
  Clock::time_point last_stats_refresh_ = Clock::now();
};

}  // namespace uwbfuse::server::store

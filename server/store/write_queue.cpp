#include "server/store/write_queue.h"

#include <algorithm>

namespace uwbfuse::server::store {

WriteQueue::WriteQueue(Options options) : opt_(options) {
  opt_.capacity = std::max<std::size_t>(opt_.capacity, 1);
  opt_.batch_max_rows = std::max<std::size_t>(opt_.batch_max_rows, 1);
  opt_.batch_max_ms = std::max(opt_.batch_max_ms, 0);
}

WriteQueue::Pushed WriteQueue::push(QueuedRow row, const std::function<bool()>& drop_when_full) {
  std::unique_lock lk(mu_);
  if (rows_.size() >= opt_.capacity && !closing_) {
    if (drop_when_full && drop_when_full()) return Pushed::Dropped;
    ++blocked_;
    not_empty_.notify_one();  // a full queue is a full batch: make sure the writer is awake
    not_full_.wait(lk, [&] {
      return rows_.size() < opt_.capacity || closing_ || (drop_when_full && drop_when_full());
    });
    if (!closing_ && rows_.size() >= opt_.capacity) return Pushed::Dropped;
  }
  if (closing_) return Pushed::Closed;
  rows_.push_back(std::move(row));
  ++pushed_;
  if (const auto* f = std::get_if<FixRecord>(&rows_.back()))
    ++accepted_[f->source == fusion::FixSource::Uwb ? 0 : 1][fix_quality_index(f->quality)];
  // Wake the writer only when it has something new to decide on, not on every row.
  const std::size_t fill = std::min(opt_.batch_max_rows, opt_.capacity);
  if (rows_.size() == 1 || rows_.size() >= fill) not_empty_.notify_one();
  return Pushed::Queued;
}

void WriteQueue::wake_blocked() {
  std::lock_guard lk(mu_);
  not_full_.notify_all();
}

void WriteQueue::flush() {
  std::unique_lock lk(mu_);
  const std::uint64_t target = pushed_;
  if (finished_ >= target) return;
  ++flush_waiters_;
  not_empty_.notify_one();
  committed_.wait(lk, [&] { return finished_ >= target; });
  --flush_waiters_;
}

bool WriteQueue::close() {
  {
    std::lock_guard lk(mu_);
    if (closing_) return false;
    closing_ = true;  // the writer drains everything already queued before it stops
  }
  not_empty_.notify_all();
  not_full_.notify_all();
  return true;
}

bool WriteQueue::next_batch(std::vector<QueuedRow>& batch, bool& refresh_stats,
                            std::optional<Clock::time_point> idle_until) {
  const std::size_t fill = std::min(opt_.batch_max_rows, opt_.capacity);
  std::unique_lock lk(mu_);
  const auto has_work = [&] { return closing_ || !rows_.empty(); };
  if (idle_until) not_empty_.wait_until(lk, *idle_until, has_work);
  else not_empty_.wait(lk, has_work);
  if (rows_.empty()) return !closing_;  // closing and drained, or idle
  // Let a partial batch fill for up to batch_max_ms: fewer, larger transactions. A waiting
  // flush() or close() cuts this short; a full queue cannot grow, so it does not wait either.
  const auto deadline = Clock::now() + std::chrono::milliseconds(opt_.batch_max_ms);
  not_empty_.wait_until(lk, deadline, [&] { return rows_.size() >= fill || flush_waiters_ > 0 || closing_; });
  const std::size_t n = std::min(rows_.size(), opt_.batch_max_rows);
  for (std::size_t i = 0; i < n; ++i) {
    batch.push_back(std::move(rows_.front()));
    rows_.pop_front();
  }
  const auto now = Clock::now();
  refresh_stats = rows_.empty() || flush_waiters_ > 0 || closing_ ||
                  now - last_stats_refresh_ >= std::chrono::milliseconds(opt_.stats_refresh_ms);
  if (refresh_stats) last_stats_refresh_ = now;
  lk.unlock();
  not_full_.notify_all();
  return true;
}

void WriteQueue::done(std::size_t rows) {
  std::lock_guard lk(mu_);
  finished_ += rows;
  committed_.notify_all();
}

std::size_t WriteQueue::depth() const {
  std::lock_guard lk(mu_);
  return rows_.size();
}

std::uint64_t WriteQueue::blocked_submits() const {
  std::lock_guard lk(mu_);
  return blocked_;
}

WriteQueue::FixCounts WriteQueue::accepted_fixes() const {
  std::lock_guard lk(mu_);
  return accepted_;
}

}  // namespace uwbfuse::server::store

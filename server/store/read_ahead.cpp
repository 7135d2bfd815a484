#include "server/store/read_ahead.h"

#include "server/os/thread_role.h"

namespace uwbfuse::server::store {

ReadAhead::ReadAhead(Fill fill) : fill_(std::move(fill)), thread_([this] { run(); }) {}

ReadAhead::~ReadAhead() {
  {
    std::lock_guard lk(m_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void ReadAhead::run() {
  os::set_thread_role("uwbfuse-csv", os::ThreadRole::Normal);
  for (;;) {
    ExportBatch* b = nullptr;
    {
      std::unique_lock lk(m_);
      // A slot is free while fewer than two are filled: the consumer formats only filled ones.
      cv_.wait(lk, [&] { return stop_ || filled_ < 2; });
      if (stop_) return;
      b = &batches_[fill_slot_];
    }
    b->rows.clear();
    b->tags.clear();
    bool more = false;
    std::exception_ptr error;
    try {
      more = fill_(*b);
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard lk(m_);
      if (error) {
        error_ = error;
      } else {
        ++filled_;
        fill_slot_ ^= 1;
      }
      ended_ = error || !more;
    }
    cv_.notify_all();
    if (error || !more) return;
  }
}

bool ReadAhead::take(const std::function<void(const ExportBatch&)>& use) {
  const ExportBatch* b = nullptr;
  {
    std::unique_lock lk(m_);
    cv_.wait(lk, [&] { return filled_ > 0 || ended_; });
    if (filled_ == 0) {
      if (error_) std::rethrow_exception(error_);
      return false;
    }
    b = &batches_[take_slot_];
  }
  // Handed back even if `use` throws (a full output buffer, say), so the reader never waits on it.
  struct GiveBack {
    ReadAhead& r;
    ~GiveBack() {
      {
        std::lock_guard lk(r.m_);
        --r.filled_;
        r.take_slot_ ^= 1;
      }
      r.cv_.notify_all();
    }
  } give_back{*this};
  use(*b);
  return true;
}

}  // namespace uwbfuse::server::store

#include "server/http/rest_workers.h"

#include <stdexcept>

#include "server/os/thread_role.h"

namespace uwbfuse::server::http {

RestWorkers::RestWorkers(std::size_t threads, std::size_t queue_limit) : queue_limit_(queue_limit) {
  if (threads < 1) throw std::invalid_argument("rest_workers must be at least 1 thread");
  if (queue_limit < 1) throw std::invalid_argument("rest_queue_limit must be at least 1 request");
  threads_.reserve(threads);
  for (std::size_t i = 0; i < threads; ++i) threads_.emplace_back([this] { run(); });
}

RestWorkers::~RestWorkers() { stop(); }

bool RestWorkers::try_submit(Task task) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || new_tasks_ >= queue_limit_) {
      ++refused_;
      return false;
    }
    tasks_.push_back(std::move(task));
    is_new_.push_back(true);
    ++new_tasks_;
  }
  wake_.notify_one();
  return true;
}

void RestWorkers::submit_continuation(Task task) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    // Ahead of new requests: a stream already started should finish before new work begins.
    tasks_.push_front(std::move(task));
    is_new_.push_front(false);
  }
  wake_.notify_one();
}

void RestWorkers::run() {
  os::set_thread_role("uwbfuse-rest", os::ThreadRole::Normal);
  for (;;) {
    Task task;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !tasks_.empty(); });
      if (stopping_) return;
      task = std::move(tasks_.front());
      if (is_new_.front()) --new_tasks_;
      tasks_.pop_front();
      is_new_.pop_front();
      ++busy_;
    }
    task();
    task = nullptr;  // release what it captured before counting it done
    std::lock_guard lock(mutex_);
    --busy_;
  }
}

void RestWorkers::stop() {
  std::deque<Task> dropped;
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
  std::lock_guard lock(mutex_);
  dropped.swap(tasks_);
  is_new_.clear();
  new_tasks_ = 0;
}

std::size_t RestWorkers::queued() const {
  std::lock_guard lock(mutex_);
  return tasks_.size();
}

std::size_t RestWorkers::busy() const {
  std::lock_guard lock(mutex_);
  return busy_;
}

std::uint64_t RestWorkers::refused() const {
  std::lock_guard lock(mutex_);
  return refused_;
}

}  // namespace uwbfuse::server::http

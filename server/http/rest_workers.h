#pragma once
// A bounded pool of threads for the REST handlers, so a slow database query (a big CSV export, a
// stats scan) never runs on an io thread and never stalls WebSocket writes or other connections.
// Sessions submit work and get the answer posted back to their own strand.
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace uwbfuse::server::http {

class RestWorkers {
 public:
  using Task = std::function<void()>;

  RestWorkers(std::size_t threads, std::size_t queue_limit);
  ~RestWorkers();  // stop()
  RestWorkers(const RestWorkers&) = delete;
  RestWorkers& operator=(const RestWorkers&) = delete;

  // A new request: false when queue_limit tasks already wait (the caller answers 503).
  bool try_submit(Task task);
  // The next piece of a request already admitted (a streamed body): never refused. Each connection
  // has at most one such task outstanding, so these are bounded by max_connections.
  void submit_continuation(Task task);

  // Joins the threads; tasks still waiting are destroyed without running. Idempotent.
  void stop();

  std::size_t queued() const;
  std::size_t busy() const;
  std::uint64_t refused() const;
  std::size_t queue_limit() const { return queue_limit_; }

 private:
  void run();

  std::size_t queue_limit_;
  mutable std::mutex mutex_;  // guards every member below except threads_ (the owner's: constructor, stop)
  std::condition_variable wake_;
  std::deque<Task> tasks_;
  std::size_t new_tasks_ = 0;  // tasks_ entries that came through try_submit
  std::deque<bool> is_new_;    // parallel to tasks_
  std::size_t busy_ = 0;
  std::uint64_t refused_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace uwbfuse::server::http

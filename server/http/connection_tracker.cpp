#include "server/http/connection_tracker.h"

#include <algorithm>

namespace uwbfuse::server::http {

bool ConnectionTracker::try_add(const std::shared_ptr<Connection>& c, const std::string& address) {
  std::lock_guard lock(mutex_);
  if (entries_.size() >= limit_) return false;
  entries_.push_back({c.get(), c, address});
  return true;
}

void ConnectionTracker::add(const std::shared_ptr<Connection>& c, const std::string& address) {
  std::lock_guard lock(mutex_);
  entries_.push_back({c.get(), c, address});
}

std::size_t ConnectionTracker::count_from(const std::string& address) const {
  std::lock_guard lock(mutex_);
  return static_cast<std::size_t>(
      std::count_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.address == address; }));
}

void ConnectionTracker::remove(const Connection* c) {
  std::lock_guard lock(mutex_);
  const auto it = std::find_if(entries_.begin(), entries_.end(), [c](const Entry& e) { return e.key == c; });
  if (it == entries_.end()) return;
  *it = std::move(entries_.back());
  entries_.pop_back();
  if (entries_.empty()) empty_.notify_all();
}

std::vector<std::shared_ptr<Connection>> ConnectionTracker::live() {
  // The shared_ptrs are released by the caller, outside the lock: a last release runs a
  // destructor that calls remove(), which takes the lock again.
  std::vector<std::shared_ptr<Connection>> out;
  std::lock_guard lock(mutex_);
  out.reserve(entries_.size());
  for (const auto& e : entries_)
    if (auto sp = e.connection.lock()) out.push_back(std::move(sp));
  return out;
}

bool ConnectionTracker::wait_until_empty(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return empty_.wait_for(lock, timeout, [this] { return entries_.empty(); });
}

std::size_t ConnectionTracker::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

}  // namespace uwbfuse::server::http

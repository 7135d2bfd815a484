#pragma once
// Knows every open connection so stop() can ask each to finish, and caps how many may be open.
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace uwbfuse::server::http {

// An HTTP or WebSocket session as stop() sees it.
class Connection {
 public:
  virtual ~Connection() = default;
  // Finish soon: answer nothing new, close after the response in flight (HTTP) or with a close
  // frame 1001 going away (WebSocket). Callable from any thread; must not block.
  virtual void shutdown() = 0;
};

class ConnectionTracker {
 public:
  explicit ConnectionTracker(std::size_t limit) : limit_(limit) {}

  // False when `limit` connections are already open (the caller drops the new one). `address`:
  // the peer's, for count_from().
  bool try_add(const std::shared_ptr<Connection>& c, const std::string& address = {});
  // Upgrades hand an already counted connection over to a new session; never refused.
  void add(const std::shared_ptr<Connection>& c, const std::string& address = {});
  // Open connections from `address`.
  std::size_t count_from(const std::string& address) const;
  // From a session's destructor.
  void remove(const Connection* c);

  std::vector<std::shared_ptr<Connection>> live();
  bool wait_until_empty(std::chrono::milliseconds timeout);
  std::size_t size() const;

 private:
  std::size_t limit_;
  mutable std::mutex mutex_;  // guards entries_; sessions of every io thread add and remove
  std::condition_variable empty_;
  struct Entry {
    const Connection* key;
    std::weak_ptr<Connection> connection;
    std::string address;
  };
  std::vector<Entry> entries_;
};

}  // namespace uwbfuse::server::http

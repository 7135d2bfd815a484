#pragma once
// The bounded queue of messages waiting to be written to one WebSocket client.
//
// Overflow policy (the client reads slower than fixes are made): when the queue is full, the
// oldest queued message whose (tag, source) key also has a newer message queued -- or is the key
// of the incoming message -- is dropped, so the client keeps at least the newest fix of every key
// and never sees them out of order. If every queued message has a distinct key and the incoming
// one is a new key too, nothing can be dropped without losing a key's newest fix: push() reports
// overflow and the caller closes the client.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace uwbfuse::server::http {

using StreamKey = std::uint32_t;  // interned (tag, source), see WebsocketHub
using Message = std::shared_ptr<const std::string>;
// The key of a session's protocol messages (subscribed, error): one key, so a newer one may
// replace an older one still queued; never a hub key (the hub has far fewer).
inline constexpr StreamKey kControlKey = 0xffffffffu;

class SendQueue {
 public:
  enum class Push { queued, replaced_older, overflow };
  struct Item {
    StreamKey key;
    Message message;
  };

  explicit SendQueue(std::size_t limit);

  Push push(StreamKey key, Message message);
  std::optional<Item> pop();
  void clear();

  std::size_t size() const { return items_.size(); }
  bool empty() const { return items_.empty(); }
  std::size_t limit() const { return limit_; }
  // The key of the next message pop() returns; the queue must not be empty.
  StreamKey front_key() const { return items_.front().key; }

 private:
  std::uint32_t& queued(StreamKey key);

  // Not synchronized: the owner's lock guards it (WebsocketSession::mutex_).
  std::size_t limit_;
  std::deque<Item> items_;
  // Messages queued per key, indexed by key: the hub interns keys densely from 0, so this holds at
  // most the hub's key limit entries, and a vector index is much cheaper than a hash lookup on
  // every push and pop, which the fan-out does per client per fix. The one sparse key (the session's
  // kControlKey) has its own counter.
  std::vector<std::uint32_t> queued_per_key_;
  std::uint32_t queued_control_ = 0;
};

}  // namespace uwbfuse::server::http

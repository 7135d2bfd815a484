#include "server/http/send_queue.h"

#include <stdexcept>

namespace uwbfuse::server::http {

SendQueue::SendQueue(std::size_t limit) : limit_(limit) {
  if (limit_ == 0) throw std::invalid_argument("WebSocket send queue limit must be at least 1");
}

std::uint32_t& SendQueue::queued(StreamKey key) {
  if (key == kControlKey) return queued_control_;
  if (key >= queued_per_key_.size()) queued_per_key_.resize(std::size_t{key} + 1, 0);
  return queued_per_key_[key];
}

SendQueue::Push SendQueue::push(StreamKey key, Message message) {
  Push result = Push::queued;
  if (items_.size() >= limit_) {
    // Oldest first, so what survives is the most recent history of each key.
    auto victim = items_.end();
    for (auto it = items_.begin(); it != items_.end(); ++it) {
      if (it->key == key || queued(it->key) > 1) {
        victim = it;
        break;
      }
    }
    if (victim == items_.end()) return Push::overflow;
    --queued(victim->key);
    items_.erase(victim);
    result = Push::replaced_older;
  }
  ++queued(key);
  items_.push_back(Item{key, std::move(message)});
  return result;
}

std::optional<SendQueue::Item> SendQueue::pop() {
  if (items_.empty()) return std::nullopt;
  Item item = std::move(items_.front());
  items_.pop_front();
  --queued(item.key);
  return item;
}

void SendQueue::clear() {
  items_.clear();
  queued_per_key_.assign(queued_per_key_.size(), 0);
  queued_control_ = 0;
}

}  // namespace uwbfuse::server::http
